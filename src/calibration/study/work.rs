//! The study's work, counted as [`run`] does it (issue 20, class 6) and
//! estimated from a pilot of the same work at start-up (class 7).
//!
//! Three stages grow with the sizes of the file, each by a product:
//!
//! - drawing the candidates and the targets (`poses.candidates` +
//!   `compensation.targets` feasible draws);
//! - the selections: an exchange over `poses.candidates` for the study's
//!   `poses.count` (twice: the measurement set and the gain's selected
//!   set) and for each of `convergence.counts`, each trying every
//!   candidate against every selected pose (candidate-pose pairs);
//! - the identifications, each a Jacobian of 6 rows a pose (42 columns)
//!   every iteration: the campaign's one, `1 + max(convergence.seeds, 5)`
//!   of the gain at `poses.count` poses, and a random and a selected set at
//!   each of `convergence.counts` for each of `convergence.seeds`.
//!
//! The selections and the identifications are capped by their sums of
//! products ([`crate::estimate::sum_within`]), with the file's field names; the
//! pilot times the same three kinds of work on a few candidates and poses.

#[allow(unused_imports)]
use super::*;
use crate::calibration::select::MAX_SELECTION_PAIRS;
use crate::estimate::{sum_within, timed, Count};
use crate::estimate::{thousands, Estimate};

/// Largest number of identification rows of a study (Σ over its
/// identifications of 6 rows a pose, each row of 42 columns evaluated
/// every iteration): about 10 minutes at the benchmarked cost
/// (BENCHMARKS.md, "The calibration study": 0.12 ms a row and
/// identification).
pub const MAX_STUDY_ROWS: u64 = 5_000_000;

/// Candidates, poses and identification poses of the pilot.
const PILOT_CANDIDATES: usize = 60;
const PILOT_POSES: usize = 14;

/// The study's work by stage, as sums of products of its sizes.
struct Terms<'a> {
    draws: u64,
    pairs: Vec<Vec<(&'a str, u64)>>,
    rows: Vec<Vec<(&'a str, u64)>>,
}

impl StudyOptions {
    fn terms(&self) -> Terms<'static> {
        let (poses_field, poses) = match &self.source {
            PoseSource::Listed(p) => ("poses.list", p.len() as u64),
            _ => ("poses.count", self.poses as u64),
        };
        let n = self.candidates as u64;
        let sum_counts: u64 = self.counts.iter().map(|&c| c as u64).sum();
        let seeds = self.seeds_per_count as u64;
        let listed = matches!(self.source, PoseSource::Listed(_));
        let mut pairs = Vec::new();
        let mut rows = vec![vec![(poses_field, poses), ("", 6)]];
        if !listed {
            // the measurement set (when selected) and the gain's selected set
            let selections = 1 + matches!(self.source, PoseSource::Selected(_)) as u64;
            pairs.push(vec![
                ("poses.candidates", n),
                ("poses.count", poses),
                ("", selections),
            ]);
            rows.push(vec![("poses.count", poses), ("", 6)]);
            let draws = if seeds >= 5 {
                ("convergence.seeds", seeds)
            } else {
                ("", 5)
            };
            rows.push(vec![("poses.count", poses), ("", 6), draws]);
        }
        if sum_counts > 0 {
            pairs.push(vec![
                ("poses.candidates", n),
                ("convergence.counts", sum_counts),
            ]);
            rows.push(vec![
                ("convergence.counts", sum_counts),
                ("", 2),
                ("convergence.seeds", seeds),
                ("", 6),
            ]);
        }
        let need_candidates = !listed || sum_counts > 0;
        Terms {
            draws: need_candidates as u64 * n + self.targets as u64,
            pairs,
            rows,
        }
    }
}

fn total(terms: &[Vec<(&str, u64)>]) -> u64 {
    terms.iter().fold(0u64, |a, t| {
        a.saturating_add(t.iter().fold(1u64, |p, (_, v)| p.saturating_mul(*v)))
    })
}

