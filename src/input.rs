//! Reading input files (TOML problem, platform and parameter files): the one
//! error type they all return, naming the file, the field and the line, and
//! the numeric checks every value read goes through.
//!
//! Every TOML error — syntax, unknown field, wrong type, bad enum value,
//! wrong array length, duplicate key, missing field — becomes a
//! [`FileError::Parse`] that names the key path as it is spelt in the file
//! (`geometry.Rb`, `sweep[2].name` for the second `[[sweep]]` table) as well
//! as the file and the line. Echoes of the user's text in messages are cut
//! to [`ECHO_LIMIT`] characters, so a 50 MB line is never printed back whole.

use std::path::{Path, PathBuf};

/// Longest echo of user text in a message (characters); longer text is cut
/// and marked with `…`.
pub const ECHO_LIMIT: usize = 120;

/// Largest input file read (bytes). Problem and platform files are a few
/// kilobytes; this bound keeps a mistaken `/dev/zero` or a log file from
/// filling memory.
pub const MAX_FILE_BYTES: u64 = 4 << 20;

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

/// The text of a file (at most [`MAX_FILE_BYTES`]; a longer file, or one that
/// never ends such as `/dev/zero`, is refused without reading it whole).
pub fn read_text(path: &Path) -> Result<String, FileError> {
    use std::io::Read;
    let io = |source| FileError::Io {
        file: path.to_path_buf(),
        source,
    };
    let f = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    f.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(FileError::Parse {
            file: path.to_path_buf(),
            line: None,
            field: None,
            message: format!(
                "file is larger than {} MiB; problem and platform files are small TOML files",
                MAX_FILE_BYTES >> 20
            ),
        });
    }
    String::from_utf8(bytes).map_err(|e| FileError::Parse {
        file: path.to_path_buf(),
        line: Some(line_of_bytes(e.as_bytes(), e.utf8_error().valid_up_to())),
        field: None,
        message: "not valid UTF-8 text".into(),
    })
}

fn line_of_bytes(b: &[u8], offset: usize) -> usize {
    b[..offset.min(b.len())]
        .iter()
        .filter(|&&c| c == b'\n')
        .count()
        + 1
}

/// Deserialise TOML `text` read from `file`, with the line and key path of any error.
pub fn from_toml<T: serde::de::DeserializeOwned>(text: &str, file: &Path) -> Result<T, FileError> {
    toml::from_str(text).map_err(|e| parse_error(text, file, &e))
}

/// Convert a toml error into a [`FileError::Parse`] with its line and key path.
pub fn parse_error(text: &str, file: &Path, e: &toml::de::Error) -> FileError {
    let message = truncate_echo(e.message().trim());
    let (line, field) = match e.span() {
        Some(s) => {
            let mut field = key_path(text, s.start);
            // A missing field is reported on its table: add the field's name.
            if let Some(name) = backticked(&message, "missing field `") {
                // toml reports a key missing from the document itself
                // with the empty span at 0: the key is then top-level.
                // The same for a span of the whole document (toml 0.9),
                // which would otherwise read as the first line's key
                // (`seed.platform` for a missing `platform`).
                if s.start == 0 && (s.end == 0 || s.end >= text.trim_end().len()) {
                    field = None;
                }
                field = Some(match field {
                    Some(t) if !t.is_empty() => format!("{t}.{name}"),
                    _ => name,
                });
            }
            (
                Some(line_of(text, s.start)),
                field.filter(|f| !f.is_empty()),
            )
        }
        None => (None, backticked(&message, "missing field `")),
    };
    FileError::Parse {
        file: file.to_path_buf(),
        line,
        field,
        message,
    }
}

fn backticked(message: &str, prefix: &str) -> Option<String> {
    let rest = message.strip_prefix(prefix)?;
    Some(rest.split('`').next()?.to_string())
}

/// `text` cut to [`ECHO_LIMIT`] characters (marked with `…` and the full length).
pub fn truncate_echo(text: &str) -> String {
    let n = text.chars().count();
    if n <= ECHO_LIMIT {
        return text.to_string();
    }
    let cut: String = text.chars().take(ECHO_LIMIT).collect();
    format!("{cut}… ({n} characters)")
}

