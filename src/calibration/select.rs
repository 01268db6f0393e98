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

use crate::constraints::check;
use crate::model::{KinematicModel, ModelError};
use crate::platform::Platform;
use crate::pose::Pose;
use crate::progress::Progress;
use crate::tolerance::draw_rng;
use crate::workspace::line::LegFrame;
use nalgebra::{DMatrix, DVector, Matrix6};
use rand::seq::index::sample;
use rand::Rng;
use rayon::prelude::*;
use serde::Serialize;

/// Largest number of candidates.
pub const MAX_CANDIDATES: usize = 100_000;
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
    #[error("only {found} of {wanted} candidate poses have a relative margin >= {margin} on every constraint after {attempts} attempts (the largest margin seen was {best:.4}); lower --margin or --max-angle, or ask for fewer --candidates")]
    TooFewCandidates {
        found: usize,
        wanted: usize,
        attempts: usize,
        margin: f64,
        best: f64,
    },
    /// K is too small to identify the free parameters.
    #[error("--count {count} is too small for {parameters} free parameters: each pose gives 6 equations, so at least {needed} poses are needed (6K >= {parameters})")]
    CountTooSmall {
        count: usize,
        parameters: usize,
        needed: usize,
    },
    /// K is larger than the candidate set.
    #[error("--count {count} is larger than the {candidates} candidates; raise --candidates to at least {count}")]
    CountTooLarge { count: usize, candidates: usize },
    /// The relaxation is too large or failed.
    #[error("convex relaxation: {0}")]
    Relaxation(String),
    /// A model computation failed.
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// Orientation and margin limits of the candidate poses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CandidateOptions {
    /// Number of candidates N.
    pub count: usize,
    /// Smallest relative margin on every constraint ([`check`]'s `relative`).
    pub margin: f64,
    /// Largest |roll|, |pitch|, |yaw| (radians); drawn uniformly within.
    pub max_angle: f64,
    /// Seed of the draws.
    pub seed: u64,
    /// Largest number of poses drawn before giving up.
    pub max_attempts: usize,
}

impl Default for CandidateOptions {
    fn default() -> Self {
        CandidateOptions {
            count: 2000,
            margin: 0.05,
            max_angle: 10f64.to_radians(),
            seed: 1,
            max_attempts: 2_000_000,
        }
    }
}

impl CandidateOptions {
    /// Check ranges.
    pub fn validate(&self) -> Result<(), SelectError> {
        let bad = |s: String| Err(SelectError::BadOption(s));
        if self.count == 0 || self.count > MAX_CANDIDATES {
            return bad(format!(
                "--candidates must be in 1..={MAX_CANDIDATES} (got {})",
                self.count
            ));
        }
        if !(self.margin.is_finite() && (0.0..1.0).contains(&self.margin)) {
            return bad(format!(
                "--margin is a relative margin in [0, 1) (got {})",
                self.margin
            ));
        }
        if !(self.max_angle.is_finite() && (0.0..=(60f64).to_radians()).contains(&self.max_angle)) {
            return bad(format!(
                "--max-angle must be in [0, 60] degrees (got {})",
                self.max_angle.to_degrees()
            ));
        }
        if self.max_attempts == 0 || self.max_attempts > 100_000_000 {
            return bad("max_attempts must be in 1..=100000000".into());
        }
        Ok(())
    }
}

/// One candidate pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// The pose.
    pub pose: Pose,
    /// Its smallest relative margin over all constraints.
    pub margin: f64,
}

/// Sampled candidates.
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateSet {
    /// The candidates, in draw order.
    pub candidates: Vec<Candidate>,
    /// How many poses were drawn.
    pub attempts: usize,
}

/// Draw `k`: orientation uniform in the box `±max_angle`, position uniform
/// in the bounding box of that orientation's workspace
/// ([`LegFrame::bounding_box`]); `None` when the box is empty.
fn draw(platform: &Platform, opts: &CandidateOptions, k: u64) -> Option<Pose> {
    let mut rng = draw_rng(opts.seed, k);
    let a = opts.max_angle;
    let mut ang = || {
        if a > 0.0 {
            rng.random_range(-a..=a)
        } else {
            0.0
        }
    };
    let (roll, pitch, yaw) = (ang(), ang(), ang());
    let pose0 = Pose::from_rpy(0.0, 0.0, 0.0, roll, pitch, yaw);
    let (lo, hi) = LegFrame::new(platform, &pose0.rotation).bounding_box()?;
    let mut rng = draw_rng(opts.seed ^ 0x5e1e_c7ed, k);
    let p = nalgebra::Vector3::from_fn(|i, _| rng.random_range(lo[i]..hi[i]));
    Some(Pose::new(p, pose0.rotation))
}

