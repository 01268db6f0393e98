//! The studies a selection is judged by (issue 15: moved out of the
//! command line): the chosen set against random feasible sets of the same
//! size, and the criterion against the number of poses K.

#[allow(unused_imports)]
use super::*;

/// The chosen criterion over random K-subsets of the candidates.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RandomComparison {
    /// The random sets' values, ascending (`−∞`: rank-deficient).
    pub sorted: Vec<f64>,
    /// The median.
    pub median: f64,
    /// The best and the worst.
    pub best: f64,
    /// See `best`.
    pub worst: f64,
    /// How many random sets the compared value beats (strictly).
    pub beaten: usize,
}

/// `sets` random K-subsets (seeded, [`random_set_values`]) against `value`.
pub fn compare_with_random(
    blocks: &[DMatrix<f64>],
    count: usize,
    criterion: Criterion,
    sets: usize,
    seed: u64,
    value: f64,
) -> RandomComparison {
    let random = random_set_values(blocks, count, criterion, sets.max(1), seed);
    let beaten = random.iter().filter(|&&v| v < value).count();
    let mut sorted = random;
    sorted.sort_by(f64::total_cmp);
    RandomComparison {
        median: sorted[sorted.len() / 2],
        best: *sorted.last().unwrap_or(&f64::NAN),
        worst: sorted[0],
        beaten,
        sorted,
    }
}

/// One K of [`criterion_against_k`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KRow {
    /// Number of poses.
    pub k: usize,
    /// The exchange's criterion at K.
    pub selected: f64,
    /// The median over random K-sets.
    pub random_median: f64,
}

/// The K of [`criterion_against_k`] for `m` free parameters, the
/// selection's `count` and `candidates` (its work is counted from them
/// before any: `crate::calibration::select::selection_estimate`).
pub fn k_values(m: usize, count: usize, candidates: usize) -> Vec<usize> {
    let kmin = m.div_ceil(6).max(1);
    let kmax = (2 * count).min(candidates).max(kmin);
    let steps = 6usize;
    let mut ks: Vec<usize> = (0..steps)
        .map(|s| kmin + (kmax - kmin) * s / (steps - 1))
        .collect();
    ks.push(count);
    ks.sort_unstable();
    ks.dedup();
    ks
}

/// The criterion of the exchange and of the median of `random_sets`
/// random sets against K: six K from the smallest (6K ≥ m) to
/// `min(2·K₀, N)`, and K₀ itself (whose selection `at_count` is reused).
/// The random sets of K are drawn with seed `seed ^ K`.
pub fn criterion_against_k(
    blocks: &[DMatrix<f64>],
    at_count: &Selection,
    options: &SelectOptions,
    random_sets: usize,
    seed: u64,
    progress: &dyn Progress,
) -> Result<Vec<KRow>, SelectError> {
    let count = options.count;
    let m = blocks.first().map(|b| b.ncols()).unwrap_or(0);
    let ks = k_values(m, count, blocks.len());
    progress.set_total(ks.len() as u64);
    let mut rows = Vec::new();
    for &k in &ks {
        let so = SelectOptions {
            count: k,
            ..*options
        };
        let s = if k == count {
            at_count.clone()
        } else {
            exchange(blocks, &so)?
        };
        let mut r = random_set_values(blocks, k, options.criterion, random_sets, seed ^ k as u64);
        r.sort_by(f64::total_cmp);
        rows.push(KRow {
            k,
            selected: s.value,
            random_median: r[r.len() / 2],
        });
        progress.advance(1);
    }
    Ok(rows)
}
