//! Optimal pose selection for identification (issue 11, "Pose selection";
//! the seed leaves open where to measure, section 5.2.1 only asks for more
//! poses than the minimum).
//!
//! **The matrix.** For each candidate pose the identification Jacobian of
//! eqs. (5.3)–(5.12), `δx_j = J_j δu` (6×m, `δx = (δp, δr)` of eq. 5.5 in the
//! plate frame, translation first as [`crate::pose::Pose::deviation_to`]: the
//! seed's `(δr, δp)` with the halves swapped, which permutes rows and changes
//! no criterion), is taken in closed form from the model: readings fixed,
//! `J_m δt + (∂r/∂u) δu = 0`, so the base-frame twist is
//! `δt = −J_m⁻¹ (∂r/∂u) δu` and `δx = (Rᵀv, Rᵀω)` (the linear limit of the
//! seed's perturbation eq. 5.11). Only the free parameters' columns are kept.
//!
//! **Scaling** (so the criteria do not depend on the length unit): lengths
//! are measured in units of the plate radius `R_p` (the length scale) and
//! angles in radians (the angle scale, 1 rad). A length parameter column is
//! multiplied by `R_p`, an angle parameter column by 1 rad, and every entry
//! is divided by `R_p` for the position rows; the orientation rows (rad) are
//! left as they are. The scaled `J_s` is dimensionless.
//!
//! **Criteria** on `J_s` stacked over the K chosen poses (`n = 6K` rows, `m`
//! columns), `σ_i` its singular values and `M = J_sᵀJ_s` the information
//! matrix (eigenvalues `λ_i = σ_i²`):
//! - `O1 = (Π σ_i)^{1/m} / √K` (Borm–Menq; `K` the number of poses),
//! - `O3 = σ_min`, `O4 = σ_min²/σ_max` (Nahvi–Hollerbach noise amplification),
//! - `D = log det M`, `A = −trace(M⁻¹)`, `E = λ_min(M)`.
//!
//! Larger is better for all six. A rank-deficient set has `O1 = O3 = O4 = E =
//! 0` and `D = A = −∞` (reported as `null` in JSON, never as a number).
//!
//! **Methods.**
//! - [`exchange`]: a greedy build-up (the D criterion, regularised by
//!   `ε·I`, because every criterion but D is flat until the set has full
//!   rank) followed by DETMAX-style excursions: add the candidate that
//!   improves the chosen criterion most, then drop the member whose removal
//!   leaves the best set of size K; stop when the pair does not improve.
//!   D, O1 (a monotone function of D at fixed K) and A are evaluated by rank-6
//!   updates of the information matrix: with `B = M⁻¹Hᵀ`, `C = HB` (6×6),
//!   `log det(M ± HᵀH) = log det M + log det(I ± C)` and
//!   `(M ± HᵀH)⁻¹ = M⁻¹ ∓ B(I ± C)⁻¹Bᵀ`, so one candidate costs `6m²` flops
//!   and `M⁻¹` is refactored (Cholesky) once per accepted move. The
//!   eigenvalue criteria E, O3, O4 have no such update: each candidate is
//!   screened by the first-order gain `‖H v_min‖²` and only the best
//!   [`SelectOptions::eigen_screen`] are evaluated exactly.
//! - [`augment`]: K more poses for a set already measured (the fixed
//!   poses stay; the same greedy build-up and exchange, only the added
//!   poses may leave).
//! - [`relax_a_optimal`]: the convex relaxation (weights `w ≥ 0`, `Σw = 1`)
//!   of the A-optimal design, `min_w tr M(w)⁻¹` with `M(w) = Σ w_i H_iᵀH_i`,
//!   solved by clarabel through its dual, a second-order-cone program in
//!   `U ∈ R^{m×m}`: `max tr U` s.t. `‖H_i U‖_F ≤ 1` for every candidate, with
//!   `min_w tr M(w)⁻¹ = (max tr U)²` (saddle point of
//!   `tr M⁻¹ = max_U 2 tr U − Σ w_i ‖H_iU‖²`). The weights are the cones'
//!   multipliers, `w_i ∝ z_i,0`. This is the smallest cone formulation we
//!   found: `m²` variables instead of the `6m` per candidate of Sagnol's
//!   primal SOCP.
//! - [`relax_d_optimal`]: the D-optimal relaxation as Sagnol and Harman's
//!   second-order-cone program (Z_i variables, one rotated cone per
//!   candidate and parameter, `Σ ln J_jj` through clarabel's exponential
//!   cones); `log det` of a general matrix would need a PSD
//!   cone (which clarabel has only with a BLAS the project does not
//!   install). E and the O-criteria have no such formulation without a
//!   PSD cone and are served by the exchange only. clarabel usually ends
//!   this program at reduced accuracy (`AlmostSolved`, primal residual
//!   ~1e-6), which the result reports as its status with the residuals.
//!   Size limit: the cone matrix has `6m²` nonzeros per candidate, so the
//!   relaxation runs on at most [`SelectOptions::relax_nonzeros`]`/(6m²)`
//!   candidates (the first ones of the candidate list, which is an i.i.d.
//!   sample); the rounded set is then polished by exchange over all
//!   candidates.

mod augment;
mod candidates;
mod criteria;
mod exchange;
mod relax;
pub mod study;
mod work;

