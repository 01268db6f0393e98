//! The clarabel relaxations (A-optimal through its dual cone program,
//! D-optimal through Sagnol–Harman's exponential cones), rounded and polished
//! by exchange; see the module doc of `select`.

#[allow(unused_imports)]
use super::*;
use crate::solve::cone::{
    self, Cone, ConeError, ConeSettings, ConeSolution, ConeStatus, StatusPolicy, Triplets,
};
use clarabel::algebra::CscMatrix;

/// The relaxation's error from the cone helper's (the message names the
/// status, iterations and residuals of a rejected solve).
fn relax_error(e: ConeError) -> SelectError {
    match e {
        ConeError::Rejected {
            status,
            iterations,
            residuals,
        } => SelectError::Solver {
            status,
            iterations,
            residuals,
        },
        ConeError::Setup(m) => SelectError::Relaxation(format!("setup: {m}")),
        other => SelectError::Relaxation(other.to_string()),
    }
}

/// Solve a relaxation's cone program (`P = 0`) and apply `policy`.
fn solve_relaxation(
    nvar: usize,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[Cone<f64>],
    max_iter: u32,
    policy: StatusPolicy,
) -> Result<ConeSolution, SelectError> {
    let p = Triplets::new(nvar, nvar)
        .upper_triangle()
        .map_err(relax_error)?;
    let sol = cone::solve(&p, q, a, b, cones, &ConeSettings::with_max_iter(max_iter))
        .map_err(relax_error)?;
    sol.accept(policy).map_err(relax_error)?;
    Ok(sol)
}

/// The outcome of the convex relaxation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Relaxation {
    /// The candidates the relaxation ran on (indices into the candidates).
    pub pool: Vec<usize>,
    /// Optimal weights on `pool` (`w ≥ 0`, `Σw = 1`).
    pub weights: Vec<f64>,
    /// clarabel's status: `Solved`, or for the D-optimal relaxation also
    /// `AlmostSolved` (reduced accuracy; see `residuals` and `gap`).
    pub status: ConeStatus,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Upper bound on the A criterion of any K distinct poses of `pool`:
    /// `−(tr U*)²/K` from the dual solution.
    pub bound: f64,
    /// `−tr M(w)⁻¹/K` at the recovered weights (the primal value).
    pub primal: f64,
    /// Relative duality gap `|primal − bound|/|bound|` (the KKT check).
    pub gap: f64,
    /// Primal and dual residuals reported by clarabel.
    pub residuals: [f64; 2],
}

/// Convex relaxation of the A-optimal design on the first candidates
/// (module docs: the dual SOCP in `U`, clarabel, `verbose = false`). Fails
/// if the cone matrix would exceed `options.relax_nonzeros` nonzeros for
/// `K` candidates, or if clarabel's status is not `Solved`.
pub fn relax_a_optimal(
    blocks: &[DMatrix<f64>],
    options: &SelectOptions,
) -> Result<Relaxation, SelectError> {
    let m = blocks.first().map(|b| b.ncols()).unwrap_or(0);
    options.validate(blocks.len(), m)?;
    let per = 6 * m * m;
    let cap = options.relax_nonzeros / per.max(1);
    let np = blocks.len().min(cap);
    if np < options.count {
        return Err(SelectError::Relaxation(format!(
            "{m} parameters need {per} nonzeros per candidate; the limit of {} nonzeros allows {cap} candidates, fewer than `count` {}",
            options.relax_nonzeros, options.count
        )));
    }
    let pool: Vec<usize> = (0..np).collect();
    let rows_per = 6 * m + 1;
    let nrows = np * rows_per;
    let nvar = m * m;
    // A: column (c·m + r) of U[r, c]; rows of cone i: base, then entry
    // (k, c) of H_i U at base + 1 + c·6 + k, coefficient −H_i[k, r]
    // (s = b − A x = H_i U).
    let mut colptr = Vec::with_capacity(nvar + 1);
    let mut rowval = Vec::with_capacity(np * per);
    let mut nzval = Vec::with_capacity(np * per);
    colptr.push(0);
    for c in 0..m {
        for r in 0..m {
            for (i, &ci) in pool.iter().enumerate() {
                let h = &blocks[ci];
                for k in 0..6 {
                    let v = h[(k, r)];
                    if v != 0.0 {
                        rowval.push(i * rows_per + 1 + c * 6 + k);
                        nzval.push(-v);
                    }
                }
            }
            colptr.push(rowval.len());
        }
    }
    // built column by column directly (rows ascending within a column):
    // already compressed, no triplet sort of the ~6m² nonzeros per candidate
    let a = CscMatrix::new(nrows, nvar, colptr, rowval, nzval);
    let mut q = vec![0.0; nvar];
    for k in 0..m {
        q[k * m + k] = -1.0;
    }
    let mut b = vec![0.0; nrows];
    for i in 0..np {
        b[i * rows_per] = 1.0;
    }
    let cones: Vec<Cone<f64>> = (0..np).map(|_| Cone::SecondOrderConeT(rows_per)).collect();
    // the A-optimal dual SOCP solves to full accuracy: only `Solved`
    let sol = solve_relaxation(nvar, &q, &a, &b, &cones, 200, StatusPolicy::SolvedOnly)?;
    let tr_u: f64 = (0..m).map(|k| sol.x[k * m + k]).sum();
    let z0: Vec<f64> = (0..np).map(|i| sol.z[i * rows_per].max(0.0)).collect();
    let total: f64 = z0.iter().sum();
    if !(total > 0.0 && tr_u.is_finite() && tr_u > 0.0) {
        return Err(SelectError::Relaxation(format!(
            "degenerate solution (tr U = {tr_u:.3e}, Σz = {total:.3e})"
        )));
    }
    let weights: Vec<f64> = z0.iter().map(|z| z / total).collect();
    let mut info = DMatrix::zeros(m, m);
    for (i, &ci) in pool.iter().enumerate() {
        info.gemm_tr(weights[i], &blocks[ci], &blocks[ci], 1.0);
    }
    let kf = options.count as f64;
    let primal = match inverse_logdet(&info) {
        Some((inv, _)) => -inv.trace() / kf,
        None => f64::NEG_INFINITY,
    };
    let bound = -tr_u * tr_u / kf;
    let gap = ((primal - bound) / bound).abs();
    Ok(Relaxation {
        pool,
        weights,
        status: sol.status,
        iterations: sol.iterations,
        bound,
        primal,
        gap: if gap.is_finite() { gap } else { f64::MAX },
        residuals: sol.residuals(),
    })
}

