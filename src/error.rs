//! The library's one error type, [`Error`], that every wing's error converts
//! into (`?` works across wings), and what a caller needs to act on it: its
//! [`ErrorKind`] (bad input, a bad option value, a failed computation, an
//! output that cannot be written), the exit code a program maps it to, and
//! where the problem is — the file, line and field of a bad file, or the
//! *field* of a bad option (`count`, `free`, `tsvd_tolerance`; never a
//! command-line flag: the command line maps fields to its flags in one table).
//!
//! The wing errors ([`FileError`], [`ModelError`], [`CalibrationError`], …)
//! stay the precise types their functions return; [`Error`] wraps each one
//! unchanged with `#[from]` (no conversion through strings) and classifies it
//! by matching on its variants.

use crate::calibration::reading::ReadingError;
use crate::calibration::select::SelectError;
use crate::calibration::CalibrationError;
use crate::design::stationarity::StationarityError;
use crate::design::synthesis::SynthesisError;
use crate::design::DesignError;
use crate::input::FileError;
use crate::model::params::SelectionError;
use crate::model::ModelError;
use crate::platform::PlatformError;
use crate::report::workspace::WorkspaceReportError;
use crate::report::ReportError;
use crate::tolerance::ToleranceError;
use crate::workspace::WorkspaceError;
use std::path::Path;

/// What kind of failure an [`Error`] is: decides the exit code of a program
/// (bad input of any kind 2, a failed computation 1) and the `kind` of a
/// JSON error object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ErrorKind {
    /// An input file cannot be used (unreadable, malformed, a value out of
    /// range): the error names the file, and the line and field when known.
    File,
    /// A value given to a function (an option, a count, a parameter set) is
    /// out of range or inconsistent: the error names its field when known.
    Invalid,
    /// A computation ran and failed (did not converge, a singular system, a
    /// solver status other than solved): the inputs were acceptable.
    Failed,
    /// An output path cannot be used (exists, its folder does not, not
    /// writable), found before any work.
    Output,
    /// Writing an output failed after the work was done (disk full, …).
    Write,
}

impl ErrorKind {
    /// The process exit code a program maps this kind to: 2 for bad input
    /// (a file, a value, an output path), 1 for a failed computation or a
    /// write that failed after the work.
    pub fn exit_code(self) -> u8 {
        match self {
            ErrorKind::File | ErrorKind::Invalid | ErrorKind::Output => 2,
            ErrorKind::Failed | ErrorKind::Write => 1,
        }
    }

    /// The kind's name in a JSON error object (`file`, `invalid`, `failed`,
    /// `output`, `write`).
    pub fn as_str(self) -> &'static str {
        match self {
            ErrorKind::File => "file",
            ErrorKind::Invalid => "invalid",
            ErrorKind::Failed => "failed",
            ErrorKind::Output => "output",
            ErrorKind::Write => "write",
        }
    }
}

/// The status of a solver run that did not succeed, typed (not a string):
/// what a caller branches on, printed in words.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum SolverStatus {
    /// Solved to the requested accuracy.
    Solved,
    /// Solved to a reduced accuracy (clarabel's `AlmostSolved`).
    AlmostSolved,
    /// The problem was proved infeasible (primal infeasible).
    Infeasible,
    /// The problem was proved unbounded (dual infeasible).
    Unbounded,
    /// The iteration limit was reached.
    MaxIterations,
    /// The time limit was reached.
    MaxTime,
    /// The solver met a numerical error (e.g. a singular factorisation).
    NumericalError,
    /// The solver stopped making progress.
    InsufficientProgress,
    /// The solver could not be set up (bad dimensions or data).
    SetupFailed,
    /// The solution had a NaN or infinite entry.
    NonFinite,
    /// Any other status.
    Other,
}

impl SolverStatus {
    /// The status in words (`almost solved`, `infeasible`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            SolverStatus::Solved => "solved",
            SolverStatus::AlmostSolved => "almost solved",
            SolverStatus::Infeasible => "infeasible",
            SolverStatus::Unbounded => "unbounded",
            SolverStatus::MaxIterations => "iteration limit reached",
            SolverStatus::MaxTime => "time limit reached",
            SolverStatus::NumericalError => "numerical error",
            SolverStatus::InsufficientProgress => "insufficient progress",
            SolverStatus::SetupFailed => "setup failed",
            SolverStatus::NonFinite => "non-finite solution",
            SolverStatus::Other => "unknown status",
        }
    }
}

