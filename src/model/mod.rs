//! Kinematic models of the platform.
//!
//! [`KinematicModel`] is the one description every analysis uses: leg readings
//! from a pose (inverse kinematics), the manipulator Jacobian, forward
//! kinematics, and the named parameter vector with its Jacobian. The
//! conventional model of chapter 2 / section 4.1 ([`ConventionalModel`])
//! implements it; accuracy analysis, identification, observability and
//! compensation are written once against the trait.

pub mod accurate;
pub mod check;
pub mod choice;
pub mod conventional;
pub mod error;
pub mod forward;
pub mod kinematic;
pub mod params;
pub mod sensitivity;

pub use choice::{Model, ModelChoice, ACCURATE_DEFAULT_FREE};
pub use conventional::ConventionalModel;
pub use error::ModelError;
pub use forward::{FkMethod, FkOptions, FkSolution};
pub use kinematic::{condition_number, KinematicModel};
pub use params::{ParameterKind, SelectionError};
