//! Sensitivity of the forward-kinematics pose to the model parameters: the
//! pose-error (identification) Jacobian of section 5.2.3, by implicit
//! differentiation, for any [`KinematicModel`].
//!
//! With the readings `d` held fixed, the pose `x(u)` solves `r(x, u) = d`.
//! Differentiating, `J_m·t + ∂r/∂u·du = 0`, so the base-frame twist of the
//! plate is `t = (v, ω) = −J_m⁻¹·∂r/∂u·du` ([`twist_jacobian`]). The pose
//! error of eqs. (5.5)–(5.7) from `x(u)` to `x(u + du)`, in the order of
//! [`deviation_rotation_first`] (`δx = (δr, δp)`, plate frame), is `δr = Rᵀω`,
//! `δp = Rᵀv`; hence `∂δx/∂u = −T·J_m⁻¹·∂r/∂u` with `T(v, ω) = (Rᵀω, Rᵀv)`
//! ([`pose_error_jacobian`]). One LU factorisation of the 6×6 `J_m` solves
//! all right-hand sides at once; scales multiply columns (no dense diagonal
//! matrix is formed).
//!
//! The seed computes these derivatives by perturbing each parameter and
//! solving forward kinematics again (eq. 5.11);
//! [`crate::model::check::perturbation_pose_error_jacobian`] is that method,
//! kept as the reference and benchmark baseline.

use super::{KinematicModel, ModelError};
use crate::pose::Pose;
use nalgebra::{DMatrix, Matrix6xX, Vector6};

/// `∂t/∂u_c = −J_m⁻¹·∂r/∂u_c` (base-frame twist `(v, ω)` per unit change of
/// each selected parameter), times `scales[c]` when given, as a 6×k matrix.
/// `columns` selects parameters (all when `None`); `scales` has one entry
/// per selected column. Singular `J_m` → [`ModelError::Singular`].
pub fn twist_jacobian<M: KinematicModel + ?Sized>(
    model: &M,
    pose: &Pose,
    columns: Option<&[usize]>,
    scales: Option<&[f64]>,
) -> Result<DMatrix<f64>, ModelError> {
    let jm = model.readings_jacobian(pose)?;
    let ju = model.parameter_jacobian(pose)?;
    let m = ju.ncols();
    let cols: Vec<usize> = match columns {
        Some(c) => {
            if let Some(&bad) = c.iter().find(|&&k| k >= m) {
                return Err(ModelError::BadInput(format!(
                    "parameter column {bad} out of range (the model has {m})"
                )));
            }
            c.to_vec()
        }
        None => (0..m).collect(),
    };
    if let Some(s) = scales {
        if s.len() != cols.len() {
            return Err(ModelError::BadInput(format!(
                "{} scales for {} columns",
                s.len(),
                cols.len()
            )));
        }
    }
    let mut rhs = Matrix6xX::zeros(cols.len());
    for (j, &c) in cols.iter().enumerate() {
        let f = scales.map_or(1.0, |s| s[j]);
        for r in 0..6 {
            rhs[(r, j)] = -f * ju[(r, c)];
        }
    }
    let lu = jm.lu();
    let singular = || ModelError::Singular {
        what: "pose sensitivity: singular manipulator Jacobian",
        iterations: 0,
        residual: f64::NAN,
    };
    if !lu.is_invertible() {
        return Err(singular());
    }
    let t = lu.solve(&rhs).ok_or_else(singular)?;
    if t.iter().any(|v| !v.is_finite()) {
        return Err(singular());
    }
    Ok(DMatrix::from_column_slice(6, cols.len(), t.as_slice()))
}

/// The pose-error (identification) Jacobian `∂δx/∂u = −T·J_m⁻¹·∂r/∂u` at
/// `pose` with the readings fixed, rows `(δr, δp)` in the plate frame as in
/// [`deviation_rotation_first`] (radians, length unit), one column per selected
/// parameter, each multiplied by its scale when given: `∂δx/∂z` for
/// `u = s ⊙ z`. See [`twist_jacobian`] for `columns` and `scales`.
pub fn pose_error_jacobian<M: KinematicModel + ?Sized>(
    model: &M,
    pose: &Pose,
    columns: Option<&[usize]>,
    scales: Option<&[f64]>,
) -> Result<DMatrix<f64>, ModelError> {
    let t = twist_jacobian(model, pose, columns, scales)?;
    let rt = pose.rotation.matrix().transpose();
    let mut out = DMatrix::zeros(6, t.ncols());
    for c in 0..t.ncols() {
        let v = rt * t.fixed_view::<3, 1>(0, c);
        let w = rt * t.fixed_view::<3, 1>(3, c);
        for k in 0..3 {
            out[(k, c)] = w[k];
            out[(k + 3, c)] = v[k];
        }
    }
    Ok(out)
}

/// The pose deviation of eqs. (5.5)–(5.7) in the dissertation's order
/// `(δr, δp)` — rotation first — which the identification Jacobian of
/// this module and the calibration residuals use (rows `0..3` rotation,
/// `3..6` translation). [`Pose::deviation_to`] returns the crate's
/// translation-first order `(δp, δr)`; this swaps the halves.
pub fn deviation_rotation_first(from: &Pose, to: &Pose) -> Vector6<f64> {
    let d = from.deviation_to(to);
    Vector6::new(d[3], d[4], d[5], d[0], d[1], d[2])
}
