//! Parameter identification (section 5.2): the parameters that make the
//! model reproduce measured poses and readings, as an argmin least-squares
//! problem.
//!
//! **Unknowns.** The free parameters `u_F` (chosen by name), scaled:
//! `u_F = u⁰_F + s ⊙ z` with `u⁰` the start (nominal or `--params`) and `s`
//! the scales ([`super::scales`]); position-only measurements add the
//! target point `t` in {P} (three more unknowns, named `target.x/y/z`,
//! scaled by the default length scale). The others are held at `u⁰`.
//!
//! **Residuals** (`F = measured − model`, both offered):
//! - [`ResidualKind::Pose`], the seed's eqs. (5.3)–(5.12): for each
//!   measurement, forward kinematics of the model from the measured
//!   readings gives `X_j(u)`, and `F_j = (δp, L·δr)` with
//!   `(δp, δr) = X_j(u).deviation_to(X^m_j)` (eqs. 5.5–5.7, plate frame;
//!   translation first as every 6-vector of the crate, the seed's
//!   `(δr, δp)` with its halves swapped) and
//!   `L` the rotation weight ([`IdentifyOptions::rotation_weight`], default
//!   the model's characteristic length, so both parts are lengths). The
//!   Jacobian is `∂F_j/∂z = −diag(1, 1, 1, L, L, L)·∂δx/∂u·S`, the
//!   analytic pose-error Jacobian of
//!   [`crate::model::sensitivity::pose_error_jacobian`] (checked in tests
//!   against the seed's perturbation method, eq. 5.11). For position-only
//!   rows `F_j = c^m_j − (q + R t)` with `c^m` the measured target point.
//!   This is the right residual when the **pose measurement** carries the
//!   noise (the readings are exact): it is then the maximum-likelihood fit.
//! - [`ResidualKind::Inverse`]: the measured pose through inverse
//!   kinematics against the readings, `F_j = d^m_j − r(X^m_j; u)`, no
//!   forward kinematics; Jacobian `−∂r/∂u·S`. The right choice when the
//!   **readings** carry the noise and the poses are accurate, and much
//!   cheaper. Both have the same zero-residual solution on exact data.
//!
//! **Solvers.** argmin's `GaussNewton`, the crate's
//! [`crate::solve::LevenbergMarquardt`], and for rank-deficient problems
//! a truncated-SVD Gauss–Newton ([`super::tsvd`]) or Tikhonov rows toward
//! the nominal parameters with the tolerances as prior
//! (`√w·(u_F − u^n_F)/s`, appended to `F`) ([`Regularisation`]).
//!
//! **Status.** After the solver stops, the Jacobian at the answer is
//! analysed ([`super::observability`]): its rank decides whether every
//! parameter is determined, a final Gauss–Newton step (truncated to the
//! rank) decides whether the answer is converged, and standard errors come
//! from the residual variance `σ̂² = ‖F‖²/(n − rank)`:
//! `cov(z) = σ̂²·(JᵀJ)⁺`, `std(u_c) = s_c·√cov(z)_cc`, none for parameters
//! in an undetermined combination or when `n = rank`.

use super::measurements::{Measurement, Measurements, Observation};
use super::observability::{self, Observability, ObservabilityOptions};
use super::tsvd::{truncated_step, TruncatedGaussNewton};
use super::CalibrationError;
use crate::model::forward::forward_kinematics;
use crate::model::sensitivity::{pose_error_jacobian, twist_jacobian};
use crate::model::{FkOptions, KinematicModel, ModelError};
use crate::solve::LevenbergMarquardt;
use argmin::core::{
    observers::{Observe, ObserverMode},
    ArgminError, Executor, IterState, Jacobian, Operator, State, TerminationReason, KV,
};
use argmin::solver::gaussnewton::GaussNewton;
use nalgebra::{DMatrix, DVector, Vector3};
use rayon::prelude::*;
use serde::Serialize;
use std::sync::{Arc, Mutex};

/// Which residual to minimise (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ResidualKind {
    /// Measured pose against forward kinematics of the readings (eqs. 5.3–5.12).
    #[default]
    Pose,
    /// Readings against inverse kinematics of the measured pose.
    Inverse,
}

/// The least-squares solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// argmin's Gauss–Newton (fails on a rank-deficient Jacobian).
    GaussNewton,
    /// [`LevenbergMarquardt`].
    #[default]
    LevenbergMarquardt,
}

/// How a rank-deficient problem is made well posed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum Regularisation {
    /// None: a rank-deficient Jacobian gives status `rank-deficient`.
    #[default]
    None,
    /// Truncated-SVD Gauss–Newton steps (replaces the method): singular
    /// values below `tolerance·σ_1` are left out; undetermined directions
    /// keep their start values.
    TruncatedSvd { tolerance: f64 },
    /// Tikhonov rows `√weight·(u_F − u^n_F)/s` toward the nominal
    /// parameters, the scales (tolerances) as the prior's widths.
    Tikhonov { weight: f64 },
}

