//! Which residual an identification minimises: a leaf type shared by the
//! identification driver and the noise weights (so neither imports the other).

use serde::Serialize;

/// Which residual to minimise (see the `identify` module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ResidualKind {
    /// Measured pose against forward kinematics of the readings (eqs. 5.3–5.12).
    #[default]
    Pose,
    /// Readings against inverse kinematics of the measured pose.
    Inverse,
}
