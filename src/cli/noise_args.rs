//! The measurement-noise flags shared by `observe` and `identify`
//! (`--noise-position`, `--noise-rotation-deg`, `--noise-reading`, 1σ), as
//! one clap struct, turned into the library's
//! [`stewart_opt::calibration::noise::NoiseModel`].

use super::CliError;
use stewart_opt::calibration::noise::NoiseModel;
use stewart_opt::units::Unit;

/// Per-channel measurement noise, 1σ.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct NoiseArgs {
    /// Position measurement noise, 1σ per coordinate (platform unit). Default for observe: the seed's Case 2 (uniform ±0.0024 in, σ = 0.0024/√3 in).
    #[arg(long, value_name = "S")]
    pub noise_position: Option<f64>,
    /// Rotation measurement noise, 1σ per axis (degrees). Default for observe: the seed's Case 2 (uniform ±0.0285°, σ = 0.0285/√3°).
    #[arg(long, value_name = "S")]
    pub noise_rotation_deg: Option<f64>,
    /// Leg-reading noise, 1σ (platform unit). Default: exact readings.
    #[arg(long, value_name = "S")]
    pub noise_reading: Option<f64>,
}

/// Largest accepted σ (platform unit or degrees): anything larger is a typo.
const MAX_SIGMA: f64 = 1e6;

impl NoiseArgs {
    /// The channels given (rotation in radians), each checked: finite,
    /// positive, at most 1e6. `None` where not given.
    pub fn given(&self) -> Result<NoiseModel, CliError> {
        let check = |flag: &str, v: Option<f64>| -> Result<Option<f64>, CliError> {
            match v {
                Some(s) if !(s.is_finite() && s > 0.0 && s <= MAX_SIGMA) => Err(CliError::Arg {
                    arg: flag.to_string(),
                    message: format!(
                        "a 1σ noise must be a positive number up to {MAX_SIGMA}, got {s}"
                    ),
                }),
                v => Ok(v),
            }
        };
        Ok(NoiseModel {
            position: check("--noise-position", self.noise_position)?,
            rotation: check("--noise-rotation-deg", self.noise_rotation_deg)?.map(f64::to_radians),
            reading: check("--noise-reading", self.noise_reading)?,
        })
    }

    /// The noise model with the Case 2 default ([`NoiseModel::case2`] in
    /// `unit`) for the position and rotation channels not given, and the
    /// names of the channels so defaulted.
    pub fn with_case2_defaults(
        &self,
        unit: Unit,
    ) -> Result<(NoiseModel, Vec<&'static str>), CliError> {
        let given = self.given()?;
        let c2 = NoiseModel::case2(unit);
        let mut defaulted = Vec::new();
        if given.position.is_none() {
            defaulted.push("position");
        }
        if given.rotation.is_none() {
            defaulted.push("rotation");
        }
        Ok((
            NoiseModel {
                position: given.position.or(c2.position),
                rotation: given.rotation.or(c2.rotation),
                reading: given.reading,
            },
            defaulted,
        ))
    }
}

/// `position 1σ 1.386e-3 ft, rotation 1σ 0.01645°, readings exact`, with
/// the defaulted channels marked.
pub fn describe(noise: &NoiseModel, unit: Unit, defaulted: &[&str]) -> String {
    let mark = |c: &str| {
        if defaulted.contains(&c) {
            " (Case 2 default)"
        } else {
            ""
        }
    };
    let u = unit.as_str();
    let mut s = Vec::new();
    if let Some(p) = noise.position {
        s.push(format!("position 1σ {p:.4e} {u}{}", mark("position")));
    }
    if let Some(r) = noise.rotation {
        s.push(format!(
            "rotation 1σ {:.4e}°{}",
            r.to_degrees(),
            mark("rotation")
        ));
    }
    s.push(match noise.reading {
        Some(d) => format!("readings 1σ {d:.4e} {u}"),
        None => "readings exact".into(),
    });
    s.join(", ")
}
