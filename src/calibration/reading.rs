//! Reading a measurement file the way a calibration engineer's files come:
//! in the tracker's length unit, converted to the platform's, with the
//! plausibility limits of the platform applied after the conversion, and
//! hints at the two commonest campaign slips (a file in another unit than
//! the platform, two legs' reading columns swapped; [`super::identify::sanity`]).
//!
//! The unit of a file is, in this order: the one given by the caller (the
//! command line's `--units`, a campaign file's `units`), a `# units = mm`
//! header comment ([`declared_unit`]), else the platform's. A coordinate or
//! reading outside the platform's plausible range
//! ([`MeasurementLimits::for_platform`]) is an error naming the file, the
//! line and the column, with the unit hint when the data look like another
//! unit. `stewart-opt identify` reads its `MEASUREMENTS` and `--validate`
//! files through [`MeasurementReader`]; a program gets the same checks, the
//! same messages and the same hints.

use super::identify::sanity;
use super::measurements::{declared_unit, MeasurementLimits, Measurements, Observation};
use crate::input::FileError;
use crate::model::KinematicModel;
use crate::platform::Platform;
use crate::units::Unit;
use std::path::{Path, PathBuf};

/// Why a measurement file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadingError {
    /// The file cannot be read or parsed (file, line, column).
    #[error(transparent)]
    File(#[from] FileError),
    /// The units comment names an unknown unit.
    #[error("{}: line {line}: unknown unit `{unit}` in the units comment (one of in, ft, mm, m)", file.display())]
    UnknownUnit {
        /// The measurement file.
        file: PathBuf,
        /// 1-based line of the comment.
        line: usize,
        /// The unit as written.
        unit: String,
    },
    /// A value, converted to the platform's unit, is outside the
    /// platform's plausible range; `hint` names the unit the data look
    /// like, when they look like another one.
    #[error("{}: line {line}: {field}: {message}{}", file.display(), hint.as_ref().map(|h| format!("; {h}")).unwrap_or_default())]
    Implausible {
        /// The measurement file.
        file: PathBuf,
        /// 1-based line of the row.
        line: usize,
        /// The column (`x`, `y`, `z`, `l1` … `l6`).
        field: String,
        /// The value, its unit and the range it is outside of.
        message: String,
        /// The unit-slip hint ([`sanity::unit_hint`]).
        hint: Option<String>,
    },
}

impl ReadingError {
    /// The measurement file.
    pub fn file(&self) -> &Path {
        match self {
            ReadingError::File(f) => f.file(),
            ReadingError::UnknownUnit { file, .. } | ReadingError::Implausible { file, .. } => file,
        }
    }

    /// The 1-based line, when known.
    pub fn line(&self) -> Option<usize> {
        match self {
            ReadingError::File(f) => f.line(),
            ReadingError::UnknownUnit { line, .. } | ReadingError::Implausible { line, .. } => {
                Some(*line)
            }
        }
    }

    /// The column or field, when known.
    pub fn field(&self) -> Option<&str> {
        match self {
            ReadingError::File(f) => f.field(),
            ReadingError::UnknownUnit { .. } => Some("units"),
            ReadingError::Implausible { field, .. } => Some(field),
        }
    }
}

/// The parse of a unit's name (`in`, `ft`, `mm`, `m`).
pub fn parse_unit(name: &str) -> Option<Unit> {
    match name {
        "ft" => Some(Unit::Ft),
        "in" => Some(Unit::In),
        "mm" => Some(Unit::Mm),
        "m" => Some(Unit::M),
        _ => None,
    }
}

/// The hints at campaign slips found in a set of measurements
/// ([`MeasurementReader::hints`]).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Hints {
    /// The readings look like another unit than the platform's.
    pub unit: Option<String>,
    /// The readings fit far better with the columns of these two legs
    /// (1-based) swapped.
    pub swapped: Option<(usize, usize)>,
}

impl Hints {
    /// Whether there is no hint.
    pub fn is_empty(&self) -> bool {
        self.unit.is_none() && self.swapped.is_none()
    }

    /// The hints as a suffix of a message: `; hint: …; hint: …`, or empty.
    pub fn suffix(&self) -> String {
        let mut h = String::new();
        if let Some(u) = &self.unit {
            h.push_str(&format!("; hint: {u}"));
        }
        if let Some((i, j)) = self.swapped {
            h.push_str(&format!(
                "; hint: the readings fit far better with columns l{i} and l{j} swapped (legs {i} and {j} swapped in the file?)"
            ));
        }
        h
    }

    /// The hints as a sentence of their own: `hint: …; hint: …`, or empty.
    pub fn text(&self) -> String {
        self.suffix().trim_start_matches("; ").to_string()
    }
}

