//! The selection criteria O1, O3, O4, D, A, E of a set of poses from its
//! information matrix; see the module doc of `select`.

#[allow(unused_imports)]
use super::*;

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
    CriteriaValues {
        o1: if full {
            (d / (2.0 * m as f64)).exp() / (poses.max(1) as f64).sqrt()
        } else {
            0.0
        },
        o3: lmin_eff.sqrt(),
        o4: if lmax > 0.0 {
            lmin_eff / lmax.sqrt()
        } else {
            0.0
        },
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
