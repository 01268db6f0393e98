//! One faer SVD of the final (weighted, augmented) identification
//! Jacobian, shared by the final step, the hat-matrix diagonal, the
//! covariance and the rank.

#[cfg(doc)]
use super::super::observability;
use super::super::CalibrationError;
use faer::Mat;
use nalgebra::{DMatrix, DVector};

/// One faer SVD of the final (weighted, augmented) Jacobian, shared by the
/// final step, the hat-matrix diagonal and the covariance.
pub(super) struct Svd {
    /// Left singular vectors (rows × k), singular values, right vectors (p × k).
    u: DMatrix<f64>,
    s: Vec<f64>,
    v: DMatrix<f64>,
}

impl Svd {
    pub(super) fn new(j: &DMatrix<f64>) -> Result<Svd, CalibrationError> {
        let (n, p) = j.shape();
        if n == 0 || p == 0 || j.iter().any(|v| !v.is_finite()) {
            return Err(CalibrationError::Linear(
                "the identification Jacobian is empty or not finite".into(),
            ));
        }
        let a = Mat::from_fn(n, p, |r, c| j[(r, c)]);
        let svd = if n >= p { a.thin_svd() } else { a.svd() }
            .map_err(|e| CalibrationError::Linear(format!("SVD did not converge: {e:?}")))?;
        let k = n.min(p);
        let sv = svd.S().column_vector();
        let (uu, vv) = (svd.U(), svd.V());
        Ok(Svd {
            u: DMatrix::from_fn(n, k, |r, c| uu[(r, c)]),
            s: (0..k).map(|i| sv[i].abs()).collect(),
            v: DMatrix::from_fn(p, k, |r, c| vv[(r, c)]),
        })
    }

    /// The decomposition of `J` from the eigen-decomposition of its normal
    /// matrix, `JᵀJ = V·S²·Vᵀ`, `U = J·V·S⁻¹`, when `J` is well conditioned
    /// (`κ(J) ≤` [`NORMAL_CONDITION`], and every singular value above
    /// `10·tol·s₁`, so that the rank decision at the relative threshold
    /// `tol` is not near a tie); else the SVD ([`Svd::new`]). The normal
    /// matrix squares the condition number: its smallest eigenvalue carries
    /// a relative error of about `ε·κ²` (≤ 2e-8 at the bound, ≈ 3e-9 on the
    /// seed's Case 2, `κ` ≈ 3.4e3), far below what the standard errors and
    /// leverages are read to, at a third of the SVD's time on Case 2's
    /// 168 × 42 Jacobian (issue 16 item 7: faer's thin SVD was 0.55 ms of
    /// the 0.6 ms analysis).
    pub(super) fn of(j: &DMatrix<f64>, tol: f64) -> Result<Svd, CalibrationError> {
        match Svd::from_normal(j, tol) {
            Some(svd) => Ok(svd),
            None => Svd::new(j),
        }
    }

    /// [`Svd::of`]'s normal-matrix path: `None` when `J` is wide, not
    /// finite, or not well conditioned enough.
    pub(super) fn from_normal(j: &DMatrix<f64>, tol: f64) -> Option<Svd> {
        let (n, p) = j.shape();
        if n < p || p == 0 || j.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let a = j.transpose() * j;
        let eig = nalgebra::SymmetricEigen::try_new(a, f64::EPSILON, 10_000)?;
        let lmax = eig.eigenvalues.max();
        let lmin = eig.eigenvalues.min();
        let ratio = (1.0 / NORMAL_CONDITION).max(10.0 * tol);
        // λ_min/λ_max = (s_min/s₁)²; NaN fails the test.
        if !(lmax > 0.0 && lmin > ratio * ratio * lmax) {
            return None;
        }
        let s: Vec<f64> = eig.eigenvalues.iter().map(|l| l.sqrt()).collect();
        let v = eig.eigenvectors;
        let mut u = j * &v;
        for (mut col, sc) in u.column_iter_mut().zip(&s) {
            col /= *sc;
        }
        Some(Svd { u, s, v })
    }

