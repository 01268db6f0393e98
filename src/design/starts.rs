//! The multistart set of the SCP: a small space-filling set of scaled starts
//! (a seeded, shifted Halton sequence, so runs are reproducible) that
//! satisfy the problem's linear constraints.

use super::evaluation::Evaluator;
use super::problem::DesignProblem;

/// A small space-filling set of `k` scaled starts in `[0, 1]ⁿ` satisfying the
/// problem's linear constraints: the file's start first, then points of a
/// Halton sequence (bases 2, 3, 5, …) shifted by the seed, skipping those that
/// violate a linear constraint (at most 1,000 candidates).
pub fn starts(p: &DesignProblem, k: usize, seed: u64) -> Vec<Vec<f64>> {
    const PRIMES: [u64; 7] = [2, 3, 5, 7, 11, 13, 17];
    let ev = Evaluator::new(p);
    let n = ev.n();
    let s0 = ev
        .scaling
        .scale(&p.variables.iter().map(|v| v.start).collect::<Vec<_>>());
    let mut out = vec![s0];
    let radical = |mut i: u64, b: u64| {
        let (mut f, mut r) = (1.0, 0.0);
        while i > 0 {
            f /= b as f64;
            r += f * (i % b) as f64;
            i /= b;
        }
        r
    };
    let shift: Vec<f64> = (0..n)
        .map(|j| {
            ((seed.wrapping_mul(2654435761).wrapping_add(j as u64 * 40503)) % 1000) as f64 / 1000.0
        })
        .collect();
    let mut i = 1u64;
    while out.len() < k && i < 1000 {
        let s: Vec<f64> = (0..n)
            .map(|j| (radical(i, PRIMES[j]) + shift[j]).fract() * 0.9 + 0.05)
            .collect();
        i += 1;
        let x = ev.scaling.unscale(&s);
        let ok = p.linear.iter().all(|l| {
            l.coefficients
                .iter()
                .zip(&x)
                .map(|(a, x)| a * x)
                .sum::<f64>()
                <= l.max
        });
        if ok && ev.design(&s).platform().is_ok() {
            out.push(s);
        }
    }
    out
}
