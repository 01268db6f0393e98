//! The one error of the kinematic models and their solvers (a leaf: the
//! trait, forward kinematics and every model return it).

/// Errors of the kinematic models and their solvers.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum ModelError {
    /// An iterative solve stopped without meeting its tolerance.
    #[error("{what} did not converge after {iterations} iterations (residual {residual:.3e}, tolerance {tolerance:.3e})")]
    NotConverged {
        what: &'static str,
        iterations: usize,
        residual: f64,
        tolerance: f64,
    },
    /// A linear system of the solver was singular (e.g. a singular pose).
    #[error("{what}: singular Jacobian after {iterations} iterations (residual {residual:.3e})")]
    Singular {
        what: &'static str,
        iterations: usize,
        residual: f64,
    },
    /// The input had the wrong size or a non-finite value.
    #[error("{0}")]
    BadInput(String),
    /// A solver library failed for a reason of its own (not the model's).
    #[error("{0}")]
    Solver(String),
}