/// Identification settings (plain data with [`Default`]).
#[derive(Debug, Clone, PartialEq)]
pub struct IdentifyOptions {
    /// Residual.
    pub residual: ResidualKind,
    /// Solver.
    pub method: Method,
    /// Regularisation.
    pub regularisation: Regularisation,
    /// Iteration limit.
    pub max_iterations: u64,
    /// Scales of all parameters (model order); `None`: default scales.
    pub scales: Option<DVector<f64>>,
    /// Weight `L` of rotation residuals (length unit per radian); `None`:
    /// the model's characteristic length.
    pub rotation_weight: Option<f64>,
    /// Rank threshold and null-space cutoff.
    pub observability: ObservabilityOptions,
    /// Converged when the final truncated Gauss–Newton step has
    /// `‖δz‖∞ ≤ step_tolerance` (scaled units), or, with redundant data,
    /// when every component of it is below 1e-3 of its standard error.
    pub step_tolerance: f64,
    /// Start of the target point in {P} for position-only measurements.
    pub target_start: Vector3<f64>,
    /// Forward kinematics settings of the pose residual.
    pub fk: FkOptions,
    /// Record the residual at every iteration (one residual evaluation each).
    pub history: bool,
    /// Identify the tracker-to-{B} and target-to-{P} transforms too (12
    /// more unknowns, [`FRAME_NAMES`], starting at the identity; full-pose
    /// rows only). Their gauge freedom is fixed explicitly: the null space
    /// of the Jacobian at the start is computed, and as many free model
    /// parameters as it has directions are held at their start values,
    /// chosen by column-pivoted QR of the null-space basis (so that holding
    /// them removes every gauge direction); they are listed in
    /// [`Identification::gauge_fixed`].
    pub frames: bool,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        IdentifyOptions {
            residual: ResidualKind::Pose,
            method: Method::LevenbergMarquardt,
            regularisation: Regularisation::None,
            max_iterations: 50,
            scales: None,
            rotation_weight: None,
            observability: ObservabilityOptions::default(),
            step_tolerance: 1e-8,
            target_start: Vector3::zeros(),
            fk: FkOptions::default(),
            history: true,
            frames: false,
        }
    }
}

impl IdentifyOptions {
    /// Check the settings.
    pub fn validate(&self) -> Result<(), CalibrationError> {
        let bad = |field: &'static str, message: String| {
            Err(CalibrationError::InvalidOption { field, message })
        };
        if self.max_iterations == 0 || self.max_iterations > 10_000 {
            return bad(
                "max_iterations",
                format!("must be in 1..=10000, got {}", self.max_iterations),
            );
        }
        if let Some(s) = &self.scales {
            if s.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                return bad("scales", "must be finite and positive".into());
            }
        }
        if let Some(w) = self.rotation_weight {
            if !(w.is_finite() && w > 0.0) {
                return bad(
                    "rotation_weight",
                    format!("must be positive, got {}", crate::input::show(w)),
                );
            }
        }
        match self.regularisation {
            Regularisation::Tikhonov { weight }
                if !(weight.is_finite() && weight > 0.0 && weight < 1e12) =>
            {
                return bad(
                    "tikhonov_weight",
                    format!("must be in (0, 1e12), got {}", crate::input::show(weight)),
                )
            }
            Regularisation::TruncatedSvd { tolerance } if !(tolerance > 0.0 && tolerance < 1.0) => {
                return bad(
                    "tsvd_tolerance",
                    format!(
                        "(relative truncation threshold) must be in (0, 1), got {}",
                        crate::input::show(tolerance)
                    ),
                )
            }
            _ => {}
        }
        if !(self.step_tolerance.is_finite() && self.step_tolerance > 0.0) {
            return bad("step_tolerance", "must be positive".into());
        }
        if self.target_start.iter().any(|v| !v.is_finite()) {
            return bad("target_start", "must be finite".into());
        }
        self.observability.validate()
    }
}

/// Outcome of an identification.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum IdentifyStatus {
    /// Every free parameter determined and the final step below tolerance.
    Converged,
    /// Converged with regularisation: the data determine `rank` of the
    /// combinations, the prior or the truncation the rest.
    ConvergedRegularised,
    /// The solver stopped (iteration limit, stall) with a final step above
    /// tolerance.
    NotConverged { step: f64, reason: String },
    /// The Jacobian at the answer is rank-deficient and no regularisation
    /// was asked for: only the base set is determined.
    RankDeficient { rank: usize, parameters: usize },
    /// A model evaluation or linear algebra step failed.
    Failed { message: String },
}

impl IdentifyStatus {
    /// Short name (`converged`, `not-converged`, …).
    pub fn name(&self) -> &'static str {
        match self {
            IdentifyStatus::Converged => "converged",
            IdentifyStatus::ConvergedRegularised => "converged-regularised",
            IdentifyStatus::NotConverged { .. } => "not-converged",
            IdentifyStatus::RankDeficient { .. } => "rank-deficient",
            IdentifyStatus::Failed { .. } => "failed",
        }
    }

    /// Whether the answer can be used as it is.
    pub fn is_success(&self) -> bool {
        matches!(
            self,
            IdentifyStatus::Converged | IdentifyStatus::ConvergedRegularised
        )
    }
}

/// One iteration of the history.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterationRecord {
    /// Iteration (0: the start).
    pub iteration: u64,
    /// RMS of the data residual (length unit).
    pub residual_rms: f64,
    /// The free parameters (model units), for parameter-error plots.
    #[serde(skip)]
    pub free_values: Vec<f64>,
}