/// Sample `opts.count` candidate poses inside the workspace, each with a
/// relative margin ≥ `opts.margin` on every constraint. Deterministic for a
/// seed (draws are numbered; blocks are drawn in parallel and kept in draw
/// order). Fails with [`SelectError::TooFewCandidates`] after
/// `opts.max_attempts` draws.
pub fn sample_candidates(
    platform: &Platform,
    opts: &CandidateOptions,
    progress: &dyn Progress,
) -> Result<CandidateSet, SelectError> {
    opts.validate()?;
    progress.set_total(opts.count as u64);
    let mut out = Vec::with_capacity(opts.count);
    let mut attempts = 0usize;
    let mut best = f64::NEG_INFINITY;
    const BLOCK: usize = 4096;
    while out.len() < opts.count && attempts < opts.max_attempts {
        let n = BLOCK.min(opts.max_attempts - attempts);
        let block: Vec<(Option<Candidate>, f64)> = (attempts..attempts + n)
            .into_par_iter()
            .map(|k| match draw(platform, opts, k as u64) {
                None => (None, f64::NEG_INFINITY),
                Some(pose) => {
                    let m = check(platform, &pose).binding.relative;
                    if m >= opts.margin {
                        (Some(Candidate { pose, margin: m }), m)
                    } else {
                        (None, m)
                    }
                }
            })
            .collect();
        for (k, (c, m)) in block.into_iter().enumerate() {
            best = best.max(m);
            if let Some(c) = c {
                if out.len() < opts.count {
                    out.push(c);
                    progress.advance(1);
                    if out.len() == opts.count {
                        attempts += k + 1;
                        return Ok(CandidateSet {
                            candidates: out,
                            attempts,
                        });
                    }
                }
            }
        }
        attempts += n;
    }
    if out.len() < opts.count {
        return Err(SelectError::TooFewCandidates {
            found: out.len(),
            wanted: opts.count,
            attempts,
            margin: opts.margin,
            best: if best.is_finite() { best } else { -1.0 },
        });
    }
    Ok(CandidateSet {
        candidates: out,
        attempts,
    })
}

/// The identification Jacobian `∂δx/∂u` (6×m, every parameter) at `pose`
/// (module docs): [`crate::model::sensitivity::pose_error_jacobian`], rows
/// `(δp, δr)`.
pub fn identification_jacobian<M: KinematicModel + ?Sized>(
    model: &M,
    pose: &Pose,
) -> Result<DMatrix<f64>, ModelError> {
    crate::model::sensitivity::pose_error_jacobian(model, pose, None, None)
}

/// Indices of the parameters named by `set` (the model's selection syntax:
/// comma-separated names or globs, a leading `-` removes;
/// [`KinematicModel::select_parameters`]); `None` means all.
pub fn free_parameters<M: KinematicModel + ?Sized>(
    model: &M,
    set: Option<&str>,
) -> Result<Vec<usize>, SelectError> {
    match set {
        None => Ok((0..model.parameter_count()).collect()),
        Some(set) => model
            .select_parameters(set)
            .map_err(|e| SelectError::BadOption(format!("--free: {e}"))),
    }
}

/// The scaled identification blocks `H_i` (6×m, free columns only) of the
/// candidates (module docs for the scaling), in parallel.
pub fn scaled_blocks<M: KinematicModel + ?Sized>(
    model: &M,
    poses: &[Pose],
    free: &[usize],
    length_scale: f64,
) -> Result<Vec<DMatrix<f64>>, SelectError> {
    if !(length_scale.is_finite() && length_scale > 0.0) {
        return Err(SelectError::BadOption(format!(
            "length scale must be positive (got {length_scale})"
        )));
    }
    let kinds = model.parameter_kinds();
    let angle: Vec<bool> = free
        .iter()
        .map(|&k| kinds[k] == crate::model::ParameterKind::Angle)
        .collect();
    poses
        .par_iter()
        .map(|p| {
            let j = identification_jacobian(model, p)?;
            let mut h = DMatrix::zeros(6, free.len());
            for (c, &k) in free.iter().enumerate() {
                let s = if angle[c] { 1.0 } else { length_scale };
                for r in 0..6 {
                    let row = if r < 3 { 1.0 / length_scale } else { 1.0 };
                    h[(r, c)] = j[(r, k)] * s * row;
                }
            }
            Ok(h)
        })
        .collect()
}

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

    fn is_eigen(self) -> bool {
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

/// Options of [`exchange`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SelectOptions {
    /// Number of poses K.
    pub count: usize,
    /// The criterion to maximise.
    pub criterion: Criterion,
    /// Largest number of accepted exchanges.
    pub max_exchanges: usize,
    /// Eigenvalue criteria: candidates evaluated exactly per step.
    pub eigen_screen: usize,
    /// Relaxation: largest number of nonzeros of the cone matrix.
    pub relax_nonzeros: usize,
}

