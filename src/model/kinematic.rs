//! The [`KinematicModel`] trait every analysis is written against, and the
//! manipulator Jacobian's condition number.

use super::error::ModelError;
use super::forward::{forward_kinematics, FkModel, FkOptions, FkSolution};
use super::params::{select, ParameterKind, SelectionError};
use crate::pose::Pose;
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

/// A kinematic model of a six-legged platform.
///
/// Sign and frame conventions:
/// - readings `r_i` are what the leg sensors read: actual leg length minus the
///   leg offset (`actual = reading + off`, Table C.1);
/// - Jacobians with respect to the pose are taken with respect to a twist
///   `(v, ω)` expressed in the base frame {B}, applied as in
///   [`Pose::moved_by`]: `q' = q + v`, `R' = exp([ω]×)·R`.
pub trait KinematicModel: Send + Sync {
    /// Inverse kinematics: the six leg readings at `pose`.
    fn readings(&self, pose: &Pose) -> Result<Vector6<f64>, ModelError>;

    /// The manipulator (inverse) Jacobian `∂r/∂(v, ω)`, 6×6, row `i` for leg `i`.
    fn readings_jacobian(&self, pose: &Pose) -> Result<Matrix6<f64>, ModelError>;

    /// Readings and Jacobian together (models may share work between them).
    fn readings_and_jacobian(
        &self,
        pose: &Pose,
    ) -> Result<(Vector6<f64>, Matrix6<f64>), ModelError> {
        Ok((self.readings(pose)?, self.readings_jacobian(pose)?))
    }

    /// The seed's start for forward kinematics, eq. (4.2): no rotation, the
    /// plate centre on the Z axis at the average actual leg length.
    fn seed_start(&self, readings: &Vector6<f64>) -> Pose;

    /// The start forward kinematics uses when none is given (except the
    /// seed's own procedure, which keeps [`KinematicModel::seed_start`]).
    /// Models with a cheaper close relative override it: the accurate model
    /// starts from the conventional solution with the same joint points.
    fn default_start(&self, readings: &Vector6<f64>) -> Pose {
        self.seed_start(readings)
    }

    /// The joint variables `(θ1, θ2, d3, θ4, θ5, θ6)` of each leg at `pose`
    /// (angles in radians), for models that describe the legs as joint
    /// chains; `None` for models that do not (the conventional model).
    fn joint_variables(&self, _pose: &Pose) -> Result<Option<[Vector6<f64>; 6]>, ModelError> {
        Ok(None)
    }

    /// Number of parameters.
    fn parameter_count(&self) -> usize;

    /// Names of the parameters, in the order of [`KinematicModel::parameters`].
    fn parameter_names(&self) -> Vec<String>;

    /// The parameter vector.
    fn parameters(&self) -> DVector<f64>;

    /// The nominal parameter vector (the design the actual one deviates from).
    fn nominal_parameters(&self) -> DVector<f64>;

    /// Actual minus nominal parameters.
    fn deviations(&self) -> DVector<f64> {
        self.parameters() - self.nominal_parameters()
    }

    /// The kind of each parameter, in the order of [`KinematicModel::parameters`].
    fn parameter_kinds(&self) -> Vec<ParameterKind>;

    /// A characteristic length of the model (platform unit): the mean
    /// distance of the nominal joint centres from the frame origins,
    /// `(Σ|b_i| + Σ|p_i|)/12`. Sets the default scales and the weight of
    /// rotation errors against position errors.
    fn characteristic_length(&self) -> f64;

    /// Short name of the model (`conventional`, `accurate`), for messages.
    fn model_name(&self) -> &'static str;

    /// Default scale of each parameter ([`ParameterKind::default_scale`]
    /// at [`KinematicModel::characteristic_length`]).
    fn default_scales(&self) -> DVector<f64> {
        let l = self.characteristic_length();
        let kinds = self.parameter_kinds();
        DVector::from_fn(kinds.len(), |i, _| kinds[i].default_scale(l))
    }

    /// The indices of the parameters named by `spec` (comma-separated names
    /// and globs, [`super::params::select`]).
    fn select_parameters(&self, spec: &str) -> Result<Vec<usize>, SelectionError> {
        select(&self.parameter_names(), spec, self.model_name())
    }

    /// A copy of the model with another parameter vector.
    fn with_parameters(&self, parameters: &DVector<f64>) -> Result<Self, ModelError>
    where
        Self: Sized;

    /// `∂r/∂u`, the 6×m Jacobian of the readings with respect to the
    /// parameters at a fixed pose.
    fn parameter_jacobian(&self, pose: &Pose) -> Result<DMatrix<f64>, ModelError>;

    /// Forward kinematics from readings: see [`forward_kinematics`].
    fn forward(
        &self,
        readings: &Vector6<f64>,
        start: Option<&Pose>,
        options: &FkOptions,
    ) -> Result<FkSolution, ModelError> {
        forward_kinematics(self, readings, start, options)
    }
}

/// Forward kinematics needs only the readings, their Jacobian and the
/// starts of a model: every kinematic model has them.
impl<M: KinematicModel + ?Sized> FkModel for M {
    #[inline]
    fn readings(&self, pose: &Pose) -> Result<Vector6<f64>, ModelError> {
        KinematicModel::readings(self, pose)
    }

    #[inline]
    fn readings_jacobian(&self, pose: &Pose) -> Result<Matrix6<f64>, ModelError> {
        KinematicModel::readings_jacobian(self, pose)
    }

    #[inline]
    fn readings_and_jacobian(
        &self,
        pose: &Pose,
    ) -> Result<(Vector6<f64>, Matrix6<f64>), ModelError> {
        KinematicModel::readings_and_jacobian(self, pose)
    }

    #[inline]
    fn seed_start(&self, readings: &Vector6<f64>) -> Pose {
        KinematicModel::seed_start(self, readings)
    }

    #[inline]
    fn default_start(&self, readings: &Vector6<f64>) -> Pose {
        KinematicModel::default_start(self, readings)
    }
}

/// Condition number of the manipulator Jacobian with its rotational columns
/// scaled by a characteristic length `scale` (so that it does not depend on
/// the length unit): `σ_max/σ_min` of `J·diag(1,1,1,1/s,1/s,1/s)`.
/// Infinite at a singular pose.
pub fn condition_number(jacobian: &Matrix6<f64>, scale: f64) -> f64 {
    let mut j = *jacobian;
    for c in 3..6 {
        for r in 0..6 {
            j[(r, c)] /= scale;
        }
    }
    let s = j.singular_values();
    let max = s.max();
    let min = s.min();
    if min <= max * 1e-15 {
        f64::INFINITY
    } else {
        max / min
    }
}
