//! The identification driver: the phases in order — the start
//! ([`super::setup`]: input checked, the frames' closed-form start, the
//! gauge), the passes ([`super::passes`]: solve, re-estimate the noise and
//! the robust weights), the analysis of the answer and the result
//! ([`super::analysis`]) — see the module docs of [`super`].

use super::super::measurements::Measurements;
use super::super::CalibrationError;
use super::analysis::rms;
use super::{analysis, passes, setup, Identification, IdentifyOptions};
use crate::model::KinematicModel;
use nalgebra::DVector;

pub use super::passes::PASS_TOLERANCE;
pub use super::profile::Profile;

/// Identify the parameters `free` (model indices) of `start` from `data`.
///
/// Returns `Err` for bad input (including too few measurements for the
/// free set, with the combinations that are then unobservable); a solve
/// that runs is an `Ok` whose [`Identification::status`] says whether it
/// converged and what it determined.
pub fn identify<M: KinematicModel + Clone>(
    start: &M,
    data: &Measurements,
    free: &[usize],
    options: &IdentifyOptions,
) -> Result<Identification<M>, CalibrationError> {
    let clock = Profile::start();
    let mut warnings = Vec::new();
    let setup = setup::prepare(start, data, free, options, &mut warnings)?;
    clock.mark("setup (frames, gauge)");
    let mut problem = setup.problem();
    let z0 = DVector::zeros(problem.unknowns());
    setup::check_enough(&setup, &problem, &z0)?;
    let n = problem.data_rows();
    let (f0, _) = problem.evaluate(&z0, false)?;
    let before = rms(&(DVector::from_fn(n, |i, _| f0[i] / problem.weights[i])));
    let mut passes = passes::run(&setup, &mut problem, &z0, &mut warnings, &clock)?;
    let answer = analysis::analyse(&setup, &problem, &mut passes, &z0, &clock)?;
    clock.mark("analysis: step, covariance, status");
    analysis::assemble(
        &setup, &problem, passes, answer, before, &z0, warnings, &clock,
    )
}
