//! Observability of a parameter set from a pose set (chapter 7, item 3):
//! the singular values of the scaled identification Jacobian (faer SVD),
//! its numerical rank, the classical observability indices, the parameter
//! combinations the data cannot determine (named null space) and a base set
//! of identifiable parameters (faer column-pivoted QR).
//!
//! The Jacobian analysed is `J·S`, the identification Jacobian of eq. (5.12)
//! with column `c` multiplied by the scale `s_c` of its parameter, so the
//! unknowns are `z = u/s` (dimensionless: one unit is one tolerance or one
//! default scale) and the numbers below do not depend on the length unit.
//! Rows are those of the identification residual (pose residual rows
//! `(δp, L·δr)`, see [`super::identify`]).
//!
//! Indices, for `m` parameters, `s` poses and singular values
//! `σ_1 ≥ … ≥ σ_m` (`σ_i = 0` for `i > rows`):
//! - **O1** (Borm–Menq): `(σ_1·σ_2·…·σ_m)^{1/m} / √s`, the geometric mean of
//!   the singular values per pose; larger is better.
//! - **O2**: `σ_m/σ_1`, the inverse condition number (0 when rank-deficient).
//! - **O3**: `σ_m`, the minimum singular value: the worst-determined
//!   direction's sensitivity.
//! - **O4** (noise amplification index): `σ_m²/σ_1`.
//! - **O5**: `1/Σ_i 1/σ_i` (0 when any `σ_i` is 0).
//!
//! Rank: the number of `σ_i > threshold = rank_tolerance·σ_1` (relative,
//! default 1e-9: round-off singular values are about 1e-16·σ_1, the smallest
//! physically meaningful ones of these problems about 1e-4·σ_1). Singular
//! values at or below the threshold are reported as exactly 0 (they are
//! round-off, whose digits change between builds), so O3 of a
//! rank-deficient set is 0, not 6e-20.
//!
//! The noise-aware part (expected standard errors, effective rank, per-pose
//! contributions) is [`super::precision`].

use super::CalibrationError;
use faer::MatRef;
use nalgebra::DMatrix;
use serde::Serialize;

/// Settings of the analysis (plain data with [`Default`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObservabilityOptions {
    /// Relative rank threshold: `σ_i` counts if `σ_i > rank_tolerance·σ_1`.
    pub rank_tolerance: f64,
    /// Null-space coefficients below this magnitude are left out of the
    /// named combinations.
    pub coefficient_cutoff: f64,
}

impl Default for ObservabilityOptions {
    fn default() -> Self {
        ObservabilityOptions {
            rank_tolerance: 1e-9,
            coefficient_cutoff: 1e-6,
        }
    }
}

impl ObservabilityOptions {
    /// Check the settings.
    pub fn validate(&self) -> Result<(), CalibrationError> {
        if !(self.rank_tolerance > 0.0 && self.rank_tolerance < 1.0) {
            return Err(CalibrationError::InvalidOption {
                field: "rank_tolerance",
                message: format!(
                    "must be in (0, 1), got {}",
                    crate::input::show(self.rank_tolerance)
                ),
            });
        }
        if !(self.coefficient_cutoff >= 0.0 && self.coefficient_cutoff < 1.0) {
            return Err(CalibrationError::InvalidOption {
                field: "coefficient_cutoff",
                message: format!(
                    "must be in [0, 1), got {}",
                    crate::input::show(self.coefficient_cutoff)
                ),
            });
        }
        Ok(())
    }
}

/// The observability indices O1–O5 (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[allow(non_snake_case)]
pub struct Indices {
    pub O1: f64,
    pub O2: f64,
    pub O3: f64,
    pub O4: f64,
    pub O5: f64,
}

impl Indices {
    /// O1–O5 of the module docs from the singular values `sv` of `poses`
    /// poses, largest first, those at or below the rank threshold already
    /// set to 0; `full` when every one is above it. A rank-deficient set has
    /// O1 = O2 = O4 = O5 = 0 and O3 = `σ_m` (0). The one computation of the
    /// indices: [`analyse`] and the pose selection's criteria
    /// ([`super::select::criteria`]) both use it.
    pub fn from_singular_values(sv: &[f64], poses: usize, full: bool) -> Indices {
        let m = sv.len();
        let s1 = sv.first().copied().unwrap_or(0.0);
        let smin = sv.last().copied().unwrap_or(0.0);
        if full {
            let o1 = (sv.iter().map(|s| s.ln()).sum::<f64>() / m as f64).exp()
                / (poses.max(1) as f64).sqrt();
            Indices {
                O1: o1,
                O2: smin / s1,
                O3: smin,
                O4: smin * smin / s1,
                O5: 1.0 / sv.iter().map(|s| 1.0 / s).sum::<f64>(),
            }
        } else {
            Indices {
                O1: 0.0,
                O2: 0.0,
                O3: smin,
                O4: 0.0,
                O5: 0.0,
            }
        }
    }
}

