use std::path::Path;

use stewart_opt::Platform;

use super::cli_error::CliError;

/// Apply `check` to every CSV row; the first bad value becomes a file
/// error naming the file, the line and the column.
pub fn check_rows(
    file: &Path,
    rows: &[(usize, [f64; 6])],
    columns: &[&str; 6],
    check: impl Fn(&[f64; 6]) -> Result<(), (usize, String)>,
) -> Result<(), CliError> {
    for (line, a) in rows {
        check(a).map_err(|(c, message)| {
            CliError::File(stewart_opt::input::FileError::Invalid {
                file: file.to_path_buf(),
                field: columns[c].to_string(),
                line: Some(*line),
                message,
            })
        })?;
    }
    Ok(())
}

/// Range checks of a pose for `platform`: see [`Platform::check_pose_values`].
pub fn pose_checks(platform: &Platform, a: &[f64; 6]) -> Result<(), (usize, String)> {
    platform.check_pose_values(a)
}

/// Leg offsets `off_i` of a model (parameters `off<i>` or `leg<i>.off`; 0 when absent),
/// so that actual length = reading + off.
pub fn leg_offsets(model: &dyn stewart_opt::KinematicModel) -> [f64; 6] {
    let names = model.parameter_names();
    let values = model.parameters();
    let mut off = [0.0; 6];
    for (i, o) in off.iter_mut().enumerate() {
        let a = format!("off{}", i + 1);
        let b = format!("leg{}.off", i + 1);
        if let Some(k) = names.iter().position(|n| *n == a || *n == b) {
            *o = values[k];
        }
    }
    off
}

/// Range checks of six leg readings: see [`Platform::check_readings`].
pub fn leg_checks(
    platform: &Platform,
    off: &[f64; 6],
    r: &[f64; 6],
) -> Result<(), (usize, String)> {
    platform.check_readings(off, r)
}

/// The legs outside `[Lmin, Lmax]`: see [`Platform::legs_out_of_limits`].
pub fn legs_out_of_limits(platform: &Platform, off: &[f64; 6], r: &[f64]) -> Vec<(usize, f64)> {
    platform.legs_out_of_limits(off, r)
}

/// The JSON record of legs outside the limits.
pub fn out_of_limits_json(legs: &[(usize, f64)]) -> serde_json::Value {
    serde_json::Value::Array(
        legs.iter()
            .map(|(i, l)| serde_json::json!({ "leg": i, "length": l }))
            .collect(),
    )
}
