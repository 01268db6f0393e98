//! The one error of report writing (a leaf: the folder writer and the
//! figure renderer both return it).

use std::path::{Path, PathBuf};

/// Errors writing a report.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// A file could not be written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The output path cannot be used (found before any work).
    #[error("{}: {reason}", path.display())]
    Refused { path: PathBuf, reason: String },
    /// A figure could not be drawn.
    #[error("plot: {0}")]
    Plot(String),
    /// Data could not be serialised.
    #[error("data: {0}")]
    Data(String),
}

impl ReportError {
    /// The path the error is about, when there is one.
    pub fn path(&self) -> Option<&Path> {
        match self {
            ReportError::Io { path, .. } | ReportError::Refused { path, .. } => Some(path),
            _ => None,
        }
    }
}
