//! Length units declared by a platform file.

use serde::{Deserialize, Serialize};
use std::fmt;

/// The length unit of a platform file (`units = "ft" | "in" | "mm" | "m"`).
///
/// All lengths in one platform (joint coordinates, leg limits, link diameter,
/// positions of poses) are in this unit; reports state it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Unit {
    /// Feet.
    Ft,
    /// Inches.
    #[default]
    In,
    /// Millimetres.
    Mm,
    /// Metres.
    M,
}

impl Unit {
    /// The names accepted in files.
    pub const NAMES: [&'static str; 4] = ["ft", "in", "mm", "m"];

    /// Length of one of this unit in metres.
    pub fn metres(self) -> f64 {
        match self {
            Unit::Ft => 0.3048,
            Unit::In => 0.0254,
            Unit::Mm => 0.001,
            Unit::M => 1.0,
        }
    }

    /// Factor converting a length in `self` to a length in `to`.
    pub fn factor_to(self, to: Unit) -> f64 {
        self.metres() / to.metres()
    }

    /// The name used in files and reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Unit::Ft => "ft",
            Unit::In => "in",
            Unit::Mm => "mm",
            Unit::M => "m",
        }
    }
}

impl fmt::Display for Unit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_are_consistent() {
        assert!((Unit::Ft.factor_to(Unit::In) - 12.0).abs() < 1e-12);
        assert!((Unit::M.factor_to(Unit::Mm) - 1000.0).abs() < 1e-9);
        assert!((Unit::In.factor_to(Unit::Mm) - 25.4).abs() < 1e-12);
        for u in [Unit::Ft, Unit::In, Unit::Mm, Unit::M] {
            assert!((u.factor_to(Unit::M) * Unit::M.factor_to(u) - 1.0).abs() < 1e-15);
        }
    }
}