impl Default for SelectOptions {
    fn default() -> Self {
        SelectOptions {
            count: 30,
            criterion: Criterion::D,
            max_exchanges: 1000,
            eigen_screen: 24,
            relax_nonzeros: 3_000_000,
        }
    }
}

impl SelectOptions {
    /// Check `count` against the candidates and the parameters.
    pub fn validate(&self, candidates: usize, parameters: usize) -> Result<(), SelectError> {
        if self.count == 0 || self.count > MAX_COUNT {
            return Err(SelectError::BadOption(format!(
                "--count must be in 1..={MAX_COUNT} (got {})",
                self.count
            )));
        }
        if parameters == 0 {
            return Err(SelectError::BadOption("no free parameters".into()));
        }
        let needed = parameters.div_ceil(6);
        if self.count < needed {
            return Err(SelectError::CountTooSmall {
                count: self.count,
                parameters,
                needed,
            });
        }
        if self.count > candidates {
            return Err(SelectError::CountTooLarge {
                count: self.count,
                candidates,
            });
        }
        if self.eigen_screen == 0 || self.max_exchanges > 1_000_000 {
            return Err(SelectError::BadOption(
                "eigen_screen must be >= 1 and max_exchanges <= 1000000".into(),
            ));
        }
        Ok(())
    }
}

/// How a selection ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SelectStatus {
    /// No single exchange improves the criterion (a local optimum).
    LocalOptimum,
    /// Stopped at `max_exchanges`.
    MaxExchanges,
    /// The chosen set cannot identify all free parameters.
    RankDeficient,
}

/// A selected pose set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Selection {
    /// Indices into the candidates, ascending.
    pub indices: Vec<usize>,
    /// The chosen criterion's value.
    pub value: f64,
    /// All criteria of the set.
    pub criteria: CriteriaValues,
    /// Accepted exchanges.
    pub exchanges: usize,
    /// How it ended.
    pub status: SelectStatus,
}

/// `M⁻¹` and `log det M` by Cholesky; `None` if `M` is not positive definite.
fn inverse_logdet(info: &DMatrix<f64>) -> Option<(DMatrix<f64>, f64)> {
    let ch = info.clone().cholesky()?;
    let ld = 2.0 * ch.l_dirty().diagonal().iter().map(|x| x.ln()).sum::<f64>();
    Some((ch.inverse(), ld))
}

/// The working state of the exchange.
struct State<'a> {
    blocks: &'a [DMatrix<f64>],
    /// `H_iᵀ` (m×6, contiguous columns for the dot products).
    ht: &'a [DMatrix<f64>],
    info: DMatrix<f64>,
    inv: DMatrix<f64>,
    logdet: f64,
    /// Smallest eigenpair of `info` (eigenvalue criteria).
    vmin: DVector<f64>,
    criterion: Criterion,
}

impl<'a> State<'a> {
    fn new(
        blocks: &'a [DMatrix<f64>],
        ht: &'a [DMatrix<f64>],
        info: DMatrix<f64>,
        criterion: Criterion,
    ) -> Option<Self> {
        let (inv, logdet) = inverse_logdet(&info)?;
        let m = info.nrows();
        let mut s = State {
            blocks,
            ht,
            info,
            inv,
            logdet,
            vmin: DVector::zeros(m),
            criterion,
        };
        s.refresh_eigen();
        Some(s)
    }

    fn refresh_eigen(&mut self) {
        if self.criterion.is_eigen() {
            let e = self.info.clone().symmetric_eigen();
            let k = e.eigenvalues.imin();
            self.vmin = e.eigenvectors.column(k).into_owned();
        }
    }

