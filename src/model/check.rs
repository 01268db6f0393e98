//! Finite-difference references for the analytic Jacobians of any
//! [`KinematicModel`]: the one checker the tests and benchmarks share.
//!
//! - [`readings_jacobian_fd`]: `∂r/∂(v, ω)` by central differences along
//!   the twist of [`Pose::moved_by`];
//! - [`parameter_jacobian_fd`]: `∂r/∂u` by central differences;
//! - [`perturbation_pose_error_jacobian`]: the seed's perturbation method
//!   for the identification Jacobian, eq. (5.11): each parameter perturbed
//!   in turn, forward kinematics solved again, and the pose error of
//!   eqs. (5.5)–(5.7) between the perturbed and the unperturbed solutions
//!   divided by the perturbation (here central, `(δx₊ − δx₋)/(2δu)`, for
//!   second-order accuracy; the seed's one-sided form has the same cost
//!   per column plus one solve).

use super::forward::forward_kinematics;
use super::{FkOptions, KinematicModel, ModelError};
use crate::pose::Pose;
use nalgebra::{DMatrix, Matrix6, Vector6};

/// `∂r/∂(v, ω)` by central differences with step `h` (length unit and
/// radians).
pub fn readings_jacobian_fd<M: KinematicModel + ?Sized>(
    model: &M,
    pose: &Pose,
    h: f64,
) -> Result<Matrix6<f64>, ModelError> {
    let mut j = Matrix6::zeros();
    for k in 0..6 {
        let mut t = Vector6::zeros();
        t[k] = h;
        let d = (model.readings(&pose.moved_by(&t))? - model.readings(&pose.moved_by(&-t))?)
            / (2.0 * h);
        j.set_column(k, &d);
    }
    Ok(j)
}

/// `∂r/∂u` (6 × m) by central differences, parameter `k` stepped by
/// `h·scale_k` with the model's [`KinematicModel::default_scales`].
pub fn parameter_jacobian_fd<M: KinematicModel>(
    model: &M,
    pose: &Pose,
    h: f64,
) -> Result<DMatrix<f64>, ModelError> {
    let u = model.parameters();
    let s = model.default_scales();
    let mut j = DMatrix::zeros(6, u.len());
    for k in 0..u.len() {
        let step = h * s[k];
        let mut up = u.clone();
        let mut um = u.clone();
        up[k] += step;
        um[k] -= step;
        let d = (model.with_parameters(&up)?.readings(pose)?
            - model.with_parameters(&um)?.readings(pose)?)
            / (2.0 * step);
        j.set_column(k, &d);
    }
    Ok(j)
}

/// The identification Jacobian by the seed's perturbation method, eq.
/// (5.11), with the rows `(δp, δr)` of [`Pose::deviation_to`] (the seed's
/// `(δr, δp)` with the halves swapped, as everywhere in the crate), one column per
/// parameter of `columns`, each parameter `u_c` stepped by `h·scales[c]`
/// and the column multiplied by `scales[c]` (so it compares with
/// [`super::sensitivity::pose_error_jacobian`] called with the same scales).
/// Forward kinematics of the perturbed models starts from `pose`, which
/// must be the model's solution for `readings`. Two forward kinematics
/// solutions a column.
pub fn perturbation_pose_error_jacobian<M: KinematicModel>(
    model: &M,
    pose: &Pose,
    readings: &Vector6<f64>,
    columns: &[usize],
    scales: &[f64],
    h: f64,
    fk: &FkOptions,
) -> Result<DMatrix<f64>, ModelError> {
    if scales.len() != columns.len() {
        return Err(ModelError::BadInput(format!(
            "{} scales for {} columns",
            scales.len(),
            columns.len()
        )));
    }
    let u = model.parameters();
    let mut j = DMatrix::zeros(6, columns.len());
    for (c, (&k, &s)) in columns.iter().zip(scales).enumerate() {
        let step = h * s;
        let mut up = u.clone();
        let mut um = u.clone();
        up[k] += step;
        um[k] -= step;
        let xp = forward_kinematics(&model.with_parameters(&up)?, readings, Some(pose), fk)?.pose;
        let xm = forward_kinematics(&model.with_parameters(&um)?, readings, Some(pose), fk)?.pose;
        let d = (pose.deviation_to(&xp) - pose.deviation_to(&xm)) / (2.0 * h);
        j.set_column(c, &d);
    }
    Ok(j)
}
