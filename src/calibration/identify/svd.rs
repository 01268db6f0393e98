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

/// The χ² 99.9 % quantile for 3 and 6 degrees of freedom (a row's outlier
/// threshold).
pub(super) fn chi2_999(d: usize) -> f64 {
    match d {
        3 => 16.266,
        6 => 22.458,
        _ => 10.828 * d as f64,
    }
}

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
    let chol = j.tr_mul(j).cholesky()?;
    let l = chol.l();
    let d: Vec<f64> = (0..p).map(|i| l[(i, i)] * l[(i, i)]).collect();
    let (lo, hi) = d
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    if !(lo > NORMAL_PIVOT_RATIO * hi) {
        return None;
    }
    let x = l.solve_lower_triangular(&j.rows(0, rows).transpose())?;
    Some((0..rows).map(|r| x.column(r).norm_squared()).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The leverages of the normal equations are those of the SVD; a
    /// rank-deficient matrix is left to the SVD.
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