    /// The merit (the criterion at fixed K, O1 replaced by D) after adding
    /// (`sign = 1`) or removing (`sign = −1`) candidate `i`.
    fn merit_after(&self, i: usize, sign: f64) -> f64 {
        let h = &self.blocks[i];
        match self.criterion {
            Criterion::D | Criterion::O1 | Criterion::A => {
                let b = &self.inv * h.transpose(); // m×6
                let c: Matrix6<f64> = Matrix6::from_fn(|r, k| {
                    let v: f64 = h
                        .row(r)
                        .iter()
                        .zip(b.column(k).iter())
                        .map(|(x, y)| x * y)
                        .sum();
                    (if r == k { 1.0 } else { 0.0 }) + sign * v
                });
                let Some(ch) = c.cholesky() else {
                    return f64::NEG_INFINITY;
                };
                if self.criterion == Criterion::A {
                    // tr((M ± HᵀH)⁻¹) = tr M⁻¹ ∓ tr((I ± C)⁻¹ BᵀB)
                    let btb = Matrix6::from_fn(|r, k| b.column(r).dot(&b.column(k)));
                    let x = ch.solve(&btb);
                    -(self.inv.trace() - sign * x.trace())
                } else {
                    let ld = 2.0 * ch.l().diagonal().iter().map(|x| x.ln()).sum::<f64>();
                    self.logdet + ld
                }
            }
            _ => {
                let mut m = self.info.clone();
                m.gemm_tr(sign, h, h, 1.0);
                let c = criteria(&m, 1);
                c.get(self.criterion)
            }
        }
    }

    /// First-order gain of an eigenvalue criterion: `‖H v_min‖²`.
    fn screen(&self, i: usize) -> f64 {
        (&self.blocks[i] * &self.vmin).norm_squared()
    }

    /// The best single swap (member `j` out, outsider `i` in) by the merit,
    /// if it improves on `current`: Fedorov's exchange, used when a DETMAX
    /// excursion stalls. D/O1/A by a rank-12 update: with `G = [H_i; H_j]`,
    /// `Δ = diag(I, −I)`, `K = G M⁻¹ Gᵀ`, `Q = G M⁻² Gᵀ`:
    /// `det M' = det M · det(Δ + K)` and `tr M'⁻¹ = tr M⁻¹ − tr((Δ + K)⁻¹ Q)`.
    /// Eigenvalue criteria: per member, the screened outsiders exactly.
    fn best_swap(
        &self,
        set: &[usize],
        in_set: &[bool],
        current: f64,
        screen: usize,
    ) -> Option<(usize, usize, f64)> {
        let n = self.blocks.len();
        let crit = self.criterion;
        let tol = 1e-12 * current.abs().max(1e-300);
        let best = if crit.is_eigen() {
            set.par_iter()
                .filter_map(|&j| {
                    let mut mj = self.info.clone();
                    mj.gemm_tr(-1.0, &self.blocks[j], &self.blocks[j], 1.0);
                    let e = mj.clone().symmetric_eigen();
                    let v = e.eigenvectors.column(e.eigenvalues.imin()).into_owned();
                    let mut scored: Vec<(usize, f64)> = (0..n)
                        .filter(|&i| !in_set[i])
                        .map(|i| (i, (&self.blocks[i] * &v).norm_squared()))
                        .collect();
                    scored.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
                    scored
                        .into_iter()
                        .take(screen)
                        .map(|(i, _)| {
                            let mut m = mj.clone();
                            m.gemm_tr(1.0, &self.blocks[i], &self.blocks[i], 1.0);
                            (j, i, criteria(&m, 1).get(crit))
                        })
                        .max_by(|a, b| a.2.total_cmp(&b.2).then(b.1.cmp(&a.1)))
                })
                .max_by(|a, b| a.2.total_cmp(&b.2).then(b.1.cmp(&a.1)).then(b.0.cmp(&a.0)))
        } else {
            type M12 = nalgebra::SMatrix<f64, 12, 12>;
            let c6 = |a: &DMatrix<f64>, b: &DMatrix<f64>| -> Matrix6<f64> {
                Matrix6::from_fn(|r, k| a.column(r).dot(&b.column(k)))
            };
            let bs: Vec<DMatrix<f64>> = self.ht.par_iter().map(|h| &self.inv * h).collect();
            let want_q = crit == Criterion::A;
            let diag: Vec<(Matrix6<f64>, Matrix6<f64>)> = (0..n)
                .into_par_iter()
                .map(|i| {
                    let q = if want_q {
                        c6(&bs[i], &bs[i])
                    } else {
                        Matrix6::zeros()
                    };
                    (c6(&self.ht[i], &bs[i]), q)
                })
                .collect();
            let trinv = self.inv.trace();
            let (bs, diag) = (&bs, &diag);
            set.par_iter()
                .flat_map_iter(|&j| {
                    let (cjj, qjj) = diag[j];
                    (0..n).filter(move |&i| !in_set[i]).map(move |i| {
                        let (cii, qii) = diag[i];
                        let mut k = M12::zeros();
                        k.fixed_view_mut::<6, 6>(0, 0)
                            .copy_from(&(cii + Matrix6::identity()));
                        let cij = c6(&self.ht[i], &bs[j]);
                        k.fixed_view_mut::<6, 6>(0, 6).copy_from(&cij);
                        k.fixed_view_mut::<6, 6>(6, 0).copy_from(&cij.transpose());
                        k.fixed_view_mut::<6, 6>(6, 6)
                            .copy_from(&(cjj - Matrix6::identity()));
                        let lu = k.lu();
                        let v = if want_q {
                            let mut q = M12::zeros();
                            q.fixed_view_mut::<6, 6>(0, 0).copy_from(&qii);
                            let qij = c6(&bs[i], &bs[j]);
                            q.fixed_view_mut::<6, 6>(0, 6).copy_from(&qij);
                            q.fixed_view_mut::<6, 6>(6, 0).copy_from(&qij.transpose());
                            q.fixed_view_mut::<6, 6>(6, 6).copy_from(&qjj);
                            match lu.solve(&q) {
                                Some(x) if lu.determinant() > 0.0 => -(trinv - x.trace()),
                                _ => f64::NEG_INFINITY,
                            }
                        } else {
                            let d = lu.determinant();
                            if d > 0.0 {
                                self.logdet + d.ln()
                            } else {
                                f64::NEG_INFINITY
                            }
                        };
                        (j, i, v)
                    })
                })
                .filter(|t| !t.2.is_nan())
                .max_by(|a, b| a.2.total_cmp(&b.2).then(b.1.cmp(&a.1)).then(b.0.cmp(&a.0)))
        };
        best.filter(|b| b.2 > current + tol)
    }

