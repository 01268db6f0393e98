//! A 6×6 LU factorisation with partial pivoting that solves with the matrix
//! and with its transpose, on the stack.
//!
//! The leg solver needs both: `J δv = e` for the Newton steps and
//! `Jᵀ y = e₃` for the d3 row of `J⁻¹` (implicit differentiation), and it
//! reuses one factorisation for both (nalgebra's `LU` has no transposed solve).

use nalgebra::{Matrix6, Vector6};

/// `P·A = L·U` with unit lower-triangular `L` and upper-triangular `U`;
/// `perm[i]` is the row of `A` in row `i` of `P·A`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lu6 {
    /// Rows of `U` (zeros below the diagonal).
    u: [[f64; 6]; 6],
    /// Rows of `L` below the diagonal (unit diagonal not stored).
    l: [[f64; 6]; 6],
    perm: [usize; 6],
}

impl Lu6 {
    /// Factor `a`. `None` when a pivot is below `1e-14·max|a_ij|` (numerically
    /// singular) or not finite.
    #[inline]
    pub fn new(a: &Matrix6<f64>) -> Option<Self> {
        let at = a.transpose();
        let mut u: [[f64; 6]; 6] = at.data.0;
        let amax = a.amax();
        if !amax.is_finite() || amax == 0.0 {
            return None;
        }
        let tiny = 1e-14 * amax;
        let mut l = [[0.0; 6]; 6];
        let mut perm = [0, 1, 2, 3, 4, 5];
        for k in 0..6 {
            let mut p = k;
            let mut best = u[k][k].abs();
            for (i, row) in u.iter().enumerate().skip(k + 1) {
                if row[k].abs() > best {
                    best = row[k].abs();
                    p = i;
                }
            }
            if !(best > tiny) {
                return None;
            }
            if p != k {
                u.swap(p, k);
                l.swap(p, k);
                perm.swap(p, k);
            }
            let pivot_row = u[k];
            let inv = 1.0 / pivot_row[k];
            for i in k + 1..6 {
                let f = u[i][k] * inv;
                l[i][k] = f;
                let row = &mut u[i];
                for j in 0..6 {
                    row[j] -= f * pivot_row[j];
                }
                row[k] = 0.0;
            }
        }
        Some(Lu6 { u, l, perm })
    }

    /// Solve `A x = b`.
    #[inline]
    pub fn solve(&self, b: &Vector6<f64>) -> Vector6<f64> {
        let mut y = [0.0; 6];
        for i in 0..6 {
            let mut s = b[self.perm[i]];
            for j in 0..i {
                s -= self.l[i][j] * y[j];
            }
            y[i] = s;
        }
        for i in (0..6).rev() {
            let mut s = y[i];
            for j in i + 1..6 {
                s -= self.u[i][j] * y[j];
            }
            y[i] = s / self.u[i][i];
        }
        Vector6::from(y)
    }

    /// Solve `Aᵀ x = b`: `Aᵀ = Uᵀ Lᵀ P`, so `Uᵀ z = b`, `Lᵀ w = z`, `x = Pᵀ w`.
    #[inline]
    pub fn solve_transpose(&self, b: &Vector6<f64>) -> Vector6<f64> {
        let mut z = [0.0; 6];
        for i in 0..6 {
            let mut s = b[i];
            for j in 0..i {
                s -= self.u[j][i] * z[j];
            }
            z[i] = s / self.u[i][i];
        }
        for i in (0..6).rev() {
            let mut s = z[i];
            for j in i + 1..6 {
                s -= self.l[j][i] * z[j];
            }
            z[i] = s;
        }
        let mut x = Vector6::zeros();
        for i in 0..6 {
            x[self.perm[i]] = z[i];
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_with_the_matrix_and_its_transpose() {
        let a = Matrix6::from_fn(|i, j| ((i * 7 + j * 3) as f64 * 0.37).sin() + if i == (j + 2) % 6 { 2.0 } else { 0.0 });
        let b = Vector6::new(1.0, -2.0, 0.5, 3.0, -1.0, 0.25);
        let lu = Lu6::new(&a).unwrap();
        let x = lu.solve(&b);
        assert!((a * x - b).amax() < 1e-13);
        let y = lu.solve_transpose(&b);
        assert!((a.transpose() * y - b).amax() < 1e-13);
        let reference = a.lu().solve(&b).unwrap();
        assert!((x - reference).amax() < 1e-12);
    }

    #[test]
    fn singular_matrix_is_refused() {
        let mut a = Matrix6::identity();
        a[(3, 3)] = 0.0;
        assert!(Lu6::new(&a).is_none());
        a[(3, 3)] = f64::NAN;
        assert!(Lu6::new(&a).is_none());
    }
}
