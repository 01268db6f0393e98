//! Bounded CSV readers of commanded poses and of leg readings.
//!
//! A file has a header naming exactly six columns (any order) and one row
//! of six finite numbers per line; `#` starts a comment line. The readers
//! never hold more than [`CsvLimits`] allow: a line longer than
//! `max_line_bytes` (e.g. `/dev/zero`, which has no line end) or more than
//! `max_rows` lines after the header end the read with an error naming the
//! file, the line and the cap. Quoting is off (the fields are numbers), so
//! a record is exactly one line and the line cap bounds each record.
//! Errors echo at most [`ECHO_CHARS`] characters of what the file holds.

use crate::input::FileError;
use crate::pose::Pose;
use nalgebra::Vector6;
use std::io::Read;
use std::path::Path;

/// CSV columns of a pose file: position in the platform's unit, the
/// dissertation's roll (Z), pitch (Y), yaw (X) in degrees.
pub const POSE_COLUMNS: [&str; 6] = ["x", "y", "z", "roll_deg", "pitch_deg", "yaw_deg"];
/// CSV columns of a file of leg readings (actual length = reading + offset).
pub const READING_COLUMNS: [&str; 6] = ["l1", "l2", "l3", "l4", "l5", "l6"];
/// Longest echo of file content in an error message (characters).
pub const ECHO_CHARS: usize = 40;

/// Caps of a CSV read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CsvLimits {
    /// Longest line in bytes, the line end not included.
    pub max_line_bytes: usize,
    /// Most lines after the header (blank and comment lines included, so
    /// that the read is bounded whatever the file holds).
    pub max_rows: usize,
}

impl Default for CsvLimits {
    /// 4096 bytes a line (six numbers need about 150), a million rows.
    fn default() -> Self {
        CsvLimits {
            max_line_bytes: 4096,
            max_rows: 1_000_000,
        }
    }
}

impl CsvLimits {
    /// Both caps at least 1.
    pub fn validate(&self) -> Result<(), String> {
        if self.max_line_bytes == 0 || self.max_rows == 0 {
            return Err(format!("CSV limits must be at least 1 (got {self:?})"));
        }
        Ok(())
    }
}

/// `s` cut to [`ECHO_CHARS`] characters, with `…` if it was longer.
pub fn echo(s: &str) -> String {
    let mut out: String = s.chars().take(ECHO_CHARS).collect();
    if s.chars().nth(ECHO_CHARS).is_some() {
        out.push('…');
    }
    out
}

/// Why the bounded reader stopped.
#[derive(Debug)]
struct Overrun(String);

impl std::fmt::Display for Overrun {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Overrun {}

/// A reader that fails as soon as a line grows past the line cap or the
/// line count past the row cap (the header line not counted).
struct Bounded<R> {
    inner: R,
    limits: CsvLimits,
    line: usize,
    column: usize,
}

impl<R: Read> Read for Bounded<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        for &b in &buf[..n] {
            if b == b'\n' {
                self.line += 1;
                self.column = 0;
                if self.line > self.limits.max_rows + 1 {
                    return Err(std::io::Error::new(
                        std::io::ErrorKind::InvalidData,
                        Overrun(format!(
                            "more than {} lines after the header (the cap of a CSV file)",
                            self.limits.max_rows
                        )),
                    ));
                }
            } else {
                self.column += 1;
                if self.column > self.limits.max_line_bytes {
                    return Err(std::io::Error::new(
                        std::io::ErrorKind::InvalidData,
                        Overrun(format!(
                            "line {} is longer than {} bytes (the cap of a CSV line)",
                            self.line + 1,
                            self.limits.max_line_bytes
                        )),
                    ));
                }
            }
        }
        Ok(n)
    }
}

fn parse(file: &Path, line: Option<usize>, message: String) -> FileError {
    FileError::Parse {
        file: file.to_path_buf(),
        line,
        message,
    }
}

fn csv_error(file: &Path, e: &csv::Error) -> FileError {
    let line = e.position().map(|p| p.line() as usize);
    let message = match e.kind() {
        csv::ErrorKind::Io(io) => match io.get_ref().and_then(|x| x.downcast_ref::<Overrun>()) {
            Some(o) => return parse(file, None, o.0.clone()),
            None => {
                return FileError::Io {
                    file: file.to_path_buf(),
                    source: std::io::Error::new(io.kind(), io.to_string()),
                }
            }
        },
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("row has {len} fields, the header has {expected_len}"),
        csv::ErrorKind::Utf8 { .. } => "not valid UTF-8".to_string(),
        _ => echo(&e.to_string()),
    };
    parse(file, line, message)
}

