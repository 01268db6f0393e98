//! Sequential convex programming with a trust region (issue 9): maximise the
//! workspace volume over the design variables subject to bounds, linear
//! constraints and the nonlinear constraints (`joint_gap`,
//! `min_inverse_condition`), each iterate's subproblem a second-order-cone
//! program solved by clarabel.
//!
//! # The subproblem
//!
//! In scaled variables `s = (x − lo)/(hi − lo) ∈ [0, 1]ⁿ` at the iterate
//! `s_k`, with `f = −V/V₀` (`V₀` the start volume), its gradient `g` (the
//! shape derivative, [`crate::workspace::gradient`]), a BFGS matrix `B`
//! (Powell-damped, so it stays positive definite), and the nonlinear
//! constraints written `c_j(s) ≥ 0` (relative margins: `value/min − 1`):
//!
//! ```text
//! minimise    gᵀd + ½ dᵀBd + ρ Σ σ_j
//! subject to  c_j + ∇c_jᵀd + σ_j ≥ 0,  σ_j ≥ 0       (elastic, always feasible)
//!             0 ≤ s_k + d ≤ 1                          (bounds)
//!             aᵀ(x_k + W d) ≤ max                      (linear constraints)
//!             ‖d‖ ≤ Δ                                  (trust region, a second-order cone)
//! ```
//!
//! The step is accepted when the actual reduction of the exact penalty
//! merit `φ = f + ρ Σ max(0, −c_j)` is at least 10 % of the predicted one;
//! the trust radius grows after good steps that reach it and shrinks after
//! poor or rejected ones. The trust region is what copes with the kinks of
//! the volume (where the binding constraint changes): no step is taken
//! outside the region where the model was just confirmed.
//!
//! The volume of one iteration is evaluated on a frozen rule (fixed ray
//! centre, uniform panels), so that the trial and the current design are
//! compared on the same nodes; the rule's centre is renewed at each accepted
//! iterate.
//!
//! The gradients of the nonlinear constraints are central differences of
//! their closed-form values (joint distances of eq. (2.1); the inverse
//! condition number at a fixed set of poses): both are cheap, quadrature-free
//! functions of the design, so the differences are accurate.
//!
//! # Stopping
//!
//! On the first-order conditions: the subproblem's step is below
//! `step_tolerance` with the trust region inactive and no constraint
//! violated (then `d = 0` solves the linearised problem and its multipliers
//! are the KKT multipliers), or the predicted gain is below
//! `gain_tolerance`.
//!
//! # Kinks
//!
//! Where the smooth trust radius falls below the sampling radius `ε` (the
//! model keeps failing: the volume has a kink, e.g. on the ridge
//! `tilt_b = tilt_p`), the run switches to gradient sampling (Burke, Lewis &
//! Overton 2005, [`super::stationarity`]) with bundle steps: the
//! subproblem's linear term `gᵀd` becomes `τ ≥ g_jᵀd − α_j` over the
//! gradients `g_j` sampled in the ε-ball, earlier bundle points and rejected
//! trials (null steps), `α_j` their linearisation errors (absolute values,
//! as in Lukšan & Vlček's variable-metric bundle method for nonconvex
//! functions), with the same constraints, BFGS metric, SOC trust region and
//! acceptance test. When the min-norm measure at `ε` is below its
//! tolerance, `ε` shrinks by 10 down to `ε_min`; below the tolerance at
//! `ε_min` the run stops `nonsmooth_stationary` (converged, with the
//! measure). Otherwise the trust region collapsing (`trust_region_collapsed`,
//! with the measure stated) or the iteration limit stops it, and the status
//! says so.

use super::problem::DesignProblem;
use super::stationarity::{ball_samples, min_norm_element, Stationarity};
use crate::input::FileError;
use crate::model::{condition_number, ConventionalModel, KinematicModel};
use crate::platform::Platform;
use crate::pose::Pose;
use crate::workspace::design::Design;
use crate::workspace::gradient::{volume_gradient, FrozenRule};
use crate::workspace::line::{IntervalSet, LineOptions};
use crate::workspace::set::{frames, set_on_line};
use crate::workspace::{find_centre, WorkspaceError};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector, Vector3};
use rayon::prelude::*;
use serde::Serialize;

/// Errors of design optimisation.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DesignError {
    /// A bad problem or platform file.
    #[error(transparent)]
    File(#[from] FileError),
    /// A workspace computation failed.
    #[error(transparent)]
    Workspace(#[from] WorkspaceError),
    /// An option is out of range.
    #[error("design option `{field}`: {message}")]
    InvalidOption {
        field: &'static str,
        message: String,
    },
    /// The start design has an empty workspace: there is no volume to grow.
    #[error("the start design {which} has an empty workspace (volume 0): no gradient to follow")]
    EmptyStart { which: String },
    /// clarabel did not solve a subproblem.
    #[error("the convex subproblem at iteration {iteration} of start {start} was not solved: clarabel status {status}")]
    Subproblem {
        start: usize,
        iteration: usize,
        status: String,
    },
}

/// Options of [`optimise`], plain data with defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScpOptions {
    /// Iterations per start.
    pub max_iterations: usize,
    /// Initial trust radius (scaled variables, the box is `[0, 1]ⁿ`).
    pub initial_radius: f64,
    /// The trust region has collapsed below this radius.
    pub min_radius: f64,
    /// First-order test on the step length (scaled).
    pub step_tolerance: f64,
    /// First-order test on the predicted relative gain.
    pub gain_tolerance: f64,
    /// Penalty `ρ` of constraint violation in the merit (relative units).
    pub penalty: f64,
    /// Uniform polar panels of the frozen rule.
    pub panels: usize,
    /// Azimuths of the frozen rule.
    pub azimuth: usize,
    /// clarabel's iteration limit per subproblem.
    pub subproblem_max_iter: u32,
    /// Initial gradient-sampling radius `ε₀` (scaled): the smooth trust
    /// region shrinking below it starts the nonsmooth (bundle) phase.
    pub sampling_radius: f64,
    /// Final sampling radius `ε_min` (scaled): the nonsmooth stop certifies
    /// stationarity at this radius.
    pub min_sampling_radius: f64,
    /// Points sampled in the ε-ball besides the iterate (`m ≥ n + 1`);
    /// 0 means `2n`.
    pub samples: usize,
    /// Tolerance on the nonsmooth stationarity measure `‖d*‖₂` (scaled
    /// variables, relative volume).
    pub stationarity_tolerance: f64,
}

