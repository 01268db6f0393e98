//! The identification residual as an argmin least-squares problem: the
//! pose residual of eqs. (5.3)–(5.12), the inverse residual, position-only
//! rows, optional measurement frames and Tikhonov prior rows, every data
//! row multiplied by its weight (`1/σ` of its channel, times the square
//! root of its robust weight).

use crate::calibration::measurements::{Measurement, Observation};
use crate::calibration::residual::ResidualKind;
use crate::model::forward::forward_kinematics;
use crate::model::sensitivity::{pose_error_jacobian, twist_jacobian};
use crate::model::{FkOptions, KinematicModel, ModelError};
use crate::pose::Pose;
use argmin::core::{observers::Observe, IterState, Jacobian, Operator, State, KV};
use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Vector3};
use rayon::prelude::*;
use std::sync::{Arc, Mutex};

/// Measurements from which the residual and Jacobian are evaluated in
/// parallel (rayon); fewer are evaluated on the calling thread.
pub(crate) const PARALLEL_ROWS: usize = 64;

/// One measurement's residuals, (optionally) Jacobian rows, and the
/// model's pose by forward kinematics (pose residual).
type Block = (Vec<f64>, Option<DMatrix<f64>>, Option<Pose>);

/// The forward-kinematics poses of the last evaluation and its unknowns:
/// the Jacobian at the iterate whose residual was just evaluated (every
/// accepted Levenberg–Marquardt step) reuses them instead of solving the
/// forward kinematics again (issue 16 item 7; the poses depend on the
/// unknowns only, not on the row weights, so a change of weights between
/// passes keeps them valid). The same solves give the same bits.
#[derive(Debug, Default)]
pub(crate) struct FkCache(Mutex<Option<CachedPoses>>);

/// The unknowns and the poses solved at them.
type CachedPoses = (DVector<f64>, Vec<Option<Pose>>);

impl FkCache {
    fn get(&self, z: &DVector<f64>) -> Option<Vec<Option<Pose>>> {
        let guard = self.0.lock().ok()?;
        match guard.as_ref() {
            Some((key, poses)) if key == z => Some(poses.clone()),
            _ => None,
        }
    }

    fn put(&self, z: &DVector<f64>, poses: Vec<Option<Pose>>) {
        if let Ok(mut guard) = self.0.lock() {
            *guard = Some((z.clone(), poses));
        }
    }
}

/// The measurement frames as unknowns: `G` (pose of {B} in the tracker
/// frame, `(ρ_g, φ_g)`) and, for full-pose rows, `H` (target frame in {P},
/// `(ρ_h, φ_h)`); each value is `start + scale·z` (rotation vectors).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FrameUnknowns {
    /// Scale of the translations (length unit).
    pub sl: f64,
    /// Scale of the rotation vectors (radians).
    pub sa: f64,
    /// Start values `[ρ_g, φ_g, ρ_h, φ_h]`.
    pub start: [Vector3<f64>; 4],
    /// 12 (tracker and target frames) or 6 (tracker frame only:
    /// position-only rows, whose target offset is `target.*`).
    pub count: usize,
}

/// The least-squares problem handed to argmin.
pub(crate) struct Problem<'a, M> {
    pub start: &'a M,
    pub u0: DVector<f64>,
    pub free: &'a [usize],
    pub scales: Vec<f64>,
    pub data: &'a [Measurement],
    pub kind: ResidualKind,
    /// Weight of every data row (residual order).
    pub weights: Vec<f64>,
    pub fk: FkOptions,
    /// Target point unknowns (position rows): start and scale.
    pub target: Option<(Vector3<f64>, f64)>,
    /// Tikhonov: `√w` and `(u⁰_F − u^n_F)/s`, per free parameter; a
    /// parameter with a zero prior width is held (not free) instead.
    pub prior: Option<(f64, DVector<f64>)>,
    /// Measurement frames as unknowns (after the free parameters and target).
    pub frames: Option<FrameUnknowns>,
    /// The last evaluation's forward kinematics.
    pub cache: FkCache,
}

/// `I + a·K + b·K²` with `K = [φ]×`, `a = ±(1 − cos θ)/θ²`,
/// `b = (θ − sin θ)/θ³`: the left (`+`) or right (`−`) Jacobian of SO(3).
fn so3_jacobian(phi: &Vector3<f64>, left: bool) -> Matrix3<f64> {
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
    Matrix3::identity() + k * a + k * k * b
}

fn compose(a: &Pose, b: &Pose) -> Pose {
    Pose::new(
        a.position + a.rotation * b.position,
        a.rotation * b.rotation,
    )
}