pub use augment::*;
pub use candidates::*;
pub use criteria::*;
pub use exchange::*;
pub use relax::*;
pub use study::{compare_with_random, criterion_against_k, k_values, KRow, RandomComparison};
pub use work::{selection_counts, selection_estimate};

use crate::constraints::check;
use crate::model::{KinematicModel, ModelError};
use crate::platform::Platform;
use crate::pose::Pose;
use crate::progress::Progress;
use crate::solve::cone::ConeStatus;
use crate::tolerance::draw_rng;
use crate::workspace::line::LegFrame;
use nalgebra::{DMatrix, DVector, Matrix6};
use rand::seq::index::sample;
use rand::Rng;
use rayon::prelude::*;
use serde::Serialize;

/// Largest number of candidates.
pub const MAX_SELECTION_CANDIDATES: usize = 100_000;

/// Largest pose-selection work, candidates × selected poses (the exchange
/// tries every candidate against every selected pose in each sweep): about
/// 10 minutes at the benchmarked cost.
pub const MAX_SELECTION_PAIRS: u64 = 40_000_000;
/// Largest number of poses to select.
pub const MAX_COUNT: usize = 10_000;

/// Errors of pose selection.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum SelectError {
    /// An option is out of range.
    #[error("{0}")]
    BadOption(String),
    /// Too few candidates met the margin.
    #[error("only {found} of {wanted} candidate poses have a relative margin >= {margin} on every constraint after {attempts} attempts (the largest margin seen was {best:.4}); lower `margin` or `max_angle`, or ask for fewer `candidates`")]
    TooFewCandidates {
        found: usize,
        wanted: usize,
        attempts: usize,
        margin: f64,
        best: f64,
    },
    /// K is too small to identify the free parameters.
    #[error("`count` {count} is too small for {parameters} free parameters: each pose gives 6 equations, so at least {needed} poses are needed (6K >= {parameters})")]
    CountTooSmall {
        count: usize,
        parameters: usize,
        needed: usize,
    },
    /// K is larger than the candidate set.
    #[error("`count` {count} is larger than the {candidates} candidates; raise `candidates` to at least {count}")]
    CountTooLarge { count: usize, candidates: usize },
    /// The relaxation is too large or failed.
    #[error("convex relaxation: {0}")]
    Relaxation(String),
    /// clarabel ended the relaxation with a status it does not accept.
    #[error("convex relaxation: clarabel stopped with status {status} after {iterations} iterations (residuals {:.2e}, {:.2e}); no selection from it", residuals[0], residuals[1])]
    Solver {
        /// clarabel's status.
        status: ConeStatus,
        /// Interior-point iterations.
        iterations: u32,
        /// Primal and dual residuals.
        residuals: [f64; 2],
    },
    /// A model computation failed.
    #[error(transparent)]
    Model(#[from] ModelError),
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Random 6×m blocks (deterministic).
    fn blocks(n: usize, m: usize) -> Vec<DMatrix<f64>> {
        let mut rng = draw_rng(42, 0);
        (0..n)
            .map(|_| DMatrix::from_fn(6, m, |_, _| rng.random_range(-1.0..1.0)))
            .collect()
    }

    #[test]
    fn rank_updates_equal_direct_evaluation() {
        let b = blocks(30, 10);
        let ht: Vec<DMatrix<f64>> = b.iter().map(|x| x.transpose()).collect();
        let set: Vec<usize> = (0..5).collect();
        for crit in [Criterion::D, Criterion::A, Criterion::E, Criterion::O4] {
            let st = State::new(&b, &ht, information(&b, &set), crit).unwrap();
            let direct = |s: &[usize]| {
                let c = criteria(&information(&b, s), 1);
                match crit {
                    Criterion::D | Criterion::O1 => c.d,
                    c2 => c.get(c2),
                }
            };
            assert!((st.merit() - direct(&set)).abs() < 1e-9 * direct(&set).abs());
            // add 7, remove 2
            let mut plus = set.clone();
            plus.push(7);
            let v = st.merit_after(7, 1.0);
            assert!((v - direct(&plus)).abs() < 1e-9 * v.abs(), "{crit:?} add");
            let minus: Vec<usize> = set.iter().copied().filter(|&x| x != 2).collect();
            let v = st.merit_after(2, -1.0);
            assert!(
                (v - direct(&minus)).abs() < 1e-8 * v.abs(),
                "{crit:?} remove"
            );
            // the best swap is the brute-force best swap
            let mut in_set = vec![false; 30];
            for &i in &set {
                in_set[i] = true;
            }
            let mut best = (0, 0, f64::NEG_INFINITY);
            for &j in &set {
                for (i, &used) in in_set.iter().enumerate() {
                    if used {
                        continue;
                    }
                    let s: Vec<usize> =
                        set.iter().copied().filter(|&x| x != j).chain([i]).collect();
                    let v = direct(&s);
                    if v > best.2 {
                        best = (j, i, v);
                    }
                }
            }
            let got = st.best_swap(&set, &in_set, f64::MIN, 30).unwrap();
            assert!(
                (got.2 - best.2).abs() < 1e-8 * best.2.abs(),
                "{crit:?}: {got:?} vs {best:?}"
            );
        }
    }
}
