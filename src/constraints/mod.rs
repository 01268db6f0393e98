//! Kinematic constraints of section 2.1.2 with signed margins: leg lengths
//! (eq. 2.4), joint angles for every mounting option (eqs. 2.5–2.6) and link
//! interference (eqs. 2.7–2.13, Appendix A).
//!
//! A margin is `limit − value` oriented so that it is non-negative exactly
//! when the constraint holds. Margins of different kinds are compared through
//! their *relative* margin: leg-length margins divided by the stroke
//! `Lmax − Lmin`, joint-angle margins by the angle limit, and interference
//! margins by the link diameter `D`. The binding constraint is the one with
//! the smallest relative margin (the most violated one, if any is).

pub mod interference;

pub use interference::{seed_link_distance, segment_distance, SeedCase};

use crate::platform::Platform;
use crate::pose::Pose;
use nalgebra::Vector3;
use serde::Serialize;
use std::fmt;

/// The values the constraints limit, at one pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstraintValues {
    /// Leg lengths `L_i`, eq. (2.3).
    pub lengths: [f64; 6],
    /// Base joint angles `θ_b_i` (radians), eq. (2.5b) or (2.6b).
    pub theta_b: [f64; 6],
    /// Plate joint angles `θ_p_i` (radians), eq. (2.5a) or (2.6a).
    pub theta_p: [f64; 6],
    /// `D_i`: shortest distance between legs `i` and `i+1` (leg 6 with leg 1).
    pub distances: [f64; 6],
}

/// Leg vectors `l_i = R p_i + q − b_i` and plate joints `R p_i + q` in {B}.
#[inline]
fn legs(platform: &Platform, pose: &Pose) -> ([Vector3<f64>; 6], [Vector3<f64>; 6]) {
    let r = pose.rotation.matrix();
    let bp: [Vector3<f64>; 6] =
        std::array::from_fn(|i| r * platform.plate_joints()[i] + pose.position);
    let l = std::array::from_fn(|i| bp[i] - platform.base_joints()[i]);
    (l, bp)
}

#[inline]
fn angle(cos: f64) -> f64 {
    cos.clamp(-1.0, 1.0).acos()
}

/// Evaluate every constrained quantity at `pose`.
pub fn evaluate(platform: &Platform, pose: &Pose) -> ConstraintValues {
    let (l, bp) = legs(platform, pose);
    let r = pose.rotation.matrix();
    let lengths: [f64; 6] = std::array::from_fn(|i| l[i].norm());
    let theta_b =
        std::array::from_fn(|i| angle(l[i].dot(&platform.base_directions()[i]) / lengths[i]));
    let theta_p = std::array::from_fn(|i| {
        angle(l[i].dot(&(r * platform.plate_directions()[i])) / lengths[i])
    });
    let distances = std::array::from_fn(|i| {
        let j = (i + 1) % 6;
        segment_distance(
            &platform.base_joints()[i],
            &bp[i],
            &platform.base_joints()[j],
            &bp[j],
        )
        .0
    });
    ConstraintValues {
        lengths,
        theta_b,
        theta_p,
        distances,
    }
}

/// Whether every constraint holds at `pose` (early exit, no allocation).
/// Interference is skipped when `D = 0`.
#[inline]
pub fn is_feasible(platform: &Platform, pose: &Pose) -> bool {
    let lim = &platform.limits();
    let (l, bp) = legs(platform, pose);
    let r = pose.rotation.matrix();
    let (lo2, hi2) = (lim.l_min * lim.l_min, lim.l_max * lim.l_max);
    let (cb, cp) = (lim.theta_b_max.cos(), lim.theta_p_max.cos());
    for ((li, nb), np) in l
        .iter()
        .zip(platform.base_directions())
        .zip(platform.plate_directions())
    {
        let n2 = li.norm_squared();
        if n2 < lo2 || n2 > hi2 {
            return false;
        }
        let n = n2.sqrt();
        if li.dot(nb) < cb * n || li.dot(&(r * np)) < cp * n {
            return false;
        }
    }
    if lim.link_diameter > 0.0 {
        for i in 0..6 {
            let j = (i + 1) % 6;
            let d = segment_distance(
                &platform.base_joints()[i],
                &bp[i],
                &platform.base_joints()[j],
                &bp[j],
            )
            .0;
            if d < lim.link_diameter {
                return false;
            }
        }
    }
    true
}

