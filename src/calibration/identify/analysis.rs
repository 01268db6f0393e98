//! The end of an identification: the answer analysed (one decomposition
//! of the final Jacobian for the rank, the final step, the covariance and
//! the leverages: from the eigen-decomposition of its normal matrix when it
//! is well conditioned, else its SVD, [`Svd::of`]), its status, and the [`Identification`] assembled from it
//! (standardised residuals, outliers, the model, the frames, the history).

use super::super::noise::{Channel, NoiseModel};
use super::super::observability::{self, Observability};
use super::super::CalibrationError;
use super::passes::Passes;
use super::problem::Problem;
use super::profile::Profile;
use super::setup::Setup;
use super::svd::{chi2_999, Svd};
use super::{
    Frames, Identification, IdentifyStatus, IterationRecord, NoiseEstimate, Outlier,
    Regularisation, ResidualKind, RowResidual,
};
use crate::model::KinematicModel;
use crate::pose::Pose;
use argmin::core::TerminationReason;
use nalgebra::DVector;

/// RMS of a vector (0 when empty).
pub(super) fn rms(f: &DVector<f64>) -> f64 {
    if f.is_empty() {
        0.0
    } else {
        f.norm() / (f.len() as f64).sqrt()
    }
}

/// The answer's analysis: residual, SVD, observability, step, statistics
/// and status.
pub(super) struct Answer {
    f: DVector<f64>,
    obs: Observability,
    final_step: f64,
    variance_factor: f64,
    std_errors: Vec<Option<f64>>,
    status: IdentifyStatus,
    /// Hat-matrix diagonal of the data rows (of the final, IRLS-weighted
    /// Jacobian), shared by the robust variance factor and the
    /// standardised residuals.
    leverage: Vec<f64>,
}

/// The variance factor `σ0²` of the answer.
///
/// - Plain least squares: `‖F‖²/(n − rank)` (`F` whitened).
/// - Under a robust loss (IRLS weights `ω_j` per measurement row), the
///   robust scale estimate of Huber's "proposal 2" (Huber, *Robust
///   Statistics*, 1981, §7.7; Huber & Ronchetti 2009, §7.7) in the form the
///   variance components of the passes use, `Σ ψ²` over the redundancy of
///   the weighted fit:
///   `σ0² = Σ_i (ω_j r_i/σ_i)² / Σ_i ω_j (1 − h_ii)` (`h` the leverages of
///   the IRLS-weighted Jacobian, Förstner's redundancy numbers `1 − h_ii`
///   counted with the row's weight), over the rows **not flagged as
///   outliers** (standardised `Σ s_i² ≤ χ²_d(99.9 %)`, the flags of the
///   output): a flagged row is not drawn from the noise model, and its
///   bounded influence `ψ² = k²·d` alone (24 for a 6-row pose at `k = 2`)
///   would add 0.2 to the factor of a 30-pose campaign. (The plain factor
///   counted the down-weighted square `k·d·q`: 14.0 on the tracker
///   campaign with its one 0.5 in row, issue 16.) The rows' residuals still
///   carry the pull of a Huber-weighted outlier on the fit (a bounded
///   bias, ≈ 0.2–0.3 of the factor on 30 poses; a redescending loss,
///   `cauchy`, has almost none). On clean data (`ω = 1`, no flags) it is
///   `‖F‖²/(n − Σh)`, the plain factor.
fn variance_factor<M: KinematicModel + Clone>(
    setup: &Setup<'_, M>,
    problem: &Problem<'_, M>,
    passes: &Passes,
    f: &DVector<f64>,
    leverage: &[f64],
    dof: i64,
    flagged: &[bool],
) -> f64 {
    if setup.options.loss == super::Loss::Linear {
        return if dof > 0 {
            f.norm_squared() / dof as f64
        } else {
            f64::NAN
        };
    }
    let nw = setup.noise_weights(&passes.noise);
    let (mut num, mut den) = (0.0, 0.0);
    let rows = row_residuals(setup, problem, &nw, f, leverage);
    for (((_, row), &w), &bad) in rows.zip(&passes.omega).zip(flagged) {
        if bad {
            continue;
        }
        for (v, redundancy) in row {
            num += (w * v).powi(2);
            den += w * redundancy.max(0.0);
        }
    }
    if dof > 0 && den > 0.0 {
        num / den
    } else {
        f64::NAN
    }
}

