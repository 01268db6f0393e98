//! The volume driver: options, status and result of [`volume`], the
//! adaptive refinement of the polar panels.

use super::boundary::BoundaryShare;
use super::centre::find_centre;
use super::extent::z_extent;

/// Vertical lines per axis of the scan that starts the z-extent searches.
pub const Z_EXTENT_GRID: usize = 40;
use super::line::{LegFrame, LineOptions};
use super::orientation::OrientationSet;
use super::quadrature::{Panel, Rays, Sums, MAX_AZIMUTH};
use super::rays::ray_length;
use super::set::{frames, set_bounding_box};
use super::WorkspaceError;
use crate::platform::Platform;
use crate::progress::Progress;
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::Serialize;

/// Whether a volume was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum VolumeStatus {
    /// A non-empty workspace was integrated and the error estimate is within
    /// the requested tolerance (`volume_error <= tolerance·volume`).
    Solved,
    /// A non-empty workspace was integrated, but the panel budget
    /// (`max_panels`) ran out, or the rows reached [`MAX_AZIMUTH`] azimuths,
    /// before the error estimate reached the requested tolerance: `volume` and `volume_error` are still what was
    /// computed (issue 8, class 8: never "solved" when the tolerance was
    /// missed).
    ToleranceNotMet,
    /// No feasible position was found by the centre search (volume 0).
    Empty,
}

/// Options of [`volume`], in the style of solver settings: plain data with
/// defaults that state a relative error below 1e-3 on the standard platform
/// (true error about 3e-4) in about 5 ms on two cores.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VolumeOptions {
    /// Azimuths per row (even, 8..=[`MAX_AZIMUTH`]); the azimuthal error
    /// estimate uses every other one.
    pub azimuth: usize,
    /// Relative tolerance of the adaptive `μ` quadrature.
    pub tolerance: f64,
    /// Initial Gauss–Kronrod panels in `μ`.
    pub initial_panels: usize,
    /// Largest number of panels.
    pub max_panels: usize,
    /// Accumulate boundary shares and the z-range (a little slower).
    pub boundary: bool,
    /// Line options (interference on/off, root tolerance).
    pub line: LineOptions,
    /// Ray centre; `None` searches for a central feasible point.
    pub centre: Option<Vector3<f64>>,
    /// Vertical lines per axis of the coarse grid of the centre search.
    pub centre_grid: usize,
    /// Lower bound on `|n·u|` in the boundary-area weight `t²/|n·u|`, which
    /// is singular where rays graze the boundary.
    pub grazing_floor: f64,
    /// Also compute the global conditioning index ([`VolumeResult::gci`]) by
    /// the same quadrature (about 16 condition numbers per ray interval and
    /// orientation: slower).
    pub gci: bool,
}

impl Default for VolumeOptions {
    fn default() -> Self {
        VolumeOptions {
            azimuth: 32,
            tolerance: 1e-3,
            initial_panels: 2,
            max_panels: 64,
            boundary: true,
            line: LineOptions::default(),
            centre: None,
            centre_grid: 12,
            grazing_floor: 0.1,
            gci: false,
        }
    }
}

impl VolumeOptions {
    /// The frozen rule: a fixed ray centre and `panels` uniform polar panels
    /// with no adaptive refinement, so that the nodes of the quadrature do
    /// not move with the design and the computed volume is a smooth function
    /// of it (up to the kink corrections of the rows). Design optimisation
    /// and the fixed-node finite differences of the gradient use it; the
    /// status still says whether the tolerance was met.
    pub fn frozen(centre: Vector3<f64>, panels: usize, azimuth: usize, tolerance: f64) -> Self {
        VolumeOptions {
            azimuth,
            tolerance,
            initial_panels: panels,
            max_panels: panels,
            boundary: false,
            centre: Some(centre),
            ..Default::default()
        }
    }

