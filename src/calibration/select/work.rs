//! A pose selection's work estimated from a pilot of the same work at
//! start-up (issue 20, class 7): a few candidates drawn on the platform, a
//! selection among them, timed now, price the run's candidate draws and its
//! candidate × selected-pose pairs (the exchange tries every candidate
//! against every selected pose; [`CandidateOptions::work_with_count`]
//! counts them, and the command line caps them).

use super::{
    exchange, k_values, sample_candidates, scaled_blocks, CandidateOptions, SelectOptions,
};
use crate::estimate::{thousands, Estimate};
use crate::estimate::{timed, Count};
use crate::model::KinematicModel;
use crate::platform::Platform;

/// Candidates of the pilot (at least: three times the pilot's count).
const PILOT_CANDIDATES: usize = 60;

/// The selections a run does from `candidates` candidates: `count`, and
/// with a report the other K of its criterion-against-K figure
/// ([`k_values`]), each trying every candidate against every pose.
pub fn selection_counts(m: usize, count: usize, candidates: usize, report: bool) -> Vec<usize> {
    let mut v = vec![count];
    if report {
        v.extend(
            k_values(m, count, candidates)
                .into_iter()
                .filter(|&k| k != count),
        );
    }
    v
}

/// The estimate of drawing `copts.count` candidates and making the
/// selections of `counts` poses ([`selection_counts`]) for the `free`
/// parameters of `model` (scaled by `scale`), from a pilot: `max(60, 3k)`
/// candidates and a selection of `k` of them, `k` the fewest poses that
/// determine the free parameters (at least 14 and at most `sopts.count`).
pub fn selection_estimate<M: KinematicModel + ?Sized>(
    platform: &Platform,
    model: &M,
    free: &[usize],
    scale: f64,
    copts: &CandidateOptions,
    sopts: &SelectOptions,
    counts: &[usize],
) -> Estimate {
    let count = sopts.count.max(1);
    let k = (free.len().div_ceil(6) + 1).max(14).min(count);
    let n = PILOT_CANDIDATES.max(3 * k).min(copts.count.max(k));
    let pilot = CandidateOptions { count: n, ..*copts };
    let draws = Count::fixed("", "candidate draws", copts.count as u64, String::new());
    let (draw_e, set) = timed(draws, n as u64, || {
        sample_candidates(platform, &pilot, &()).ok()
    });
    let poses: Vec<_> = set
        .map(|s| s.candidates.iter().map(|c| c.pose).collect())
        .unwrap_or_default();
    let selected: u64 = counts.iter().map(|&c| c as u64).sum();
    let total = (copts.count as u64).saturating_mul(selected.max(1));
    let pairs = Count::fixed("", "candidate-pose pairs", total, String::new());
    let (pair_e, _) = timed(pairs, (poses.len() * k) as u64, || {
        scaled_blocks(model, &poses, free, scale)
            .ok()
            .and_then(|b| exchange(&b, &SelectOptions { count: k, ..*sopts }).ok())
    });
    let mut e = Estimate::sum("select-poses", &[draw_e, pair_e]);
    e.unit = "candidate-pose pairs";
    e.units = total;
    e.typical_units = total;
    e.max_units = total;
    e.detail = format!(
        "({} candidates × {} poses in {} selection(s), at most {} draws)",
        thousands(copts.count as u64),
        thousands(selected),
        counts.len(),
        thousands(copts.max_attempts as u64)
    );
    e
}
