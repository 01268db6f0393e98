//! Bounded CSV readers of commanded poses and of leg readings.
//!
//! A file has a header naming exactly six columns (any order) and one row
//! of six finite numbers per line; `#` starts a comment line. The readers
//! never hold more than [`CsvLimits`] allow: a line longer than
//! `max_line_bytes` (e.g. `/dev/zero`, which has no line end) or more than
//! `max_rows` lines after the header end the read with an error naming the
//! file, the line and the cap. Lines are read one at a time with a bounded
//! read (not through the `csv` crate, whose comment lines do not count in
//! its line numbers and whose buffers grow with a record), so line numbers
//! are those of the file and memory stays within one line.
//! Errors echo at most [`ECHO_CHARS`] characters of what the file holds.

use crate::input::FileError;
use crate::pose::Pose;
use nalgebra::Vector6;
use std::io::{BufRead, BufReader, Read};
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

fn parse(file: &Path, line: Option<usize>, message: String) -> FileError {
    FileError::Parse {
        file: file.to_path_buf(),
        line,
        field: None,
        message,
    }
}

/// The cells of one CSV line, trimmed: the one splitter of every CSV reader
/// (poses, readings, measurements). A UTF-8 byte-order mark at the start of
/// the line (the first line of a file saved by a spreadsheet) is dropped; a
/// cell may be quoted (`"1.5"`, RFC 4180), a doubled quote inside quotes
/// is a quote, and a comma inside quotes does not split. An unterminated
/// quote is an error.
pub fn cells(line: &str) -> Result<Vec<String>, String> {
    let line = line.strip_prefix('\u{feff}').unwrap_or(line);
    let mut out = Vec::new();
    let mut cell = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    let mut was_quoted = false;
    while let Some(c) = chars.next() {
        if quoted {
            if c == '"' {
                if chars.peek() == Some(&'"') {
                    cell.push('"');
                    chars.next();
                } else {
                    quoted = false;
                }
            } else {
                cell.push(c);
            }
        } else if c == '"' && cell.trim().is_empty() && !was_quoted {
            cell.clear();
            quoted = true;
            was_quoted = true;
        } else if c == ',' {
            out.push(std::mem::take(&mut cell).trim().to_string());
            was_quoted = false;
        } else if was_quoted && !c.is_whitespace() {
            return Err(format!(
                "text after the closing quote of cell {}",
                out.len() + 1
            ));
        } else {
            cell.push(c);
        }
    }
    if quoted {
        return Err(format!("cell {} has no closing quote", out.len() + 1));
    }
    out.push(cell.trim().to_string());
    Ok(out)
}

