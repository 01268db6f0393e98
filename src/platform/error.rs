//! The platform's validation error: a field as the TOML file spells it and
//! what is wrong with it.

use crate::input::FileError;
use std::path::Path;

/// A platform value out of its allowed range, found by [`Platform::new`]:
/// the field as it is spelt in the TOML file (`geometry.Rb`, `limits.Lmin`)
/// and what is wrong with it. It names no file: [`Platform::from_file`] and
/// [`Platform::from_toml_str`] turn it into a [`FileError`] with the file's
/// path and the line of the offending key ([`PlatformError::in_file`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("field `{field}`: {message}")]
pub struct PlatformError {
    /// Key path of the offending value (`geometry.Rb`).
    pub field: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl PlatformError {
    /// A bad value of `field`.
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        PlatformError {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The same error as a [`FileError`] about `file` at `line`.
    pub fn in_file(self, file: &Path, line: Option<usize>) -> FileError {
        FileError::Invalid {
            file: file.to_path_buf(),
            field: self.field,
            line,
            message: self.message,
        }
    }
}

/// The numeric checks of [`crate::input`] (shared with every other input)
/// report a [`FileError::Invalid`] without a file: its field and message.
impl From<FileError> for PlatformError {
    fn from(e: FileError) -> Self {
        let field = e.field().unwrap_or("").to_string();
        PlatformError {
            field,
            message: e.message(),
        }
    }
}

/// A platform error where a file error is expected (a platform built from
/// another input, e.g. a design problem): the file is filled in by the
/// caller that knows it ([`FileError::in_file`]).
impl From<PlatformError> for FileError {
    fn from(e: PlatformError) -> Self {
        FileError::invalid(e.field, e.message)
    }
}
