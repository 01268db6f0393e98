//! Errors of design optimisation: a bad problem file or option, a failed
//! workspace computation, an empty start workspace, an unsolved convex
//! subproblem. One type for the whole SCP so that the CLI maps each to its
//! exit code and message.

use crate::input::FileError;
use crate::workspace::WorkspaceError;

/// Errors of design optimisation.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DesignError {
    /// A bad problem or platform file.
    #[error(transparent)]
    File(#[from] FileError),
    /// A workspace computation failed.
    #[error(transparent)]
    Workspace(#[from] WorkspaceError),
    /// An option is out of range.
    #[error("design option `{field}`: {message}")]
    InvalidOption {
        field: &'static str,
        message: String,
    },
    /// The start design has an empty workspace: there is no volume to grow.
    #[error("the start design {which} has an empty workspace (volume 0): no gradient to follow")]
    EmptyStart { which: String },
    /// clarabel did not solve a subproblem.
    #[error("the convex subproblem at iteration {iteration} of start {start} was not solved: clarabel status {status}")]
    Subproblem {
        start: usize,
        iteration: usize,
        status: String,
    },
}
