//! The design optimiser's work, counted by every factor (issue 20, class
//! 6) and estimated from a pilot of the same work (class 7).
//!
//! Each SCP iteration evaluates the volume and its shape derivative on the
//! frozen rule (`panels × 15` rows of `azimuth` rays) at every orientation
//! of the objective, so a run does up to `solver.starts ×
//! solver.max_iterations × orientations × rays` line solves (with their
//! derivatives), the orientations being `objective.samples` a non-degenerate
//! axis. That product is capped before any work; the estimate times the
//! first iteration of the first start (its start evaluation and one step)
//! and prices the run's iterations at it. A trade-off front
//! (`[objective] front`) adds its own starts: the first value's multistart
//! and one warm start for each further value ([`front_starts`]).

use super::objective::ObjectiveKind;
use super::problem::DesignProblem;
use super::scp::{starts, Scp};
use super::{DesignError, ScpOptions};
use crate::estimate::{sum_within, thousands, timed, Count, Estimate, OverCap};
use crate::input::FileError;
use crate::workspace::volume;
use crate::workspace::volume::ROWS_PER_PANEL;

/// Largest number of line solves (with derivatives) of a design run,
/// starts × iterations × orientations × rays: about 5 minutes at the cost
/// the pilot measures on the standard platform (a few µs a solve).
pub const MAX_DESIGN_LINE_SOLVES: u64 = 60_000_000;

/// Iterations a start typically takes, as a share of `max_iterations`:
/// the estimate's typical work (and its bracket's high end) is every start
/// running to its limit, the low end every start stopping after
/// [`MIN_ITERATIONS`].
pub const MIN_ITERATIONS: u64 = 2;

/// The factors of a design run's line solves, named by the problem file's
/// fields: `solver.starts`, `solver.max_iterations`, `objective.samples`
/// once per non-degenerate axis, the frozen rule's rays and the
/// evaluations of an iteration ([`evaluations_per_iteration`]).
pub fn design_factors(problem: &DesignProblem, opts: &ScpOptions) -> Vec<(&'static str, u64)> {
    let mut f = vec![
        ("solver.starts", problem.solver.starts as u64),
        ("solver.max_iterations", opts.max_iterations as u64),
    ];
    let axes = [problem.rpy.roll, problem.rpy.pitch, problem.rpy.yaw];
    let n = problem.samples as u64;
    let mut orientations = 1u64;
    for r in axes {
        if r[0] != r[1] && n > 1 {
            f.push(("objective.samples", n));
            orientations = orientations.saturating_mul(n);
        }
    }
    // the set really used (a mode may keep fewer): the count is its size
    let used = problem.objective.rotations.len() as u64;
    if used != orientations {
        f.retain(|(k, _)| *k != "objective.samples");
        f.push(("objective.samples", used));
    }
    f.push((
        "",
        opts.panels as u64 * ROWS_PER_PANEL * opts.azimuth as u64,
    ));
    f.push(("", evaluations_per_iteration(problem, opts)));
    f
}

/// Evaluations of the design functions an iteration does at most: the
/// trial point, and in the nonsmooth (bundle) phase its gradient sample
/// of `samples` points (`2n` by default).
pub fn evaluations_per_iteration(problem: &DesignProblem, opts: &ScpOptions) -> u64 {
    let samples = if opts.samples == 0 {
        2 * problem.variables.len()
    } else {
        opts.samples
    };
    1 + samples as u64
}

/// Refuse a design run over [`MAX_DESIGN_LINE_SOLVES`] before any work,
/// naming the fields that multiply (the file and the line are the
/// caller's: [`crate::input::key_line`]).
pub fn check_design_work(problem: &DesignProblem, opts: &ScpOptions) -> Result<u64, OverCap> {
    let main = design_factors(problem, opts);
    match front_factors(problem, opts) {
        Some(front) => sum_within("line solves", &[&main, &front], MAX_DESIGN_LINE_SOLVES),
        None => sum_within("line solves", &[&main], MAX_DESIGN_LINE_SOLVES),
    }
}

/// Starts the trade-off front (`[objective] front`, [`super::front`]) runs
/// beside the design's own: its first value runs the problem's multistart,
/// every later value one warm start; 0 without a front.
pub fn front_starts(problem: &DesignProblem) -> u64 {
    problem.front.as_ref().map_or(0, |f| {
        let values = f.values.len() as u64;
        if values == 0 {
            0
        } else {
            problem.solver.starts as u64 + values - 1
        }
    })
}

