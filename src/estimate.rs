//! Work estimates before long runs (issue 8, class 3: "before long work,
//! estimate it"): each long computation counts its units of work from its
//! inputs alone, before starting, and turns the count into seconds with a
//! per-unit cost taken from the criterion benches (`reports/BENCHMARKS.md`,
//! 2-core machine). The command line prints [`Estimate::line`] on stderr
//! (unless `--quiet`) and puts the estimate in its `--json` object.
//!
//! Counts are exact for fixed rules (a frozen volume rule, a fixed number
//! of draws) and lower bounds for adaptive ones, whose upper bound is
//! `max_units` (the refinement budget); the tests check both
//! (`tests/progress.rs`).

use crate::workspace::sweep::{SweepKind, SweepSpec};
use crate::workspace::volume::ROWS_PER_PANEL;
use crate::workspace::{RpyBox, VolumeOptions};
use serde::Serialize;

/// Seconds per line solve (one ray through one orientation, every leg and
/// constraint in closed form): the default standard-platform volume,
/// 4.35 ms for 4,449 rays on two cores (BENCHMARKS.md, "Workspace").
pub const SECONDS_PER_LINE_SOLVE: f64 = 1.0e-6;
/// Seconds per general (accurate-model) forward kinematics solve on two
/// cores: `accuracy problems/tolerances.toml`, 637,000 solves in 4.3 s wall
/// (BENCHMARKS.md, "Accurate model").
pub const SECONDS_PER_ACCURATE_FK: f64 = 6.8e-6;
/// Seconds per candidate pose of a selection (drawn, checked, its
/// identification Jacobian, its share of the greedy start and exchange):
/// 2,000 candidates in 1.02 s (BENCHMARKS.md, "Pose selection").
pub const SECONDS_PER_CANDIDATE: f64 = 5.1e-4;
/// Seconds per identification of the calibration study (the whole
/// `problems/calibration.toml` study, 1.28 s, has 31 identifications and
/// its selections: BENCHMARKS.md, "The calibration study").
pub const SECONDS_PER_IDENTIFICATION: f64 = 0.041;
/// Seconds per SCP iteration of the design optimiser (a frozen-rule volume
/// with its gradient, 1.26 ms, and a clarabel subproblem; 4 starts of
/// `problems/max_volume.toml` in 582 ms: BENCHMARKS.md, "Design").
pub const SECONDS_PER_SCP_ITERATION: f64 = 5.0e-3;

/// How many times the work of its initial rule an adaptive volume typically
/// does (6.4× for the default rule on the standard platform, 1.8–6.1× for
/// tolerance 1e-2 with one or eight orientations: `tests/progress.rs`).
pub const TYPICAL_REFINEMENT: u64 = 8;

/// Largest number of line solves a workspace request may need under its
/// initial rule (about 1,000 s at the benchmarked cost): beyond it the
/// problem file is refused before any work.
pub const MAX_LINE_SOLVES: u64 = 1_000_000_000;

/// The estimated work of one computation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Estimate {
    /// What is estimated (the command or computation).
    pub what: String,
    /// The unit of work ("line solves", "forward kinematics solves", ...).
    pub unit: &'static str,
    /// Units of work of the initial (or fixed) rule.
    pub units: u64,
    /// Units of work typically needed: `units` for fixed rules, up to
    /// [`TYPICAL_REFINEMENT`] times it for adaptive ones.
    pub typical_units: u64,
    /// Units of work at most (the adaptive budget); `units` for fixed rules.
    pub max_units: u64,
    /// Extra detail ("over 8 orientations").
    pub detail: String,
    /// Estimated seconds for `units`.
    pub seconds: f64,
    /// Estimated seconds for `typical_units`.
    pub typical_seconds: f64,
    /// Estimated seconds for `max_units`.
    pub max_seconds: f64,
    /// Where the per-unit cost comes from.
    pub cost: &'static str,
}

impl Estimate {
    fn new(
        what: impl Into<String>,
        unit: &'static str,
        units: u64,
        max_units: u64,
        detail: String,
        per_unit: f64,
    ) -> Self {
        let max_units = max_units.max(units);
        let typical_units = if max_units > units {
            units.saturating_mul(TYPICAL_REFINEMENT).min(max_units)
        } else {
            units
        };
        Estimate {
            what: what.into(),
            unit,
            units,
            typical_units,
            max_units,
            detail,
            seconds: units as f64 * per_unit,
            typical_seconds: typical_units as f64 * per_unit,
            max_seconds: max_units as f64 * per_unit,
            cost: "per-unit cost from the criterion benches in reports/BENCHMARKS.md (2 cores)",
        }
    }