/// The result of [`identify`].
#[derive(Debug, Clone)]
pub struct Identification<M> {
    /// The identified model (start values for the fixed parameters).
    pub model: M,
    /// Names of the unknowns (free parameters, then `target.*` if any).
    pub names: Vec<String>,
    /// Model indices of the free parameters.
    pub free: Vec<usize>,
    /// Identified values of the unknowns (model units: length unit, radians).
    pub values: Vec<f64>,
    /// Standard errors (same units); `None` where not determined.
    pub std_errors: Vec<Option<f64>>,
    /// The identified target point in {P} (position-only measurements).
    pub target: Option<Vector3<f64>>,
    /// Observability of the data Jacobian at the answer.
    pub observability: Observability,
    /// Rank of the data Jacobian.
    pub rank: usize,
    /// Its condition number (`None` if rank-deficient).
    pub condition_number: Option<f64>,
    /// Solver iterations.
    pub iterations: u64,
    /// RMS of the data residual at the start and at the answer.
    pub residual_rms_before: f64,
    /// See `residual_rms_before`.
    pub residual_rms_after: f64,
    /// The final truncated Gauss–Newton step, `‖δz‖∞` (scaled units).
    pub final_step: f64,
    /// Outcome.
    pub status: IdentifyStatus,
    /// Residual per iteration.
    pub history: Vec<IterationRecord>,
    /// Number of residuals.
    pub rows: usize,
    /// With [`IdentifyOptions::frames`]: the model parameters held at their
    /// start values to fix the gauge freedom of the frames.
    pub gauge_fixed: Vec<String>,
    /// What each unknown measures (same order as `names`): its unit in
    /// files (degrees for angles) and reports.
    pub kinds: Vec<crate::model::ParameterKind>,
}

/// One measurement's residuals and (optionally) Jacobian rows.
type Block = (Vec<f64>, Option<DMatrix<f64>>);

/// The least-squares problem handed to argmin.
struct Problem<'a, M> {
    start: &'a M,
    u0: DVector<f64>,
    free: &'a [usize],
    scales: Vec<f64>,
    data: &'a [Measurement],
    kind: ResidualKind,
    weight: f64,
    fk: FkOptions,
    /// Target point unknowns (position rows): start and scale.
    target: Option<(Vector3<f64>, f64)>,
    /// Tikhonov: `√w` and `(u⁰_F − u^n_F)/s`.
    prior: Option<(f64, DVector<f64>)>,
    /// Measurement frames as unknowns: scales of their translations and
    /// rotations (12 unknowns after the free parameters).
    frames: Option<(f64, f64)>,
}

/// `I + a·K + b·K²` with `K = [φ]×`, `a = ±(1 − cos θ)/θ²`,
/// `b = (θ − sin θ)/θ³`: the left (`+`) or right (`−`) Jacobian of SO(3).
fn so3_jacobian(phi: &Vector3<f64>, left: bool) -> nalgebra::Matrix3<f64> {
    let th = phi.norm();
    let k = phi.cross_matrix();
    let (a, b) = if th < 1e-6 {
        (0.5, 1.0 / 6.0)
    } else {
        (
            (1.0 - th.cos()) / (th * th),
            (th - th.sin()) / (th * th * th),
        )
    };
    let a = if left { a } else { -a };
    nalgebra::Matrix3::identity() + k * a + k * k * b
}

