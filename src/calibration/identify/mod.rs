//! Parameter identification (section 5.2): the parameters that make the
//! model reproduce measured poses and readings, as an argmin least-squares
//! problem.
//!
//! **Unknowns.** The free parameters `u_F` (chosen by name), scaled:
//! `u_F = u⁰_F + s ⊙ z` with `u⁰` the start (nominal or `--params`) and `s`
//! the scales ([`super::scales`]); position-only measurements add the
//! target point `t` in {P} (three more unknowns, named `target.x/y/z`,
//! scaled by the default length scale). The others are held at `u⁰`.
//!
//! **Residuals** (`F = measured − model`, both offered):
//! - [`ResidualKind::Pose`], the seed's eqs. (5.3)–(5.12): for each
//!   measurement, forward kinematics of the model from the measured
//!   readings gives `X_j(u)`, and `F_j = W_j·(δp, δr)` with
//!   `(δp, δr) = X_j(u).deviation_to(X^m_j)` (eqs. 5.5–5.7, plate frame;
//!   translation first as every 6-vector of the crate, the seed's
//!   `(δr, δp)` with its halves swapped) and `W_j` the row weights
//!   (`1/σ` per channel, below). The
//!   Jacobian is `∂F_j/∂z = −W_j·∂δx/∂u·S`, the
//!   analytic pose-error Jacobian of
//!   [`crate::model::sensitivity::pose_error_jacobian`] (checked in tests
//!   against the seed's perturbation method, eq. 5.11). For position-only
//!   rows `F_j = c^m_j − (q + R t)` with `c^m` the measured target point.
//!   This is the right residual when the **pose measurement** carries the
//!   noise (the readings are exact): it is then the maximum-likelihood fit.
//! - [`ResidualKind::Inverse`]: the measured pose through inverse
//!   kinematics against the readings, `F_j = d^m_j − r(X^m_j; u)`, no
//!   forward kinematics; Jacobian `−∂r/∂u·S`. The right choice when the
//!   **readings** carry the noise and the poses are accurate, and much
//!   cheaper. Both have the same zero-residual solution on exact data.
//!
//! **Solvers.** argmin's `GaussNewton`, the crate's
//! [`crate::solve::LevenbergMarquardt`], and for rank-deficient problems
//! a truncated-SVD Gauss–Newton ([`super::tsvd`]) or Tikhonov rows toward
//! the nominal parameters with the tolerances as prior
//! (`√w·(u_F − u^n_F)/s`, appended to `F`) ([`Regularisation`]).
//!
//! **Weights and noise** ([`super::noise`]). Every residual row is
//! multiplied by `1/σ` of its channel (position, rotation, reading), so
//! the fit is the maximum-likelihood one for independent noise. Channels
//! whose σ is not given ([`IdentifyOptions::noise`]) are estimated from
//! the residuals by variance components (Helmert/Förstner): after each
//! weighted fit `σ_c² ← Σ_{i∈c} r_i²/Σ_{i∈c}(1 − h_ii)` with `h` the hat
//! matrix of the weighted Jacobian, refitting until the σ settle (one
//! channel alone needs no refit: its σ does not change the fit).
//!
//! **Robust losses** ([`loss`]): IRLS weights per measurement row from its
//! standardised residual; standardised residuals
//! `r_i/(σ_i·√(1 − h_ii))` of every row are returned, and rows whose sum
//! of squares passes the χ² 99.9 % quantile are flagged as outliers.
//!
//! **Frames** ([`frames`]): a closed-form registration (Horn/Umeyama)
//! gives the start of the tracker and target frames from any tracker pose.
//!
//! **Status.** After the solver stops, the Jacobian at the answer is
//! analysed ([`super::observability`]): its rank decides whether every
//! parameter is determined, a final Gauss–Newton step (truncated to the
//! rank) decides whether the answer is converged, and standard errors come
//! from the weighted fit: `cov(z) = σ0²·(JᵀJ)⁺` (`J` weighted) with
//! `σ0² = 1` when the noise is given, else `‖F‖²/(n − rank)`; one faer
//! SVD of the final Jacobian serves the step, the leverages and
//! `(JᵀJ)⁺`; the rank comes from [`super::observability`]. Status
//! `rank-deficient` whenever the Jacobian is (without regularisation),
//! whatever else failed; `std(u_c) = s_c·√cov(z)_cc`, none for parameters
//! in an undetermined combination or when `n = rank`.