    fn merit(&self) -> f64 {
        match self.criterion {
            Criterion::D | Criterion::O1 => self.logdet,
            Criterion::A => -self.inv.trace(),
            c => criteria(&self.info, 1).get(c),
        }
    }

    fn apply(&mut self, i: usize, sign: f64) -> bool {
        let h = &self.blocks[i];
        self.info.gemm_tr(sign, h, h, 1.0);
        match inverse_logdet(&self.info) {
            Some((inv, ld)) => {
                self.inv = inv;
                self.logdet = ld;
                self.refresh_eigen();
                true
            }
            None => false,
        }
    }
}

/// The best of `pool` by `f` (largest; ties to the smallest index), in parallel.
fn best_of(pool: &[usize], f: impl Fn(usize) -> f64 + Sync) -> Option<(usize, f64)> {
    pool.par_iter()
        .map(|&i| (i, f(i)))
        .filter(|(_, v)| !v.is_nan())
        .reduce_with(|a, b| {
            if b.1 > a.1 || (b.1 == a.1 && b.0 < a.0) {
                b
            } else {
                a
            }
        })
}

/// Greedy build-up of `count` poses by the regularised D criterion.
pub fn greedy(blocks: &[DMatrix<f64>], count: usize) -> Vec<usize> {
    let m = blocks.first().map(|b| b.ncols()).unwrap_or(0);
    let n = blocks.len();
    let tau = blocks.iter().map(|b| b.norm_squared()).sum::<f64>() / (n.max(1) * m.max(1)) as f64;
    let eps = 1e-8 * tau.max(f64::MIN_POSITIVE);
    let mut info = DMatrix::identity(m, m) * eps;
    let ht: Vec<DMatrix<f64>> = blocks.iter().map(|b| b.transpose()).collect();
    let mut chosen = Vec::with_capacity(count);
    let mut in_set = vec![false; n];
    let Some(mut st) = State::new(blocks, &ht, info.clone(), Criterion::D) else {
        return (0..count.min(n)).collect();
    };
    let all: Vec<usize> = (0..n).collect();
    while chosen.len() < count.min(n) {
        let Some((i, _)) = best_of(&all, |i| {
            if in_set[i] {
                f64::NEG_INFINITY
            } else {
                st.merit_after(i, 1.0)
            }
        }) else {
            break;
        };
        if in_set[i] {
            break;
        }
        in_set[i] = true;
        chosen.push(i);
        info.gemm_tr(1.0, &blocks[i], &blocks[i], 1.0);
        match State::new(blocks, &ht, info.clone(), Criterion::D) {
            Some(s) => st = s,
            None => break,
        }
    }
    // fill up (only if the candidates ran out of distinct improvements)
    for (i, used) in in_set.iter_mut().enumerate() {
        if chosen.len() >= count.min(n) {
            break;
        }
        if !*used {
            *used = true;
            chosen.push(i);
        }
    }
    chosen
}

