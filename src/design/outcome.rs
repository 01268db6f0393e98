//! What a local SCP run reports: why it stopped ([`StopReason`], which says
//! whether the first-order conditions hold), each iteration ([`Iteration`],
//! [`StepKind`]), the active bounds and constraints with their multipliers
//! ([`Active`]), the KKT residuals ([`Kkt`]) and the whole result of one
//! start ([`LocalOptimum`]), so that a non-converged run says so with its
//! residuals.

use super::constraint::{ConstraintId, Family};
use crate::workspace::VolumeResult;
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
    /// Stopped early: at its last first-order check its adaptive volume
    /// (plus its stated error) was below another start's (minus its
    /// error), so it could not rank first (`dominated_by` names the start).
    Dominated,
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
            StopReason::Dominated => "dominated",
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
    /// Polar panels of the frozen rule the volume is computed on.
    pub panels: usize,
    /// Azimuths of that rule.
    pub azimuth: usize,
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
    /// A first-order stop was checked at the design itself and failed: the
    /// frozen rule's volume disagreed with the adaptive volume beyond its
    /// stated error (the rule was refined) or a constraint failed with the
    /// conditioning sample about the design's own centre (re-centred).
    Refine,
}

impl StepKind {
    /// The name used in CSV and reports.
    pub fn as_str(self) -> &'static str {
        match self {
            StepKind::Smooth => "smooth",
            StepKind::Bundle => "bundle",
            StepKind::ShrinkEpsilon => "shrink_epsilon",
            StepKind::Certify => "certify",
            StepKind::Refine => "refine",
        }
    }
}

/// What an [`Active`] entry is (typed, so a caller relaxes it without
/// reading its name).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Binding {
    /// The upper bound of variable `i`.
    Upper(usize),
    /// The lower bound of variable `i`.
    Lower(usize),
    /// Linear constraint `k` of the problem file.
    Linear(usize),
    /// A nonlinear constraint family (all its rows relaxed together).
    Family(Family),
    /// The trust region of the last subproblem (not a constraint of the
    /// design problem: the result is not first-order optimal).
    TrustRegion,
}

/// An active bound or constraint with its multiplier.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Active {
    /// What binds (`Rb <= 3.5`, `joint_gap (base)`, a linear constraint).
    pub name: String,
    /// The same, typed.
    pub binding: Binding,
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

/// A nonlinear constraint's relative margin `value/bound − 1` at a result
/// (the conditioning sample about the result's own centre).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Margin {
    /// Which constraint.
    pub id: ConstraintId,
    /// Its name in reports.
    pub name: String,
    /// `value/bound − 1` (≥ 0 where it holds; 0 where it binds).
    pub margin: f64,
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
    /// Fixed-node volume at the result (on the final frozen rule).
    pub volume: f64,
    /// Adaptive volume of the result at the problem's tolerance: what
    /// starts are ranked by and what the report states.
    pub final_volume: VolumeResult,
    /// `|volume − final_volume.volume|`: the frozen rule's bias at the
    /// result (within `final_volume.volume_error` unless the checks ran
    /// out).
    pub objective_error: f64,
    /// Polar panels of the final frozen rule.
    pub rule_panels: usize,
    /// Azimuths of the final frozen rule.
    pub rule_azimuth: usize,
    /// How often the checks at the design itself refined or re-centred the
    /// rule.
    pub refinements: usize,
    /// Why it stopped.
    pub stop: StopReason,
    /// Iterations.
    pub iterations: usize,
    /// Largest relative violation of a nonlinear constraint at the result,
    /// on the final rule and with the conditioning sample about the result's
    /// own centre (the larger).
    pub violation: f64,
    /// Every nonlinear constraint's margin at the result.
    pub margins: Vec<Margin>,
    /// Active bounds and constraints with multipliers.
    pub active: Vec<Active>,
    /// KKT residuals (of the smooth problem).
    pub kkt: Kkt,
    /// The nonsmooth stationarity measure at the result (at `ε_min` unless
    /// the stop certified it at that radius already).
    pub stationarity: Stationarity,
    /// Subproblems that clarabel reported only `AlmostSolved`.
    pub almost_solved: usize,
    /// The start whose volume dominated this one's, when it was stopped
    /// early for it ([`StopReason::Dominated`]).
    pub dominated_by: Option<usize>,
    /// The run's final state, to warm-start a run nearby
    /// ([`super::scp::Scp::start_warm`]; not reported).
    #[serde(skip)]
    pub warm: Option<WarmStart>,
    /// History.
    pub history: Vec<Iteration>,
}

/// The state a local run ends in, from which a run nearby starts warm
/// ([`super::scp::Scp::start_warm`]): the BFGS metric, the smooth and
/// bundle trust radii, the phase, the sampling radius, the bundle's
/// proximity weight and the size of the final frozen rule.
#[derive(Debug, Clone, PartialEq)]
pub struct WarmStart {
    /// The BFGS metric (scaled variables).
    pub metric: nalgebra::DMatrix<f64>,
    /// The smooth trust radius.
    pub radius: f64,
    /// Whether the run ended in the nonsmooth (bundle) phase.
    pub kink: bool,
    /// The sampling radius it ended at.
    pub eps: f64,
    /// The bundle trust radius.
    pub bradius: f64,
    /// The bundle's proximity weight.
    pub prox: f64,
    /// Polar panels of the final frozen rule.
    pub panels: usize,
    /// Azimuths of the final frozen rule.
    pub azimuth: usize,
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
