//! The design optimiser's driver: the multistart SCP from the problem's
//! starts (in parallel), the final adaptive volumes that rank the local
//! optima, and the overall status ([`DesignStatus`], [`DesignResult`]).

use super::error::DesignError;
use super::objective::ObjectiveKind;
use super::options::ScpOptions;
use super::outcome::{Iteration, LocalOptimum};
use super::problem::DesignProblem;
use super::scp::{self, Scp};
use super::sensitivity::SensitivityCheck;
use crate::platform::Platform;
use crate::progress::Progress;
use crate::workspace::{volume, VolumeResult, VolumeStatus};
use rayon::prelude::*;
use serde::Serialize;

/// Overall status of a design optimisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DesignStatus {
    /// The best local optimum satisfies the first-order conditions and every
    /// constraint.
    Solved,
    /// The best result stopped for another reason (trust region collapsed or
    /// iteration limit), or its optimised frozen-rule volume still disagrees
    /// with the adaptive volume beyond the stated error: it is the best design
    /// found, not a certified optimum.
    NotConverged,
    /// No start ended with every nonlinear constraint satisfied.
    Infeasible,
}

/// The result of [`optimise`].
#[derive(Debug, Clone, Serialize)]
pub struct DesignResult {
    /// Overall status.
    pub status: DesignStatus,
    /// The best local optimum (an index into `local_optima`).
    pub best: usize,
    /// Every start's result.
    pub local_optima: Vec<LocalOptimum>,
    /// Adaptive volume of the optimum at the report tolerance (the best local
    /// optimum's `final_volume`).
    pub volume: VolumeResult,
    /// Adaptive volume of the start design.
    pub start_volume: VolumeResult,
    /// The optimum platform.
    #[serde(skip)]
    pub platform: Platform,
    /// The start platform.
    #[serde(skip)]
    pub start_platform: Platform,
    /// With `[constraints] min_inverse_condition`: the optimiser's own
    /// adaptive volume of the optimum (the uncertified sampled conditioning
    /// search of its iterations), beside `volume`, the certified one that is
    /// reported (`None` without the bound: the two searches are the same).
    pub sampled_volume: Option<VolumeResult>,
    /// The largest multiplier checked by a re-solve with its bound relaxed
    /// ([`check_sensitivity`]; filled by the caller that wants it, the CLI).
    pub sensitivity: Option<SensitivityCheck>,
}

impl DesignStatus {
    /// The name used in JSON and reports.
    pub fn as_str(self) -> &'static str {
        match self {
            DesignStatus::Solved => "solved",
            DesignStatus::NotConverged => "not_converged",
            DesignStatus::Infeasible => "infeasible",
        }
    }
}

impl DesignResult {
    /// The best local optimum.
    pub fn optimum(&self) -> &LocalOptimum {
        &self.local_optima[self.best]
    }
}

