//! Design optimisation (issue 9, section 2.3 of the seed turned into an
//! optimiser): the design problem file ([`problem`]), the trust-region SCP
//! with clarabel subproblems ([`scp`]), and the multistart driver
//! [`optimise`] that reports every local optimum.

mod bundle;
pub mod conditioning;
mod constraint;
pub mod draw;
mod error;
mod evaluation;
pub mod front;
mod front_spec;
pub mod objective;
mod optimise;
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
pub mod task_grid;
mod variables;
mod work;

pub use front::{solve_front, Front, FrontAgainst, FrontPoint, FrontSpec, PointStatus};
pub use objective::ObjectiveKind;
pub use optimise::{optimise, progress_message, DesignResult, DesignStatus};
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
    adaptive_gci_evaluations, check_design_work, design_estimate, design_factors,
    evaluations_per_iteration, front_factors, front_starts, ADAPTIVE_CHECKS_PER_RUN,
    MAX_DESIGN_LINE_SOLVES, MIN_ITERATIONS,
};

use crate::platform::Platform;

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
