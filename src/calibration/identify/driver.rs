//! The identification driver: the phases in order — the start
//! ([`super::setup`]: input checked, the frames' closed-form start, the
//! gauge), the passes ([`super::passes`]: solve, re-estimate the noise and
//! the robust weights), the analysis of the answer and the result
//! ([`super::analysis`]) — see the module docs of [`super`].

use super::super::measurements::Measurements;
use super::super::CalibrationError;
use super::{analysis, passes, setup, Identification, IdentifyOptions};
use crate::model::KinematicModel;
use nalgebra::DVector;

pub(super) fn rms(f: &DVector<f64>) -> f64 {
    if f.is_empty() {
        0.0
    } else {
        f.norm() / (f.len() as f64).sqrt()
    }
}

/// The variance-component / IRLS passes stop when no σ and no robust
/// weight changed by more than this (relative) in the last pass: a 3 %
/// error in a σ changes the standard errors by 1.5 % and moves the answer
/// by a small fraction of them (issue 16 item 7: the passes were half of
/// the time; at 1e-3 they took a pass or two more for no visible gain).
pub const PASS_TOLERANCE: f64 = 0.03;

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

/// Timing of the driver's phases on stderr when the environment variable
/// `STEWART_OPT_PROFILE` is set (profiling without a profiler; off, it
/// costs one environment look-up a run).
#[doc(hidden)]
pub struct Profile(Option<std::cell::Cell<std::time::Instant>>);

impl Profile {
    pub fn start() -> Profile {
        Profile(
            std::env::var_os("STEWART_OPT_PROFILE")
                .map(|_| std::cell::Cell::new(std::time::Instant::now())),
        )
    }

    /// Print the time since the last mark under `what`.
    pub fn mark(&self, what: &str) {
        if let Some(t) = &self.0 {
            let now = std::time::Instant::now();
            eprintln!(
                "profile: identify {what}: {:.3} ms",
                (now - t.get()).as_secs_f64() * 1e3
            );
            t.set(now);
        }
    }
}