pub mod frames;
pub mod loss;
mod problem;
pub mod sanity;

pub use frames::{identification_jacobian_with_frames, register, Frames, FRAME_NAMES};
pub use loss::Loss;

use super::measurements::Measurements;
use super::noise::{row_channels, Channel, NoiseModel};
use super::observability::{self, Observability, ObservabilityOptions};
use super::tsvd::TruncatedGaussNewton;
use super::CalibrationError;
use crate::model::{FkOptions, KinematicModel, ModelError};
use crate::pose::Pose;
use crate::solve::LevenbergMarquardt;
use argmin::core::{observers::ObserverMode, ArgminError, Executor, State, TerminationReason};
use argmin::solver::gaussnewton::GaussNewton;
use faer::Mat;
use nalgebra::{DMatrix, DVector, Vector3};
use problem::{unit_weights, Borrowed, FrameUnknowns, Problem, Recorder};
use serde::Serialize;
use std::sync::{Arc, Mutex};

pub use super::residual::ResidualKind;

/// The least-squares solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// argmin's Gauss–Newton (fails on a rank-deficient Jacobian).
    GaussNewton,
    /// [`LevenbergMarquardt`].
    #[default]
    LevenbergMarquardt,
}

/// How a rank-deficient problem is made well posed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum Regularisation {
    /// None: a rank-deficient Jacobian gives status `rank-deficient`.
    #[default]
    None,
    /// Truncated-SVD Gauss–Newton steps (replaces the method): singular
    /// values below `tolerance·σ_1` are left out; undetermined directions
    /// keep their start values.
    TruncatedSvd { tolerance: f64 },
    /// Tikhonov rows `√weight·(u_F − u^n_F)/s` toward the nominal
    /// parameters, the scales (tolerances) as the prior's widths.
    Tikhonov { weight: f64 },
}

/// Identification settings (plain data with [`Default`]).
#[derive(Debug, Clone, PartialEq)]
pub struct IdentifyOptions {
    /// Residual.
    pub residual: ResidualKind,
    /// Solver.
    pub method: Method,
    /// Regularisation.
    pub regularisation: Regularisation,
    /// Iteration limit.
    pub max_iterations: u64,
    /// Scales of all parameters (model order); `None`: default scales.
    pub scales: Option<DVector<f64>>,
    /// Relative weight `L` of rotation residuals (length unit per radian)
    /// at the start of the variance-component estimation when neither the
    /// position nor the rotation noise is given; `None`: the model's
    /// characteristic length.
    pub rotation_weight: Option<f64>,
    /// Per-channel 1σ noise; a channel not given is estimated from the
    /// residuals (variance components, see the module docs).
    pub noise: NoiseModel,
    /// Robust loss (IRLS per measurement row).
    pub loss: Loss,
    /// Scale of the robust loss, in σ (of a row's standardised residual).
    pub loss_scale: f64,
    /// Rank threshold and null-space cutoff.
    pub observability: ObservabilityOptions,
    /// Converged when the final truncated Gauss–Newton step has
    /// `‖δz‖∞ ≤ step_tolerance` (scaled units), or, with redundant data,
    /// when every component of it is below 1e-3 of its standard error.
    pub step_tolerance: f64,
    /// Start of the target point in {P} for position-only measurements
    /// (and of the target frame's translation for full-pose rows with
    /// [`IdentifyOptions::frames`] and a given `tracker_start`).
    pub target_start: Vector3<f64>,
    /// With [`IdentifyOptions::frames`]: a known start of the tracker frame
    /// `G` (pose of {B} in the tracker frame); `None`: closed-form
    /// registration ([`frames::register`]).
    pub tracker_start: Option<Pose>,
    /// Forward kinematics settings of the pose residual.
    pub fk: FkOptions,
    /// Record the residual at every iteration (one residual evaluation each).
    pub history: bool,
    /// Identify the tracker-to-{B} and target-to-{P} transforms too (12
    /// more unknowns, [`FRAME_NAMES`], for full-pose rows; 6 more, the
    /// tracker frame, for position-only rows, whose target point is
    /// `target.*`), from a closed-form registration or `tracker_start`.
    /// Their gauge freedom is fixed explicitly: the null space
    /// of the Jacobian at the start is computed, and as many free model
    /// parameters as it has directions are held at their start values,
    /// chosen by column-pivoted QR of the null-space basis (so that holding
    /// them removes every gauge direction); they are listed in
    /// [`Identification::gauge_fixed`].
    pub frames: bool,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        IdentifyOptions {
            residual: ResidualKind::Pose,
            method: Method::LevenbergMarquardt,
            regularisation: Regularisation::None,
            max_iterations: 50,
            scales: None,
            rotation_weight: None,
            noise: NoiseModel::default(),
            loss: Loss::Linear,
            loss_scale: 2.0,
            observability: ObservabilityOptions::default(),
            step_tolerance: 1e-8,
            target_start: Vector3::zeros(),
            tracker_start: None,
            fk: FkOptions::default(),
            history: true,
            frames: false,
        }
    }
}

