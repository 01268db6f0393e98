//! Identification settings: the solver, the regularisation and
//! [`IdentifyOptions`] (plain data with [`Default`] and `validate`).

use super::super::noise::NoiseModel;
use super::super::observability::ObservabilityOptions;
use super::super::CalibrationError;
use super::{Loss, ResidualKind};
use crate::model::FkOptions;
use crate::pose::Pose;
use nalgebra::{DVector, Vector3};
use serde::Serialize;

/// The least-squares solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// argmin's Gauss–Newton (fails on a rank-deficient Jacobian).
    GaussNewton,
    /// [`crate::solve::LevenbergMarquardt`].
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
    /// Tikhonov rows `λ·(u_F − u^n_F)/s` in the units of the whitened data
    /// rows (each `1/σ` of its channel), `λ` chosen at the start of every
    /// pass by generalised cross-validation on the linearised problem
    /// (`gcv_lambda` in the `svd` module), and the passes repeated until `λ` settles: the
    /// noise-aware default for rank-deficient sets (132 parameters of the
    /// accurate model). Parameters with a zero tolerance are held, not
    /// given a prior ([`IdentifyOptions::tolerances`]).
    TikhonovGcv,
    /// Truncated-SVD Gauss–Newton with a noise-aware cutoff: the
    /// directions whose singular value of the whitened, scaled Jacobian is
    /// above the Tikhonov weight GCV would choose (`gcv_truncation` in the
    /// `svd` module), on the problem linearised at the start of every
    /// pass, the passes repeated until it settles: the default of `tsvd`.
    /// (The previous rule, singular values above 1, truncated too much when
    /// the noise was estimated — the truncated signal inflated the σ
    /// estimate, which raised the cutoff — and predicted held-out poses up
    /// to 1.5× worse than the 42-parameter fit, issue 16 item 5.)
    TruncatedSvdNoise,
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
    /// Tolerances (prior widths) of all parameters (model order), as
    /// [`super::super::scales::raw_tolerances`] gives them: a parameter
    /// whose tolerance is exactly 0 is known exactly and is held at its
    /// start value whatever the free set says (a warning names it), so
    /// that no prior or default scale is invented for it (issue 16: a
    /// zero `base_theta` silently became a 1e-3 rad prior); `None`: none
    /// held. Finite and ≥ 0.
    pub tolerances: Option<DVector<f64>>,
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
    /// registration ([`super::frames::register`]).
    pub tracker_start: Option<Pose>,
    /// Forward kinematics settings of the pose residual.
    pub fk: FkOptions,
    /// Record the residual at every iteration (one residual evaluation each).
    pub history: bool,
    /// Identify the tracker-to-{B} and target-to-{P} transforms too (12
    /// more unknowns, [`super::FRAME_NAMES`], for full-pose rows; 6 more, the
    /// tracker frame, for position-only rows, whose target point is
    /// `target.*`), from a closed-form registration or `tracker_start`.
    /// Their gauge freedom is fixed explicitly: the null space
    /// of the Jacobian at the start is computed, and as many free model
    /// parameters as it has directions are held at their start values,
    /// chosen by column-pivoted QR of the null-space basis (so that holding
    /// them removes every gauge direction); they are listed in
    /// [`super::Identification::gauge_fixed`].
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
            tolerances: None,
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
        if let Some(t) = &self.tolerances {
            if t.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
                return bad("tolerances", "must be finite and non-negative".into());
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
