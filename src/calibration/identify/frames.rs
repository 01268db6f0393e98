//! Measurement frames: the tracker frame `G` (pose of {B} in the tracker's
//! frame) and the target frame `H` (a full-pose target in {P}) or the
//! target point `t` (position-only rows), found in closed form before the
//! joint least squares, and their Jacobian for observability analyses.
//!
//! **Registration** (a start from any tracker pose). The nominal model's
//! forward kinematics of each row's readings gives `X_j = (R_j, q_j)`;
//! a tracker measures `Y_j = G·X_j·H` (full poses) or `c_j = q_G + R_G·(q_j
//! + R_j·t)` (a point target).
//! - Full poses: `R_Y_j·R_Y_kᵀ = R_G·(R_j·R_kᵀ)·R_Gᵀ`, so the rotation
//!   vectors of the relative rotations of every pair satisfy
//!   `log(R_Y_j R_Y_kᵀ) = R_G·log(R_j R_kᵀ)`: `R_G` is their Horn/Kabsch
//!   rotation (SVD of the 3×3 correlation, with the determinant fixed);
//!   `R_H` the chordal mean of `(R_G R_j)ᵀ R_Y_j`; then `(q_G, ρ_H)` from
//!   the linear least squares `q_G + R_G R_j ρ_H = q_Y_j − R_G q_j`. With
//!   (almost) no rotation among the rows, `R_G` comes from the positions
//!   (Umeyama) instead.
//! - Positions: alternately the Kabsch rotation of the points
//!   `q_j + R_j t` onto `c_j` and the linear least squares for `(q_G, t)`,
//!   from `t = 0` (or `--target-offset`), until the rotation stops moving.
//!
//! The registration is exact on exact data; on noisy data it is the start
//! of the joint least squares, which then owns the answer.

use super::problem::{unit_weights, FrameUnknowns, Problem};
use super::ResidualKind;
use crate::calibration::measurements::{Measurements, Observation};
use crate::calibration::CalibrationError;
use crate::model::forward::forward_kinematics;
use crate::model::{FkOptions, KinematicModel};
use crate::pose::{log_so3, Pose};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Rotation3, Vector3, Vector6};
use rayon::prelude::*;

/// Names of the twelve measurement-frame unknowns of
/// [`identification_jacobian_with_frames`]: the tracker-to-{B} transform
/// `G` (`tracker.x/y/z` translation, `tracker.rx/ry/rz` rotation vector)
/// and the target-to-{P} transform `H` (`plate_target.*`). Position-only
/// rows use the first six (their target point is `target.x/y/z`).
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

/// The measurement frames: `tracker` = `G` (pose of {B} in the tracker
/// frame), `target` = `H` (target frame in {P}; for position-only rows its
/// translation is the target point and its rotation the identity).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frames {
    /// `G`.
    pub tracker: Pose,
    /// `H`.
    pub target: Pose,
}

impl Default for Frames {
    fn default() -> Self {
        Frames {
            tracker: Pose::identity(),
            target: Pose::identity(),
        }
    }
}

impl Frames {
    /// A tracker measurement of plate pose `x`: `G·X·H`.
    pub fn measure(&self, x: &Pose) -> Pose {
        let a = Pose::new(
            self.tracker.position + self.tracker.rotation * x.position,
            self.tracker.rotation * x.rotation,
        );
        Pose::new(
            a.position + a.rotation * self.target.position,
            a.rotation * self.target.rotation,
        )
    }

    /// The frame unknowns' start values `[ρ_g, φ_g, ρ_h, φ_h]`.
    pub(crate) fn unknowns(&self) -> [Vector3<f64>; 4] {
        [
            self.tracker.position,
            log_so3(self.tracker.rotation.matrix()),
            self.target.position,
            log_so3(self.target.rotation.matrix()),
        ]
    }
}