    /// The singular values descending and the right singular vectors in
    /// that order as a `p × p` matrix, as [`observability::svd`] gives
    /// them (so the rank and null space come from this SVD too); `None`
    /// when the SVD is thin with fewer rows than columns.
    pub(super) fn sorted(&self) -> Option<(Vec<f64>, DMatrix<f64>)> {
        let p = self.v.nrows();
        if self.v.ncols() != p {
            return None;
        }
        let mut order: Vec<usize> = (0..p).collect();
        order.sort_by(|&a, &b| {
            self.s[b]
                .partial_cmp(&self.s[a])
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        let values = order.iter().map(|&i| self.s[i]).collect();
        let v = DMatrix::from_fn(p, p, |r, c| self.v[(r, order[c])]);
        Some((values, v))
    }

    fn kept(&self, tol: f64) -> impl Iterator<Item = usize> + '_ {
        let smax = self.s.iter().cloned().fold(0.0, f64::max);
        (0..self.s.len()).filter(move |&i| self.s[i] > tol * smax && self.s[i] > 0.0)
    }

    /// The truncated Gauss–Newton step `−J⁺ f`.
    pub(super) fn step(&self, f: &DVector<f64>, tol: f64) -> DVector<f64> {
        let mut step = DVector::zeros(self.v.nrows());
        for i in self.kept(tol) {
            let c = self.u.column(i).dot(f) / self.s[i];
            step -= self.v.column(i) * c;
        }
        step
    }

    /// Diagonal of the hat matrix `J J⁺` for the first `rows` rows.
    pub(super) fn leverage(&self, rows: usize, tol: f64) -> Vec<f64> {
        let kept: Vec<usize> = self.kept(tol).collect();
        (0..rows)
            .map(|r| kept.iter().map(|&i| self.u[(r, i)].powi(2)).sum())
            .collect()
    }

    /// `diag((JᵀJ)⁺)`.
    pub(super) fn variances(&self, tol: f64) -> Vec<f64> {
        let kept: Vec<usize> = self.kept(tol).collect();
        (0..self.v.nrows())
            .map(|c| {
                kept.iter()
                    .map(|&i| (self.v[(c, i)] / self.s[i]).powi(2))
                    .sum()
            })
            .collect()
    }
}

impl Svd {
    /// `diag(A⁺·B·A⁺)`, the sandwich covariance of an M-estimate (Huber
    /// 1967; `A = JᵀJ` of this (IRLS-weighted) `J`): the meat
    /// `B = Σ_i c_i·j_iᵀj_i + Σ_b g_b g_bᵀ` holds the rows `i` the noise
    /// model describes with their expected weight `c_i` (`σ0²·ω_i`, so that
    /// `c_i = σ0²` everywhere gives `σ0²·diag(A⁺)`), and for each block
    /// `b = (first, count)` of `flagged` rows (outliers: not drawn from the
    /// noise model) its observed score `g_b = J_bᵀ f_b` (the bounded pull
    /// of a down-weighted outlier on the fit, which is otherwise an
    /// unstated bias). `c` has one weight per row of `J` (0 for the flagged
    /// rows).
    pub(super) fn sandwich_variances(
        &self,
        tol: f64,
        c: &[f64],
        flagged: &[(usize, usize)],
        f: &DVector<f64>,
    ) -> Vec<f64> {
        let kept: Vec<usize> = self.kept(tol).collect();
        let k = kept.len();
        let mut w = DMatrix::<f64>::zeros(k, k);
        let mut row = DVector::<f64>::zeros(k);
        for (r, &ci) in c.iter().enumerate().take(self.u.nrows()) {
            if ci == 0.0 {
                continue;
            }
            for (a, &i) in kept.iter().enumerate() {
                row[a] = self.u[(r, i)];
            }
            w.ger(ci, &row, &row, 1.0);
        }
        for &(s0, d) in flagged {
            let t = DVector::from_fn(k, |a, _| {
                (s0..s0 + d)
                    .map(|r| self.u[(r, kept[a])] * f[r])
                    .sum::<f64>()
            });
            w.ger(1.0, &t, &t, 1.0);
        }
        (0..self.v.nrows())
            .map(|cc| {
                let x = DVector::from_fn(k, |a, _| self.v[(cc, kept[a])] / self.s[kept[a]]);
                x.dot(&(&w * &x))
            })
            .collect()
    }
}

/// The χ² 99.9 % quantile for 3 and 6 degrees of freedom (a row's outlier
/// threshold).
pub(super) fn chi2_999(d: usize) -> f64 {
    match d {
        3 => 16.266,
        6 => 22.458,
        _ => 10.828 * d as f64,
    }
}

/// The Tikhonov weight `λ` of `min ‖J·x − b‖² + λ²‖x‖²` (standard form:
/// `J` the whitened, scaled data Jacobian, `x` the scaled offsets from the
/// nominal parameters) that minimises generalised cross-validation,
/// `GCV(λ) = ‖J·x_λ − b‖² / (n − Σ f_i)²` with the filter factors
/// `f_i = s_i²/(s_i² + λ²)` (Golub, Heath & Wahba 1979), from one SVD: a
/// log grid of 241 points over `[1e-6, 1e2]·s_1`, refined by golden
/// section in the best grid cell. GCV needs no noise level (it is
/// invariant to a common scale of the rows), so it also serves where the
/// noise is being estimated.
pub(super) fn gcv_lambda(j: &DMatrix<f64>, b: &DVector<f64>) -> Result<f64, CalibrationError> {
    let svd = Svd::new(j)?;
    Ok(gcv_lambda_of(&svd, j.nrows(), b)?.0)
}

/// [`gcv_lambda`] from the SVD of the `rows`-row `J`, with `s_1`.
fn gcv_lambda_of(svd: &Svd, rows: usize, b: &DVector<f64>) -> Result<(f64, f64), CalibrationError> {
    let n = rows as f64;
    let beta: Vec<f64> = (0..svd.s.len()).map(|i| svd.u.column(i).dot(b)).collect();
    let outside = (b.norm_squared() - beta.iter().map(|v| v * v).sum::<f64>()).max(0.0);
    let gcv = |lambda: f64| -> f64 {
        let l2 = lambda * lambda;
        let (mut rss, mut trace) = (outside, 0.0);
        for (s, be) in svd.s.iter().zip(&beta) {
            let s2 = s * s;
            rss += (l2 / (s2 + l2) * be).powi(2);
            trace += s2 / (s2 + l2);
        }
        let t = n - trace;
        if t > 0.0 {
            rss / (t * t)
        } else {
            f64::INFINITY
        }
    };
    let s1 = svd.s.iter().cloned().fold(0.0, f64::max);
    if s1 <= 0.0 || s1.is_nan() {
        return Err(CalibrationError::Linear(
            "GCV: the identification Jacobian is zero".into(),
        ));
    }
    let grid: Vec<f64> = (0..=240)
        .map(|k| s1 * 10f64.powf(-6.0 + 8.0 * k as f64 / 240.0))
        .collect();
    let best = (0..grid.len())
        .min_by(|&a, &b| {
            gcv(grid[a])
                .partial_cmp(&gcv(grid[b]))
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .unwrap_or(0);
    // Golden section on log λ between the neighbours of the best point.
    let (mut lo, mut hi) = (
        grid[best.saturating_sub(1)].ln(),
        grid[(best + 1).min(grid.len() - 1)].ln(),
    );
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..40 {
        let a = hi - g * (hi - lo);
        let c = lo + g * (hi - lo);
        if gcv(a.exp()) < gcv(c.exp()) {
            hi = c;
        } else {
            lo = a;
        }
    }
    Ok(((0.5 * (lo + hi)).exp(), s1))
}

/// The truncated-SVD cutoff of the noise-aware default: keep the
/// directions whose singular value is above GCV's Tikhonov weight `λ`
/// ([`gcv_lambda`]) of the same problem, i.e. those whose Tikhonov filter
/// factor `s²/(s² + λ²)` would be above ½ (the classical correspondence of
/// the two regularisations, Hansen, *Rank-deficient and discrete ill-posed
/// problems*, §4.4). Returned as the relative threshold `λ/s_1`.
///
/// Tried and rejected on the seeds of `tests/identify_regularised.rs`
/// (issue 16 item 5): GCV over the truncation index itself (kept too few
/// directions: 1.47× worse than the 42-parameter fit on one seed), the
/// same with a weighted GCV (factor 0.7–1.6 on `k`), and the previous
/// rule, singular values above 1 of the whitened Jacobian (the truncated
/// signal inflated the estimated σ, which raised the cutoff: up to 1.5×).
pub(super) fn gcv_truncation(j: &DMatrix<f64>, b: &DVector<f64>) -> Result<f64, CalibrationError> {
    let svd = Svd::new(j)?;
    let (lambda, s1) = gcv_lambda_of(&svd, j.nrows(), b)?;
    Ok((lambda / s1).clamp(1e-15, 0.999))
}

/// Largest condition number of `J` at which [`Svd::of`] takes the
/// eigen-decomposition of `JᵀJ` instead of an SVD of `J`: the eigenvalues'
/// relative error `ε·κ²` is then at most 2e-8.
pub(super) const NORMAL_CONDITION: f64 = 1e4;

/// Smallest ratio `min L_ii² / max L_ii²` of the Cholesky factor of `JᵀJ`
/// at which [`leverage_normal`] trusts the normal equations (their error
/// grows as the square of the condition number).
const NORMAL_PIVOT_RATIO: f64 = 1e-10;

/// The hat-matrix diagonal `h_ii = j_iᵀ(JᵀJ)⁻¹j_i` of the first `rows`
/// rows from the Cholesky factor of the normal equations (`JᵀJ = L·Lᵀ`,
/// `h_ii = ‖L⁻¹j_i‖²`): a fraction of an SVD's cost, for the passes of the
/// variance components, which need nothing else. `None` when `JᵀJ` is
/// singular or badly conditioned (the caller then takes an SVD).
pub(super) fn leverage_normal(j: &DMatrix<f64>, rows: usize) -> Option<Vec<f64>> {
    let (n, p) = j.shape();
    if n < p || p == 0 || rows > n || j.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let chol = (j.transpose() * j).cholesky()?;
    let l = chol.l();
    let d: Vec<f64> = (0..p).map(|i| l[(i, i)] * l[(i, i)]).collect();
    let (lo, hi) = d
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    if lo.is_nan() || lo <= NORMAL_PIVOT_RATIO * hi {
        return None;
    }
    // h_r = ‖L⁻¹ j_r‖² from L⁻¹ and one matrix product `J·L⁻ᵀ` (issue 16
    // item 7: a triangular solve a row was most of the passes' leverages).
    let w = j.rows(0, rows) * crate::solve::lm::lower_triangular_inverse(&l).transpose();
    let mut h = vec![0.0; rows];
    for col in w.column_iter() {
        for (hr, v) in h.iter_mut().zip(col.iter()) {
            *hr += v * v;
        }
    }
    Some(h)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The leverages of the normal equations are those of the SVD; a
    /// rank-deficient matrix is left to the SVD.
    /// GCV's λ against a dense scan of the same function written out
    /// independently (the regularised solution by a normal-equation solve):
    /// on a problem with noise of known size, the minimiser agrees.
    #[test]
    fn gcv_lambda_is_the_minimiser_of_gcv() {
        let (n, p) = (60, 12);
        let j = DMatrix::from_fn(n, p, |r, c| {
            ((r * 13 + c * 7) as f64 * 0.21).sin() * 0.5f64.powi(c as i32)
        });
        let x = DVector::from_fn(p, |i, _| 1.0 / (1.0 + i as f64));
        let noise = DVector::from_fn(n, |r, _| 0.05 * ((r * 31) as f64 * 1.7).cos());
        let b = &j * &x + noise;
        let lam = gcv_lambda(&j, &b).unwrap();
        let gcv = |l: f64| {
            let a = j.transpose() * &j + DMatrix::identity(p, p) * (l * l);
            let xl = a.clone().cholesky().unwrap().solve(&(j.transpose() * &b));
            let h = &j * a.try_inverse().unwrap() * j.transpose();
            let rss = (&j * xl - &b).norm_squared();
            rss / (n as f64 - h.trace()).powi(2)
        };
        let g0 = gcv(lam);
        for k in 0..200 {
            let l = 10f64.powf(-5.0 + 6.0 * k as f64 / 200.0);
            assert!(
                gcv(l) >= g0 * (1.0 - 1e-9),
                "λ {l}: {} < {g0} at {lam}",
                gcv(l)
            );
        }
        assert!(lam > 1e-4 && lam < 10.0, "{lam}");
    }

    /// The truncation keeps exactly the singular values above GCV's
    /// Tikhonov weight (a second method: nalgebra's SVD).
    #[test]
    fn gcv_truncation_keeps_the_values_above_gcv_lambda() {
        let (n, p) = (60, 12);
        let j = DMatrix::from_fn(n, p, |r, c| {
            ((r * 13 + c * 7) as f64 * 0.21).sin() * 0.3f64.powi(c as i32)
        });
        let x = DVector::from_fn(p, |i, _| 1.0 / (1.0 + i as f64));
        let noise = DVector::from_fn(n, |r, _| 1e-3 * ((r * 31) as f64 * 1.7).cos());
        let b = &j * &x + noise;
        let cut = gcv_truncation(&j, &b).unwrap();
        let lambda = gcv_lambda(&j, &b).unwrap();
        let sv = j.clone().svd(false, false).singular_values;
        let s1 = sv.max();
        assert!(
            (cut * s1 - lambda).abs() <= 1e-12 * lambda,
            "{cut} {lambda}"
        );
        let kept = sv.iter().filter(|&&s| s > cut * s1).count();
        let above = sv.iter().filter(|&&s| s > lambda).count();
        assert_eq!(kept, above);
        assert!(kept > 1 && kept < p, "{kept}: the test should truncate");
    }

    /// The normal-matrix decomposition against faer's SVD (a second
    /// method) on a well-conditioned matrix: singular values, leverages,
    /// variances and the step agree to round-off times κ²; an
    /// ill-conditioned or rank-deficient matrix is left to the SVD.
    #[test]
    fn normal_matrix_decomposition_matches_the_svd() {
        let j = DMatrix::from_fn(60, 9, |r, c| {
            ((r * 7 + c * 3) as f64 * 0.37).sin() * 0.4f64.powi(c as i32)
                + if r == c { 0.5 } else { 0.0 }
        });
        let f = DVector::from_fn(60, |r, _| ((r * 5) as f64 * 0.9).cos());
        let e = Svd::from_normal(&j, 1e-9).expect("well conditioned");
        let s = Svd::new(&j).unwrap();
        let (se, _) = e.sorted().unwrap();
        let (ss, _) = s.sorted().unwrap();
        let kappa = ss[0] / ss[8];
        assert!(kappa > 10.0 && kappa < 1e3, "{kappa}");
        for (a, b) in se.iter().zip(&ss) {
            assert!((a - b).abs() <= 1e-12 * ss[0], "{a} {b}");
        }
        let close = |a: &[f64], b: &[f64], what: &str| {
            let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() <= 1e-11 * scale, "{what}: {x} {y}");
            }
        };
        close(&e.leverage(60, 1e-9), &s.leverage(60, 1e-9), "leverage");
        close(&e.variances(1e-9), &s.variances(1e-9), "variances");
        close(
            e.step(&f, 1e-9).as_slice(),
            s.step(&f, 1e-9).as_slice(),
            "step",
        );
        // Scaled to κ ≈ 1e5 (columns 1e-5 apart): the SVD's job.
        let mut k = j.clone();
        k.column_mut(8).scale_mut(1e-4);
        assert!(Svd::from_normal(&k, 1e-9).is_none());
        // A singular value within 10× of a coarse rank threshold: the SVD's.
        assert!(Svd::from_normal(&j, 0.5 / kappa).is_none());
        // Rank-deficient.
        let c0 = j.column(0).into_owned();
        k.set_column(6, &(c0 * 2.0));
        assert!(Svd::from_normal(&k, 1e-9).is_none());
        assert!(Svd::of(&k, 1e-9).is_ok());
    }

    #[test]
    fn normal_equation_leverages_match_the_svd() {
        let j = DMatrix::from_fn(30, 7, |r, c| {
            ((r * 7 + c * 3) as f64 * 0.37).sin() + if r == c { 2.0 } else { 0.0 }
        });
        let h = leverage_normal(&j, 25).unwrap();
        let s = Svd::new(&j).unwrap().leverage(25, 1e-9);
        for (a, b) in h.iter().zip(&s) {
            assert!((a - b).abs() < 1e-12, "{a} {b}");
        }
        let sum: f64 = Svd::new(&j).unwrap().leverage(30, 1e-9).iter().sum();
        assert!((sum - 7.0).abs() < 1e-10);
        let mut k = j.clone();
        let c0 = k.column(0).into_owned();
        k.set_column(6, &(c0 * 2.0));
        assert!(leverage_normal(&k, 30).is_none());
    }
}