impl Default for ScpOptions {
    fn default() -> Self {
        ScpOptions {
            max_iterations: 40,
            initial_radius: 0.15,
            min_radius: 1e-5,
            step_tolerance: 1e-4,
            gain_tolerance: 1e-7,
            penalty: 10.0,
            panels: 2,
            azimuth: 24,
            subproblem_max_iter: 200,
            sampling_radius: 1e-2,
            min_sampling_radius: 1e-4,
            samples: 0,
            stationarity_tolerance: 2e-3,
        }
    }
}

impl ScpOptions {
    /// Check every option.
    pub fn validate(&self) -> Result<(), DesignError> {
        let bad = |field: &'static str, message: String| {
            Err(DesignError::InvalidOption { field, message })
        };
        if !(1..=1000).contains(&self.max_iterations) {
            return bad(
                "max_iterations",
                format!("must be in 1..=1000 (got {})", self.max_iterations),
            );
        }
        if !(self.initial_radius > 0.0 && self.initial_radius <= 2.0) {
            return bad(
                "initial_radius",
                format!("must be in (0, 2] (got {})", self.initial_radius),
            );
        }
        if !(self.min_radius > 0.0 && self.min_radius < self.initial_radius) {
            return bad(
                "min_radius",
                format!("must be in (0, initial_radius) (got {})", self.min_radius),
            );
        }
        if !(self.step_tolerance > 0.0 && self.gain_tolerance > 0.0 && self.penalty > 0.0) {
            return bad(
                "step_tolerance",
                "tolerances and penalty must be > 0".into(),
            );
        }
        if self.subproblem_max_iter == 0 {
            return bad("subproblem_max_iter", "must be >= 1".into());
        }
        if !(self.sampling_radius > 0.0 && self.sampling_radius <= 0.5) {
            return bad(
                "sampling_radius",
                format!("must be in (0, 0.5] (got {})", self.sampling_radius),
            );
        }
        if !(self.min_sampling_radius > 0.0 && self.min_sampling_radius <= self.sampling_radius) {
            return bad(
                "min_sampling_radius",
                format!(
                    "must be in (0, sampling_radius] (got {})",
                    self.min_sampling_radius
                ),
            );
        }
        if self.samples > 1000 {
            return bad(
                "samples",
                format!("must be at most 1000 (got {})", self.samples),
            );
        }
        if !(self.stationarity_tolerance > 0.0 && self.stationarity_tolerance.is_finite()) {
            return bad(
                "stationarity_tolerance",
                format!("must be > 0 (got {})", self.stationarity_tolerance),
            );
        }
        Ok(())
    }
}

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

/// One evaluation of the design functions at a point.
struct Eval {
    volume: f64,
    /// `∂V/∂s` (scaled).
    grad: Vec<f64>,
    /// Nonlinear constraint margins `c_j ≥ 0` and their names.
    cons: Vec<f64>,
    cons_grad: Vec<Vec<f64>>,
}

/// The problem as the optimiser sees it.
pub struct Scp<'a> {
    problem: &'a DesignProblem,
    opts: ScpOptions,
    line: LineOptions,
    lo: Vec<f64>,
    w: Vec<f64>,
}

/// Names of the nonlinear constraints of a problem, in order.
pub fn constraint_names(p: &DesignProblem) -> Vec<String> {
    let mut out = Vec::new();
    if p.joint_gap.is_some() {
        for s in ["base 1-2", "base 6-1", "plate 1-2", "plate 6-1"] {
            out.push(format!("joint_gap ({s})"));
        }
    }
    if p.min_inverse_condition.is_some() {
        for k in 0..CONDITION_SAMPLE * p.objective.rotations.len() {
            out.push(format!("min_inverse_condition (pose {})", k + 1));
        }
    }
    out
}

/// Poses of the conditioning sample: for each orientation of the set, the
/// ray centre and the points half-way from it to the first boundary along
/// the 6 axis and 8 diagonal directions (the centre itself where a ray
/// starts outside the workspace), so the sample has a fixed size (15 per
/// orientation) and moves smoothly with the design.
pub const CONDITION_SAMPLE: usize = 15;

/// The inverse condition number of the manipulator Jacobian (as `ik`
/// reports it: rotations scaled by the plate radius) at every pose of the
/// conditioning sample (see [`CONDITION_SAMPLE`]); 0 at a singular pose.
/// Each pose is its own constraint of the optimiser (`≥ min`), so that the
/// minimum over the sample, which has kinks, is never differentiated.
pub fn inverse_conditions(
    platform: &Platform,
    set: &crate::workspace::OrientationSet,
    centre: &Vector3<f64>,
    line: &LineOptions,
) -> Vec<f64> {
    let n = CONDITION_SAMPLE * set.rotations.len();
    let Ok(fr) = frames(platform, set) else {
        return vec![0.0; n];
    };
    let model = ConventionalModel::new(platform);
    let scale = platform.plate_radius();
    let t_max = 4.0 * platform.limits().l_max;
    let mut dirs: Vec<Vector3<f64>> = Vec::new();
    for k in 0..3 {
        for s in [-1.0, 1.0] {
            let mut v = Vector3::zeros();
            v[k] = s;
            dirs.push(v);
        }
    }
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                dirs.push(Vector3::new(sx, sy, sz).normalize());
            }
        }
    }
    let mut set_k = IntervalSet::empty();
    let mut points = vec![*centre];
    for u in &dirs {
        set_on_line(&fr, set.mode, centre, u, 0.0, t_max, line, &mut set_k);
        if set_k.is_empty() || set_k.get(0).0.t > 1e-12 {
            points.push(*centre);
        } else {
            points.push(centre + u * (0.5 * set_k.get(0).1.t));
        }
    }
    let mut out = Vec::with_capacity(n);
    for r in &set.rotations {
        for q in &points {
            let pose = Pose::new(*q, *r);
            let ic = match model.readings_jacobian(&pose) {
                Ok(j) => {
                    let c = condition_number(&j, scale);
                    if c.is_finite() {
                        1.0 / c
                    } else {
                        0.0
                    }
                }
                Err(_) => 0.0,
            };
            out.push(ic);
        }
    }
    out
}