impl<M: KinematicModel + Clone> Problem<'_, M> {
    fn unknowns(&self) -> usize {
        self.free.len()
            + if self.target.is_some() { 3 } else { 0 }
            + if self.frames.is_some() { 12 } else { 0 }
    }

    /// The frame unknowns `(φ_g, ρ_g, φ_h, ρ_h)` at `z`.
    fn frame_values(&self, z: &DVector<f64>) -> Option<[Vector3<f64>; 4]> {
        self.frames.map(|(sl, sa)| {
            let n = self.free.len();
            let v = |o: usize, s: f64| s * Vector3::new(z[n + o], z[n + o + 1], z[n + o + 2]);
            [v(3, sa), v(0, sl), v(9, sa), v(6, sl)]
        })
    }

    fn per_row(&self) -> usize {
        if self.target.is_some() {
            3
        } else {
            6
        }
    }

    fn data_rows(&self) -> usize {
        self.per_row() * self.data.len()
    }

    fn free_values(&self, z: &DVector<f64>) -> Vec<f64> {
        self.free
            .iter()
            .enumerate()
            .map(|(i, &k)| self.u0[k] + self.scales[i] * z[i])
            .collect()
    }

    fn model(&self, z: &DVector<f64>) -> Result<M, ModelError> {
        let mut u = self.u0.clone();
        for (i, &k) in self.free.iter().enumerate() {
            u[k] += self.scales[i] * z[i];
        }
        self.start.with_parameters(&u)
    }

    fn target_point(&self, z: &DVector<f64>) -> Option<Vector3<f64>> {
        self.target.map(|(t0, s)| {
            let n = self.free.len();
            t0 + s * Vector3::new(z[n], z[n + 1], z[n + 2])
        })
    }

    /// Data residuals and, when asked, the Jacobian (both without prior rows).
    fn evaluate(
        &self,
        z: &DVector<f64>,
        jacobian: bool,
    ) -> Result<(DVector<f64>, Option<DMatrix<f64>>), ModelError> {
        let model = self.model(z)?;
        let target = self.target_point(z);
        let frames_now = self.frame_values(z);
        let per = self.per_row();
        let p = self.unknowns();
        let blocks: Result<Vec<Block>, ModelError> = self
            .data
            .par_iter()
            .map(|m| self.block(&model, target, frames_now, m, jacobian))
            .collect();
        let blocks = blocks?;
        let n = per * self.data.len();
        let mut f = DVector::zeros(n);
        let mut j = jacobian.then(|| DMatrix::zeros(n, p));
        for (b, (fb, jb)) in blocks.iter().enumerate() {
            for r in 0..per {
                f[b * per + r] = fb[r];
            }
            if let (Some(j), Some(jb)) = (j.as_mut(), jb) {
                j.view_mut((b * per, 0), (per, p)).copy_from(jb);
            }
        }
        Ok((f, j))
    }

    fn block(
        &self,
        model: &M,
        target: Option<Vector3<f64>>,
        frames_now: Option<[Vector3<f64>; 4]>,
        m: &Measurement,
        jacobian: bool,
    ) -> Result<Block, ModelError> {
        let p = self.unknowns();
        match (self.kind, &m.observation) {
            (ResidualKind::Inverse, Observation::Pose(pose)) => {
                let r = model.readings(pose)?;
                let f: Vec<f64> = (0..6).map(|i| m.readings[i] - r[i]).collect();
                let j = if jacobian {
                    let ju = model.parameter_jacobian(pose)?;
                    Some(DMatrix::from_fn(6, p, |row, c| {
                        -ju[(row, self.free[c])] * self.scales[c]
                    }))
                } else {
                    None
                };
                Ok((f, j))
            }
            (ResidualKind::Pose, Observation::Pose(measured)) if self.frames.is_some() => {
                let [phg, rhg, phh, rhh] = frames_now.unwrap_or_default();
                let g = crate::pose::Pose::new(rhg, nalgebra::Rotation3::new(phg));
                let h = crate::pose::Pose::new(rhh, nalgebra::Rotation3::new(phh));
                let compose = |a: &crate::pose::Pose, b: &crate::pose::Pose| {
                    crate::pose::Pose::new(
                        a.position + a.rotation * b.position,
                        a.rotation * b.rotation,
                    )
                };
                let inv = |a: &crate::pose::Pose| {
                    let r = a.rotation.inverse();
                    crate::pose::Pose::new(-(r * a.position), r)
                };
                let start = compose(&compose(&inv(&g), measured), &inv(&h));
                let x = forward_kinematics(model, &m.readings, Some(&start), &self.fk)
                    .map_err(|e| at_line(m, e))?
                    .pose;
                let y = compose(&compose(&g, &x), &h);
                let e = y.deviation_to(measured);
                let w = self.weight;
                let f = vec![e[0], e[1], e[2], w * e[3], w * e[4], w * e[5]];
                let j = if jacobian {
                    let (sl, sa) = self.frames.unwrap_or((1.0, 1.0));
                    let jx = pose_error_jacobian(model, &x, Some(self.free), Some(&self.scales))?;
                    let rh = h.rotation.matrix();
                    let ry = y.rotation.matrix();
                    let n = self.free.len();
                    let mut j = DMatrix::zeros(6, p);
                    let mut put = |c: usize, dr: Vector3<f64>, dp: Vector3<f64>| {
                        for r in 0..3 {
                            j[(r, c)] = -dp[r];
                            j[(r + 3, c)] = -w * dr[r];
                        }
                    };
                    for c in 0..n {
                        let dp = Vector3::new(jx[(0, c)], jx[(1, c)], jx[(2, c)]);
                        let dr = Vector3::new(jx[(3, c)], jx[(4, c)], jx[(5, c)]);
                        // Ad_{H⁻¹}: (R_hᵀ δr, R_hᵀ(δp + δr × p_h)).
                        put(
                            c,
                            rh.transpose() * dr,
                            rh.transpose() * (dp + dr.cross(&h.position)),
                        );
                    }
                    let jl = so3_jacobian(&phg, true);
                    let jr = so3_jacobian(&phh, false);
                    for k in 0..3 {
                        let mut e = Vector3::zeros();
                        e[k] = 1.0;
                        // ρ_g: (0, R_yᵀ dρ).
                        put(n + k, Vector3::zeros(), ry.transpose() * e * sl);
                        // φ_g: ε = J_l dφ, (R_yᵀ ε, R_yᵀ(ε × (q_y − ρ_g))).
                        let eps = jl * e * sa;
                        put(
                            n + 3 + k,
                            ry.transpose() * eps,
                            ry.transpose() * eps.cross(&(y.position - g.position)),
                        );
                        // ρ_h: (0, R_hᵀ dρ).
                        put(n + 6 + k, Vector3::zeros(), rh.transpose() * e * sl);
                        // φ_h: (J_r dφ, 0).
                        put(n + 9 + k, jr * e * sa, Vector3::zeros());
                    }
                    Some(j)
                } else {
                    None
                };
                Ok((f, j))
            }
            (ResidualKind::Pose, Observation::Pose(measured)) => {
                let x = forward_kinematics(model, &m.readings, Some(measured), &self.fk)
                    .map_err(|e| at_line(m, e))?
                    .pose;
                let e = x.deviation_to(measured);
                let w = self.weight;
                let f = vec![e[0], e[1], e[2], w * e[3], w * e[4], w * e[5]];
                let j = if jacobian {
                    let mut je =
                        pose_error_jacobian(model, &x, Some(self.free), Some(&self.scales))?;
                    for c in 0..je.ncols() {
                        for r in 0..6 {
                            je[(r, c)] *= if r < 3 { -1.0 } else { -w };
                        }
                    }
                    Some(je)
                } else {
                    None
                };
                Ok((f, j))
            }
            (ResidualKind::Pose, Observation::Position(c)) => {
                let t = target.unwrap_or_default();
                let start = model.default_start(&m.readings);
                let x = forward_kinematics(model, &m.readings, Some(&start), &self.fk)
                    .map_err(|e| at_line(m, e))?
                    .pose;
                let rt = x.rotation * t;
                let pred = x.position + rt;
                let f = vec![c.x - pred.x, c.y - pred.y, c.z - pred.z];
                let j = if jacobian {
                    let tw = twist_jacobian(model, &x, Some(self.free), Some(&self.scales))?;
                    let mut j = DMatrix::zeros(3, p);
                    for col in 0..tw.ncols() {
                        let v = Vector3::new(tw[(0, col)], tw[(1, col)], tw[(2, col)]);
                        let om = Vector3::new(tw[(3, col)], tw[(4, col)], tw[(5, col)]);
                        let d = v + om.cross(&rt);
                        for r in 0..3 {
                            j[(r, col)] = -d[r];
                        }
                    }
                    let s = self.target.map_or(1.0, |t| t.1);
                    let rm = x.rotation.matrix();
                    let n = self.free.len();
                    for a in 0..3 {
                        for r in 0..3 {
                            j[(r, n + a)] = -rm[(r, a)] * s;
                        }
                    }
                    Some(j)
                } else {
                    None
                };
                Ok((f, j))
            }
            (ResidualKind::Inverse, Observation::Position(_)) => Err(ModelError::BadInput(
                "the inverse residual needs full poses; position-only rows need `residual` pose"
                    .into(),
            )),
        }
    }

    fn with_prior(&self, z: &DVector<f64>, f: DVector<f64>) -> DVector<f64> {
        match &self.prior {
            None => f,
            Some((w, off)) => {
                let n = f.len();
                let k = off.len();
                let mut g = DVector::zeros(n + k);
                g.rows_mut(0, n).copy_from(&f);
                for i in 0..k {
                    g[n + i] = -w * (z[i] + off[i]);
                }
                g
            }
        }
    }

    fn with_prior_jacobian(&self, j: DMatrix<f64>) -> DMatrix<f64> {
        match &self.prior {
            None => j,
            Some((w, off)) => {
                let (n, p) = j.shape();
                let mut g = DMatrix::zeros(n + off.len(), p);
                g.view_mut((0, 0), (n, p)).copy_from(&j);
                for i in 0..off.len() {
                    g[(n + i, i)] = -w;
                }
                g
            }
        }
    }
}

