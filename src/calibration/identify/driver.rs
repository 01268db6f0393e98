//! The identification driver: the closed-form frame start, the gauge,
//! the passes (solve, re-estimate the noise and the robust weights) and
//! the analysis of the answer (see the module docs of [`super`]).

use super::super::measurements::Measurements;
use super::super::noise::{row_channels, Channel, NoiseModel};
use super::super::observability::{self, Observability};
use super::super::tsvd::TruncatedGaussNewton;
use super::super::CalibrationError;
use super::problem::{self, Borrowed, FrameUnknowns, Problem, Recorder};
use super::svd::{chi2_999, gcv_lambda, leverage_normal, Svd};
use super::{
    register, Frames, Identification, IdentifyOptions, IdentifyStatus, IterationRecord, Loss,
    Method, NoiseEstimate, Outlier, Regularisation, ResidualKind, RowResidual, FRAME_NAMES,
};
use crate::model::{KinematicModel, ModelError};
use crate::pose::Pose;
use crate::solve::LevenbergMarquardt;
use argmin::core::{observers::ObserverMode, ArgminError, Executor, State, TerminationReason};
use argmin::solver::gaussnewton::GaussNewton;
use nalgebra::{DMatrix, DVector};
use std::sync::{Arc, Mutex};

fn rms(f: &DVector<f64>) -> f64 {
    if f.is_empty() {
        0.0
    } else {
        f.norm() / (f.len() as f64).sqrt()
    }
}

/// The variance-component / IRLS passes stop when no σ and no robust
/// weight changed by more than this (relative) in the last pass: a 3 %
/// error in a σ changes the standard errors by 1.5 % and moves the answer
/// by a small fraction of them (issue 16 item 7: the passes were half of
/// the time; at 1e-3 they took a pass or two more for no visible gain).
pub const PASS_TOLERANCE: f64 = 0.03;

/// The argmin run of one pass: answer, iterations, termination, failure.
type Run = (DVector<f64>, u64, Option<TerminationReason>, Option<String>);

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
                go!(TruncatedGaussNewton::new(tolerance))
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

