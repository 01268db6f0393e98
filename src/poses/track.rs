//! Forward kinematics along a sequence of readings (a measured trajectory,
//! a calibration campaign): each row starts from the previous row's
//! solution (a warm start follows the assembly mode the platform is in),
//! and a row whose warm start fails is retried from the model's default
//! start (a jump in the readings can leave the previous pose outside the
//! basin of the next).

use crate::model::{FkOptions, FkSolution, KinematicModel, ModelError};
use crate::pose::Pose;
use nalgebra::Vector6;

/// Settings of [`forward_track`] (default: warm starts, default FK settings).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrackOptions {
    /// Forward kinematics settings of every row.
    pub fk: FkOptions,
    /// Start every row from the given start (or the model's default start)
    /// instead of the previous row's solution.
    pub cold: bool,
}

impl TrackOptions {
    /// Largest iteration limit of one row.
    pub const MAX_ITERATIONS: usize = 10_000;

    /// The forward kinematics tolerance in (0, 1) and the iteration limit in
    /// 1 ..= [`TrackOptions::MAX_ITERATIONS`].
    pub fn validate(&self) -> Result<(), ModelError> {
        let t = self.fk.tolerance;
        if !(t > 0.0 && t < 1.0) {
            return Err(ModelError::BadInput(format!(
                "forward kinematics tolerance must be in (0, 1) (got {t})"
            )));
        }
        if !(1..=Self::MAX_ITERATIONS).contains(&self.fk.max_iterations) {
            return Err(ModelError::BadInput(format!(
                "forward kinematics iteration limit must be in 1..={} (got {})",
                Self::MAX_ITERATIONS,
                self.fk.max_iterations
            )));
        }
        Ok(())
    }
}

/// The outcome of one row.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackPoint {
    /// The solution, or why it failed (after the retry, if there was one).
    pub result: Result<FkSolution, ModelError>,
    /// Whether the row was retried from the model's default start because
    /// its first start failed.
    pub retried: bool,
}

/// Forward kinematics of every row of `readings`. The first row starts at
/// `start` (or the model's default start when `None`); each later row at
/// the last solution found (or at `start` again with `options.cold`). A
/// row that fails from a given start is retried once from the model's
/// default start. A failed row does not stop the track: every row has its
/// outcome, in order. `Err` only for options that fail
/// [`TrackOptions::validate`] (checked before any solve).
pub fn forward_track<M: KinematicModel + ?Sized>(
    model: &M,
    readings: &[Vector6<f64>],
    start: Option<Pose>,
    options: &TrackOptions,
) -> Result<Vec<TrackPoint>, ModelError> {
    options.validate()?;
    let mut previous = start;
    let mut out = Vec::with_capacity(readings.len());
    for r in readings {
        let from = if options.cold { start } else { previous };
        let mut result = model.forward(r, from.as_ref(), &options.fk);
        let retried = result.is_err() && from.is_some();
        if retried {
            result = model.forward(r, None, &options.fk);
        }
        if let Ok(s) = &result {
            previous = Some(s.pose);
        }
        out.push(TrackPoint { result, retried });
    }
    Ok(out)
}
