//! Certified brackets of the extreme eigenvalues of a 6×6 symmetric positive
//! semi-definite matrix (the Gram matrix `G = MᵀM` of the scaled Jacobian of
//! [`super::conditioning`]) without an eigen-solve: the cheap evaluation of
//! the conditioning search (issue 18 item 1).
//!
//! A Cholesky factorisation of `G − μI` that succeeds proves `λ_min(G) > μ`,
//! one of `νI − G` proves `λ_max(G) < ν` (Sylvester's law of inertia); a
//! Rayleigh–Ritz value of a 2-dimensional subspace bounds `λ_min` from above,
//! a Rayleigh quotient bounds `λ_max` from below. `μ` and `ν` come from one
//! step of block inverse iteration (two vectors: the two smallest singular
//! values of the Standard Platform's Jacobian are within 0.1–1 % of each
//! other almost everywhere, so a single vector would converge slowly) and two
//! steps of power iteration, warm-started from the neighbouring point's
//! vectors ([`Warm`]). Every bound is widened by [`ROUNDING`]`·tr G`, far
//! above the backward error of a 6×6 Cholesky (`≤ 7ε·max G_ii`) and of the
//! products. The whole evaluation costs about a tenth of nalgebra's
//! symmetric eigenvalues (measured in `reports/BENCHMARKS.md`); where a test
//! fails (a cold start, a vector far from converged) the caller falls back to
//! the eigen-solve and re-seeds the vectors from its eigenvectors.
//!
//! Written by hand because nalgebra has no partial (extreme-eigenvalue)
//! symmetric solver. The factorisation of `G` and its two solves are
//! written out too ([`Factor6`]): nalgebra's `Cholesky` goes through its
//! generic column views and BLAS-style kernels, which at 6×6 cost more than
//! the arithmetic (it was 16 % of a design run's profile); the hand version
//! does the same operations in the same order, so its results are
//! bit-identical (tested).

use nalgebra::{Matrix6, SymmetricEigen, Vector6};

/// Relative widening of every bound (times `tr G`) for rounding.
pub const ROUNDING: f64 = 1e-13;

/// The relative gaps tried between the Ritz value and the tested lower bound
/// of `λ_min` (and the Rayleigh quotient and the tested upper bound of
/// `λ_max`), tightest first.
const GAPS_MIN: [f64; 3] = [1e-6, 1e-4, 1e-2];
const GAPS_MAX: [f64; 2] = [1e-5, 1e-3];

/// Warm-start vectors: an orthonormal pair spanning (about) the two smallest
/// eigenvectors, and (about) the largest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Warm {
    pub low: [Vector6<f64>; 2],
    pub high: Vector6<f64>,
}

impl Warm {
    /// The vectors of an eigen-decomposition.
    pub fn from_eigen(e: &SymmetricEigen<f64, nalgebra::U6>) -> Warm {
        let mut idx: [usize; 6] = [0, 1, 2, 3, 4, 5];
        idx.sort_by(|&a, &b| e.eigenvalues[a].total_cmp(&e.eigenvalues[b]));
        Warm {
            low: [
                e.eigenvectors.column(idx[0]).into_owned(),
                e.eigenvectors.column(idx[1]).into_owned(),
            ],
            high: e.eigenvectors.column(idx[5]).into_owned(),
        }
    }
}

/// Certified bounds `min_lo ≤ λ_min ≤ min_hi`, `max_lo ≤ λ_max ≤ max_hi`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bracket {
    pub min_lo: f64,
    pub min_hi: f64,
    pub max_lo: f64,
    pub max_hi: f64,
}

impl Bracket {
    /// Bounds of `σ_min = √λ_min` and `σ_max = √λ_max`:
    /// `(σ_min lo, σ_min hi, σ_max lo, σ_max hi)`.
    pub fn singular(&self) -> (f64, f64, f64, f64) {
        (
            self.min_lo.max(0.0).sqrt(),
            self.min_hi.max(0.0).sqrt(),
            self.max_lo.max(0.0).sqrt(),
            self.max_hi.max(0.0).sqrt(),
        )
    }

    /// The exact eigenvalues (of an eigen-solve) as a zero-width bracket.
    pub fn exact(lo: f64, hi: f64) -> Bracket {
        Bracket {
            min_lo: lo,
            min_hi: lo,
            max_lo: hi,
            max_hi: hi,
        }
    }
}