/// The smallest inverse condition number over the conditioning sample.
pub fn min_inverse_condition(
    platform: &Platform,
    set: &crate::workspace::OrientationSet,
    centre: &Vector3<f64>,
    line: &LineOptions,
) -> f64 {
    inverse_conditions(platform, set, centre, line)
        .into_iter()
        .fold(f64::INFINITY, f64::min)
}

impl<'a> Scp<'a> {
    /// The optimiser of `problem`.
    pub fn new(problem: &'a DesignProblem, opts: ScpOptions) -> Result<Self, DesignError> {
        opts.validate()?;
        let n = problem.variables.len();
        if opts.samples != 0 && opts.samples < n + 1 {
            return Err(DesignError::InvalidOption {
                field: "samples",
                message: format!(
                    "gradient sampling needs at least n + 1 = {} points (got {})",
                    n + 1,
                    opts.samples
                ),
            });
        }
        let lo = problem.variables.iter().map(|v| v.min).collect();
        let w = problem.variables.iter().map(|v| v.max - v.min).collect();
        Ok(Scp {
            problem,
            opts,
            line: LineOptions::default(),
            lo,
            w,
        })
    }

    fn n(&self) -> usize {
        self.problem.variables.len()
    }

    /// File values of the free variables at scaled `s`.
    pub fn unscale(&self, s: &[f64]) -> Vec<f64> {
        s.iter()
            .zip(&self.lo)
            .zip(&self.w)
            .map(|((s, l), w)| l + w * s)
            .collect()
    }

    fn scale(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(&self.lo)
            .zip(&self.w)
            .map(|((x, l), w)| (x - l) / w)
            .collect()
    }

    /// The design at scaled `s`.
    pub fn design(&self, s: &[f64]) -> Design {
        let vars: Vec<_> = self.problem.variables.iter().map(|v| v.var).collect();
        self.problem.start.with_values(&vars, &self.unscale(s))
    }

    /// A frozen rule centred in the workspace of the design at `s`.
    fn rule(&self, s: &[f64]) -> Result<Option<FrozenRule>, DesignError> {
        let p = self.design(s).platform().map_err(FileError::from)?;
        let fr = frames(&p, &self.problem.objective)?;
        let c = find_centre(&fr, self.problem.objective.mode, 12, &self.line);
        Ok(c.map(|centre| FrozenRule {
            centre,
            panels: self.opts.panels,
            azimuth: self.opts.azimuth,
        }))
    }

    fn constraints(&self, s: &[f64], rule: &FrozenRule) -> Vec<f64> {
        let p = &self.problem;
        let d = self.design(s);
        let mut out = Vec::new();
        if let Some(g) = p.joint_gap {
            for x in d.joint_distances() {
                out.push(x / g - 1.0);
            }
        }
        if let Some(m) = p.min_inverse_condition {
            let ics = match d.platform() {
                Ok(pl) => inverse_conditions(&pl, &p.objective, &rule.centre, &self.line),
                Err(_) => vec![0.0; CONDITION_SAMPLE * p.objective.rotations.len()],
            };
            out.extend(ics.into_iter().map(|ic| ic / m - 1.0));
        }
        out
    }

    fn evaluate(&self, s: &[f64], rule: &FrozenRule, with_grad: bool) -> Result<Eval, DesignError> {
        let vars: Vec<_> = self.problem.variables.iter().map(|v| v.var).collect();
        let design = self.design(s);
        let (volume, grad) = if with_grad {
            let g = volume_gradient(&design, &vars, &self.problem.objective, rule, &self.line)?;
            (
                g.volume,
                g.gradient.iter().zip(&self.w).map(|(g, w)| g * w).collect(),
            )
        } else {
            let p = design.platform().map_err(FileError::from)?;
            (
                crate::workspace::gradient::fixed_node_volume(
                    &p,
                    &self.problem.objective,
                    rule,
                    &self.line,
                )?,
                Vec::new(),
            )
        };
        let cons = self.constraints(s, rule);
        let mut cons_grad = vec![vec![0.0; s.len()]; cons.len()];
        if with_grad && !cons.is_empty() {
            let h = 1e-6;
            for i in 0..s.len() {
                let mut sp = s.to_vec();
                let mut sm = s.to_vec();
                sp[i] += h;
                sm[i] -= h;
                let (cp, cm) = (self.constraints(&sp, rule), self.constraints(&sm, rule));
                for j in 0..cons.len() {
                    cons_grad[j][i] = (cp[j] - cm[j]) / (2.0 * h);
                }
            }
        }
        Ok(Eval {
            volume,
            grad,
            cons,
            cons_grad,
        })
    }

    fn violation(c: &[f64]) -> f64 {
        c.iter().map(|c| (-c).max(0.0)).fold(0.0, f64::max)
    }

