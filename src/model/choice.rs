//! [`Model`]: the kinematic model chosen at run time (by the command line),
//! one type that implements [`KinematicModel`] including
//! [`KinematicModel::with_parameters`], so that generic code
//! (identification, observability) runs on whatever model the user picked.

use super::accurate::{AccurateModel, ParamsFile, ParamsMode};
use super::{ConventionalModel, KinematicModel, ModelError, ParameterKind};
use crate::input::FileError;
use crate::platform::Platform;
use crate::pose::Pose;
use crate::units::Unit;
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};
use std::path::Path;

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

/// Which of the two models (plain data; the command line's `--model`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelChoice {
    /// [`ConventionalModel`]: joints as points, 42 parameters.
    #[default]
    Conventional,
    /// [`AccurateModel`]: joint-link trains, 132 parameters.
    Accurate,
}

/// The default free set of the accurate model: its 42 conventional-equivalent
/// parameters (U-joint centre, ball-joint centre, offset of each leg; the
/// seed's Case 4).
pub const ACCURATE_DEFAULT_FREE: &str =
    "leg*.a0,leg*.d0,leg*.theta0,leg*.px,leg*.py,leg*.pz,leg*.off";

impl Model {
    /// The model `choice` of `platform`, with the values of the parameter
    /// file `params` when given (conventional names `b1x … off6` for the
    /// conventional model, `leg<j>.<name>` for the accurate one; see
    /// [`ParamsFile`]). Errors name the parameter file, its line and field.
    pub fn load(
        platform: &Platform,
        choice: ModelChoice,
        params: Option<&Path>,
    ) -> Result<Model, FileError> {
        let file = match params {
            Some(p) => Some(ParamsFile::from_file(p)?),
            None => None,
        };
        let in_file = |e: FileError| match params {
            Some(p) => e.in_file(p),
            None => e,
        };
        Ok(match (choice, &file) {
            (ModelChoice::Conventional, None) => {
                Model::Conventional(ConventionalModel::new(platform))
            }
            (ModelChoice::Conventional, Some(f)) => Model::Conventional(
                f.apply_conventional(&ConventionalModel::new(platform), platform.units())
                    .map_err(in_file)?,
            ),
            (ModelChoice::Accurate, None) => Model::Accurate(AccurateModel::new(platform)),
            (ModelChoice::Accurate, Some(f)) => {
                Model::Accurate(f.apply(platform).map_err(in_file)?)
            }
        })
    }

    /// Which model this is.
    pub fn choice(&self) -> ModelChoice {
        match self {
            Model::Conventional(_) => ModelChoice::Conventional,
            Model::Accurate(_) => ModelChoice::Accurate,
        }
    }

    /// The parameters identified by default (a [`KinematicModel::select_parameters`]
    /// pattern): all 42 of the conventional model, the 42
    /// conventional-equivalent ones of the accurate model.
    pub fn default_free(&self) -> &'static str {
        match self {
            Model::Conventional(_) => "*",
            Model::Accurate(_) => ACCURATE_DEFAULT_FREE,
        }
    }

    /// This model as a full parameter file in the platform's unit `units`
    /// (the file [`Model::load`] reads back to the same model).
    pub fn to_params_toml(&self, units: Unit) -> String {
        match self {
            Model::Conventional(m) => m.to_params_toml(ParamsMode::Full, units, units),
            Model::Accurate(m) => m.to_params_toml(ParamsMode::Full, units, units),
        }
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
