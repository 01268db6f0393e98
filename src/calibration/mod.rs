//! Kinematic calibration (chapters 5 and 6): measurements, parameter
//! identification, observability, pose selection for identification and
//! accuracy compensation.
//!
//! Written once against [`crate::KinematicModel`], so it runs on either
//! model ([`crate::model::Model`] at run time). Parameters are chosen by
//! name ([`crate::KinematicModel::select_parameters`]) and scaled by their
//! tolerances or default scales ([`scales`]).

pub mod campaign;
pub mod compensate;
pub mod identify;
pub mod measurements;
pub mod noise;
pub mod observability;
pub mod pose_set;
pub mod precision;
pub mod reading;
pub mod residual;
pub mod scales;
pub mod select;
pub mod simulate;
pub mod study;
pub mod tsvd;
pub mod validation;
pub mod whitening;

pub use identify::{
    identification_jacobian, identification_jacobian_with_frames, identify, register, Frames,
    Identification, IdentifyOptions, IdentifyStatus, Loss, Method, NoiseEstimate, Outlier,
    Regularisation, ResidualKind, RowResidual, FRAME_NAMES,
};
pub use measurements::{Measurement, MeasurementLimits, Measurements, Observation};
pub use noise::{Channel, NoiseModel};
pub use observability::{analyse, Observability, ObservabilityOptions};
pub use reading::{Hints, MeasurementReader, ReadingError};
pub use validation::{validate, BeforeFrames, PredictionErrors, Validation};

use crate::model::{ModelError, SelectionError};

/// Errors of calibration (bad input or a failed linear algebra step); a
/// solve that runs but does not converge is a status, not an error.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum CalibrationError {
    /// A model evaluation failed (e.g. forward kinematics did not converge).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A bad parameter selection.
    #[error(transparent)]
    Selection(#[from] SelectionError),
    /// Fewer residuals than free parameters.
    #[error("{parameters} free parameters need at least {needed} measured poses ({per_pose} residuals each), got {got}; with {got} poses at most {rows} combinations are determined, and these {missing} are not: {unobservable}")]
    TooFewMeasurements {
        parameters: usize,
        needed: usize,
        per_pose: usize,
        got: usize,
        rows: usize,
        missing: usize,
        unobservable: String,
    },
    /// Inconsistent or out-of-range input.
    #[error("{0}")]
    BadInput(String),
    /// An option out of range: `field` is the option's name
    /// (`max_iterations`, `tsvd_tolerance`), which the message names in
    /// backticks (a program maps it to its own flag or key).
    #[error("`{field}` {message}")]
    InvalidOption {
        field: &'static str,
        message: String,
    },
    /// A linear algebra step failed.
    #[error("{0}")]
    Linear(String),
}