impl<M: KinematicModel + Clone> Operator for Problem<'_, M> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, z: &DVector<f64>) -> Result<DVector<f64>, argmin::core::Error> {
        let (f, _) = self.evaluate(z, false)?;
        Ok(self.with_prior(z, f))
    }
}

impl<M: KinematicModel + Clone> Jacobian for Problem<'_, M> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    fn jacobian(&self, z: &DVector<f64>) -> Result<DMatrix<f64>, argmin::core::Error> {
        let (_, j) = self.evaluate(z, true)?;
        Ok(self.with_prior_jacobian(j.unwrap_or_default()))
    }
}

/// A borrowed problem for the executor (which owns its problem).
struct Borrowed<'p, P>(&'p P);

impl<P: Operator> Operator for Borrowed<'_, P> {
    type Param = P::Param;
    type Output = P::Output;
    fn apply(&self, z: &P::Param) -> Result<P::Output, argmin::core::Error> {
        self.0.apply(z)
    }
}

impl<P: Jacobian> Jacobian for Borrowed<'_, P> {
    type Param = P::Param;
    type Jacobian = P::Jacobian;
    fn jacobian(&self, z: &P::Param) -> Result<P::Jacobian, argmin::core::Error> {
        self.0.jacobian(z)
    }
}

type St = IterState<DVector<f64>, (), DMatrix<f64>, (), DVector<f64>, f64>;

/// The iterates seen by the observer: (iteration, scaled parameters).
type Iterates = Arc<Mutex<Vec<(u64, DVector<f64>)>>>;

/// Records the parameter vector of every iteration.
struct Recorder(Iterates);

impl Observe<St> for Recorder {
    fn observe_iter(&mut self, state: &St, _kv: &KV) -> Result<(), argmin::core::Error> {
        if let (Some(p), Ok(mut v)) = (state.get_param(), self.0.lock()) {
            v.push((state.get_iter(), p.clone()));
        }
        Ok(())
    }
}

/// The scaled data Jacobian (rows as the residual, columns `free` scaled by
/// `scales[free]`) of `model` at `data`, for observability analyses.
pub fn identification_jacobian<M: KinematicModel + Clone>(
    model: &M,
    data: &Measurements,
    free: &[usize],
    scales: &DVector<f64>,
    residual: ResidualKind,
    rotation_weight: f64,
    fk: &FkOptions,
) -> Result<DMatrix<f64>, CalibrationError> {
    let problem = Problem {
        start: model,
        u0: model.parameters(),
        free,
        scales: free.iter().map(|&k| scales[k]).collect(),
        data: &data.rows,
        kind: residual,
        weight: rotation_weight,
        fk: *fk,
        target: (!data.all_poses())
            .then(|| (Vector3::zeros(), model.characteristic_length() * 1e-3)),
        prior: None,
        frames: None,
    };
    let z = DVector::zeros(problem.unknowns());
    Ok(problem.evaluate(&z, true)?.1.unwrap_or_default())
}

/// A model error of one measurement, naming its line.
fn at_line(m: &Measurement, e: ModelError) -> ModelError {
    ModelError::BadInput(format!(
        "measurement on line {}: the readings are inconsistent with the model: {e}",
        m.line
    ))
}

/// Names of the twelve measurement-frame unknowns of
/// [`identification_jacobian_with_frames`]: the tracker-to-{B} transform
/// `G` (`tracker.x/y/z` translation, `tracker.rx/ry/rz` rotation vector)
/// and the target-to-{P} transform `H` (`plate_target.*`).
pub const FRAME_NAMES: [&str; 12] = [
    "tracker.x",
    "tracker.y",
    "tracker.z",
    "tracker.rx",
    "tracker.ry",
    "tracker.rz",
    "plate_target.x",
    "plate_target.y",
    "plate_target.z",
    "plate_target.rx",
    "plate_target.ry",
    "plate_target.rz",
];