/// How measurement files of one platform are read (plain data).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasurementReader {
    /// The platform's unit: every length is converted to it.
    pub platform_unit: Unit,
    /// The plausibility limits, in the platform's unit, applied after the
    /// conversion.
    pub limits: MeasurementLimits,
    /// A typical reading, in the platform's unit (mid-stroke), against
    /// which the unit hint compares the readings' median.
    pub typical_reading: f64,
    /// The file's unit, when the caller knows it; `None`: the file's
    /// `# units` comment, else the platform's unit.
    pub file_unit: Option<Unit>,
}

impl MeasurementReader {
    /// The reader of `platform`'s measurement files: its unit, its limits
    /// ([`MeasurementLimits::for_platform`]), mid-stroke as the typical
    /// reading, and `file_unit` if the caller knows the files' unit.
    pub fn for_platform(platform: &Platform, file_unit: Option<Unit>) -> Self {
        let (lmin, lmax) = (platform.limits().l_min, platform.limits().l_max);
        MeasurementReader {
            platform_unit: platform.units(),
            limits: MeasurementLimits::for_platform(platform, 0.0),
            typical_reading: 0.5 * (lmin + lmax),
            file_unit,
        }
    }

    /// The unit of the file `path`: [`MeasurementReader::file_unit`], else
    /// its `# units` comment, else the platform's.
    pub fn unit_of(&self, path: &Path) -> Result<Unit, ReadingError> {
        if let Some(u) = self.file_unit {
            return Ok(u);
        }
        let text = crate::input::read_text(path)?;
        self.unit_in(path, &text)
    }

    /// [`Self::unit_of`] the file `path` whose text is `text`.
    fn unit_in(&self, path: &Path, text: &str) -> Result<Unit, ReadingError> {
        if let Some(u) = self.file_unit {
            return Ok(u);
        }
        match declared_unit(text) {
            None => Ok(self.platform_unit),
            Some(Ok(u)) => Ok(u),
            Some(Err((line, unit))) => Err(ReadingError::UnknownUnit {
                file: path.to_path_buf(),
                line,
                unit,
            }),
        }
    }

    /// Read the measurement file `path` in its unit ([`Self::unit_of`]),
    /// convert it to the platform's, then apply the plausibility limits: a
    /// coordinate beyond `±max_coordinate` or a reading outside
    /// `limits.readings` is [`ReadingError::Implausible`], with the unit
    /// hint when the readings look like another unit.
    pub fn read(&self, path: &Path) -> Result<Measurements, ReadingError> {
        let limits = &self.limits;
        // Read in the file's unit (only the caps and finiteness), then
        // convert; the plausibility limits apply after the conversion.
        let raw_limits = MeasurementLimits {
            readings: None,
            max_coordinate: 1e12,
            ..*limits
        };
        // The file is read once (the size cap first), for its unit comment
        // and its rows.
        let text = Measurements::read_capped(path, &raw_limits)?;
        let unit = self.unit_in(path, &text)?;
        let factor = unit.factor_to(self.platform_unit);
        let mut d = Measurements::from_csv_str(&text, path, &raw_limits)?;
        d.scale_lengths(factor);
        let u = self.platform_unit.as_str();
        let implausible = |line: usize, field: String, message: String, d: &Measurements| {
            ReadingError::Implausible {
                file: path.to_path_buf(),
                line,
                field,
                message,
                hint: sanity::unit_hint(d, self.typical_reading, self.platform_unit),
            }
        };
        for m in &d.rows {
            let c = match &m.observation {
                Observation::Pose(p) => p.position,
                Observation::Position(c) => *c,
            };
            if let Some(k) = (0..3).find(|&k| c[k].abs() > limits.max_coordinate) {
                return Err(implausible(
                    m.line,
                    ["x", "y", "z"][k].to_string(),
                    format!("{} {u} is beyond ±{} {u}", c[k], limits.max_coordinate),
                    &d,
                ));
            }
        }
        if let Some((lo, hi)) = limits.readings {
            for m in &d.rows {
                if let Some(k) = (0..6).find(|&k| !(lo..=hi).contains(&m.readings[k])) {
                    return Err(implausible(
                        m.line,
                        format!("l{}", k + 1),
                        format!(
                            "reading {} {u} outside the plausible range [{lo}, {hi}] {u}",
                            m.readings[k]
                        ),
                        &d,
                    ));
                }
            }
        }
        Ok(d)
    }

