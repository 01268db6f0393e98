//! First-order propagation of the tolerances to the pose deviation: the
//! identification-type Jacobian of the deviation with respect to the
//! parameters, and the covariance `J Σ_u Jᵀ` it carries.

use crate::model::{KinematicModel, ModelError};
use crate::pose::Pose;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// First-order propagation at one pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FirstOrder {
    /// Covariance of `(δp, δr)` (plate frame of the commanded pose):
    /// `J Σ_u Jᵀ` with `Σ_u = diag(h_i²/3)` (uniform on `[−h_i, h_i]`).
    pub covariance: [[f64; 6]; 6],
    /// Standard deviations of `[dx, dy, dz, dl, dR, dP, dY]`, where `dl`
    /// stands for `√E[dl²] = √tr Σ_pp`.
    pub std: [f64; 7],
}

/// The identification-type Jacobian `∂(δp, δr)/∂u` (6×m) at `pose` for the
/// model's parameters: readings fixed, `J_m δt + (∂r/∂u) δu = 0` gives the
/// base-frame twist `δt = (v, ω) = −J_m⁻¹ (∂r/∂u) δu`
/// ([`crate::model::sensitivity::twist_jacobian`]: one LU factorisation and
/// one solve of all m right-hand sides), and the deviation of
/// eqs. (5.5)–(5.7) in the plate frame is `(Rᵀv, Rᵀω)` (translation first,
/// the order of [`Pose::deviation_to`]): the identification Jacobian
/// [`crate::model::sensitivity::pose_error_jacobian`] of every parameter.
pub fn error_jacobian<M: KinematicModel + ?Sized>(
    model: &M,
    pose: &Pose,
) -> Result<DMatrix<f64>, ModelError> {
    crate::model::sensitivity::pose_error_jacobian(model, pose, None, None)
}

/// First-order propagation of the tolerance covariance to the pose
/// deviation at `pose`, linearised at the parameters of `model` (pass the
/// nominal model). `half_widths` has one entry per parameter. The
/// covariance is `(J D)(J D)ᵀ` with the columns of `J` scaled by
/// `D = diag(h_i/√3)` (no dense diagonal matrix).
pub fn first_order<M: KinematicModel + ?Sized>(
    model: &M,
    pose: &Pose,
    half_widths: &DVector<f64>,
) -> Result<FirstOrder, ModelError> {
    let mut js = error_jacobian(model, pose)?;
    if half_widths.len() != js.ncols() {
        return Err(ModelError::BadInput(format!(
            "{} half-widths for a model of {} parameters",
            half_widths.len(),
            js.ncols()
        )));
    }
    for (mut col, h) in js.column_iter_mut().zip(half_widths.iter()) {
        col *= h / 3f64.sqrt();
    }
    let cov = &js * js.transpose();
    let sd = |k: usize| cov[(k, k)].max(0.0).sqrt();
    let std = [
        sd(0),
        sd(1),
        sd(2),
        (cov[(0, 0)] + cov[(1, 1)] + cov[(2, 2)]).max(0.0).sqrt(),
        sd(5),
        sd(4),
        sd(3),
    ];
    Ok(FirstOrder {
        covariance: std::array::from_fn(|a| std::array::from_fn(|b| cov[(a, b)])),
        std,
    })
}
