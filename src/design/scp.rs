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
//! Where the smooth trust radius falls below the sampling radius `ε` the run
//! switches to the bundle (gradient-sampling) phase of `bundle.rs`.
//!
//! # Modules
//!
//! This file holds the problem as the optimiser sees it ([`Scp`]: the
//! scaled design, the frozen rule, the gradient sample and the subproblem
//! of an iterate); `scp/run.rs` the iteration as a state ([`LocalRun`], one
//! [`LocalRun::step`] per iteration, so a caller observes or stops a run
//! between steps) and its acceptance; `scp/run/finish.rs` the checks at the
//! design itself before a converged stop and the run's result. Below them,
//! with no import back up: the
//! leaf types `scaling.rs` ([`Scaling`]), `constraint.rs` (the typed
//! [`ConstraintId`]), `rows.rs` (the bound, linear and linearised rows, built
//! once per iterate), `evaluation.rs` (the design functions at a point),
//! `subproblem.rs` (the clarabel subproblem, a pure function of the
//! linearisation), `bundle.rs` (the gradient sample and cutting planes),
//! `starts.rs` (the multistart set), the options in `options.rs` and the
//! results in `outcome.rs`; their public items are re-exported here so the
//! paths `design::scp::…` keep working.

pub use super::conditioning::{inverse_conditions, min_inverse_condition, CONDITION_SAMPLE};
pub use super::constraint::{constraint_ids, constraint_names, ConstraintId, Family, JointPair};
pub use super::error::{DesignError, SubproblemStatus};
pub use super::options::ScpOptions;
pub use super::outcome::{
    Active, Binding, Iteration, Kkt, LocalOptimum, Margin, StepKind, StopReason, WarmStart,
};
pub use super::scaling::Scaling;
pub use super::starts::starts;

use super::bundle::{cutting_planes, prune, sample, BundlePoint, SampleError};
use super::evaluation::{Eval, Evaluator};
use super::problem::DesignProblem;
use super::rows::{box_and_linear_rows, nonlinear_rows, Row};
use super::stationarity::Stationarity;
use super::subproblem::{self, Linearisation, Model, Sub};
use crate::input::FileError;
use crate::workspace::design::Design;
use crate::workspace::gradient::FrozenRule;
use crate::workspace::{volume, VolumeResult, MAX_AZIMUTH};
use nalgebra::{DMatrix, DVector};

/// The problem as the optimiser sees it.
pub struct Scp<'a> {
    ev: Evaluator<'a>,
    opts: ScpOptions,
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
        Ok(Scp {
            ev: Evaluator::new(problem).with_tolerance(opts.volume_tolerance),
            opts,
        })
    }

    /// The scaling of the variables.
    pub fn scaling(&self) -> &Scaling {
        &self.ev.scaling
    }

    /// File values of the free variables at scaled `s`.
    pub fn unscale(&self, s: &[f64]) -> Vec<f64> {
        self.ev.scaling.unscale(s)
    }

    /// The design at scaled `s`.
    pub fn design(&self, s: &[f64]) -> Design {
        self.ev.design(s)
    }

    fn rule(&self, s: &[f64]) -> Result<Option<FrozenRule>, DesignError> {
        self.ev.rule(s, self.opts.panels, self.opts.azimuth)
    }

    /// The seed of the gradient sample of iteration `k` of start `start`.
    fn sample_seed(&self, start: usize, k: usize) -> u64 {
        self.ev
            .problem
            .solver
            .seed
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(((start as u64) << 32) | k as u64)
    }

    fn empty_start(&self, x: &[f64], start: Option<usize>) -> DesignError {
        DesignError::EmptyStart {
            which: match start {
                Some(k) => format!("{} (start {k})", fmt_x(&self.ev.problem.variables, x)),
                None => fmt_x(&self.ev.problem.variables, x),
            },
        }
    }

    /// The gradient sample of radius `eps` at `s` (see [`sample`]).
    #[allow(clippy::too_many_arguments)]
    fn sampled(
        &self,
        s: &[f64],
        e: &Eval,
        rule: &FrozenRule,
        v0: f64,
        eps: (f64, f64),
        seed: u64,
        extra: &[BundlePoint],
        (start, iteration): (usize, usize),
    ) -> Result<(Stationarity, Vec<BundlePoint>), DesignError> {
        let hard = box_and_linear_rows(self.ev.problem, &self.ev.scaling, s);
        sample(
            &self.ev,
            s,
            e,
            &hard,
            rule,
            v0,
            eps,
            (self.opts.samples, self.opts.stationarity_tolerance),
            seed,
            extra,
        )
        .map_err(|err| match err {
            SampleError::Workspace(w) => DesignError::Workspace(w),
            SampleError::MinNorm(m) => DesignError::Subproblem {
                start,
                iteration,
                status: SubproblemStatus::MinNorm(m),
            },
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
        if x.len() != self.ev.n() || x.iter().any(|v| !v.is_finite()) {
            return Err(DesignError::InvalidOption {
                field: "x",
                message: format!("{} finite values expected", self.ev.n()),
            });
        }
        if !(eps > 0.0 && eps <= 0.5) {
            return Err(DesignError::InvalidOption {
                field: "eps",
                message: format!("must be in (0, 0.5] (got {eps})"),
            });
        }
        let s: Vec<f64> = self
            .ev
            .scaling
            .scale(x)
            .iter()
            .map(|v| v.clamp(0.0, 1.0))
            .collect();
        let Some(rule) = self.rule(&s)? else {
            return Err(self.empty_start(x, None));
        };
        let e = self.ev.evaluate(&s, &rule, true)?;
        if e.volume <= 0.0 {
            return Err(self.empty_start(x, None));
        }
        Ok(self
            .sampled(&s, &e, &rule, e.volume, (eps, eps), seed, &[], (0, 0))?
            .0)
    }

    /// Solve the subproblem at `s` (evaluation `e`, metric `b`, radius
    /// `radius`, the smooth or bundle model).
    #[allow(clippy::too_many_arguments)]
    fn subproblem(
        &self,
        s: &[f64],
        e: &Eval,
        v0: f64,
        b: &DMatrix<f64>,
        radius: f64,
        model: Model,
        (start, iteration): (usize, usize),
    ) -> Result<(Sub, Rows), DesignError> {
        let rows = Rows {
            nonlinear: nonlinear_rows(&self.ev.ids, &e.cons, &e.cons_grad),
            hard: box_and_linear_rows(self.ev.problem, &self.ev.scaling, s),
        };
        let lin = rows.linearisation(e, v0);
        let settings = subproblem::Settings {
            penalty: self.opts.penalty,
            max_iter: self.opts.subproblem_max_iter,
        };
        let sub = subproblem::solve(&lin, b, model, radius, settings).map_err(|status| {
            DesignError::Subproblem {
                start,
                iteration,
                status,
            }
        })?;
        Ok((sub, rows))
    }
}

/// The rows of one linearisation (kept with the subproblem's duals).
struct Rows {
    nonlinear: Vec<Row>,
    hard: Vec<Row>,
}

impl Rows {
    fn linearisation<'r>(&'r self, e: &'r Eval, v0: f64) -> Linearisation<'r> {
        Linearisation {
            grad: &e.grad,
            v0,
            nonlinear: &self.nonlinear,
            hard: &self.hard,
        }
    }
}

mod run;
pub use run::LocalRun;

fn fmt_x(vars: &[super::problem::VariableSpec], x: &[f64]) -> String {
    vars.iter()
        .zip(x)
        .map(|(v, x)| format!("{} = {x:.4}", v.var.name()))
        .collect::<Vec<_>>()
        .join(", ")
}
