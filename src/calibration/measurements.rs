//! Calibration measurements: measured poses (or target positions) and the
//! leg readings at them, read from CSV.
//!
//! The header names the columns (any order, case-sensitive):
//! - `x,y,z,roll_deg,pitch_deg,yaw_deg,l1,…,l6`: pose of {P} in {B}, the
//!   seed's Z-Y-X roll/pitch/yaw in degrees;
//! - `x,y,z,qw,qx,qy,qz,l1,…,l6`: the same with a unit quaternion (within
//!   [`MeasurementLimits::quaternion_tolerance`] of unit norm, then
//!   normalised);
//! - `x,y,z,l1,…,l6`: position-only rows, `x,y,z` a target point on the
//!   plate seen by a laser tracker (its offset in {P} is then identified).
//!
//! `l_j` are transducer readings (actual length = reading + offset), lengths
//! in the platform's unit. Blank lines and lines starting with `#` are
//! skipped; every other line must be a complete row. A malformed number, a
//! NaN or infinity, a quaternion far from unit norm or a reading outside
//! the plausible range is an error naming the file, the line and the column.
//! The reader is bounded: file size, line length and row count
//! ([`MeasurementLimits`]).

use crate::input::FileError;
use crate::pose::Pose;
use nalgebra::{Quaternion, UnitQuaternion, Vector3, Vector6};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What a row measures besides the readings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Observation {
    /// The full pose of {P} in {B}.
    Pose(Pose),
    /// The position of the target point in {B} (laser tracker).
    Position(Vector3<f64>),
}

/// One row: the observation and the six readings, with its line in the file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// 1-based line in the file (0 for simulated rows).
    pub line: usize,
    /// Measured pose or target position.
    pub observation: Observation,
    /// Leg readings `l1 … l6`.
    pub readings: Vector6<f64>,
}

impl Measurement {
    /// The measured pose, if the row has one.
    pub fn pose(&self) -> Option<&Pose> {
        match &self.observation {
            Observation::Pose(p) => Some(p),
            Observation::Position(_) => None,
        }
    }
}

/// Bounds of the reader (plain data with [`Default`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasurementLimits {
    /// Largest file, bytes.
    pub max_bytes: usize,
    /// Longest line, bytes.
    pub max_line: usize,
    /// Most rows.
    pub max_rows: usize,
    /// Largest allowed `| |q| − 1 |`.
    pub quaternion_tolerance: f64,
    /// Plausible readings `[min, max]` (e.g. from the platform's stroke);
    /// `None` checks only that they are finite.
    pub readings: Option<(f64, f64)>,
    /// Largest plausible `|x|, |y|, |z|` (length unit).
    pub max_coordinate: f64,
}

impl Default for MeasurementLimits {
    fn default() -> Self {
        MeasurementLimits {
            max_bytes: 64 << 20,
            max_line: 4096,
            max_rows: 100_000,
            quaternion_tolerance: 1e-3,
            readings: None,
            max_coordinate: 1e6,
        }
    }
}

impl MeasurementLimits {
    /// The plausible ranges of `platform`: readings within the stroke
    /// `[Lmin, Lmax]` widened by half of it on each side (readings are
    /// lengths minus an unknown offset), coordinates within
    /// the reach of every pose input ([`crate::platform::Platform::check_pose_values`]:
    /// [`crate::platform::MAX_LEG_PER_SIZE`] × the platform's size) and angles
    /// within ±360° as there (one rule for every reader); `characteristic_length`
    /// is kept for callers and unused. The other caps as [`Default`].
    pub fn for_platform(platform: &crate::platform::Platform, characteristic_length: f64) -> Self {
        let _ = characteristic_length;
        let (lmin, lmax) = (platform.limits().l_min, platform.limits().l_max);
        let span = lmax - lmin;
        MeasurementLimits {
            readings: Some((lmin - 0.5 * span, lmax + 0.5 * span)),
            max_coordinate: crate::platform::MAX_LEG_PER_SIZE * platform.size(),
            ..Default::default()
        }
    }
}

/// A set of measurements.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurements {
    /// The file they came from (empty for simulated ones).
    pub file: PathBuf,
    /// The rows, in file order.
    pub rows: Vec<Measurement>,
}

#[derive(Clone, Copy, PartialEq)]
enum Layout {
    Rpy,
    Quaternion,
    Position,
}