/// Kabsch/Horn: the rotation `R` minimising `Σ w‖b − R a‖²` over the
/// correlation `C = Σ w·b·aᵀ`; `None` when `C` has rank below 2.
fn kabsch(c: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let svd = c.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let s = svd.singular_values;
    let smax = s.max();
    let mut sorted = [s[0], s[1], s[2]];
    sorted.sort_by(|a, b| b.partial_cmp(a).unwrap_or(std::cmp::Ordering::Equal));
    if smax.is_nan() || smax <= 0.0 || sorted[1] < 1e-9 * smax {
        return None;
    }
    let d = (u * vt).determinant().signum();
    Some(u * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * vt)
}

/// Project a matrix onto the nearest rotation (chordal mean).
fn nearest_rotation(m: &Matrix3<f64>) -> Matrix3<f64> {
    kabsch(m).unwrap_or_else(Matrix3::identity)
}

/// Closed-form measurement frames of `data` against `model` (see the module
/// docs). `target_start` seeds the target point of position-only rows.
pub fn register<M: KinematicModel>(
    model: &M,
    data: &Measurements,
    fk: &FkOptions,
    target_start: Vector3<f64>,
) -> Result<Frames, CalibrationError> {
    let xs: Result<Vec<Pose>, _> = data
        .rows
        .par_iter()
        .map(|m| {
            forward_kinematics(
                model,
                &m.readings,
                Some(&model.default_start(&m.readings)),
                fk,
            )
            .map(|s| s.pose)
            .map_err(|e| super::problem::at_line(m, e))
        })
        .collect();
    let xs = xs?;
    let n = xs.len();
    if n < 3 {
        return Err(CalibrationError::BadInput(
            "frame registration needs at least 3 measurements".into(),
        ));
    }
    if data.all_poses() {
        let ys: Vec<Pose> = data.rows.iter().filter_map(|m| m.pose().copied()).collect();
        // Rotation of G from the relative rotations of all pairs (a stride
        // keeps it O(n·k) for large campaigns).
        let step = (n / 64).max(1);
        let mut c = Matrix3::zeros();
        for j in 0..n {
            for k in ((j + 1)..n).step_by(step) {
                let a = log_so3(&(xs[j].rotation.matrix() * xs[k].rotation.matrix().transpose()));
                let b = log_so3(&(ys[j].rotation.matrix() * ys[k].rotation.matrix().transpose()));
                c += b * a.transpose();
            }
        }
        let rg = match kabsch(&c) {
            Some(r) => r,
            None => position_rotation(&xs, &ys.iter().map(|y| y.position).collect::<Vec<_>>())?,
        };
        let mut mh = Matrix3::zeros();
        for (x, y) in xs.iter().zip(&ys) {
            mh += (rg * x.rotation.matrix()).transpose() * y.rotation.matrix();
        }
        let rh = nearest_rotation(&mh);
        // (q_G, ρ_H): q_G + R_G R_j ρ_H = q_Y_j − R_G q_j.
        let rows: Vec<(Matrix3<f64>, Vector3<f64>)> = xs
            .iter()
            .zip(&ys)
            .map(|(x, y)| (rg * x.rotation.matrix(), y.position - rg * x.position))
            .collect();
        let (qg, rho) = translations(&rows)?;
        Ok(Frames {
            tracker: Pose::new(qg, Rotation3::from_matrix_unchecked(rg)),
            target: Pose::new(rho, Rotation3::from_matrix_unchecked(rh)),
        })
    } else {
        let cs: Vec<Vector3<f64>> = data
            .rows
            .iter()
            .filter_map(|m| match m.observation {
                Observation::Position(c) => Some(c),
                Observation::Pose(_) => None,
            })
            .collect();
        if cs.len() != n {
            return Err(CalibrationError::BadInput(format!(
                "{}: rows mix full poses and position-only rows",
                data.file.display()
            )));
        }
        let mut t = target_start;
        let mut rg = Matrix3::identity();
        let mut qg = Vector3::zeros();
        for _ in 0..100 {
            let pts: Vec<Pose> = xs
                .iter()
                .map(|x| Pose::new(x.position + x.rotation * t, x.rotation))
                .collect();
            let r = position_rotation(&pts, &cs)?;
            let moved = (r - rg).norm();
            rg = r;
            let rows: Vec<(Matrix3<f64>, Vector3<f64>)> = xs
                .iter()
                .zip(&cs)
                .map(|(x, c)| (rg * x.rotation.matrix(), c - rg * x.position))
                .collect();
            let (q, tt) = translations(&rows)?;
            qg = q;
            t = tt;
            if moved < 1e-14 {
                break;
            }
        }
        Ok(Frames {
            tracker: Pose::new(qg, Rotation3::from_matrix_unchecked(rg)),
            target: Pose::new(t, Rotation3::identity()),
        })
    }
}

