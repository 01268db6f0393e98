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
//!
//! This module holds the type, its formatting, the pilot-timed [`Count`]
//! and [`timed`] and the cap arithmetic [`sum_within`] (layer 0, so that
//! every module prices and caps its own work; `crate::work` makes a cap's
//! refusal the library's error): each
//! module counts its own work and returns it as an `Estimate`
//! (`VolumeOptions::line_solves`, `StudyOptions::identifications`,
//! `CandidateOptions::work`, `tolerance::accuracy_work`,
//! `design::scp_work`), with its own per-unit cost; callers add them up
//! ([`Estimate::sum`]).

use serde::Serialize;

/// How many times the work of its initial rule an adaptive volume typically
/// does (6.4× for the default rule on the standard platform, 1.8–6.1× for
/// tolerance 1e-2 with one or eight orientations: `tests/progress.rs`).
pub const TYPICAL_REFINEMENT: u64 = 8;

/// What the counts between an estimate's fewest and most units stand for,
/// which decides the words of [`Estimate::line`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Growth {
    /// An adaptive rule refined from its initial rule (the volume):
    /// "… under the initial rule, typically up to … with refinement".
    #[default]
    Refinement,
    /// Iterations whose number is known only at the end (an
    /// identification's passes, a synthesis's convex–concave iterations):
    /// "… at the fewest, typically up to …".
    Iterations,
}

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
    /// The bracket of the command's wall time, low end (seconds): the
    /// fewest units at the lowest per-unit cost the bracket allows (see
    /// [`Estimate::high_seconds`]).
    pub low_seconds: f64,
    /// The bracket of the command's wall time, high end (seconds): the
    /// typical units at the highest per-unit cost the bracket allows, plus
    /// [`OVERHEAD_SECONDS`] for start-up, reading and writing. A
    /// pilot-timed estimate's bracket is `[units·c/3, 3·typical·c + 1 s]`
    /// (`crate::work::PILOT_SPREAD`): a factor of 3 either way around the
    /// cost `c` timed now; one from the benches' costs is
    /// `[units·c/4, 16·typical·c + 1 s]` (a loaded machine is up to 15×
    /// slower than the quiet one the benches ran on).
    pub high_seconds: f64,
    /// What the units between the fewest and the most are (the words of
    /// [`Estimate::line`]); not part of the JSON.
    #[serde(skip)]
    pub growth: Growth,
}

/// Seconds a command may spend besides its counted work (process start-up,
/// reading its files, writing its report): the constant term of every
/// bracket's high end.
pub const OVERHEAD_SECONDS: f64 = 1.0;

/// The bracket of an estimate from the benches' per-unit costs:
/// `[units·c/4, 16·typical·c + OVERHEAD_SECONDS]`.
pub const BENCH_SPREAD: (f64, f64) = (0.25, 16.0);