/// The key path (`geometry.Rb`, `sweep[1].name`) of the TOML key or value at
/// byte `offset`, read from the table headers and `key =` lines above it.
/// Documented choice: this reads the text line by line rather than building
/// a second parse tree, so it handles the layout of this program's files
/// (headers, `key = value`, values continued over several lines) and gives
/// the table alone for a key inside an inline table.
pub fn key_path(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let mut table = String::new();
    let mut counts: std::collections::HashMap<String, usize> = Default::default();
    let mut last_key: Option<String> = None;
    let mut pos = 0;
    for raw in text.split_inclusive('\n') {
        let start = pos;
        pos += raw.len();
        let line = raw.trim();
        if start > offset {
            break;
        }
        if let Some(h) = line.strip_prefix("[[") {
            let name = unquote(h.split("]]").next().unwrap_or(""));
            let k = counts.entry(name.clone()).or_insert(0);
            table = format!("{name}[{k}]");
            *k += 1;
            last_key = None;
        } else if let Some(h) = line.strip_prefix('[') {
            table = unquote(h.split(']').next().unwrap_or(""));
            last_key = None;
        } else if let Some(eq) = line.find('=') {
            let key = &line[..eq];
            if !key.is_empty() && !key.starts_with('#') && !key.contains(['"', '\''])
                || is_quoted_key(key)
            {
                last_key = Some(unquote(key));
            }
        }
    }
    let path = match (table.is_empty(), last_key) {
        (true, Some(k)) => k,
        (false, Some(k)) => format!("{table}.{k}"),
        (_, None) => table,
    };
    Some(path)
}

/// The 1-based line where the key path `path` (`poses.count`,
/// `sweep[1].C`, a table `[poses]`) is set in `text`, read as
/// [`key_path`] reads it (the inverse of it): the location of a field
/// that a check after reading names (a product of sizes over its cap, an
/// error raised during the work), when no span was kept.
pub fn key_line(text: &str, path: &str) -> Option<usize> {
    let mut table = String::new();
    let mut counts: std::collections::HashMap<String, usize> = Default::default();
    for (k, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if let Some(h) = line.strip_prefix("[[") {
            let name = unquote(h.split("]]").next().unwrap_or(""));
            let n = counts.entry(name.clone()).or_insert(0);
            table = format!("{name}[{n}]");
            *n += 1;
        } else if let Some(h) = line.strip_prefix('[') {
            table = unquote(h.split(']').next().unwrap_or(""));
        } else if let Some(eq) = line.find('=') {
            let key = &line[..eq];
            if !key.is_empty() && !key.starts_with('#') && !key.contains(['"', '\''])
                || is_quoted_key(key)
            {
                let key = unquote(key);
                let full = if table.is_empty() {
                    key
                } else {
                    format!("{table}.{key}")
                };
                if full == path {
                    return Some(k + 1);
                }
            }
            continue;
        } else {
            continue;
        }
        if table == path {
            return Some(k + 1);
        }
    }
    None
}

fn is_quoted_key(k: &str) -> bool {
    let k = k.trim();
    (k.starts_with('"') && k.ends_with('"')) || (k.starts_with('\'') && k.ends_with('\''))
}

fn unquote(k: &str) -> String {
    k.split('.')
        .map(|p| p.trim().trim_matches(['"', '\'']))
        .collect::<Vec<_>>()
        .join(".")
}

/// 1-based line number of a byte offset.
pub fn line_of(text: &str, offset: usize) -> usize {
    line_of_bytes(text.as_bytes(), offset)
}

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

// ---------------------------------------------------------------------------
// Numeric checks. Each names the field and says the allowed range; the
// platform validation, the problem files and the command line's number
// arguments all use them, so one quantity has one rule and one message.
// ---------------------------------------------------------------------------

/// A finite number.
pub fn finite(field: &str, v: f64) -> Result<f64, FileError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(FileError::invalid(
            field,
            format!("must be a finite number (got {})", show(v)),
        ))
    }
}

/// A finite number `> 0`.
pub fn positive(field: &str, v: f64) -> Result<f64, FileError> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(FileError::invalid(
            field,
            format!("must be positive (> 0; got {})", show(v)),
        ))
    }
}

/// A finite number in `[lo, hi]`; `what` says why the bounds (e.g. "degrees").
pub fn in_range(field: &str, v: f64, lo: f64, hi: f64, what: &str) -> Result<f64, FileError> {
    finite(field, v)?;
    if v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(FileError::invalid(
            field,
            format!(
                "must be in [{}, {}]{} (got {})",
                show(lo),
                show(hi),
                suffix(what),
                show(v)
            ),
        ))
    }
}

