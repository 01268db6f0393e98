//! Sorted unions of disjoint closed intervals along a line, each end tagged
//! with the constraint that defines it ([`IntervalSet`]), the at most two
//! pieces of one quadratic condition ([`Pieces`]) and the quadratic
//! condition's set itself: the exact set algebra of [`super::line`].
//! Nothing here allocates.

use crate::constraints::ConstraintKind;

/// Capacity of an [`IntervalSet`]. Intersecting the 30 quadratic conditions
/// one at a time adds at most one interval per condition, so one orientation
/// needs at most 31; intersections over orientation sets and interference
/// cuts can in principle need more, in which case the set is marked
/// [`IntervalSet::overflowed`] and the smallest gap is closed.
pub const INTERVAL_CAPACITY: usize = 32;

/// What bounds an interval end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    /// The start `t = 0` or the end `t = t_max` of the line's domain.
    Domain,
    /// A constraint of leg (or, for interference, leg pair `index`, `index+1`)
    /// `index` (0-based), at orientation number `orientation` of the set.
    Constraint {
        kind: ConstraintKind,
        index: u8,
        orientation: u16,
    },
    /// The conditioning bound `κ⁻¹ ≥ c` ([`LineOptions::min_inverse_condition`],
    /// [`conditioning`](super::conditioning)) at orientation number
    /// `orientation` of the set.
    Conditioning { orientation: u16 },
}

/// An interval end: line parameter and what bounds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct End {
    /// Line parameter.
    pub t: f64,
    /// The constraint (or the domain) that ends the interval here.
    pub bound: Bound,
}

impl End {
    const fn domain(t: f64) -> Self {
        End {
            t,
            bound: Bound::Domain,
        }
    }
}

const ZERO_END: End = End::domain(0.0);

/// A sorted union of disjoint closed intervals `[lo_k, hi_k]`.
#[derive(Debug, Clone, Copy)]
pub struct IntervalSet {
    pub(super) len: usize,
    lo: [End; INTERVAL_CAPACITY],
    hi: [End; INTERVAL_CAPACITY],
    pub(super) overflowed: bool,
}

impl Default for IntervalSet {
    fn default() -> Self {
        Self::empty()
    }
}

impl IntervalSet {
    /// The empty set.
    pub const fn empty() -> Self {
        IntervalSet {
            len: 0,
            lo: [ZERO_END; INTERVAL_CAPACITY],
            hi: [ZERO_END; INTERVAL_CAPACITY],
            overflowed: false,
        }
    }

    /// The single interval `[a, b]` bounded by the domain.
    pub fn domain(a: f64, b: f64) -> Self {
        let mut s = Self::empty();
        s.push(End::domain(a), End::domain(b));
        s
    }

    /// Number of intervals.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Whether a cut ever exceeded [`INTERVAL_CAPACITY`] (then the smallest
    /// gap was closed, over-estimating the set by that gap), or the
    /// interference search of a degenerate line ran out of its budget.
    pub fn overflowed(&self) -> bool {
        self.overflowed
    }

    /// Interval `k` as its two ends.
    pub fn get(&self, k: usize) -> (End, End) {
        (self.lo[k], self.hi[k])
    }

