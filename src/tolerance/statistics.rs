//! Statistics of the pose deviation at one commanded pose over the draws,
//! accumulated in one pass and merged across rayon threads.
//!
//! The covariance is accumulated stably: Welford's update for each draw and
//! Chan's pairwise merge for the partial sums of two threads, so it is the
//! sum of squared deviations from the running mean, never the difference of
//! raw moments `Σeeᵀ − n·ēēᵀ` (which cancels catastrophically when the mean
//! is large against the spread). Means, root mean squares and the fourth
//! moments behind the standard error of a variance are sums of like-signed
//! or small terms and are kept as sums.

use nalgebra::{Matrix6, Vector6};
use serde::Serialize;

use crate::pose::PoseDeviation;

/// Statistics of the pose deviation at one commanded pose over the draws.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseStats {
    /// Draws whose forward kinematics converged.
    pub count: usize,
    /// Draws whose forward kinematics failed (or whose drawn model could
    /// not be built).
    pub failures: usize,
    /// The statistics of the `count` converged draws; `None` when none
    /// converged (no statistic of an empty set).
    pub errors: Option<ErrorStats>,
}

/// Statistics over a non-empty set of draws.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Mean of `[dx, dy, dz, dl, dR, dP, dY]`.
    pub mean: [f64; 7],
    /// Root mean square of each component.
    pub rms: [f64; 7],
    /// Largest absolute value of each component.
    pub max_abs: [f64; 7],
    /// Sample covariance of `(δp, δr)` about the sample mean (divisor
    /// `n − 1`); `None` for a single draw.
    pub covariance: Option<[[f64; 6]; 6]>,
    /// Standard error of each diagonal entry of `covariance`,
    /// `√((m₄ − m₂²)/n)` with the moments about zero (the mean deviation is
    /// zero to first order for tolerances symmetric about nominal).
    pub variance_standard_error: [f64; 6],
}

impl PoseStats {
    /// Root mean square of component `c` of `[dx, dy, dz, dl, dR, dP, dY]`,
    /// if any draw converged.
    pub fn rms(&self, c: usize) -> Option<f64> {
        self.errors.as_ref().map(|e| e.rms[c])
    }

    /// Largest `|component c|`, if any draw converged.
    pub fn max_abs(&self, c: usize) -> Option<f64> {
        self.errors.as_ref().map(|e| e.max_abs[c])
    }
}

/// One-pass accumulator of the pose deviations at one pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Accumulator {
    n: usize,
    failures: usize,
    sum7: [f64; 7],
    sq7: [f64; 7],
    max7: [f64; 7],
    mean6: Vector6<f64>,
    /// `Σ (e − ē)(e − ē)ᵀ` about the running mean.
    m2: Matrix6<f64>,
    sq6: [f64; 6],
    fourth6: [f64; 6],
}

impl Default for Accumulator {
    fn default() -> Self {
        Self::new()
    }
}

impl Accumulator {
    /// Nothing seen yet.
    pub fn new() -> Self {
        Accumulator {
            n: 0,
            failures: 0,
            sum7: [0.0; 7],
            sq7: [0.0; 7],
            max7: [0.0; 7],
            mean6: Vector6::zeros(),
            m2: Matrix6::zeros(),
            sq6: [0.0; 6],
            fourth6: [0.0; 6],
        }
    }

    /// Count a failed draw.
    pub fn add_failure(&mut self) {
        self.failures += 1;
    }

    /// Add the deviation `(δp, δr)` of one converged draw (Welford:
    /// `δ = e − ē`, `ē += δ/n`, `M₂ += δδᵀ·(n − 1)/n`, symmetric by
    /// construction).
    pub fn add(&mut self, e: &Vector6<f64>) {
        self.n += 1;
        let a = PoseDeviation::from_vector(e).to_array();
        for (k, x) in a.iter().enumerate() {
            self.sum7[k] += x;
            self.sq7[k] += x * x;
            self.max7[k] = self.max7[k].max(x.abs());
        }
        let n = self.n as f64;
        let d = e - self.mean6;
        self.mean6 += d / n;
        self.m2 += d * d.transpose() * ((n - 1.0) / n);
        for k in 0..6 {
            let s = e[k] * e[k];
            self.sq6[k] += s;
            self.fourth6[k] += s * s;
        }
    }

    /// Add `Some(e)` as a converged draw, `None` as a failed one.
    pub fn add_outcome(&mut self, e: Option<&Vector6<f64>>) {
        match e {
            Some(e) => self.add(e),
            None => self.add_failure(),
        }
    }

    /// Merge another accumulator (Chan et al.: `δ = ē_b − ē_a`,
    /// `ē = ē_a + δ·n_b/n`, `M₂ = M₂a + M₂b + δδᵀ·n_a n_b/n`).
    pub fn merge(&mut self, o: &Accumulator) {
        self.failures += o.failures;
        if o.n == 0 {
            return;
        }
        if self.n == 0 {
            let failures = self.failures;
            *self = o.clone();
            self.failures = failures;
            return;
        }
        let (na, nb) = (self.n as f64, o.n as f64);
        let n = na + nb;
        let d = o.mean6 - self.mean6;
        self.mean6 += d * (nb / n);
        self.m2 += o.m2 + d * d.transpose() * (na * nb / n);
        self.n += o.n;
        for k in 0..7 {
            self.sum7[k] += o.sum7[k];
            self.sq7[k] += o.sq7[k];
            self.max7[k] = self.max7[k].max(o.max7[k]);
        }
        for k in 0..6 {
            self.sq6[k] += o.sq6[k];
            self.fourth6[k] += o.fourth6[k];
        }
    }