/// Reads one line of at most `max` bytes (line end not included) into
/// `buf`; `Ok(false)` at the end of the input. Reads at most `max + 1`
/// bytes, so a stream without line ends cannot grow `buf` further.
fn next_line(
    reader: &mut impl BufRead,
    buf: &mut Vec<u8>,
    max: usize,
) -> std::io::Result<Option<bool>> {
    buf.clear();
    let n = reader
        .by_ref()
        .take(max as u64 + 2)
        .read_until(b'\n', buf)?;
    if n == 0 {
        return Ok(None);
    }
    if buf.last() == Some(&b'\n') {
        buf.pop();
        if buf.last() == Some(&b'\r') {
            buf.pop();
        }
    }
    Ok(Some(buf.len() <= max))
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
///
/// The format is deliberately simple (the fields are numbers): fields are
/// separated by commas and trimmed, and may be quoted ([`cells`]); a UTF-8
/// byte-order mark is dropped; blank lines and lines whose first non-blank
/// character is `#` are skipped, and the first other line is the header.
/// Line numbers are those of the file, the first line (usually the header)
/// being line 1.
pub fn read_rows_from(
    reader: impl Read,
    path: &Path,
    columns: &[&str; 6],
    limits: &CsvLimits,
) -> Result<Vec<(usize, [f64; 6])>, FileError> {
    limits.validate().map_err(|m| parse(path, None, m))?;
    let mut reader = BufReader::new(reader);
    let mut buf = Vec::new();
    let mut line = 0usize;
    let mut index: Option<[usize; 6]> = None;
    let mut width = 0usize;
    let mut rows = Vec::new();
    loop {
        let fits = next_line(&mut reader, &mut buf, limits.max_line_bytes).map_err(|source| {
            FileError::Io {
                file: path.to_path_buf(),
                source,
            }
        })?;
        let Some(fits) = fits else { break };
        line += 1;
        if !fits {
            return Err(parse(
                path,
                Some(line),
                format!(
                    "line {line} is longer than {} bytes (the cap of a CSV line)",
                    limits.max_line_bytes
                ),
            ));
        }
        if line > limits.max_rows + 1 {
            return Err(parse(
                path,
                Some(line),
                format!(
                    "more than {} lines after the header (the cap of a CSV file)",
                    limits.max_rows
                ),
            ));
        }
        let text = std::str::from_utf8(&buf)
            .map_err(|_| parse(path, Some(line), "not valid UTF-8".into()))?;
        let t = text.trim_start_matches('\u{feff}').trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let owned = cells(t).map_err(|m| parse(path, Some(line), m))?;
        let fields: Vec<&str> = owned.iter().map(String::as_str).collect();
        let Some(ix) = index else {
            let mut ix = [usize::MAX; 6];
            for (k, h) in fields.iter().enumerate() {
                match columns.iter().position(|c| c == h) {
                    Some(c) if ix[c] == usize::MAX => ix[c] = k,
                    Some(_) => {
                        return Err(parse(
                            path,
                            Some(line),
                            format!("column `{}` appears twice", echo(h)),
                        ))
                    }
                    None => {
                        return Err(parse(
                            path,
                            Some(line),
                            format!(
                                "unknown column `{}`; the columns are {}",
                                echo(h),
                                columns.join(",")
                            ),
                        ))
                    }
                }
            }
            if let Some(c) = ix.iter().position(|&i| i == usize::MAX) {
                return Err(parse(
                    path,
                    Some(line),
                    format!(
                        "missing column `{}`; the columns are {}",
                        columns[c],
                        columns.join(",")
                    ),
                ));
            }
            index = Some(ix);
            width = fields.len();
            continue;
        };
        if fields.len() != width {
            return Err(parse(
                path,
                Some(line),
                format!("row has {} fields, the header has {width}", fields.len()),
            ));
        }
        let mut v = [0.0; 6];
        for c in 0..6 {
            let s = fields[ix[c]];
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
    if index.is_none() {
        return Err(parse(
            path,
            None,
            format!("no header line; the columns are {}", columns.join(",")),
        ));
    }
    if rows.is_empty() {
        return Err(parse(path, None, "no data rows".into()));
    }
    Ok(rows)
}

/// The rows of a pose CSV file (columns [`POSE_COLUMNS`], in column order)
/// with every value checked against `platform` by the one rule of every
/// command ([`crate::platform::Platform::check_pose_values`]): a bad value
/// is an error naming the file, its line and the column.
pub fn read_pose_rows_for(
    path: &Path,
    platform: &crate::platform::Platform,
    limits: &CsvLimits,
) -> Result<Vec<(usize, [f64; 6])>, FileError> {
    let rows = read_rows(path, &POSE_COLUMNS, limits)?;
    for (line, a) in &rows {
        platform
            .check_pose_values(a)
            .map_err(|(c, message)| FileError::Invalid {
                file: path.to_path_buf(),
                field: POSE_COLUMNS[c].to_string(),
                line: Some(*line),
                message,
            })?;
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
    fn cells_accept_a_bom_and_quotes() {
        assert_eq!(cells("\u{feff}x, y").unwrap(), ["x", "y"]);
        assert_eq!(cells("\"1.5\", 2 ,\"a,b\"").unwrap(), ["1.5", "2", "a,b"]);
        assert_eq!(cells("\"say \"\"hi\"\"\"").unwrap(), ["say \"hi\""]);
        assert!(cells("\"open").is_err());
        assert!(cells("\"a\"b").is_err());
        let text = "\u{feff}\"l1\",l2,l3,l4,l5,l6\n\"1\",2,3,4,5,6\n";
        let rows = read_rows_from(
            text.as_bytes(),
            Path::new("r.csv"),
            &READING_COLUMNS,
            &CsvLimits::default(),
        )
        .unwrap();
        assert_eq!(rows, vec![(2, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0])]);
    }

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