/// A finite number in `(lo, hi)` (both ends excluded).
pub fn in_open_range(field: &str, v: f64, lo: f64, hi: f64, what: &str) -> Result<f64, FileError> {
    finite(field, v)?;
    if v > lo && v < hi {
        Ok(v)
    } else {
        Err(FileError::invalid(
            field,
            format!(
                "must be strictly between {} and {}{} (got {})",
                show(lo),
                show(hi),
                suffix(what),
                show(v)
            ),
        ))
    }
}

/// A length `> 0` and at most `max` (e.g. a multiple of the platform's size).
pub fn length(field: &str, v: f64, max: f64, what: &str) -> Result<f64, FileError> {
    positive(field, v)?;
    if v <= max {
        Ok(v)
    } else {
        Err(FileError::invalid(
            field,
            format!(
                "must be at most {}{} (got {})",
                show(max),
                suffix(what),
                show(v)
            ),
        ))
    }
}

/// A count in `[lo, hi]` (list lengths, draws, grid points): the cap is in the message.
pub fn count(field: &str, n: u64, lo: u64, hi: u64) -> Result<u64, FileError> {
    if n >= lo && n <= hi {
        Ok(n)
    } else {
        Err(FileError::invalid(
            field,
            format!("must be between {lo} and {hi} (got {n})"),
        ))
    }
}

/// A number for a message: plain when moderate, in exponent form when huge
/// or tiny (so `1e308` prints as `1e308`, not as 309 digits).
pub fn show(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-4..1e9).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// `text` with every number written at full length (a run of more than
/// 24 characters of digits, such as 1e308 printed as 309 digits or 1e-320
/// as 320 zeros) rewritten in the short form of [`show`]: the last guard of
/// every message a program prints, whatever formatted the number.
pub fn short_numbers(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        let start = i;
        let starts_number = b[i].is_ascii_digit()
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if !starts_number {
            let ch = text[i..].chars().next().map_or(1, char::len_utf8);
            out.push_str(&text[i..i + ch]);
            i += ch;
            continue;
        }
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        if i + 1 < b.len() && b[i] == b'.' && b[i + 1].is_ascii_digit() {
            i += 1;
            while i < b.len() && b[i].is_ascii_digit() {
                i += 1;
            }
        }
        let token = &text[start..i];
        let digits = token.bytes().filter(u8::is_ascii_digit).count();
        match token.parse::<f64>() {
            Ok(v) if digits > 24 => out.push_str(&show(v)),
            _ => out.push_str(token),
        }
    }
    out
}

fn suffix(what: &str) -> String {
    if what.is_empty() {
        String::new()
    } else {
        format!(" {what}")
    }
}

/// The largest magnitude of a length anywhere in a file (joint coordinates,
/// radii, leg limits), in the platform's unit. A bound on magnitudes keeps
/// every product and square of the kinematics finite (1e6² = 1e12); it is far
/// beyond any real platform in any of the supported units.
pub const MAX_LENGTH: f64 = 1e6;

/// The smallest characteristic size of a platform (largest joint radius) in
/// its unit: below this, round-off dominates every geometric test.
pub const MIN_SIZE: f64 = 1e-6;

/// The largest pose angle accepted on input, degrees. Angles beyond one turn
/// are refused rather than silently wrapped to another pose.
pub const MAX_ANGLE_DEG: f64 = 360.0;

/// The smallest relative tolerance a problem file may ask of an adaptive
/// computation (workspace volume, sweeps, design objectives): the standard
/// platform's volume reaches about 4e-4 at the panel budget, so a tolerance
/// much below that is never met; 1e-6 leaves room for finer budgets.
pub const MIN_TOLERANCE: f64 = 1e-6;

/// Longest name that becomes a file or folder name (characters).
pub const MAX_NAME_CHARS: usize = 100;