/// Identify the parameters `free` (model indices) of `start` from `data`.
///
/// Returns `Err` for bad input (including too few measurements for the
/// free set, with the combinations that are then unobservable); a solve
/// that runs is an `Ok` whose [`Identification::status`] says whether it
/// converged and what it determined.
pub fn identify<M: KinematicModel + Clone>(
    start: &M,
    data: &Measurements,
    free: &[usize],
    options: &IdentifyOptions,
) -> Result<Identification<M>, CalibrationError> {
    let clock = Profile::start();
    options.validate()?;
    let m = start.parameter_count();
    let names_all = start.parameter_names();
    if free.is_empty() {
        return Err(CalibrationError::Selection(
            crate::model::SelectionError::Empty,
        ));
    }
    let mut seen = vec![false; m];
    for &k in free {
        if k >= m || std::mem::replace(&mut seen[k], true) {
            return Err(CalibrationError::BadInput(format!(
                "free parameter index {k} out of range or repeated"
            )));
        }
    }
    if data.rows.is_empty() {
        return Err(CalibrationError::BadInput(format!(
            "{}: no measurements",
            data.file.display()
        )));
    }
    let positions = !data.all_poses();
    if positions && !data.all_positions() {
        return Err(CalibrationError::BadInput(format!(
            "{}: rows mix full poses and position-only rows",
            data.file.display()
        )));
    }
    if positions && options.residual == ResidualKind::Inverse {
        return Err(CalibrationError::BadInput(format!(
            "{}: position-only rows need `residual` pose (the inverse residual needs full poses)",
            data.file.display()
        )));
    }
    if options.frames && options.residual == ResidualKind::Inverse {
        return Err(CalibrationError::BadInput(
            "measurement frames need `residual` pose".into(),
        ));
    }
    let scales_all = match &options.scales {
        Some(s) if s.len() != m => {
            return Err(CalibrationError::BadInput(format!(
                "{} scales for {m} parameters",
                s.len()
            )))
        }
        Some(s) => s.clone(),
        None => start.default_scales(),
    };
    let length = start.characteristic_length();
    let rotation_weight = options.rotation_weight.unwrap_or(length);
    let u0 = start.parameters();
    // Channels of the data, the given noise and the initial guesses.
    let kind = options.residual;
    let present: Vec<Channel> = Channel::ALL
        .into_iter()
        .filter(|c| {
            data.rows
                .iter()
                .any(|m| row_channels(kind, &m.observation).contains(c))
        })
        .collect();
    let estimated: Vec<Channel> = present
        .iter()
        .copied()
        .filter(|&c| options.noise.sigma(c).is_none())
        .collect();
    let guess = {
        let sp = options
            .noise
            .position
            .or(options.noise.rotation.map(|r| r * rotation_weight))
            .unwrap_or(1e-3 * length);
        NoiseModel {
            position: Some(sp),
            rotation: Some(sp / rotation_weight),
            reading: Some(sp),
        }
    };
    let mut noise = options.noise.or(&guess);
    let noise_weights = |n: &NoiseModel| n.row_weights(kind, &data.rows).unwrap_or_default();
    // Frames: closed-form start.
    let frames_start = if options.frames {
        Some(match &options.tracker_start {
            Some(g) => Frames {
                tracker: *g,
                target: Pose::new(options.target_start, nalgebra::Rotation3::identity()),
            },
            None => register(start, data, &options.fk, options.target_start)?,
        })
    } else {
        None
    };
    let frames = frames_start.map(|f| FrameUnknowns {
        sl: 1e-3 * length,
        sa: 1e-3,
        start: f.unknowns(),
        count: if positions { 6 } else { 12 },
    });
    let target_start = match frames_start {
        Some(f) if positions => f.target.position,
        _ => options.target_start,
    };
    let target = positions.then_some((target_start, 1e-3 * length));
    let mut warnings = Vec::new();
    // Gauge fixing for the frames (see IdentifyOptions::frames).
    let mut gauge_fixed = Vec::new();
    let probe = |set: &[usize]| -> Result<(Observability, DMatrix<f64>), CalibrationError> {
        let pr = Problem {
            start,
            u0: u0.clone(),
            free: set,
            scales: set.iter().map(|&k| scales_all[k]).collect(),
            data: &data.rows,
            kind,
            weights: noise_weights(&noise),
            fk: options.fk,
            target,
            prior: None,
            frames,
        };
        let z = DVector::zeros(pr.unknowns());
        let (_, j) = pr.evaluate(&z, true)?;
        let j = j.unwrap_or_default();
        let names: Vec<String> = (0..pr.unknowns()).map(|c| format!("u{c}")).collect();
        let o = observability::analyse(&j, &names, data.rows.len(), &options.observability)?;
        Ok((o, j))
    };
    let free_owned: Vec<usize> = if frames.is_some() {
        let (o, _) = probe(free)?;
        let k = o.null_vectors.len();
        let held: Vec<usize> = if k > 0 {
            let nm = DMatrix::from_fn(k, free.len(), |r, c| o.null_vectors[r][c]);
            observability::pivot_order(&nm)
                .into_iter()
                .take(k)
                .collect()
        } else {
            Vec::new()
        };
        gauge_fixed = held.iter().map(|&c| names_all[free[c]].clone()).collect();
        let kept: Vec<usize> = (0..free.len())
            .filter(|c| !held.contains(c))
            .map(|c| free[c])
            .collect();
        // A user's set that holds more than the gauge needs: identifiable
        // directions held at their start values.
        if free.len() < m {
            let all: Vec<usize> = (0..m).collect();
            let (oa, ja) = probe(&all)?;
            let lost = oa.rank.saturating_sub(o.rank);
            // The gauge: the null directions the frame columns add.
            let cols = m + if positions { 3 } else { 0 };
            let jm = ja.columns(0, cols).into_owned();
            let names_m: Vec<String> = (0..cols).map(|c| format!("u{c}")).collect();
            let nullity_model =
                observability::analyse(&jm, &names_m, data.rows.len(), &options.observability)?
                    .null_vectors
                    .len();
            let gauge = oa.null_vectors.len().saturating_sub(nullity_model);
            if lost > 0 {
                let held_by_user: Vec<String> = (0..m)
                    .filter(|k| !free.contains(k))
                    .map(|k| names_all[k].clone())
                    .collect();
                warnings.push(format!(
                    "--free holds {} parameters ({}), {lost} identifiable direction(s) more than the frames' gauge needs ({} directions, which the program fixes itself): those parameters are assumed exact and their errors go into the others; use the default free set with --frames",
                    held_by_user.len(),
                    held_by_user.join(", "),
                    gauge,
                ));
            }
        }
        kept
    } else {
        free.to_vec()
    };
    clock.mark("setup (frames, gauge)");
    let free: &[usize] = &free_owned;
    if free.is_empty() {
        return Err(CalibrationError::Selection(
            crate::model::SelectionError::Empty,
        ));
    }
    let scales: Vec<f64> = free.iter().map(|&k| scales_all[k]).collect();
    let prior = match options.regularisation {
        Regularisation::TikhonovGcv => {
            let un = start.nominal_parameters();
            Some((
                1.0,
                DVector::from_fn(free.len(), |i, _| (u0[free[i]] - un[free[i]]) / scales[i]),
            ))
        }
        Regularisation::Tikhonov { weight: w } => {
            let un = start.nominal_parameters();
            Some((
                w.sqrt(),
                DVector::from_fn(free.len(), |i, _| (u0[free[i]] - un[free[i]]) / scales[i]),
            ))
        }
        _ => None,
    };
    let prior_root = prior.as_ref().map_or(0.0, |p| p.0);
    let mut problem = Problem {
        start,
        u0: u0.clone(),
        free,
        scales: scales.clone(),
        data: &data.rows,
        kind,
        weights: noise_weights(&noise),
        fk: options.fk,
        target,
        prior,
        frames,
    };
    let mut names: Vec<String> = free.iter().map(|&k| names_all[k].clone()).collect();
    if positions {
        names.extend(["target.x", "target.y", "target.z"].map(String::from));
    }
    if let Some(f) = frames {
        names.extend(FRAME_NAMES.iter().take(f.count).map(|n| n.to_string()));
    }
    let kinds = unknown_kinds(
        start,
        free,
        positions,
        frames.as_ref().map_or(0, |f| f.count),
    );
    let p = problem.unknowns();
    let n = problem.data_rows();
    let z0 = DVector::zeros(p);
    if n < p && options.regularisation == Regularisation::None {
        let (_, j) = problem.evaluate(&z0, true)?;
        let o = observability::analyse(
            &j.unwrap_or_default(),
            &names,
            data.rows.len(),
            &options.observability,
        )?;
        let shown: Vec<String> = o
            .null_space
            .iter()
            .take(4)
            .map(Observability::combination_text)
            .collect();
        let more = o.null_space.len().saturating_sub(4);
        let per = problem.rows_of(&data.rows[0]);
        return Err(CalibrationError::TooFewMeasurements {
            parameters: p,
            needed: p.div_ceil(per),
            per_pose: per,
            got: data.rows.len(),
            rows: n,
            missing: o.null_space.len(),
            unobservable: format!(
                "{}{}",
                shown.join("; "),
                if more > 0 {
                    format!("; and {more} more")
                } else {
                    String::new()
                }
            ),
        });
    }
    // Row index ranges of each measurement.
    let mut spans = Vec::with_capacity(data.rows.len());
    let mut at = 0;
    for mrow in &data.rows {
        let d = problem.rows_of(mrow);
        spans.push((at, d));
        at += d;
    }
    let channel_of: Vec<Channel> = data
        .rows
        .iter()
        .flat_map(|mrow| row_channels(kind, &mrow.observation).iter().copied())
        .collect();
    let (f0, _) = problem.evaluate(&z0, false)?;
    let before = rms(&(DVector::from_fn(n, |i, _| f0[i] / problem.weights[i])));
    let record: problem::Iterates = Arc::new(Mutex::new(Vec::new()));
    let mut tol = match options.regularisation {
        Regularisation::TruncatedSvd { tolerance } => tolerance,
        _ => options.observability.rank_tolerance,
    };
    // Passes: solve with the current weights, re-estimate the noise of the
    // channels not given (variance components) and the robust weights.
    let gcv = options.regularisation == Regularisation::TikhonovGcv;
    let noise_cut = options.regularisation == Regularisation::TruncatedSvdNoise;
    let refit = options.loss != Loss::Linear
        || (!estimated.is_empty() && present.len() > 1)
        || gcv
        || (noise_cut && !estimated.is_empty());
    let mut pass_options = options.clone();
    let mut lambda: Option<f64> = None;
    let max_passes = if refit { super::work::MAX_PASSES } else { 1 };
    let mut omega: Vec<f64> = vec![1.0; data.rows.len()];
    let mut z = z0.clone();
    let mut iterations = 0;
    let mut reason = None;
    let mut failure = None;
    let mut passes = 0;
    let mut analysed: Option<(DVector<f64>, DMatrix<f64>, DMatrix<f64>)> = None;
    while passes < max_passes {
        passes += 1;
        let nw = noise_weights(&noise);
        // The prior keeps its weight relative to the data's first channel
        // (the Tikhonov weight is in that channel's unit², as without
        // noise weights).
        if let (Some((w, _)), Some(c)) = (problem.prior.as_mut(), present.first()) {
            let reference = noise.sigma(*c).unwrap_or(1.0);
            *w = prior_root / reference;
        }
        problem.weights = (0..n)
            .map(|i| nw[i] * omega[spans.partition_point(|s| s.0 <= i) - 1].sqrt())
            .collect();
        // GCV's λ on the problem linearised here, in whitened units; a
        // pass after which λ moved by more than PASS_TOLERANCE is repeated.
        let mut lambda_change: f64 = 0.0;
        if noise_cut {
            // Keep the singular values above 1 of the whitened Jacobian:
            // the relative cutoff 1/σ_1.
            let (_, jl) = problem.evaluate(&z, true)?;
            let (sv, _) = observability::svd(&jl.unwrap_or_default())?;
            let cut = (1.0 / sv[0].max(f64::MIN_POSITIVE)).clamp(1e-15, 0.5);
            if passes > 1 {
                lambda_change = (cut / tol - 1.0).abs();
            }
            tol = cut;
            pass_options.regularisation = Regularisation::TruncatedSvd { tolerance: cut };
        }
        if gcv {
            let (fl, jl) = problem.evaluate(&z, true)?;
            let jl = jl.unwrap_or_default();
            let k = free.len();
            let (_, off) = problem.prior.as_ref().expect("the GCV prior");
            // x = scaled offset from nominal; b = J·x_c − f (free columns;
            // the target and frame unknowns are not penalised and held at
            // their current values for the choice of λ).
            let xc = DVector::from_fn(k, |i, _| z[i] + off[i]);
            let jf = jl.columns(0, k).into_owned();
            let b = &jf * &xc - &fl;
            let l = gcv_lambda(&jf, &b)?;
            lambda_change = lambda.map_or(f64::INFINITY, |old| (l / old - 1.0).abs());
            lambda = Some(l);
            if let Some((w, _)) = problem.prior.as_mut() {
                *w = l;
            }
        }
        // The iteration limit holds per pass; a pass that reaches it ends
        // the passes (the status then says not-converged).
        let (zn, it, rs, fail) = solve(
            &problem,
            &z,
            &pass_options,
            &record,
            iterations,
            options.max_iterations,
        );
        iterations += it;
        reason = rs;
        z = zn;
        if fail.is_some() {
            failure = fail;
            analysed = None;
            break;
        }
        let limit_reached = matches!(reason, Some(TerminationReason::MaxItersReached));
        clock.mark("pass: solve");
        let (f, j) = problem.evaluate(&z, true)?;
        let j = j.unwrap_or_default();
        clock.mark("pass: Jacobian");
        let jaug = problem.with_prior_jacobian(j.clone());
        // The passes need the leverages only: from the normal equations
        // when they are well conditioned, else from an SVD; the answer's
        // one SVD is taken after the passes.
        let h = match leverage_normal(&jaug, n) {
            Some(h) => h,
            None => Svd::new(&jaug)?.leverage(n, tol),
        };
        clock.mark("pass: leverages");
        let raw: Vec<f64> = (0..n).map(|i| f[i] / problem.weights[i]).collect();
        let mut change: f64 = lambda_change;
        let robust = options.loss != Loss::Linear;
        for &c in &estimated {
            let (mut num, mut den) = (0.0, 0.0);
            let mut abs = Vec::new();
            for i in 0..n {
                if channel_of[i] == c {
                    let b = spans.partition_point(|s| s.0 <= i) - 1;
                    // ψ(r)² = (ω r)² over Σ ω(1 − h): outliers add at most
                    // their bounded influence (Huber's proposal 2).
                    num += (omega[b] * raw[i]).powi(2);
                    den += omega[b] * (1.0 - h[i]).max(0.0);
                    abs.push(raw[i].abs() / (1.0 - h[i]).max(1e-12).sqrt());
                }
            }
            if robust && passes == 1 && !abs.is_empty() {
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
                    _ => 1e-13 * length,
                };
                let s = (num / den).sqrt().max(floor);
                let old = noise.sigma(c).unwrap_or(s);
                change = change.max((s / old - 1.0).abs());
                noise.set(c, Some(s));
            }
        }
        if options.loss != Loss::Linear {
            let nw = noise_weights(&noise);
            for (b, &(s0, d)) in spans.iter().enumerate() {
                let q =
                    ((s0..s0 + d).map(|i| (nw[i] * raw[i]).powi(2)).sum::<f64>() / d as f64).sqrt();
                let w = options.loss.weight(q / options.loss_scale);
                change = change.max((w - omega[b]).abs());
                omega[b] = w;
            }
        }
        clock.mark("pass: noise and weights");
        analysed = Some((f, j, jaug));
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
                    "pass {passes} of the noise estimation reached the iteration limit ({}): the passes stopped there, {settled}; raise the iteration limit or give the noise",
                    options.max_iterations,
                ));
            }
            break;
        }
    }
    // Analyse the answer (at the last good iterate if the solver failed).
    let (f, j, svd) = match analysed {
        Some((f, j, jaug)) => (f, j, Svd::new(&jaug)?),
        None => {
            let (f, j) = match problem.evaluate(&z, true) {
                Ok(v) => v,
                Err(_) => {
                    z = z0.clone();
                    problem.evaluate(&z, true)?
                }
            };
            let j = j.unwrap_or_default();
            let svd = Svd::new(&problem.with_prior_jacobian(j.clone()))?;
            (f, j, svd)
        }
    };
    // The data Jacobian's rank and null space from the same SVD when it is
    // the one factorised (no prior rows), else from its own.
    let obs = match (problem.prior.is_none(), svd.sorted()) {
        (true, Some((sv, v))) => observability::analyse_with_svd(
            &j,
            &names,
            data.rows.len(),
            &options.observability,
            sv,
            &v,
        )?,
        _ => observability::analyse(&j, &names, data.rows.len(), &options.observability)?,
    };
    let faug = problem.with_prior(&z, f.clone());
    let step = svd.step(&faug, tol);
    let final_step = step.amax();
    let deficient = obs.rank < p;
    let undetermined: Vec<bool> = (0..p)
        .map(|c| {
            obs.null_vectors
                .iter()
                .any(|v| v[c].abs() > options.observability.coefficient_cutoff)
                && options.regularisation == Regularisation::None
        })
        .collect();
    let dof = n as i64 - obs.rank as i64;
    let variance_factor = if dof > 0 {
        f.norm_squared() / dof as f64
    } else {
        f64::NAN
    };
    // Covariance σ0²·(JᵀWJ)⁺: σ0² = 1 with the noise given, else the
    // variance factor (≈ 1 after the variance-component estimation).
    let sigma0_sq = if estimated.is_empty() {
        Some(1.0)
    } else if dof > 0 {
        Some(variance_factor)
    } else {
        None
    };
    let var = svd.variances(tol);
    let std_errors: Vec<Option<f64>> = (0..p)
        .map(|c| {
            if undetermined[c] {
                return None;
            }
            sigma0_sq.map(|s2| problem.unknown_scale(c) * (s2 * var[c]).sqrt())
        })
        .collect();
    // Converged: the remaining Gauss–Newton step is below the tolerance, or
    // (with redundant data) below 1e-3 of every standard error, i.e. far
    // inside the statistical uncertainty of the answer.
    let within_noise = std_errors.iter().zip(step.iter()).enumerate().all(
        |(c, (se, d))| matches!(se, Some(se) if (d * problem.unknown_scale(c)).abs() <= 1e-3 * se),
    );
    let regularised = options.regularisation != Regularisation::None;
    let status = if deficient && !regularised {
        IdentifyStatus::RankDeficient {
            rank: obs.rank,
            parameters: p,
        }
    } else if let Some(message) = failure {
        IdentifyStatus::Failed { message }
    } else if final_step > options.step_tolerance && !within_noise {
        IdentifyStatus::NotConverged {
            step: final_step,
            reason: match reason {
                Some(TerminationReason::SolverConverged) | None => format!(
                    "the solver stopped at its own tolerance, but the remaining Gauss-Newton step {final_step:.3e} (scaled) is above the step tolerance {:.1e}",
                    options.step_tolerance
                ),
                Some(r) => r.to_string(),
            },
        }
    } else if deficient {
        IdentifyStatus::ConvergedRegularised
    } else {
        IdentifyStatus::Converged
    };
    clock.mark("analysis (rank, step, covariance)");
    // Standardised residuals and outliers.
    let h = svd.leverage(n, tol);
    let nw = noise_weights(&noise);
    let mut residuals = Vec::with_capacity(data.rows.len());
    let mut outliers = Vec::new();
    for (b, (&(s0, d), mrow)) in spans.iter().zip(&data.rows).enumerate() {
        let s: Vec<f64> = (s0..s0 + d)
            .map(|i| nw[i] * f[i] / problem.weights[i] / (1.0 - h[i]).max(1e-12).sqrt())
            .collect();
        let chi2: f64 = s.iter().map(|v| v * v).sum();
        let score = (chi2 / d as f64).sqrt();
        let three = |o: usize| [s[o], s[o + 1], s[o + 2]];
        let (position, rotation, reading) = match d {
            6 if kind == ResidualKind::Inverse => {
                (None, None, Some([s[0], s[1], s[2], s[3], s[4], s[5]]))
            }
            6 => (Some(three(0)), Some(three(3)), None),
            _ => (Some(three(0)), None, None),
        };
        if chi2 > chi2_999(d) {
            outliers.push(Outlier {
                line: mrow.line,
                row: b + 1,
                score,
            });
        }
        residuals.push(RowResidual {
            line: mrow.line,
            row: b + 1,
            position,
            rotation,
            reading,
            score,
            weight: omega[b],
        });
    }
    let model = problem.model(&z)?;
    let target_now = problem.target_point(&z);
    let mut values = problem.free_values(&z);
    if let Some(t) = target_now {
        values.extend(t.iter());
    }
    let frames_now = problem.frame_values(&z).map(|[rhg, phg, rhh, phh]| {
        let count = frames.map_or(0, |f| f.count);
        for v in [rhg, phg, rhh, phh].iter().take(count / 3) {
            values.extend(v.iter());
        }
        Frames {
            tracker: Pose::new(rhg, nalgebra::Rotation3::new(phg)),
            target: match target_now {
                Some(t) => Pose::new(t, nalgebra::Rotation3::identity()),
                None => Pose::new(rhh, nalgebra::Rotation3::new(phh)),
            },
        }
    });
    clock.mark("residuals, outliers, model");
    let mut history = Vec::new();
    if options.history {
        history.push(IterationRecord {
            iteration: 0,
            residual_rms: before,
            free_values: problem.free_values(&z0),
        });
        let rec = record.lock().map(|v| v.clone()).unwrap_or_default();
        for (it, zi, recorded) in rec {
            // The solver's own residual when it kept one, else evaluated.
            let residual_rms = match recorded {
                Some(v) => Some(v),
                None => problem
                    .evaluate(&zi, false)
                    .ok()
                    .map(|(fi, _)| rms(&DVector::from_fn(n, |i, _| fi[i] / problem.weights[i]))),
            };
            if let Some(residual_rms) = residual_rms {
                history.push(IterationRecord {
                    iteration: it,
                    residual_rms,
                    free_values: problem.free_values(&zi),
                });
            }
        }
    }
    clock.mark("history");
    let mut sigma = NoiseModel::default();
    for &c in &present {
        sigma.set(c, noise.sigma(c));
    }
    let after = rms(&DVector::from_fn(n, |i, _| f[i] / problem.weights[i]));
    Ok(Identification {
        model,
        names,
        free: free.to_vec(),
        values,
        std_errors,
        target: target_now,
        rank: obs.rank,
        condition_number: obs.condition_number,
        observability: obs,
        iterations,
        residual_rms_before: before,
        residual_rms_after: after,
        final_step,
        status,
        history,
        rows: n,
        gauge_fixed,
        kinds,
        frames: frames_now,
        frames_start,
        noise: NoiseEstimate {
            sigma,
            estimated: Channel::ALL.map(|c| estimated.contains(&c)),
            variance_factor,
            passes,
        },
        loss: options.loss,
        tikhonov_lambda: lambda,
        residuals,
        outliers,
        warnings,
    })
}

