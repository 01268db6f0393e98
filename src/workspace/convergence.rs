//! The orientation-sampling convergence study (section 2.2).

use super::orientation::{OrientationSet, RpyBox, SetMode};
use super::volume::{volume, VolumeOptions};
use super::WorkspaceError;
use crate::platform::Platform;
use serde::Serialize;

/// One point of an orientation-sampling convergence study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConvergencePoint {
    /// Samples per axis.
    pub n: usize,
    /// Orientations in the sampled set.
    pub orientations: usize,
    /// The volume and its quadrature error.
    pub volume: f64,
    /// Quadrature error estimate of `volume`.
    pub volume_error: f64,
    /// `|V_n − V_last| / V_last` against the densest sampling of the study.
    pub relative_change: f64,
}

/// Volume of the box's workspace for each sampling `n` in `ns` (section 2.2):
/// the dexterous volume decreases towards its limit as `n` grows, and the
/// change against the densest sampling tells which `n` is enough.
pub fn orientation_convergence(
    platform: &Platform,
    rpy: &RpyBox,
    mode: SetMode,
    ns: &[usize],
    opts: &VolumeOptions,
) -> Result<Vec<ConvergencePoint>, WorkspaceError> {
    let mut out = Vec::with_capacity(ns.len());
    for &n in ns {
        let set = OrientationSet::sampled_box(rpy, n, mode);
        let r = volume(platform, &set, opts)?;
        out.push(ConvergencePoint {
            n,
            orientations: set.rotations.len(),
            volume: r.volume,
            volume_error: r.volume_error,
            relative_change: 0.0,
        });
    }
    if let Some(last) = out.last().map(|p| p.volume) {
        for p in &mut out {
            p.relative_change = if last > 0.0 {
                (p.volume - last).abs() / last
            } else {
                0.0
            };
        }
    }
    Ok(out)
}
