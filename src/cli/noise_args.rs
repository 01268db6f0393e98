//! The measurement-noise flags of every command that takes them (`observe`,
//! `identify`): `--noise-position`, `--noise-rotation-deg`,
//! `--noise-reading`, 1σ, as one clap struct, checked by the library's one
//! range ([`stewart_opt::calibration::noise::sigma_range`]) and turned into
//! its [`stewart_opt::calibration::noise::NoiseModel`].

use super::CliError;
use stewart_opt::calibration::noise::{check_sigma, Channel, NoiseModel};
use stewart_opt::units::Unit;
use stewart_opt::Platform;

/// Per-channel measurement noise, 1σ.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct NoiseArgs {
    /// Position measurement noise, 1σ per coordinate (platform unit; up to the platform's longest leg). Default: observe takes the seed's Case 2 (uniform ±0.0024 in, σ = 0.0024/√3 in); identify estimates it from the residuals.
    #[arg(long, value_name = "S")]
    pub noise_position: Option<f64>,
    /// Rotation measurement noise, 1σ per axis (degrees, 1e-10 to 10). Default: observe takes the seed's Case 2 (uniform ±0.0285°, σ = 0.0285/√3°); identify estimates it from the residuals.
    #[arg(long, value_name = "S")]
    pub noise_rotation_deg: Option<f64>,
    /// Leg-reading noise, 1σ (platform unit; up to the platform's longest leg). Default: observe takes exact readings; identify estimates it (the inverse residual).
    #[arg(long, value_name = "S")]
    pub noise_reading: Option<f64>,
}

impl NoiseArgs {
    /// The channels given (rotation in radians), each checked against the
    /// one range for `platform` ([`check_sigma`]); `None` where not given.
    pub fn given(&self, platform: &Platform) -> Result<NoiseModel, CliError> {
        let (size, unit) = (platform.limits().l_max, platform.units());
        let check = |flag: &str, channel: Channel, v: Option<f64>| match v {
            None => Ok(None),
            Some(s) => check_sigma(channel, s, size, unit)
                .map(Some)
                .map_err(|message| CliError::Arg {
                    arg: flag.to_string(),
                    message,
                }),
        };
        Ok(NoiseModel {
            position: check("--noise-position", Channel::Position, self.noise_position)?,
            rotation: check(
                "--noise-rotation-deg",
                Channel::Rotation,
                self.noise_rotation_deg,
            )?
            .map(f64::to_radians),
            reading: check("--noise-reading", Channel::Reading, self.noise_reading)?,
        })
    }

    /// The noise model with the Case 2 default ([`NoiseModel::case2`] in
    /// the platform's unit) for the position and rotation channels not
    /// given, and the names of the channels so defaulted.
    pub fn with_case2_defaults(
        &self,
        platform: &Platform,
    ) -> Result<(NoiseModel, Vec<&'static str>), CliError> {
        let given = self.given(platform)?;
        let c2 = NoiseModel::case2(platform.units());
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