/// Umeyama (without scale): the rotation taking the centred points of `xs`
/// onto the centred `ys`.
fn position_rotation(xs: &[Pose], ys: &[Vector3<f64>]) -> Result<Matrix3<f64>, CalibrationError> {
    let n = xs.len() as f64;
    let mx = xs.iter().map(|x| x.position).sum::<Vector3<f64>>() / n;
    let my = ys.iter().sum::<Vector3<f64>>() / n;
    let mut c = Matrix3::zeros();
    for (x, y) in xs.iter().zip(ys) {
        c += (y - my) * (x.position - mx).transpose();
    }
    kabsch(&c).ok_or_else(|| {
        CalibrationError::BadInput(
            "the measured positions are (nearly) collinear: the tracker frame cannot be registered"
                .into(),
        )
    })
}

/// Least squares `[I, A_j]·(a, b) = y_j` over the rows `(A_j, y_j)`.
fn translations(
    rows: &[(Matrix3<f64>, Vector3<f64>)],
) -> Result<(Vector3<f64>, Vector3<f64>), CalibrationError> {
    let mut n = Matrix6::zeros();
    let mut r = Vector6::zeros();
    for (a, y) in rows {
        let mut m = nalgebra::Matrix3x6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(a);
        n += m.transpose() * m;
        r += m.transpose() * y;
    }
    // Rank-deficient (no rotation among the rows): the minimum-norm answer.
    let svd = n.svd(true, true);
    let x = svd
        .solve(&r, 1e-12 * svd.singular_values.max())
        .map_err(|e| CalibrationError::Linear(format!("frame registration: {e}")))?;
    Ok((
        Vector3::new(x[0], x[1], x[2]),
        Vector3::new(x[3], x[4], x[5]),
    ))
}

/// The scaled pose-residual Jacobian with the measurement frames as twelve
/// more unknowns (columns after the model's, named [`FRAME_NAMES`], scaled
/// by `1e-3·L` for translations and `1e-3` rad for rotations), at frames
/// equal to the identity (the tracker frame is {B}, the target frame {P}),
/// rotation rows multiplied by `rotation_weight` — the frames' columns of
/// the identification residual itself ([`super::problem`]), so the two
/// cannot disagree.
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
/// these 6 + 6 directions (`tests/observability.rs` asserts both).
/// `identify` fixes them itself ([`super::IdentifyOptions::frames`]).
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
    let l = model.characteristic_length();
    let problem = Problem {
        start: model,
        u0: model.parameters(),
        free,
        scales: free.iter().map(|&k| scales[k]).collect(),
        data: &data.rows,
        kind: ResidualKind::Pose,
        weights: unit_weights(ResidualKind::Pose, &data.rows, rotation_weight),
        fk: *fk,
        target: None,
        prior: None,
        frames: Some(FrameUnknowns {
            sl: 1e-3 * l,
            sa: 1e-3,
            start: Default::default(),
            count: 12,
        }),
        cache: Default::default(),
    };
    let z = DVector::zeros(problem.unknowns());
    Ok(problem.evaluate(&z, true)?.1.unwrap_or_default())
}