/// Check a name that becomes a file or folder name (a problem's or
/// platform's `name`, a trajectory's name): not empty, at most
/// [`MAX_NAME_CHARS`] characters, no path separator, NUL or other control
/// character, not `.` or `..`, no leading `.` (hidden files and the
/// program's own markers), and none of `reserved` (e.g. the built-in figure
/// names of a report), compared without case.
pub fn file_name(field: &str, name: &str, reserved: &[&str]) -> Result<(), FileError> {
    let bad = |why: String| Err(FileError::invalid(field, why));
    if name.trim().is_empty() {
        return bad("must not be empty".into());
    }
    if name.chars().count() > MAX_NAME_CHARS {
        return bad(format!(
            "must be at most {MAX_NAME_CHARS} characters (got {}: `{}`)",
            name.chars().count(),
            truncate_echo(name)
        ));
    }
    if name.contains(['/', '\\']) || name.chars().any(char::is_control) {
        return bad(format!(
            "becomes a file name, so it must not contain '/', '\\', NUL or control characters (got `{}`)",
            truncate_echo(&name.escape_debug().to_string())
        ));
    }
    if name.starts_with('.') {
        return bad(format!(
            "becomes a file name, so it must not start with '.' (got `{}`)",
            truncate_echo(name)
        ));
    }
    if let Some(r) = reserved.iter().find(|r| r.eq_ignore_ascii_case(name)) {
        return bad(format!(
            "`{r}` is reserved for a file this program writes; choose another name"
        ));
    }
    Ok(())
}

