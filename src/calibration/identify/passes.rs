//! The passes of an identification: solve with the current weights,
//! re-estimate the noise of the channels not given (variance components,
//! Helmert/Förstner), the robust weights (IRLS), the Tikhonov weight (GCV)
//! or the noise-aware truncation, and repeat until they settle to
//! [`PASS_TOLERANCE`] (see the module docs of [`super`]).

use super::super::noise::{Channel, NoiseModel};
use super::super::tsvd::TruncatedGaussNewton;
use super::super::CalibrationError;
use super::problem::{self, Borrowed, Problem, Recorder};
use super::profile::Profile;
use super::setup::Setup;
use super::svd::{gcv_lambda, gcv_truncation, leverage_normal, Svd};
use super::{IdentifyOptions, Loss, Method, Regularisation};
use crate::model::{KinematicModel, ModelError};
use crate::solve::LevenbergMarquardt;
use argmin::core::{observers::ObserverMode, ArgminError, Executor, State, TerminationReason};
use argmin::solver::gaussnewton::GaussNewton;
use nalgebra::{DMatrix, DVector};
use std::sync::{Arc, Mutex};

/// The variance-component / IRLS passes stop when no σ and no robust
/// weight changed by more than this (relative) in the last pass: a 3 %
/// error in a σ changes the standard errors by 1.5 % and moves the answer
/// by a small fraction of them (issue 16 item 7: the passes were half of
/// the time; at 1e-3 they took a pass or two more for no visible gain).
pub const PASS_TOLERANCE: f64 = 0.03;

/// The solver's statistical stop: a step below this fraction of every
/// standard error ends the solve; half the fraction of the status's
/// convergence test (1e-3, `analysis`), so that the remaining step of a
/// pass stopped by it passes that test.
pub(super) const SIGNIFICANCE: f64 = 5e-4;

/// The argmin run of one pass: answer, iterations, termination, failure.
type Run = (DVector<f64>, u64, Option<TerminationReason>, Option<String>);

/// The residual, data Jacobian and augmented (prior rows) Jacobian at the
/// answer of the last pass.
pub(super) type Analysed = (DVector<f64>, DMatrix<f64>, DMatrix<f64>);

/// Where the passes ended.
pub(super) struct Passes {
    /// The answer (scaled unknowns).
    pub z: DVector<f64>,
    /// Solver iterations over all passes.
    pub iterations: u64,
    /// The last pass's termination.
    pub reason: Option<TerminationReason>,
    /// A solver failure (the answer is then the last good iterate).
    pub failure: Option<String>,
    /// Passes run.
    pub passes: usize,
    /// The last pass's residual and Jacobians (`None` after a failure).
    pub analysed: Option<Analysed>,
    /// GCV's Tikhonov weight of the last pass.
    pub lambda: Option<f64>,
    /// Robust weight of every measurement.
    pub omega: Vec<f64>,
    /// The noise model after the last re-estimation.
    pub noise: NoiseModel,
    /// The relative truncation threshold in use.
    pub tol: f64,
    /// Every iterate (for the history).
    pub record: problem::Iterates,
}

