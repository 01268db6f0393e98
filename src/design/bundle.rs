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
//! tolerance, `ε` shrinks by 10 down to the final radius (`ε_min`, or the volume's resolution radius if larger: see `LocalRun::resolution` in `scp.rs`); below the tolerance at
//! `ε_min` the run stops `nonsmooth_stationary` (converged, with the
//! measure). Otherwise the trust region collapsing (`trust_region_collapsed`,
//! with the measure stated) or the iteration limit stops it, and the status
//! says so.

use super::evaluation::{Eval, Evaluator};
use super::rows::{record_active, Row, RowKind};
use super::stationarity::{ball_samples, min_norm_element, Stationarity};
use crate::workspace::gradient::{volume_gradient, FrozenRule};
use crate::workspace::WorkspaceError;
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

/// Why a gradient sample failed.
#[derive(Debug)]
pub(super) enum SampleError {
    /// A workspace computation failed.
    Workspace(WorkspaceError),
    /// The min-norm subproblem failed (its message).
    MinNorm(String),
}

/// The gradient sample at `s` with radius `eps`: the gradients of
/// `f = −V/V₀` (scaled) at `s` and at `m` sampled points (same frozen rule;
/// `m = 0` means `2n`), and the nonsmooth stationarity measure with the
/// active constraints' cone ([`super::stationarity`], tolerance `tol`). A
/// constraint is active when its linearisation reaches zero inside the
/// ball of radius `δ = max(active, ε)` (`c_j ≤ δ‖∇c_j‖`, a bound within
/// `δ`, a linear constraint's slack within `δ‖a‖`); `hard` are the bound
/// and linear rows at `s`. The optimiser takes `active` = its bundle trust
/// radius (at most `ε₀`): a constraint that blocks every step the trust
/// region allows is active for the test, so that a design creeping along a
/// constraint a trust radius away is not called non-stationary for ever;
/// the volume such a constraint leaves is at most `‖g‖·δ` (relative).
#[allow(clippy::too_many_arguments)]
pub(super) fn sample(
    ev: &Evaluator,
    s: &[f64],
    e: &Eval,
    hard: &[Row],
    rule: &FrozenRule,
    v0: f64,
    (eps, active): (f64, f64),
    (m, tol): (usize, f64),
    seed: u64,
    extra: &[BundlePoint],
) -> Result<(Stationarity, Vec<BundlePoint>), SampleError> {
    let n = ev.n();
    let delta = active.max(eps);
    let m = if m == 0 { 2 * n } else { m };
    let vars: Vec<_> = ev.problem.variables.iter().map(|v| v.var).collect();
    let pts: Vec<Vec<f64>> = ball_samples(s, eps, m, seed)
        .into_iter()
        .filter(|p| ev.design(p).platform().is_ok())
        .collect();
    let others: Vec<Result<BundlePoint, WorkspaceError>> = pts
        .par_iter()
        .map(|p| {
            let g = volume_gradient(&ev.design(p), &vars, &ev.problem.objective, rule, &ev.line)?;
            Ok(BundlePoint {
                y: p.clone(),
                f: -g.volume / v0,
                g: g.gradient
                    .iter()
                    .zip(ev.scaling.widths())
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
        sample.push(g.map_err(SampleError::Workspace)?);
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
    for ((j, (c, g)), id) in e.cons.iter().zip(&e.cons_grad).enumerate().zip(&ev.ids) {
        let gn = g.iter().map(|x| x * x).sum::<f64>().sqrt();
        if *c <= delta * gn + 1e-9 {
            normals.push(g.iter().map(|x| -x).collect::<Vec<f64>>());
            kinds.push(RowKind::Nonlinear(j, *id));
        }
    }
    // the bound rows come as (Upper(i), Lower(i)) pairs
    for (i, &si) in s.iter().enumerate() {
        if si <= delta {
            normals.push(hard[2 * i + 1].a.clone());
            kinds.push(hard[2 * i + 1].kind);
        }
        if si >= 1.0 - delta {
            normals.push(hard[2 * i].a.clone());
            kinds.push(hard[2 * i].kind);
        }
    }
    for r in hard.iter().filter(|r| matches!(r.kind, RowKind::Linear(_))) {
        let an = r.a.iter().map(|x| x * x).sum::<f64>().sqrt();
        if r.b <= delta * an + 1e-12 {
            normals.push(r.a.clone());
            kinds.push(r.kind);
        }
    }
    let mn = min_norm_element(&grads, &normals).map_err(|e| SampleError::MinNorm(e.to_string()))?;
    let mut active = Vec::new();
    for (kind, &mu) in kinds.iter().zip(&mn.multipliers) {
        if mu > 1e-7 {
            record_active(&mut active, ev.problem, &ev.scaling, *kind, mu, v0);
        }
    }
    let points = sample
        .iter()
        .chain(inside.iter().copied())
        .map(|p| ev.scaling.unscale(&p.y))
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