/// The measurement rows flagged as outliers: standardised residuals
/// `s_i = r_i/(σ_i·√(1 − h_ii))` (as in the output) with
/// `Σ s_i² > χ²_d(99.9 %)`.
fn flagged<M: KinematicModel + Clone>(
    setup: &Setup<'_, M>,
    problem: &Problem<'_, M>,
    passes: &Passes,
    f: &DVector<f64>,
    leverage: &[f64],
) -> Vec<bool> {
    let nw = setup.noise_weights(&passes.noise);
    row_residuals(setup, problem, &nw, f, leverage)
        .map(|(d, row)| {
            let chi2: f64 = row
                .map(|(v, redundancy)| v.powi(2) / redundancy.max(1e-12))
                .sum();
            chi2 > chi2_999(d)
        })
        .collect()
}

/// Each measurement row's size `d` and its rows' whitened residuals
/// `v_i = r_i/σ_i` under the final noise model `nw` (the problem's weights
/// hold √ω/σ of the last pass) with their redundancy numbers `1 − h_ii`:
/// the standardised residuals `s_i = v_i/√(1 − h_ii)` of the output, read
/// by [`variance_factor`] and [`flagged`] alike.
fn row_residuals<'a, M: KinematicModel + Clone>(
    setup: &'a Setup<'_, M>,
    problem: &'a Problem<'_, M>,
    nw: &'a [f64],
    f: &'a DVector<f64>,
    leverage: &'a [f64],
) -> impl Iterator<Item = (usize, impl Iterator<Item = (f64, f64)> + 'a)> + 'a {
    setup.spans.iter().map(move |&(s0, d)| {
        let row = (s0..s0 + d).map(move |i| (nw[i] * f[i] / problem.weights[i], 1.0 - leverage[i]));
        (d, row)
    })
}

/// Analyse the answer of the passes (at the last good iterate if the
/// solver failed, or at `z0` if even that cannot be evaluated): rank and
/// null space, the remaining Gauss–Newton step, standard errors
/// `σ0²·(JᵀWJ)⁺` and the status (see the module docs of [`super`]).
pub(super) fn analyse<M: KinematicModel + Clone>(
    setup: &Setup<'_, M>,
    problem: &Problem<'_, M>,
    passes: &mut Passes,
    z0: &DVector<f64>,
    clock: &Profile,
) -> Result<Answer, CalibrationError> {
    let options = setup.options;
    let p = problem.unknowns();
    let n = problem.data_rows();
    let tol = passes.tol;
    let (f, j, svd) = match passes.analysed.take() {
        Some((f, j, jaug)) => (f, j, Svd::of(&jaug, tol)?),
        None => {
            let (f, j) = match problem.evaluate(&passes.z, true) {
                Ok(v) => v,
                Err(_) => {
                    passes.z = z0.clone();
                    problem.evaluate(&passes.z, true)?
                }
            };
            let j = j.unwrap_or_default();
            let svd = Svd::of(&problem.with_prior_jacobian(j.clone()), tol)?;
            (f, j, svd)
        }
    };
    clock.mark("analysis: SVD");
    let z = &passes.z;
    // The data Jacobian's rank and null space from the same SVD when it is
    // the one factorised (no prior rows), else from its own.
    let obs = match (problem.prior.is_none(), svd.sorted()) {
        (true, Some((sv, v))) => observability::analyse_with_svd(
            &j,
            &setup.names,
            setup.data.rows.len(),
            &options.observability,
            sv,
            &v,
        )?,
        _ => observability::analyse(
            &j,
            &setup.names,
            setup.data.rows.len(),
            &options.observability,
        )?,
    };
    clock.mark("analysis: observability");
    let faug = problem.with_prior(z, f.clone());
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
    let leverage = svd.leverage(n, tol);
    let robust = options.loss != super::Loss::Linear;
    let flags = if robust {
        flagged(setup, problem, passes, &f, &leverage)
    } else {
        vec![false; setup.spans.len()]
    };
    let variance_factor = variance_factor(setup, problem, passes, &f, &leverage, dof, &flags);
    // Covariance σ0²·(JᵀWJ)⁺ (`J` weighted by 1/σ and, under a robust
    // loss, by √ω: the IRLS-weighted normal matrix, the covariance of the
    // M-estimate at its weights): σ0² = 1 with the noise given, else the
    // variance factor (≈ 1 after the variance-component estimation).
    let sigma0_sq = if setup.estimated.is_empty() {
        Some(1.0)
    } else if dof > 0 {
        Some(variance_factor)
    } else {
        None
    };
    // Under a robust loss the sandwich covariance (`Svd::sandwich_variances`):
    // the IRLS-weighted normal matrix with σ0²·ω per row the noise model
    // describes, plus the observed pull of each flagged row; without flags
    // and weights it is σ0²·(JᵀWJ)⁺ as below.
    let var = match (robust, sigma0_sq) {
        (true, Some(s2)) if s2 > 0.0 => {
            let fa = problem.with_prior(z, f.clone());
            let mut c = vec![s2; fa.len()];
            let mut blocks = Vec::new();
            for ((&(s0, d), &w), &bad) in setup.spans.iter().zip(&passes.omega).zip(&flags) {
                for ci in &mut c[s0..s0 + d] {
                    *ci = if bad { 0.0 } else { s2 * w };
                }
                if bad {
                    blocks.push((s0, d));
                }
            }
            svd.sandwich_variances(tol, &c, &blocks, &fa)
                .into_iter()
                .map(|v| v / s2)
                .collect()
        }
        _ => svd.variances(tol),
    };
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
    } else if let Some(message) = passes.failure.take() {
        IdentifyStatus::Failed { message }
    } else if final_step > options.step_tolerance && !within_noise {
        IdentifyStatus::NotConverged {
            step: final_step,
            reason: match &passes.reason {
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
    Ok(Answer {
        f,
        obs,
        final_step,
        variance_factor,
        std_errors,
        status,
        leverage,
    })
}

/// The [`Identification`]: the answer's standardised residuals and
/// outliers, the identified model, target and frames, and the history.
#[allow(clippy::too_many_arguments)]
pub(super) fn assemble<M: KinematicModel + Clone>(
    setup: &Setup<'_, M>,
    problem: &Problem<'_, M>,
    passes: Passes,
    answer: Answer,
    before: f64,
    z0: &DVector<f64>,
    warnings: Vec<String>,
    clock: &Profile,
) -> Result<Identification<M>, CalibrationError> {
    let (options, kind) = (setup.options, setup.kind);
    let n = problem.data_rows();
    let z = &passes.z;
    let f = &answer.f;
    let omega = &passes.omega;
    let noise = passes.noise;
    // Standardised residuals and outliers.
    let h = &answer.leverage;
    let nw = setup.noise_weights(&noise);
    let mut residuals = Vec::with_capacity(setup.data.rows.len());
    let mut outliers = Vec::new();
    for (b, (&(s0, d), mrow)) in setup.spans.iter().zip(&setup.data.rows).enumerate() {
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
    let model = problem.model(z)?;
    let target_now = problem.target_point(z);
    let mut values = problem.free_values(z);
    if let Some(t) = target_now {
        values.extend(t.iter());
    }
    let frames_now = problem.frame_values(z).map(|[rhg, phg, rhh, phh]| {
        let count = setup.frames.map_or(0, |f| f.count);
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
            free_values: problem.free_values(z0),
        });
        let rec = passes.record.lock().map(|v| v.clone()).unwrap_or_default();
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
    for &c in &setup.present {
        sigma.set(c, noise.sigma(c));
    }
    let after = rms(&DVector::from_fn(n, |i, _| f[i] / problem.weights[i]));
    let obs = answer.obs;
    Ok(Identification {
        model,
        names: setup.names.clone(),
        free: setup.free.clone(),
        values,
        std_errors: answer.std_errors,
        target: target_now,
        rank: obs.rank,
        condition_number: obs.condition_number,
        observability: obs,
        iterations: passes.iterations,
        residual_rms_before: before,
        residual_rms_after: after,
        final_step: answer.final_step,
        status: answer.status,
        history,
        rows: n,
        gauge_fixed: setup.gauge_fixed.clone(),
        kinds: setup.kinds.clone(),
        frames: frames_now,
        frames_start: setup.frames_start,
        noise: NoiseEstimate {
            sigma,
            estimated: Channel::ALL.map(|c| setup.estimated.contains(&c)),
            variance_factor: answer.variance_factor,
            passes: passes.passes,
        },
        loss: options.loss,
        tikhonov_lambda: passes.lambda,
        residuals,
        outliers,
        warnings,
    })
}
