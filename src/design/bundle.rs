//! The nonsmooth (bundle / gradient-sampling) phase of the SCP at kinks of
//! the volume: the bundle points, the gradient sample in the ε-ball with its
//! min-norm stationarity measure ([`super::stationarity`]), and the
//! cutting-plane pieces of the bundle subproblem.
//!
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

use super::error::DesignError;
use super::evaluation::{constraint_names, Eval};
use super::scp::{fmt_x, Scp};
use super::stationarity::{ball_samples, min_norm_element, Stationarity};
use super::subproblem::RowKind;
use crate::workspace::gradient::{volume_gradient, FrozenRule};
use rayon::prelude::*;

/// A point of the bundle: scaled design `y`, `f(y) = −V(y)/V₀` on the
/// current frozen rule, and its gradient `g` (scaled).
#[derive(Debug, Clone)]
pub(super) struct BundlePoint {
    pub(super) y: Vec<f64>,
    pub(super) f: f64,
    pub(super) g: Vec<f64>,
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

/// The cutting planes of the bundle model at the iterate `s` (where
/// `f(s) = fx`): each point's gradient `g_j` with its linearisation error
/// `α_j = |f(s) − f(y_j) − g_jᵀ(s − y_j)|` (absolute values: `f` is not
/// convex; Lukšan & Vlček's subgradient locality measure), the pieces
/// `τ ≥ g_jᵀd − α_j` of the bundle subproblem.
pub(super) fn cutting_planes(bundle: &[BundlePoint], s: &[f64], fx: f64) -> Vec<(Vec<f64>, f64)> {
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
        .collect()
}

/// Keep the bundle local to the accepted iterate `s`: drop points farther
/// than 0.25 (scaled) and keep at most [`BUNDLE_MAX`], the newest.
pub(super) fn prune(bundle: &mut Vec<BundlePoint>, s: &[f64]) {
    bundle.retain(|p| dist(&p.y, s) <= 0.25);
    if bundle.len() > BUNDLE_MAX {
        bundle.drain(..bundle.len() - BUNDLE_MAX);
    }
}

impl Scp<'_> {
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
    pub(super) fn sample_seed(&self, start: usize, k: usize) -> u64 {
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
    pub(super) fn sampled(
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
}