impl IdentifyOptions {
    /// Check the settings.
    pub fn validate(&self) -> Result<(), CalibrationError> {
        let bad = |field: &'static str, message: String| {
            Err(CalibrationError::InvalidOption { field, message })
        };
        let show = crate::input::show;
        if self.max_iterations == 0 || self.max_iterations > 10_000 {
            return bad(
                "max_iterations",
                format!("must be in 1..=10000, got {}", self.max_iterations),
            );
        }
        if let Some(s) = &self.scales {
            if s.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                return bad("scales", "must be finite and positive".into());
            }
        }
        if let Some(w) = self.rotation_weight {
            if !(w.is_finite() && w > 0.0) {
                return bad(
                    "rotation_weight",
                    format!("must be positive, got {}", show(w)),
                );
            }
        }
        match self.regularisation {
            Regularisation::Tikhonov { weight }
                if !(weight.is_finite() && weight > 0.0 && weight < 1e12) =>
            {
                return bad(
                    "tikhonov_weight",
                    format!("must be in (0, 1e12), got {}", show(weight)),
                )
            }
            Regularisation::TruncatedSvd { tolerance } if !(tolerance > 0.0 && tolerance < 1.0) => {
                return bad(
                    "tsvd_tolerance",
                    format!(
                        "(relative truncation threshold) must be in (0, 1), got {}",
                        show(tolerance)
                    ),
                )
            }
            _ => {}
        }
        if !(self.step_tolerance.is_finite() && self.step_tolerance > 0.0) {
            return bad("step_tolerance", "must be positive".into());
        }
        if let Err((name, v)) = self.noise.validate() {
            let field = match name {
                "position" => "noise_position",
                "rotation" => "noise_rotation",
                _ => "noise_reading",
            };
            return bad(
                field,
                format!("must be finite and positive, got {}", show(v)),
            );
        }
        if !(self.loss_scale.is_finite() && self.loss_scale > 0.0) {
            return bad(
                "loss_scale",
                format!("must be positive, got {}", show(self.loss_scale)),
            );
        }
        if let Some(t) = &self.tracker_start {
            if t.to_vector().iter().any(|v| !v.is_finite()) {
                return bad("tracker_start", "must be finite".into());
            }
        }
        if self.target_start.iter().any(|v| !v.is_finite()) {
            return bad("target_start", "must be finite".into());
        }
        self.observability.validate()
    }
}

/// Outcome of an identification.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum IdentifyStatus {
    /// Every free parameter determined and the final step below tolerance.
    Converged,
    /// Converged with regularisation: the data determine `rank` of the
    /// combinations, the prior or the truncation the rest.
    ConvergedRegularised,
    /// The solver stopped (iteration limit, stall) with a final step above
    /// tolerance.
    NotConverged { step: f64, reason: String },
    /// The Jacobian at the answer is rank-deficient and no regularisation
    /// was asked for: only the base set is determined.
    RankDeficient { rank: usize, parameters: usize },
    /// A model evaluation or linear algebra step failed.
    Failed { message: String },
}