    /// Iterator over the intervals.
    pub fn iter(&self) -> impl Iterator<Item = (End, End)> + '_ {
        (0..self.len).map(move |k| (self.lo[k], self.hi[k]))
    }

    /// Whether `t` lies in the set.
    pub fn contains(&self, t: f64) -> bool {
        self.iter().any(|(a, b)| a.t <= t && t <= b.t)
    }

    /// Total length `Σ (hi − lo)`.
    pub fn measure(&self) -> f64 {
        self.iter().map(|(a, b)| b.t - a.t).sum()
    }

    /// `Σ (hi^{k+1} − lo^{k+1})/(k+1)`: `∫ t^k dt` over the set.
    pub fn moment(&self, k: i32) -> f64 {
        let kp = (k + 1) as f64;
        self.iter()
            .map(|(a, b)| (b.t.powi(k + 1) - a.t.powi(k + 1)) / kp)
            .sum()
    }

    /// Empty `self`, keeping the overflow flag of `from` (the start of a
    /// cut of `from` written to `self`).
    pub(super) fn clear_from(&mut self, from: &IntervalSet) {
        self.len = 0;
        self.overflowed = from.overflowed;
    }

    /// Mark the set as over-estimated (a search ran out of its budget).
    pub(super) fn mark_overflowed(&mut self) {
        self.overflowed = true;
    }

    /// [`IntervalSet::push`] for the cuts of sibling modules.
    pub(super) fn push_end(&mut self, lo: End, hi: End) {
        self.push(lo, hi);
    }

    /// Append an interval after the last one (ignored when empty or reversed).
    pub(super) fn push(&mut self, lo: End, hi: End) {
        if hi.t < lo.t || hi.t.is_nan() || lo.t.is_nan() {
            return;
        }
        if self.len > 0 && lo.t <= self.hi[self.len - 1].t {
            // touching or overlapping the previous interval: merge
            if hi.t > self.hi[self.len - 1].t {
                self.hi[self.len - 1] = hi;
            }
            return;
        }
        if self.len == INTERVAL_CAPACITY {
            self.overflowed = true;
            // close the smallest gap to make room
            let mut best = 1;
            for k in 2..self.len {
                if self.lo[k].t - self.hi[k - 1].t < self.lo[best].t - self.hi[best - 1].t {
                    best = k;
                }
            }
            self.hi[best - 1] = self.hi[best];
            for k in best..self.len - 1 {
                self.lo[k] = self.lo[k + 1];
                self.hi[k] = self.hi[k + 1];
            }
            self.len -= 1;
        }
        self.lo[self.len] = lo;
        self.hi[self.len] = hi;
        self.len += 1;
    }

    /// `self ∩ other`, written to `out` (two-pointer merge).
    pub fn intersect_into(&self, other: &Pieces, out: &mut IntervalSet) {
        out.len = 0;
        out.overflowed = self.overflowed;
        let (mut i, mut j) = (0, 0);
        while i < self.len && j < other.n {
            let (a0, a1) = (self.lo[i], self.hi[i]);
            let (b0, b1) = other.iv[j];
            let lo = if a0.t >= b0.t { a0 } else { b0 };
            let hi = if a1.t <= b1.t { a1 } else { b1 };
            if lo.t <= hi.t {
                out.push(lo, hi);
            }
            if a1.t <= b1.t {
                i += 1;
            } else {
                j += 1;
            }
        }
    }

    /// `self ∩ other` for two general sets, written to `out`.
    pub fn intersect_set_into(&self, other: &IntervalSet, out: &mut IntervalSet) {
        out.len = 0;
        out.overflowed = self.overflowed || other.overflowed;
        let (mut i, mut j) = (0, 0);
        while i < self.len && j < other.len {
            let lo = if self.lo[i].t >= other.lo[j].t {
                self.lo[i]
            } else {
                other.lo[j]
            };
            let hi = if self.hi[i].t <= other.hi[j].t {
                self.hi[i]
            } else {
                other.hi[j]
            };
            if lo.t <= hi.t {
                out.push(lo, hi);
            }
            if self.hi[i].t <= other.hi[j].t {
                i += 1;
            } else {
                j += 1;
            }
        }
    }

    /// `self ∪ other`, written to `out`.
    pub fn union_set_into(&self, other: &IntervalSet, out: &mut IntervalSet) {
        out.len = 0;
        out.overflowed = self.overflowed || other.overflowed;
        let (mut i, mut j) = (0, 0);
        while i < self.len || j < other.len {
            let take_self = j >= other.len || (i < self.len && self.lo[i].t <= other.lo[j].t);
            let (lo, hi) = if take_self {
                i += 1;
                (self.lo[i - 1], self.hi[i - 1])
            } else {
                j += 1;
                (other.lo[j - 1], other.hi[j - 1])
            };
            out.push(lo, hi);
        }
    }
}

/// At most two intervals: the feasible set of one quadratic condition.
#[derive(Debug, Clone, Copy)]
pub struct Pieces {
    n: usize,
    iv: [(End, End); 2],
}

impl Pieces {
    const NONE: Pieces = Pieces {
        n: 0,
        iv: [(ZERO_END, ZERO_END); 2],
    };

    fn one(a: End, b: End) -> Pieces {
        let mut p = Pieces::NONE;
        p.add(a, b);
        p
    }

    fn add(&mut self, a: End, b: End) {
        if b.t >= a.t && self.n < 2 {
            self.iv[self.n] = (a, b);
            self.n += 1;
        }
    }

    /// Union of two ordered-or-not piece sets of total size ≤ 2 after merging.
    pub(super) fn union(x: Pieces, y: Pieces) -> Pieces {
        let mut all = [(ZERO_END, ZERO_END); 4];
        let mut n = 0;
        for p in x.iv[..x.n].iter().chain(y.iv[..y.n].iter()) {
            all[n] = *p;
            n += 1;
        }
        all[..n].sort_unstable_by(|a, b| a.0.t.total_cmp(&b.0.t));
        let mut out = Pieces::NONE;
        for &(a, b) in &all[..n] {
            if out.n > 0 && a.t <= out.iv[out.n - 1].1.t {
                if b.t > out.iv[out.n - 1].1.t {
                    out.iv[out.n - 1].1 = b;
                }
            } else if out.n < 2 {
                out.iv[out.n] = (a, b);
                out.n += 1;
            } else {
                // a third disjoint piece cannot occur for the conditions of
                // this module (half-line ∪ interval); keep the hull.
                out.iv[1].1 = b;
            }
        }
        out
    }

