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
//! neither the identification nor the selection criteria). One inverse of the 6×6 `J_m` serves all
//! right-hand sides; scales multiply columns (no dense diagonal
//! matrix is formed).
//!
//! The seed computes these derivatives by perturbing each parameter and
//! solving forward kinematics again (eq. 5.11);
//! [`crate::model::check::perturbation_pose_error_jacobian`] is that method,
//! kept as the reference and benchmark baseline.

use super::{KinematicModel, ModelError};
use crate::pose::Pose;
use nalgebra::{DMatrix, Vector6};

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
    let every: Vec<usize>;
    let cols: &[usize] = match columns {
        Some(c) => {
            if let Some(&bad) = c.iter().find(|&&k| k >= m) {
                return Err(ModelError::BadInput(format!(
                    "parameter column {bad} out of range (the model has {m})"
                )));
            }
            c
        }
        None => {
            every = (0..m).collect();
            &every
        }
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
    let singular = || ModelError::Singular {
        what: "pose sensitivity: singular manipulator Jacobian",
        iterations: 0,
        residual: f64::NAN,
    };
    // `J_m⁻¹` once (fixed-size LU), then one fixed-size product a column:
    // the LU's solve with a dynamically sized right-hand side was most of
    // an identification Jacobian (issue 16 item 7).
    let inv = jm.try_inverse().ok_or_else(singular)?;
    let mut t = DMatrix::zeros(6, cols.len());
    for (j, &c) in cols.iter().enumerate() {
        let f = scales.map_or(1.0, |s| s[j]);
        let b = inv * Vector6::from_fn(|r, _| -f * ju[(r, c)]);
        if b.iter().any(|v| !v.is_finite()) {
            return Err(singular());
        }
        t.column_mut(j).copy_from(&b);
    }
    Ok(t)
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
    let mut t = twist_jacobian(model, pose, columns, scales)?;
    let rt = pose.rotation.matrix().transpose();
    for mut col in t.column_iter_mut() {
        let v = rt * col.fixed_rows::<3>(0);
        let w = rt * col.fixed_rows::<3>(3);
        col.fixed_rows_mut::<3>(0).copy_from(&v);
        col.fixed_rows_mut::<3>(3).copy_from(&w);
    }
    Ok(t)
}
