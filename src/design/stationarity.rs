//! Nonsmooth (Clarke) stationarity by gradient sampling (issue 9).
//!
//! The workspace volume is only piecewise smooth in the design: where the
//! binding constraint of the boundary changes (e.g. at zero rotation the base
//! and plate joint cones of a leg coincide when `tilt_b = tilt_p`) it has a
//! kink, and an optimum on such a ridge satisfies no smooth KKT condition
//! (the gradient jumps across it). The first-order condition that does apply
//! is Clarke stationarity: `0 ∈ ∂f(x) + N(x)`, the Clarke subdifferential
//! plus the normal cone of the active constraints.
//!
//! Gradient sampling (Burke, Lewis & Overton, "A robust gradient sampling
//! algorithm for nonsmooth, nonconvex optimization", SIAM J. Optim. 15 (2005)
//! 751–779; Kiwiel, SIAM J. Optim. 18 (2007) 379–388) approximates the
//! ε-Clarke subdifferential `∂_ε f(x) = cl conv ∪_{‖y−x‖≤ε} ∂f(y)` by the
//! convex hull of the gradients at `x` and at `m ≥ n + 1` points drawn in the
//! ε-ball, and measures stationarity by the min-norm element
//!
//! ```text
//! d* = argmin ‖d‖₂  over  d = Σ_j λ_j g_j + Σ_i μ_i a_i,
//!                          λ ≥ 0, Σ λ_j = 1, μ ≥ 0
//! ```
//!
//! of that hull plus the cone of the (ε-)active linearised constraint
//! normals `a_i` (constraints `h_i ≤ 0`). `‖d*‖ ≤ tol` at radius `ε` means
//! `x` is (ε, tol)-Clarke stationary; as `ε → 0` and `tol → 0` this is the
//! first-order condition of the nonsmooth problem. The weights `λ` show a
//! kink: on a ridge they sit on gradients from both sides of it.
//!
//! The min-norm problem is a small QP solved by clarabel:
//! minimise `½‖r‖²` subject to `r − Gλ − Aμ = 0`, `Σλ = 1` (zero cone) and
//! `λ, μ ≥ 0` (nonnegative cone); the normals are scaled to unit length
//! first (a cone does not depend on their length) and the multipliers
//! returned for the normals as given.

use crate::solve::cone::{self, Accuracy, Cone, ConeError, ConeSettings, StatusPolicy, Triplets};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Errors of the min-norm computation.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StationarityError {
    /// Gradients or normals of the wrong size, none at all, or not finite.
    #[error("min-norm element: {0}")]
    InvalidInput(String),
    /// clarabel did not solve the QP.
    #[error("min-norm element: clarabel status {0}")]
    Solver(String),
}

/// The min-norm element of `conv{g_j} + cone{a_i}`.
#[derive(Debug, Clone, PartialEq)]
pub struct MinNorm {
    /// `‖d*‖₂`.
    pub measure: f64,
    /// `d*` itself.
    pub direction: Vec<f64>,
    /// The convex weights `λ_j` of the gradients (sum 1).
    pub weights: Vec<f64>,
    /// The cone multipliers `μ_i` of the normals (as given, not unit).
    pub multipliers: Vec<f64>,
    /// Whether clarabel reported only `AlmostSolved`.
    pub almost_solved: bool,
}

