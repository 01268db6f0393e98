//! Per-channel measurement noise (1σ): positions, rotations and leg
//! readings. One definition shared by `identify` (weights, variance
//! components, standard errors) and `observe` (expected standard errors,
//! the noise floor of the spectrum).
//!
//! The weight of a residual row is `1/σ` of its channel, so the weighted
//! least-squares fit is the maximum-likelihood fit for independent Gaussian
//! noise and `σ̂²·(JᵀWJ)⁻¹` is the covariance of the estimate.

use super::measurements::{Measurement, Observation};
use super::residual::ResidualKind;
use crate::units::Unit;
use serde::Serialize;

/// The seed's Case 2 noise half-widths (section 5.3): uniform in ±0.0024 in
/// per position coordinate and ±0.0285° per rotation axis.
pub const CASE2_POSITION_HALF_WIDTH_IN: f64 = 0.0024;
/// See [`CASE2_POSITION_HALF_WIDTH_IN`].
pub const CASE2_ANGLE_HALF_WIDTH_DEG: f64 = 0.0285;

/// Per-channel 1σ measurement noise. `None` for a channel means "not
/// given": `identify` estimates it from the residuals (variance
/// components), `observe` uses the default of [`NoiseModel::case2`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct NoiseModel {
    /// Position noise per coordinate, 1σ (platform unit).
    pub position: Option<f64>,
    /// Rotation noise per axis, 1σ (radians).
    pub rotation: Option<f64>,
    /// Leg-reading noise, 1σ (platform unit).
    pub reading: Option<f64>,
}

impl NoiseModel {
    /// The seed's Case 2 noise as 1σ of the uniform distributions
    /// (`σ = h/√3`), readings exact (σ = 0 is not a weight: `None`), in `unit`.
    pub fn case2(unit: Unit) -> Self {
        let s3 = 3f64.sqrt();
        NoiseModel {
            position: Some(CASE2_POSITION_HALF_WIDTH_IN * Unit::In.factor_to(unit) / s3),
            rotation: Some(CASE2_ANGLE_HALF_WIDTH_DEG.to_radians() / s3),
            reading: None,
        }
    }

    /// Check every given σ is finite and positive (an error names the
    /// channel: `position`, `rotation` or `reading`).
    pub fn validate(&self) -> Result<(), (&'static str, f64)> {
        for (name, v) in [
            ("position", self.position),
            ("rotation", self.rotation),
            ("reading", self.reading),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err((name, v));
                }
            }
        }
        Ok(())
    }
}

/// The channel a residual row measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Channel {
    /// A position coordinate (platform unit).
    Position,
    /// A rotation axis (radians).
    Rotation,
    /// A leg reading (platform unit).
    Reading,
}

impl Channel {
    /// Every channel, in the order of [`NoiseModel`]'s fields.
    pub const ALL: [Channel; 3] = [Channel::Position, Channel::Rotation, Channel::Reading];

    /// Name (`position`, `rotation`, `reading`).
    pub fn name(self) -> &'static str {
        match self {
            Channel::Position => "position",
            Channel::Rotation => "rotation",
            Channel::Reading => "reading",
        }
    }
}

/// The largest 1σ of a length channel (position, reading) over the
/// platform's size ([`sigma_range`]).
pub const MAX_SIGMA_PER_SIZE: f64 = 1.0;
/// The smallest 1σ of a length channel over the platform's size: below it
/// the weights `1/σ` of a residual would overflow.
pub const MIN_SIGMA_PER_SIZE: f64 = 1e-12;
/// The largest rotation 1σ (degrees).
pub const MAX_SIGMA_ROTATION_DEG: f64 = 10.0;
/// The smallest rotation 1σ (degrees).
pub const MIN_SIGMA_ROTATION_DEG: f64 = 1e-10;

/// The accepted range of a channel's 1σ, for a platform of size `size`
/// (its longest leg, [`crate::platform::Limits::l_max`], platform unit):
/// lengths from 1e-12 to 1 times the size (a noise as large as the whole
/// machine is a typo or a unit slip), rotations from 1e-10° to 10° (the
/// rotation residual is linearised; no tracker is that bad). In the
/// channel's unit: platform unit for lengths, degrees for rotations. One
/// rule for the `--noise-*` flags of every command and the campaign file.
pub fn sigma_range(channel: Channel, size: f64) -> (f64, f64) {
    match channel {
        Channel::Rotation => (MIN_SIGMA_ROTATION_DEG, MAX_SIGMA_ROTATION_DEG),
        Channel::Position | Channel::Reading => {
            (MIN_SIGMA_PER_SIZE * size, MAX_SIGMA_PER_SIZE * size)
        }
    }
}

