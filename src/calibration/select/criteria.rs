//! The selection criteria O1, O3, O4, D, A, E of a set of poses from its
//! information matrix; see the module doc of `select`.

#[allow(unused_imports)]
use super::*;
use crate::calibration::observability::Indices;

/// The observability criteria (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Hash)]
pub enum Criterion {
    O1,
    O3,
    O4,
    D,
    A,
    E,
}

impl Criterion {
    /// All six.
    pub const ALL: [Criterion; 6] = [
        Criterion::O1,
        Criterion::O3,
        Criterion::O4,
        Criterion::D,
        Criterion::A,
        Criterion::E,
    ];

    /// The name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Criterion::O1 => "O1",
            Criterion::O3 => "O3",
            Criterion::O4 => "O4",
            Criterion::D => "D",
            Criterion::A => "A",
            Criterion::E => "E",
        }
    }

    /// Parse `O1|O3|O4|D|A|E` (case-insensitive).
    pub fn parse(s: &str) -> Option<Criterion> {
        Criterion::ALL
            .into_iter()
            .find(|c| c.name().eq_ignore_ascii_case(s))
    }

    pub(super) fn is_eigen(self) -> bool {
        matches!(self, Criterion::E | Criterion::O3 | Criterion::O4)
    }
}

/// All criteria of one pose set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CriteriaValues {
    pub o1: f64,
    pub o3: f64,
    pub o4: f64,
    /// `log det M`; `−∞` when rank deficient.
    pub d: f64,
    /// `−tr M⁻¹`; `−∞` when rank deficient.
    pub a: f64,
    pub e: f64,
    /// Numerical rank of `J_s` (σ_i > 1e-10·σ_max).
    pub rank: usize,
    /// Number of poses.
    pub poses: usize,
}

impl CriteriaValues {
    /// The value of one criterion.
    pub fn get(&self, c: Criterion) -> f64 {
        match c {
            Criterion::O1 => self.o1,
            Criterion::O3 => self.o3,
            Criterion::O4 => self.o4,
            Criterion::D => self.d,
            Criterion::A => self.a,
            Criterion::E => self.e,
        }
    }
}

/// Every criterion from the information matrix `M` of `poses` poses.
pub fn criteria(info: &DMatrix<f64>, poses: usize) -> CriteriaValues {
    let m = info.nrows();
    let lam = info.clone().symmetric_eigenvalues();
    let lmax = lam.max().max(0.0);
    let lmin = lam.min().max(0.0);
    let rank = lam.iter().filter(|&&l| l > 1e-20 * lmax && l > 0.0).count();
    let full = m > 0 && rank == m;
    let d = if full {
        lam.iter().map(|l| l.ln()).sum::<f64>()
    } else {
        f64::NEG_INFINITY
    };
    let a = if full {
        -lam.iter().map(|l| 1.0 / l).sum::<f64>()
    } else {
        f64::NEG_INFINITY
    };
    let lmin_eff = if full { lmin } else { 0.0 };
    // O1, O3, O4 from the singular values of `J_s`, `σ_i = √λ_i` (largest
    // first; 0 below the rank threshold), as observability computes them
    let mut sv: Vec<f64> = lam
        .iter()
        .map(|&l| {
            if l > 1e-20 * lmax && l > 0.0 {
                l.sqrt()
            } else {
                0.0
            }
        })
        .collect();
    sv.sort_unstable_by(|a, b| b.total_cmp(a));
    let o = Indices::from_singular_values(&sv, poses, full);
    CriteriaValues {
        o1: o.O1,
        o3: o.O3,
        o4: o.O4,
        d,
        a,
        e: lmin_eff,
        rank,
        poses,
    }
}

/// The information matrix `Σ H_iᵀH_i` of a set.
pub fn information(blocks: &[DMatrix<f64>], set: &[usize]) -> DMatrix<f64> {
    let m = blocks.first().map(|b| b.ncols()).unwrap_or(0);
    let mut info = DMatrix::zeros(m, m);
    for &i in set {
        info.gemm_tr(1.0, &blocks[i], &blocks[i], 1.0);
    }
    info
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::observability::{analyse, ObservabilityOptions};

    /// A 12×4 Jacobian with entries of both signs (fixed, not random).
    fn jacobian(zero_column: bool) -> DMatrix<f64> {
        DMatrix::from_fn(12, 4, |r, c| {
            if zero_column && c == 2 {
                0.0
            } else {
                ((r * 7 + c * 3) as f64 * 0.37).sin() + if r == c { 2.0 } else { 0.0 }
            }
        })
    }

    #[test]
    fn o1_o3_o4_from_the_information_matrix_are_observabilitys() {
        let names: Vec<String> = (0..4).map(|i| format!("u{i}")).collect();
        for zero_column in [false, true] {
            let j = jacobian(zero_column);
            let c = criteria(&(j.transpose() * &j), 2);
            let o = analyse(&j, &names, 2, &ObservabilityOptions::default())
                .unwrap()
                .indices;
            for (a, b) in [(c.o1, o.O1), (c.o3, o.O3), (c.o4, o.O4)] {
                assert!((a - b).abs() <= 1e-12 * b.abs().max(1e-300), "{a} vs {b}");
            }
            assert_eq!(c.rank, if zero_column { 3 } else { 4 });
            if zero_column {
                assert_eq!([c.o1, c.o3, c.o4], [0.0; 3]);
            } else {
                assert!(c.o1 > 0.0 && c.o3 > 0.0 && c.o4 > 0.0);
                // O3 is σ_min: the root of the smallest eigenvalue of JᵀJ
                let lmin = (j.transpose() * &j).symmetric_eigenvalues().min();
                assert!((c.o3 - lmin.sqrt()).abs() <= 1e-14 * c.o3);
            }
        }
    }
}