/// Whether `a` is positive definite in floating point: its Cholesky
/// factorisation (the textbook column order, nalgebra's arithmetic) has
/// positive pivots. Written out because only the test is needed, and
/// nalgebra's factorisation, which also stores the factor for solves, costs
/// about three times as much at this size (measured, `reports/BENCHMARKS.md`).
// `!(d > 0.0)` on purpose: a NaN pivot must fail the test; the index
// loops follow the textbook (and nalgebra's) order of the factorisation.
#[allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]
#[inline]
fn positive_definite(a: Matrix6<f64>) -> bool {
    let mut l = [[0.0f64; 6]; 6];
    for j in 0..6 {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if !(d > 0.0) {
            return false;
        }
        let ljj = d.sqrt();
        l[j][j] = ljj;
        for i in j + 1..6 {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / ljj;
        }
    }
    true
}

/// `MᵀM` for a 6×6 `m`, bit-identical to nalgebra's `m.transpose() * m`
/// (each entry `Σ_k m_ki m_kj` summed in `k` order from the first product,
/// as its gemv kernel does) without the transposed copy and with the upper
/// triangle mirrored (the products commute, so it is the same number).
#[inline]
pub fn gram(m: &Matrix6<f64>) -> Matrix6<f64> {
    let mut g = Matrix6::zeros();
    for i in 0..6 {
        for j in 0..=i {
            let mut s = m[(0, i)] * m[(0, j)];
            for k in 1..6 {
                s += m[(k, i)] * m[(k, j)];
            }
            g[(i, j)] = s;
            g[(j, i)] = s;
        }
    }
    g
}

/// `g x` for a 6×6 `g`, bit-identical to nalgebra's `g * x` (each entry
/// `Σ_k g_ik x_k` in `k` order from the first product).
#[inline]
pub fn mul(g: &Matrix6<f64>, x: &Vector6<f64>) -> Vector6<f64> {
    let mut y = Vector6::zeros();
    for i in 0..6 {
        let mut s = g[(i, 0)] * x[0];
        for k in 1..6 {
            s += g[(i, k)] * x[k];
        }
        y[i] = s;
    }
    y
}

/// The lower Cholesky factor `L` (`G = L Lᵀ`) of a symmetric positive
/// definite 6×6 matrix, row-major, for solves. The operations and their
/// order are nalgebra's `Cholesky::new` and `Cholesky::solve` (left-looking
/// column updates `a_ij −= l_jk l_ik` for `k = 0, 1, …`, then the column
/// divided by the pivot's square root; forward substitution by column
/// updates, back substitution by dot products from the diagonal down), so
/// the results are the same to the bit.
#[derive(Debug, Clone, Copy)]
pub struct Factor6 {
    l: [[f64; 6]; 6],
}

impl Factor6 {
    /// The factor of `a` (its lower triangle); `None` where a pivot is not
    /// positive (or NaN), exactly where nalgebra's `Cholesky::new` fails.
    #[inline]
    pub fn new(a: &Matrix6<f64>) -> Option<Factor6> {
        let mut l = [[0.0f64; 6]; 6];
        for j in 0..6 {
            for (i, row) in l.iter_mut().enumerate().skip(j) {
                row[j] = a[(i, j)];
            }
        }
        for j in 0..6 {
            for k in 0..j {
                let f = l[j][k];
                for row in l.iter_mut().skip(j) {
                    row[j] -= f * row[k];
                }
            }
            let d = l[j][j];
            if d.is_nan() || d <= 0.0 {
                return None;
            }
            let r = d.sqrt();
            l[j][j] = r;
            for row in l.iter_mut().skip(j + 1) {
                row[j] /= r;
            }
        }
        Some(Factor6 { l })
    }

    /// `G⁻¹ b`: `L y = b`, then `Lᵀ x = y`.
    #[inline]
    pub fn solve(&self, b: &Vector6<f64>) -> Vector6<f64> {
        let l = &self.l;
        let mut y = *b;
        for i in 0..6 {
            let c = y[i] / l[i][i];
            y[i] = c;
            for r in i + 1..6 {
                y[r] -= c * l[r][i];
            }
        }
        for i in (0..6).rev() {
            let mut dot = 0.0;
            for k in i + 1..6 {
                dot += l[k][i] * y[k];
            }
            y[i] = (y[i] - dot) / l[i][i];
        }
        y
    }
}