    /// The sum of several estimates of the same unit.
    pub fn sum(what: impl Into<String>, parts: &[Estimate]) -> Self {
        let unit = parts.first().map(|e| e.unit).unwrap_or("units");
        let units = parts.iter().fold(0u64, |a, e| a.saturating_add(e.units));
        let max_units = parts
            .iter()
            .fold(0u64, |a, e| a.saturating_add(e.max_units));
        let typical_units = parts
            .iter()
            .fold(0u64, |a, e| a.saturating_add(e.typical_units));
        Estimate {
            what: what.into(),
            unit,
            units,
            typical_units,
            max_units,
            detail: format!("in {} part(s)", parts.len()),
            seconds: parts.iter().map(|e| e.seconds).sum(),
            typical_seconds: parts.iter().map(|e| e.typical_seconds).sum(),
            max_seconds: parts.iter().map(|e| e.max_seconds).sum(),
            cost: parts.first().map(|e| e.cost).unwrap_or(""),
        }
    }

    /// One line for stderr, e.g. `workspace: 7,680 line solves under the
    /// initial rule over 8 orientation(s), typically up to 61,440 with
    /// refinement, at most 2,949,120 (est. 8 ms to 61 ms, at most 2.9 s)`.
    pub fn line(&self) -> String {
        let detail = if self.detail.is_empty() {
            String::new()
        } else {
            format!(" {}", self.detail)
        };
        if self.max_units > self.units {
            format!(
                "{}: {} {} under the initial rule{detail}, typically up to {} with refinement, at most {} (est. {} to {}, at most {})",
                self.what,
                thousands(self.units),
                self.unit,
                thousands(self.typical_units),
                thousands(self.max_units),
                seconds(self.seconds),
                seconds(self.typical_seconds),
                seconds(self.max_seconds)
            )
        } else {
            format!(
                "{}: {} {}{detail} (est. {})",
                self.what,
                thousands(self.units),
                self.unit,
                seconds(self.seconds)
            )
        }
    }
}

/// `1234567` as `1,234,567`.
pub fn thousands(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::with_capacity(s.len() + s.len() / 3);
    for (k, ch) in s.chars().enumerate() {
        if k > 0 && (s.len() - k).is_multiple_of(3) {
            out.push(',');
        }
        out.push(ch);
    }
    out
}