    /// Check every option (also done by [`volume`]).
    pub fn validate(&self) -> Result<(), WorkspaceError> {
        if self.azimuth < 8 || self.azimuth > MAX_AZIMUTH || !self.azimuth.is_multiple_of(2) {
            return Err(WorkspaceError::InvalidOption {
                field: "azimuth",
                message: format!(
                    "must be even and in 8..={MAX_AZIMUTH} (got {})",
                    self.azimuth
                ),
            });
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(WorkspaceError::InvalidOption {
                field: "tolerance",
                message: format!("must be in (0, 1) (got {})", self.tolerance),
            });
        }
        if self.initial_panels < 1 || self.max_panels < self.initial_panels {
            return Err(WorkspaceError::InvalidOption {
                field: "max_panels",
                message: format!(
                    "need 1 <= initial_panels <= max_panels (got {} and {})",
                    self.initial_panels, self.max_panels
                ),
            });
        }
        if self.centre_grid < 2 {
            return Err(WorkspaceError::InvalidOption {
                field: "centre_grid",
                message: format!("must be >= 2 (got {})", self.centre_grid),
            });
        }
        if !(self.line.root_tolerance > 0.0 && self.line.root_tolerance < 1e-2) {
            return Err(WorkspaceError::InvalidOption {
                field: "line.root_tolerance",
                message: format!("must be in (0, 1e-2) (got {})", self.line.root_tolerance),
            });
        }
        let c = self.line.min_inverse_condition;
        if !(c.is_finite() && (0.0..1.0).contains(&c)) {
            return Err(WorkspaceError::InvalidOption {
                field: "line.min_inverse_condition",
                message: format!("must be in [0, 1) (got {c})"),
            });
        }
        if !(self.grazing_floor > 0.0 && self.grazing_floor <= 1.0) {
            return Err(WorkspaceError::InvalidOption {
                field: "grazing_floor",
                message: format!("must be in (0, 1] (got {})", self.grazing_floor),
            });
        }
        if let Some(c) = self.centre {
            if !c.iter().all(|x| x.is_finite()) {
                return Err(WorkspaceError::InvalidOption {
                    field: "centre",
                    message: "must have finite coordinates".into(),
                });
            }
        }
        Ok(())
    }
}

/// A workspace volume with its error estimate and the resolution used.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VolumeResult {
    /// Whether a workspace was found.
    pub status: VolumeStatus,
    /// Volume (length unit cubed).
    pub volume: f64,
    /// Estimated absolute error of `volume`: `polar_error + azimuth_error`.
    pub volume_error: f64,
    /// Azimuthal part: `Σ w |F_n − F_{n/2}|` over the rows.
    pub azimuth_error: f64,
    /// Polar part: `Σ (|K15 − G7| + kink bounds)` over the panels.
    pub polar_error: f64,
    /// Azimuths per row of the base rule.
    pub azimuth: usize,
    /// The largest azimuth count a row was refined to when the base rule did
    /// not meet the tolerance (issue 18); `None` when no row was refined.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub azimuth_refined: Option<usize>,
    /// Gauss–Kronrod panels in `μ` (15 rows each).
    pub panels: usize,
    /// Rays traced.
    pub rays: usize,
    /// Ray centre.
    pub centre: [f64; 3],
    /// Lowest point of the workspace: compass searches over vertical lines
    /// (closed form along each) from the lowest boundary point the rays met
    /// and from the three lowest lines of the centre grid; the best is kept.
    pub z_min: f64,
    /// Highest point of the workspace, found the same way.
    pub z_max: f64,
    /// Share of the boundary area bound by each constraint kind.
    pub boundary_share: BoundaryShare,
    /// Boundary area (with the grazing floor of the options).
    pub boundary_area: f64,
    /// Rays on which an interval set overflowed its capacity.
    pub overflowed_rays: usize,
    /// Global conditioning index (Gosselin–Angeles): the workspace mean of
    /// the inverse condition number `κ⁻¹` (as `ik` reports it), averaged over
    /// the orientations of the set, `∫_W κ̄ dV / V`, by the same quadrature
    /// as the volume ([`VolumeOptions::gci`]; `None` when not asked for or
    /// the workspace is empty). With [`LineOptions::min_inverse_condition`]
    /// it is the mean over the well-conditioned workspace.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gci: Option<f64>,
    /// Estimated absolute error of `gci`: `(e_K + gci·e_V)/V` from the
    /// numerator's polar and azimuthal estimates `e_K` and the volume's `e_V`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gci_error: Option<f64>,
}

/// Workspace volume of `platform` for the orientation set `set`, with its
/// error estimate, z-range and boundary shares (see the module docs).
pub fn volume(
    platform: &Platform,
    set: &OrientationSet,
    opts: &VolumeOptions,
) -> Result<VolumeResult, WorkspaceError> {
    volume_with_progress(platform, set, opts, &())
}