/// One unidentifiable combination: a null-space vector of `J·S` with its
/// pivot coefficient 1 ([`canonical_basis`]), as (parameter name,
/// coefficient) pairs, pivot first, then largest first. Moving the scaled
/// parameters `z` along it changes no residual to first order.
pub type Combination = Vec<(String, f64)>;

/// The result of [`analyse`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Observability {
    /// Parameter names, in column order.
    pub names: Vec<String>,
    /// Rows of the Jacobian.
    pub rows: usize,
    /// Number of poses.
    pub poses: usize,
    /// All `m` singular values, descending (zeros appended when rows < m).
    pub singular_values: Vec<f64>,
    /// Absolute rank threshold `rank_tolerance·σ_1`.
    pub threshold: f64,
    /// Numerical rank.
    pub rank: usize,
    /// `σ_1/σ_m`; `None` when rank-deficient (infinite).
    pub condition_number: Option<f64>,
    /// `σ_1/σ_rank`: the condition number of the identifiable part.
    pub condition_number_determined: Option<f64>,
    /// O1–O5.
    pub indices: Indices,
    /// The null space, one named combination per missing rank: the
    /// canonical basis of [`canonical_basis`] (reduced echelon form, each
    /// combination led by its pivot parameter with coefficient 1, which
    /// appears in no other), so it depends on the subspace only.
    pub null_space: Vec<Combination>,
    /// A base set: `rank` parameters whose columns are independent, chosen
    /// by column-pivoted QR (`J·S·Pᵀ = Q·R`, the first `rank` of `P`).
    pub base_set: Vec<String>,
    /// Indices (columns) of the base set.
    pub base_columns: Vec<usize>,
    /// The null-space basis (canonical, pivot 1) as dense coefficient
    /// vectors, one entry per column.
    #[serde(skip)]
    pub null_vectors: Vec<Vec<f64>>,
}

impl Observability {
    /// Whether every parameter is determined.
    pub fn full_rank(&self) -> bool {
        self.rank == self.names.len()
    }

    /// Parameters that appear in some null-space combination (not
    /// individually determined).
    pub fn undetermined(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for c in &self.null_space {
            for (n, _) in c {
                if !out.contains(n) {
                    out.push(n.clone());
                }
            }
        }
        out
    }

    /// A combination as text, `0.71·leg2.d1 − 0.71·leg2.off`.
    pub fn combination_text(c: &Combination) -> String {
        let mut s = String::new();
        for (k, (n, v)) in c.iter().enumerate() {
            let sign = if *v < 0.0 { "−" } else { "+" };
            if k == 0 {
                if *v < 0.0 {
                    s.push('−');
                }
            } else {
                s.push_str(&format!(" {sign} "));
            }
            s.push_str(&format!("{:.3}·{n}", v.abs()));
        }
        s
    }
}

/// A faer view of a nalgebra matrix (both column-major and contiguous: no
/// copy).
fn as_faer(j: &DMatrix<f64>) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice(j.as_slice(), j.nrows(), j.ncols())
}