impl Measurements {
    /// Read a measurements CSV file.
    pub fn from_file(path: &Path, limits: &MeasurementLimits) -> Result<Self, FileError> {
        let text = Self::read_capped(path, limits)?;
        Self::from_csv_str(&text, path, limits)
    }

    /// The text of the file `path`, refused before it is read when it is
    /// over [`MeasurementLimits::max_bytes`] (what [`Self::from_file`]
    /// parses; a caller that also needs the text, e.g. for its unit
    /// comment, reads it once).
    pub fn read_capped(path: &Path, limits: &MeasurementLimits) -> Result<String, FileError> {
        let meta = std::fs::metadata(path).map_err(|source| FileError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        if meta.len() > limits.max_bytes as u64 {
            return Err(invalid(
                path,
                "file",
                None,
                format!(
                    "is {} bytes, more than the limit of {}",
                    meta.len(),
                    limits.max_bytes
                ),
            ));
        }
        crate::input::read_text(path)
    }

    /// Parse measurements CSV `text`; `file` names it in errors.
    pub fn from_csv_str(
        text: &str,
        file: &Path,
        limits: &MeasurementLimits,
    ) -> Result<Self, FileError> {
        let mut header: Option<(Vec<usize>, Layout)> = None;
        let mut rows = Vec::new();
        for (k, raw) in text.lines().enumerate() {
            let line = k + 1;
            if raw.len() > limits.max_line {
                return Err(invalid(
                    file,
                    "line",
                    Some(line),
                    format!("is {} bytes long, more than {}", raw.len(), limits.max_line),
                ));
            }
            let t = raw.trim_start_matches('\u{feff}').trim();
            if t.is_empty() || t.starts_with('#') {
                continue;
            }
            // The one cell splitter of every CSV reader (BOM, quoted cells).
            let owned = crate::poses::cells(t).map_err(|m| invalid(file, "row", Some(line), m))?;
            let cells: Vec<&str> = owned.iter().map(String::as_str).collect();
            let Some((order, layout)) = &header else {
                header = Some(parse_header(&cells, file, line)?);
                continue;
            };
            if rows.len() >= limits.max_rows {
                return Err(invalid(
                    file,
                    "rows",
                    Some(line),
                    format!("more than {} measurement rows", limits.max_rows),
                ));
            }
            if cells.len() != order.len() {
                return Err(invalid(
                    file,
                    "row",
                    Some(line),
                    format!("has {} values, the header has {}", cells.len(), order.len()),
                ));
            }
            // values[c] in canonical column order.
            let names = canonical(*layout);
            let mut values = vec![0.0; names.len()];
            for (cell, &c) in cells.iter().zip(order) {
                let v: f64 = cell.parse().map_err(|_| {
                    invalid(
                        file,
                        names[c],
                        Some(line),
                        format!("`{}` is not a number", crate::poses::csv::echo(cell)),
                    )
                })?;
                if !v.is_finite() {
                    return Err(invalid(
                        file,
                        names[c],
                        Some(line),
                        format!("must be finite (got {})", crate::poses::csv::echo(cell)),
                    ));
                }
                values[c] = v;
            }
            for c in 0..3 {
                if values[c].abs() > limits.max_coordinate {
                    return Err(invalid(
                        file,
                        names[c],
                        Some(line),
                        format!(
                            "must be in [{}, {}] (got {})",
                            crate::input::show(-limits.max_coordinate),
                            crate::input::show(limits.max_coordinate),
                            crate::input::show(values[c])
                        ),
                    ));
                }
            }
            let position = Vector3::new(values[0], values[1], values[2]);
            let (observation, first_reading) = match layout {
                Layout::Rpy => {
                    for c in 3..6 {
                        if values[c].abs() > 360.0 {
                            return Err(invalid(
                                file,
                                names[c],
                                Some(line),
                                format!(
                                    "must be in [-360, 360] degrees (got {})",
                                    crate::input::show(values[c])
                                ),
                            ));
                        }
                    }
                    (
                        Observation::Pose(Pose::from_rpy_deg(
                            values[0], values[1], values[2], values[3], values[4], values[5],
                        )),
                        6,
                    )
                }
                Layout::Quaternion => {
                    let q = Quaternion::new(values[3], values[4], values[5], values[6]);
                    let n = q.norm();
                    if !n.is_finite() {
                        return Err(invalid(
                            file,
                            "qw,qx,qy,qz",
                            Some(line),
                            format!(
                                "must be a unit quaternion, components within [-1, 1] (got a component of {})",
                                crate::input::show(
                                    values[3..7].iter().fold(0.0f64, |m, v| m.max(v.abs()))
                                )
                            ),
                        ));
                    }
                    if (n - 1.0).abs() > limits.quaternion_tolerance {
                        return Err(invalid(
                            file,
                            "qw,qx,qy,qz",
                            Some(line),
                            format!(
                                "quaternion norm {} is not 1 (tolerance {})",
                                crate::input::show(n),
                                crate::input::show(limits.quaternion_tolerance)
                            ),
                        ));
                    }
                    (
                        Observation::Pose(Pose::from_quaternion(
                            position,
                            &UnitQuaternion::from_quaternion(q),
                        )),
                        7,
                    )
                }
                Layout::Position => (Observation::Position(position), 3),
            };
            let readings = Vector6::from_fn(|i, _| values[first_reading + i]);
            if let Some((lo, hi)) = limits.readings {
                for i in 0..6 {
                    if readings[i] < lo || readings[i] > hi {
                        return Err(invalid(
                            file,
                            names[first_reading + i],
                            Some(line),
                            format!(
                                "reading {} is outside the plausible range [{}, {}]",
                                crate::input::show(readings[i]),
                                crate::input::show(lo),
                                crate::input::show(hi)
                            ),
                        ));
                    }
                }
            }
            rows.push(Measurement {
                line,
                observation,
                readings,
            });
        }
        if header.is_none() {
            return Err(invalid(
                file,
                "header",
                None,
                "the file has no header line".into(),
            ));
        }
        Ok(Measurements {
            file: file.to_path_buf(),
            rows,
        })
    }

    /// Whether every row is a full pose.
    pub fn all_poses(&self) -> bool {
        self.rows.iter().all(|r| r.pose().is_some())
    }

    /// Whether every row is a position.
    pub fn all_positions(&self) -> bool {
        self.rows
            .iter()
            .all(|r| matches!(r.observation, Observation::Position(_)))
    }

    /// The measurements as CSV (roll/pitch/yaw layout for poses, `x,y,z`
    /// for positions; all rows must be of one kind), full precision.
    pub fn to_csv(&self) -> String {
        let mut s = String::new();
        if self.all_positions() && !self.rows.is_empty() {
            s.push_str("x,y,z,l1,l2,l3,l4,l5,l6\n");
        } else {
            s.push_str("x,y,z,roll_deg,pitch_deg,yaw_deg,l1,l2,l3,l4,l5,l6\n");
        }
        for r in &self.rows {
            let mut cells: Vec<f64> = match &r.observation {
                Observation::Pose(p) => p.to_array_deg().to_vec(),
                Observation::Position(q) => vec![q.x, q.y, q.z],
            };
            cells.extend(r.readings.iter());
            let row: Vec<String> = cells.iter().map(|v| format!("{v:?}")).collect();
            let _ = writeln!(s, "{}", row.join(","));
        }
        s
    }
}

fn canonical(layout: Layout) -> &'static [&'static str] {
    match layout {
        Layout::Rpy => &[
            "x",
            "y",
            "z",
            "roll_deg",
            "pitch_deg",
            "yaw_deg",
            "l1",
            "l2",
            "l3",
            "l4",
            "l5",
            "l6",
        ],
        Layout::Quaternion => &[
            "x", "y", "z", "qw", "qx", "qy", "qz", "l1", "l2", "l3", "l4", "l5", "l6",
        ],
        Layout::Position => &["x", "y", "z", "l1", "l2", "l3", "l4", "l5", "l6"],
    }
}