/// Rows (of constant `μ`) in one Gauss–Kronrod panel: the unit of work that
/// [`volume_with_progress`] reports.
pub const ROWS_PER_PANEL: u64 = 15;

/// [`volume`], reporting progress: the total is the rows of the initial rule
/// (`initial_panels × 15`, each row `azimuth` rays through every orientation
/// of the set) and grows by 30 rows with each panel split of the adaptive
/// refinement; `advance(1)` comes as each row finishes (one atomic add per
/// row, from the rayon threads). At the end the position equals the total,
/// which is `panels × 15` of the result (0 for an empty workspace). The
/// result is identical to [`volume`]'s.
pub fn volume_with_progress(
    platform: &Platform,
    set: &OrientationSet,
    opts: &VolumeOptions,
    progress: &dyn Progress,
) -> Result<VolumeResult, WorkspaceError> {
    opts.validate()?;
    let frames = frames(platform, set)?;
    let empty = |centre: Vector3<f64>| VolumeResult {
        status: VolumeStatus::Empty,
        volume: 0.0,
        volume_error: 0.0,
        azimuth_error: 0.0,
        polar_error: 0.0,
        azimuth: opts.azimuth,
        azimuth_refined: None,
        panels: 0,
        rays: 0,
        centre: centre.into(),
        z_min: f64::NAN,
        z_max: f64::NAN,
        boundary_share: BoundaryShare::default(),
        boundary_area: 0.0,
        overflowed_rays: 0,
        gci: None,
        gci_error: None,
    };
    let Some((lo, hi)) = set_bounding_box(&frames, set.mode) else {
        progress.set_total(0);
        return Ok(empty(Vector3::zeros()));
    };
    let centre = match opts.centre {
        Some(c) => c,
        None => match find_centre(&frames, set.mode, opts.centre_grid, &opts.line) {
            Some(c) => c,
            None => {
                progress.set_total(0);
                return Ok(empty(0.5 * (lo + hi)));
            }
        },
    };
    let frames: Vec<LegFrame> = frames.into_iter().map(|f| f.with_origin(centre)).collect();
    let rays = Rays {
        frames: &frames,
        mode: set.mode,
        centre,
        t_max: ray_length(&centre, &lo, &hi),
        azimuth: opts.azimuth,
        grazing_floor: opts.grazing_floor,
        line: opts.line,
        gci: opts.gci,
        progress,
    };
    let wb = opts.boundary;
    let p = opts.initial_panels;
    let mut total_rows = p as u64 * ROWS_PER_PANEL;
    progress.set_total(total_rows);
    let mut panels: Vec<Panel> = (0..p)
        .into_par_iter()
        .map(|k| {
            let a = -1.0 + 2.0 * k as f64 / p as f64;
            let b = -1.0 + 2.0 * (k + 1) as f64 / p as f64;
            rays.panel(a, b, wb, f64::INFINITY)
        })
        .collect();
    // the rows' azimuthal target: the base rule until the tolerance needs more
    let mut row_target = f64::INFINITY;
    loop {
        let total: f64 = panels.iter().map(|q| q.sums.volume).sum();
        let err: f64 = panels.iter().map(|q| q.error).sum();
        let az: f64 = panels.iter().map(|q| q.sums.azimuth_error).sum();
        // refine in μ until polar + azimuthal error meets the tolerance; the
        // azimuthal part does not shrink with panels, so when it alone
        // exceeds the tolerance refine only the polar part to it
        let goal = opts.tolerance * total.abs();
        let target = if az < goal { goal - az } else { goal };
        if err <= target || panels.len() >= opts.max_panels {
            // Adaptive azimuth (issue 18): when the azimuthal part keeps the
            // total above the tolerance, the rows of every panel are refined
            // (Rays::row) to a target of goal/8 each — every panel, not only
            // those above their share: the one-level estimate of a base row
            // can miss its error (a bias of 1.6e-4 on the standard platform
            // at 32 azimuths, which only the two-level difference sees) — so
            // that (Σ w = 2 over μ) the azimuthal part falls to goal/2 or
            // below, unless a row reaches MAX_AZIMUTH (then the status says
            // the tolerance was not met); the polar loop then resumes. A
            // frozen rule (max_panels = initial_panels) is refined in
            // neither direction.
            if err + az > goal && goal > 0.0 && opts.max_panels > opts.initial_panels {
                let t = 0.125 * goal;
                let redo: Vec<usize> = (0..panels.len())
                    .filter(|&i| {
                        let q = &panels[i];
                        q.target > 2.0 * t && q.sums.azimuth_used < MAX_AZIMUTH
                    })
                    .collect();
                if !redo.is_empty() {
                    row_target = t;
                    total_rows += redo.len() as u64 * ROWS_PER_PANEL;
                    progress.set_total(total_rows);
                    let fresh: Vec<Panel> = redo
                        .par_iter()
                        .map(|&i| rays.panel(panels[i].a, panels[i].b, wb, t))
                        .collect();
                    for (&i, q) in redo.iter().zip(fresh) {
                        panels[i] = q;
                    }
                    continue;
                }
            }
            break;
        }
        let worst = panels
            .iter()
            .enumerate()
            .max_by(|x, y| x.1.error.total_cmp(&y.1.error))
            .map(|(i, _)| i)
            .unwrap_or(0);
        let q = panels.swap_remove(worst);
        total_rows += 2 * ROWS_PER_PANEL;
        progress.set_total(total_rows);
        let mid = 0.5 * (q.a + q.b);
        let (l, r) = rayon::join(
            || rays.panel(q.a, mid, wb, row_target),
            || rays.panel(mid, q.b, wb, row_target),
        );
        panels.push(l);
        panels.push(r);
    }
    let mut sums = panels
        .iter()
        .fold(Sums::empty(), |acc, q| acc.merge(q.sums));
    // refine the extreme heights: compass search over vertical lines, from
    // the lowest (highest) boundary point the rays met
    if sums.z_min.is_finite() {
        let (z_min, z_max) = z_extent(
            &frames,
            set.mode,
            &opts.line,
            &lo,
            &hi,
            sums.xy_min,
            sums.xy_max,
            Z_EXTENT_GRID,
        );
        sums.z_min = z_min.min(sums.z_min);
        sums.z_max = z_max.max(sums.z_max);
    }
    let polar_error: f64 = panels.iter().map(|q| q.error).sum();
    let area = sums.share.total();
    let status = if sums.volume > 0.0 {
        if polar_error + sums.azimuth_error <= opts.tolerance * sums.volume {
            VolumeStatus::Solved
        } else {
            VolumeStatus::ToleranceNotMet
        }
    } else {
        VolumeStatus::Empty
    };
    let (gci, gci_error) = if opts.gci && sums.volume > 0.0 {
        let num_err: f64 = panels.iter().map(|q| q.gci_error).sum::<f64>() + sums.gci_azimuth_error;
        let g = sums.gci_volume / sums.volume;
        (
            Some(g),
            Some((num_err + g * (polar_error + sums.azimuth_error)) / sums.volume),
        )
    } else {
        (None, None)
    };
    Ok(VolumeResult {
        status,
        volume: sums.volume,
        volume_error: polar_error + sums.azimuth_error,
        azimuth_error: sums.azimuth_error,
        polar_error,
        azimuth: opts.azimuth,
        azimuth_refined: (sums.azimuth_used > opts.azimuth).then_some(sums.azimuth_used),
        panels: panels.len(),
        rays: sums.rays,
        centre: centre.into(),
        z_min: sums.z_min,
        z_max: sums.z_max,
        boundary_share: sums.share.normalised(),
        boundary_area: area,
        overflowed_rays: sums.overflowed,
        gci,
        gci_error,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::workspace::SetMode;

    #[test]
    fn bad_options_are_errors() {
        let p = Platform::standard();
        let o = VolumeOptions {
            azimuth: 7,
            ..Default::default()
        };
        assert!(matches!(
            volume(&p, &OrientationSet::identity(), &o),
            Err(WorkspaceError::InvalidOption {
                field: "azimuth",
                ..
            })
        ));
        let empty = OrientationSet {
            rotations: vec![],
            mode: SetMode::All,
        };
        assert!(matches!(
            volume(&p, &empty, &VolumeOptions::default()),
            Err(WorkspaceError::NoOrientation)
        ));
    }
}
