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
//! matrix of the weighted Jacobian, refitting until the σ settle to [`driver::PASS_TOLERANCE`] (one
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

mod analysis;
pub mod driver;
pub mod frames;
pub mod loss;
pub mod options;
mod passes;
mod problem;
mod profile;
pub mod result;
pub mod sanity;
mod setup;
mod svd;
pub mod work;

pub use driver::identify;
pub use frames::{identification_jacobian_with_frames, register, Frames, FRAME_NAMES};
pub use loss::Loss;
pub use options::{IdentifyOptions, Method, Regularisation};
pub use result::{
    Identification, IdentifyStatus, IterationRecord, NoiseEstimate, Outlier, RowResidual,
};
pub use work::{check_identify_work, identify_columns, identify_estimate, plan_identify};

use super::measurements::Measurements;
use super::CalibrationError;
use crate::model::{FkOptions, KinematicModel};
use nalgebra::{DMatrix, DVector, Vector3};
use problem::{unit_weights, Problem};

pub use super::residual::ResidualKind;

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
        cache: Default::default(),
    };
    let z = DVector::zeros(problem.unknowns());
    Ok(problem.evaluate(&z, true)?.1.unwrap_or_default())
}
