//! Accuracy under manufacturing tolerances (section 4.2).
//!
//! The dissertation's procedure, for each error source and for all sources
//! together:
//!
//! 1. draw actual parameters uniformly within the tolerances around the
//!    nominal ones (seeded: [`crate::sampling::draw_rng`]);
//! 2. for commanded poses `x_n` along trajectories and over a grid of the
//!    workspace ([`crate::poses`]), compute the readings by the nominal
//!    inverse kinematics;
//! 3. solve the general forward kinematics of the model with the actual
//!    parameters for the reached pose `x_a` (started at `x_n`, so it
//!    follows the commanded assembly mode);
//! 4. report the pose deviation ([`PoseDeviation`], eqs. 5.5–5.7, from
//!    `x_n` to `x_a`, ordered `(δp, δr)` like every 6-vector of the crate).
//!
//! [`monte_carlo`] repeats this over many draws (rayon over draws, the
//! statistics merged stably: [`statistics`]); [`first_order()`] propagates
//! the tolerance covariance through the identification-type Jacobian
//! `∂δx/∂u = −T·J_m⁻¹·∂r/∂u` instead ([`error_jacobian`]). The two agree to
//! sampling error for small tolerances (`tests/accuracy.rs`). Both are
//! generic over [`crate::model::KinematicModel`]; tolerances apply to the
//! parameters named like the accurate model's (`leg<j>.<name>`), others are
//! held at their nominal values. [`findings`] condenses a run into the
//! comparison with the dissertation's conclusions; the problem file is read
//! by [`problem`].

pub mod findings;
pub mod first_order;
pub mod montecarlo;
pub mod problem;
pub mod statistics;

pub use crate::pose::PoseDeviation;
pub use crate::poses::{Grid, PoseSet, PoseSetKind, Trajectory};
pub use crate::sampling::{draw_rng, uniform_deviations as draw_deviations};
pub use findings::AccuracyFindings;
pub use first_order::{error_jacobian, first_order, FirstOrder};
pub use montecarlo::{
    accuracy_work, monte_carlo, reached_pose, AccuracyOptions, AccuracyResult, SetResult,
    SourceResult,
};
pub use problem::ToleranceProblem;
pub use statistics::{ErrorStats, PoseStats};

use crate::input::FileError;
use crate::model::accurate::{LEG_PARAMETERS, LEG_PARAMETER_IS_ANGLE, LEG_PARAMETER_NAMES};
use crate::model::ModelError;
use crate::units::Unit;
use nalgebra::DVector;
use serde::Serialize;

/// Errors of the accuracy analysis.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ToleranceError {
    /// The problem file, or the platform file it names, cannot be used.
    #[error(transparent)]
    File(#[from] FileError),
    /// A kinematic computation failed (e.g. a commanded pose at a singularity).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The settings of a run are out of range (e.g. too many draws).
    #[error("{0}")]
    Options(String),
}

/// Half-widths of the uniform tolerance distributions, in the platform's
/// length unit and radians.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerances {
    /// `|Δa|`, `|Δd|` of the joint transforms `T1`…`T6`.
    pub joint_length: f64,
    /// `|Δα|` of `T1`…`T6` and `|Δθ3|`.
    pub joint_angle: f64,
    /// `|Δp_x|`, `|Δp_y|`, `|Δp_z|` of the plate joints.
    pub plate: f64,
    /// `|Δa0|`.
    pub base_a: f64,
    /// `|Δd0|`.
    pub base_d: f64,
    /// `|Δα0|`.
    pub base_alpha: f64,
    /// `|Δθ0|`.
    pub base_theta: f64,
    /// `|δd3|`, the leg offsets.
    pub offset: f64,
}

/// The leg index `k` (0..22, in the order of [`LEG_PARAMETER_NAMES`]) of a
/// parameter named `leg<j>.<name>` with `j` in 1..=6; `None` for any other
/// name (e.g. the conventional model's `b1x`).
pub fn leg_parameter_index(name: &str) -> Option<usize> {
    let rest = name.strip_prefix("leg")?;
    let (j, n) = rest.split_once('.')?;
    let j: usize = j.parse().ok()?;
    if !(1..=6).contains(&j) {
        return None;
    }
    LEG_PARAMETER_NAMES.iter().position(|x| *x == n)
}

/// The parameter names of the accurate model, `leg<j>.<name>`.
fn accurate_names() -> Vec<String> {
    (1..=6)
        .flat_map(|j| {
            LEG_PARAMETER_NAMES
                .iter()
                .map(move |n| format!("leg{j}.{n}"))
        })
        .collect()
}

impl Tolerances {
    /// The dissertation's tolerances of section 4.2 (inches and degrees)
    /// expressed in `unit`; `base_theta` is 0 as in its list.
    pub fn dissertation(unit: Unit) -> Self {
        let f = Unit::In.factor_to(unit);
        Tolerances {
            joint_length: 0.004 * f,
            joint_angle: 0.1f64.to_radians(),
            plate: 0.012 * f,
            base_a: 0.24 * f,
            base_d: 0.12 * f,
            base_alpha: 1f64.to_radians(),
            base_theta: 0.0,
            offset: 0.024 * f,
        }
    }

