//! Design optimisation (issue 9, section 2.3 of the seed turned into an
//! optimiser): the design problem file ([`problem`]), the trust-region SCP
//! with clarabel subproblems ([`scp`]), and the multistart driver
//! [`optimise`] that reports every local optimum.

mod bundle;
pub mod conditioning;
mod constraint;
mod error;
mod evaluation;
pub mod front;
mod options;
mod outcome;
pub mod problem;
mod rows;
mod scaling;
pub mod scp;
mod sensitivity;
mod starts;
pub mod stationarity;
mod subproblem;
pub mod synthesis;
pub mod task;
mod work;

pub use front::{solve_front, Front, FrontAgainst, FrontPoint, FrontSpec, PointStatus};
pub use problem::DesignProblem;
pub use scp::{
    Active, Binding, ConstraintId, DesignError, Iteration, Kkt, LocalOptimum, LocalRun, Margin,
    Scaling, Scp, ScpOptions, StepKind, StopReason, SubproblemStatus,
};
pub use sensitivity::{check_sensitivity, SensitivityCheck};
pub use stationarity::Stationarity;
pub use synthesis::{
    synthesise, Synthesis, SynthesisError, SynthesisOptions, SynthesisResult, SynthesisStatus,
};
pub use task::{is_task_file, TaskProblem};
pub use work::{
    check_design_work, design_estimate, design_factors, evaluations_per_iteration,
    MAX_DESIGN_LINE_SOLVES, MIN_ITERATIONS,
};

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
    let results: Vec<Result<LocalOptimum, DesignError>> = starts
        .par_iter()
        .enumerate()
        .map(|(k, s)| {
            let mut done = 0u64;
            let mut run = scp.start(k, s)?;
            while !run.done() {
                if let Some(it) = run.step()? {
                    done += 1;
                    progress.message(&progress_message(k, total, &it));
                    progress.advance(1);
                }
            }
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
    // feasible at its own centre, ranked by the adaptive volume (the
    // quantity reported), never by a frozen rule's
    let feasible = |l: &LocalOptimum| l.violation <= 1e-6;
    let best = (0..local.len())
        .filter(|&i| feasible(&local[i]))
        .max_by(|&a, &b| {
            local[a]
                .final_volume
                .volume
                .total_cmp(&local[b].final_volume.volume)
        })
        .or_else(|| {
            (0..local.len()).min_by(|&a, &b| local[a].violation.total_cmp(&local[b].violation))
        })
        .unwrap_or(0);
    let l = &local[best];
    let volume_opt = l.final_volume.clone();
    let status = if !feasible(l) || volume_opt.status == VolumeStatus::Empty {
        DesignStatus::Infeasible
    } else if l.stop.converged() && l.objective_error <= volume_opt.volume_error {
        DesignStatus::Solved
    } else {
        DesignStatus::NotConverged
    };
    let platform = scp
        .design(&scp.scaling().scale(&l.x))
        .platform()
        .map_err(crate::input::FileError::from)?;
    let start_platform = problem
        .start
        .platform()
        .map_err(crate::input::FileError::from)?;
    let vo = problem.volume_options(opts.volume_tolerance);
    let start_volume = volume(&start_platform, &problem.objective, &vo)?;
    Ok(DesignResult {
        status,
        best,
        local_optima: local,
        volume: volume_opt,
        start_volume,
        platform,
        start_platform,
        sensitivity: None,
    })
}

/// The progress line of one iteration: `start k of n, iteration i, volume v`
/// (starts run in parallel, so lines of different starts interleave).
pub fn progress_message(start: usize, starts: usize, it: &Iteration) -> String {
    format!(
        "start {} of {starts}, iteration {}, volume {:.4}",
        start + 1,
        it.iteration,
        it.volume
    )
}

/// The platform file of a design (eq. 2.1 geometry, `Lmin`/`Lmax`, the
/// joint limits, and explicit socket vectors `nb1..np6`), readable by every
/// command (`ik`, `fk`, `check`, `workspace`). Numbers are written with
/// Rust's shortest round-trip formatting, so the file reproduces the
/// platform exactly.
pub fn platform_file_text(p: &Platform, name: &str, comment: &str) -> Result<String, DesignError> {
    let Some(g) = p.generator() else {
        return Err(DesignError::InvalidOption {
            field: "platform",
            message: "a design platform has eq. (2.1) joints".into(),
        });
    };
    let l = &p.limits();
    let mut s = String::new();
    for line in comment.lines() {
        s.push_str(&format!("# {line}\n"));
    }
    s.push_str(&format!(
        "name = \"{name}\"\nunits = \"{}\"\n\n",
        p.units().as_str()
    ));
    s.push_str(&format!(
        "[geometry]          # eq. (2.1)\nRb = {:?}\nRp = {:?}\nalpha_b = {:?}  # degrees\nalpha_p = {:?}  # degrees\n\n",
        g.rb,
        g.rp,
        g.alpha_b.to_degrees(),
        g.alpha_p.to_degrees()
    ));
    s.push_str(&format!(
        "[limits]\nLmin = {:?}\nLmax = {:?}\ntheta_b_max = {:?}  # degrees\ntheta_p_max = {:?}  # degrees\nD = {:?}\n\n",
        l.l_min,
        l.l_max,
        l.theta_b_max.to_degrees(),
        l.theta_p_max.to_degrees(),
        l.link_diameter
    ));
    s.push_str(
        "[joints]            # socket axes: base in {B}, plate in {P}\nmounting = \"explicit\"\n",
    );
    for (prefix, v) in [("nb", &p.base_directions()), ("np", &p.plate_directions())] {
        for (i, n) in v.iter().enumerate() {
            s.push_str(&format!(
                "{prefix}{} = [{:?}, {:?}, {:?}]\n",
                i + 1,
                n.x,
                n.y,
                n.z
            ));
        }
    }
    Ok(s)
}

/// Seconds per SCP iteration of the design optimiser (a frozen-rule volume
/// with its gradient, 1.26 ms, and a clarabel subproblem; 4 starts of
/// `problems/max_volume.toml` in 582 ms: BENCHMARKS.md, "Design").
pub const SECONDS_PER_SCP_ITERATION: f64 = 5.0e-3;

/// Work of the design optimiser: at most `starts × max_iterations` SCP
/// iterations (each start usually stops earlier).
pub fn scp_work(starts: usize, max_iterations: usize) -> crate::estimate::Estimate {
    let n = (starts as u64).saturating_mul(max_iterations as u64);
    crate::estimate::Estimate::new(
        "design",
        "SCP iterations at most",
        n,
        n,
        format!("({starts} starts × {max_iterations} iterations)"),
        SECONDS_PER_SCP_ITERATION,
    )
}

impl ScpOptions {
    /// The defaults with the problem file's `[solver]` settings
    /// (`max_iterations`): what [`optimise`] should run unless a program
    /// chooses otherwise.
    pub fn for_problem(problem: &DesignProblem) -> Self {
        ScpOptions {
            max_iterations: problem.solver.max_iterations,
            ..Default::default()
        }
    }
}
