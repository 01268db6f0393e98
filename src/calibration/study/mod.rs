//! The end-to-end calibration study of section 5.3 and chapter 6 (issue 11):
//! draw (or take) the actual parameters, simulate a measurement campaign on
//! a chosen, selected or random pose set with noise, identify the
//! parameters ([`identify`]), compensate random workspace targets with the
//! identified model (section 6.1) and report the pose errors before and
//! after (Figs. 6.1–6.3), the parameter errors against the number of poses
//! (Figs. 5.4, 5.6) and the gain of selected poses over random ones.
//!
//! Conventional model only (42 parameters `b1x … p6z, off1 … off6`, all of
//! them identified from full pose measurements, eqs. 5.3–5.12).
//!
//! Errors of a target: the platform with the *actual* parameters is driven
//! with readings computed by a model (nominal: "before", identified:
//! "after"); its pose is the actual model's forward kinematics of those
//! readings, compared with the target (position distance in the platform
//! unit, rotation angle in degrees).
//!
//! Noise: uniform in `±h` per coordinate (the seed's Cases 2 and 3), or
//! Gaussian with the same variance, `σ = h/√3` (a choice: the seed gives only
//! uniform noise; equal variance makes the two comparable). Orientation
//! noise is a small rotation `exp([ε]×)` after the true rotation, as in
//! [`super::simulate::measure`] (the campaign is its
//! [`super::simulate::measure_with`]). Gaussian draws are
//! [`crate::sampling::standard_normal`] (Box–Muller).

use super::identify::{identify, IdentifyOptions, IdentifyStatus};
use super::measurements::Measurements;
use super::select::{
    exchange, random_set, sample_candidates, scaled_blocks, CandidateOptions, Criterion,
    SelectOptions,
};
use super::CalibrationError;
use crate::input::{line_of, FileError};
use crate::model::{ConventionalModel, FkOptions, KinematicModel, ParameterKind};
use crate::platform::{Platform, PlatformError};
use crate::pose::Pose;
use crate::progress::Progress;
use crate::units::Unit;
use nalgebra::{DVector, Vector3, Vector6};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Largest number of measurement poses, targets, candidates, counts, seeds.
pub const MAX_POSES: usize = 2_000;
/// Largest number of compensated targets.
pub const MAX_STUDY_TARGETS: usize = 10_000;
/// Largest number of candidate poses.
pub const MAX_STUDY_CANDIDATES: usize = 20_000;
/// Largest number of pose counts in the convergence study.
pub const MAX_COUNTS: usize = 50;
/// Largest number of seeds per count.
pub const MAX_SEEDS: usize = 100;

/// The seed's Case 2 noise: ±0.0024 in position, ±0.0285° orientation (section 5.3).
pub const CASE2_POSITION_IN: f64 = 0.0024;
/// See [`CASE2_POSITION_IN`].
pub const CASE2_ANGLE_DEG: f64 = 0.0285;

mod campaign;
mod driver;
mod options;
mod schema;
mod work;

pub use campaign::*;
pub use driver::*;
pub use options::*;
pub use schema::*;
pub use work::*;