    /// Every tolerance times `k`.
    pub fn scaled(&self, k: f64) -> Self {
        Tolerances {
            joint_length: self.joint_length * k,
            joint_angle: self.joint_angle * k,
            plate: self.plate * k,
            base_a: self.base_a * k,
            base_d: self.base_d * k,
            base_alpha: self.base_alpha * k,
            base_theta: self.base_theta * k,
            offset: self.offset * k,
        }
    }

    /// Half-width of leg parameter `k` (0..22) if it belongs to `source`.
    fn of_leg_parameter(&self, k: usize, source: ErrorSource) -> f64 {
        if !source.includes(k) {
            return 0.0;
        }
        match k {
            0 => self.base_a,
            1 => self.base_d,
            2 => self.base_alpha,
            3 => self.base_theta,
            18..=20 => self.plate,
            21 => self.offset,
            _ if LEG_PARAMETER_IS_ANGLE[k] => self.joint_angle,
            _ => self.joint_length,
        }
    }

    /// Half-widths of the parameters `names` (a model's
    /// [`crate::model::KinematicModel::parameter_names`]) for `source`; zero
    /// for parameters outside it and for names that are not `leg<j>.<name>`.
    pub fn half_widths_for(&self, names: &[String], source: ErrorSource) -> DVector<f64> {
        DVector::from_iterator(
            names.len(),
            names.iter().map(|n| {
                leg_parameter_index(n)
                    .map(|k| self.of_leg_parameter(k, source))
                    .unwrap_or(0.0)
            }),
        )
    }

    /// Half-widths of the accurate model's 132 parameters (model order) for
    /// `source`.
    pub fn half_widths(&self, source: ErrorSource) -> DVector<f64> {
        self.half_widths_for(&accurate_names(), source)
    }
}

/// The error sources of section 4.2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ErrorSource {
    /// D-H parameters of the U- and ball joints and their installation (`T1`…`T6`).
    Joints,
    /// Plate joint positions `p`.
    Plate,
    /// Base joint D-H parameters (`T0`).
    Base,
    /// Leg offsets `δd3`.
    Offsets,
    /// All of the above together.
    All,
}

impl ErrorSource {
    /// The five sources, individual ones first.
    pub const EVERY: [ErrorSource; 5] = [
        ErrorSource::Joints,
        ErrorSource::Plate,
        ErrorSource::Base,
        ErrorSource::Offsets,
        ErrorSource::All,
    ];

    /// Name in reports.
    pub fn name(self) -> &'static str {
        match self {
            ErrorSource::Joints => "joints",
            ErrorSource::Plate => "plate",
            ErrorSource::Base => "base",
            ErrorSource::Offsets => "offsets",
            ErrorSource::All => "all",
        }
    }

    /// Whether leg parameter `k` (0..22) belongs to this source.
    pub fn includes(self, k: usize) -> bool {
        match self {
            ErrorSource::Base => k <= 3,
            ErrorSource::Joints => (4..=17).contains(&k),
            ErrorSource::Plate => (18..=20).contains(&k),
            ErrorSource::Offsets => k == 21,
            ErrorSource::All => k < LEG_PARAMETERS,
        }
    }

    /// 1 for the parameters `names` that belong to this source, 0 for the
    /// others (the deviations of one draw times this mask are the source's
    /// own).
    pub fn mask(self, names: &[String]) -> DVector<f64> {
        DVector::from_iterator(
            names.len(),
            names.iter().map(|n| match leg_parameter_index(n) {
                Some(k) if self.includes(k) => 1.0,
                _ => 0.0,
            }),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sources_partition_the_leg_parameters() {
        for k in 0..LEG_PARAMETERS {
            let n = ErrorSource::EVERY[..4]
                .iter()
                .filter(|s| s.includes(k))
                .count();
            assert_eq!(n, 1, "parameter {k}");
            assert!(ErrorSource::All.includes(k));
        }
        let t = Tolerances::dissertation(Unit::Ft);
        let h = t.half_widths(ErrorSource::Base);
        assert!((h[0] - 0.02).abs() < 1e-15);
        assert!((h[22 + 1] - 0.01).abs() < 1e-15);
        assert_eq!(h[4], 0.0);
        let h = t.half_widths(ErrorSource::All);
        assert!((h[21] - 0.002).abs() < 1e-15);
        assert!((h[6] - 0.1f64.to_radians()).abs() < 1e-15);
        assert!((h[5] - 0.004 / 12.0).abs() < 1e-15);
    }

    #[test]
    fn names_map_to_leg_parameters() {
        assert_eq!(leg_parameter_index("leg1.a0"), Some(0));
        assert_eq!(leg_parameter_index("leg6.a0"), Some(0));
        assert_eq!(leg_parameter_index("leg7.a0"), None);
        assert_eq!(leg_parameter_index("b1x"), None);
        assert_eq!(leg_parameter_index("leg1.nope"), None);
        let names: Vec<String> = ["b1x", "leg2.d0", "off1"].map(String::from).to_vec();
        let t = Tolerances::dissertation(Unit::In);
        let h = t.half_widths_for(&names, ErrorSource::All);
        assert_eq!(h.as_slice(), &[0.0, 0.12, 0.0]);
        assert_eq!(ErrorSource::Base.mask(&names).as_slice(), &[0.0, 1.0, 0.0]);
        assert_eq!(ErrorSource::Plate.mask(&names).as_slice(), &[0.0, 0.0, 0.0]);
    }
}