impl IdentifyStatus {
    /// Short name (`converged`, `not-converged`, …).
    pub fn name(&self) -> &'static str {
        match self {
            IdentifyStatus::Converged => "converged",
            IdentifyStatus::ConvergedRegularised => "converged-regularised",
            IdentifyStatus::NotConverged { .. } => "not-converged",
            IdentifyStatus::RankDeficient { .. } => "rank-deficient",
            IdentifyStatus::Failed { .. } => "failed",
        }
    }

    /// Whether the answer can be used as it is.
    pub fn is_success(&self) -> bool {
        matches!(
            self,
            IdentifyStatus::Converged | IdentifyStatus::ConvergedRegularised
        )
    }
}

/// One iteration of the history.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterationRecord {
    /// Iteration (0: the start).
    pub iteration: u64,
    /// RMS of the data residual (length unit).
    pub residual_rms: f64,
    /// The free parameters (model units), for parameter-error plots.
    #[serde(skip)]
    pub free_values: Vec<f64>,
}

/// The result of [`identify`].
#[derive(Debug, Clone)]
pub struct Identification<M> {
    /// The identified model (start values for the fixed parameters).
    pub model: M,
    /// Names of the unknowns (free parameters, then `target.*` if any).
    pub names: Vec<String>,
    /// Model indices of the free parameters.
    pub free: Vec<usize>,
    /// Identified values of the unknowns (model units: length unit, radians).
    pub values: Vec<f64>,
    /// Standard errors (same units); `None` where not determined.
    pub std_errors: Vec<Option<f64>>,
    /// The identified target point in {P} (position-only measurements).
    pub target: Option<Vector3<f64>>,
    /// Observability of the data Jacobian at the answer.
    pub observability: Observability,
    /// Rank of the data Jacobian.
    pub rank: usize,
    /// Its condition number (`None` if rank-deficient).
    pub condition_number: Option<f64>,
    /// Solver iterations.
    pub iterations: u64,
    /// RMS of the data residual at the start and at the answer.
    pub residual_rms_before: f64,
    /// See `residual_rms_before`.
    pub residual_rms_after: f64,
    /// The final truncated Gauss–Newton step, `‖δz‖∞` (scaled units).
    pub final_step: f64,
    /// Outcome.
    pub status: IdentifyStatus,
    /// Residual per iteration.
    pub history: Vec<IterationRecord>,
    /// Number of residuals.
    pub rows: usize,
    /// With [`IdentifyOptions::frames`]: the model parameters held at their
    /// start values to fix the gauge freedom of the frames.
    pub gauge_fixed: Vec<String>,
    /// What each unknown measures (same order as `names`): its unit in
    /// files (degrees for angles) and reports.
    pub kinds: Vec<crate::model::ParameterKind>,
    /// With [`IdentifyOptions::frames`]: the identified frames (their
    /// standard errors are those of the `tracker.*`, `plate_target.*` and
    /// `target.*` unknowns).
    pub frames: Option<Frames>,
    /// The frames' closed-form start (registration or `tracker_start`).
    pub frames_start: Option<Frames>,
    /// The noise model used: given or estimated, per channel.
    pub noise: NoiseEstimate,
    /// The robust loss used.
    pub loss: Loss,
    /// Per measurement: standardised residuals and outlier score.
    pub residuals: Vec<RowResidual>,
    /// The rows whose standardised residual is beyond the 99.9 % quantile
    /// of its χ² distribution.
    pub outliers: Vec<Outlier>,
    /// Things the user should know (a `--free` that holds more than the
    /// gauge needs, …).
    pub warnings: Vec<String>,
}

/// The noise model of a fit: per channel the σ used and whether it was
/// estimated (variance components) or given.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct NoiseEstimate {
    /// σ per channel (`None` for channels the data do not have).
    pub sigma: NoiseModel,
    /// Which channels were estimated from the residuals.
    pub estimated: [bool; 3],
    /// `‖W·r‖²/(n − rank)`: 1 when the noise model fits the residuals.
    pub variance_factor: f64,
    /// Variance-component / IRLS passes.
    pub passes: usize,
}

