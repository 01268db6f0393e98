//! The result of an identification: [`Identification`], its status, the
//! noise model used, per-row standardised residuals and outliers.

use super::super::noise::NoiseModel;
use super::super::observability::Observability;
use super::{Frames, Loss};
use nalgebra::Vector3;
use serde::Serialize;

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

/// The result of [`super::identify`].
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
    /// With [`super::IdentifyOptions::frames`]: the model parameters held at their
    /// start values to fix the gauge freedom of the frames.
    pub gauge_fixed: Vec<String>,
    /// What each unknown measures (same order as `names`): its unit in
    /// files (degrees for angles) and reports.
    pub kinds: Vec<crate::model::ParameterKind>,
    /// With [`super::IdentifyOptions::frames`]: the identified frames (their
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
    /// With [`super::Regularisation::TikhonovGcv`]: the weight `λ` of the
    /// prior rows (whitened units) chosen by GCV in the last pass.
    pub tikhonov_lambda: Option<f64>,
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