    /// Solve the subproblem; returns `(d, σ, z, rows)` with the duals `z`
    /// of the nonnegative rows (`h_i(d) ≤ 0` with `h = A d − b`).
    #[allow(clippy::type_complexity, clippy::too_many_arguments)]
    fn subproblem(
        &self,
        s: &[f64],
        e: &Eval,
        v0: f64,
        b: &DMatrix<f64>,
        radius: f64,
        pieces: Option<&[(Vec<f64>, f64)]>,
        start: usize,
        iteration: usize,
        almost: &mut usize,
    ) -> Result<Sub, DesignError> {
        let n = self.n();
        let m = e.cons.len();
        // the bundle step has one more variable, τ (the model's linear part)
        let nv = n + m + usize::from(pieces.is_some());
        // objective: g_f = −∇V/V0 (scaled), P = B (upper triangle), ρ on σ
        let mut pi = Vec::new();
        let mut pj = Vec::new();
        let mut pv = Vec::new();
        for j in 0..n {
            for i in 0..=j {
                let x = b[(i, j)];
                if x != 0.0 {
                    pi.push(i);
                    pj.push(j);
                    pv.push(x);
                }
            }
        }
        let pm = CscMatrix::new_from_triplets(nv, nv, pi, pj, pv);
        let mut q = vec![0.0; nv];
        if pieces.is_some() {
            q[n + m] = 1.0;
        } else {
            for (qi, g) in q.iter_mut().zip(&e.grad) {
                *qi = -g / v0;
            }
        }
        for j in 0..m {
            q[n + j] = self.opts.penalty;
        }
        // rows: (A d ≤ b), then the SOC
        let mut rows: Vec<(Vec<f64>, f64, RowKind)> = Vec::new();
        // bundle pieces: g_j·d − τ ≤ α_j (τ ≥ every cutting plane, α_j
        // the linearisation error of piece j at the iterate)
        for (g, alpha) in pieces.unwrap_or(&[]) {
            let mut a = vec![0.0; nv];
            a[..n].copy_from_slice(&g[..n]);
            a[n + m] = -1.0;
            rows.push((a, *alpha, RowKind::Piece));
        }
        for j in 0..m {
            let mut a = vec![0.0; nv];
            for (ai, g) in a.iter_mut().zip(&e.cons_grad[j][..n]) {
                *ai = -g;
            }
            a[n + j] = -1.0;
            rows.push((a, e.cons[j], RowKind::Nonlinear(j)));
        }
        for j in 0..m {
            let mut a = vec![0.0; nv];
            a[n + j] = -1.0;
            rows.push((a, 0.0, RowKind::Slack));
        }
        for i in 0..n {
            let mut a = vec![0.0; nv];
            a[i] = 1.0;
            rows.push((a.clone(), 1.0 - s[i], RowKind::Upper(i)));
            a[i] = -1.0;
            rows.push((a, s[i], RowKind::Lower(i)));
        }
        let x = self.unscale(s);
        for (k, l) in self.problem.linear.iter().enumerate() {
            let mut a = vec![0.0; nv];
            let mut ax = 0.0;
            for i in 0..n {
                a[i] = l.coefficients[i] * self.w[i];
                ax += l.coefficients[i] * x[i];
            }
            rows.push((a, l.max - ax, RowKind::Linear(k)));
        }
        let nn = rows.len();
        let (mut ai, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
        let mut bvec = Vec::with_capacity(nn + n + 1);
        for (r, (a, bb, _)) in rows.iter().enumerate() {
            for (c, &x) in a.iter().enumerate() {
                if x != 0.0 {
                    ai.push(r);
                    aj.push(c);
                    av.push(x);
                }
            }
            bvec.push(*bb);
        }
        // SOC: s0 = Δ ≥ ‖d‖: rows (0; −I) d + s = (Δ; 0)
        bvec.push(radius);
        for i in 0..n {
            ai.push(nn + 1 + i);
            aj.push(i);
            av.push(-1.0);
            bvec.push(0.0);
        }
        let am = CscMatrix::new_from_triplets(nn + 1 + n, nv, ai, aj, av);
        let cones = [
            SupportedConeT::NonnegativeConeT(nn),
            SupportedConeT::SecondOrderConeT(n + 1),
        ];
        let settings = DefaultSettings {
            verbose: false,
            max_iter: self.opts.subproblem_max_iter,
            ..DefaultSettings::default()
        };
        let fail = |status: String| DesignError::Subproblem {
            start,
            iteration,
            status,
        };
        let mut solver = DefaultSolver::new(&pm, &q, &am, &bvec, &cones, settings)
            .map_err(|e| fail(format!("setup failed: {e}")))?;
        solver.solve();
        let sol = &solver.solution;
        match sol.status {
            SolverStatus::Solved => {}
            SolverStatus::AlmostSolved => *almost += 1,
            other => return Err(fail(format!("{other:?}"))),
        }
        if !sol.x.iter().all(|v| v.is_finite()) {
            return Err(fail("non-finite solution".into()));
        }
        let d = sol.x[..n].to_vec();
        let sigma = sol.x[n..n + m].to_vec();
        let tau = if pieces.is_some() { sol.x[n + m] } else { 0.0 };
        let z = sol.z[..nn].to_vec();
        Ok(Sub {
            d,
            sigma,
            z,
            rows,
            tr_dual: sol.z[nn],
            tau,
        })
    }

    /// The nonsmooth stationarity measure at the design with free-variable
    /// values `x` (file units) and sampling radius `eps` (scaled), on a
    /// frozen rule centred in its workspace, in relative volume
    /// `f = −V/V(x)`; `seed` draws the sample. For checks and studies: the
    /// optimiser computes the same measure at its iterates.
    pub fn stationarity_at(
        &self,
        x: &[f64],
        eps: f64,
        seed: u64,
    ) -> Result<Stationarity, DesignError> {
        if x.len() != self.n() || x.iter().any(|v| !v.is_finite()) {
            return Err(DesignError::InvalidOption {
                field: "x",
                message: format!("{} finite values expected", self.n()),
            });
        }
        if !(eps > 0.0 && eps <= 0.5) {
            return Err(DesignError::InvalidOption {
                field: "eps",
                message: format!("must be in (0, 0.5] (got {eps})"),
            });
        }
        let s: Vec<f64> = self.scale(x).iter().map(|v| v.clamp(0.0, 1.0)).collect();
        let Some(rule) = self.rule(&s)? else {
            return Err(DesignError::EmptyStart {
                which: fmt_x(&self.problem.variables, x),
            });
        };
        let e = self.evaluate(&s, &rule, true)?;
        if e.volume <= 0.0 {
            return Err(DesignError::EmptyStart {
                which: fmt_x(&self.problem.variables, x),
            });
        }
        Ok(self
            .sampled(&s, &e, &rule, e.volume, eps, seed, &[], 0, 0)?
            .0)
    }

    /// The seed of the gradient sample of iteration `k` of start `start`.
    fn sample_seed(&self, start: usize, k: usize) -> u64 {
        self.problem
            .solver
            .seed
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(((start as u64) << 32) | k as u64)
    }

    /// The gradient sample at `s` with radius `eps`: the gradients of
    /// `f = −V/V₀` (scaled) at `s` and at the sampled points (same frozen
    /// rule), and the nonsmooth stationarity measure with the ε-active
    /// constraints' cone ([`super::stationarity`]). A constraint is ε-active
    /// when its linearisation reaches zero inside the ε-ball
    /// (`c_j ≤ ε‖∇c_j‖`, a bound within `ε`, a linear constraint's slack
    /// within `ε‖a‖`).
    #[allow(clippy::too_many_arguments)]
    fn sampled(
        &self,
        s: &[f64],
        e: &Eval,
        rule: &FrozenRule,
        v0: f64,
        eps: f64,
        seed: u64,
        extra: &[BundlePoint],
        start: usize,
        iteration: usize,
    ) -> Result<(Stationarity, Vec<BundlePoint>), DesignError> {
        let n = self.n();
        let m = if self.opts.samples == 0 {
            2 * n
        } else {
            self.opts.samples
        };
        let vars: Vec<_> = self.problem.variables.iter().map(|v| v.var).collect();
        let pts: Vec<Vec<f64>> = ball_samples(s, eps, m, seed)
            .into_iter()
            .filter(|p| self.design(p).platform().is_ok())
            .collect();
        let others: Vec<Result<BundlePoint, DesignError>> = pts
            .par_iter()
            .map(|p| {
                let g = volume_gradient(
                    &self.design(p),
                    &vars,
                    &self.problem.objective,
                    rule,
                    &self.line,
                )?;
                Ok(BundlePoint {
                    y: p.clone(),
                    f: -g.volume / v0,
                    g: g.gradient
                        .iter()
                        .zip(&self.w)
                        .map(|(g, w)| -g * w / v0)
                        .collect(),
                })
            })
            .collect();
        let mut sample = vec![BundlePoint {
            y: s.to_vec(),
            f: -e.volume / v0,
            g: e.grad.iter().map(|g| -g / v0).collect(),
        }];
        for g in others {
            sample.push(g?);
        }
        // earlier bundle points inside the ball are points of it too
        let inside: Vec<&BundlePoint> = extra
            .iter()
            .filter(|p| dist(&p.y, s) <= eps && dist(&p.y, s) > 0.0)
            .collect();
        let grads: Vec<Vec<f64>> = sample
            .iter()
            .chain(inside.iter().copied())
            .map(|p| p.g.clone())
            .collect();
        let mut normals = Vec::new();
        let mut kinds = Vec::new();
        for (j, (c, g)) in e.cons.iter().zip(&e.cons_grad).enumerate() {
            let gn = g.iter().map(|x| x * x).sum::<f64>().sqrt();
            if *c <= eps * gn + 1e-9 {
                normals.push(g.iter().map(|x| -x).collect::<Vec<f64>>());
                kinds.push(RowKind::Nonlinear(j));
            }
        }
        for (i, &si) in s.iter().enumerate() {
            let mut a = vec![0.0; n];
            if si <= eps {
                a[i] = -1.0;
                normals.push(a.clone());
                kinds.push(RowKind::Lower(i));
            }
            if si >= 1.0 - eps {
                a[i] = 1.0;
                normals.push(a);
                kinds.push(RowKind::Upper(i));
            }
        }
        let x = self.unscale(s);
        for (k, l) in self.problem.linear.iter().enumerate() {
            let a: Vec<f64> = (0..n).map(|i| l.coefficients[i] * self.w[i]).collect();
            let slack = l.max - (0..n).map(|i| l.coefficients[i] * x[i]).sum::<f64>();
            let an = a.iter().map(|x| x * x).sum::<f64>().sqrt();
            if slack <= eps * an + 1e-12 {
                normals.push(a);
                kinds.push(RowKind::Linear(k));
            }
        }
        let mn = min_norm_element(&grads, &normals).map_err(|err| DesignError::Subproblem {
            start,
            iteration,
            status: err.to_string(),
        })?;
        let names = constraint_names(self.problem);
        let mut active = Vec::new();
        for (kind, &mu) in kinds.iter().zip(&mn.multipliers) {
            if mu > 1e-7 {
                self.push_active(&mut active, *kind, mu, v0, &names);
            }
        }
        let tol = self.opts.stationarity_tolerance;
        let points = sample
            .iter()
            .chain(inside.iter().copied())
            .map(|p| self.unscale(&p.y))
            .collect();
        Ok((
            Stationarity {
                epsilon: eps,
                measure: mn.measure,
                tolerance: tol,
                stationary: mn.measure <= tol,
                samples: grads.len() - 1,
                points,
                weights: mn.weights,
                active,
            },
            sample,
        ))
    }

    /// The design's fixed-node evaluation at accepted `st` (trial `t`), with
    /// the rule renewed only when the workspace's centre has moved by more
    /// than 5 % of Lmax: every renewal changes the fixed-node objective by
    /// its quadrature error, which near the optimum is larger than the gains
    /// left.
    /// Returns whether the rule was renewed.
    fn accept(
        &self,
        st: &[f64],
        t: Eval,
        rule: &mut FrozenRule,
    ) -> Result<(Eval, bool), DesignError> {
        let renewed = self.rule(st)?.filter(|r| {
            (r.centre - rule.centre).norm() > 0.05 * self.problem.platform.limits().l_max
        });
        Ok(match renewed {
            Some(r) => {
                *rule = r;
                (self.evaluate(st, rule, true)?, true)
            }
            None => (t, false),
        })
    }

    /// One local run from scaled start `s0`.
    ///
    /// Smooth phase: the trust-region SQP step with the BFGS model. When its
    /// trust radius falls below the sampling radius `ε` (the smooth model
    /// keeps failing: a kink), the run switches to the nonsmooth phase for
    /// good: at each iterate it samples the gradients in the ε-ball
    /// (gradient sampling, Burke–Lewis–Overton 2005) and
    /// - if the min-norm measure is below its tolerance, shrinks `ε` by 10
    ///   (down to `ε_min`; at `ε_min` the run stops `nonsmooth_stationary`);
    /// - otherwise takes a bundle step: the subproblem with the cutting-plane
    ///   model `max_j g_jᵀd` of the sampled gradients (the kink's pieces, a
    ///   variable-metric bundle step in the BFGS metric of the smooth phase,
    ///   cf. Lukšan & Vlček 1998) in place of `gᵀd`, under the same
    ///   linearised constraints and SOC trust region, accepted by actual vs
    ///   predicted merit reduction like the smooth step.
    pub fn local(
        &self,
        start_index: usize,
        s0: &[f64],
        mut on_iter: impl FnMut(&Iteration),
    ) -> Result<LocalOptimum, DesignError> {
        let n = self.n();
        let o = self.opts;
        let mut s = s0.to_vec();
        let Some(mut rule) = self.rule(&s)? else {
            return Err(DesignError::EmptyStart {
                which: format!(
                    "{} (start {start_index})",
                    fmt_x(&self.problem.variables, &self.unscale(&s))
                ),
            });
        };
        let mut e = self.evaluate(&s, &rule, true)?;
        if e.volume <= 0.0 {
            return Err(DesignError::EmptyStart {
                which: format!(
                    "{} (start {start_index})",
                    fmt_x(&self.problem.variables, &self.unscale(&s))
                ),
            });
        }
        let v0 = e.volume;
        let start_volume = e.volume;
        let mut b = DMatrix::<f64>::identity(n, n);
        let mut radius = o.initial_radius;
        let mut history = Vec::new();
        let mut almost = 0;
        let mut stop = StopReason::MaxIterations;
        let rho = o.penalty;
        let merit =
            |e: &Eval| -e.volume / v0 + rho * e.cons.iter().map(|c| (-c).max(0.0)).sum::<f64>();
        let mut last_sub = None;
        let mut iterations = 0;
        // nonsmooth phase: sampling radius, bundle trust radius, certificate
        let mut eps = o.sampling_radius;
        let mut kink = false;
        let mut bradius = eps;
        let mut certificate: Option<Stationarity> = None;
        let mut bundle: Vec<BundlePoint> = Vec::new();
        for k in 1..=o.max_iterations {
            iterations = k;
            let viol = Self::violation(&e.cons);
            let mut measure = None;
            let mut step = StepKind::Smooth;
            let pieces = if kink {
                let (st, sample) = self.sampled(
                    &s,
                    &e,
                    &rule,
                    v0,
                    eps,
                    self.sample_seed(start_index, k),
                    &bundle,
                    start_index,
                    k,
                )?;
                bundle.extend(sample);
                measure = Some(st.measure);
                if st.stationary && viol <= 1e-9 {
                    let last = eps <= o.min_sampling_radius * (1.0 + 1e-9);
                    if !last {
                        eps = (0.1 * eps).max(o.min_sampling_radius);
                    }
                    let it = Iteration {
                        iteration: k,
                        volume: e.volume,
                        radius: bradius,
                        violation: viol,
                        ratio: 0.0,
                        accepted: false,
                        step: if last {
                            StepKind::Certify
                        } else {
                            StepKind::ShrinkEpsilon
                        },
                        epsilon: eps,
                        measure,
                    };
                    on_iter(&it);
                    history.push(it);
                    if last {
                        stop = StopReason::NonsmoothStationary;
                        certificate = Some(st);
                        break;
                    }
                    continue;
                }
                step = StepKind::Bundle;
                // cutting planes of every bundle point with their
                // linearisation errors at s (absolute values: f is not
                // convex; Lukšan & Vlček's subgradient locality measure)
                let fx = -e.volume / v0;
                Some(
                    bundle
                        .iter()
                        .map(|p| {
                            let lin: f64 =
                                p.g.iter()
                                    .zip(s.iter().zip(&p.y))
                                    .map(|(g, (a, b))| g * (a - b))
                                    .sum();
                            (p.g.clone(), (fx - p.f - lin).abs())
                        })
                        .collect::<Vec<_>>(),
                )
            } else {
                None
            };
            let tr = if kink { bradius } else { radius };
            let sub = self.subproblem(
                &s,
                &e,
                v0,
                &b,
                tr,
                pieces.as_deref(),
                start_index,
                k,
                &mut almost,
            )?;
            let dn = sub.d.iter().map(|x| x * x).sum::<f64>().sqrt();
            let lin_viol: f64 = e
                .cons
                .iter()
                .zip(&e.cons_grad)
                .map(|(c, g)| {
                    (-(c + g.iter().zip(&sub.d).map(|(a, b)| a * b).sum::<f64>())).max(0.0)
                })
                .sum();
            let dv = DVector::from_column_slice(&sub.d);
            let linear = if kink {
                sub.tau
            } else {
                -e.grad.iter().zip(&sub.d).map(|(g, d)| g * d).sum::<f64>() / v0
            };
            let model = linear + 0.5 * (dv.transpose() * &b * &dv)[(0, 0)];
            let pred = merit(&e) - (-e.volume / v0 + model + rho * lin_viol);
            if !kink {
                if dn <= o.step_tolerance && viol <= 1e-9 && dn < 0.5 * radius {
                    stop = StopReason::FirstOrderStep;
                    last_sub = Some(sub);
                    break;
                }
                if pred <= o.gain_tolerance && viol <= 1e-9 {
                    stop = StopReason::FirstOrderGain;
                    last_sub = Some(sub);
                    break;
                }
            }
            let st: Vec<f64> = s
                .iter()
                .zip(&sub.d)
                .map(|(a, b)| (a + b).clamp(0.0, 1.0))
                .collect();
            // a bundle model without predicted gain is a failed step (the
            // sample says no descent within the radius: shrink it)
            let trial = if pred <= 0.0 {
                None
            } else {
                match self.design(&st).platform() {
                    Ok(_) => Some(self.evaluate(&st, &rule, true)?),
                    Err(_) => None,
                }
            };
            let (ratio, accepted) = match &trial {
                Some(t) => {
                    let ared = merit(&e) - merit(t);
                    let r = if pred > 0.0 { ared / pred } else { -1.0 };
                    (r, r >= 0.1)
                }
                None => (-1.0, false),
            };
            if accepted {
                let t = trial.expect("accepted trials exist");
                if !kink {
                    // damped BFGS on f = −V/V0 (Powell): keeps B positive
                    // definite; the bundle phase keeps the smooth phase's
                    // metric (gradient differences across a kink are no
                    // curvature)
                    let sv = DVector::from_iterator(n, st.iter().zip(&s).map(|(a, b)| a - b));
                    let yv = DVector::from_iterator(
                        n,
                        t.grad.iter().zip(&e.grad).map(|(a, b)| -(a - b) / v0),
                    );
                    let bs = &b * &sv;
                    let sbs = sv.dot(&bs);
                    let sy = sv.dot(&yv);
                    if sbs > 1e-300 {
                        let theta = if sy >= 0.2 * sbs {
                            1.0
                        } else {
                            0.8 * sbs / (sbs - sy)
                        };
                        let r = &yv * theta + &bs * (1.0 - theta);
                        let sr = sv.dot(&r);
                        if sr > 1e-300 {
                            b = &b - (&bs * bs.transpose()) / sbs + (&r * r.transpose()) / sr;
                        }
                    }
                }
                let r = if kink { &mut bradius } else { &mut radius };
                if ratio > 0.75 && dn > 0.9 * *r {
                    *r = (2.0 * *r).min(1.0);
                } else if ratio < 0.25 {
                    *r *= 0.5;
                }
                if kink {
                    bundle.push(BundlePoint {
                        y: st.clone(),
                        f: -t.volume / v0,
                        g: t.grad.iter().map(|g| -g / v0).collect(),
                    });
                }
                let (ev, renewed) = self.accept(&st, t, &mut rule)?;
                e = ev;
                s = st;
                if renewed {
                    // another objective: the bundle's values no longer apply
                    bundle.clear();
                }
                bundle.retain(|p| dist(&p.y, &s) <= 0.25);
                if bundle.len() > BUNDLE_MAX {
                    bundle.drain(..bundle.len() - BUNDLE_MAX);
                }
            } else if kink {
                // a null step: the trial's gradient (the piece the model
                // missed) joins the bundle
                if let Some(t) = &trial {
                    bundle.push(BundlePoint {
                        y: st.clone(),
                        f: -t.volume / v0,
                        g: t.grad.iter().map(|g| -g / v0).collect(),
                    });
                }
                bradius = 0.5 * dn.min(bradius);
            } else {
                radius = 0.25 * dn.min(radius);
            }
            if !kink && radius < eps {
                // the smooth model keeps failing: a kink
                kink = true;
                bradius = eps;
            }
            let it = Iteration {
                iteration: k,
                volume: e.volume,
                radius: if kink && step == StepKind::Bundle {
                    bradius
                } else {
                    radius
                },
                violation: Self::violation(&e.cons),
                ratio,
                accepted,
                step,
                epsilon: eps,
                measure,
            };
            on_iter(&it);
            history.push(it);
            if (kink && bradius < o.min_radius) || radius < o.min_radius {
                stop = StopReason::TrustRegionCollapsed;
                break;
            }
        }
        let sub = match last_sub {
            Some(s) => s,
            None => self.subproblem(
                &s,
                &e,
                v0,
                &b,
                radius.max(o.min_radius),
                None,
                start_index,
                iterations + 1,
                &mut almost,
            )?,
        };
        let (mut active, kkt) = self.multipliers(&e, &sub, v0);
        let stationarity = match certificate {
            Some(c) => c,
            None => {
                self.sampled(
                    &s,
                    &e,
                    &rule,
                    v0,
                    o.min_sampling_radius,
                    self.sample_seed(start_index, iterations + 1),
                    &bundle,
                    start_index,
                    iterations + 1,
                )?
                .0
            }
        };
        if stop == StopReason::NonsmoothStationary {
            // the smooth subproblem's multipliers do not apply at a kink:
            // report the cone multipliers of the certificate
            active = stationarity.active.clone();
        }
        Ok(LocalOptimum {
            start_index,
            start: self.unscale(s0),
            x: self.unscale(&s),
            start_volume,
            volume: e.volume,
            stop,
            iterations,
            violation: Self::violation(&e.cons),
            active,
            kkt,
            stationarity,
            almost_solved: almost,
            history,
        })
    }

    fn multipliers(&self, e: &Eval, sub: &Sub, v0: f64) -> (Vec<Active>, Kkt) {
        let n = self.n();
        let names = constraint_names(self.problem);
        let mut active = Vec::new();
        // stationarity of the linearised problem at d = 0:
        // g_f + Σ z_i a_i (over the design part of each row)
        let mut r: Vec<f64> = (0..n).map(|i| -e.grad[i] / v0).collect();
        let mut comp: f64 = 0.0;
        let mut minz = f64::INFINITY;
        let zscale = sub.z.iter().fold(0.0f64, |m, z| m.max(z.abs())).max(1e-12);
        for ((a, b, kind), &z) in sub.rows.iter().zip(&sub.z) {
            if matches!(kind, RowKind::Slack | RowKind::Piece) {
                continue;
            }
            minz = minz.min(z);
            // the constraint value at d = 0: h = −b_row (A·0 − b)
            let h0 = -b;
            comp = comp.max((z * h0).abs());
            for i in 0..n {
                r[i] += z * a[i];
            }
            if z > 1e-6 * zscale.max(1.0) && z > 1e-7 {
                self.push_active(&mut active, *kind, z, v0, &names);
            }
        }
        let _ = sub.sigma.len();
        let kkt = Kkt {
            stationarity: r.iter().fold(0.0, |m, x| m.max(x.abs())),
            complementarity: comp,
            min_multiplier: if minz.is_finite() { minz } else { 0.0 },
        };
        if sub.tr_dual > 1e-6 {
            active.push(Active {
                name: "trust region (the result is not first-order optimal)".into(),
                multiplier: sub.tr_dual * v0,
            });
        }
        (active, kkt)
    }

    /// Add the multiplier `z` of the row `kind` (relative volume per unit of
    /// the scaled row) to `active`, in volume per unit relaxation of the
    /// bound or budget; every pose / pair of one nonlinear budget is relaxed
    /// together, so the family's multipliers add up.
    fn push_active(
        &self,
        active: &mut Vec<Active>,
        kind: RowKind,
        z: f64,
        v0: f64,
        names: &[String],
    ) {
        let vars = &self.problem.variables;
        let (name, mult) = match kind {
            RowKind::Upper(i) => (
                format!("{} <= {}", vars[i].var.name(), vars[i].max),
                z * v0 / self.w[i],
            ),
            RowKind::Lower(i) => (
                format!("{} >= {}", vars[i].var.name(), vars[i].min),
                z * v0 / self.w[i],
            ),
            RowKind::Linear(j) => (self.problem.linear[j].label.clone(), z * v0),
            RowKind::Nonlinear(j) => {
                let (family, min) = if names[j].starts_with("joint_gap") {
                    ("joint_gap", self.problem.joint_gap.unwrap_or(1.0))
                } else {
                    (
                        "min_inverse_condition",
                        self.problem.min_inverse_condition.unwrap_or(1.0),
                    )
                };
                let m = z * v0 / min;
                if let Some(a) = active.iter_mut().find(|a| a.name == family) {
                    a.multiplier += m;
                    return;
                }
                (family.to_string(), m)
            }
            RowKind::Slack | RowKind::Piece => return,
        };
        active.push(Active {
            name,
            multiplier: mult,
        });
    }
}

#[derive(Debug, Clone, Copy)]
enum RowKind {
    Nonlinear(usize),
    Slack,
    Upper(usize),
    Lower(usize),
    Linear(usize),
    /// A piece `g_j·d ≤ τ` of the bundle model.
    Piece,
}

/// A point of the bundle: scaled design `y`, `f(y) = −V(y)/V₀` on the
/// current frozen rule, and its gradient `g` (scaled).
#[derive(Debug, Clone)]
struct BundlePoint {
    y: Vec<f64>,
    f: f64,
    g: Vec<f64>,
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Most points a bundle keeps (the newest).
const BUNDLE_MAX: usize = 60;

struct Sub {
    d: Vec<f64>,
    sigma: Vec<f64>,
    z: Vec<f64>,
    rows: Vec<(Vec<f64>, f64, RowKind)>,
    tr_dual: f64,
    /// `τ`: the bundle model's linear part (0 for the smooth step).
    tau: f64,
}

fn fmt_x(vars: &[super::problem::VariableSpec], x: &[f64]) -> String {
    vars.iter()
        .zip(x)
        .map(|(v, x)| format!("{} = {x:.4}", v.var.name()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A small space-filling set of `k` scaled starts in `[0, 1]ⁿ` satisfying the
/// problem's linear constraints: the file's start first, then points of a
/// Halton sequence (bases 2, 3, 5, …) shifted by the seed, skipping those that
/// violate a linear constraint (at most 1,000 candidates).
pub fn starts(scp: &Scp, k: usize, seed: u64) -> Vec<Vec<f64>> {
    const PRIMES: [u64; 7] = [2, 3, 5, 7, 11, 13, 17];
    let p = scp.problem;
    let n = scp.n();
    let s0 = scp.scale(&p.variables.iter().map(|v| v.start).collect::<Vec<_>>());
    let mut out = vec![s0];
    let radical = |mut i: u64, b: u64| {
        let (mut f, mut r) = (1.0, 0.0);
        while i > 0 {
            f /= b as f64;
            r += f * (i % b) as f64;
            i /= b;
        }
        r
    };
    let shift: Vec<f64> = (0..n)
        .map(|j| {
            ((seed.wrapping_mul(2654435761).wrapping_add(j as u64 * 40503)) % 1000) as f64 / 1000.0
        })
        .collect();
    let mut i = 1u64;
    while out.len() < k && i < 1000 {
        let s: Vec<f64> = (0..n)
            .map(|j| (radical(i, PRIMES[j]) + shift[j]).fract() * 0.9 + 0.05)
            .collect();
        i += 1;
        let x = scp.unscale(&s);
        let ok = p.linear.iter().all(|l| {
            l.coefficients
                .iter()
                .zip(&x)
                .map(|(a, x)| a * x)
                .sum::<f64>()
                <= l.max
        });
        if ok && scp.design(&s).platform().is_ok() {
            out.push(s);
        }
    }
    out
}