/// DETMAX-style exchange from `start` (K distinct indices), maximising
/// `options.criterion` (module docs).
pub fn exchange_from(
    blocks: &[DMatrix<f64>],
    start: &[usize],
    options: &SelectOptions,
) -> Selection {
    let n = blocks.len();
    let k = start.len();
    let mut set: Vec<usize> = start.to_vec();
    let mut in_set = vec![false; n];
    for &i in &set {
        in_set[i] = true;
    }
    let crit = options.criterion;
    let ht: Vec<DMatrix<f64>> = blocks.iter().map(|b| b.transpose()).collect();
    let finish = |set: &mut Vec<usize>, exchanges, status| {
        set.sort_unstable();
        let c = criteria(&information(blocks, set), set.len());
        let status = if c.rank < blocks.first().map(|b| b.ncols()).unwrap_or(0) {
            SelectStatus::RankDeficient
        } else {
            status
        };
        Selection {
            indices: set.clone(),
            value: c.get(crit),
            criteria: c,
            exchanges,
            status,
        }
    };
    let Some(mut st) = State::new(blocks, &ht, information(blocks, &set), crit) else {
        return finish(&mut set, 0, SelectStatus::RankDeficient);
    };
    let all: Vec<usize> = (0..n).collect();
    let mut exchanges = 0;
    while exchanges < options.max_exchanges {
        let current = st.merit();
        // add the best outsider
        let add = if crit.is_eigen() {
            let mut scored: Vec<(usize, f64)> = all
                .par_iter()
                .filter(|&&i| !in_set[i])
                .map(|&i| (i, st.screen(i)))
                .collect();
            scored.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
            scored.truncate(options.eigen_screen);
            let pool: Vec<usize> = scored.into_iter().map(|(i, _)| i).collect();
            best_of(&pool, |i| st.merit_after(i, 1.0))
        } else {
            best_of(&all, |i| {
                if in_set[i] {
                    f64::NEG_INFINITY
                } else {
                    st.merit_after(i, 1.0)
                }
            })
        };
        let Some((a, _)) = add else { break };
        if in_set[a] {
            break;
        }
        let mut bigger = match State::new(blocks, &ht, st.info.clone(), crit) {
            Some(s) => s,
            None => break,
        };
        if !bigger.apply(a, 1.0) {
            break;
        }
        let mut members = set.clone();
        members.push(a);
        let Some((r, after)) = best_of(&members, |j| bigger.merit_after(j, -1.0)) else {
            break;
        };
        let tol = 1e-12 * current.abs().max(1e-300);
        let (a, r) = if r == a || !(after > current + tol) {
            // the excursion stalled: try every single swap (Fedorov)
            match st.best_swap(&set, &in_set, current, options.eigen_screen) {
                Some((j, i, _)) => {
                    bigger = match State::new(blocks, &ht, st.info.clone(), crit) {
                        Some(s) => s,
                        None => break,
                    };
                    if !bigger.apply(i, 1.0) {
                        break;
                    }
                    (i, j)
                }
                None => return finish(&mut set, exchanges, SelectStatus::LocalOptimum),
            }
        } else {
            (a, r)
        };
        if !bigger.apply(r, -1.0) {
            break;
        }
        st = bigger;
        in_set[a] = true;
        in_set[r] = false;
        set.push(a);
        set.retain(|&x| x != r);
        exchanges += 1;
    }
    let status = if exchanges >= options.max_exchanges {
        SelectStatus::MaxExchanges
    } else {
        SelectStatus::LocalOptimum
    };
    debug_assert_eq!(set.len(), k);
    finish(&mut set, exchanges, status)
}

