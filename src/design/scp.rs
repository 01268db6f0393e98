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
//! `gain_tolerance`. Otherwise the trust region collapsing or the iteration
//! limit stops it, and the status says so.

use super::problem::DesignProblem;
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
    /// The trust region collapsed (stalled, e.g. at a kink).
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
            StopReason::TrustRegionCollapsed => "trust_region_collapsed",
            StopReason::MaxIterations => "max_iterations",
        }
    }

    /// Whether this is a first-order stop.
    pub fn converged(self) -> bool {
        matches!(
            self,
            StopReason::FirstOrderStep | StopReason::FirstOrderGain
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
    /// KKT residuals.
    pub kkt: Kkt,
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
    #[allow(clippy::type_complexity)]
    fn subproblem(
        &self,
        s: &[f64],
        e: &Eval,
        v0: f64,
        b: &DMatrix<f64>,
        radius: f64,
        start: usize,
        iteration: usize,
        almost: &mut usize,
    ) -> Result<Sub, DesignError> {
        let n = self.n();
        let m = e.cons.len();
        let nv = n + m;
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
        for i in 0..n {
            q[i] = -e.grad[i] / v0;
        }
        for j in 0..m {
            q[n + j] = self.opts.penalty;
        }
        // rows: (A d ≤ b), then the SOC
        let mut rows: Vec<(Vec<f64>, f64, RowKind)> = Vec::new();
        for j in 0..m {
            let mut a = vec![0.0; nv];
            for i in 0..n {
                a[i] = -e.cons_grad[j][i];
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
        let sigma = sol.x[n..].to_vec();
        let z = sol.z[..nn].to_vec();
        Ok(Sub {
            d,
            sigma,
            z,
            rows,
            tr_dual: sol.z[nn],
        })
    }

    /// One local run from scaled start `s0`.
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
        for k in 1..=o.max_iterations {
            iterations = k;
            let sub = self.subproblem(&s, &e, v0, &b, radius, start_index, k, &mut almost)?;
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
            let model = -e.grad.iter().zip(&sub.d).map(|(g, d)| g * d).sum::<f64>() / v0
                + 0.5 * (dv.transpose() * &b * &dv)[(0, 0)];
            let pred = merit(&e) - (-e.volume / v0 + model + rho * lin_viol);
            let viol = Self::violation(&e.cons);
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
            let st: Vec<f64> = s
                .iter()
                .zip(&sub.d)
                .map(|(a, b)| (a + b).clamp(0.0, 1.0))
                .collect();
            let trial = match self.design(&st).platform() {
                Ok(_) => Some(self.evaluate(&st, &rule, true)?),
                Err(_) => None,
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
                // damped BFGS on f = −V/V0 (Powell): keeps B positive definite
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
                s = st;
                if ratio > 0.75 && dn > 0.9 * radius {
                    radius = (2.0 * radius).min(1.0);
                } else if ratio < 0.25 {
                    radius *= 0.5;
                }
                // renew the rule only when the workspace's centre has moved
                // by more than 5 % of Lmax: every renewal changes the
                // fixed-node objective by its quadrature error, which near
                // the optimum is larger than the gains left
                let renewed = self.rule(&s)?.filter(|r| {
                    (r.centre - rule.centre).norm() > 0.05 * self.problem.platform.limits().l_max
                });
                e = match renewed {
                    Some(r) => {
                        rule = r;
                        self.evaluate(&s, &rule, true)?
                    }
                    None => t,
                };
            } else {
                radius = 0.25 * dn.min(radius);
            }
            let it = Iteration {
                iteration: k,
                volume: e.volume,
                radius,
                violation: Self::violation(&e.cons),
                ratio,
                accepted,
            };
            on_iter(&it);
            history.push(it);
            if radius < o.min_radius {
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
                radius,
                start_index,
                iterations + 1,
                &mut almost,
            )?,
        };
        let (active, kkt) = self.multipliers(&e, &sub, v0);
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
            almost_solved: almost,
            history,
        })
    }

    fn multipliers(&self, e: &Eval, sub: &Sub, v0: f64) -> (Vec<Active>, Kkt) {
        let n = self.n();
        let vars = &self.problem.variables;
        let names = constraint_names(self.problem);
        let mut active = Vec::new();
        // stationarity of the linearised problem at d = 0:
        // g_f + Σ z_i a_i (over the design part of each row)
        let mut r: Vec<f64> = (0..n).map(|i| -e.grad[i] / v0).collect();
        let mut comp: f64 = 0.0;
        let mut minz = f64::INFINITY;
        let zscale = sub.z.iter().fold(0.0f64, |m, z| m.max(z.abs())).max(1e-12);
        for ((a, b, kind), &z) in sub.rows.iter().zip(&sub.z) {
            if matches!(kind, RowKind::Slack) {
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
                let (name, mult) = match kind {
                    RowKind::Upper(i) => (
                        format!("{} <= {}", vars[*i].var.name(), vars[*i].max),
                        z * v0 / self.w[*i],
                    ),
                    RowKind::Lower(i) => (
                        format!("{} >= {}", vars[*i].var.name(), vars[*i].min),
                        z * v0 / self.w[*i],
                    ),
                    RowKind::Linear(j) => (self.problem.linear[*j].label.clone(), z * v0),
                    RowKind::Nonlinear(j) => {
                        // every pose / pair of one budget is relaxed together:
                        // the family's multipliers add up
                        let (family, min) = if names[*j].starts_with("joint_gap") {
                            ("joint_gap", self.problem.joint_gap.unwrap_or(1.0))
                        } else {
                            (
                                "min_inverse_condition",
                                self.problem.min_inverse_condition.unwrap_or(1.0),
                            )
                        };
                        let m = z * v0 / min;
                        if let Some(a) = active.iter_mut().find(|a: &&mut Active| a.name == family)
                        {
                            a.multiplier += m;
                            continue;
                        }
                        (family.to_string(), m)
                    }
                    RowKind::Slack => unreachable!(),
                };
                active.push(Active {
                    name,
                    multiplier: mult,
                });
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
}

#[derive(Debug, Clone, Copy)]
enum RowKind {
    Nonlinear(usize),
    Slack,
    Upper(usize),
    Lower(usize),
    Linear(usize),
}

struct Sub {
    d: Vec<f64>,
    sigma: Vec<f64>,
    z: Vec<f64>,
    rows: Vec<(Vec<f64>, f64, RowKind)>,
    tr_dual: f64,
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