fn parse_header(
    cells: &[&str],
    file: &Path,
    line: usize,
) -> Result<(Vec<usize>, Layout), FileError> {
    for layout in [Layout::Rpy, Layout::Quaternion, Layout::Position] {
        let names = canonical(layout);
        if cells.len() != names.len() {
            continue;
        }
        let order: Option<Vec<usize>> = cells
            .iter()
            .map(|c| names.iter().position(|n| n == c))
            .collect();
        if let Some(order) = order {
            let mut seen = vec![false; names.len()];
            if order
                .iter()
                .all(|&k| !std::mem::replace(&mut seen[k], true))
            {
                return Ok((order, layout));
            }
        }
    }
    Err(invalid(
        file,
        "header",
        Some(line),
        format!(
            "`{}` is not a measurement header; expected x,y,z,roll_deg,pitch_deg,yaw_deg,l1..l6 or x,y,z,qw,qx,qy,qz,l1..l6 or x,y,z,l1..l6",
            crate::input::truncate_echo(&cells.join(","))
        ),
    ))
}

fn invalid(file: &Path, field: &str, line: Option<usize>, message: String) -> FileError {
    FileError::Invalid {
        file: file.to_path_buf(),
        field: field.to_string(),
        line,
        message,
    }
}

/// The name [`Measurements::new`] gives a set built in memory (in place of
/// a file name in its errors).
pub const IN_MEMORY: &str = "<in memory>";