/// The min-norm element of the convex hull of `gradients` plus the cone of
/// `normals` (all of one length `n`), by a clarabel QP (see the module
/// documentation). At most 1,000 gradients and 1,000 normals (bounded work).
pub fn min_norm_element(
    gradients: &[Vec<f64>],
    normals: &[Vec<f64>],
) -> Result<MinNorm, StationarityError> {
    let bad = |m: String| Err(StationarityError::InvalidInput(m));
    let Some(n) = gradients.first().map(|g| g.len()) else {
        return bad("no gradients".into());
    };
    if n == 0 || gradients.len() > 1000 || normals.len() > 1000 {
        return bad(format!(
            "sizes out of range ({} gradients, {} normals, dimension {n})",
            gradients.len(),
            normals.len()
        ));
    }
    if gradients.iter().chain(normals).any(|v| v.len() != n) {
        return bad("vectors of different lengths".into());
    }
    if gradients
        .iter()
        .chain(normals)
        .any(|v| v.iter().any(|x| !x.is_finite()))
    {
        return bad("a non-finite entry".into());
    }
    let k = gradients.len();
    // zero normals carry no direction: left out (multiplier 0)
    let norms: Vec<f64> = normals
        .iter()
        .map(|a| a.iter().map(|x| x * x).sum::<f64>().sqrt())
        .collect();
    let used: Vec<usize> = (0..normals.len()).filter(|&i| norms[i] > 1e-300).collect();
    let p = used.len();
    let nv = k + p + n;
    // P = diag(0, 0, I): ½‖r‖²
    let mut pm = Triplets::with_capacity(nv, nv, n);
    for i in k + p..nv {
        pm.push(i, i, 1.0);
    }
    let q = vec![0.0; nv];
    let mut am = Triplets::new(n + 1 + k + p, nv);
    let mut b = Vec::new();
    // rows 0..n: −Gλ − Âμ + r = 0
    for row in 0..n {
        for (j, g) in gradients.iter().enumerate() {
            if g[row] != 0.0 {
                am.push(row, j, -g[row]);
            }
        }
        for (c, &i) in used.iter().enumerate() {
            let x = normals[i][row] / norms[i];
            if x != 0.0 {
                am.push(row, k + c, -x);
            }
        }
        am.push(row, k + p + row, 1.0);
        b.push(0.0);
    }
    // row n: Σλ = 1
    for j in 0..k {
        am.push(n, j, 1.0);
    }
    b.push(1.0);
    // rows n+1..: −λ ≤ 0, −μ ≤ 0
    for j in 0..k + p {
        am.push(n + 1 + j, j, -1.0);
        b.push(0.0);
    }
    let cones = [Cone::ZeroConeT(n + 1), Cone::NonnegativeConeT(k + p)];
    let solver_error = |e: ConeError| StationarityError::Solver(e.to_string());
    let sol = cone::solve(
        &pm.upper_triangle().map_err(solver_error)?,
        &q,
        &am.to_csc().map_err(solver_error)?,
        &b,
        &cones,
        &ConeSettings::with_max_iter(200),
    )
    .map_err(solver_error)?;
    // the min-norm QP is well posed: clarabel's reduced accuracy is taken
    // and flagged (`almost_solved`)
    let almost_solved = sol
        .accept(StatusPolicy::AcceptAlmostSolved)
        .map_err(solver_error)?
        == Accuracy::Reduced;
    let weights: Vec<f64> = sol.x[..k].iter().map(|w| w.max(0.0)).collect();
    let mut multipliers = vec![0.0; normals.len()];
    for (c, &i) in used.iter().enumerate() {
        multipliers[i] = sol.x[k + c].max(0.0) / norms[i];
    }
    // the element itself from the (clipped) weights, so that the measure is
    // the norm of a point of the set, not of the solver's r
    let mut direction = vec![0.0; n];
    for (w, g) in weights.iter().zip(gradients) {
        for (d, x) in direction.iter_mut().zip(g) {
            *d += w * x;
        }
    }
    let wsum: f64 = weights.iter().sum();
    if wsum > 0.0 {
        for d in direction.iter_mut() {
            *d /= wsum;
        }
    }
    for (m, a) in multipliers.iter().zip(normals) {
        for (d, x) in direction.iter_mut().zip(a) {
            *d += m * x;
        }
    }
    let weights = weights.iter().map(|w| w / wsum.max(1e-300)).collect();
    let measure = direction.iter().map(|x| x * x).sum::<f64>().sqrt();
    Ok(MinNorm {
        measure,
        direction,
        weights,
        multipliers,
        almost_solved,
    })
}