    pub(super) fn intersect(x: Pieces, y: Pieces) -> Pieces {
        let mut out = Pieces::NONE;
        for &(a0, a1) in &x.iv[..x.n] {
            for &(b0, b1) in &y.iv[..y.n] {
                let lo = if a0.t >= b0.t { a0 } else { b0 };
                let hi = if a1.t <= b1.t { a1 } else { b1 };
                if lo.t <= hi.t {
                    out.add(lo, hi);
                }
            }
        }
        if out.n == 2 && out.iv[1].0.t < out.iv[0].0.t {
            out.iv.swap(0, 1);
        }
        out
    }
}

/// `{t ∈ [0, T] : A t² + 2B t + C ≥ 0}` (or `≤ 0` when `nonneg` is false),
/// the finite roots tagged with `bound`. Roots by the cancellation-free form
/// `t₁ = q/A, t₂ = C/q`, `q = −(B + sgn(B)√(B² − AC))`.
#[inline]
pub(super) fn quadratic_set(
    a: f64,
    b: f64,
    c: f64,
    nonneg: bool,
    t_min: f64,
    t_max: f64,
    bound: Bound,
) -> Pieces {
    let (a, b, c) = if nonneg { (a, b, c) } else { (-a, -b, -c) };
    let lo = End::domain(t_min);
    let hi = End::domain(t_max);
    let at = |t: f64| End { t, bound };
    if a == 0.0 {
        // linear 2B t + C ≥ 0
        if b == 0.0 {
            return if c >= 0.0 {
                Pieces::one(lo, hi)
            } else {
                Pieces::NONE
            };
        }
        let r = -c / (2.0 * b);
        return if b > 0.0 {
            if r <= t_min {
                Pieces::one(lo, hi)
            } else {
                Pieces::one(at(r), hi)
            }
        } else if r >= t_max {
            Pieces::one(lo, hi)
        } else {
            Pieces::one(lo, at(r))
        };
    }
    let disc = b * b - a * c;
    if disc <= 0.0 {
        return if a > 0.0 {
            Pieces::one(lo, hi)
        } else {
            Pieces::NONE
        };
    }
    let s = disc.sqrt();
    let q = -(b + if b >= 0.0 { s } else { -s });
    let (mut r1, mut r2) = (q / a, c / q);
    if r1 > r2 {
        std::mem::swap(&mut r1, &mut r2);
    }
    let mut out = Pieces::NONE;
    if a > 0.0 {
        // outside the roots
        if r1 > t_min {
            out.add(lo, if r1 < t_max { at(r1) } else { hi });
        }
        if r2 < t_max {
            out.add(if r2 > t_min { at(r2) } else { lo }, hi);
        }
    } else {
        // between the roots
        let a0 = if r1 > t_min { at(r1) } else { lo };
        let a1 = if r2 < t_max { at(r2) } else { hi };
        if a0.t <= a1.t && r2 >= t_min && r1 <= t_max {
            out.add(a0, a1);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadratic_set_cases() {
        let b = Bound::Domain;
        // t² − 3t + 2 ≥ 0 on [0, 5]: [0,1] ∪ [2,5]
        let p = quadratic_set(1.0, -1.5, 2.0, true, 0.0, 5.0, b);
        assert_eq!(p.n, 2);
        assert!((p.iv[0].1.t - 1.0).abs() < 1e-15 && (p.iv[1].0.t - 2.0).abs() < 1e-15);
        // ≤ 0: [1, 2]
        let p = quadratic_set(1.0, -1.5, 2.0, false, 0.0, 5.0, b);
        assert_eq!(p.n, 1);
        assert!((p.iv[0].0.t - 1.0).abs() < 1e-15 && (p.iv[0].1.t - 2.0).abs() < 1e-15);
        // linear 2t − 1 ≥ 0: [0.5, 5]
        let p = quadratic_set(0.0, 1.0, -1.0, true, 0.0, 5.0, b);
        assert_eq!(p.n, 1);
        assert!((p.iv[0].0.t - 0.5).abs() < 1e-15);
        // no real roots, negative leading coefficient: empty
        assert_eq!(quadratic_set(-1.0, 0.0, -1.0, true, 0.0, 5.0, b).n, 0);
    }

    #[test]
    fn set_operations() {
        let mut a = IntervalSet::empty();
        a.push(End::domain(0.0), End::domain(1.0));
        a.push(End::domain(2.0), End::domain(3.0));
        let mut b = IntervalSet::empty();
        b.push(End::domain(0.5), End::domain(2.5));
        let mut out = IntervalSet::empty();
        a.intersect_set_into(&b, &mut out);
        assert_eq!(out.len(), 2);
        assert!((out.measure() - 1.0).abs() < 1e-15);
        a.union_set_into(&b, &mut out);
        assert_eq!(out.len(), 1);
        assert!((out.measure() - 3.0).abs() < 1e-15);
        assert!((out.moment(2) - 9.0).abs() < 1e-14);
    }
}