fn inverse(a: &Pose) -> Pose {
    let r = a.rotation.inverse();
    Pose::new(-(r * a.position), r)
}

/// The weights of the unweighted residual of the crate's convention before
/// noise models: positions 1, rotations `rotation_weight` (length per
/// radian), readings 1.
pub(crate) fn unit_weights(
    kind: ResidualKind,
    data: &[Measurement],
    rotation_weight: f64,
) -> Vec<f64> {
    let mut w = Vec::with_capacity(6 * data.len());
    for m in data {
        for &c in crate::calibration::noise::row_channels(kind, &m.observation) {
            w.push(match c {
                crate::calibration::noise::Channel::Rotation => rotation_weight,
                _ => 1.0,
            });
        }
    }
    w
}

impl<M: KinematicModel + Clone> Problem<'_, M> {
    pub fn unknowns(&self) -> usize {
        self.free.len()
            + if self.target.is_some() { 3 } else { 0 }
            + self.frames.map_or(0, |f| f.count)
    }

    /// Index of the first frame unknown.
    fn frame_offset(&self) -> usize {
        self.free.len() + if self.target.is_some() { 3 } else { 0 }
    }

    /// The frame values `[ρ_g, φ_g, ρ_h, φ_h]` at `z` (`H` the identity for
    /// 6 frame unknowns).
    pub fn frame_values(&self, z: &DVector<f64>) -> Option<[Vector3<f64>; 4]> {
        let o = self.frame_offset();
        self.frames.map(|f| {
            let v = |k: usize, s: f64| {
                if 3 * k < f.count {
                    f.start[k] + s * Vector3::new(z[o + 3 * k], z[o + 3 * k + 1], z[o + 3 * k + 2])
                } else {
                    f.start[k]
                }
            };
            [v(0, f.sl), v(1, f.sa), v(2, f.sl), v(3, f.sa)]
        })
    }

    /// Scale of unknown `c` (model units per scaled unit).
    pub fn unknown_scale(&self, c: usize) -> f64 {
        let nf = self.free.len();
        if c < nf {
            return self.scales[c];
        }
        let o = self.frame_offset();
        match (self.target, self.frames) {
            (Some((_, s)), _) if c < o => s,
            (_, Some(f)) => {
                if ((c - o) / 3) % 2 == 1 {
                    f.sa
                } else {
                    f.sl
                }
            }
            _ => 1.0,
        }
    }

    pub fn rows_of(&self, m: &Measurement) -> usize {
        crate::calibration::noise::row_channels(self.kind, &m.observation).len()
    }

    pub fn data_rows(&self) -> usize {
        self.data.iter().map(|m| self.rows_of(m)).sum()
    }

    pub fn free_values(&self, z: &DVector<f64>) -> Vec<f64> {
        self.free
            .iter()
            .enumerate()
            .map(|(i, &k)| self.u0[k] + self.scales[i] * z[i])
            .collect()
    }

    pub fn model(&self, z: &DVector<f64>) -> Result<M, ModelError> {
        let mut u = self.u0.clone();
        for (i, &k) in self.free.iter().enumerate() {
            u[k] += self.scales[i] * z[i];
        }
        self.start.with_parameters(&u)
    }

    pub fn target_point(&self, z: &DVector<f64>) -> Option<Vector3<f64>> {
        self.target.map(|(t0, s)| {
            let n = self.free.len();
            t0 + s * Vector3::new(z[n], z[n + 1], z[n + 2])
        })
    }

    /// Weighted data residuals and, when asked, the weighted Jacobian
    /// (both without prior rows).
    pub fn evaluate(
        &self,
        z: &DVector<f64>,
        jacobian: bool,
    ) -> Result<(DVector<f64>, Option<DMatrix<f64>>), ModelError> {
        let model = self.model(z)?;
        let target = self.target_point(z);
        let frames_now = self.frame_values(z);
        let p = self.unknowns();
        let cached = self.cache.get(z);
        let known = |k: usize| cached.as_ref().and_then(|c| c.get(k).copied().flatten());
        let one = |(k, m): (usize, &Measurement)| {
            self.block(&model, target, frames_now, m, jacobian, known(k))
        };
        // In parallel only where it pays: a measurement's block costs a few
        // µs, rayon's fork and join about as much as a few blocks, and a
        // 28-pose campaign (the seed's Case 2) was no faster on 2 threads.
        let blocks: Result<Vec<Block>, ModelError> = if self.data.len() >= PARALLEL_ROWS {
            self.data.par_iter().enumerate().map(one).collect()
        } else {
            self.data.iter().enumerate().map(one).collect()
        };
        let blocks = blocks?;
        if cached.is_none() {
            self.cache.put(z, blocks.iter().map(|b| b.2).collect());
        }
        let n = self.data_rows();
        let mut f = DVector::zeros(n);
        let mut j = jacobian.then(|| DMatrix::zeros(n, p));
        let mut at = 0;
        for (fb, jb, _) in &blocks {
            let per = fb.len();
            for r in 0..per {
                let w = self.weights[at + r];
                f[at + r] = w * fb[r];
                if let (Some(j), Some(jb)) = (j.as_mut(), jb) {
                    for c in 0..p {
                        j[(at + r, c)] = w * jb[(r, c)];
                    }
                }
            }
            at += per;
        }
        Ok((f, j))
    }

    /// The unweighted residual `measured − model` of one measurement
    /// (rotation rows in radians) and its Jacobian; `known` is the model's
    /// pose by forward kinematics when the cache has it.
    fn block(
        &self,
        model: &M,
        target: Option<Vector3<f64>>,
        frames_now: Option<[Vector3<f64>; 4]>,
        m: &Measurement,
        jacobian: bool,
        known: Option<Pose>,
    ) -> Result<Block, ModelError> {
        let solve_fk = |start: &Pose| -> Result<Pose, ModelError> {
            match known {
                Some(x) => Ok(x),
                None => Ok(
                    forward_kinematics(model, &m.readings, Some(start), &self.fk)
                        .map_err(|e| at_line(m, e))?
                        .pose,
                ),
            }
        };
        let p = self.unknowns();
        let fo = self.frame_offset();
        match (self.kind, &m.observation) {
            (ResidualKind::Inverse, Observation::Pose(pose)) => {
                let r = model.readings(pose)?;
                let f: Vec<f64> = (0..6).map(|i| m.readings[i] - r[i]).collect();
                let j = if jacobian {
                    let ju = model.parameter_jacobian(pose)?;
                    Some(DMatrix::from_fn(6, p, |row, c| {
                        if c < self.free.len() {
                            -ju[(row, self.free[c])] * self.scales[c]
                        } else {
                            0.0
                        }
                    }))
                } else {
                    None
                };
                Ok((f, j, None))
            }
            (ResidualKind::Pose, Observation::Pose(measured)) if self.frames.is_some() => {
                let [rhg, phg, rhh, phh] = frames_now.unwrap_or_default();
                let g = Pose::new(rhg, Rotation3::new(phg));
                let h = Pose::new(rhh, Rotation3::new(phh));
                let start = compose(&compose(&inverse(&g), measured), &inverse(&h));
                let x = solve_fk(&start)?;
                let y = compose(&compose(&g, &x), &h);
                let e = y.deviation_to(measured);
                let f = e.iter().copied().collect();
                let j = if jacobian {
                    let fr = self.frames.unwrap_or(FrameUnknowns {
                        sl: 1.0,
                        sa: 1.0,
                        start: Default::default(),
                        count: 12,
                    });
                    let (sl, sa) = (fr.sl, fr.sa);
                    let jx = pose_error_jacobian(model, &x, Some(self.free), Some(&self.scales))?;
                    let rh = h.rotation.matrix();
                    let ry = y.rotation.matrix();
                    let n = self.free.len();
                    let mut j = DMatrix::zeros(6, p);
                    let mut put = |c: usize, dr: Vector3<f64>, dp: Vector3<f64>| {
                        for r in 0..3 {
                            j[(r, c)] = -dp[r];
                            j[(r + 3, c)] = -dr[r];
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
                        put(fo + k, Vector3::zeros(), ry.transpose() * e * sl);
                        // φ_g: ε = J_l dφ, (R_yᵀ ε, R_yᵀ(ε × (q_y − ρ_g))).
                        let eps = jl * e * sa;
                        put(
                            fo + 3 + k,
                            ry.transpose() * eps,
                            ry.transpose() * eps.cross(&(y.position - g.position)),
                        );
                        // ρ_h: (0, R_hᵀ dρ).
                        put(fo + 6 + k, Vector3::zeros(), rh.transpose() * e * sl);
                        // φ_h: (J_r dφ, 0).
                        put(fo + 9 + k, jr * e * sa, Vector3::zeros());
                    }
                    Some(j)
                } else {
                    None
                };
                Ok((f, j, Some(x)))
            }
            (ResidualKind::Pose, Observation::Pose(measured)) => {
                let x = solve_fk(measured)?;
                let e = x.deviation_to(measured);
                let f = e.iter().copied().collect();
                let j = if jacobian {
                    let mut je =
                        pose_error_jacobian(model, &x, Some(self.free), Some(&self.scales))?;
                    je.neg_mut();
                    if je.ncols() < p {
                        let mut full = DMatrix::zeros(6, p);
                        full.view_mut((0, 0), (6, je.ncols())).copy_from(&je);
                        je = full;
                    }
                    Some(je)
                } else {
                    None
                };
                Ok((f, j, Some(x)))
            }
            (ResidualKind::Pose, Observation::Position(c)) => {
                let t = target.unwrap_or_default();
                let x = match known {
                    Some(x) => x,
                    None => solve_fk(&model.default_start(&m.readings))?,
                };
                let rt = x.rotation * t;
                let (rg, qg, phg) = match frames_now {
                    Some([rhg, phg, _, _]) => (*Rotation3::new(phg).matrix(), rhg, phg),
                    None => (Matrix3::identity(), Vector3::zeros(), Vector3::zeros()),
                };
                let yb = x.position + rt;
                let pred = qg + rg * yb;
                let f = vec![c.x - pred.x, c.y - pred.y, c.z - pred.z];
                let j = if jacobian {
                    let tw = twist_jacobian(model, &x, Some(self.free), Some(&self.scales))?;
                    let mut j = DMatrix::zeros(3, p);
                    for col in 0..tw.ncols() {
                        let v = Vector3::new(tw[(0, col)], tw[(1, col)], tw[(2, col)]);
                        let om = Vector3::new(tw[(3, col)], tw[(4, col)], tw[(5, col)]);
                        let d = rg * (v + om.cross(&rt));
                        for r in 0..3 {
                            j[(r, col)] = -d[r];
                        }
                    }
                    let s = self.target.map_or(1.0, |t| t.1);
                    let rm = rg * x.rotation.matrix();
                    let n = self.free.len();
                    for a in 0..3 {
                        for r in 0..3 {
                            j[(r, n + a)] = -rm[(r, a)] * s;
                        }
                    }
                    if let Some(fr) = self.frames {
                        let jl = so3_jacobian(&phg, true);
                        let ry = rg * yb;
                        for k in 0..3 {
                            let mut e = Vector3::zeros();
                            e[k] = 1.0;
                            j[(k, fo + k)] = -fr.sl;
                            let d = (jl * e * fr.sa).cross(&ry);
                            for r in 0..3 {
                                j[(r, fo + 3 + k)] = -d[r];
                            }
                        }
                    }
                    Some(j)
                } else {
                    None
                };
                Ok((f, j, Some(x)))
            }
            (ResidualKind::Inverse, Observation::Position(_)) => Err(ModelError::BadInput(
                "the inverse residual needs full poses; position-only rows need `residual` pose"
                    .into(),
            )),
        }
    }

    pub fn with_prior(&self, z: &DVector<f64>, f: DVector<f64>) -> DVector<f64> {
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

    pub fn with_prior_jacobian(&self, j: DMatrix<f64>) -> DMatrix<f64> {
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
pub(crate) struct Borrowed<'p, P>(pub &'p P);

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

/// The iterates seen by the observer: (iteration, scaled parameters, RMS
/// of the unweighted data residual when the solver's state holds it).
pub(crate) type Iterates = Arc<Mutex<Vec<(u64, DVector<f64>, Option<f64>)>>>;

/// Records the parameter vector of every iteration, numbered from the
/// iterations of earlier passes (the second field), and the RMS of its
/// data residual from the state's residuals divided by the pass's row
/// weights (the third field), so the history needs no evaluation of its own.
pub(crate) struct Recorder(pub Iterates, pub u64, pub Vec<f64>);

impl Observe<St> for Recorder {
    fn observe_iter(&mut self, state: &St, _kv: &KV) -> Result<(), argmin::core::Error> {
        if let (Some(p), Ok(mut v)) = (state.get_param(), self.0.lock()) {
            let w = &self.2;
            let rms = state
                .get_residuals()
                .filter(|r| r.len() >= w.len() && !w.is_empty())
                .map(|r| {
                    let ss: f64 = (0..w.len()).map(|i| (r[i] / w[i]).powi(2)).sum();
                    (ss / w.len() as f64).sqrt()
                });
            v.push((self.1 + state.get_iter(), p.clone(), rms));
        }
        Ok(())
    }
}

/// A model error of one measurement, naming its line.
pub(crate) fn at_line(m: &Measurement, e: ModelError) -> ModelError {
    ModelError::BadInput(format!(
        "measurement on line {}: the readings are inconsistent with the model: {e}",
        m.line
    ))
}