/// One argmin run of `problem` from `z0`, at most `budget` iterations,
/// iterates recorded numbered from `offset`.
fn solve<M: KinematicModel + Clone>(
    problem: &Problem<'_, M>,
    z0: &DVector<f64>,
    options: &IdentifyOptions,
    record: &problem::Iterates,
    offset: u64,
    budget: u64,
) -> Run {
    let f0 = problem
        .evaluate(z0, false)
        .map(|(f, _)| f.norm())
        .unwrap_or(1.0);
    let iters = budget;
    let run: Result<(DVector<f64>, u64, Option<TerminationReason>), argmin::core::Error> = (|| {
        let obs = Recorder(record.clone(), offset, problem.weights.clone());
        macro_rules! go {
            ($solver:expr) => {{
                let res = Executor::new(Borrowed(problem), $solver)
                    .configure(|s| s.param(z0.clone()).max_iters(iters))
                    .add_observer(obs, ObserverMode::Always)
                    .ctrlc(false)
                    .timer(false)
                    .run()?;
                let st = res.state();
                let reason = st.get_termination_reason().cloned();
                (
                    st.get_best_param().cloned().unwrap_or_else(|| z0.clone()),
                    st.get_iter(),
                    reason,
                )
            }};
        }
        Ok(match (options.regularisation, options.method) {
            (Regularisation::TruncatedSvd { tolerance }, _) => {
                // A relative step of 1e-10 is converged (the default 1e-13
                // is below the round-off of the step on 132 parameters: the
                // solver then ran to its iteration limit, issue 16 item 3).
                let mut tgn = TruncatedGaussNewton::new(tolerance);
                tgn.step_tolerance = 1e-10;
                go!(tgn)
            }
            (_, Method::GaussNewton) => {
                let tol = 1e-12 * f0.max(f64::MIN_POSITIVE);
                go!(GaussNewton::new().with_tolerance(tol)?)
            }
            (_, Method::LevenbergMarquardt) => {
                // Close to Gauss–Newton on well-posed identification problems.
                let mut lm = LevenbergMarquardt::default();
                lm.lambda_initial = 1e-6;
                lm.lambda_decrease = 10.0;
                // Stop at a relative step of 1e-7 (the default, at round-off,
                // spends iterations on stalls); Gauss–Newton's next step is
                // then far below the convergence test on exact data
                // (quadratic) and far inside the noise on noisy data.
                lm.step_tolerance = 1e-7;
                // And stop once a step moves every unknown by less than
                // SIGNIFICANCE of its standard error: Gauss–Newton
                // converges only linearly on 132 parameters under a weak
                // prior (issue 16 item 3: rate 0.83 on Case 2, and the
                // 50-iteration limit reached in pass 1).
                lm.significance = Some(SIGNIFICANCE);
                go!(lm)
            }
        })
    })();
    match run {
        Ok((z, it, reason)) => (z, it, reason, None),
        Err(e) => {
            let msg = if let Some(me) = e.downcast_ref::<ModelError>() {
                me.to_string()
            } else if let Some(ArgminError::InvalidParameter { text }) =
                e.downcast_ref::<ArgminError>()
            {
                format!("argmin Gauss-Newton: {text} (JᵀJ is singular: the free set is not identifiable from these poses; use `method` levenberg-marquardt or a regularisation)")
            } else {
                e.to_string()
            };
            // Fall back to the last recorded iterate of this pass, if any.
            let last = record.lock().ok().and_then(|v| {
                v.iter()
                    .rev()
                    .find(|(i, _, _)| *i > offset)
                    .map(|(i, z, _)| (*i - offset, z.clone()))
            });
            let (it, z) = last.unwrap_or((0, z0.clone()));
            (z, it, None, Some(msg))
        }
    }
}