impl Estimate {
    /// The estimate of `units` units of work (`max_units` at most, for an
    /// adaptive rule), at `per_unit` seconds each.
    pub fn new(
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
            low_seconds: BENCH_SPREAD.0 * units as f64 * per_unit,
            high_seconds: BENCH_SPREAD.1 * typical_units as f64 * per_unit + OVERHEAD_SECONDS,
            growth: Growth::Refinement,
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
            low_seconds: parts.iter().map(|e| e.low_seconds).sum(),
            // one overhead for the whole command, not one a part
            high_seconds: parts
                .iter()
                .map(|e| (e.high_seconds - OVERHEAD_SECONDS).max(0.0))
                .sum::<f64>()
                + OVERHEAD_SECONDS,
            growth: parts.first().map(|e| e.growth).unwrap_or_default(),
        }
    }

    /// This estimate and `other`, work of another unit done once besides
    /// it (a final dense check after an iteration): `other`'s seconds are
    /// added to every time and to both ends of the bracket (one overhead
    /// for the whole command), and its count is named in the detail; the
    /// units stay this estimate's.
    pub fn and(mut self, other: &Estimate) -> Estimate {
        let part = format!(
            "then {} {} (est. {})",
            thousands(other.units),
            other.unit,
            seconds(other.seconds)
        );
        self.detail = if self.detail.is_empty() {
            part
        } else {
            format!("{}, {part}", self.detail)
        };
        self.seconds += other.seconds;
        self.typical_seconds += other.typical_seconds;
        self.max_seconds += other.max_seconds;
        self.low_seconds += other.low_seconds;
        self.high_seconds += (other.high_seconds - OVERHEAD_SECONDS).max(0.0);
        self
    }

    /// One line for stderr, e.g. `workspace: 7,680 line solves under the
    /// initial rule over 8 orientation(s), typically up to 61,440 with
    /// refinement, at most 2,949,120 (est. 8 ms to 61 ms, at most 2.9 s;
    /// wall time in [2 ms, 1.9 s])`.
    pub fn line(&self) -> String {
        let line = self.work_line();
        format!(
            "{}; wall time in [{}, {}])",
            line.strip_suffix(')').unwrap_or(&line),
            seconds(self.low_seconds),
            seconds(self.high_seconds)
        )
    }

    fn work_line(&self) -> String {
        let detail = if self.detail.is_empty() {
            String::new()
        } else {
            format!(" {}", self.detail)
        };
        if self.max_units > self.units && self.typical_units == self.max_units {
            // a bounded iteration: from its fewest units to its limit
            format!(
                "{}: {} to {} {}{detail} (est. {} to {})",
                self.what,
                thousands(self.units),
                thousands(self.max_units),
                self.unit,
                seconds(self.seconds),
                seconds(self.max_seconds)
            )
        } else if self.max_units > self.units {
            // the fewest units and the typical ones, named for what grows
            let (fewest, grown) = match self.growth {
                Growth::Refinement => (" under the initial rule", " with refinement"),
                Growth::Iterations => (" at the fewest", ""),
            };
            format!(
                "{}: {} {}{fewest}{detail}, typically up to {}{grown}, at most {} (est. {} to {}, at most {})",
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

/// The spread of a pilot-timed estimate's bracket: the wall time is
/// expected in `[units·c/(3·T), 3·typical·c + OVERHEAD_SECONDS]` for the
/// cost `c` a unit timed on the pilot and `T` the threads the work may run
/// on ([`parallelism`]): the pilot runs on one thread, the work in parallel,
/// so it can go up to `T` times faster than the pilot's rate (a width of
/// 9·T× plus the overhead; the bracket test, `tests/estimates.rs`, checks it
/// on the shipped problems).
pub const PILOT_SPREAD: (f64, f64) = (1.0 / 3.0, 3.0);

/// Threads the work of an estimate may run on: the machine's available
/// parallelism (rayon's default pool is that size), at least 1.
pub fn parallelism() -> f64 {
    std::thread::available_parallelism().map_or(1, |n| n.get()) as f64
}

/// Work counted before it is done: the units of the initial (or fixed)
/// rule, the units typically done and the most the run may do.
#[derive(Debug, Clone, PartialEq)]
pub struct Count {
    /// What is estimated (the command).
    pub what: String,
    /// The unit of work.
    pub unit: &'static str,
    /// Units at least (a fixed rule: exactly).
    pub units: u64,
    /// Units typically done (the bracket's high end).
    pub typical_units: u64,
    /// Units at most.
    pub max_units: u64,
    /// Extra detail ("(24 starts × 40 iterations)").
    pub detail: String,
    /// What the units between the fewest and the most are.
    pub growth: Growth,
}

impl Count {
    /// The work counted by `estimate` (its units, typical and most, and
    /// detail), to be priced again by a pilot ([`timed`]).
    pub fn of(estimate: &Estimate) -> Self {
        Count {
            what: estimate.what.clone(),
            unit: estimate.unit,
            units: estimate.units,
            typical_units: estimate.typical_units,
            max_units: estimate.max_units,
            detail: estimate.detail.clone(),
            growth: estimate.growth,
        }
    }

    /// A fixed amount of work (`units` = typical = max).
    pub fn fixed(what: impl Into<String>, unit: &'static str, units: u64, detail: String) -> Self {
        Count {
            what: what.into(),
            unit,
            units,
            typical_units: units,
            max_units: units,
            detail,
            growth: Growth::Iterations,
        }
    }

    /// The estimate of this work at `per_unit` seconds a unit, timed now
    /// (the bracket of [`PILOT_SPREAD`]), for work that may run on every
    /// thread of the machine ([`parallelism`]).
    pub fn at(self, per_unit: f64) -> Estimate {
        self.at_on(per_unit, parallelism())
    }

    /// [`Count::at`] for work that runs on `threads` threads at most (1 for
    /// work that is never split: its bracket's low end is not divided by
    /// the machine's threads, and the machine's thread count, a handful of
    /// cgroup file reads, is not looked up).
    pub fn at_on(self, per_unit: f64, threads: f64) -> Estimate {
        let max_units = self.max_units.max(self.units);
        let typical_units = self.typical_units.clamp(self.units, max_units);
        let per_unit = if per_unit.is_finite() { per_unit } else { 0.0 };
        Estimate {
            what: self.what,
            unit: self.unit,
            units: self.units,
            typical_units,
            max_units,
            detail: self.detail,
            seconds: self.units as f64 * per_unit,
            typical_seconds: typical_units as f64 * per_unit,
            max_seconds: max_units as f64 * per_unit,
            cost: "per-unit cost timed on a pilot of the same work at start-up",
            low_seconds: PILOT_SPREAD.0 * self.units as f64 * per_unit / threads.max(1.0),
            high_seconds: PILOT_SPREAD.1 * typical_units as f64 * per_unit + OVERHEAD_SECONDS,
            growth: self.growth,
        }
    }
}

/// Time `run`, which does `pilot_units` units of the same work as the job
/// `count`, and make the estimate of the whole from it: the seconds per
/// unit of this machine now, loaded or not.
pub fn timed<T>(count: Count, pilot_units: u64, run: impl FnOnce() -> T) -> (Estimate, T) {
    let t = std::time::Instant::now();
    let out = run();
    let per_unit = t.elapsed().as_secs_f64() / pilot_units.max(1) as f64;
    (count.at(per_unit), out)
}

/// Time two pilots of the same work, `small` of `small_units` units and
/// `large` of `large_units` (more) units, and make the estimate of the
/// whole from the difference: work with a fixed part (a factorisation of
/// the columns, whatever the rows) and a part per unit (each row), where
/// one pilot's time divided by its units would price the fixed part once a
/// unit. The per-unit cost is `(t_large − t_small)/(large − small units)`
/// (at least a tenth of the large pilot's average, so a noisy difference
/// cannot make the work free), the fixed part what is left of the large
/// pilot, added to every time of the estimate `fixed_times` times (once a
/// set of the work: several pose sets are factorised one by one).
pub fn timed_affine<T>(
    count: Count,
    fixed_times: u64,
    (small_units, small): (u64, impl FnOnce() -> T),
    (large_units, large): (u64, impl FnOnce() -> T),
) -> (Estimate, T) {
    let t = std::time::Instant::now();
    let _ = small();
    let t_small = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let out = large();
    let t_large = t.elapsed().as_secs_f64();
    let large_units = large_units.max(1);
    let average = t_large / large_units as f64;
    let per_unit = if large_units > small_units {
        ((t_large - t_small) / (large_units - small_units) as f64).max(0.1 * average)
    } else {
        average
    };
    let fixed = (t_large - per_unit * large_units as f64).max(0.0) * fixed_times.max(1) as f64;
    let mut e = count.at(per_unit);
    e.seconds += fixed;
    e.typical_seconds += fixed;
    e.max_seconds += fixed;
    e.low_seconds += PILOT_SPREAD.0 * fixed;
    e.high_seconds += PILOT_SPREAD.1 * fixed;
    (e, out)
}

/// Largest peak memory of a command's linear algebra (bytes): the
/// identification and observability Jacobians and the copies their
/// solvers and SVDs hold, counted as rows × columns × 8 bytes × copies.
/// 768 MiB, a tenth of what a small machine has free.
pub const MAX_MEMORY_BYTES: u64 = 768 << 20;

/// A sum of products of sizes over its cap (see `crate::work::check_sum`):
/// the field to name (the largest term's first named field) and the
/// message naming every term and every field that multiplies.
#[derive(Debug, Clone, PartialEq)]
pub struct OverCap {
    /// The field (as the caller names it: a flag's field, a file's key path).
    pub field: String,
    /// `` `a` 10 × 7 + `b` 50 × 2 = 1,070 rows, more than the cap of 1,000; … ``
    pub message: String,
}

/// The sum of the products `terms` (each a list of `(field, value)`
/// factors, a field `""` a constant), or the refusal when it is above
/// `cap` (saturating: no overflow). Layer 0, so that each module checks its
/// own work by it; `crate::work::check_sum` makes it the library's error.
pub fn sum_within(what: &str, terms: &[&[(&str, u64)]], cap: u64) -> Result<u64, OverCap> {
    let product = |t: &[(&str, u64)]| t.iter().fold(1u64, |a, (_, v)| a.saturating_mul(*v));
    let total = terms.iter().fold(0u64, |a, t| a.saturating_add(product(t)));
    if total <= cap {
        return Ok(total);
    }
    let show = |t: &[(&str, u64)]| -> String {
        t.iter()
            .map(|(f, v)| {
                if f.is_empty() {
                    thousands(*v)
                } else {
                    format!("`{f}` {}", thousands(*v))
                }
            })
            .collect::<Vec<_>>()
            .join(" × ")
    };
    let text: Vec<String> = terms
        .iter()
        .filter(|t| product(t) > 0)
        .map(|t| show(t))
        .collect();
    let largest = terms
        .iter()
        .max_by_key(|t| product(t))
        .copied()
        .unwrap_or(&[]);
    let field = largest
        .iter()
        .chain(terms.iter().flat_map(|t| t.iter()))
        .find(|(f, _)| !f.is_empty())
        .map_or("", |(f, _)| *f);
    Err(OverCap {
        field: field.to_string(),
        message: format!(
            "{} = {} {what}, more than the cap of {}; lower one of the factors",
            text.join(" + "),
            thousands(total),
            thousands(cap)
        ),
    })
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_names_a_rule_only_for_a_rule() {
        // the volume: an initial rule refined
        let rule = Estimate::new("workspace", "line solves", 100, 10_000, String::new(), 1e-6);
        let l = rule.line();
        assert!(
            l.contains("100 line solves under the initial rule, typically up to 800 with refinement, at most 10,000"),
            "{l}"
        );
        // an identification: iterations, no rule; re-priced by a pilot it
        // keeps its words
        let count = Count {
            what: "identify".into(),
            unit: "row-iterations",
            units: 100,
            typical_units: 900,
            max_units: 10_000,
            detail: "(28 rows)".into(),
            growth: Growth::Iterations,
        };
        let l = count.at(1e-6).line();
        assert!(
            l.starts_with("identify: 100 row-iterations at the fewest (28 rows), typically up to 900, at most 10,000 (est."),
            "{l}"
        );
        assert!(!l.contains("rule") && !l.contains("refinement"), "{l}");
        let again = Count::of(&rule).at(1e-6).line();
        assert!(again.contains("under the initial rule"), "{again}");
    }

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
    fn a_two_point_pilot_separates_the_fixed_part_and_another_unit_adds_on() {
        let sleep = |ms: u64| std::thread::sleep(std::time::Duration::from_millis(ms));
        // 30 ms fixed + 1 ms a unit: pilots of 10 and 20 units.
        let count = Count::fixed("job", "rows", 1000, String::new());
        let (e, v) = timed_affine(
            count,
            1,
            (10, || {
                sleep(40);
                0
            }),
            (20, || {
                sleep(50);
                7
            }),
        );
        assert_eq!(v, 7);
        // one pilot's average (2.5 ms a unit) would say 2.5 s; the fixed
        // part priced once: about 1 s + 30 ms
        assert!(e.seconds > 0.5 && e.seconds < 2.0, "{e:?}");
        assert!(e.low_seconds <= e.seconds && e.seconds <= e.high_seconds);
        // The fixed part counted once a set.
        let count = Count::fixed("job", "rows", 0, String::new());
        let (twice, _) = timed_affine(count, 2, (10, || sleep(30)), (20, || sleep(30)));
        assert!(twice.seconds >= 2.0 * 0.9 * 0.027, "{twice:?}");
        // Work of another unit done once besides.
        let a = Count::fixed("a", "solves", 10, "(x)".into()).at(0.1);
        let b = Count::fixed("b", "checks", 100, String::new()).at(0.01);
        let ab = a.clone().and(&b);
        assert_eq!((ab.unit, ab.units), ("solves", 10));
        assert!((ab.seconds - 2.0).abs() < 1e-12);
        assert!((ab.low_seconds - a.low_seconds - b.low_seconds).abs() < 1e-12);
        assert!(
            (ab.high_seconds - (a.high_seconds + b.high_seconds - OVERHEAD_SECONDS)).abs() < 1e-12
        );
        assert_eq!(ab.detail, "(x), then 100 checks (est. 1.0 s)");
    }

    #[test]
    fn fixed_and_adaptive_estimates_and_their_sum() {
        let fixed = Estimate::new("a", "solves", 10, 0, String::new(), 0.5);
        assert_eq!(
            (fixed.units, fixed.typical_units, fixed.max_units),
            (10, 10, 10)
        );
        assert_eq!(fixed.seconds, 5.0);
        assert_eq!(
            fixed.line(),
            "a: 10 solves (est. 5.0 s; wall time in [1.2 s, 81.0 s])"
        );
        assert_eq!((fixed.low_seconds, fixed.high_seconds), (1.25, 81.0));
        let adaptive = Estimate::new("b", "solves", 10, 1000, "x".into(), 1e-3);
        assert_eq!(adaptive.typical_units, 10 * TYPICAL_REFINEMENT);
        let capped = Estimate::new("c", "solves", 10, 20, String::new(), 1e-3);
        assert_eq!(capped.typical_units, 20);
        let s = Estimate::sum("all", &[fixed.clone(), adaptive.clone()]);
        assert_eq!(s.units, 20);
        assert_eq!(s.max_units, 1010);
        assert_eq!(s.typical_units, 10 + 10 * TYPICAL_REFINEMENT);
        assert!((s.seconds - (fixed.seconds + adaptive.seconds)).abs() < 1e-12);
        // The bracket of a sum: the parts' ends added, one overhead.
        assert!((s.low_seconds - (fixed.low_seconds + adaptive.low_seconds)).abs() < 1e-12);
        assert!(
            (s.high_seconds - (fixed.high_seconds + adaptive.high_seconds - OVERHEAD_SECONDS))
                .abs()
                < 1e-12
        );
        let huge = Estimate::new("d", "solves", u64::MAX, 0, String::new(), 1.0);
        assert_eq!(Estimate::sum("", &[huge.clone(), huge]).units, u64::MAX);
    }
}