/// Singular values (descending, `min(n, m)` of them) and the right singular
/// vectors as the columns of an `m × m` matrix (all of them, so the null
/// space is included also when `n < m`).
pub fn svd(j: &DMatrix<f64>) -> Result<(Vec<f64>, DMatrix<f64>), CalibrationError> {
    let (n, m) = (j.nrows(), j.ncols());
    if n == 0 || m == 0 {
        return Err(CalibrationError::BadInput("empty Jacobian".into()));
    }
    if j.iter().any(|v| !v.is_finite()) {
        return Err(CalibrationError::BadInput(
            "the identification Jacobian has non-finite entries".into(),
        ));
    }
    let a = as_faer(j);
    let s = if n >= m { a.thin_svd() } else { a.svd() }
        .map_err(|e| CalibrationError::Linear(format!("SVD did not converge: {e:?}")))?;
    let sv = s.S().column_vector();
    let v = s.V();
    let k = sv.nrows();
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| {
        sv[b]
            .partial_cmp(&sv[a])
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let values: Vec<f64> = order.iter().map(|&i| sv[i].abs()).collect();
    let mut vm = DMatrix::zeros(m, v.ncols());
    for (c, &i) in order.iter().enumerate() {
        for r in 0..m {
            vm[(r, c)] = v[(r, i)];
        }
    }
    for c in k..v.ncols() {
        for r in 0..m {
            vm[(r, c)] = v[(r, c)];
        }
    }
    Ok((values, vm))
}

/// The column order of the column-pivoted QR `J·Pᵀ = Q·R` (faer): the
/// first columns are the best-conditioned independent ones.
pub fn pivot_order(j: &DMatrix<f64>) -> Vec<usize> {
    let qr = as_faer(j).col_piv_qr();
    let (fwd, _) = qr.P().arrays();
    fwd.to_vec()
}

/// Analyse the scaled identification Jacobian `j` (rows × m, columns named
/// by `names`) of `poses` poses.
pub fn analyse(
    j: &DMatrix<f64>,
    names: &[String],
    poses: usize,
    options: &ObservabilityOptions,
) -> Result<Observability, CalibrationError> {
    options.validate()?;
    let m = j.ncols();
    if names.len() != m {
        return Err(CalibrationError::BadInput(format!(
            "{} names for {m} columns",
            names.len()
        )));
    }
    let (sv, v) = svd(j)?;
    analyse_with_svd(j, names, poses, options, sv, &v)
}

/// [`analyse`] with the SVD of `j` already computed (as [`svd`] returns
/// it: singular values descending, right singular vectors as the columns
/// of an `m × m` matrix): identification analyses its final Jacobian with
/// the one SVD it also takes the step, leverages and covariance from.
pub fn analyse_with_svd(
    j: &DMatrix<f64>,
    names: &[String],
    poses: usize,
    options: &ObservabilityOptions,
    mut sv: Vec<f64>,
    v: &DMatrix<f64>,
) -> Result<Observability, CalibrationError> {
    options.validate()?;
    let m = j.ncols();
    if names.len() != m || v.nrows() != m || v.ncols() != m || sv.is_empty() || sv.len() > m {
        return Err(CalibrationError::BadInput(format!(
            "{} names, a {}×{} V and {} singular values for {m} columns",
            names.len(),
            v.nrows(),
            v.ncols(),
            sv.len()
        )));
    }
    sv.resize(m, 0.0);
    let s1 = sv[0];
    let threshold = options.rank_tolerance * s1;
    let rank = sv.iter().filter(|&&s| s > threshold).count();
    // Below the threshold a singular value is round-off (its digits change
    // between builds and thread counts): it is 0 (issue 17, item 5).
    for s in sv.iter_mut().skip(rank) {
        *s = 0.0;
    }
    let smin = sv[m - 1];
    let full = rank == m && smin > 0.0;
    let indices = Indices::from_singular_values(&sv, poses, full);
    // Null space: columns rank.. of V, turned into reduced echelon form.
    let k = m - rank;
    let mut basis = DMatrix::zeros(k, m);
    for i in 0..k {
        for r in 0..m {
            basis[(i, r)] = v[(r, rank + i)];
        }
    }
    let vectors = canonical_basis(&basis);
    let null_space = combinations(&vectors, names, options.coefficient_cutoff);
    // Full rank: every column is in the base set (no pivoted QR needed).
    let base_columns: Vec<usize> = if rank == m {
        (0..m).collect()
    } else {
        let mut b: Vec<usize> = pivot_order(j).into_iter().take(rank).collect();
        b.sort_unstable();
        b
    };
    Ok(Observability {
        names: names.to_vec(),
        rows: j.nrows(),
        poses,
        singular_values: sv.clone(),
        threshold,
        rank,
        condition_number: full.then(|| s1 / smin),
        condition_number_determined: (rank > 0).then(|| s1 / sv[rank - 1]),
        indices,
        null_space,
        base_set: base_columns.iter().map(|&c| names[c].clone()).collect(),
        base_columns,
        null_vectors: vectors,
    })
}

/// The named combinations of canonical null vectors ([`canonical_basis`]):
/// coefficients of magnitude `cutoff` or more, pivot first, then by
/// magnitude (quantised to 1e-6), then by column.
pub fn combinations(vectors: &[Vec<f64>], names: &[String], cutoff: f64) -> Vec<Combination> {
    vectors
        .iter()
        .map(|vec| {
            // Pivot (coefficient 1) first, then by magnitude quantised to
            // 1e-6 (so round-off cannot swap near-equal entries), then by
            // column.
            let mut c: Vec<(usize, f64)> = vec
                .iter()
                .copied()
                .enumerate()
                .filter(|(_, x)| x.abs() >= cutoff)
                .collect();
            c.sort_by_key(|&(i, x)| (std::cmp::Reverse((x.abs() * 1e6).round() as u64), i));
            if let Some(at) = c.iter().position(|&(_, x)| x == 1.0) {
                let piv = c.remove(at);
                c.insert(0, piv);
            }
            c.into_iter().map(|(i, x)| (names[i].clone(), x)).collect()
        })
        .collect()
}

/// Entries of a canonical null vector (pivot 1) below this magnitude are
/// round-off of a null space computed at `σ ≈ 1e-16·σ_1` and are set to 0.
pub const CANONICAL_DROP: f64 = 1e-9;

/// Relative tolerance under which two pivot candidates count as tied (the
/// lower column index wins), so symmetric structures (every unidentifiable
/// parameter alone, all with leverage 1) pick the same pivots whatever the
/// round-off.
const PIVOT_TIE: f64 = 1e-6;

/// A canonical basis of the span of the rows of `b` (k × m, orthonormal
/// rows, as the right singular vectors of the null space): the same
/// subspace gives the same vectors whatever basis it came in, so the
/// listed combinations do not depend on round-off.
///
/// Pivots are chosen from the orthogonal projector `P = bᵀb`, which
/// depends on the subspace only: greedy pivoted Cholesky of `P` (largest
/// remaining diagonal — the column's leverage not explained by the pivots
/// already chosen — ties within [`PIVOT_TIE`] to the lowest column). With
/// the pivot set `S`, the basis is the reduced row echelon form
/// `V = N·N_S⁻¹` (`N = bᵀ`): vector `i` has 1 at pivot `S_i` and 0 at the
/// other pivots, entries below [`CANONICAL_DROP`] dropped. Vectors are in
/// increasing pivot column.
pub fn canonical_basis(b: &DMatrix<f64>) -> Vec<Vec<f64>> {
    let (k, m) = (b.nrows(), b.ncols());
    if k == 0 {
        return Vec::new();
    }
    let mut p = b.transpose() * b;
    let mut pivots: Vec<usize> = Vec::with_capacity(k);
    for _ in 0..k {
        let best = (0..m)
            .filter(|c| !pivots.contains(c))
            .map(|c| p[(c, c)])
            .fold(0.0f64, f64::max);
        if best <= 1e-12 {
            break;
        }
        let Some(c) =
            (0..m).find(|&c| !pivots.contains(&c) && p[(c, c)] >= best * (1.0 - PIVOT_TIE))
        else {
            break;
        };
        let col = p.column(c).into_owned();
        let d = col[c];
        p -= &col * col.transpose() / d;
        pivots.push(c);
    }
    let kk = pivots.len();
    // N_S: rows S of N = bᵀ (kk × k); V = N·N_S⁺ (least squares when the
    // projector found fewer than k pivots, which round-off alone can cause).
    let n = b.transpose();
    let ns = DMatrix::from_fn(kk, k, |r, c| n[(pivots[r], c)]);
    let Some(inv) = ns.clone().pseudo_inverse(1e-12).ok() else {
        return Vec::new();
    };
    let v = &n * inv; // m × kk
    let mut order: Vec<usize> = (0..kk).collect();
    order.sort_by_key(|&i| pivots[i]);
    order
        .into_iter()
        .map(|i| {
            (0..m)
                .map(|r| {
                    if let Some(j) = pivots.iter().position(|&q| q == r) {
                        if j == i {
                            1.0
                        } else {
                            0.0
                        }
                    } else if v[(r, i)].abs() < CANONICAL_DROP {
                        0.0
                    } else {
                        v[(r, i)]
                    }
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dependent_columns_are_named_and_left_out_of_the_base_set() {
        // Column 2 = column 0 + column 1 (scaled), column 3 independent.
        let j = DMatrix::from_row_slice(
            4,
            4,
            &[
                1.0, 0.0, 1.0, 0.0, //
                0.0, 2.0, 2.0, 0.0, //
                1.0, 1.0, 2.0, 1.0, //
                0.0, 0.0, 0.0, 3.0,
            ],
        );
        let names: Vec<String> = ["a", "b", "c", "d"].map(String::from).to_vec();
        let o = analyse(&j, &names, 1, &Default::default()).unwrap();
        assert_eq!(o.rank, 3);
        assert_eq!(o.condition_number, None);
        assert_eq!(o.null_space.len(), 1);
        // Null vector ∝ (1, 1, −1, 0).
        let v = &o.null_vectors[0];
        let r = (j.clone() * nalgebra::DVector::from_column_slice(v)).norm();
        assert!(r < 1e-12, "{r}");
        // canonical: pivot a (all three tie in leverage, lowest column wins) at 1
        for (x, y) in v.iter().zip([1.0, 1.0, -1.0, 0.0]) {
            assert!((x - y).abs() < 1e-12, "{v:?}");
        }
        assert_eq!(o.null_space[0].len(), 3);
        assert_eq!(o.base_set.len(), 3);
        assert!(o.base_set.contains(&"d".to_string()));
        // Singular values descending and matching nalgebra's.
        let mut s: Vec<f64> = j.singular_values().iter().copied().collect();
        s.sort_by(|a, b| b.partial_cmp(a).unwrap());
        for (a, b) in s.iter().zip(&o.singular_values) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn indices_of_a_diagonal_matrix() {
        let j = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![4.0, 2.0, 1.0]));
        let names: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
        let o = analyse(&j, &names, 4, &Default::default()).unwrap();
        assert_eq!(o.rank, 3);
        assert!((o.indices.O1 - 2.0 / 2.0).abs() < 1e-12); // (8)^(1/3)/√4
        assert!((o.indices.O2 - 0.25).abs() < 1e-15);
        assert!((o.indices.O3 - 1.0).abs() < 1e-15);
        assert!((o.indices.O4 - 0.25).abs() < 1e-15);
        assert!((o.indices.O5 - 1.0 / 1.75).abs() < 1e-15);
        assert_eq!(o.condition_number, Some(4.0));
        // A wide matrix: the null space comes from the full SVD.
        let w = DMatrix::from_row_slice(1, 3, &[1.0, 1.0, 0.0]);
        let o = analyse(&w, &names, 1, &Default::default()).unwrap();
        assert_eq!((o.rank, o.null_space.len()), (1, 2));
    }

    #[test]
    fn the_listing_depends_on_the_subspace_not_on_its_basis() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let m = 14;
        let names: Vec<String> = (0..m).map(|i| format!("p{i}")).collect();
        // A null space with two lone parameters (tied leverage 1, as the
        // report's unidentifiable angles) and two mixed combinations.
        let mut raw = DMatrix::zeros(m, 4);
        raw[(3, 0)] = 1.0;
        raw[(9, 1)] = 1.0;
        for r in [0, 1, 5, 6, 11] {
            raw[(r, 2)] = rng.random_range(-1.0..1.0);
            raw[(r, 3)] = rng.random_range(-1.0..1.0);
        }
        let n = raw.qr().q(); // m × 4, orthonormal columns
        let listing = |basis: &DMatrix<f64>| {
            let v = canonical_basis(&basis.transpose());
            (v.clone(), combinations(&v, &names, 1e-6))
        };
        let (v0, c0) = listing(&n);
        assert_eq!(v0.len(), 4);
        // canonical vectors lie in the subspace: (I − NNᵀ)v = 0
        for v in &v0 {
            let x = nalgebra::DVector::from_column_slice(v);
            assert!((&x - &n * (n.transpose() * &x)).norm() < 1e-12);
        }
        assert_eq!(c0[0][0], ("p0".to_string(), 1.0));
        assert!(c0.iter().any(|c| c == &vec![("p3".to_string(), 1.0)]));
        assert!(c0.iter().any(|c| c == &vec![("p9".to_string(), 1.0)]));
        for trial in 0..5 {
            let g = DMatrix::from_fn(4, 4, |_, _| rng.random_range(-1.0..1.0));
            let q = g.qr().q();
            let (v1, c1) = listing(&(&n * &q));
            for (a, b) in v0.iter().zip(&v1) {
                for (x, y) in a.iter().zip(b) {
                    assert!((x - y).abs() < 1e-10, "trial {trial}: {x} vs {y}");
                }
            }
            let t0: Vec<String> = c0.iter().map(Observability::combination_text).collect();
            let t1: Vec<String> = c1.iter().map(Observability::combination_text).collect();
            assert_eq!(t0, t1, "trial {trial}");
        }
    }
}