/// What each unknown measures, in the order of [`Identification::names`]:
/// the free parameters' kinds, then the target point's three lengths, then
/// the first `frame_unknowns` of [`FRAME_NAMES`] (translations are lengths,
/// rotation vectors angles).
fn unknown_kinds<M: KinematicModel + ?Sized>(
    model: &M,
    free: &[usize],
    positions: bool,
    frame_unknowns: usize,
) -> Vec<crate::model::ParameterKind> {
    use crate::model::ParameterKind::{Angle, Length};
    let all = model.parameter_kinds();
    let mut kinds: Vec<_> = free.iter().map(|&k| all[k]).collect();
    if positions {
        kinds.extend([Length; 3]);
    }
    let frame = [Length, Length, Length, Angle, Angle, Angle];
    kinds.extend(frame.iter().cycle().take(frame_unknowns).copied());
    kinds
}

/// Timing of the driver's phases on stderr when the environment variable
/// `STEWART_OPT_PROFILE` is set (profiling without a profiler; off, it
/// costs one environment look-up a run).
#[doc(hidden)]
pub struct Profile(Option<std::cell::Cell<std::time::Instant>>);

impl Profile {
    pub fn start() -> Profile {
        Profile(
            std::env::var_os("STEWART_OPT_PROFILE")
                .map(|_| std::cell::Cell::new(std::time::Instant::now())),
        )
    }

    /// Print the time since the last mark under `what`.
    pub fn mark(&self, what: &str) {
        if let Some(t) = &self.0 {
            let now = std::time::Instant::now();
            eprintln!(
                "profile: identify {what}: {:.3} ms",
                (now - t.get()).as_secs_f64() * 1e3
            );
            t.set(now);
        }
    }
}
