//! Whitening of the identification Jacobian by the measurement noise
//! (issue 17): the 6×6 covariance of one pose's residual rows and the
//! whitened Jacobian `J̃ = diag(C_j⁻¹)·J` that [`super::precision`]
//! analyses (the derivation is in that module's docs, "Whitening").

use super::noise::NoiseModel;
use super::CalibrationError;
use nalgebra::{DMatrix, Matrix6};

/// The 6×6 covariance of one pose's residual rows `(δp, L·δr)`
/// ([`super::precision`]'s docs): `noise.position` and `noise.rotation` must be given; `readings`
/// is `G_j = ∂F_j/∂d`, used when `noise.reading` is given.
pub fn pose_covariance(
    noise: &NoiseModel,
    rotation_weight: f64,
    readings: Option<&Matrix6<f64>>,
) -> Result<Matrix6<f64>, CalibrationError> {
    let (Some(sp), Some(sr)) = (noise.position, noise.rotation) else {
        return Err(CalibrationError::BadInput(
            "the noise model needs a position and a rotation σ".into(),
        ));
    };
    if let Err((name, v)) = noise.validate() {
        return Err(CalibrationError::BadInput(format!(
            "noise {name} σ must be finite and positive, got {v}"
        )));
    }
    if !(rotation_weight.is_finite() && rotation_weight > 0.0) {
        return Err(CalibrationError::BadInput(format!(
            "rotation weight must be positive, got {rotation_weight}"
        )));
    }
    let lr = rotation_weight * sr;
    let mut c = Matrix6::from_diagonal(&nalgebra::Vector6::new(
        sp * sp,
        sp * sp,
        sp * sp,
        lr * lr,
        lr * lr,
        lr * lr,
    ));
    if let (Some(sd), Some(g)) = (noise.reading, readings) {
        c += g * g.transpose() * (sd * sd);
    }
    Ok(c)
}

/// `J̃ = diag(C_j⁻¹)·J` for the per-pose covariances of [`pose_covariance`]
/// (`readings`: the 6s×6 matrix of the `G_j` stacked, or `None`).
pub fn whiten(
    j: &DMatrix<f64>,
    readings: Option<&DMatrix<f64>>,
    noise: &NoiseModel,
    rotation_weight: f64,
) -> Result<DMatrix<f64>, CalibrationError> {
    let (n, m) = (j.nrows(), j.ncols());
    if n == 0 || n % 6 != 0 {
        return Err(CalibrationError::BadInput(format!(
            "the Jacobian has {n} rows, not six a pose"
        )));
    }
    if let Some(g) = readings {
        if g.nrows() != n || g.ncols() != 6 {
            return Err(CalibrationError::BadInput(format!(
                "the reading sensitivities are {}×{}, expected {n}×6",
                g.nrows(),
                g.ncols()
            )));
        }
    }
    let mut out = DMatrix::zeros(n, m);
    for p in 0..n / 6 {
        let g: Option<Matrix6<f64>> = readings.map(|g| g.fixed_view::<6, 6>(6 * p, 0).into_owned());
        let cov = pose_covariance(noise, rotation_weight, g.as_ref())?;
        let chol = cov.cholesky().ok_or_else(|| {
            CalibrationError::Linear(format!(
                "the noise covariance of pose {} is singular",
                p + 1
            ))
        })?;
        let block = j.rows(6 * p, 6).into_owned();
        let w = chol
            .l()
            .solve_lower_triangular(&block)
            .ok_or_else(|| CalibrationError::Linear(format!("whitening pose {} failed", p + 1)))?;
        out.rows_mut(6 * p, 6).copy_from(&w);
    }
    Ok(out)
}