/// Run the SCP from the problem's start and a small space-filling set of
/// further starts (in parallel with rayon), and report every local optimum.
/// Every local optimum's volume is computed by the adaptive quadrature at
/// relative tolerance `report_tolerance` (it replaces
/// `opts.volume_tolerance`), its converged stop checked against it, and the
/// starts ranked by it; the status is `solved` only when the best stop is
/// first-order, its frozen-rule volume agrees with the adaptive one within
/// the stated error and every constraint holds at its own centre.
pub fn optimise(
    problem: &DesignProblem,
    opts: &ScpOptions,
    report_tolerance: f64,
    progress: &dyn Progress,
) -> Result<DesignResult, DesignError> {
    let opts = &ScpOptions {
        volume_tolerance: report_tolerance,
        ..*opts
    };
    let scp = Scp::new(problem, *opts)?;
    let starts = scp::starts(problem, problem.solver.starts, problem.solver.seed);
    progress.set_total((starts.len() * opts.max_iterations) as u64);
    let total = starts.len();
    // the starts advance in lock-step, one iteration each per round (in
    // parallel), so that pruning a dominated start is reproducible
    let mut runs: Vec<Result<scp::LocalRun, DesignError>> = starts
        .par_iter()
        .enumerate()
        .map(|(k, s)| scp.start(k, s))
        .collect();
    while runs.iter().any(|r| r.as_ref().is_ok_and(|r| !r.done())) {
        runs.par_iter_mut().enumerate().for_each(|(k, slot)| {
            let step = match slot {
                Ok(run) if !run.done() => run.step(),
                _ => return,
            };
            match step {
                Ok(Some(it)) => {
                    progress.message(&progress_message(k, total, &it, problem.kind));
                    progress.advance(1);
                }
                Ok(None) => {}
                Err(e) => *slot = Err(e),
            }
        });
        prune_dominated(&mut runs, problem.kind);
    }
    let results: Vec<Result<LocalOptimum, DesignError>> = runs
        .into_par_iter()
        .map(|r| {
            let run = r?;
            let done = run.history().len() as u64;
            progress.advance(opts.max_iterations as u64 - done.min(opts.max_iterations as u64));
            run.finish()
        })
        .collect();
    let mut local = Vec::new();
    for (k, r) in results.into_iter().enumerate() {
        match r {
            Ok(l) => local.push(l),
            // the file's own start must work; other starts may have an
            // empty workspace and are then left out
            Err(DesignError::EmptyStart { .. }) if k > 0 => {}
            Err(e) => return Err(e),
        }
    }
    // feasible at its own centre, ranked by the adaptive objective (the
    // quantity reported: the volume or the GCI), never by a frozen rule's
    let feasible = |l: &LocalOptimum| l.violation <= 1e-6;
    let objective = |l: &LocalOptimum| problem.kind.of(&l.final_volume).0;
    let best = (0..local.len())
        .filter(|&i| feasible(&local[i]))
        .max_by(|&a, &b| objective(&local[a]).total_cmp(&objective(&local[b])))
        .or_else(|| {
            (0..local.len()).min_by(|&a, &b| local[a].violation.total_cmp(&local[b].violation))
        })
        .unwrap_or(0);
    let l = &local[best];
    let platform = scp
        .design(&scp.scaling().scale(&l.x))
        .platform()
        .map_err(crate::input::FileError::from)?;
    let start_platform = problem
        .start
        .platform()
        .map_err(crate::input::FileError::from)?;
    let vo = problem.certified_volume_options(opts.volume_tolerance);
    // the reported volumes use the certified conditioning search; the
    // optimiser's sampled one is checked against it at the optimum
    let (volume_opt, sampled_volume) = if problem.min_inverse_condition.is_some() {
        (
            volume(&platform, &problem.objective, &vo)?,
            Some(l.final_volume.clone()),
        )
    } else {
        (l.final_volume.clone(), None)
    };
    // the run's objective agrees with the certified volume within the
    // stated errors (frozen rule against the sampled adaptive volume, and
    // that against the certified one)
    let kind = problem.kind;
    let sampling_gap = sampled_volume
        .as_ref()
        .map_or(0.0, |s| (kind.of(s).0 - kind.of(&volume_opt).0).abs());
    // the volume floor of the GCI objective, by the reported volume
    let floor_met = problem.min_volume.is_none_or(|v| volume_opt.volume >= v);
    let status = if !feasible(l) || !floor_met || volume_opt.status == VolumeStatus::Empty {
        DesignStatus::Infeasible
    } else if l.stop.converged()
        && l.objective_error <= kind.of(&l.final_volume).1
        && sampling_gap <= kind.of(&volume_opt).1
    {
        DesignStatus::Solved
    } else {
        DesignStatus::NotConverged
    };
    let start_volume = volume(&start_platform, &problem.objective, &vo)?;
    Ok(DesignResult {
        status,
        best,
        local_optima: local,
        volume: volume_opt,
        start_volume,
        platform,
        start_platform,
        sampled_volume,
        sensitivity: None,
    })
}

/// Stop every unfinished start whose checked adaptive objective (volume or
/// GCI, at its last first-order check, [`scp::LocalRun::checked_volume`])
/// is clearly below another start's: `V_j + err_j < V_i − err_i`. Its
/// result says `dominated` and by which start; it saves the refined rule's
/// iterations of a start that cannot rank first.
fn prune_dominated(runs: &mut [Result<scp::LocalRun, DesignError>], kind: ObjectiveKind) {
    let checked: Vec<Option<(usize, f64)>> = runs
        .iter()
        .map(|r| {
            r.as_ref().ok().and_then(|r| r.checked_volume()).map(|v| {
                let (x, e) = kind.of(v);
                (r.as_ref().map_or(0, |r| r.start_index()), x - e)
            })
        })
        .collect();
    for r in runs.iter_mut().flatten() {
        if r.done() {
            continue;
        }
        let Some(v) = r.checked_volume() else {
            continue;
        };
        let high = kind.of(v).0 + kind.of(v).1;
        let by = checked
            .iter()
            .flatten()
            .filter(|(k, low)| *k != r.start_index() && *low > high)
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(k, _)| *k);
        if let Some(k) = by {
            r.prune(k);
        }
    }
}

/// The progress line of one iteration: `start k of n, iteration i, volume v`
/// (`GCI g` for the GCI objective; starts run in parallel, so lines of
/// different starts interleave).
pub fn progress_message(
    start: usize,
    starts: usize,
    it: &Iteration,
    kind: ObjectiveKind,
) -> String {
    format!(
        "start {} of {starts}, iteration {}, {} {:.4}",
        start + 1,
        it.iteration,
        match kind {
            ObjectiveKind::Volume => "volume",
            ObjectiveKind::Gci => "GCI",
        },
        it.volume
    )
}
