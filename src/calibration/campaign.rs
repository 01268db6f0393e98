//! The identification campaign file (`identify --campaign FILE.toml`,
//! issue 16 item 3): what a calibration engineer knows about a measurement
//! campaign besides the measurements — the tracker's noise (1σ per
//! channel) and the unit of the measurement file.
//!
//! ```toml
//! units = "mm"            # the measurement file's lengths (optional)
//! [noise]                 # 1σ; a channel left out is estimated
//! position = 0.0035       # per coordinate, platform unit
//! rotation_deg = 0.0165   # per axis, degrees
//! reading = 0.001         # leg readings, platform unit
//! ```
//!
//! Noise lengths are in the platform's unit (as the `--noise-*` flags); the
//! command line overrides the file channel by channel. Every value is
//! checked against the one range of the `--noise-*` flags
//! ([`super::noise::sigma_range`]: lengths up to the platform's longest
//! leg, rotations up to 10°) and a bad one is reported with its file,
//! field (`noise.position`) and line.

use super::noise::{check_sigma, Channel, NoiseModel};
use crate::input::{from_toml, read_text, FileError, Spans};
use crate::platform::Platform;
use crate::units::Unit;
use serde::Deserialize;
use std::path::Path;
use toml::Spanned;

/// A campaign file, read and checked.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Campaign {
    /// The noise given (rotation in radians); channels not given are `None`.
    pub noise: NoiseModel,
    /// The measurement file's unit, when the file says.
    pub units: Option<Unit>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    units: Option<Spanned<String>>,
    noise: Option<RawNoise>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNoise {
    position: Option<Spanned<f64>>,
    rotation_deg: Option<Spanned<f64>>,
    reading: Option<Spanned<f64>>,
}

impl Campaign {
    /// Read and check `path`, the campaign of `platform` (whose unit the
    /// noise lengths are in and whose size bounds them).
    pub fn from_file(path: &Path, platform: &Platform) -> Result<Campaign, FileError> {
        let text = read_text(path)?;
        Self::from_text(&text, path, platform)
    }

    /// Parse and check the text of `file` (see [`Campaign::from_file`]).
    pub fn from_text(text: &str, file: &Path, platform: &Platform) -> Result<Campaign, FileError> {
        let raw: Raw = from_toml(text, file)?;
        let spans = Spans { file, text };
        let units = match &raw.units {
            None => None,
            Some(u) => Some(
                Unit::NAMES
                    .iter()
                    .zip([Unit::Ft, Unit::In, Unit::Mm, Unit::M])
                    .find(|(n, _)| **n == u.get_ref().as_str())
                    .map(|(_, unit)| unit)
                    .map_or_else(
                        || {
                            spans.err(
                                "units",
                                u.span(),
                                format!(
                                    "unknown unit `{}` (one of in, ft, mm, m)",
                                    crate::input::truncate_echo(u.get_ref())
                                ),
                            )
                        },
                        Ok,
                    )?,
            ),
        };
        let (size, unit) = (platform.limits().l_max, platform.units());
        let sigma = |field: &str,
                     channel: Channel,
                     v: &Option<Spanned<f64>>|
         -> Result<Option<f64>, FileError> {
            match v {
                None => Ok(None),
                Some(s) => match check_sigma(channel, *s.get_ref(), size, unit) {
                    Ok(x) => Ok(Some(x)),
                    Err(message) => spans.err(field, s.span(), message),
                },
            }
        };
        let noise = match &raw.noise {
            None => NoiseModel::default(),
            Some(n) => NoiseModel {
                position: sigma("noise.position", Channel::Position, &n.position)?,
                rotation: sigma("noise.rotation_deg", Channel::Rotation, &n.rotation_deg)?
                    .map(f64::to_radians),
                reading: sigma("noise.reading", Channel::Reading, &n.reading)?,
            },
        };
        Ok(Campaign { noise, units })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// problems/fau.toml: unit ft, longest leg Lmax.
    fn fau() -> Platform {
        Platform::from_file(Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/problems/fau.toml"
        )))
        .unwrap()
    }

    #[test]
    fn reads_the_noise_and_the_unit() {
        let c = Campaign::from_text(
            "units = \"mm\"\n[noise]\nposition = 0.5\nrotation_deg = 0.01\n",
            Path::new("c.toml"),
            &fau(),
        )
        .unwrap();
        assert_eq!(c.units, Some(Unit::Mm));
        assert_eq!(c.noise.position, Some(0.5));
        assert!((c.noise.rotation.unwrap() - 0.01f64.to_radians()).abs() < 1e-18);
        assert_eq!(c.noise.reading, None);
        let empty = Campaign::from_text("", Path::new("c.toml"), &fau()).unwrap();
        assert_eq!(empty, Campaign::default());
        // the ends of the range are accepted
        let edge = Campaign::from_text(
            "[noise]\nposition = 7.5\nrotation_deg = 10.0\nreading = 1e-11\n",
            Path::new("c.toml"),
            &fau(),
        )
        .unwrap();
        assert_eq!(edge.noise.position, Some(7.5));
    }

    #[test]
    fn a_bad_value_names_the_field_and_the_line() {
        for (text, field, line) in [
            (
                "[noise]\nposition = 0.5\nreading = -1.0\n",
                "noise.reading",
                3,
            ),
            ("\n[noise]\nrotation_deg = 0.0\n", "noise.rotation_deg", 3),
            ("units = \"yd\"\n", "units", 1),
            ("[noise]\nposition = nan\n", "noise.position", 2),
            // the one range: lengths up to the longest leg (7.5 ft), not
            // below 1e-12 of it; rotations 1e-10° to 10°
            ("[noise]\nposition = 7.6\n", "noise.position", 2),
            ("[noise]\nreading = 1e-300\n", "noise.reading", 2),
            ("[noise]\nrotation_deg = 10.5\n", "noise.rotation_deg", 2),
        ] {
            let e = Campaign::from_text(text, Path::new("c.toml"), &fau()).unwrap_err();
            assert_eq!(e.field(), Some(field), "{text}: {e}");
            assert_eq!(e.line(), Some(line), "{text}: {e}");
            assert!(e.to_string().starts_with("c.toml:"), "{e}");
        }
        // Unknown keys are refused by name.
        let e = Campaign::from_text("[noise]\npositon = 0.1\n", Path::new("c.toml"), &fau())
            .unwrap_err();
        assert!(e.to_string().contains("positon"), "{e}");
    }
}