/// Certified bounds of the extreme eigenvalues of the symmetric `g` from
/// the warm vectors `w` (updated to the new Ritz and power vectors); `None`
/// where a factorisation or test fails (the caller then solves in full).
/// Does not allocate.
pub fn bracket(g: &Matrix6<f64>, w: &mut Warm) -> Option<Bracket> {
    let tr = g.trace();
    if !(tr.is_finite() && tr > 0.0) {
        return None;
    }
    let delta = ROUNDING * tr;
    let id = Matrix6::<f64>::identity();
    let (theta, rho, next) = iterate(g, w)?;
    let max_lo = rho - delta;
    let mut max_hi = None;
    for gap in GAPS_MAX {
        let nu = rho * (1.0 + gap) + delta;
        if positive_definite(id * nu - g) {
            max_hi = Some(nu + delta);
            break;
        }
    }
    let max_hi = max_hi?;
    let min_hi = theta + delta;
    let mut min_lo = None;
    for gap in GAPS_MIN {
        let mu = theta * (1.0 - gap) - delta;
        if mu <= 0.0 {
            // G ⪰ 0 by construction (a Gram matrix): only its Cholesky
            // in `iterate` is the test that λ_min > 0 (up to rounding)
            min_lo = Some(0.0);
            break;
        }
        if positive_definite(g - id * mu) {
            min_lo = Some(mu - delta);
            break;
        }
    }
    let min_lo = min_lo?;
    *w = next;
    Some(Bracket {
        min_lo,
        min_hi,
        max_lo,
        max_hi,
    })
}

/// Estimates of `(λ_min, λ_max)` of `g` from the warm vectors `w` (updated):
/// the Ritz value and the Rayleigh quotient of [`bracket`] without its
/// certifying tests (about a third of its cost), for the uncertified sampled
/// search ([`Certificate::Sampled`](super::certificate::Certificate::Sampled)).
/// `None` where `g` is not positive definite.
pub fn estimate(g: &Matrix6<f64>, w: &mut Warm) -> Option<(f64, f64)> {
    let (theta, rho, next) = iterate(g, w)?;
    *w = next;
    Some((theta, rho))
}