/// One measurement's standardised residuals `r_i/(σ_i·√(1 − h_ii))`
/// (`h` the hat matrix of the weighted fit).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RowResidual {
    /// Line in the file.
    pub line: usize,
    /// Data row, counted from 1.
    pub row: usize,
    /// Position components (pose and position-only rows).
    pub position: Option<[f64; 3]>,
    /// Rotation components (pose rows).
    pub rotation: Option<[f64; 3]>,
    /// Reading components (inverse residual).
    pub reading: Option<[f64; 6]>,
    /// RMS of the standardised components (≈ 1 for a row that fits).
    pub score: f64,
    /// The row's robust weight (1 without a robust loss).
    pub weight: f64,
}

/// A row flagged as an outlier.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outlier {
    /// Line in the file.
    pub line: usize,
    /// Data row, counted from 1.
    pub row: usize,
    /// Its [`RowResidual::score`].
    pub score: f64,
}

/// The scaled data Jacobian of `model` at `data` (rows as the residual of
/// `residual`, rotation rows multiplied by `rotation_weight`; columns
/// `free` scaled by `scales[free]`, then `target.*` for position-only
/// rows), for observability analyses. Multiply row `i` by
/// [`NoiseModel::row_weights`]`[i]` (divided by `rotation_weight` on
/// rotation rows, or pass `rotation_weight = 1`) for the noise-weighted one.
pub fn identification_jacobian<M: KinematicModel + Clone>(
    model: &M,
    data: &Measurements,
    free: &[usize],
    scales: &DVector<f64>,
    residual: ResidualKind,
    rotation_weight: f64,
    fk: &FkOptions,
) -> Result<DMatrix<f64>, CalibrationError> {
    let problem = Problem {
        start: model,
        u0: model.parameters(),
        free,
        scales: free.iter().map(|&k| scales[k]).collect(),
        data: &data.rows,
        kind: residual,
        weights: unit_weights(residual, &data.rows, rotation_weight),
        fk: *fk,
        target: (!data.all_poses())
            .then(|| (Vector3::zeros(), model.characteristic_length() * 1e-3)),
        prior: None,
        frames: None,
    };
    let z = DVector::zeros(problem.unknowns());
    Ok(problem.evaluate(&z, true)?.1.unwrap_or_default())
}

fn rms(f: &DVector<f64>) -> f64 {
    if f.is_empty() {
        0.0
    } else {
        f.norm() / (f.len() as f64).sqrt()
    }
}

/// One faer SVD of the final (weighted, augmented) Jacobian, shared by the
/// final step, the hat-matrix diagonal and the covariance.
struct Svd {
    /// Left singular vectors (rows × k), singular values, right vectors (p × k).
    u: DMatrix<f64>,
    s: Vec<f64>,
    v: DMatrix<f64>,
}

impl Svd {
    fn new(j: &DMatrix<f64>) -> Result<Svd, CalibrationError> {
        let (n, p) = j.shape();
        if n == 0 || p == 0 || j.iter().any(|v| !v.is_finite()) {
            return Err(CalibrationError::Linear(
                "the identification Jacobian is empty or not finite".into(),
            ));
        }
        let a = Mat::from_fn(n, p, |r, c| j[(r, c)]);
        let svd = if n >= p { a.thin_svd() } else { a.svd() }
            .map_err(|e| CalibrationError::Linear(format!("SVD did not converge: {e:?}")))?;
        let k = n.min(p);
        let sv = svd.S().column_vector();
        let (uu, vv) = (svd.U(), svd.V());
        Ok(Svd {
            u: DMatrix::from_fn(n, k, |r, c| uu[(r, c)]),
            s: (0..k).map(|i| sv[i].abs()).collect(),
            v: DMatrix::from_fn(p, k, |r, c| vv[(r, c)]),
        })
    }

