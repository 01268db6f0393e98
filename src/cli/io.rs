//! Poses and leg readings from the command line (`--pose`, `--legs`) or from
//! CSV files (read by the library's bounded readers, `stewart_opt::poses`),
//! and the number formats of the text output.

use super::CliError;
use nalgebra::Vector6;
use stewart_opt::poses::{read_poses, read_readings, CsvLimits};
use stewart_opt::Pose;

/// CSV columns of a pose file.
pub use stewart_opt::poses::POSE_COLUMNS;
/// CSV columns of a leg file.
pub use stewart_opt::poses::READING_COLUMNS as LEG_COLUMNS;

/// Parse six comma-separated finite numbers given to `flag`.
pub fn parse_six(flag: &str, text: &str, names: &[&str; 6]) -> Result<[f64; 6], CliError> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let arg = |message: String| CliError::Arg {
        arg: flag.to_string(),
        message,
    };
    if parts.len() != 6 {
        return Err(arg(format!(
            "expected 6 comma-separated numbers {}, got {} value(s) in '{}'",
            names.join(","),
            parts.len(),
            stewart_opt::input::truncate_echo(text)
        )));
    }
    let mut out = [0.0; 6];
    for (k, p) in parts.iter().enumerate() {
        let v: f64 = p.parse().map_err(|_| {
            arg(format!(
                "`{}` is not a number ('{}')",
                names[k],
                stewart_opt::input::truncate_echo(p)
            ))
        })?;
        if !v.is_finite() {
            return Err(arg(format!(
                "`{}` must be finite (got {})",
                names[k],
                stewart_opt::input::truncate_echo(p)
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
        (None, Some(f)) => Ok(read_poses(f, &CsvLimits::default())
            .map_err(CliError::File)?
            .into_iter()
            .map(|(line, p)| (format!("{}:{line}", f.display()), p))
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
        (None, Some(f)) => Ok(read_readings(f, &CsvLimits::default())
            .map_err(CliError::File)?
            .into_iter()
            .map(|(line, r)| (format!("{}:{line}", f.display()), r))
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

/// Rows of a CSV file with exactly `columns`, each with its 1-based line
/// (the library's bounded reader, [`stewart_opt::poses::read_rows`]).
pub fn read_csv(
    file: &std::path::Path,
    columns: &[&str; 6],
) -> Result<Vec<(usize, [f64; 6])>, CliError> {
    Ok(stewart_opt::poses::read_rows(
        file,
        columns,
        &CsvLimits::default(),
    )?)
}

/// Rows of a pose CSV file, every value checked against `platform` by the
/// one rule of every command ([`stewart_opt::poses::read_pose_rows_for`]):
/// `ik`, `check`, `observe`, `compensate` read poses through it.
pub fn read_pose_rows_for(
    file: &std::path::Path,
    platform: &stewart_opt::Platform,
) -> Result<Vec<(usize, [f64; 6])>, CliError> {
    stewart_opt::poses::read_pose_rows_for(file, platform, &CsvLimits::default())
        .map_err(CliError::File)
}
