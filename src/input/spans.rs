use std::path::{Path, PathBuf};

use super::checks::{show, MIN_TOLERANCE};
use super::error::FileError;
use super::parse::line_of;

/// Where a TOML file's errors point: the file and its text, so that a value
/// read as `toml::Spanned` is reported with its field and line. One context
/// for every problem file (workspace, design, synthesis).
pub struct Spans<'a> {
    /// The file, as the user named it.
    pub file: &'a Path,
    /// Its text (for the line of a span).
    pub text: &'a str,
}

/// A spanned value that may be absent.
pub type MaybeSpanned<T> = Option<toml::Spanned<T>>;

impl Spans<'_> {
    /// A bad value of `field` at byte range `at`.
    pub fn err<T>(
        &self,
        field: impl Into<String>,
        at: std::ops::Range<usize>,
        message: impl Into<String>,
    ) -> Result<T, FileError> {
        Err(FileError::Invalid {
            file: self.file.to_path_buf(),
            field: field.into(),
            line: Some(line_of(self.text, at.start)),
            message: message.into(),
        })
    }

    /// An integer count in `lo..=hi`.
    pub fn count(
        &self,
        field: &str,
        v: &toml::Spanned<i64>,
        lo: i64,
        hi: i64,
    ) -> Result<usize, FileError> {
        let x = *v.get_ref();
        if x < lo || x > hi {
            return self.err(
                field,
                v.span(),
                format!("must be an integer in {lo}..={hi} (got {x})"),
            );
        }
        Ok(x as usize)
    }

    /// An optional integer count in `lo..=hi`, `default` when absent.
    pub fn count_or(
        &self,
        field: &str,
        v: &MaybeSpanned<i64>,
        lo: i64,
        hi: i64,
        default: usize,
    ) -> Result<usize, FileError> {
        match v {
            None => Ok(default),
            Some(x) => self.count(field, x, lo, hi),
        }
    }

    /// An optional range `[lo, hi]` of degrees within ±180 (`[0, 0]` when
    /// absent).
    pub fn range(&self, field: &str, v: &MaybeSpanned<[f64; 2]>) -> Result<[f64; 2], FileError> {
        let Some(v) = v else { return Ok([0.0, 0.0]) };
        let r = *v.get_ref();
        if !r.iter().all(|x| x.is_finite() && x.abs() <= 180.0) || r[0] > r[1] {
            return self.err(
                field,
                v.span(),
                format!(
                    "must be [lo, hi] in degrees with -180 <= lo <= hi <= 180 (got [{}, {}])",
                    show(r[0]),
                    show(r[1])
                ),
            );
        }
        Ok(r)
    }

    /// A problem's `name`, which becomes its report folder: 1..=64
    /// characters, no path separator, NUL, `.` or `..`.
    pub fn folder_name(&self, v: &toml::Spanned<String>) -> Result<String, FileError> {
        let name = v.get_ref().trim().to_string();
        if name.is_empty()
            || name.len() > 64
            || name.contains(['/', '\\', '\0'])
            || name == "."
            || name == ".."
        {
            return self.err(
                "name",
                v.span(),
                "must be a folder name of 1..=64 characters (no '/', '\\', NUL, '.' or '..')",
            );
        }
        Ok(name)
    }

    /// The file named by `field` (`v`, relative to this file's folder),
    /// which must exist.
    pub fn sibling_file(
        &self,
        field: &str,
        v: &toml::Spanned<String>,
    ) -> Result<PathBuf, FileError> {
        let dir = self.file.parent().unwrap_or(Path::new("."));
        let path = dir.join(v.get_ref());
        if !path.is_file() {
            return self.err(
                field,
                v.span(),
                format!("no platform file at {}", path.display()),
            );
        }
        Ok(path)
    }

    /// An optional relative tolerance in [[`MIN_TOLERANCE`], 0.5),
    /// `default` when absent: a smaller one no rule reaches within its
    /// budget, so it is refused rather than run to a "not met".
    pub fn tolerance(
        &self,
        field: &str,
        v: &MaybeSpanned<f64>,
        default: f64,
    ) -> Result<f64, FileError> {
        match v {
            None => Ok(default),
            Some(t) if *t.get_ref() >= MIN_TOLERANCE && *t.get_ref() < 0.5 => Ok(*t.get_ref()),
            Some(t) => self.err(
                field,
                t.span(),
                format!(
                    "must be in [{}, 0.5) (got {}; below the lower end no rule reaches the tolerance within its budget)",
                    show(MIN_TOLERANCE),
                    show(*t.get_ref())
                ),
            ),
        }
    }
}