/// Run the passes from `z0`; `warnings` gets a pass stopped by the
/// iteration limit before the noise settled.
pub(super) fn run<M: KinematicModel + Clone>(
    setup: &Setup<'_, M>,
    problem: &mut Problem<'_, M>,
    z0: &DVector<f64>,
    warnings: &mut Vec<String>,
    clock: &Profile,
) -> Result<Passes, CalibrationError> {
    let options = setup.options;
    let (spans, estimated) = (&setup.spans, &setup.estimated);
    let n = problem.data_rows();
    let prior_root = setup.prior.as_ref().map_or(0.0, |p| p.0);
    let mut state = Passes {
        z: z0.clone(),
        iterations: 0,
        reason: None,
        failure: None,
        passes: 0,
        analysed: None,
        lambda: None,
        omega: vec![1.0; setup.data.rows.len()],
        noise: setup.noise,
        tol: match options.regularisation {
            Regularisation::TruncatedSvd { tolerance } => tolerance,
            _ => options.observability.rank_tolerance,
        },
        record: Arc::new(Mutex::new(Vec::new())),
    };
    let gcv = options.regularisation == Regularisation::TikhonovGcv;
    let noise_cut = options.regularisation == Regularisation::TruncatedSvdNoise;
    let refit = options.loss != Loss::Linear
        || (!estimated.is_empty() && setup.present.len() > 1)
        || gcv
        || (noise_cut && !estimated.is_empty());
    let mut pass_options = options.clone();
    let max_passes = if refit { super::work::MAX_PASSES } else { 1 };
    while state.passes < max_passes {
        state.passes += 1;
        let nw = setup.noise_weights(&state.noise);
        // The prior keeps its weight relative to the data's first channel
        // (the Tikhonov weight is in that channel's unit², as without
        // noise weights).
        if let (Some((w, _)), Some(c)) = (problem.prior.as_mut(), setup.present.first()) {
            let reference = state.noise.sigma(*c).unwrap_or(1.0);
            *w = prior_root / reference;
        }
        problem.weights = (0..n)
            .map(|i| nw[i] * state.omega[spans.partition_point(|s| s.0 <= i) - 1].sqrt())
            .collect();
        // GCV's λ on the problem linearised here, in whitened units; a
        // pass after which λ moved by more than PASS_TOLERANCE is repeated.
        let mut lambda_change: f64 = 0.0;
        if noise_cut {
            let cut = gcv_cutoff(problem, &state.z)?;
            if state.passes > 1 {
                lambda_change = (cut / state.tol - 1.0).abs();
            }
            state.tol = cut;
            pass_options.regularisation = Regularisation::TruncatedSvd { tolerance: cut };
        }
        if gcv {
            let l = gcv_weight(problem, &state.z, setup.free.len())?;
            lambda_change = state
                .lambda
                .map_or(f64::INFINITY, |old| (l / old - 1.0).abs());
            state.lambda = Some(l);
            if let Some((w, _)) = problem.prior.as_mut() {
                *w = l;
            }
        }
        // The iteration limit holds per pass; a pass that reaches it ends
        // the passes (the status then says not-converged).
        let (zn, it, rs, fail) = solve(
            problem,
            &state.z,
            &pass_options,
            &state.record,
            state.iterations,
            options.max_iterations,
        );
        state.iterations += it;
        state.reason = rs;
        state.z = zn;
        if fail.is_some() {
            state.failure = fail;
            state.analysed = None;
            break;
        }
        let limit_reached = matches!(state.reason, Some(TerminationReason::MaxItersReached));
        clock.mark("pass: solve");
        let (f, j) = problem.evaluate(&state.z, true)?;
        let j = j.unwrap_or_default();
        clock.mark("pass: Jacobian");
        let jaug = problem.with_prior_jacobian(j.clone());
        // The passes need the leverages only: from the normal equations
        // when they are well conditioned, else from an SVD; the answer's
        // one SVD is taken after the passes.
        let h = match leverage_normal(&jaug, n) {
            Some(h) => h,
            None => Svd::new(&jaug)?.leverage(n, state.tol),
        };
        clock.mark("pass: leverages");
        let raw: Vec<f64> = (0..n).map(|i| f[i] / problem.weights[i]).collect();
        let change = lambda_change.max(reestimate(setup, &mut state, &raw, &h));
        clock.mark("pass: noise and weights");
        state.analysed = Some((f, j, jaug));
        // σ settled to a few % (PASS_TOLERANCE): another pass would move
        // the weights, and so the answer, by far less than its standard
        // error, and the covariance stays that of the weights used.
        if change < PASS_TOLERANCE || limit_reached {
            if limit_reached && refit && change >= PASS_TOLERANCE {
                // Say so: the status below judges the answer by its
                // remaining step, but the noise (and robust weights) were
                // not re-estimated to their tolerance.
                let settled = if change.is_finite() {
                    format!(
                        "with the noise estimates still changing by {:.1} % (tolerance {:.0} %)",
                        100.0 * change,
                        100.0 * PASS_TOLERANCE
                    )
                } else {
                    "before a second pass could check the noise estimates".to_string()
                };
                warnings.push(format!(
                    "pass {} of the noise estimation reached the iteration limit ({}): the passes stopped there, {settled}; raise the iteration limit or give the noise",
                    state.passes,
                    options.max_iterations,
                ));
            }
            break;
        }
    }
    Ok(state)
}

/// The noise-aware truncation on the problem linearised at `z`
/// (`gcv_truncation`: the singular values above GCV's Tikhonov weight):
/// the relative cutoff.
fn gcv_cutoff<M: KinematicModel + Clone>(
    problem: &Problem<'_, M>,
    z: &DVector<f64>,
) -> Result<f64, CalibrationError> {
    let (f, j) = problem.evaluate(z, true)?;
    let j = j.unwrap_or_default();
    // b = J·z − f: the data of the linearised problem in the offset from
    // the start (TSVD leaves the dropped directions at their start values).
    let b = &j * z - &f;
    gcv_truncation(&j, &b)
}

