//! What a local SCP run reports: why it stopped ([`StopReason`], which says
//! whether the first-order conditions hold), each iteration ([`Iteration`],
//! [`StepKind`]), the active bounds and constraints with their multipliers
//! ([`Active`]), the KKT residuals ([`Kkt`]) and the whole result of one
//! start ([`LocalOptimum`]), so that a non-converged run says so with its
//! residuals.

use serde::Serialize;

/// Why a local run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// First-order conditions: the subproblem step is below the step
    /// tolerance, inside the trust region, with no constraint violated.
    FirstOrderStep,
    /// First-order conditions: the predicted gain is below its tolerance.
    FirstOrderGain,
    /// First-order conditions of the nonsmooth problem: the gradient
    /// sampling measure (min-norm element of the sampled gradients' hull
    /// plus the active constraints' cone) is below its tolerance at the
    /// final sampling radius `ε_min` ([`super::stationarity`]).
    NonsmoothStationary,
    /// Neither test passed and the trust region (smooth, then bundle)
    /// collapsed; the nonsmooth measure is reported with it.
    TrustRegionCollapsed,
    /// The iteration limit was reached.
    MaxIterations,
}

impl StopReason {
    /// The name used in JSON and reports.
    pub fn as_str(self) -> &'static str {
        match self {
            StopReason::FirstOrderStep => "first_order_step",
            StopReason::FirstOrderGain => "first_order_gain",
            StopReason::NonsmoothStationary => "nonsmooth_stationary",
            StopReason::TrustRegionCollapsed => "trust_region_collapsed",
            StopReason::MaxIterations => "max_iterations",
        }
    }

    /// Whether this is a first-order stop.
    pub fn converged(self) -> bool {
        matches!(
            self,
            StopReason::FirstOrderStep
                | StopReason::FirstOrderGain
                | StopReason::NonsmoothStationary
        )
    }
}

/// One SCP iteration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Iteration {
    /// Iteration number (1-based).
    pub iteration: usize,
    /// Fixed-node volume at the iterate after this iteration.
    pub volume: f64,
    /// Trust radius used.
    pub radius: f64,
    /// Largest relative violation of a nonlinear constraint.
    pub violation: f64,
    /// Actual / predicted reduction.
    pub ratio: f64,
    /// Whether the step was accepted.
    pub accepted: bool,
    /// What this iteration did.
    pub step: StepKind,
    /// Sampling radius `ε` after this iteration (scaled).
    pub epsilon: f64,
    /// The nonsmooth measure at `ε`, where this iteration sampled it.
    pub measure: Option<f64>,
}

/// The kind of an SCP iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StepKind {
    /// The smooth trust-region SQP step (BFGS model).
    Smooth,
    /// The bundle (gradient-sampling) step at a kink.
    Bundle,
    /// The measure at `ε` was below its tolerance: `ε` was shrunk.
    ShrinkEpsilon,
    /// The measure at `ε_min` was below its tolerance: the stop.
    Certify,
}

impl StepKind {
    /// The name used in CSV and reports.
    pub fn as_str(self) -> &'static str {
        match self {
            StepKind::Smooth => "smooth",
            StepKind::Bundle => "bundle",
            StepKind::ShrinkEpsilon => "shrink_epsilon",
            StepKind::Certify => "certify",
        }
    }
}

/// An active bound or constraint with its multiplier.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Active {
    /// What binds (`Rb <= 3.5`, `joint_gap (base)`, a linear constraint).
    pub name: String,
    /// Volume gained per unit relaxation of that bound or budget (unit³ per
    /// unit of the bound, degrees for angles).
    pub multiplier: f64,
}

/// The first-order (KKT) residuals at a result, in scaled variables and
/// relative volume (`f = −V/V₀`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Kkt {
    /// `‖g + Σ λ_i ∇h_i‖∞` over the linearised constraints `h_i ≤ 0`.
    pub stationarity: f64,
    /// `max |λ_i h_i|`.
    pub complementarity: f64,
    /// The smallest multiplier (≥ 0 up to solver accuracy).
    pub min_multiplier: f64,
}

/// The result of one start.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LocalOptimum {
    /// Start number (0 = the problem file's start).
    pub start_index: usize,
    /// Start values of the free variables.
    pub start: Vec<f64>,
    /// Final values of the free variables.
    pub x: Vec<f64>,
    /// Fixed-node volume at the start.
    pub start_volume: f64,
    /// Fixed-node volume at the result.
    pub volume: f64,
    /// Why it stopped.
    pub stop: StopReason,
    /// Iterations.
    pub iterations: usize,
    /// Largest relative violation of a nonlinear constraint at the result.
    pub violation: f64,
    /// Active bounds and constraints with multipliers.
    pub active: Vec<Active>,
    /// KKT residuals (of the smooth problem).
    pub kkt: Kkt,
    /// The nonsmooth stationarity measure at the result (at `ε_min` unless
    /// the stop certified it at that radius already).
    pub stationarity: Stationarity,
    /// Subproblems that clarabel reported only `AlmostSolved`.
    pub almost_solved: usize,
    /// History.
    pub history: Vec<Iteration>,
}

/// The nonsmooth stationarity measure at a design, as reported (computed
/// by [`super::stationarity`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stationarity {
    /// Sampling radius `ε` (scaled variables, the box is `[0, 1]ⁿ`).
    pub epsilon: f64,
    /// `‖d*‖₂`: the min-norm element of the sampled gradients' hull plus the
    /// active constraints' cone (scaled variables, relative volume
    /// `f = −V/V₀`).
    pub measure: f64,
    /// The tolerance the measure is tested against.
    pub tolerance: f64,
    /// Whether `measure ≤ tolerance`: ε-Clarke stationary.
    pub stationary: bool,
    /// Sampled points besides the design itself.
    pub samples: usize,
    /// The design and the sampled points (file values of the free
    /// variables; the design first).
    pub points: Vec<Vec<f64>>,
    /// Convex weights of their gradients (same order; sum 1).
    pub weights: Vec<f64>,
    /// Multipliers of the ε-active constraints and bounds, in the units of
    /// [`Active`] (volume per unit relaxation).
    pub active: Vec<Active>,
}