impl std::fmt::Display for SolverStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl From<clarabel::solver::SolverStatus> for SolverStatus {
    fn from(s: clarabel::solver::SolverStatus) -> Self {
        use clarabel::solver::SolverStatus as C;
        match s {
            C::Solved => SolverStatus::Solved,
            C::AlmostSolved => SolverStatus::AlmostSolved,
            C::PrimalInfeasible | C::AlmostPrimalInfeasible => SolverStatus::Infeasible,
            C::DualInfeasible | C::AlmostDualInfeasible => SolverStatus::Unbounded,
            C::MaxIterations => SolverStatus::MaxIterations,
            C::MaxTime => SolverStatus::MaxTime,
            C::NumericalError => SolverStatus::NumericalError,
            C::InsufficientProgress => SolverStatus::InsufficientProgress,
            _ => SolverStatus::Other,
        }
    }
}

/// Any error of the library. Each variant wraps one wing's error unchanged;
/// [`Error::kind`], [`Error::field`], [`Error::file`] and [`Error::line`]
/// read what a caller acts on.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A bad input file (file, line, field).
    #[error(transparent)]
    File(#[from] FileError),
    /// A measurement file that cannot be read in its unit, or a value in it
    /// beyond the platform's plausible range (file, line, column).
    #[error(transparent)]
    Reading(#[from] ReadingError),
    /// A bad platform value (its field).
    #[error(transparent)]
    Platform(#[from] PlatformError),
    /// A kinematic model computation or value.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A parameter selection (`free`).
    #[error(transparent)]
    Selection(#[from] SelectionError),
    /// Identification, observability, compensation.
    #[error(transparent)]
    Calibration(#[from] CalibrationError),
    /// Pose selection.
    #[error(transparent)]
    Select(#[from] SelectError),
    /// Design optimisation.
    #[error(transparent)]
    Design(#[from] DesignError),
    /// Prescribed-workspace synthesis.
    #[error(transparent)]
    Synthesis(#[from] SynthesisError),
    /// The min-norm element of the design's stationarity test.
    #[error(transparent)]
    Stationarity(#[from] StationarityError),
    /// Workspace evaluation.
    #[error(transparent)]
    Workspace(#[from] WorkspaceError),
    /// Accuracy under tolerances.
    #[error(transparent)]
    Tolerance(#[from] ToleranceError),
    /// Writing a report or a file.
    #[error(transparent)]
    Report(#[from] ReportError),
    /// A bad value of an option or argument that no wing error describes:
    /// `field` is the option's name (`count`, `tsvd_tolerance`).
    #[error("{}", invalid_text(field, message))]
    Invalid {
        /// The option (a field name of an options struct or a function's argument).
        field: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A computation that failed, described by its typed status.
    #[error("{what}: {status}{}", residual.map(|r| format!(" (residual {})", crate::input::show(r))).unwrap_or_default())]
    Failed {
        /// What was being computed.
        what: String,
        /// How it ended.
        status: SolverStatus,
        /// The residual reached, when known.
        residual: Option<f64>,
    },
}

/// "`field`: message", or the message alone when it names the field.
fn invalid_text(field: &str, message: &str) -> String {
    if message.contains(&format!("`{field}`")) {
        message.to_string()
    } else {
        format!("`{field}`: {message}")
    }
}

impl From<WorkspaceReportError> for Error {
    fn from(e: WorkspaceReportError) -> Self {
        match e {
            WorkspaceReportError::Report(r) => Error::Report(r),
            WorkspaceReportError::Workspace(w) => Error::Workspace(w),
        }
    }
}

/// The result of a library function that may fail with any [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

fn model_kind(e: &ModelError) -> ErrorKind {
    match e {
        ModelError::BadInput(_) => ErrorKind::Invalid,
        ModelError::NotConverged { .. } | ModelError::Singular { .. } | ModelError::Solver(_) => {
            ErrorKind::Failed
        }
    }
}

impl Error {
    /// A bad value of the option `field`.
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Invalid {
            field: field.into(),
            message: message.into(),
        }
    }

    /// What kind of failure this is (decides the exit code).
    pub fn kind(&self) -> ErrorKind {
        match self {
            Error::File(_) | Error::Reading(_) => ErrorKind::File,
            Error::Platform(_) | Error::Selection(_) | Error::Invalid { .. } => ErrorKind::Invalid,
            Error::Model(m) => model_kind(m),
            Error::Calibration(c) => match c {
                CalibrationError::Model(m) => model_kind(m),
                CalibrationError::Linear(_) => ErrorKind::Failed,
                _ => ErrorKind::Invalid,
            },
            Error::Select(s) => match s {
                SelectError::Model(m) => model_kind(m),
                SelectError::Relaxation(_) | SelectError::Solver { .. } => ErrorKind::Failed,
                _ => ErrorKind::Invalid,
            },
            Error::Design(d) => match d {
                DesignError::File(_) => ErrorKind::File,
                DesignError::Workspace(w) => Error::workspace_kind(w),
                DesignError::Subproblem { .. } => ErrorKind::Failed,
                _ => ErrorKind::Invalid,
            },
            Error::Synthesis(s) => match s {
                // The start design and the lower bound are properties of
                // the problem file (exit 2, named by file and field).
                SynthesisError::File(_)
                | SynthesisError::BadStart(_)
                | SynthesisError::Unbounded(_) => ErrorKind::File,
                SynthesisError::InvalidOption { .. } => ErrorKind::Invalid,
                _ => ErrorKind::Failed,
            },
            Error::Stationarity(s) => match s {
                StationarityError::InvalidInput(_) => ErrorKind::Invalid,
                _ => ErrorKind::Failed,
            },
            Error::Workspace(w) => Error::workspace_kind(w),
            Error::Tolerance(t) => match t {
                ToleranceError::File(_) => ErrorKind::File,
                ToleranceError::Model(m) => model_kind(m),
                _ => ErrorKind::Invalid,
            },
            Error::Report(r) => match r {
                ReportError::Refused { .. } => ErrorKind::Output,
                _ => ErrorKind::Write,
            },
            Error::Failed { .. } => ErrorKind::Failed,
        }
    }

    fn workspace_kind(w: &WorkspaceError) -> ErrorKind {
        match w {
            WorkspaceError::InvalidOption { .. } | WorkspaceError::NoOrientation => {
                ErrorKind::Invalid
            }
            WorkspaceError::Platform(_) => ErrorKind::Invalid,
        }
    }

    /// The exit code of [`Error::kind`].
    pub fn exit_code(&self) -> u8 {
        self.kind().exit_code()
    }

    /// The field the error is about: a file's key path (`geometry.Rb`), a
    /// CSV column (`l3`), or an option's name (`count`, `free`).
    pub fn field(&self) -> Option<&str> {
        match self {
            Error::File(f) => f.field(),
            Error::Reading(r) => r.field(),
            Error::Platform(p) => Some(&p.field),
            Error::Selection(_) => Some("free"),
            Error::Calibration(CalibrationError::Selection(_)) => Some("free"),
            Error::Calibration(CalibrationError::InvalidOption { field, .. }) => Some(field),
            Error::Select(s) => match s {
                SelectError::CountTooSmall { .. } | SelectError::CountTooLarge { .. } => {
                    Some("count")
                }
                SelectError::TooFewCandidates { .. } => Some("margin"),
                _ => None,
            },
            Error::Design(DesignError::File(f))
            | Error::Synthesis(SynthesisError::File(f))
            | Error::Synthesis(SynthesisError::BadStart(f))
            | Error::Synthesis(SynthesisError::Unbounded(f))
            | Error::Tolerance(ToleranceError::File(f)) => f.field(),
            Error::Design(DesignError::InvalidOption { field, .. })
            | Error::Synthesis(SynthesisError::InvalidOption { field, .. })
            | Error::Workspace(WorkspaceError::InvalidOption { field, .. })
            | Error::Design(DesignError::Workspace(WorkspaceError::InvalidOption {
                field, ..
            })) => Some(field),
            Error::Workspace(WorkspaceError::Platform(p)) => Some(&p.field),
            Error::Invalid { field, .. } => Some(field),
            _ => None,
        }
    }

    /// The file the error is about (an input file, or the output path).
    pub fn file(&self) -> Option<&Path> {
        match self {
            Error::File(f)
            | Error::Design(DesignError::File(f))
            | Error::Synthesis(SynthesisError::File(f))
            | Error::Synthesis(SynthesisError::BadStart(f))
            | Error::Synthesis(SynthesisError::Unbounded(f))
            | Error::Tolerance(ToleranceError::File(f)) => {
                Some(f.file()).filter(|p| !p.as_os_str().is_empty())
            }
            Error::Reading(r) => Some(r.file()),
            Error::Report(r) => r.path(),
            _ => None,
        }
    }

    /// The 1-based line in [`Error::file`], when known.
    pub fn line(&self) -> Option<usize> {
        match self {
            Error::File(f)
            | Error::Design(DesignError::File(f))
            | Error::Synthesis(SynthesisError::File(f))
            | Error::Synthesis(SynthesisError::BadStart(f))
            | Error::Synthesis(SynthesisError::Unbounded(f))
            | Error::Tolerance(ToleranceError::File(f)) => f.line(),
            Error::Reading(r) => r.line(),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_follow_the_wing_variant_not_a_string() {
        let nc: Error = ModelError::NotConverged {
            what: "fk",
            iterations: 3,
            residual: 1e-3,
            tolerance: 1e-9,
        }
        .into();
        assert_eq!(nc.kind(), ErrorKind::Failed);
        assert_eq!(nc.exit_code(), 1);
        // The same model error inside identification keeps its kind.
        let inside: Error = CalibrationError::Model(ModelError::Singular {
            what: "fk",
            iterations: 1,
            residual: 0.0,
        })
        .into();
        assert_eq!(inside.kind(), ErrorKind::Failed);
        let bad: Error = CalibrationError::BadInput("x".into()).into();
        assert_eq!(bad.exit_code(), 2);
        let count: Error = SelectError::CountTooLarge {
            count: 30,
            candidates: 10,
        }
        .into();
        assert_eq!(count.kind(), ErrorKind::Invalid);
        assert_eq!(count.field(), Some("count"));
        let relax: Error = SelectError::Relaxation("m".into()).into();
        assert_eq!(relax.exit_code(), 1);
        // a rejected clarabel status is typed, computed (exit 1) and says
        // the status, iterations and residuals as the message always did
        let status = crate::solve::cone::ConeStatus::MaxIterations;
        let solver: Error = SelectError::Solver {
            status,
            iterations: 200,
            residuals: [1.5e-3, 2.0e-4],
        }
        .into();
        assert_eq!(solver.exit_code(), 1);
        assert_eq!(
            solver.to_string(),
            "convex relaxation: clarabel stopped with status MaxIterations after 200 iterations (residuals 1.50e-3, 2.00e-4); no selection from it"
        );
        let sub: Error = SynthesisError::Subproblem {
            iteration: 3,
            status: crate::solve::cone::ConeError::Rejected {
                status,
                iterations: 50,
                residuals: [1.0, 2.0],
            },
        }
        .into();
        assert_eq!(sub.exit_code(), 1);
        assert_eq!(
            sub.to_string(),
            "the convex subproblem at iteration 3 was not solved: clarabel status MaxIterations"
        );
    }

    #[test]
    fn file_errors_keep_file_line_and_field() {
        let e: Error = FileError::Invalid {
            file: "m.csv".into(),
            field: "l3".into(),
            line: Some(3),
            message: "bad".into(),
        }
        .into();
        assert_eq!(e.kind(), ErrorKind::File);
        assert_eq!(e.file(), Some(Path::new("m.csv")));
        assert_eq!(e.line(), Some(3));
        assert_eq!(e.field(), Some("l3"));
    }

    #[test]
    fn failed_says_the_status_in_words() {
        let e = Error::Failed {
            what: "relaxation".into(),
            status: clarabel::solver::SolverStatus::AlmostPrimalInfeasible.into(),
            residual: Some(1e-300),
        };
        assert_eq!(e.to_string(), "relaxation: infeasible (residual 1e-300)");
        assert_eq!(e.exit_code(), 1);
    }

    #[test]
    fn output_refused_is_bad_input_and_a_failed_write_is_not() {
        let r: Error = ReportError::Refused {
            path: "x".into(),
            reason: "exists".into(),
        }
        .into();
        assert_eq!((r.kind(), r.exit_code()), (ErrorKind::Output, 2));
        let w: Error = ReportError::Io {
            path: "x".into(),
            source: std::io::Error::other("disk full"),
        }
        .into();
        assert_eq!((w.kind(), w.exit_code()), (ErrorKind::Write, 1));
    }
}
