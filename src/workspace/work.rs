//! The workspace's own count of its work, in line solves (one ray through
//! one orientation, every leg and constraint in closed form), as an
//! [`Estimate`]: one volume, an orientation-convergence study, a sweep.

use super::orientation::RpyBox;
use super::sweep::{sweep_points, SweepKind, SweepSpec};
use super::volume::{VolumeOptions, ROWS_PER_PANEL};
use crate::estimate::{thousands, Estimate};

/// Seconds per line solve: the default standard-platform volume,
/// 4.35 ms for 4,449 rays on two cores (BENCHMARKS.md, "Workspace").
pub const SECONDS_PER_LINE_SOLVE: f64 = 1.0e-6;

/// Largest number of line solves a workspace request may need under its
/// initial rule (about 1,000 s at the benchmarked cost): beyond it the
/// problem file is refused before any work.
pub const MAX_LINE_SOLVES: u64 = 1_000_000_000;

impl VolumeOptions {
    /// Rays of the initial and of the largest adaptive rule of one volume: a
    /// row is `azimuth` rays, plus at most `KINK_BISECTIONS = 4` rays a
    /// signature change (at most one a ray) to locate kinks.
    fn rays(&self) -> (u64, u64) {
        let az = self.azimuth as u64;
        let rows = self.initial_panels as u64 * ROWS_PER_PANEL;
        // every split computes two new panels: rows = 15 (2 max_panels − initial)
        let max_rows = (2 * self.max_panels as u64)
            .saturating_sub(self.initial_panels as u64)
            .saturating_mul(ROWS_PER_PANEL);
        // an adaptive rule may refine its rows in azimuth: each row then
        // casts n + 2n + … ≤ 2·MAX_AZIMUTH rays, and every panel may be
        // recomputed once per doubling (at most log2(MAX_AZIMUTH/8) = 7 times)
        let max_rays_per_row = if self.max_panels > self.initial_panels {
            2 * super::MAX_AZIMUTH as u64 * 8
        } else {
            az
        };
        (
            rows.saturating_mul(az),
            max_rows.saturating_mul(max_rays_per_row).saturating_mul(5),
        )
    }

    /// Work of one workspace volume ([`super::volume()`]) over
    /// `orientations` orientations: line solves = rays × orientations (the
    /// centre search and z-extent scans, a few thousand vertical lines, are
    /// not counted). Exact for the rows' nodes of a frozen rule
    /// (`initial_panels == max_panels`); the kink bisections add at most 4
    /// rays per ray.
    pub fn line_solves(&self, orientations: usize) -> Estimate {
        let (rays, max_rays) = self.rays();
        let o = orientations as u64;
        Estimate::new(
            "workspace volume",
            "line solves",
            rays.saturating_mul(o),
            max_rays.saturating_mul(o),
            format!(
                "over {} orientation(s), {} rows of {} azimuths",
                thousands(o),
                self.initial_panels as u64 * ROWS_PER_PANEL,
                self.azimuth
            ),
            SECONDS_PER_LINE_SOLVE,
        )
    }
}

/// Work of an orientation-convergence study
/// ([`super::orientation_convergence`]): one volume per sampling of `rpy`.
pub fn convergence_line_solves(rpy: &RpyBox, ns: &[usize], opts: &VolumeOptions) -> Estimate {
    let parts: Vec<Estimate> = ns
        .iter()
        .map(|&n| opts.line_solves(rpy.sample_count(n)))
        .collect();
    let mut e = Estimate::sum("convergence study", &parts);
    e.detail = format!("over {} sampling(s)", ns.len());
    e
}

impl SweepSpec {
    /// Work of this sweep ([`super::sweep::run_sweep`]).
    pub fn line_solves(&self) -> Estimate {
        let opts = VolumeOptions {
            azimuth: self.azimuth,
            tolerance: self.tolerance,
            boundary: false,
            ..Default::default()
        };
        let n = self.values.len();
        let mut e = match self.kind {
            SweepKind::RotationZ => Estimate::new(
                "",
                "line solves",
                0,
                0,
                String::new(),
                SECONDS_PER_LINE_SOLVE,
            ),
            SweepKind::OrientationBox => {
                let one = opts.line_solves(RpyBox::uniform(0.0, 1.0).sample_count(self.samples));
                Estimate::sum("", &vec![one; 2 * n])
            }
            _ => Estimate::sum("", &vec![opts.line_solves(1); n * self.orientations.len()]),
        };
        e.what = format!("sweep {}", self.name);
        e.detail = format!("over {} volume(s)", sweep_points(self));
        if self.kind == SweepKind::RotationZ {
            e.detail = format!("({} pose evaluations)", n);
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn volume_counts_rows_azimuths_and_orientations() {
        let o = VolumeOptions::default();
        let e = o.line_solves(8);
        assert_eq!(e.units, 2 * 15 * 32 * 8);
        // the adaptive azimuth may take each row to 2·1024·8 rays
        assert_eq!(e.max_units, (2 * 64 - 2) * 15 * (2 * 1024 * 8) * 5 * 8);
        assert!(e.seconds.is_finite() && e.max_seconds >= e.seconds);
        let l = e.line();
        assert!(
            l.contains("7,680 line solves") && l.contains("8 orientation"),
            "{l}"
        );
    }
}
