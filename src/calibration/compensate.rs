//! Accuracy compensation, chapter 6: the leg readings that put the real
//! platform at a target pose according to the identified model. "The
//! accuracy compensation problem is identical to the inverse kinematics
//! problem using the kinematic model with the identified kinematic
//! parameters" (section 6.1).
//!
//! - Conventional model: the closed form of section 6.1, eqs. (2.2)–(2.3)
//!   with the identified `b_i`, `p_i`: `r_i = |R p_i + q − b_i| − off_i`.
//!   The seed says the offsets are "added" to the lengths; with this
//!   project's convention `actual length = reading + off` (Table C.1) the
//!   reading is the length *minus* the offset, which is the same statement
//!   for the seed's sign of `off`. [`conventional_readings`] is the
//!   allocation-free controller call (tested in `tests/compensate.rs`,
//!   timed in `benches/select.rs`).
//! - Accurate model: the per-leg Newton–Raphson of section 6.1, which
//!   [`AccurateModel`]'s [`KinematicModel::readings`] already is (general
//!   inverse kinematics of each joint-link train, closed form when a train's
//!   joints are nominal); [`compensate`] reuses it.
//!
//! Targets are checked against the constraints of section 2.1.2 of the
//! nominal platform ([`check`]) first; a target outside the workspace is
//! reported with its violated constraints and is not compensated.

use crate::constraints::{check, Margin};
use crate::model::accurate::AccurateModel;
use crate::model::{ConventionalModel, FkOptions, KinematicModel, ModelError};
use crate::platform::Platform;
use crate::pose::Pose;
use nalgebra::{Vector3, Vector6};
use rayon::prelude::*;
use serde::Serialize;

/// Largest number of targets of one call.
pub const MAX_COMPENSATION_TARGETS: usize = 1_000_000;

/// Readings of the conventional model with parameters `(b_i, p_i, off_i)`
/// at `pose`: `r_i = |R p_i + q − b_i| − off_i`, section 6.1 with
/// eqs. (2.2)–(2.3). No allocation, no iteration (≈ 40 ns).
#[inline]
pub fn conventional_readings(model: &ConventionalModel, pose: &Pose) -> Vector6<f64> {
    let r = pose.rotation.matrix();
    Vector6::from_fn(|i, _| {
        (r * model.plate[i] + pose.position - model.base[i]).norm() - model.offsets[i]
    })
}

/// The conventional model of a parameter vector in the order of
/// [`ConventionalModel`]'s names: `b1x … b6z, p1x … p6z, off1 … off6`.
pub fn conventional_from_array(u: &[f64; 42]) -> Result<ConventionalModel, ModelError> {
    if u.iter().any(|x| !x.is_finite()) {
        return Err(ModelError::BadInput(
            "conventional parameters must be finite".into(),
        ));
    }
    Ok(ConventionalModel::from_parts(
        std::array::from_fn(|i| Vector3::new(u[3 * i], u[3 * i + 1], u[3 * i + 2])),
        std::array::from_fn(|i| Vector3::new(u[18 + 3 * i], u[19 + 3 * i], u[20 + 3 * i])),
        std::array::from_fn(|i| u[36 + i]),
    ))
}

/// Readings of the accurate model at `pose`: the per-leg Newton–Raphson of
/// section 6.1 ([`AccurateModel`]'s readings).
pub fn accurate_readings(model: &AccurateModel, pose: &Pose) -> Result<Vector6<f64>, ModelError> {
    model.readings(pose)
}

/// Size of a pose error: position distance (length unit) and rotation
/// angle (degrees), plus the deviation vector of eq. (5.5) in the crate's
/// order `(δp, δr)` ([`Pose::exact_deviation_to`]: exact rotation vector,
/// radians; plate frame of the target).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TargetDeviation {
    /// `|q − q_target|`.
    pub position: f64,
    /// Angle of `R_targetᵀR` in degrees.
    pub rotation_deg: f64,
    /// `(δp, δr)` from the target to the reached pose.
    pub vector: [f64; 6],
}

impl TargetDeviation {
    /// From the target to the reached pose.
    pub fn between(target: &Pose, reached: &Pose) -> Self {
        let v = target.exact_deviation_to(reached);
        TargetDeviation {
            position: target.position_distance(reached),
            rotation_deg: target.rotation_distance(reached).to_degrees(),
            vector: std::array::from_fn(|k| v[k]),
        }
    }
}

/// What happened to one target.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum TargetOutcome {
    /// Compensated.
    Compensated {
        /// Readings `l1..l6` for the identified model.
        readings: [f64; 6],
        /// Where the nominal (uncompensated) readings put the platform
        /// according to the identified model, relative to the target: the
        /// predicted error without compensation.
        uncompensated: TargetDeviation,
        /// Forward kinematics of the identified model from the compensated
        /// readings, relative to the target (a check: round-off level).
        residual: TargetDeviation,
    },
    /// The target violates a constraint of the nominal platform.
    OutsideWorkspace {
        /// The violated constraints.
        violated: Vec<Margin>,
    },
    /// A model computation failed at this target.
    Failed {
        /// Why.
        message: String,
    },
}

/// Compensate every target: readings of `identified` at the target, the
/// predicted pose error of the nominal readings, and a forward-kinematics
/// check. Targets outside the workspace of `platform` are not compensated.
/// In parallel over targets; results in target order.
pub fn compensate<I, N>(
    platform: &Platform,
    identified: &I,
    nominal: &N,
    targets: &[Pose],
    fk: &FkOptions,
) -> Result<Vec<TargetOutcome>, ModelError>
where
    I: KinematicModel + ?Sized,
    N: KinematicModel + ?Sized,
{
    if targets.len() > MAX_COMPENSATION_TARGETS {
        return Err(ModelError::BadInput(format!(
            "at most {MAX_COMPENSATION_TARGETS} targets (got {})",
            targets.len()
        )));
    }
    Ok(targets
        .par_iter()
        .map(|t| {
            let rep = check(platform, t);
            if !rep.feasible {
                return TargetOutcome::OutsideWorkspace {
                    violated: rep.margins.into_iter().filter(|m| !m.holds()).collect(),
                };
            }
            let run = || -> Result<TargetOutcome, ModelError> {
                let r = identified.readings(t)?;
                let rn = nominal.readings(t)?;
                let reached_n = identified.forward(&rn, Some(t), fk)?.pose;
                let reached = identified.forward(&r, Some(t), fk)?.pose;
                Ok(TargetOutcome::Compensated {
                    readings: std::array::from_fn(|k| r[k]),
                    uncompensated: TargetDeviation::between(t, &reached_n),
                    residual: TargetDeviation::between(t, &reached),
                })
            };
            run().unwrap_or_else(|e| TargetOutcome::Failed {
                message: e.to_string(),
            })
        })
        .collect())
}