/// Read a CSV file with exactly the given columns (any order, header
/// required), within `limits`. Returns the rows in column order, each with
/// its 1-based line number.
pub fn read_rows(
    path: &Path,
    columns: &[&str; 6],
    limits: &CsvLimits,
) -> Result<Vec<(usize, [f64; 6])>, FileError> {
    limits.validate().map_err(|m| parse(path, None, m))?;
    let file = std::fs::File::open(path).map_err(|source| FileError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    read_rows_from(file, path, columns, limits)
}

/// [`read_rows`] from any reader; `path` names it in errors.
pub fn read_rows_from(
    reader: impl Read,
    path: &Path,
    columns: &[&str; 6],
    limits: &CsvLimits,
) -> Result<Vec<(usize, [f64; 6])>, FileError> {
    let bounded = Bounded {
        inner: reader,
        limits: *limits,
        line: 0,
        column: 0,
    };
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .quoting(false)
        .from_reader(bounded);
    let headers = rdr
        .headers()
        .map_err(|e| match csv_error(path, &e) {
            FileError::Parse {
                file,
                line: None,
                message,
            } if !message.starts_with("line ") => FileError::Parse {
                file,
                line: Some(1),
                message,
            },
            other => other,
        })?
        .clone();
    let mut index = [usize::MAX; 6];
    for (k, h) in headers.iter().enumerate() {
        match columns.iter().position(|c| *c == h) {
            Some(c) if index[c] == usize::MAX => index[c] = k,
            Some(_) => {
                return Err(parse(
                    path,
                    Some(1),
                    format!("column `{}` appears twice", echo(h)),
                ))
            }
            None => {
                return Err(parse(
                    path,
                    Some(1),
                    format!(
                        "unknown column `{}`; the columns are {}",
                        echo(h),
                        columns.join(",")
                    ),
                ))
            }
        }
    }
    if let Some(c) = index.iter().position(|&i| i == usize::MAX) {
        return Err(parse(
            path,
            Some(1),
            format!(
                "missing column `{}`; the columns are {}",
                columns[c],
                columns.join(",")
            ),
        ));
    }
    let mut rows = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| csv_error(path, &e))?;
        let line = rec.position().map(|p| p.line() as usize).unwrap_or(0);
        let mut v = [0.0; 6];
        for c in 0..6 {
            let s = rec.get(index[c]).unwrap_or("");
            let x: f64 = s.parse().map_err(|_| {
                parse(
                    path,
                    Some(line),
                    format!("column `{}`: '{}' is not a number", columns[c], echo(s)),
                )
            })?;
            if !x.is_finite() {
                return Err(parse(
                    path,
                    Some(line),
                    format!("column `{}`: must be finite (got {})", columns[c], echo(s)),
                ));
            }
            v[c] = x;
        }
        rows.push((line, v));
    }
    if rows.is_empty() {
        return Err(parse(path, None, "no data rows".into()));
    }
    Ok(rows)
}

/// Commanded poses from a CSV file with the columns [`POSE_COLUMNS`], each
/// with its line number.
pub fn read_poses(path: &Path, limits: &CsvLimits) -> Result<Vec<(usize, Pose)>, FileError> {
    Ok(read_rows(path, &POSE_COLUMNS, limits)?
        .into_iter()
        .map(|(line, a)| (line, Pose::from_rpy_deg(a[0], a[1], a[2], a[3], a[4], a[5])))
        .collect())
}

/// Leg readings from a CSV file with the columns [`READING_COLUMNS`], each
/// with its line number.
pub fn read_readings(
    path: &Path,
    limits: &CsvLimits,
) -> Result<Vec<(usize, Vector6<f64>)>, FileError> {
    Ok(read_rows(path, &READING_COLUMNS, limits)?
        .into_iter()
        .map(|(line, a)| (line, Vector6::from_column_slice(&a)))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn echo_cuts_long_text() {
        assert_eq!(echo("abc"), "abc");
        let long = "x".repeat(100);
        assert_eq!(echo(&long).chars().count(), ECHO_CHARS + 1);
    }

    #[test]
    fn line_cap_stops_a_stream_without_line_ends() {
        let zeros = std::io::repeat(0).take(1 << 30);
        let e = read_rows_from(
            zeros,
            Path::new("zero"),
            &READING_COLUMNS,
            &CsvLimits::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("longer than 4096 bytes") && e.contains("line 1"),
            "{e}"
        );
    }
}
