//! Sensitivity of the forward-kinematics pose to the model parameters: the
//! pose-error (identification) Jacobian of section 5.2.3, by implicit
//! differentiation, for any [`KinematicModel`].
//!
//! With the readings `d` held fixed, the pose `x(u)` solves `r(x, u) = d`.
//! Differentiating, `J_m·t + ∂r/∂u·du = 0`, so the base-frame twist of the
//! plate is `t = (v, ω) = −J_m⁻¹·∂r/∂u·du` ([`twist_jacobian`]). The pose
//! error of eqs. (5.5)–(5.7) from `x(u)` to `x(u + du)`, translation first as
//! every 6-vector of the crate ([`Pose::deviation_to`]: `δx = (δp, δr)`,
//! plate frame), is `δp = Rᵀv`, `δr = Rᵀω`; hence `∂δx/∂u = −T·J_m⁻¹·∂r/∂u`
//! with `T(v, ω) = (Rᵀv, Rᵀω)` ([`pose_error_jacobian`]). The dissertation's
//! eqs. (5.5)–(5.7) and (5.11) write `δx = (δr, δp)`, rotation first: the
//! rows here are those of the seed with the two halves swapped (a row
//! permutation, which changes neither `JᵀJ` nor the singular values, so
//! neither the identification nor the selection criteria). One LU factorisation of the 6×6 `J_m` solves
//! all right-hand sides at once; scales multiply columns (no dense diagonal
//! matrix is formed).
//!
//! The seed computes these derivatives by perturbing each parameter and
//! solving forward kinematics again (eq. 5.11);
//! [`crate::model::check::perturbation_pose_error_jacobian`] is that method,
//! kept as the reference and benchmark baseline.

use super::{KinematicModel, ModelError};
use crate::pose::Pose;
use nalgebra::{DMatrix, Matrix6xX};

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
/// `pose` with the readings fixed, rows `(δp, δr)` in the plate frame as
/// [`Pose::deviation_to`] (length unit, radians), one column per selected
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
            out[(k, c)] = v[k];
            out[(k + 3, c)] = w[k];
        }
    }
    Ok(out)
}
