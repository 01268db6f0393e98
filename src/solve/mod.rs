//! Numerical solvers shared by the models: an allocation-free fixed-size
//! Newton solver for forward kinematics and a Levenberg–Marquardt solver
//! for argmin least-squares problems.

pub mod lm;
pub mod newton;

pub use lm::LevenbergMarquardt;