/// The scaled pose-residual Jacobian with the measurement frames as twelve
/// more unknowns (columns after the model's, named [`FRAME_NAMES`], scaled
/// by `1e-3·L` for translations and `1e-3` rad for rotations), at frames
/// equal to the identity (the tracker frame is {B}, the target frame {P}).
///
/// A tracker measures `Y = G·X·H`: `G = (exp[φ_g]×, ρ_g)` the pose of {B}
/// in the tracker frame, `H = (exp[φ_h]×, ρ_h)` the target frame in {P}.
/// With the body-frame error `ξ_Y = (δp, δr)` of eqs. (5.5)–(5.7)
/// (translation first, [`crate::pose::Pose::deviation_to`]), at
/// `G = H = I`: a model parameter moves `Y` by `ξ_X` (the pose-error
/// Jacobian); `ρ_h` by `(dρ, 0)`, `φ_h` by `(0, dφ)`; `ρ_g` by
/// `(Rᵀdρ, 0)`; `φ_g` by `(Rᵀ(ε × q), Rᵀε)` with `ε = dφ`.
///
/// **Gauge freedom.** With the frames free, moving every base joint by a
/// rigid motion `K` of {B} (and `G` by `K⁻¹`), or every plate joint by a
/// rigid motion `L` of {P} (and `H` by `L`), changes no measurement: for
/// the conventional model with all joints free the Jacobian loses exactly
/// these 6 + 6 directions (`tests/observability.rs` asserts both). The
/// identification must fix them, e.g. by holding parameters that define
/// {B} and {P} (three base joints and three plate joints) at their values.
pub fn identification_jacobian_with_frames<M: KinematicModel + Clone>(
    model: &M,
    data: &Measurements,
    free: &[usize],
    scales: &DVector<f64>,
    rotation_weight: f64,
    fk: &FkOptions,
) -> Result<DMatrix<f64>, CalibrationError> {
    if !data.all_poses() {
        return Err(CalibrationError::BadInput(
            "measurement frames need full-pose rows".into(),
        ));
    }
    let j = identification_jacobian(
        model,
        data,
        free,
        scales,
        ResidualKind::Pose,
        rotation_weight,
        fk,
    )?;
    let (n, p) = j.shape();
    let mut out = DMatrix::zeros(n, p + 12);
    out.view_mut((0, 0), (n, p)).copy_from(&j);
    let sl = 1e-3 * model.characteristic_length();
    let sa = 1e-3;
    for (b, m) in data.rows.iter().enumerate() {
        let x = forward_kinematics(model, &m.readings, m.pose(), fk)
            .map_err(|e| at_line(m, e))?
            .pose;
        let rt = x.rotation.matrix().transpose();
        let mut cols = [[0.0f64; 6]; 12];
        for k in 0..3 {
            let mut e = Vector3::zeros();
            e[k] = 1.0;
            // ρ_g, φ_g
            let dp = rt * e * sl;
            cols[k] = [dp.x, dp.y, dp.z, 0.0, 0.0, 0.0];
            let dr = rt * e * sa;
            let dq = rt * e.cross(&x.position) * sa;
            cols[3 + k] = [dq.x, dq.y, dq.z, dr.x, dr.y, dr.z];
            // ρ_h, φ_h
            let mut c = [0.0; 6];
            c[k] = sl;
            cols[6 + k] = c;
            let mut c = [0.0; 6];
            c[3 + k] = sa;
            cols[9 + k] = c;
        }
        for (c, col) in cols.iter().enumerate() {
            for r in 0..6 {
                let w = if r < 3 { 1.0 } else { rotation_weight };
                out[(6 * b + r, p + c)] = -w * col[r];
            }
        }
    }
    Ok(out)
}

fn rms(f: &DVector<f64>) -> f64 {
    if f.is_empty() {
        0.0
    } else {
        f.norm() / (f.len() as f64).sqrt()
    }
}

