//! Per-channel measurement noise (1σ): positions, rotations and leg
//! readings. One definition shared by `identify` (weights, variance
//! components, standard errors) and `observe` (expected standard errors,
//! the noise floor of the spectrum).
//!
//! The weight of a residual row is `1/σ` of its channel, so the weighted
//! least-squares fit is the maximum-likelihood fit for independent Gaussian
//! noise and `σ̂²·(JᵀWJ)⁻¹` is the covariance of the estimate.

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
