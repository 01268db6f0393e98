//! What a synthesis returns: its status, every iteration, the binding
//! constraints and the dense checks of the result.

#[allow(unused_imports)]
use super::*;

/// Overall status of a synthesis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SynthesisStatus {
    /// Converged, and the result passes the dense verification with no
    /// interference at the task samples.
    Solved,
    /// The iteration limit was reached (the result is feasible at every
    /// sample but the objective was still moving).
    NotConverged,
    /// Some pose of the task samples or of the finer grid fails a leg or
    /// joint constraint (the task is under-sampled there).
    VerificationFailed,
    /// Legs interfere (eq. 2.7) at some task sample.
    Interference,
}

impl SynthesisStatus {
    /// The name used in JSON and reports.
    pub fn as_str(self) -> &'static str {
        match self {
            SynthesisStatus::Solved => "solved",
            SynthesisStatus::NotConverged => "not_converged",
            SynthesisStatus::VerificationFailed => "verification_failed",
            SynthesisStatus::Interference => "interference",
        }
    }
}

/// One convex–concave iteration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SynthesisIteration {
    /// Iteration number (1-based).
    pub iteration: usize,
    /// Objective (the minimised variable) after this iteration.
    pub objective: f64,
    /// The free variables after this iteration.
    pub values: Vec<f64>,
    /// clarabel's status of this iteration's subproblem.
    pub clarabel_status: ConeStatus,
    /// clarabel's iterations.
    pub clarabel_iterations: u32,
    /// Smallest relative margin of a leg or joint constraint over the task
    /// samples, by the project's checker (≥ 0: the iterate is feasible).
    pub min_relative_margin: f64,
    /// Whether every task sample holds every leg and joint constraint.
    pub feasible: bool,
}

/// A constraint with a non-zero multiplier at the optimum.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Binding {
    /// What binds (`leg_max[3]`, `S >= 0.5`, `joint_gap (base)`, …).
    pub name: String,
    /// The task sample (0-based index into the task's poses), if any.
    pub pose: Option<usize>,
    /// The sample, described.
    pub at: Option<String>,
    /// Decrease of the objective per unit relaxation (see `unit`).
    pub multiplier: f64,
    /// What the multiplier is per (`S per unit of Lmax`, …).
    pub unit: String,
}

/// The dense check of a design on a set of poses.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verification {
    /// Poses checked.
    pub poses: usize,
    /// Poses failing a leg or joint constraint.
    pub failing: usize,
    /// Smallest relative margin of a leg or joint constraint.
    pub min_relative_margin: f64,
    /// Where that margin is, and which constraint.
    pub worst: String,
    /// Poses where legs interfere (eq. 2.7; 0 when `D = 0`).
    pub interference_failing: usize,
    /// Smallest relative interference margin (`None` when `D = 0`).
    pub min_interference_margin: Option<f64>,
}

impl Verification {
    /// Whether every pose holds every leg and joint constraint.
    pub fn passed(&self) -> bool {
        self.failing == 0
    }
}

/// The result of [`synthesise`].
#[derive(Debug, Clone, Serialize)]
pub struct SynthesisResult {
    /// Overall status.
    pub status: SynthesisStatus,
    /// Whether the objective change fell below the tolerance.
    pub converged: bool,
    /// The minimised variable's name.
    pub minimised: &'static str,
    /// The optimum objective.
    pub objective: f64,
    /// The start objective.
    pub start_objective: f64,
    /// Names of the free variables.
    pub names: Vec<&'static str>,
    /// Their values at the optimum.
    pub values: Vec<f64>,
    /// Their start values.
    pub start_values: Vec<f64>,
    /// Iterations.
    pub iterations: usize,
    /// Whether every iterate held every task sample (convex–concave property).
    pub all_iterates_feasible: bool,
    /// Subproblems clarabel solved only to `AlmostSolved`.
    pub almost_solved: usize,
    /// History.
    pub history: Vec<SynthesisIteration>,
    /// Constraints with a non-zero multiplier in the last subproblem,
    /// largest first.
    pub binding: Vec<Binding>,
    /// The check at the task samples.
    pub task_check: Verification,
    /// The check on the finer grid.
    pub verify_check: Verification,
    /// The result platform.
    #[serde(skip)]
    pub platform: Platform,
    /// The start platform (frozen directions).
    #[serde(skip)]
    pub start_platform: Platform,
}