/// The factors of the front's line solves: as [`design_factors`], with
/// `objective.front.values` (and the first value's multistart) in place of
/// `solver.starts`; `None` without a front.
pub fn front_factors(
    problem: &DesignProblem,
    opts: &ScpOptions,
) -> Option<Vec<(&'static str, u64)>> {
    let n = front_starts(problem);
    if n == 0 {
        return None;
    }
    let mut f = design_factors(problem, opts);
    for (name, v) in f.iter_mut() {
        if *name == "solver.starts" {
            *name = "objective.front.values";
            *v = n;
        }
    }
    Some(f)
}

/// Adaptive evaluations of the objective a local run does at the design
/// itself: up to five confirmations before a converged stop (each the
/// adaptive volume, or GCI, against the frozen rule's; `MAX_CHECKS` of
/// `scp/run.rs`) and the result's own check.
pub const ADAPTIVE_CHECKS_PER_RUN: u64 = 6;

/// The adaptive GCI evaluations of a `kind = "gci"` run, fewest and most
/// (`None` for the volume objective, whose adaptive checks cost a few
/// frozen-rule evaluations and are left to the bracket's overhead): every
/// local run (the starts, the sensitivity re-solve) checks its result
/// once and before a converged stop up to [`ADAPTIVE_CHECKS_PER_RUN`]
/// times in all, and the start's and the optimum's reported GCI are two
/// more. Each is an adaptive quadrature of `κ̄ t²` on every ray at the
/// problem's tolerance, 10–100 frozen-rule GCI evaluations' work, so the
/// pilot of the iterations alone prices too little of the run
/// (`problems/max_gci.toml`).
pub fn adaptive_gci_evaluations(problem: &DesignProblem) -> Option<(u64, u64)> {
    if problem.kind != ObjectiveKind::Gci {
        return None;
    }
    let runs = problem.solver.starts as u64 + 1 + front_starts(problem);
    let fewest = problem.solver.starts as u64 + 1;
    let most = runs
        .saturating_mul(ADAPTIVE_CHECKS_PER_RUN)
        .saturating_add(2);
    Some((fewest, most))
}

/// The estimate of a design run from a pilot: the first start's start
/// evaluation and first step, timed now, price every start's iterations
/// (from [`MIN_ITERATIONS`] to `max_iterations`); with the GCI objective a
/// second pilot, one adaptive GCI of the start design at the problem's
/// tolerance, prices the run's adaptive evaluations
/// ([`adaptive_gci_evaluations`]), added to every time of the estimate.
pub fn design_estimate(
    problem: &DesignProblem,
    opts: &ScpOptions,
) -> Result<Estimate, DesignError> {
    let scp = Scp::new(problem, *opts)?;
    let s = starts(problem, 1, problem.solver.seed);
    let k = problem.solver.starts as u64;
    let it = opts.max_iterations as u64;
    let factors = design_factors(problem, opts);
    let solves = factors.iter().fold(1u64, |a, (_, v)| a.saturating_mul(*v));
    // evaluations: every start (and the sensitivity check's re-solve)
    // runs from MIN_ITERATIONS to its limit, each iteration one evaluation
    // and at most a gradient sample
    let per = evaluations_per_iteration(problem, opts);
    let front = front_starts(problem);
    let most = (k + 1 + front).saturating_mul(it).saturating_mul(per);
    let count = Count {
        what: "design".into(),
        unit: "evaluations",
        units: (k + front).saturating_mul(MIN_ITERATIONS.min(it)),
        typical_units: most,
        max_units: most,
        detail: format!(
            "({k} starts, a sensitivity re-solve{} × {it} iterations × at most {per} evaluations, {} line solves at most)",
            if front > 0 {
                format!(" and the front's {front} starts")
            } else {
                String::new()
            },
            thousands(solves.saturating_add(
                front_factors(problem, opts)
                    .map_or(0, |f| f.iter().fold(1u64, |a, (_, v)| a.saturating_mul(*v)))
            ))
        ),
        growth: crate::estimate::Growth::Iterations,
    };
    let (e, r) = timed(count, 2, || -> Result<(), DesignError> {
        if let Some(s0) = s.first() {
            let mut run = scp.start(0, s0)?;
            if !run.done() {
                run.step()?;
            }
        }
        Ok(())
    });
    r?;
    let Some((fewest, most)) = adaptive_gci_evaluations(problem) else {
        return Ok(e);
    };
    let platform = problem.start.platform().map_err(FileError::from)?;
    let vo = problem.volume_options(opts.volume_tolerance);
    let count = Count {
        what: "adaptive GCI".into(),
        unit: "adaptive GCI evaluations",
        units: fewest,
        typical_units: most,
        max_units: most,
        detail: String::new(),
        growth: crate::estimate::Growth::Iterations,
    };
    let (checks, r) = timed(count, 1, || volume(&platform, &problem.objective, &vo));
    r?;
    Ok(e.and(&checks))
}