/// Check a list of names for [`file_name`] and for duplicates (`field` is
/// given the 0-based index: `trajectory[1].name` for the second).
pub fn distinct_file_names<'a>(
    field: impl Fn(usize) -> String,
    names: impl IntoIterator<Item = &'a str>,
    reserved: &[&str],
) -> Result<(), FileError> {
    let mut seen: Vec<&str> = Vec::new();
    for (k, n) in names.into_iter().enumerate() {
        file_name(&field(k), n, reserved)?;
        if let Some(j) = seen.iter().position(|s| s.eq_ignore_ascii_case(n)) {
            return Err(FileError::invalid(
                field(k),
                format!(
                    "`{}` is also the name of entry {j}; names must be distinct",
                    truncate_echo(n)
                ),
            ));
        }
        seen.push(n);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct G {
        #[serde(rename = "Rb")]
        rb: f64,
        mode: Option<Mode>,
        v: Option<[f64; 3]>,
    }
    #[derive(Debug, serde::Deserialize)]
    #[serde(rename_all = "lowercase")]
    enum Mode {
        A,
    }
    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct T {
        name: String,
        geometry: G,
        #[serde(default)]
        sweep: Vec<S>,
    }
    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct S {
        n: u32,
    }

    fn err(text: &str) -> FileError {
        from_toml::<T>(text, Path::new("f.toml")).unwrap_err()
    }

    #[test]
    fn a_missing_top_level_key_is_named_alone() {
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct T {
            seed: i64,
            platform: String,
            poses: Option<P>,
        }
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct P {
            count: i64,
        }
        let f = Path::new("s.toml");
        for text in ["seed = 1\n[poses]\ncount = 2\n", "seed = 1\n"] {
            let e = from_toml::<T>(text, f).unwrap_err();
            assert_eq!(e.field(), Some("platform"), "{text:?}: {e}");
        }
        // ... and a key missing from a table is named with its table.
        let e = from_toml::<T>("seed = 1\nplatform = \"p\"\n[poses]\n", f).unwrap_err();
        assert_eq!(e.field(), Some("poses.count"), "{e}");
    }

    #[test]
    fn key_lines_invert_key_paths() {
        let text = "name = \"a\"\n[poses]\ncount = 3\n\"max_angle_deg\" = 2\n[[sweep]]\nC = 1\n[[sweep]]\nC = 2\n";
        assert_eq!(key_line(text, "name"), Some(1));
        assert_eq!(key_line(text, "poses"), Some(2));
        assert_eq!(key_line(text, "poses.count"), Some(3));
        assert_eq!(key_line(text, "poses.max_angle_deg"), Some(4));
        assert_eq!(key_line(text, "sweep[1].C"), Some(8));
        assert_eq!(key_line(text, "count"), None);
        // The inverse of key_path at each key.
        for (k, l) in text.lines().enumerate().filter(|(_, l)| l.contains('=')) {
            let off: usize = text.lines().take(k).map(|l| l.len() + 1).sum();
            let path = key_path(text, off + l.len() / 2).unwrap();
            assert_eq!(key_line(text, &path), Some(k + 1), "{path}");
        }
    }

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
        assert!(
            text.starts_with("f.toml:2: field `b`: unknown field `b`"),
            "{text}"
        );
    }

    #[test]
    fn every_kind_of_toml_error_names_the_key() {
        let cases = [
            ("name = \"t\"\n[geometry]\nRb = \"3.0\"\n", "geometry.Rb", 3),
            (
                "name = \"t\"\n[geometry]\nRb = 3.0\nmode = \"b\"\n",
                "geometry.mode",
                4,
            ),
            (
                "name = \"t\"\n[geometry]\nRb = 3.0\nv = [1.0, 2.0]\n",
                "geometry.v",
                4,
            ),
            (
                "name = \"t\"\n[geometry]\nRb = 3.0\nRb = 4.0\n",
                "geometry.Rb",
                4,
            ),
            ("name = \"t\"\n[geometry]\nmode = \"a\"\n", "geometry.Rb", 2),
            // A missing top-level key is the key, not `<first key>.<key>`.
            ("[geometry]\nRb = 3.0\n", "name", 1),
            ("name = 3\n[geometry]\nRb = 3.0\n", "name", 1),
            (
                "name = \"t\"\n[geometry]\nRb = 3.0\n[[sweep]]\nn = 1\n[[sweep]]\nn = -1\n",
                "sweep[1].n",
                7,
            ),
            (
                "name = \"t\"\n[geometry]\nRb = 3.0\nv = [\n 1.0,\n 2.0,\n \"x\"]\n",
                "geometry.v",
                7,
            ),
        ];
        for (text, field, line) in cases {
            let e = err(text);
            assert_eq!(e.field(), Some(field), "{text}: {e}");
            assert_eq!(e.line(), Some(line), "{text}: {e}");
            assert!(e.to_string().contains(&format!("field `{field}`")), "{e}");
        }
    }

    #[test]
    fn long_echoes_are_cut() {
        let long = "x".repeat(100_000);
        let e = err(&format!("name = \"t\"\n[geometry]\nRb = \"{long}\"\n"));
        let s = e.to_string();
        assert!(s.len() < 400, "{}", s.len());
        assert!(
            s.contains("100002 characters") || s.contains("characters)"),
            "{s}"
        );
    }

    #[test]
    fn numeric_checks_name_the_field_and_range() {
        assert!(finite("a.b", f64::NAN)
            .unwrap_err()
            .to_string()
            .contains("`a.b`"));
        assert!(positive("x", -1.0)
            .unwrap_err()
            .to_string()
            .contains("must be positive"));
        assert!(positive("x", 0.0).is_err());
        assert_eq!(positive("x", 2.0).unwrap(), 2.0);
        let e = in_range("r", 400.0, -360.0, 360.0, "degrees").unwrap_err();
        assert!(e.to_string().contains("[-360, 360] degrees"), "{e}");
        assert!(in_open_range("r", 0.0, 0.0, 1.0, "").is_err());
        assert!(length("l", 1e308, 100.0, "(100 × the platform size)").is_err());
        assert!(count("n", 10_000_000, 1, 1_000_000)
            .unwrap_err()
            .to_string()
            .contains("1000000"));
    }

    #[test]
    fn names_that_become_files() {
        assert!(file_name("name", "std-1", &[]).is_ok());
        for bad in ["", " ", "a/b", "a\\b", "a\0b", ".", "..", ".hidden", "a\nb"] {
            assert!(file_name("name", bad, &[]).is_err(), "{bad:?}");
        }
        assert!(file_name("name", &"x".repeat(101), &[]).is_err());
        let e = file_name("t.name", "Volume.svg", &["volume.svg"]).unwrap_err();
        assert!(e.to_string().contains("reserved"), "{e}");
        let e = distinct_file_names(|k| format!("trajectory[{k}].name"), ["a", "b", "a"], &[])
            .unwrap_err();
        assert_eq!(e.field(), Some("trajectory[2].name"));
    }

    #[test]
    fn long_numbers_are_shortened() {
        let huge = format!("got {} and {} ok", 1e308, 1e-320);
        let short = short_numbers(&huge);
        assert_eq!(short, "got 1e308 and 1e-320 ok", "{short}");
        assert_eq!(short_numbers("line 12: 0.5 of x2"), "line 12: 0.5 of x2");
        assert_eq!(short_numbers("é 3"), "é 3");
    }

    #[test]
    fn read_text_is_bounded() {
        let e = read_text(Path::new("/dev/zero")).unwrap_err();
        assert!(e.to_string().contains("larger than"), "{e}");
    }
}
