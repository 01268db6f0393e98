#![doc = include_str!("../README.md")]

pub mod calibration;
pub mod constraints;
pub mod design;
pub mod error;
pub mod estimate;
pub mod input;
pub mod model;
pub mod output;
pub mod platform;
pub mod pose;
pub mod poses;
pub mod progress;
pub mod report;
pub mod sampling;
pub mod solve;
pub mod tolerance;
pub mod units;
pub mod work;
pub mod workspace;

pub use error::{Error, ErrorKind, SolverStatus};
pub use model::{ConventionalModel, FkMethod, FkOptions, FkSolution, KinematicModel, ModelError};
pub use platform::{Platform, PlatformError};
pub use pose::Pose;
pub use units::Unit;