/// Convex relaxation of the D-optimal design on the first candidates, as
/// the second-order-cone program of Sagnol and Harman (2015) with clarabel's
/// generalised power cone for the geometric mean:
/// `max τ` s.t. `Σ_i H_iᵀ Z_i = J` (J lower triangular), `‖Z_i e_j‖² ≤
/// T_ij w_i` (rotated cones `(T+w, T−w, 2z) ∈ SOC(8)`), `Σ_i T_ij ≤ J_jj`,
/// `Σ w = 1`, `w ≥ 0`, and `max Σ_j u_j` with `(u_j, 1, J_jj)` in the
/// exponential cone (`u_j ≤ ln J_jj`; the geometric mean through the
/// generalised power cone stalled in clarabel at m = 42); the optimum is
/// `Σ u* = log det M(w*)`.
/// Its matrix has the same `6m²` nonzeros per candidate as the A-optimal
/// relaxation (same size limit). Bound: `log det` of any K distinct poses
/// of the pool is at most `m ln K + Σ u*`.
///
/// Accuracy: on the FAU platform (m = 42, pools of 40–100 candidates,
/// several seeds) clarabel 0.11 ends this program with primal residual
/// 3e-7–1e-5, above its 1e-8 tolerance, i.e. status `AlmostSolved`,
/// whatever the candidate order, the pool size, equilibration or iterative
/// refinement (a row permutation of the blocks alone flips `Solved` to
/// `AlmostSolved`). Both statuses are returned, truthfully, with clarabel's
/// residuals and the independent KKT check `gap` (`log det M(w)` at the
/// recovered weights against `Σ u*`, measured 1e-4 relative when
/// `AlmostSolved`); any other status is an error.
pub fn relax_d_optimal(
    blocks: &[DMatrix<f64>],
    options: &SelectOptions,
) -> Result<Relaxation, SelectError> {
    let m = blocks.first().map(|b| b.ncols()).unwrap_or(0);
    options.validate(blocks.len(), m)?;
    let per = 6 * m * m;
    let cap = options.relax_nonzeros / per.max(1);
    let np = blocks.len().min(cap);
    if np < options.count {
        return Err(SelectError::Relaxation(format!(
            "{m} parameters need {per} nonzeros per candidate; the limit of {} nonzeros allows {cap} candidates, fewer than `count` {}",
            options.relax_nonzeros, options.count
        )));
    }
    let pool: Vec<usize> = (0..np).collect();
    // variables: w (np) | Z_i (6m each, Z_i[k, c] at 6m·i + 6c + k) | T (np·m, i·m + j) | J (m(m+1)/2) | τ
    let ow = 0;
    let oz = np;
    let ot = oz + np * 6 * m;
    let oj = ot + np * m;
    let jidx = |r: usize, c: usize| oj + r * (r + 1) / 2 + c; // r >= c
    let otau = oj + m * (m + 1) / 2; // u_1 … u_m
    let nvar = otau + m;
    let mut trip = Triplets::with_capacity(0, nvar, np * per + np * m * 10);
    let mut b: Vec<f64> = Vec::new();
    let mut cones: Vec<Cone<f64>> = Vec::new();
    let mut row = 0usize;
    // (a) Σ_i H_iᵀ Z_i − J = 0 (m² rows) and Σ w = 1
    for r in 0..m {
        for c in 0..m {
            for (i, &ci) in pool.iter().enumerate() {
                let h = &blocks[ci];
                for k in 0..6 {
                    let v = h[(k, r)];
                    if v != 0.0 {
                        trip.push(row, oz + 6 * m * i + 6 * c + k, v);
                    }
                }
            }
            if r >= c {
                trip.push(row, jidx(r, c), -1.0);
            }
            b.push(0.0);
            row += 1;
        }
    }
    for i in 0..np {
        trip.push(row, ow + i, 1.0);
    }
    b.push(1.0);
    row += 1;
    cones.push(Cone::ZeroConeT(m * m + 1));
    // (b) w ≥ 0 and J_jj − Σ_i T_ij ≥ 0 (s = b − Ax ≥ 0)
    for i in 0..np {
        trip.push(row, ow + i, -1.0);
        b.push(0.0);
        row += 1;
    }
    for j in 0..m {
        trip.push(row, jidx(j, j), -1.0);
        for i in 0..np {
            trip.push(row, ot + i * m + j, 1.0);
        }
        b.push(0.0);
        row += 1;
    }
    cones.push(Cone::NonnegativeConeT(np + m));
    // (c) rotated cones per (i, j): s = (T + w, T − w, 2 Z_i[:, j])
    for i in 0..np {
        for j in 0..m {
            let t = ot + i * m + j;
            trip.push(row, t, -1.0);
            trip.push(row, ow + i, -1.0);
            trip.push(row + 1, t, -1.0);
            trip.push(row + 1, ow + i, 1.0);
            for k in 0..6 {
                trip.push(row + 2 + k, oz + 6 * m * i + 6 * j + k, -2.0);
            }
            b.extend_from_slice(&[0.0; 8]);
            row += 8;
            cones.push(Cone::SecondOrderConeT(8));
        }
    }
    // (d) (u_j, 1, J_jj) in the exponential cone: u_j ≤ ln J_jj
    for j in 0..m {
        trip.push(row, otau + j, -1.0);
        trip.push(row + 2, jidx(j, j), -1.0);
        b.extend_from_slice(&[0.0, 1.0, 0.0]);
        row += 3;
        cones.push(Cone::ExponentialConeT());
    }
    trip.set_rows(row);
    let a = trip.to_csc().map_err(relax_error)?;
    let mut q = vec![0.0; nvar];
    for j in 0..m {
        q[otau + j] = -1.0;
    }
    // `AlmostSolved` is clarabel's reduced-accuracy optimum (feasibility
    // 1e-4, gap 5e-5 instead of 1e-8): the usual end of this cone program
    // (module docs), accepted and reported as such with its residuals.
    let sol = solve_relaxation(
        nvar,
        &q,
        &a,
        &b,
        &cones,
        300,
        StatusPolicy::AcceptAlmostSolved,
    )?;
    let logdet: f64 = (0..m).map(|j| sol.x[otau + j]).sum();
    let raw: Vec<f64> = (0..np).map(|i| sol.x[ow + i].max(0.0)).collect();
    let total: f64 = raw.iter().sum();
    if !(total > 0.0 && logdet.is_finite()) {
        return Err(SelectError::Relaxation(format!(
            "degenerate solution (Σ ln J_jj = {logdet:.3e}, Σw = {total:.3e})"
        )));
    }
    let weights: Vec<f64> = raw.iter().map(|w| w / total).collect();
    let mut info = DMatrix::zeros(m, m);
    for (i, &ci) in pool.iter().enumerate() {
        info.gemm_tr(weights[i], &blocks[ci], &blocks[ci], 1.0);
    }
    let mk = m as f64 * (options.count as f64).ln();
    let primal = match inverse_logdet(&info) {
        Some((_, ld)) => mk + ld,
        None => f64::NEG_INFINITY,
    };
    let bound = mk + logdet;
    let gap = ((primal - bound) / bound.abs().max(1.0)).abs();
    Ok(Relaxation {
        pool,
        weights,
        status: sol.status,
        iterations: sol.iterations,
        bound,
        primal,
        gap: if gap.is_finite() { gap } else { f64::MAX },
        residuals: sol.residuals(),
    })
}

/// Round a relaxation to K poses (the K largest weights) and polish by
/// exchange over all candidates. Returns the rounded set before polishing
/// and the polished selection.
pub fn round_and_polish(
    blocks: &[DMatrix<f64>],
    relaxation: &Relaxation,
    options: &SelectOptions,
) -> (Selection, Selection) {
    let mut order: Vec<usize> = (0..relaxation.pool.len()).collect();
    order.sort_by(|&a, &b| {
        relaxation.weights[b]
            .total_cmp(&relaxation.weights[a])
            .then(a.cmp(&b))
    });
    let mut start: Vec<usize> = order
        .iter()
        .take(options.count)
        .map(|&k| relaxation.pool[k])
        .collect();
    start.sort_unstable();
    let rounded = exchange_from(
        blocks,
        &start,
        &SelectOptions {
            max_exchanges: 0,
            ..*options
        },
    );
    let polished = exchange_from(blocks, &start, options);
    (rounded, polished)
}