/// Seconds in a short readable form (finite by construction: counts are
/// integers and costs constants).
fn seconds(s: f64) -> String {
    if !s.is_finite() {
        return "unknown".into();
    }
    if s < 0.1 {
        format!("{:.0} ms", (s * 1e3).max(1.0))
    } else if s < 100.0 {
        format!("{s:.1} s")
    } else if s < 6000.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// Rays of the initial and of the largest adaptive rule of one volume: a
/// row is `azimuth` rays, plus at most `KINK_BISECTIONS = 4` rays a
/// signature change (at most one a ray) to locate kinks.
fn volume_rays(opts: &VolumeOptions) -> (u64, u64) {
    let az = opts.azimuth as u64;
    let rows = opts.initial_panels as u64 * ROWS_PER_PANEL;
    // every split computes two new panels: rows = 15 (2 max_panels − initial)
    let max_rows = (2 * opts.max_panels as u64)
        .saturating_sub(opts.initial_panels as u64)
        .saturating_mul(ROWS_PER_PANEL);
    // an adaptive rule may refine its rows in azimuth (issue 18): each row
    // then casts n + 2n + … ≤ 2·MAX_AZIMUTH rays, and every panel may be
    // recomputed once per doubling (at most log2(MAX_AZIMUTH/8) = 7 times)
    let max_rays_per_row = if opts.max_panels > opts.initial_panels {
        2 * crate::workspace::MAX_AZIMUTH as u64 * 8
    } else {
        az
    };
    (
        rows.saturating_mul(az),
        max_rows.saturating_mul(max_rays_per_row).saturating_mul(5),
    )
}

/// Work of one workspace volume ([`crate::workspace::volume`]) over
/// `orientations` orientations: line solves = rays × orientations (the
/// centre search and z-extent scans, a few thousand vertical lines, are
/// not counted). Exact for the rows' nodes of a frozen rule
/// (`initial_panels == max_panels`); the kink bisections add at most 4 rays
/// per ray.
pub fn volume(orientations: usize, opts: &VolumeOptions) -> Estimate {
    let (rays, max_rays) = volume_rays(opts);
    let o = orientations as u64;
    Estimate::new(
        "workspace volume",
        "line solves",
        rays.saturating_mul(o),
        max_rays.saturating_mul(o),
        format!(
            "over {} orientation(s), {} rows of {} azimuths",
            thousands(o),
            opts.initial_panels as u64 * ROWS_PER_PANEL,
            opts.azimuth
        ),
        SECONDS_PER_LINE_SOLVE,
    )
}

/// Work of an orientation-convergence study ([`crate::workspace::orientation_convergence`]):
/// one volume per sampling of `rpy`.
pub fn convergence(rpy: &RpyBox, ns: &[usize], opts: &VolumeOptions) -> Estimate {
    let parts: Vec<Estimate> = ns
        .iter()
        .map(|&n| volume(rpy.sample_count(n), opts))
        .collect();
    let mut e = Estimate::sum("convergence study", &parts);
    e.detail = format!("over {} sampling(s)", ns.len());
    e
}

/// Work of one sweep ([`crate::workspace::sweep::run_sweep`]).
pub fn sweep(spec: &SweepSpec) -> Estimate {
    let opts = VolumeOptions {
        azimuth: spec.azimuth,
        tolerance: spec.tolerance,
        boundary: false,
        ..Default::default()
    };
    let n = spec.values.len();
    let mut e = match spec.kind {
        SweepKind::RotationZ => Estimate::new(
            "",
            "line solves",
            0,
            0,
            String::new(),
            SECONDS_PER_LINE_SOLVE,
        ),
        SweepKind::OrientationBox => {
            let one = volume(RpyBox::uniform(0.0, 1.0).sample_count(spec.samples), &opts);
            Estimate::sum("", &vec![one; 2 * n])
        }
        _ => Estimate::sum("", &vec![volume(1, &opts); n * spec.orientations.len()]),
    };
    e.what = format!("sweep {}", spec.name);
    e.detail = format!(
        "over {} volume(s)",
        crate::workspace::sweep::sweep_points(spec)
    );
    if spec.kind == SweepKind::RotationZ {
        e.detail = format!("({} pose evaluations)", n);
    }
    e
}

/// Work of the accuracy Monte Carlo ([`crate::tolerance::montecarlo::monte_carlo`]):
/// draws × poses × sources general forward kinematics solves (exact).
pub fn accuracy(draws: usize, poses: usize, sources: usize) -> Estimate {
    let n = (draws as u64)
        .saturating_mul(poses as u64)
        .saturating_mul(sources as u64);
    Estimate::new(
        "accuracy",
        "forward kinematics solves",
        n,
        n,
        format!("({draws} draws × {poses} poses × {sources} error sources)"),
        SECONDS_PER_ACCURATE_FK,
    )
}

/// Work of a pose selection: `candidates` candidate poses drawn (of at most
/// `max_attempts` draws), each with its identification Jacobian.
pub fn select_poses(candidates: usize, max_attempts: usize) -> Estimate {
    Estimate::new(
        "select-poses",
        "candidates",
        candidates as u64,
        candidates as u64,
        format!("(at most {} draws)", thousands(max_attempts as u64)),
        SECONDS_PER_CANDIDATE,
    )
}

/// Work of the simulated calibration study ([`crate::calibration::study::run`]):
/// its identifications, counted from the options (exact): the main
/// campaign, random and selected sets at every count and seed of the
/// parameter-error study, and (unless the poses are listed) the gain
/// comparison, one selected and `max(seeds, 5)` random sets. The per-unit
/// cost includes the selections.
pub fn calibration_study(o: &crate::calibration::study::StudyOptions) -> Estimate {
    use crate::calibration::study::PoseSource;
    let study = 2u64
        .saturating_mul(o.counts.len() as u64)
        .saturating_mul(o.seeds_per_count as u64);
    let gain = match o.source {
        PoseSource::Listed(_) => 0,
        _ => 1 + o.seeds_per_count.max(5) as u64,
    };
    let n = 1u64.saturating_add(study).saturating_add(gain);
    Estimate::new(
        "simulate-calibration",
        "identifications",
        n,
        n,
        format!(
            "({} candidates, {} count(s) × {} seed(s))",
            thousands(o.candidates as u64),
            o.counts.len(),
            o.seeds_per_count
        ),
        SECONDS_PER_IDENTIFICATION,
    )
}

/// Work of the design optimiser: at most `starts × max_iterations` SCP
/// iterations (each start usually stops earlier).
pub fn design(starts: usize, max_iterations: usize) -> Estimate {
    let n = (starts as u64).saturating_mul(max_iterations as u64);
    Estimate::new(
        "design",
        "SCP iterations at most",
        n,
        n,
        format!("({starts} starts × {max_iterations} iterations)"),
        SECONDS_PER_SCP_ITERATION,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thousands_and_seconds_read_well() {
        assert_eq!(thousands(0), "0");
        assert_eq!(thousands(999), "999");
        assert_eq!(thousands(1000), "1,000");
        assert_eq!(thousands(38_000), "38,000");
        assert_eq!(thousands(1_234_567), "1,234,567");
        assert_eq!(seconds(0.0), "1 ms");
        assert_eq!(seconds(2.04), "2.0 s");
        assert_eq!(seconds(600.0), "10 min");
        assert_eq!(seconds(f64::INFINITY), "unknown");
    }

    #[test]
    fn volume_counts_rows_azimuths_and_orientations() {
        let o = VolumeOptions::default();
        let e = volume(8, &o);
        assert_eq!(e.units, 2 * 15 * 32 * 8);
        // the adaptive azimuth may take each row to 2·1024·8 rays (issue 18)
        assert_eq!(e.max_units, (2 * 64 - 2) * 15 * (2 * 1024 * 8) * 5 * 8);
        assert!(e.seconds.is_finite() && e.max_seconds >= e.seconds);
        let l = e.line();
        assert!(
            l.contains("7,680 line solves") && l.contains("8 orientation"),
            "{l}"
        );
    }
}