/// Identify the parameters `free` (model indices) of `start` from `data`.
///
/// Returns `Err` for bad input (including too few measurements for the
/// free set, with the combinations that are then unobservable); a solve
/// that runs is an `Ok` whose [`Identification::status`] says whether it
/// converged and what it determined.
pub fn identify<M: KinematicModel + Clone>(
    start: &M,
    data: &Measurements,
    free: &[usize],
    options: &IdentifyOptions,
) -> Result<Identification<M>, CalibrationError> {
    options.validate()?;
    let m = start.parameter_count();
    let names_all = start.parameter_names();
    if free.is_empty() {
        return Err(CalibrationError::Selection(
            crate::model::SelectionError::Empty,
        ));
    }
    let mut seen = vec![false; m];
    for &k in free {
        if k >= m || std::mem::replace(&mut seen[k], true) {
            return Err(CalibrationError::BadInput(format!(
                "free parameter index {k} out of range or repeated"
            )));
        }
    }
    if data.rows.is_empty() {
        return Err(CalibrationError::BadInput(format!(
            "{}: no measurements",
            data.file.display()
        )));
    }
    let positions = !data.all_poses();
    if positions && !data.all_positions() {
        return Err(CalibrationError::BadInput(format!(
            "{}: rows mix full poses and position-only rows",
            data.file.display()
        )));
    }
    if positions && options.residual == ResidualKind::Inverse {
        return Err(CalibrationError::BadInput(format!(
            "{}: position-only rows need `residual` pose (the inverse residual needs full poses)",
            data.file.display()
        )));
    }
    let scales_all = match &options.scales {
        Some(s) if s.len() != m => {
            return Err(CalibrationError::BadInput(format!(
                "{} scales for {m} parameters",
                s.len()
            )))
        }
        Some(s) => s.clone(),
        None => start.default_scales(),
    };
    let length = start.characteristic_length();
    let weight = options.rotation_weight.unwrap_or(length);
    let u0 = start.parameters();
    let frames = options.frames.then_some((1e-3 * length, 1e-3));
    if frames.is_some() && positions {
        return Err(CalibrationError::BadInput(format!(
            "{}: measurement frames need full-pose rows",
            data.file.display()
        )));
    }
    // Gauge fixing for the frames (see IdentifyOptions::frames).
    let mut gauge_fixed = Vec::new();
    let free_owned: Vec<usize> = if frames.is_some() {
        let probe = Problem {
            start,
            u0: u0.clone(),
            free,
            scales: free.iter().map(|&k| scales_all[k]).collect(),
            data: &data.rows,
            kind: options.residual,
            weight,
            fk: options.fk,
            target: None,
            prior: None,
            frames,
        };
        let z = DVector::zeros(probe.unknowns());
        let (_, j) = probe.evaluate(&z, true)?;
        let names: Vec<String> = (0..probe.unknowns()).map(|c| format!("u{c}")).collect();
        let o = observability::analyse(
            &j.unwrap_or_default(),
            &names,
            data.rows.len(),
            &options.observability,
        )?;
        let k = o.null_vectors.len();
        let held: Vec<usize> = if k > 0 {
            let nm = DMatrix::from_fn(k, free.len(), |r, c| o.null_vectors[r][c]);
            observability::pivot_order(&nm)
                .into_iter()
                .take(k)
                .collect()
        } else {
            Vec::new()
        };
        gauge_fixed = held.iter().map(|&c| names_all[free[c]].clone()).collect();
        (0..free.len())
            .filter(|c| !held.contains(c))
            .map(|c| free[c])
            .collect()
    } else {
        free.to_vec()
    };
    let free: &[usize] = &free_owned;
    if free.is_empty() {
        return Err(CalibrationError::Selection(
            crate::model::SelectionError::Empty,
        ));
    }
    let scales: Vec<f64> = free.iter().map(|&k| scales_all[k]).collect();
    let prior = match options.regularisation {
        Regularisation::Tikhonov { weight: w } => {
            let un = start.nominal_parameters();
            Some((
                w.sqrt(),
                DVector::from_fn(free.len(), |i, _| (u0[free[i]] - un[free[i]]) / scales[i]),
            ))
        }
        _ => None,
    };
    let problem = Problem {
        start,
        u0: u0.clone(),
        free,
        scales: scales.clone(),
        data: &data.rows,
        kind: options.residual,
        weight,
        fk: options.fk,
        target: positions.then_some((options.target_start, 1e-3 * length)),
        prior,
        frames,
    };
    let mut names: Vec<String> = free.iter().map(|&k| names_all[k].clone()).collect();
    if positions {
        names.extend(["target.x", "target.y", "target.z"].map(String::from));
    }
    if frames.is_some() {
        names.extend(FRAME_NAMES.iter().map(|n| n.to_string()));
    }
    let kinds = unknown_kinds(start, free, positions, frames.is_some());
    // Scale of unknown c (model parameter, target coordinate or frame unknown).
    let unknown_scale = |c: usize| -> f64 {
        let nf = free.len();
        if c < nf {
            scales[c]
        } else if frames.is_some() && (c - nf) % 6 >= 3 {
            1e-3
        } else {
            1e-3 * length
        }
    };
    let p = problem.unknowns();
    let per = problem.per_row();
    let n = problem.data_rows();
    let z0 = DVector::zeros(p);
    if n < p && options.regularisation == Regularisation::None {
        let (_, j) = problem.evaluate(&z0, true)?;
        let o = observability::analyse(
            &j.unwrap_or_default(),
            &names,
            data.rows.len(),
            &options.observability,
        )?;
        let shown: Vec<String> = o
            .null_space
            .iter()
            .take(4)
            .map(Observability::combination_text)
            .collect();
        let more = o.null_space.len().saturating_sub(4);
        return Err(CalibrationError::TooFewMeasurements {
            parameters: p,
            needed: p.div_ceil(per),
            per_pose: per,
            got: data.rows.len(),
            rows: n,
            missing: o.null_space.len(),
            unobservable: format!(
                "{}{}",
                shown.join("; "),
                if more > 0 {
                    format!("; and {more} more")
                } else {
                    String::new()
                }
            ),
        });
    }
    let (f0, _) = problem.evaluate(&z0, false)?;
    let before = rms(&f0);
    let record = Arc::new(Mutex::new(Vec::new()));
    let iters = options.max_iterations;
    let run: Result<(DVector<f64>, u64, Option<TerminationReason>), argmin::core::Error> = (|| {
        let obs = Recorder(record.clone());
        macro_rules! go {
            ($solver:expr) => {{
                let res = Executor::new(Borrowed(&problem), $solver)
                    .configure(|s| s.param(z0.clone()).max_iters(iters))
                    .add_observer(obs, ObserverMode::Always)
                    .ctrlc(false)
                    .timer(false)
                    .run()?;
                let st = res.state();
                let reason = st.get_termination_reason().cloned();
                (
                    st.get_best_param().cloned().unwrap_or_else(|| z0.clone()),
                    st.get_iter(),
                    reason,
                )
            }};
        }
        Ok(match (options.regularisation, options.method) {
            (Regularisation::TruncatedSvd { tolerance }, _) => {
                go!(TruncatedGaussNewton::new(tolerance))
            }
            (_, Method::GaussNewton) => {
                let tol = 1e-12 * f0.norm().max(f64::MIN_POSITIVE);
                go!(GaussNewton::new().with_tolerance(tol)?)
            }
            (_, Method::LevenbergMarquardt) => {
                // Close to Gauss–Newton on well-posed identification problems.
                let mut lm = LevenbergMarquardt::default();
                lm.lambda_initial = 1e-6;
                lm.lambda_decrease = 10.0;
                go!(lm)
            }
        })
    })();
    let (z, iterations, reason, failure) = match run {
        Ok((z, it, reason)) => (z, it, reason, None),
        Err(e) => {
            let msg = if let Some(me) = e.downcast_ref::<ModelError>() {
                me.to_string()
            } else if let Some(ArgminError::InvalidParameter { text }) =
                e.downcast_ref::<ArgminError>()
            {
                format!("argmin Gauss-Newton: {text} (JᵀJ is singular: the free set is not identifiable from these poses; use `method` levenberg-marquardt or a regularisation)")
            } else {
                e.to_string()
            };
            // Fall back to the last recorded iterate, if any.
            let last = record
                .lock()
                .ok()
                .and_then(|v| v.last().map(|(i, z)| (*i, z.clone())));
            let (it, z) = last.unwrap_or((0, z0.clone()));
            (z, it, None, Some(msg))
        }
    };
    // Analyse the answer.
    let (f, j) = problem.evaluate(&z, true)?;
    let j = j.unwrap_or_default();
    let obs = observability::analyse(&j, &names, data.rows.len(), &options.observability)?;
    let faug = problem.with_prior(&z, f.clone());
    let jaug = problem.with_prior_jacobian(j.clone());
    let tol = match options.regularisation {
        Regularisation::TruncatedSvd { tolerance } => tolerance,
        _ => options.observability.rank_tolerance,
    };
    let step = truncated_step(&jaug, &faug, tol).ok_or_else(|| {
        CalibrationError::Linear("SVD of the identification Jacobian failed".into())
    })?;
    let final_step = step.amax();
    let deficient = obs.rank < p;
    // Standard errors from the residual variance.
    let undetermined: Vec<bool> = (0..p)
        .map(|c| {
            obs.null_vectors
                .iter()
                .any(|v| v[c].abs() > options.observability.coefficient_cutoff)
                && options.regularisation == Regularisation::None
        })
        .collect();
    let dof = n as i64 - obs.rank as i64;
    let std_errors: Vec<Option<f64>> = if dof > 0 {
        let sigma2 = f.norm_squared() / dof as f64;
        let svd = jaug.clone().svd(false, true);
        let vt = svd.v_t.as_ref();
        let smax = svd.singular_values.max();
        (0..p)
            .map(|c| {
                if undetermined[c] {
                    return None;
                }
                let vt = vt?;
                let mut var = 0.0;
                for (i, &s) in svd.singular_values.iter().enumerate() {
                    if s > tol * smax && s > 0.0 {
                        var += (vt[(i, c)] / s).powi(2);
                    }
                }
                Some(unknown_scale(c) * (sigma2 * var).sqrt())
            })
            .collect()
    } else {
        vec![None; p]
    };
    // Converged: the remaining Gauss–Newton step is below the tolerance, or
    // (with redundant data) below 1e-3 of every standard error, i.e. far
    // inside the statistical uncertainty of the answer.
    let within_noise = std_errors
        .iter()
        .zip(step.iter())
        .enumerate()
        .all(|(c, (se, d))| {
            let sc = unknown_scale(c);
            matches!(se, Some(se) if (d * sc).abs() <= 1e-3 * se)
        });
    let status = if let Some(message) = failure {
        IdentifyStatus::Failed { message }
    } else if final_step > options.step_tolerance && !within_noise {
        IdentifyStatus::NotConverged {
            step: final_step,
            reason: reason.map(|r| r.to_string()).unwrap_or_default(),
        }
    } else if deficient && options.regularisation == Regularisation::None {
        IdentifyStatus::RankDeficient {
            rank: obs.rank,
            parameters: p,
        }
    } else if deficient {
        IdentifyStatus::ConvergedRegularised
    } else {
        IdentifyStatus::Converged
    };
    let model = problem.model(&z)?;
    let target = problem.target_point(&z);
    let mut values = problem.free_values(&z);
    if let Some(t) = target {
        values.extend(t.iter());
    }
    if let Some([phg, rhg, phh, rhh]) = problem.frame_values(&z) {
        for v in [rhg, phg, rhh, phh] {
            values.extend(v.iter());
        }
    }
    let mut history = Vec::new();
    if options.history {
        history.push(IterationRecord {
            iteration: 0,
            residual_rms: before,
            free_values: problem.free_values(&z0),
        });
        let rec = record.lock().map(|v| v.clone()).unwrap_or_default();
        for (it, zi) in rec {
            if let Ok((fi, _)) = problem.evaluate(&zi, false) {
                history.push(IterationRecord {
                    iteration: it,
                    residual_rms: rms(&fi),
                    free_values: problem.free_values(&zi),
                });
            }
        }
    }
    Ok(Identification {
        model,
        names,
        free: free.to_vec(),
        values,
        std_errors,
        target,
        rank: obs.rank,
        condition_number: obs.condition_number,
        observability: obs,
        iterations,
        residual_rms_before: before,
        residual_rms_after: rms(&f),
        final_step,
        status,
        history,
        rows: n,
        gauge_fixed,
        kinds,
    })
}

/// What each unknown measures, in the order of [`Identification::names`]:
/// the free parameters' kinds, then the target point's three lengths, then
/// the frames' translations (lengths) and rotation vectors (angles).
fn unknown_kinds<M: KinematicModel + ?Sized>(
    model: &M,
    free: &[usize],
    positions: bool,
    frames: bool,
) -> Vec<crate::model::ParameterKind> {
    use crate::model::ParameterKind::{Angle, Length};
    let all = model.parameter_kinds();
    let mut kinds: Vec<_> = free.iter().map(|&k| all[k]).collect();
    if positions {
        kinds.extend([Length; 3]);
    }
    if frames {
        for _ in 0..2 {
            kinds.extend([Length, Length, Length, Angle, Angle, Angle]);
        }
    }
    kinds
}