    /// Converged draws so far.
    pub fn count(&self) -> usize {
        self.n
    }

    /// Failed draws so far.
    pub fn failures(&self) -> usize {
        self.failures
    }

    /// The statistics; `errors` is `None` if no draw converged.
    pub fn stats(&self) -> PoseStats {
        let errors = (self.n > 0).then(|| {
            let n = self.n as f64;
            let covariance = (self.n > 1).then(|| {
                let c = self.m2 / (n - 1.0);
                std::array::from_fn(|i| std::array::from_fn(|j| c[(i, j)]))
            });
            ErrorStats {
                mean: std::array::from_fn(|k| self.sum7[k] / n),
                rms: std::array::from_fn(|k| (self.sq7[k] / n).sqrt()),
                max_abs: self.max7,
                covariance,
                variance_standard_error: std::array::from_fn(|k| {
                    let m2 = self.sq6[k] / n;
                    let m4 = self.fourth6[k] / n;
                    ((m4 - m2 * m2).max(0.0) / n).sqrt()
                }),
            }
        });
        PoseStats {
            count: self.n,
            failures: self.failures,
            errors,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic data with a large mean and a small spread, where the
    /// raw-moment formula loses every digit.
    fn data(n: usize) -> Vec<Vector6<f64>> {
        (0..n)
            .map(|i| {
                let t = i as f64;
                Vector6::from_fn(|k, _| {
                    1e8 * (k as f64 + 1.0) + ((t * 0.7 + k as f64).sin()) * 1e-1
                })
            })
            .collect()
    }

    fn two_pass(xs: &[Vector6<f64>]) -> Matrix6<f64> {
        let n = xs.len() as f64;
        let mean = xs.iter().fold(Vector6::zeros(), |a, x| a + x) / n;
        xs.iter().fold(Matrix6::zeros(), |a, x| {
            a + (x - mean) * (x - mean).transpose()
        }) / (n - 1.0)
    }

    fn cov(s: &PoseStats) -> Matrix6<f64> {
        let c = s.errors.as_ref().unwrap().covariance.unwrap();
        Matrix6::from_fn(|i, j| c[i][j])
    }

    #[test]
    fn welford_matches_two_pass_where_raw_moments_fail() {
        let xs = data(1000);
        let reference = two_pass(&xs);
        let mut acc = Accumulator::new();
        for x in &xs {
            acc.add(x);
        }
        let c = cov(&acc.stats());
        let rel = (c - reference).amax() / reference.amax();
        assert!(rel < 1e-5, "Welford vs two-pass: {rel:e}");
        // The raw-moment formula on the same data is far off.
        let n = xs.len() as f64;
        let sum = xs.iter().fold(Vector6::zeros(), |a, x| a + x);
        let outer = xs
            .iter()
            .fold(Matrix6::zeros(), |a, x| a + x * x.transpose());
        let raw = (outer - sum * sum.transpose() / n) / (n - 1.0);
        assert!((raw - reference).amax() / reference.amax() > 1e-2);
    }

    #[test]
    fn chan_merge_matches_one_pass_and_keeps_failures() {
        let xs = data(301);
        let mut whole = Accumulator::new();
        for x in &xs {
            whole.add(x);
        }
        whole.add_failure();
        let mut parts: Vec<Accumulator> = vec![Accumulator::new(); 4];
        for (i, x) in xs.iter().enumerate() {
            parts[i % 3].add(x); // parts[3] stays empty
        }
        parts[3].add_failure();
        let mut merged = Accumulator::new();
        for p in &parts {
            merged.merge(p);
        }
        let (a, b) = (whole.stats(), merged.stats());
        assert_eq!((b.count, b.failures), (301, 1));
        let rel = (cov(&a) - cov(&b)).amax() / cov(&a).amax();
        assert!(rel < 1e-5, "{rel:e}");
        let reference = two_pass(&xs);
        assert!((cov(&b) - reference).amax() / reference.amax() < 1e-5);
        assert_eq!(
            a.errors.as_ref().unwrap().max_abs,
            b.errors.as_ref().unwrap().max_abs
        );
    }

    #[test]
    fn no_statistic_of_an_empty_set() {
        let mut acc = Accumulator::new();
        acc.add_failure();
        acc.add_failure();
        let s = acc.stats();
        assert_eq!((s.count, s.failures), (0, 2));
        assert!(s.errors.is_none() && s.rms(3).is_none());
        acc.add(&Vector6::new(3.0, 4.0, 0.0, 0.0, 0.0, 0.0));
        let s = acc.stats();
        let e = s.errors.unwrap();
        assert_eq!(e.rms[3], 5.0);
        assert!(e.covariance.is_none(), "one draw has no sample covariance");
    }
}
