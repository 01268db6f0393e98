//! Boundary points of the workspace and the share of the boundary bound by
//! each constraint kind.

use super::line::{Bound, IntervalSet, LineOptions};
use super::orientation::OrientationSet;
use super::rays::{direction, ray_length};
use super::set::{frames, set_bounding_box, set_on_line};
use super::WorkspaceError;
use crate::constraints::ConstraintKind;
use crate::platform::Platform;
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::PI;

/// Share of the boundary area bound by each kind of constraint (sums to 1
/// for a non-empty workspace).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct BoundaryShare {
    /// The upper dome, `L_i = Lmax`.
    pub leg_max: f64,
    /// The bottom dome, `L_i = Lmin`.
    pub leg_min: f64,
    /// The cones of the base joints.
    pub base_joint: f64,
    /// The cones of the plate joints.
    pub plate_joint: f64,
    /// Link interference.
    pub interference: f64,
    /// The conditioning bound `κ⁻¹ ≥ c` (`LineOptions::min_inverse_condition`);
    /// not written when 0 (no bound), so that outputs without the bound are
    /// unchanged.
    #[serde(skip_serializing_if = "is_zero")]
    pub conditioning: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl BoundaryShare {
    pub(super) fn add(&mut self, kind: ConstraintKind, w: f64) {
        match kind {
            ConstraintKind::LegMax => self.leg_max += w,
            ConstraintKind::LegMin => self.leg_min += w,
            ConstraintKind::BaseJoint => self.base_joint += w,
            ConstraintKind::PlateJoint => self.plate_joint += w,
            ConstraintKind::Interference => self.interference += w,
        }
    }
    pub(super) fn merge(&mut self, o: &BoundaryShare) {
        self.leg_max += o.leg_max;
        self.leg_min += o.leg_min;
        self.base_joint += o.base_joint;
        self.plate_joint += o.plate_joint;
        self.interference += o.interference;
        self.conditioning += o.conditioning;
    }
    pub(super) fn total(&self) -> f64 {
        self.leg_max
            + self.leg_min
            + self.base_joint
            + self.plate_joint
            + self.interference
            + self.conditioning
    }
    pub(super) fn normalised(mut self) -> Self {
        let t = self.total();
        if t > 0.0 {
            self.leg_max /= t;
            self.leg_min /= t;
            self.base_joint /= t;
            self.plate_joint /= t;
            self.interference /= t;
            self.conditioning /= t;
        }
        self
    }
}

/// A boundary point of the workspace and the constraint that binds there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BoundaryPoint {
    /// Position of the plate centre.
    pub position: [f64; 3],
    /// The binding constraint.
    pub kind: ConstraintKind,
    /// Leg (or leg pair) number, 1-based.
    pub index: u8,
}

/// Boundary points of the workspace seen along rays from `centre`
/// (`n` polar × `2n` azimuthal directions), for the 3-D view.
pub fn boundary_points(
    platform: &Platform,
    set: &OrientationSet,
    centre: &Vector3<f64>,
    n: usize,
    opts: &LineOptions,
) -> Result<Vec<BoundaryPoint>, WorkspaceError> {
    let frames = frames(platform, set)?;
    let Some((lo, hi)) = set_bounding_box(&frames, set.mode) else {
        return Ok(Vec::new());
    };
    let t_max = ray_length(centre, &lo, &hi);
    let n = n.max(2);
    let rows: Vec<Vec<BoundaryPoint>> = (0..n)
        .into_par_iter()
        .map(|i| {
            let theta = PI * (i as f64 + 0.5) / n as f64;
            let mut set_k = IntervalSet::empty();
            let mut pts = Vec::new();
            for k in 0..2 * n {
                let phi = PI * (k as f64 + 0.5) / n as f64;
                let u = direction(theta.cos(), phi);
                set_on_line(&frames, set.mode, centre, &u, 0.0, t_max, opts, &mut set_k);
                for (a, b) in set_k.iter() {
                    for e in [a, b] {
                        if let Bound::Constraint { kind, index, .. } = e.bound {
                            let q = centre + u * e.t;
                            pts.push(BoundaryPoint {
                                position: q.into(),
                                kind,
                                index: index + 1,
                            });
                        }
                    }
                }
            }
            pts
        })
        .collect();
    Ok(rows.into_iter().flatten().collect())
}
