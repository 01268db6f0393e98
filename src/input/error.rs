use std::path::{Path, PathBuf};

/// An input file that cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FileError {
    /// The file could not be read.
    #[error("{}: cannot read file: {source}", file.display())]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid TOML or does not match the schema
    /// (unknown field, wrong type, missing field, duplicate key).
    #[error("{}{}: {}{message}", file.display(), line_suffix(*line), field_prefix(field.as_deref()))]
    Parse {
        file: PathBuf,
        line: Option<usize>,
        /// Key path of the offending value (`geometry.Rb`), when known.
        field: Option<String>,
        message: String,
    },
    /// A value is out of its allowed range.
    #[error("{}{}: field `{field}`: {message}", file.display(), line_suffix(*line))]
    Invalid {
        file: PathBuf,
        field: String,
        line: Option<usize>,
        message: String,
    },
}

fn line_suffix(line: Option<usize>) -> String {
    line.map(|l| format!(":{l}")).unwrap_or_default()
}

fn field_prefix(field: Option<&str>) -> String {
    field.map(|f| format!("field `{f}`: ")).unwrap_or_default()
}

impl FileError {
    /// A bad value whose file and line are filled in by the caller that knows them.
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        FileError::Invalid {
            file: PathBuf::new(),
            field: field.into(),
            line: None,
            message: message.into(),
        }
    }

    /// The file the error is about.
    pub fn file(&self) -> &Path {
        match self {
            FileError::Io { file, .. }
            | FileError::Parse { file, .. }
            | FileError::Invalid { file, .. } => file,
        }
    }

    /// The 1-based line, when known.
    pub fn line(&self) -> Option<usize> {
        match self {
            FileError::Io { .. } => None,
            FileError::Parse { line, .. } | FileError::Invalid { line, .. } => *line,
        }
    }

    /// The key path of the field (`geometry.Rb`), when known.
    pub fn field(&self) -> Option<&str> {
        match self {
            FileError::Io { .. } => None,
            FileError::Parse { field, .. } => field.as_deref(),
            FileError::Invalid { field, .. } => Some(field),
        }
    }

    /// The message without file, line and field.
    pub fn message(&self) -> String {
        match self {
            FileError::Io { source, .. } => format!("cannot read file: {source}"),
            FileError::Parse { message, .. } | FileError::Invalid { message, .. } => {
                message.clone()
            }
        }
    }

    /// The same error about `file` (for errors raised before the file was known).
    pub fn in_file(self, path: &Path) -> Self {
        match self {
            FileError::Invalid {
                file,
                field,
                line,
                message,
            } if file.as_os_str().is_empty() => FileError::Invalid {
                file: path.to_path_buf(),
                field,
                line,
                message,
            },
            other => other,
        }
    }
}
