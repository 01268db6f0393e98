//! The orientation-sampling convergence study (section 2.2).

use super::orientation::{OrientationSet, RpyBox, SetMode};
use super::volume::{volume_with_progress, VolumeOptions, ROWS_PER_PANEL};
use super::WorkspaceError;
use crate::platform::Platform;
use crate::progress::{Progress, Stage};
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
    orientation_convergence_with_progress(platform, rpy, mode, ns, opts, &())
}

/// [`orientation_convergence`], reporting progress per quadrature row of
/// every volume (see [`volume_with_progress`]): the total starts as the
/// initial rows of all samplings and grows as each one refines; at the end
/// the position equals the total.
pub fn orientation_convergence_with_progress(
    platform: &Platform,
    rpy: &RpyBox,
    mode: SetMode,
    ns: &[usize],
    opts: &VolumeOptions,
    progress: &dyn Progress,
) -> Result<Vec<ConvergencePoint>, WorkspaceError> {
    opts.validate()?;
    let initial = opts.initial_panels as u64 * ROWS_PER_PANEL;
    let mut done = 0u64;
    progress.set_total(initial.saturating_mul(ns.len() as u64));
    let mut out = Vec::with_capacity(ns.len());
    for (k, &n) in ns.iter().enumerate() {
        let set = OrientationSet::sampled_box(rpy, n, mode);
        progress.message(&format!(
            "sampling {} of {} (n = {n}, {} orientations)",
            k + 1,
            ns.len(),
            set.rotations.len()
        ));
        let later = initial.saturating_mul((ns.len() - k - 1) as u64);
        let stage = Stage::new(progress, done, later);
        let r = volume_with_progress(platform, &set, opts, &stage)?;
        done = done.saturating_add(stage.total());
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
