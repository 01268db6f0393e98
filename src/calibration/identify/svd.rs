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