/// Greedy build-up then DETMAX exchange (module docs).
pub fn exchange(
    blocks: &[DMatrix<f64>],
    options: &SelectOptions,
) -> Result<Selection, SelectError> {
    let m = blocks.first().map(|b| b.ncols()).unwrap_or(0);
    options.validate(blocks.len(), m)?;
    let start = greedy(blocks, options.count);
    Ok(exchange_from(blocks, &start, options))
}

/// The baseline: exchange from `restarts` random K-sets (seeded), the best kept.
pub fn random_restart_exchange(
    blocks: &[DMatrix<f64>],
    options: &SelectOptions,
    restarts: usize,
    seed: u64,
) -> Result<Selection, SelectError> {
    let m = blocks.first().map(|b| b.ncols()).unwrap_or(0);
    options.validate(blocks.len(), m)?;
    let mut best: Option<Selection> = None;
    for r in 0..restarts.max(1) {
        let start = random_set(blocks.len(), options.count, seed, r as u64);
        let s = exchange_from(blocks, &start, options);
        if best.as_ref().is_none_or(|b| s.value > b.value) {
            best = Some(s);
        }
    }
    Ok(best.expect("at least one restart"))
}

/// A random K-subset of `0..n` (seeded draw `draw`).
pub fn random_set(n: usize, k: usize, seed: u64, draw: u64) -> Vec<usize> {
    let mut rng = draw_rng(seed ^ 0x7a4d_0e5e_7000_0001, draw);
    let mut v = sample(&mut rng, n, k.min(n)).into_vec();
    v.sort_unstable();
    v
}