/// Check a 1σ `value` of `channel` (platform unit, degrees for rotations)
/// against [`sigma_range`]; the message says the range and its unit
/// (`unit`, the platform's) but not where the value came from.
pub fn check_sigma(channel: Channel, value: f64, size: f64, unit: Unit) -> Result<f64, String> {
    let (lo, hi) = sigma_range(channel, size);
    if value.is_finite() && value >= lo && value <= hi {
        return Ok(value);
    }
    let show = crate::input::show;
    let range = match channel {
        Channel::Rotation => format!("from {}° to {}°", show(lo), show(hi)),
        _ => format!(
            "from {} to {} {} (1e-12 to 1 times the platform's longest leg)",
            show(lo),
            show(hi),
            unit.as_str()
        ),
    };
    Err(format!(
        "a 1σ {} noise must be a number {range}, got {}",
        channel.name(),
        show(value)
    ))
}

/// The channels of the residual rows of one measurement, in row order, for
/// a residual kind: pose rows `(δp, δr)` = 3 position + 3 rotation, the
/// inverse residual 6 readings, position-only rows 3 positions.
pub fn row_channels(kind: ResidualKind, observation: &Observation) -> &'static [Channel] {
    use Channel::*;
    match (kind, observation) {
        (ResidualKind::Inverse, _) => &[Reading; 6],
        (ResidualKind::Pose, Observation::Pose(_)) => {
            &[Position, Position, Position, Rotation, Rotation, Rotation]
        }
        (ResidualKind::Pose, Observation::Position(_)) => &[Position; 3],
    }
}

impl NoiseModel {
    /// The 1σ of a channel, if given.
    pub fn sigma(&self, channel: Channel) -> Option<f64> {
        match channel {
            Channel::Position => self.position,
            Channel::Rotation => self.rotation,
            Channel::Reading => self.reading,
        }
    }

    /// Set the 1σ of a channel.
    pub fn set(&mut self, channel: Channel, sigma: Option<f64>) {
        match channel {
            Channel::Position => self.position = sigma,
            Channel::Rotation => self.rotation = sigma,
            Channel::Reading => self.reading = sigma,
        }
    }

    /// Every channel not given here taken from `fallback`.
    pub fn or(&self, fallback: &NoiseModel) -> NoiseModel {
        NoiseModel {
            position: self.position.or(fallback.position),
            rotation: self.rotation.or(fallback.rotation),
            reading: self.reading.or(fallback.reading),
        }
    }

    /// The weights `1/σ` of the rows of the **unweighted** residual vector
    /// of `kind` on `data` (rotation rows in radians, i.e. rotation weight
    /// 1; position and reading rows in the length unit), in the order of
    /// the residual: measurement by measurement, rows as [`row_channels`].
    /// Multiplying row `i` of the residual and of its Jacobian by `w_i`
    /// makes every row unit variance (the maximum-likelihood weighting for
    /// independent Gaussian noise). A channel the data use but this model
    /// does not give is an `Err` naming it.
    pub fn row_weights(
        &self,
        kind: ResidualKind,
        data: &[Measurement],
    ) -> Result<Vec<f64>, Channel> {
        let mut w = Vec::with_capacity(6 * data.len());
        for m in data {
            for &c in row_channels(kind, &m.observation) {
                let s = self.sigma(c).filter(|s| s.is_finite() && *s > 0.0);
                w.push(1.0 / s.ok_or(c)?);
            }
        }
        Ok(w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose::Pose;
    use nalgebra::{Vector3, Vector6};

    #[test]
    fn row_weights_follow_the_channels_of_each_row() {
        let pose = Measurement {
            line: 1,
            observation: Observation::Pose(Pose::identity()),
            readings: Vector6::zeros(),
        };
        let point = Measurement {
            observation: Observation::Position(Vector3::zeros()),
            ..pose
        };
        let n = NoiseModel {
            position: Some(0.5),
            rotation: Some(0.25),
            reading: Some(0.125),
        };
        let w = n.row_weights(ResidualKind::Pose, &[pose]).unwrap();
        assert_eq!(w, vec![2.0, 2.0, 2.0, 4.0, 4.0, 4.0]);
        let w = n.row_weights(ResidualKind::Inverse, &[pose]).unwrap();
        assert_eq!(w, vec![8.0; 6]);
        let w = n.row_weights(ResidualKind::Pose, &[point, point]).unwrap();
        assert_eq!(w, vec![2.0; 6]);
        let case2 = NoiseModel::case2(Unit::In);
        assert_eq!(
            case2.row_weights(ResidualKind::Inverse, &[pose]),
            Err(Channel::Reading)
        );
        assert!((case2.position.unwrap() - 0.0024 / 3f64.sqrt()).abs() < 1e-15);
    }
}
