//! Errors of design optimisation: a bad problem file or option, a failed
//! workspace computation, an empty start workspace, an unsolved convex
//! subproblem. One type for the whole SCP so that the CLI maps each to its
//! exit code and message.

use crate::input::FileError;
use crate::solve::cone::ConeError;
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
    #[error(
        "the convex subproblem at iteration {iteration} of start {start} was not solved: {status}"
    )]
    Subproblem {
        start: usize,
        iteration: usize,
        status: SubproblemStatus,
    },
}

/// How a convex subproblem of the SCP failed (typed, so a caller matches
/// the status rather than a message).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SubproblemStatus {
    /// The cone program failed ([`crate::solve::cone`]: a setup error, a
    /// status other than `Solved`/`AlmostSolved` with its iterations and
    /// residuals, or a non-finite solution).
    Cone(ConeError),
    /// The min-norm problem of a gradient sample failed (its message).
    MinNorm(String),
}

impl std::fmt::Display for SubproblemStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SubproblemStatus::Cone(e) => write!(f, "clarabel: {e}"),
            SubproblemStatus::MinNorm(m) => write!(f, "min-norm subproblem: {m}"),
        }
    }
}