    /// The hints at campaign slips in `data` (read by [`Self::read`]): a
    /// unit slip, and, for rows in the platform's frame (`frames` false),
    /// two legs' columns swapped ([`sanity::swapped_legs`] against `model`).
    pub fn hints<M: KinematicModel>(&self, model: &M, data: &Measurements, frames: bool) -> Hints {
        Hints {
            unit: sanity::unit_hint(data, self.typical_reading, self.platform_unit),
            swapped: if frames {
                None
            } else {
                sanity::swapped_legs(model, data)
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::simulate::{measure, spread_poses, Noise};
    use crate::ConventionalModel;

    fn fau() -> Platform {
        Platform::from_file(Path::new("problems/fau.toml")).unwrap()
    }

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("stewart-reading-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn data(model: &ConventionalModel) -> Measurements {
        measure(
            model,
            &spread_poses(12, 5.8, 1.2, 0.7, 12.0, 3),
            None,
            &Noise::default(),
            0,
        )
        .unwrap()
    }

    #[test]
    fn a_mm_file_against_a_ft_platform_is_refused_with_the_unit_hint_then_read_with_its_unit() {
        let platform = fau();
        let model = ConventionalModel::new(&platform);
        let exact = data(&model);
        let mut mm = exact.clone();
        mm.scale_lengths(304.8);
        let d = tmp("mm");
        let file = d.join("mm.csv");
        std::fs::write(&file, mm.to_csv()).unwrap();
        let reader = MeasurementReader::for_platform(&platform, None);
        let e = reader.read(&file).unwrap_err();
        let ReadingError::Implausible {
            line, field, hint, ..
        } = &e
        else {
            panic!("{e:?}")
        };
        // the first implausible value is the first row's first reading
        // (its position is within the platform's reach even in mm)
        assert_eq!((*line, field.as_str()), (2, "l1"), "{e}");
        let hint = hint.as_deref().unwrap();
        assert!(
            hint.contains("look like mm") && hint.contains("unit as mm"),
            "{hint}"
        );
        let m = e.to_string();
        assert!(
            m.starts_with(&format!("{}: line 2: l1: reading ", file.display()))
                && m.contains("outside the plausible range")
                && m.ends_with(&format!("; {hint}")),
            "{m}"
        );
        // Given the unit (or a header comment), the file is read and
        // converted back to the platform's unit.
        let given = MeasurementReader::for_platform(&platform, Some(Unit::Mm));
        let back = given.read(&file).unwrap();
        let header = d.join("header.csv");
        std::fs::write(&header, format!("# units = mm\n{}", mm.to_csv())).unwrap();
        let commented = reader.read(&header).unwrap();
        for (a, b) in back.rows.iter().zip(&exact.rows) {
            assert!((a.readings - b.readings).amax() < 1e-12);
            assert!(a.pose().unwrap().position_distance(b.pose().unwrap()) < 1e-12);
        }
        assert_eq!(back.rows.len(), commented.rows.len());
        assert!((back.rows[3].readings - commented.rows[3].readings).amax() == 0.0);
        // An unknown unit in the comment names its line.
        let bad = d.join("bad.csv");
        std::fs::write(&bad, format!("# units = furlong\n{}", mm.to_csv())).unwrap();
        let e = reader.read(&bad).unwrap_err();
        assert!(matches!(&e, ReadingError::UnknownUnit { line: 1, unit, .. } if unit == "furlong"));
        assert!(
            e.to_string().contains("line 1: unknown unit `furlong`"),
            "{e}"
        );
        // The file is read once, its size cap first (before its unit
        // comment is looked at).
        let mut capped = MeasurementReader::for_platform(&platform, None);
        capped.limits.max_bytes = 64;
        let e = capped.read(&bad).unwrap_err();
        assert!(
            matches!(&e, ReadingError::File(_))
                && e.to_string().contains("more than the limit of 64"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_coordinate_beyond_reach_names_its_axis_and_swapped_columns_are_hinted() {
        let platform = fau();
        let model = ConventionalModel::new(&platform);
        let reader = MeasurementReader::for_platform(&platform, None);
        let mut far = data(&model);
        let r = 4;
        if let Observation::Pose(p) = &mut far.rows[r].observation {
            p.position.y = 2.0 * reader.limits.max_coordinate;
        }
        let d = tmp("far");
        let file = d.join("far.csv");
        std::fs::write(&file, far.to_csv()).unwrap();
        let e = reader.read(&file).unwrap_err();
        assert_eq!((e.line(), e.field()), (Some(r + 2), Some("y")), "{e}");
        assert!(e.to_string().contains("ft is beyond ±"), "{e}");
        // exact data in the platform's unit: no hint
        let exact = data(&model);
        assert!(reader.hints(&model, &exact, false).is_empty());
        let mut swapped = exact.clone();
        for m in &mut swapped.rows {
            m.readings.swap_rows(1, 4);
        }
        let h = reader.hints(&model, &swapped, false);
        assert_eq!(h.swapped, Some((2, 5)));
        assert!(h
            .text()
            .starts_with("hint: the readings fit far better with columns l2 and l5"));
        assert_eq!(h.suffix(), format!("; {}", h.text()));
        // with frames the rows are not in the platform's frame: no column test
        assert!(reader.hints(&model, &swapped, true).is_empty());
        let _ = std::fs::remove_dir_all(&d);
    }
}
