//! Numerical solvers shared by the models: an allocation-free fixed-size
//! Newton solver for forward kinematics and a Levenberg–Marquardt solver
//! for argmin least-squares problems, and clarabel's conic programs in one
//! place ([`cone`]).

pub mod cone;
pub mod lm;
pub mod newton;

pub use lm::LevenbergMarquardt;