/// GCV's Tikhonov weight `λ` on the problem linearised at `z` (the first
/// `k` unknowns are the penalised free parameters).
fn gcv_weight<M: KinematicModel + Clone>(
    problem: &Problem<'_, M>,
    z: &DVector<f64>,
    k: usize,
) -> Result<f64, CalibrationError> {
    let (fl, jl) = problem.evaluate(z, true)?;
    let jl = jl.unwrap_or_default();
    let (_, off) = problem.prior.as_ref().expect("the GCV prior");
    // x = scaled offset from nominal; b = J·x_c − f (free columns;
    // the target and frame unknowns are not penalised and held at
    // their current values for the choice of λ).
    let xc = DVector::from_fn(k, |i, _| z[i] + off[i]);
    let jf = jl.columns(0, k).into_owned();
    let b = &jf * &xc - &fl;
    gcv_lambda(&jf, &b)
}

/// Re-estimate the σ of the estimated channels (variance components) and
/// the robust weights from the unweighted residuals `raw` and the
/// leverages `h`; returns the largest relative change.
fn reestimate<M: KinematicModel + Clone>(
    setup: &Setup<'_, M>,
    state: &mut Passes,
    raw: &[f64],
    h: &[f64],
) -> f64 {
    let options = setup.options;
    let (spans, omega) = (&setup.spans, &mut state.omega);
    let n = raw.len();
    let mut change: f64 = 0.0;
    let robust = options.loss != Loss::Linear;
    // Under a robust loss, rows flagged as outliers under the current σ
    // (standardised Σ s² above χ²_d(99.9 %), as the output's flags) are
    // left out of the σ estimates: they are not drawn from the noise
    // model, and their bounded ψ² alone inflated σ² by ~20 % on a 30-pose
    // campaign (the variance factor, which leaves them out, was then 0.8).
    let mut outlier = vec![false; n];
    if robust && state.passes > 1 {
        let nw = setup.noise_weights(&state.noise);
        for &(s0, d) in spans.iter() {
            let chi2: f64 = (s0..s0 + d)
                .map(|i| (nw[i] * raw[i]).powi(2) / (1.0 - h[i]).max(1e-12))
                .sum();
            if chi2 > super::svd::chi2_999(d) {
                outlier[s0..s0 + d].iter_mut().for_each(|o| *o = true);
            }
        }
    }
    for &c in &setup.estimated {
        let (mut num, mut den) = (0.0, 0.0);
        let mut abs = Vec::new();
        for i in 0..n {
            if setup.channel_of[i] == c && !outlier[i] {
                let b = spans.partition_point(|s| s.0 <= i) - 1;
                // ψ(r)² = (ω r)² over Σ ω(1 − h): outliers add at most
                // their bounded influence (Huber's proposal 2).
                num += (omega[b] * raw[i]).powi(2);
                den += omega[b] * (1.0 - h[i]).max(0.0);
                abs.push(raw[i].abs() / (1.0 - h[i]).max(1e-12).sqrt());
            }
        }
        if robust && state.passes == 1 && !abs.is_empty() {
            // The first (plain) fit's σ from the median absolute
            // residual, which a few bad rows do not move.
            abs.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
            let mad = 1.4826 * abs[abs.len() / 2];
            num = mad * mad;
            den = 1.0;
        }
        if den >= 0.5 && num > 0.0 {
            // A floor at round-off (exact data): the σ then stop moving.
            let floor = match c {
                Channel::Rotation => 1e-13,
                _ => 1e-13 * setup.length,
            };
            let s = (num / den).sqrt().max(floor);
            let old = state.noise.sigma(c).unwrap_or(s);
            change = change.max((s / old - 1.0).abs());
            state.noise.set(c, Some(s));
        }
    }
    if robust {
        let nw = setup.noise_weights(&state.noise);
        for (b, &(s0, d)) in spans.iter().enumerate() {
            let q = ((s0..s0 + d).map(|i| (nw[i] * raw[i]).powi(2)).sum::<f64>() / d as f64).sqrt();
            let w = options.loss.weight(q / options.loss_scale);
            change = change.max((w - omega[b]).abs());
            omega[b] = w;
        }
    }
    change
}