/// `m` points drawn uniformly in the ball of radius `epsilon` about `x`
/// (seeded: the same seed gives the same points), each clipped to the box
/// `[0, 1]ⁿ` of the scaled variables.
pub fn ball_samples(x: &[f64], epsilon: f64, m: usize, seed: u64) -> Vec<Vec<f64>> {
    let n = x.len();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..m)
        .map(|_| {
            // a direction uniform on the sphere (Box–Muller normals), a
            // radius with density ∝ rⁿ⁻¹
            let mut u: Vec<f64> = (0..n)
                .map(|_| crate::sampling::standard_normal(&mut rng))
                .collect();
            let norm = u.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-300);
            let r = epsilon * rng.random_range(0.0f64..1.0).powf(1.0 / n as f64);
            for (ui, xi) in u.iter_mut().zip(x) {
                *ui = (xi + r * *ui / norm).clamp(0.0, 1.0);
            }
            u
        })
        .collect()
}

/// The reported measure lives with the other results of a local run
/// ([`super::outcome`]); re-exported here, where it is computed.
pub use super::outcome::Stationarity;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_norm_of_a_segment_has_the_closed_form() {
        // conv{(−1, 2), (3, 2)}: min-norm point (0, 2) at λ = (3/4, 1/4)
        let m = min_norm_element(&[vec![-1.0, 2.0], vec![3.0, 2.0]], &[]).unwrap();
        assert!((m.measure - 2.0).abs() < 1e-6, "{m:?}");
        assert!((m.weights[0] - 0.75).abs() < 1e-5, "{m:?}");
        // a normal (0, −1) cancels the rest: stationary
        let m = min_norm_element(&[vec![-1.0, 2.0], vec![3.0, 2.0]], &[vec![0.0, -5.0]]).unwrap();
        assert!(m.measure < 1e-6, "{m:?}");
        assert!((m.multipliers[0] - 0.4).abs() < 1e-5, "{m:?}");
        // one gradient and no normals: its norm
        let m = min_norm_element(&[vec![3.0, 4.0]], &[]).unwrap();
        assert!((m.measure - 5.0).abs() < 1e-6);
        // one gradient and a bound normal: the projection onto its complement
        let m = min_norm_element(&[vec![3.0, 4.0]], &[vec![-1.0, 0.0]]).unwrap();
        assert!((m.measure - 4.0).abs() < 1e-6, "{m:?}");
        // a normal pointing along the gradient does not help
        let m = min_norm_element(&[vec![3.0, 4.0]], &[vec![1.0, 0.0]]).unwrap();
        assert!((m.measure - 5.0).abs() < 1e-6, "{m:?}");
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(min_norm_element(&[], &[]).is_err());
        assert!(min_norm_element(&[vec![1.0], vec![1.0, 2.0]], &[]).is_err());
        assert!(min_norm_element(&[vec![f64::NAN]], &[]).is_err());
    }

    #[test]
    fn samples_are_seeded_in_the_ball_and_the_box() {
        let x = [0.0, 0.5, 1.0];
        let a = ball_samples(&x, 0.1, 50, 7);
        assert_eq!(a, ball_samples(&x, 0.1, 50, 7));
        assert_ne!(a, ball_samples(&x, 0.1, 50, 8));
        for p in &a {
            let d: f64 = p.iter().zip(&x).map(|(a, b)| (a - b).powi(2)).sum();
            assert!(d.sqrt() <= 0.1 + 1e-12);
            assert!(p.iter().all(|v| (0.0..=1.0).contains(v)));
        }
        // both sides of the middle coordinate are reached
        assert!(a.iter().any(|p| p[1] > 0.5) && a.iter().any(|p| p[1] < 0.5));
    }
}
