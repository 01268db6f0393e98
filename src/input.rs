//! Reading input files (TOML problem, platform and parameter files): the one
//! error type they all return, naming the file, the field and the line.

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
    /// (unknown field, wrong type, missing field).
    #[error("{}{}: {message}", file.display(), line_suffix(*line))]
    Parse {
        file: PathBuf,
        line: Option<usize>,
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
}

/// The text of a file.
pub fn read_text(path: &Path) -> Result<String, FileError> {
    std::fs::read_to_string(path).map_err(|source| FileError::Io {
        file: path.to_path_buf(),
        source,
    })
}

/// Deserialise TOML `text` read from `file`, with the line of any error.
pub fn from_toml<T: serde::de::DeserializeOwned>(text: &str, file: &Path) -> Result<T, FileError> {
    toml::from_str(text).map_err(|e| parse_error(text, file, &e))
}

/// Convert a toml error into a [`FileError::Parse`] with its line.
pub fn parse_error(text: &str, file: &Path, e: &toml::de::Error) -> FileError {
    FileError::Parse {
        file: file.to_path_buf(),
        line: e.span().map(|s| line_of(text, s.start)),
        message: e.message().trim().to_string(),
    }
}

/// 1-based line number of a byte offset.
pub fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&c| c == b'\n')
        .count()
        + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_numbers() {
        assert_eq!(line_of("a\nb\nc", 0), 1);
        assert_eq!(line_of("a\nb\nc", 2), 2);
        assert_eq!(line_of("a\nb\nc", 4), 3);
        assert_eq!(line_of("a\nb\nc", 99), 3);
    }

    #[test]
    fn parse_errors_carry_the_line() {
        #[derive(Debug, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct T {
            a: f64,
        }
        let e = from_toml::<T>("a = 1.0\nb = 2\n", Path::new("f.toml")).unwrap_err();
        let text = e.to_string();
        assert!(text.starts_with("f.toml:2: unknown field `b`"), "{text}");
    }
}
