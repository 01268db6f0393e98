//! Reading poses and leg readings from the command line and from CSV files.

use super::CliError;
use nalgebra::Vector6;
use std::path::Path;
use stewart_opt::Pose;

/// CSV columns of a pose file.
pub const POSE_COLUMNS: [&str; 6] = ["x", "y", "z", "roll_deg", "pitch_deg", "yaw_deg"];
/// CSV columns of a leg file.
pub const LEG_COLUMNS: [&str; 6] = ["l1", "l2", "l3", "l4", "l5", "l6"];

/// Parse six comma-separated finite numbers given to `flag`.
pub fn parse_six(flag: &str, text: &str, names: &[&str; 6]) -> Result<[f64; 6], CliError> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 6 {
        return Err(CliError::Input(format!(
            "{flag}: expected 6 comma-separated numbers {}, got {} value(s) in '{text}'",
            names.join(","),
            parts.len()
        )));
    }
    let mut out = [0.0; 6];
    for (k, p) in parts.iter().enumerate() {
        let v: f64 = p.parse().map_err(|_| {
            CliError::Input(format!("{flag}: `{}` is not a number ('{p}')", names[k]))
        })?;
        if !v.is_finite() {
            return Err(CliError::Input(format!(
                "{flag}: `{}` must be finite (got {p})",
                names[k]
            )));
        }
        out[k] = v;
    }
    Ok(out)
}

/// A pose from `x,y,z,roll,pitch,yaw` (angles in degrees).
pub fn pose_from(a: [f64; 6]) -> Pose {
    Pose::from_rpy_deg(a[0], a[1], a[2], a[3], a[4], a[5])
}

/// Read a CSV file with exactly the given columns (any order, header
/// required). Returns the rows in column order with their line numbers.
pub fn read_csv(path: &Path, columns: &[&str; 6]) -> Result<Vec<(usize, [f64; 6])>, CliError> {
    let file = path.display();
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_path(path)
        .map_err(|e| CliError::Input(format!("{file}: cannot read: {}", csv_message(&e))))?;
    let headers = rdr
        .headers()
        .map_err(|e| CliError::Input(format!("{file}:1: {}", csv_message(&e))))?
        .clone();
    let mut index = [usize::MAX; 6];
    for (k, h) in headers.iter().enumerate() {
        match columns.iter().position(|c| *c == h) {
            Some(c) if index[c] == usize::MAX => index[c] = k,
            Some(_) => {
                return Err(CliError::Input(format!(
                    "{file}:1: column `{h}` appears twice"
                )))
            }
            None => {
                return Err(CliError::Input(format!(
                    "{file}:1: unknown column `{h}`; the columns are {}",
                    columns.join(",")
                )))
            }
        }
    }
    if let Some(c) = index.iter().position(|&i| i == usize::MAX) {
        return Err(CliError::Input(format!(
            "{file}:1: missing column `{}`; the columns are {}",
            columns[c],
            columns.join(",")
        )));
    }
    let mut rows = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|p| p.line()).unwrap_or(0);
            CliError::Input(format!("{file}:{line}: {}", csv_message(&e)))
        })?;
        let line = rec.position().map(|p| p.line() as usize).unwrap_or(0);
        let mut v = [0.0; 6];
        for c in 0..6 {
            let s = rec.get(index[c]).unwrap_or("");
            let x: f64 = s.parse().map_err(|_| {
                CliError::Input(format!(
                    "{file}:{line}: column `{}`: '{s}' is not a number",
                    columns[c]
                ))
            })?;
            if !x.is_finite() {
                return Err(CliError::Input(format!(
                    "{file}:{line}: column `{}`: must be finite (got {s})",
                    columns[c]
                )));
            }
            v[c] = x;
        }
        rows.push((line, v));
    }
    if rows.is_empty() {
        return Err(CliError::Input(format!("{file}: no data rows")));
    }
    Ok(rows)
}

fn csv_message(e: &csv::Error) -> String {
    match e.kind() {
        csv::ErrorKind::Io(io) => io.to_string(),
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => {
            format!("row has {len} fields, the header has {expected_len}")
        }
        csv::ErrorKind::Utf8 { .. } => "not valid UTF-8".to_string(),
        _ => e.to_string(),
    }
}

/// Poses from `--pose` or `--poses FILE`, with a label for each.
pub fn poses(
    pose: &Option<String>,
    file: &Option<std::path::PathBuf>,
) -> Result<Vec<(String, Pose)>, CliError> {
    match (pose, file) {
        (Some(p), None) => Ok(vec![(
            "--pose".into(),
            pose_from(parse_six("--pose", p, &POSE_COLUMNS)?),
        )]),
        (None, Some(f)) => Ok(read_csv(f, &POSE_COLUMNS)?
            .into_iter()
            .map(|(line, a)| (format!("{}:{line}", f.display()), pose_from(a)))
            .collect()),
        _ => Err(CliError::Input(
            "give exactly one of --pose x,y,z,roll,pitch,yaw or --poses FILE.csv".into(),
        )),
    }
}

/// Leg readings from `--legs` or `--lengths FILE`.
pub fn legs(
    legs: &Option<String>,
    file: &Option<std::path::PathBuf>,
) -> Result<Vec<(String, Vector6<f64>)>, CliError> {
    let v = |a: [f64; 6]| Vector6::from_column_slice(&a);
    match (legs, file) {
        (Some(l), None) => Ok(vec![(
            "--legs".into(),
            v(parse_six("--legs", l, &LEG_COLUMNS)?),
        )]),
        (None, Some(f)) => Ok(read_csv(f, &LEG_COLUMNS)?
            .into_iter()
            .map(|(line, a)| (format!("{}:{line}", f.display()), v(a)))
            .collect()),
        _ => Err(CliError::Input(
            "give exactly one of --legs l1,...,l6 or --lengths FILE.csv".into(),
        )),
    }
}

/// `v` with 12 decimals, without a minus sign on a value that rounds to zero.
pub fn fixed(v: f64) -> String {
    fixed_to(v, 12)
}

/// `v` with 6 decimals, without a minus sign on a value that rounds to zero.
pub fn fixed6(v: f64) -> String {
    fixed_to(v, 6)
}

/// `v` rounded to 10 decimals and printed without trailing zeros, so that a
/// value read from a file in degrees prints back as written (30, not 29.999999999999996).
pub fn short(v: f64) -> String {
    let r = (v * 1e10).round() / 1e10;
    format!("{}", if r == 0.0 { 0.0 } else { r })
}

fn fixed_to(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}
