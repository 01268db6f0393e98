//! [`Model`]: the kinematic model chosen at run time (by the command line),
//! one type that implements [`KinematicModel`] including
//! [`KinematicModel::with_parameters`], so that generic code
//! (identification, observability) runs on whatever model the user picked.

use super::accurate::AccurateModel;
use super::{ConventionalModel, KinematicModel, ModelError, ParameterKind};
use crate::pose::Pose;
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

/// One of the two models, dispatched at run time. Not boxed: the accurate
/// variant is large, but a boxed one would put a pointer chase on every
/// readings call of the identification hot loop.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum Model {
    /// Joints as points, 42 parameters (chapter 2, section 4.1).
    Conventional(ConventionalModel),
    /// Joint-link trains, 132 parameters (chapter 3).
    Accurate(AccurateModel),
}

impl From<ConventionalModel> for Model {
    fn from(m: ConventionalModel) -> Self {
        Model::Conventional(m)
    }
}

impl From<AccurateModel> for Model {
    fn from(m: AccurateModel) -> Self {
        Model::Accurate(m)
    }
}

macro_rules! both {
    ($self:expr, $m:ident => $e:expr) => {
        match $self {
            Model::Conventional($m) => $e,
            Model::Accurate($m) => $e,
        }
    };
}

impl KinematicModel for Model {
    #[inline]
    fn readings(&self, pose: &Pose) -> Result<Vector6<f64>, ModelError> {
        both!(self, m => m.readings(pose))
    }
    fn readings_jacobian(&self, pose: &Pose) -> Result<Matrix6<f64>, ModelError> {
        both!(self, m => m.readings_jacobian(pose))
    }
    #[inline]
    fn readings_and_jacobian(
        &self,
        pose: &Pose,
    ) -> Result<(Vector6<f64>, Matrix6<f64>), ModelError> {
        both!(self, m => m.readings_and_jacobian(pose))
    }
    fn seed_start(&self, readings: &Vector6<f64>) -> Pose {
        both!(self, m => m.seed_start(readings))
    }
    fn default_start(&self, readings: &Vector6<f64>) -> Pose {
        both!(self, m => m.default_start(readings))
    }
    fn joint_variables(&self, pose: &Pose) -> Result<Option<[Vector6<f64>; 6]>, ModelError> {
        both!(self, m => m.joint_variables(pose))
    }
    fn parameter_count(&self) -> usize {
        both!(self, m => m.parameter_count())
    }
    fn parameter_names(&self) -> Vec<String> {
        both!(self, m => m.parameter_names())
    }
    fn parameters(&self) -> DVector<f64> {
        both!(self, m => m.parameters())
    }
    fn nominal_parameters(&self) -> DVector<f64> {
        both!(self, m => KinematicModel::nominal_parameters(m))
    }
    fn parameter_kinds(&self) -> Vec<ParameterKind> {
        both!(self, m => m.parameter_kinds())
    }
    fn characteristic_length(&self) -> f64 {
        both!(self, m => m.characteristic_length())
    }
    fn model_name(&self) -> &'static str {
        both!(self, m => m.model_name())
    }
    fn with_parameters(&self, parameters: &DVector<f64>) -> Result<Self, ModelError> {
        Ok(match self {
            Model::Conventional(m) => Model::Conventional(m.with_parameters(parameters)?),
            Model::Accurate(m) => Model::Accurate(m.with_parameters(parameters)?),
        })
    }
    fn parameter_jacobian(&self, pose: &Pose) -> Result<DMatrix<f64>, ModelError> {
        both!(self, m => m.parameter_jacobian(pose))
    }
}