/// The chosen criterion over `sets` random K-subsets of the candidates
/// (seeded, in parallel): the distribution a selection is compared with.
pub fn random_set_values(
    blocks: &[DMatrix<f64>],
    count: usize,
    criterion: Criterion,
    sets: usize,
    seed: u64,
) -> Vec<f64> {
    (0..sets as u64)
        .into_par_iter()
        .map(|r| {
            let s = random_set(blocks.len(), count, seed, r);
            criteria(&information(blocks, &s), s.len()).get(criterion)
        })
        .collect()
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
    pub status: String,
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
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
    };
    let m = blocks.first().map(|b| b.ncols()).unwrap_or(0);
    options.validate(blocks.len(), m)?;
    let per = 6 * m * m;
    let cap = options.relax_nonzeros / per.max(1);
    let np = blocks.len().min(cap);
    if np < options.count {
        return Err(SelectError::Relaxation(format!(
            "{m} parameters need {per} nonzeros per candidate; the limit of {} nonzeros allows {cap} candidates, fewer than --count {}",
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
    let a = CscMatrix::new(nrows, nvar, colptr, rowval, nzval);
    let p = CscMatrix::zeros((nvar, nvar));
    let mut q = vec![0.0; nvar];
    for k in 0..m {
        q[k * m + k] = -1.0;
    }
    let mut b = vec![0.0; nrows];
    for i in 0..np {
        b[i * rows_per] = 1.0;
    }
    let cones: Vec<SupportedConeT<f64>> = (0..np)
        .map(|_| SupportedConeT::SecondOrderConeT(rows_per))
        .collect();
    let settings = DefaultSettings {
        verbose: false,
        max_iter: 200,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| SelectError::Relaxation(format!("setup: {e:?}")))?;
    solver.solve();
    let sol = &solver.solution;
    if sol.status != SolverStatus::Solved {
        return Err(SelectError::Relaxation(format!(
            "clarabel stopped with status {:?} after {} iterations (residuals {:.2e}, {:.2e}); no selection from it",
            sol.status, sol.iterations, sol.r_prim, sol.r_dual
        )));
    }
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
        status: format!("{:?}", sol.status),
        iterations: sol.iterations,
        bound,
        primal,
        gap: if gap.is_finite() { gap } else { f64::MAX },
        residuals: [sol.r_prim, sol.r_dual],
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
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
    };
    let m = blocks.first().map(|b| b.ncols()).unwrap_or(0);
    options.validate(blocks.len(), m)?;
    let per = 6 * m * m;
    let cap = options.relax_nonzeros / per.max(1);
    let np = blocks.len().min(cap);
    if np < options.count {
        return Err(SelectError::Relaxation(format!(
            "{m} parameters need {per} nonzeros per candidate; the limit of {} nonzeros allows {cap} candidates, fewer than --count {}",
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
    let mut trip: Vec<(usize, usize, f64)> = Vec::with_capacity(np * per + np * m * 10);
    let mut b: Vec<f64> = Vec::new();
    let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
    let mut row = 0usize;
    // (a) Σ_i H_iᵀ Z_i − J = 0 (m² rows) and Σ w = 1
    for r in 0..m {
        for c in 0..m {
            for (i, &ci) in pool.iter().enumerate() {
                let h = &blocks[ci];
                for k in 0..6 {
                    let v = h[(k, r)];
                    if v != 0.0 {
                        trip.push((row, oz + 6 * m * i + 6 * c + k, v));
                    }
                }
            }
            if r >= c {
                trip.push((row, jidx(r, c), -1.0));
            }
            b.push(0.0);
            row += 1;
        }
    }
    for i in 0..np {
        trip.push((row, ow + i, 1.0));
    }
    b.push(1.0);
    row += 1;
    cones.push(SupportedConeT::ZeroConeT(m * m + 1));
    // (b) w ≥ 0 and J_jj − Σ_i T_ij ≥ 0 (s = b − Ax ≥ 0)
    for i in 0..np {
        trip.push((row, ow + i, -1.0));
        b.push(0.0);
        row += 1;
    }
    for j in 0..m {
        trip.push((row, jidx(j, j), -1.0));
        for i in 0..np {
            trip.push((row, ot + i * m + j, 1.0));
        }
        b.push(0.0);
        row += 1;
    }
    cones.push(SupportedConeT::NonnegativeConeT(np + m));
    // (c) rotated cones per (i, j): s = (T + w, T − w, 2 Z_i[:, j])
    for i in 0..np {
        for j in 0..m {
            let t = ot + i * m + j;
            trip.push((row, t, -1.0));
            trip.push((row, ow + i, -1.0));
            trip.push((row + 1, t, -1.0));
            trip.push((row + 1, ow + i, 1.0));
            for k in 0..6 {
                trip.push((row + 2 + k, oz + 6 * m * i + 6 * j + k, -2.0));
            }
            b.extend_from_slice(&[0.0; 8]);
            row += 8;
            cones.push(SupportedConeT::SecondOrderConeT(8));
        }
    }
    // (d) (u_j, 1, J_jj) in the exponential cone: u_j ≤ ln J_jj
    for j in 0..m {
        trip.push((row, otau + j, -1.0));
        trip.push((row + 2, jidx(j, j), -1.0));
        b.extend_from_slice(&[0.0, 1.0, 0.0]);
        row += 3;
        cones.push(SupportedConeT::ExponentialConeT());
    }
    let (ri, (ci, vi)): (Vec<usize>, (Vec<usize>, Vec<f64>)) =
        trip.into_iter().map(|(r, c, v)| (r, (c, v))).unzip();
    let a = CscMatrix::new_from_triplets(row, nvar, ri, ci, vi);
    let p = CscMatrix::zeros((nvar, nvar));
    let mut q = vec![0.0; nvar];
    for j in 0..m {
        q[otau + j] = -1.0;
    }
    let settings = DefaultSettings {
        verbose: false,
        max_iter: 300,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| SelectError::Relaxation(format!("setup: {e:?}")))?;
    solver.solve();
    let sol = &solver.solution;
    // `AlmostSolved` is clarabel's reduced-accuracy optimum (feasibility
    // 1e-4, gap 5e-5 instead of 1e-8): the usual end of this cone program
    // (module docs), accepted and reported as such with its residuals.
    if !matches!(
        sol.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    ) {
        return Err(SelectError::Relaxation(format!(
            "clarabel stopped with status {:?} after {} iterations (residuals {:.2e}, {:.2e}); no selection from it",
            sol.status, sol.iterations, sol.r_prim, sol.r_dual
        )));
    }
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
        status: format!("{:?}", sol.status),
        iterations: sol.iterations,
        bound,
        primal,
        gap: if gap.is_finite() { gap } else { f64::MAX },
        residuals: [sol.r_prim, sol.r_dual],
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
                for i in 0..30 {
                    if in_set[i] {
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