impl StudyProblem {
    /// Refuse a study whose selections or identifications are over their
    /// caps (the sum of the products of the sizes that multiply), before
    /// any work: the error names the file, the fields as spelt in it and
    /// the line of the largest term's first field.
    pub fn check_work(&self) -> Result<(), FileError> {
        let t = self.options.terms();
        let check = |what: &str, terms: &[Vec<(&'static str, u64)>], cap: u64| {
            let slices: Vec<&[(&str, u64)]> = terms.iter().map(Vec::as_slice).collect();
            sum_within(what, &slices, cap)
                .map(|_| ())
                .map_err(|c| self.file_error(format!("{}: {}", c.field, c.message)))
        };
        check("candidate-pose pairs", &t.pairs, MAX_SELECTION_PAIRS)?;
        check("identification rows", &t.rows, MAX_STUDY_ROWS)
    }

    /// The study's work, estimated from a pilot of the same work timed
    /// now: [`PILOT_CANDIDATES`] candidate draws, a selection of
    /// [`PILOT_POSES`] of them and an identification from those poses
    /// (of the problem's platform, noise and options). Each stage's count
    /// ([`StudyProblem::check_work`]'s terms) is priced at its pilot cost.
    pub fn estimate(&self) -> Estimate {
        let o = &self.options;
        let t = o.terms();
        let (pairs, rows) = (total(&t.pairs), total(&t.rows));
        let nominal = ConventionalModel::new(&self.platform);
        let sampling = self
            .sampling_platform()
            .unwrap_or_else(|_| self.platform.clone());
        let copts = CandidateOptions {
            count: PILOT_CANDIDATES,
            margin: o.margin,
            max_angle: o.max_angle,
            seed: o.seed,
            ..Default::default()
        };
        let draw = Count::fixed("", "candidate draws", t.draws, String::new());
        let (draw_e, cands) = timed(draw, PILOT_CANDIDATES as u64, || {
            sample_candidates(&sampling, &copts, &()).ok()
        });
        let poses: Vec<Pose> = cands
            .map(|c| {
                c.candidates
                    .iter()
                    .map(|c| self.to_file_frame(&c.pose))
                    .collect()
            })
            .unwrap_or_default();
        let k = PILOT_POSES.min(poses.len());
        let free: Vec<usize> = (0..nominal.parameter_count()).collect();
        let pair = Count::fixed("", "candidate-pose pairs", pairs, String::new());
        let (pair_e, _) = timed(pair, (poses.len() * k) as u64, || {
            scaled_blocks(&nominal, &poses, &free, nominal.characteristic_length())
                .ok()
                .and_then(|b| {
                    exchange(
                        &b,
                        &SelectOptions {
                            count: k,
                            ..Default::default()
                        },
                    )
                    .ok()
                })
        });
        // the actual platform as the run draws it (or takes it)
        let u0 = nominal.parameters();
        let h = self.actual_half_width;
        let mut r = crate::sampling::draw_rng(o.seed, 0xac7a);
        let ua = match &self.actual {
            Some(u) if u.len() == u0.len() => u.clone(),
            _ => DVector::from_fn(u0.len(), |k, _| {
                u0[k] + if h > 0.0 { r.random_range(-h..=h) } else { 0.0 }
            }),
        };
        let actual = nominal
            .with_parameters(&ua)
            .unwrap_or_else(|_| nominal.clone());
        let row = Count::fixed("", "identification rows", rows, String::new());
        let (row_e, _) = timed(row, (6 * k) as u64, || {
            identify_at(
                &nominal,
                &actual,
                &poses[..k],
                &o.noise,
                o.seed,
                &o.identify,
            )
            .ok()
        });
        let mut e = Estimate::sum("simulate-calibration", &[draw_e, pair_e, row_e]);
        e.unit = "identification rows";
        e.units = rows;
        e.typical_units = rows;
        e.max_units = rows;
        e.detail = format!(
            "({} candidate draws, {} candidate-pose pairs, {} count(s) × {} seed(s))",
            thousands(t.draws),
            thousands(pairs),
            o.counts.len(),
            o.seeds_per_count
        );
        e
    }
}