/// The kind of a constraint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ConstraintKind {
    /// `L_i ≥ Lmin`, eq. (2.4).
    LegMin,
    /// `L_i ≤ Lmax`, eq. (2.4).
    LegMax,
    /// `θ_b_i ≤ θ_b_max`, eq. (2.5b)/(2.6b).
    BaseJoint,
    /// `θ_p_i ≤ θ_p_max`, eq. (2.5a)/(2.6a).
    PlateJoint,
    /// `D_i ≥ D` between legs `i` and `i+1`, eq. (2.7).
    Interference,
}

impl fmt::Display for ConstraintKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ConstraintKind::LegMin => "leg length >= Lmin",
            ConstraintKind::LegMax => "leg length <= Lmax",
            ConstraintKind::BaseJoint => "base joint angle <= theta_b_max",
            ConstraintKind::PlateJoint => "plate joint angle <= theta_p_max",
            ConstraintKind::Interference => "link distance >= D",
        })
    }
}

/// One constraint's value, limit and signed margin.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Margin {
    /// Which constraint.
    pub kind: ConstraintKind,
    /// Leg number 1..6 (for interference: the pair `index`, `index % 6 + 1`).
    pub index: usize,
    /// The constrained value (length units; angles in radians).
    pub value: f64,
    /// Its limit.
    pub limit: f64,
    /// Signed margin, ≥ 0 when the constraint holds.
    pub margin: f64,
    /// Margin divided by the kind's scale (see the module docs).
    pub relative: f64,
}

impl Margin {
    /// Whether the constraint holds.
    pub fn holds(&self) -> bool {
        self.margin >= 0.0
    }

    /// A short name such as `leg_max[3]` or `interference[6-1]`.
    pub fn name(&self) -> String {
        let k = match self.kind {
            ConstraintKind::LegMin => "leg_min",
            ConstraintKind::LegMax => "leg_max",
            ConstraintKind::BaseJoint => "base_joint",
            ConstraintKind::PlateJoint => "plate_joint",
            ConstraintKind::Interference => "interference",
        };
        if self.kind == ConstraintKind::Interference {
            format!("{k}[{}-{}]", self.index, self.index % 6 + 1)
        } else {
            format!("{k}[{}]", self.index)
        }
    }
}

/// Every constraint's margin at one pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConstraintReport {
    /// All margins: 6 per kind (interference omitted when `D = 0`).
    pub margins: Vec<Margin>,
    /// Whether all hold.
    pub feasible: bool,
    /// The constraint with the smallest relative margin.
    pub binding: Margin,
}

/// All margins from evaluated values.
pub fn margins(platform: &Platform, v: &ConstraintValues) -> Vec<Margin> {
    let lim = &platform.limits();
    let stroke = lim.l_max - lim.l_min;
    let mut out = Vec::with_capacity(30);
    let mut push = |kind, index, value: f64, limit: f64, margin: f64, scale: f64| {
        out.push(Margin {
            kind,
            index,
            value,
            limit,
            margin,
            relative: margin / scale,
        })
    };
    for i in 0..6 {
        push(
            ConstraintKind::LegMin,
            i + 1,
            v.lengths[i],
            lim.l_min,
            v.lengths[i] - lim.l_min,
            stroke,
        );
    }
    for i in 0..6 {
        push(
            ConstraintKind::LegMax,
            i + 1,
            v.lengths[i],
            lim.l_max,
            lim.l_max - v.lengths[i],
            stroke,
        );
    }
    for i in 0..6 {
        push(
            ConstraintKind::BaseJoint,
            i + 1,
            v.theta_b[i],
            lim.theta_b_max,
            lim.theta_b_max - v.theta_b[i],
            lim.theta_b_max,
        );
    }
    for i in 0..6 {
        push(
            ConstraintKind::PlateJoint,
            i + 1,
            v.theta_p[i],
            lim.theta_p_max,
            lim.theta_p_max - v.theta_p[i],
            lim.theta_p_max,
        );
    }
    if lim.link_diameter > 0.0 {
        for i in 0..6 {
            push(
                ConstraintKind::Interference,
                i + 1,
                v.distances[i],
                lim.link_diameter,
                v.distances[i] - lim.link_diameter,
                lim.link_diameter,
            );
        }
    }
    out
}

/// Check every constraint at `pose`.
pub fn check(platform: &Platform, pose: &Pose) -> ConstraintReport {
    let v = evaluate(platform, pose);
    let margins = margins(platform, &v);
    let feasible = margins.iter().all(Margin::holds);
    let binding = *margins
        .iter()
        .min_by(|a, b| a.relative.total_cmp(&b.relative))
        .expect("at least the 24 leg and joint constraints");
    ConstraintReport {
        margins,
        feasible,
        binding,
    }
}