impl Measurements {
    /// Measurements built by a program, validated as the CSV reader
    /// validates a file ([`Measurements::from_csv_str`]) with the same
    /// `limits`: at most `max_rows` rows, every coordinate and reading
    /// finite, coordinates within `±max_coordinate`, rotations orthonormal
    /// within `quaternion_tolerance`, readings within `limits.readings`,
    /// and one kind of observation for all rows (a file has one layout).
    /// Errors name the field (`x`, `rotation`, `l4`) and the row (1-based,
    /// as the line of a file; a row's own `line`, if non-zero, is kept).
    pub fn new(rows: Vec<Measurement>, limits: &MeasurementLimits) -> Result<Self, FileError> {
        let file = Path::new(IN_MEMORY);
        if rows.len() > limits.max_rows {
            return Err(invalid(
                file,
                "rows",
                None,
                format!("more than {} measurement rows", limits.max_rows),
            ));
        }
        let mut rows = rows;
        let first_is_pose = rows.first().map(|r| r.pose().is_some());
        for (k, row) in rows.iter_mut().enumerate() {
            if row.line == 0 {
                row.line = k + 1;
            }
            let line = Some(row.line);
            let bad = |field: &str, message: String| Err(invalid(file, field, line, message));
            let (position, rotation) = match &row.observation {
                Observation::Pose(p) => (p.position, Some(*p.rotation.matrix())),
                Observation::Position(q) => (*q, None),
            };
            if Some(rotation.is_some()) != first_is_pose {
                return bad(
                    "observation",
                    "mixes full poses and target positions (one kind for all rows)".into(),
                );
            }
            for (c, name) in ["x", "y", "z"].iter().enumerate() {
                let v = position[c];
                if !v.is_finite() {
                    return bad(name, format!("must be finite (got {v})"));
                }
                if v.abs() > limits.max_coordinate {
                    return bad(name, format!("{v} is beyond ±{}", limits.max_coordinate));
                }
            }
            if let Some(r) = rotation {
                if !r.iter().all(|v| v.is_finite()) {
                    return bad("rotation", "must be finite".into());
                }
                let off = (r.transpose() * r - nalgebra::Matrix3::identity()).amax();
                if off > limits.quaternion_tolerance {
                    return bad(
                        "rotation",
                        format!(
                            "is not a rotation: |RᵀR − I| = {off:.3e} (tolerance {})",
                            limits.quaternion_tolerance
                        ),
                    );
                }
            }
            for i in 0..6 {
                let v = row.readings[i];
                let name = format!("l{}", i + 1);
                if !v.is_finite() {
                    return bad(&name, format!("must be finite (got {v})"));
                }
                if let Some((lo, hi)) = limits.readings {
                    if v < lo || v > hi {
                        return bad(
                            &name,
                            format!("reading {v} is outside the plausible range [{lo}, {hi}]"),
                        );
                    }
                }
            }
        }
        Ok(Measurements {
            file: file.to_path_buf(),
            rows,
        })
    }
}

