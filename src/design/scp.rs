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
//! This file holds the iteration and its acceptance; the options are in
//! `options.rs`, the results in `outcome.rs`, the function
//! evaluations in `evaluation.rs`, the conditioning sample in
//! [`super::conditioning`], the clarabel subproblem in
//! `subproblem.rs`, the bundle phase in `bundle.rs` and the
//! multistart set in `starts.rs`; their public items are re-exported here so the paths
//! `design::scp::…` keep working.

pub use super::conditioning::{inverse_conditions, min_inverse_condition, CONDITION_SAMPLE};
pub use super::error::DesignError;
pub use super::evaluation::constraint_names;
pub use super::options::ScpOptions;
pub use super::outcome::{Active, Iteration, Kkt, LocalOptimum, StepKind, StopReason};
pub use super::starts::starts;

use super::bundle::{cutting_planes, prune, BundlePoint};
use super::evaluation::Eval;
use super::problem::DesignProblem;
use super::stationarity::Stationarity;
use crate::input::FileError;
use crate::workspace::design::Design;
use crate::workspace::find_centre;
use crate::workspace::gradient::FrozenRule;
use crate::workspace::line::LineOptions;
use crate::workspace::set::frames;
use nalgebra::{DMatrix, DVector};

/// The problem as the optimiser sees it.
pub struct Scp<'a> {
    pub(super) problem: &'a DesignProblem,
    pub(super) opts: ScpOptions,
    pub(super) line: LineOptions,
    pub(super) lo: Vec<f64>,
    pub(super) w: Vec<f64>,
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

    pub(super) fn n(&self) -> usize {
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

    pub(super) fn scale(&self, x: &[f64]) -> Vec<f64> {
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
    pub(super) fn rule(&self, s: &[f64]) -> Result<Option<FrozenRule>, DesignError> {
        let p = self.design(s).platform().map_err(FileError::from)?;
        let fr = frames(&p, &self.problem.objective)?;
        let c = find_centre(&fr, self.problem.objective.mode, 12, &self.line);
        Ok(c.map(|centre| FrozenRule {
            centre,
            panels: self.opts.panels,
            azimuth: self.opts.azimuth,
        }))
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
                Some(cutting_planes(&bundle, &s, -e.volume / v0))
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
                prune(&mut bundle, &s);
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
}

pub(super) fn fmt_x(vars: &[super::problem::VariableSpec], x: &[f64]) -> String {
    vars.iter()
        .zip(x)
        .map(|(v, x)| format!("{} = {x:.4}", v.var.name()))
        .collect::<Vec<_>>()
        .join(", ")
}