    fn kept(&self, tol: f64) -> impl Iterator<Item = usize> + '_ {
        let smax = self.s.iter().cloned().fold(0.0, f64::max);
        (0..self.s.len()).filter(move |&i| self.s[i] > tol * smax && self.s[i] > 0.0)
    }

    /// The truncated Gauss–Newton step `−J⁺ f`.
    fn step(&self, f: &DVector<f64>, tol: f64) -> DVector<f64> {
        let mut step = DVector::zeros(self.v.nrows());
        for i in self.kept(tol) {
            let c = self.u.column(i).dot(f) / self.s[i];
            step -= self.v.column(i) * c;
        }
        step
    }

    /// Diagonal of the hat matrix `J J⁺` for the first `rows` rows.
    fn leverage(&self, rows: usize, tol: f64) -> Vec<f64> {
        let kept: Vec<usize> = self.kept(tol).collect();
        (0..rows)
            .map(|r| kept.iter().map(|&i| self.u[(r, i)].powi(2)).sum())
            .collect()
    }

    /// `diag((JᵀJ)⁺)`.
    fn variances(&self, tol: f64) -> Vec<f64> {
        let kept: Vec<usize> = self.kept(tol).collect();
        (0..self.v.nrows())
            .map(|c| {
                kept.iter()
                    .map(|&i| (self.v[(c, i)] / self.s[i]).powi(2))
                    .sum()
            })
            .collect()
    }
}

/// The χ² 99.9 % quantile for 3 and 6 degrees of freedom (a row's outlier
/// threshold).
fn chi2_999(d: usize) -> f64 {
    match d {
        3 => 16.266,
        6 => 22.458,
        _ => 10.828 * d as f64,
    }
}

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
        let obs = Recorder(record.clone(), offset);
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
                    .find(|(i, _)| *i > offset)
                    .map(|(i, z)| (*i - offset, z.clone()))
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
    let free: &[usize] = &free_owned;
    if free.is_empty() {
        return Err(CalibrationError::Selection(
            crate::model::SelectionError::Empty,
        ));
    }
    let scales: Vec<f64> = free.iter().map(|&k| scales_all[k]).collect();
    let prior = match options.regularisation {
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
    let tol = match options.regularisation {
        Regularisation::TruncatedSvd { tolerance } => tolerance,
        _ => options.observability.rank_tolerance,
    };
    // Passes: solve with the current weights, re-estimate the noise of the
    // channels not given (variance components) and the robust weights.
    let refit = options.loss != Loss::Linear || (!estimated.is_empty() && present.len() > 1);
    let max_passes = if refit { 30 } else { 1 };
    let mut omega: Vec<f64> = vec![1.0; data.rows.len()];
    let mut z = z0.clone();
    let mut iterations = 0;
    let mut reason = None;
    let mut failure = None;
    let mut passes = 0;
    let mut analysed: Option<(DVector<f64>, DMatrix<f64>, Svd)> = None;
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
        // The iteration limit holds per pass; a pass that reaches it ends
        // the passes (the status then says not-converged).
        let (zn, it, rs, fail) = solve(
            &problem,
            &z,
            options,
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
        let (f, j) = problem.evaluate(&z, true)?;
        let j = j.unwrap_or_default();
        let jaug = problem.with_prior_jacobian(j.clone());
        let svd = Svd::new(&jaug)?;
        let h = svd.leverage(n, tol);
        let raw: Vec<f64> = (0..n).map(|i| f[i] / problem.weights[i]).collect();
        let mut change: f64 = 0.0;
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
        analysed = Some((f, j, svd));
        // σ settled to 0.1 % (standard errors to 0.05 %).
        if change < 1e-3 || limit_reached {
            break;
        }
    }
    // Analyse the answer (at the last good iterate if the solver failed).
    let (f, j, svd) = match analysed {
        Some(a) => a,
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
    let obs = observability::analyse(&j, &names, data.rows.len(), &options.observability)?;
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
    let mut history = Vec::new();
    if options.history {
        history.push(IterationRecord {
            iteration: 0,
            residual_rms: before,
            free_values: problem.free_values(&z0),
        });
        let rec = record.lock().map(|v| v.clone()).unwrap_or_default();
        for (it, zi) in rec {
            if let Ok((fi, _)) = problem.evaluate(&zi, false) {
                let r = DVector::from_fn(n, |i, _| fi[i] / problem.weights[i]);
                history.push(IterationRecord {
                    iteration: it,
                    residual_rms: rms(&r),
                    free_values: problem.free_values(&zi),
                });
            }
        }
    }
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