/// The unit declared by a header comment `# units = mm` (also `# unit:
/// mm`) before the first data line: `None` when there is none, `Err` with
/// the line for an unknown unit.
pub fn declared_unit(text: &str) -> Option<Result<crate::units::Unit, (usize, String)>> {
    use crate::units::Unit;
    for (k, raw) in text.lines().enumerate() {
        let t = raw.trim();
        if t.is_empty() {
            continue;
        }
        let c = t.strip_prefix('#')?.trim();
        let rest = c
            .strip_prefix("units")
            .or_else(|| c.strip_prefix("unit"))
            .map(|r| r.trim_start());
        if let Some(r) = rest.and_then(|r| r.strip_prefix(['=', ':'])) {
            let v = r.trim().trim_matches('"');
            return Some(match v {
                "ft" => Ok(Unit::Ft),
                "in" => Ok(Unit::In),
                "mm" => Ok(Unit::Mm),
                "m" => Ok(Unit::M),
                _ => Err((k + 1, v.to_string())),
            });
        }
    }
    None
}

impl Measurements {
    /// Every length (positions, target points, readings) multiplied by
    /// `factor` (a unit conversion); rotations unchanged.
    pub fn scale_lengths(&mut self, factor: f64) {
        for m in &mut self.rows {
            m.readings *= factor;
            match &mut m.observation {
                Observation::Pose(p) => p.position *= factor,
                Observation::Position(c) => *c *= factor,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Measurements, FileError> {
        Measurements::from_csv_str(text, Path::new("m.csv"), &MeasurementLimits::default())
    }

    #[test]
    fn layouts_and_round_trip() {
        let m = parse("# comment\nx,y,z,roll_deg,pitch_deg,yaw_deg,l1,l2,l3,l4,l5,l6\n0,0,5,10,0,0,1,2,3,4,5,6\n\n").unwrap();
        assert_eq!(m.rows.len(), 1);
        assert_eq!(m.rows[0].line, 3);
        let back = parse(&m.to_csv()).unwrap();
        let (a, b) = (m.rows[0].pose().unwrap(), back.rows[0].pose().unwrap());
        assert!(a.rotation_distance(b) < 1e-15 && a.position_distance(b) == 0.0);
        let q = parse("l1,l2,l3,l4,l5,l6,x,y,z,qw,qx,qy,qz\n1,2,3,4,5,6,0,0,5,1,0,0,0\n").unwrap();
        assert_eq!(q.rows[0].readings[5], 6.0);
        assert!(
            q.rows[0]
                .pose()
                .unwrap()
                .rotation_distance(&Pose::identity())
                < 1e-15
        );
        let p = parse("x,y,z,l1,l2,l3,l4,l5,l6\n1,2,3,1,1,1,1,1,1\n").unwrap();
        assert!(p.all_positions());
    }

    #[test]
    fn bad_rows_name_file_line_and_column() {
        let h = "x,y,z,roll_deg,pitch_deg,yaw_deg,l1,l2,l3,l4,l5,l6\n";
        let e = parse(&format!("{h}0,0,5,0,0,0,1,2,x3,4,5,6\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("m.csv:2:") && e.contains("`l3`") && e.contains("x3"),
            "{e}"
        );
        let e = parse(&format!("{h}0,0,5,0,0,0,1,2,NaN,4,5,6\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(":2:") && e.contains("finite"), "{e}");
        let e = parse(&format!("{h}0,0,5,0,0,0,1,2\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(":2:") && e.contains("8 values"), "{e}");
        let e = parse("x,y,z,qw,qx,qy,qz,l1,l2,l3,l4,l5,l6\n0,0,5,1,0.1,0,0,1,1,1,1,1,1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains(":2:") && e.contains("quaternion norm"), "{e}");
        let e = parse("x,y,z,a\n").unwrap_err().to_string();
        assert!(e.contains(":1:") && e.contains("header"), "{e}");
        let limits = MeasurementLimits {
            readings: Some((0.0, 3.0)),
            ..Default::default()
        };
        let e = Measurements::from_csv_str(
            &format!("{h}0,0,5,0,0,0,1,2,3,4,5,6\n"),
            Path::new("m.csv"),
            &limits,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains(":2:") && e.contains("`l4`") && e.contains("plausible"),
            "{e}"
        );
        let limits = MeasurementLimits {
            max_rows: 1,
            ..Default::default()
        };
        let e = Measurements::from_csv_str(
            &format!("{h}0,0,5,0,0,0,1,1,1,1,1,1\n0,0,5,0,0,0,1,1,1,1,1,1\n"),
            Path::new("m.csv"),
            &limits,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains(":3:") && e.contains("more than 1"), "{e}");
    }
}
