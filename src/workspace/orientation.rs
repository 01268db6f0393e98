//! Orientation sets (section 2.3.1, Figs. 2.8c–f and 2.9): the workspace for
//! a roll/pitch/yaw box is the set of positions at which *every* orientation
//! of the box is feasible ("dexterous"), or optionally *some* orientation
//! ("reachable").
//!
//! A box is sampled by a grid of `n` values per axis, the end points
//! included (`n = 2` is the eight vertices; `n = 1` means the box's lower
//! corner only and is accepted for degenerate boxes). The sampled dexterous
//! workspace contains the exact one and shrinks towards it as `n` grows;
//! [`crate::workspace::orientation_convergence`] measures how fast.

use crate::pose::rotation_from_rpy;
use nalgebra::Rotation3;
use serde::{Deserialize, Serialize};

/// How the feasible sets of the orientations of a set are combined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum SetMode {
    /// Positions feasible for every orientation (dexterous workspace).
    #[default]
    All,
    /// Positions feasible for at least one orientation (reachable workspace).
    Any,
}

/// A roll (Z) / pitch (Y) / yaw (X) box in degrees, seed convention
/// `R = Rz(roll)·Ry(pitch)·Rx(yaw)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RpyBox {
    /// Roll range `[lo, hi]`, degrees.
    pub roll: [f64; 2],
    /// Pitch range, degrees.
    pub pitch: [f64; 2],
    /// Yaw range, degrees.
    pub yaw: [f64; 2],
}

impl RpyBox {
    /// A single orientation.
    pub fn point(roll: f64, pitch: f64, yaw: f64) -> Self {
        RpyBox {
            roll: [roll, roll],
            pitch: [pitch, pitch],
            yaw: [yaw, yaw],
        }
    }

    /// The same range `[lo, hi]` on all three axes (the seed's "0 to +10°").
    pub fn uniform(lo: f64, hi: f64) -> Self {
        RpyBox {
            roll: [lo, hi],
            pitch: [lo, hi],
            yaw: [lo, hi],
        }
    }

    /// Whether the box is a single orientation.
    pub fn is_point(&self) -> bool {
        self.roll[0] == self.roll[1] && self.pitch[0] == self.pitch[1] && self.yaw[0] == self.yaw[1]
    }

    /// Number of rotations [`RpyBox::sample`] returns for `n`, without
    /// building them (for work estimates).
    pub fn sample_count(&self, n: usize) -> usize {
        let axis = |r: [f64; 2]| if r[0] == r[1] || n <= 1 { 1 } else { n };
        axis(self.roll)
            .saturating_mul(axis(self.pitch))
            .saturating_mul(axis(self.yaw))
    }

    /// `n` values per (non-degenerate) axis, end points included; degenerate
    /// axes contribute one value. Returns the rotations, roll slowest.
    pub fn sample(&self, n: usize) -> Vec<Rotation3<f64>> {
        let axis = |r: [f64; 2]| -> Vec<f64> {
            if r[0] == r[1] || n <= 1 {
                vec![r[0]]
            } else {
                (0..n)
                    .map(|k| r[0] + (r[1] - r[0]) * k as f64 / (n - 1) as f64)
                    .collect()
            }
        };
        let (rs, ps, ys) = (axis(self.roll), axis(self.pitch), axis(self.yaw));
        let mut out = Vec::with_capacity(rs.len() * ps.len() * ys.len());
        for &r in &rs {
            for &p in &ps {
                for &y in &ys {
                    out.push(rotation_from_rpy(
                        r.to_radians(),
                        p.to_radians(),
                        y.to_radians(),
                    ));
                }
            }
        }
        out
    }
}

/// A sampled orientation set and how its members are combined.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationSet {
    /// The rotations.
    pub rotations: Vec<Rotation3<f64>>,
    /// All (dexterous) or any (reachable).
    pub mode: SetMode,
}

impl OrientationSet {
    /// One orientation.
    pub fn single(r: Rotation3<f64>) -> Self {
        OrientationSet {
            rotations: vec![r],
            mode: SetMode::All,
        }
    }

    /// The plate parallel to the base.
    pub fn identity() -> Self {
        Self::single(Rotation3::identity())
    }

    /// One orientation from roll, pitch, yaw in degrees.
    pub fn rpy_deg(roll: f64, pitch: f64, yaw: f64) -> Self {
        Self::single(rotation_from_rpy(
            roll.to_radians(),
            pitch.to_radians(),
            yaw.to_radians(),
        ))
    }

    /// A box sampled with `n` values per axis.
    pub fn sampled_box(b: &RpyBox, n: usize, mode: SetMode) -> Self {
        OrientationSet {
            rotations: b.sample(n),
            mode,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampling_includes_vertices_and_counts() {
        let b = RpyBox::uniform(0.0, 10.0);
        assert_eq!(b.sample(2).len(), 8);
        assert_eq!(b.sample(4).len(), 64);
        let s = b.sample(3);
        let far = rotation_from_rpy(10f64.to_radians(), 10f64.to_radians(), 10f64.to_radians());
        assert!(s.iter().any(|r| (r.matrix() - far.matrix()).norm() < 1e-14));
        assert_eq!(RpyBox::point(1.0, 2.0, 3.0).sample(5).len(), 1);
        let mixed = RpyBox {
            roll: [0.0, 10.0],
            pitch: [0.0, 0.0],
            yaw: [-5.0, 5.0],
        };
        assert_eq!(mixed.sample(3).len(), 9);
        for n in 0..5 {
            assert_eq!(mixed.sample_count(n), mixed.sample(n).len());
            assert_eq!(b.sample_count(n), b.sample(n).len());
        }
    }
}