/// One step of block inverse iteration on `w.low` with Rayleigh–Ritz and
/// two steps of power iteration on `w.high`: `(θ, ρ, next vectors)` with
/// `θ ≥ λ_min` and `ρ ≤ λ_max` (in exact arithmetic).
fn iterate(g: &Matrix6<f64>, w: &Warm) -> Option<(f64, f64, Warm)> {
    // λ_max: two steps of power iteration
    let mut x = w.high;
    for _ in 0..2 {
        let y = mul(g, &x);
        let n = y.norm();
        if !(n.is_finite() && n > 0.0) {
            return None;
        }
        x = y / n;
    }
    let rho = x.dot(&mul(g, &x));
    // λ_min: one step of block inverse iteration on the pair, Rayleigh–Ritz
    let ch = Factor6::new(g)?;
    let y0 = ch.solve(&w.low[0]);
    let y1 = ch.solve(&w.low[1]);
    let n0 = y0.norm();
    if !(n0.is_finite() && n0 > 0.0) {
        return None;
    }
    let q0 = y0 / n0;
    let y1 = y1 - q0 * q0.dot(&y1);
    let n1 = y1.norm();
    if !(n1.is_finite() && n1 > 1e-12 * n0) {
        return None;
    }
    let q1 = y1 / n1;
    let (g0, g1) = (mul(g, &q0), mul(g, &q1));
    let (a, b, d) = (q0.dot(&g0), q0.dot(&g1), q1.dot(&g1));
    // the 2×2 Ritz matrix [[a, b], [b, d]]: its smaller eigenvalue θ and
    // its eigenvector (cos, sin) in the basis (q0, q1)
    let half = 0.5 * (a - d);
    let r = half.hypot(b);
    let theta = 0.5 * (a + d) - r;
    let (c, s) = if r == 0.0 {
        (1.0, 0.0)
    } else {
        // eigenvector of the smaller eigenvalue: (b, θ − a) or (θ − d, b)
        let (vx, vy) = if half >= 0.0 {
            (b, theta - a)
        } else {
            (theta - d, b)
        };
        let n = vx.hypot(vy);
        if n == 0.0 {
            (1.0, 0.0)
        } else {
            (vx / n, vy / n)
        }
    };
    Some((
        theta,
        rho,
        Warm {
            low: [q0 * c + q1 * s, q1 * c - q0 * s],
            high: x,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_gram(rng: &mut ChaCha8Rng) -> Matrix6<f64> {
        let m = Matrix6::from_fn(|_, _| rng.random_range(-1.0..1.0));
        m.transpose() * m
    }

    /// On random Gram matrices, warm-started from a perturbed copy's
    /// eigenvectors, every certified bracket contains the exact extreme
    /// eigenvalues, and most tests succeed.
    #[test]
    fn brackets_contain_the_exact_eigenvalues() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (mut ok, mut n) = (0, 0);
        for k in 0..2000 {
            let g = random_gram(&mut rng);
            let eps = [1e-6, 1e-3, 1e-1][k % 3];
            let pert = Matrix6::from_fn(|_, _| rng.random_range(-eps..eps));
            let near = g + (pert + pert.transpose()) * 0.5;
            let mut w = Warm::from_eigen(&near.symmetric_eigen());
            let ev = g.symmetric_eigenvalues();
            let (lo, hi) = (ev.min(), ev.max());
            n += 1;
            if let Some(b) = bracket(&g, &mut w) {
                ok += 1;
                assert!(b.min_lo <= lo && lo <= b.min_hi, "{k}: {b:?} vs {lo}");
                assert!(b.max_lo <= hi && hi <= b.max_hi, "{k}: {b:?} vs {hi}");
                assert!(b.min_lo >= 0.0);
            }
        }
        assert!(ok * 10 > n * 8, "{ok} of {n}");
    }

    /// A nearly double smallest eigenvalue (the Standard Platform's case):
    /// the two-vector Ritz step still gives a tight certified bracket.
    #[test]
    fn nearly_double_smallest_eigenvalue() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let q = random_gram(&mut rng).symmetric_eigen().eigenvectors;
        let lam = Vector6::new(0.04, 0.04004, 0.5, 1.0, 2.0, 3.0);
        let g = q * Matrix6::from_diagonal(&lam) * q.transpose();
        let pert = Matrix6::from_fn(|_, _| rng.random_range(-1e-3..1e-3));
        let mut w = Warm::from_eigen(&(g + pert + pert.transpose()).symmetric_eigen());
        let b = bracket(&g, &mut w).expect("certified");
        assert!(b.min_lo <= 0.04 && 0.04 <= b.min_hi);
        assert!(b.min_hi - b.min_lo < 1e-3 * 0.04, "{b:?}");
        assert!(b.max_lo <= 3.0 && 3.0 <= b.max_hi && b.max_hi < 3.0 * 1.01);
    }

    /// The hand-written factor and solves give nalgebra's results to the
    /// bit, and fail where nalgebra's fails.
    #[test]
    fn factor_matches_nalgebra_bitwise() {
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        for k in 0..500 {
            let mut g = random_gram(&mut rng);
            if k % 5 == 0 {
                g[(k % 6, k % 6)] -= rng.random_range(0.0..2.0);
            }
            let b = Vector6::from_fn(|_, _| rng.random_range(-1.0..1.0));
            match (nalgebra::Cholesky::new(g), Factor6::new(&g)) {
                (Some(c), Some(f)) => {
                    let (x, y) = (c.solve(&b), f.solve(&b));
                    for i in 0..6 {
                        assert_eq!(x[i].to_bits(), y[i].to_bits(), "{k}: {x} vs {y}");
                    }
                }
                (None, None) => {}
                (c, f) => panic!("{k}: nalgebra {} vs hand {}", c.is_some(), f.is_some()),
            }
        }
    }

    /// The hand-written Gram matrix and product are nalgebra's to the bit.
    #[test]
    fn gram_and_product_match_nalgebra_bitwise() {
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        for _ in 0..200 {
            let m = Matrix6::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let x = Vector6::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let (a, b) = (gram(&m), m.transpose() * m);
            let (y, z) = (mul(&a, &x), a * x);
            for i in 0..36 {
                assert_eq!(a[i].to_bits(), b[i].to_bits());
            }
            for i in 0..6 {
                assert_eq!(y[i].to_bits(), z[i].to_bits());
            }
        }
    }

    /// A singular or indefinite matrix fails the Cholesky of `G` (no
    /// bracket: the caller solves in full), never a wrong bound.
    #[test]
    fn cholesky_failing_case() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let m = Matrix6::from_fn(|i, _| {
            if i == 5 {
                0.0
            } else {
                rng.random_range(-1.0..1.0)
            }
        });
        let g = m.transpose() * m; // rank 5: λ_min = 0
        let mut w = Warm::from_eigen(&g.symmetric_eigen());
        if let Some(b) = bracket(&g, &mut w) {
            assert!(b.min_lo <= 1e-12, "{b:?}");
        }
        let mut ind = g;
        ind[(0, 0)] -= 10.0; // indefinite
        let mut w = Warm::from_eigen(&ind.symmetric_eigen());
        assert!(bracket(&ind, &mut w).is_none());
    }
}
