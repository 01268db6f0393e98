//! Poses of the moving plate: position of the plate centre and orientation,
//! with the dissertation's roll/pitch/yaw convention and the pose deviation
//! of eqs. (5.5)–(5.7) ([`Pose::deviation_to`], [`PoseDeviation`]).
//!
//! One order for every 6-vector of the crate: translation first. Twists are
//! `(v, ω)`, pose deviations `(δp, δr)`, pose vectors
//! `[x, y, z, roll, pitch, yaw]`. This holds for every Jacobian and residual
//! built on them too: identification and selection Jacobians, calibration
//! residuals, observability, compensation and accuracy. The dissertation
//! writes the deviation `δx = (δr, δp)`, rotation first (eqs. 5.5–5.7, 5.11);
//! where a doc cites those equations its rows are the seed's, reordered.

use nalgebra::{Matrix3, Matrix4, Rotation3, UnitQuaternion, Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// Pose of the plate frame {P} in the base frame {B}: `x_B = R x_P + q`.
///
/// The orientation convention is the seed's: roll, pitch and yaw are
/// rotations about Z, Y and X, `R = Rz(roll)·Ry(pitch)·Rx(yaw)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position `q` of the plate centre in {B}.
    pub position: Vector3<f64>,
    /// Orientation `R` of {P} relative to {B}.
    pub rotation: Rotation3<f64>,
}

/// `exp([ω]×)`, the rotation by `|ω|` about `ω/|ω|`: a named wrapper over
/// nalgebra's `Rotation3::new` (Rodrigues' formula; identity for `ω = 0`).
#[inline]
pub fn exp_so3(w: &Vector3<f64>) -> Matrix3<f64> {
    Rotation3::new(*w).into_inner()
}

/// The rotation vector `ω` with `exp([ω]×) = M`, `|ω| ≤ π`, accurate to
/// rounding for every angle: the angle is `atan2(|vee(M − Mᵀ)|/2, (tr M − 1)/2)`
/// (nalgebra's `scaled_axis` takes an `acos` of the trace and loses half the
/// digits of small angles); near π the axis comes from the symmetric part.
pub fn log_so3(m: &Matrix3<f64>) -> Vector3<f64> {
    let sv = Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    ) * 0.5;
    let s = sv.norm();
    let c = (m.trace() - 1.0) * 0.5;
    let theta = s.atan2(c);
    if theta < 1e-4 {
        return sv * (1.0 + theta * theta / 6.0);
    }
    if theta < 3.0 {
        return sv * (theta / s);
    }
    // Near π: M + Mᵀ ≈ 2(1 − cos θ)aaᵀ + 2cos θ·I; take the best-conditioned column.
    let b = (m + m.transpose()) * 0.5 - Matrix3::identity() * c;
    let k = (0..3)
        .max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)]))
        .unwrap_or(0);
    let mut a = b.column(k).into_owned();
    a /= a.norm().max(f64::MIN_POSITIVE);
    if a.dot(&sv) < 0.0 {
        a = -a;
    }
    a * theta
}

/// `Rz(roll)·Ry(pitch)·Rx(yaw)`, the dissertation's roll (about Z), pitch
/// (about Y), yaw (about X) in radians: a named wrapper over nalgebra's
/// `Rotation3::from_euler_angles`, whose own names run the other way round
/// (its "roll" is about X), hence the swapped arguments.
#[inline]
pub fn rotation_from_rpy(roll: f64, pitch: f64, yaw: f64) -> Rotation3<f64> {
    Rotation3::from_euler_angles(yaw, pitch, roll)
}

/// Inverse of [`rotation_from_rpy`]: `(roll, pitch, yaw)` in radians with
/// pitch in [−π/2, π/2]. At gimbal lock (|pitch| = π/2) yaw is set to 0.
///
/// Not nalgebra's `Rotation3::euler_angles`, on purpose: that takes
/// `pitch = −asin(m₂₀)`, which loses digits as |pitch| nears 90° (the
/// derivative of `asin` grows without bound; at 89.9999° it is already
/// about 1e-11 rad off), while `atan2(−m₂₀, hypot(m₀₀, m₁₀))` stays
/// accurate to rounding (test `rpy_is_accurate_near_gimbal_lock`).
pub fn rpy_from_rotation(r: &Rotation3<f64>) -> (f64, f64, f64) {
    let m = r.matrix();
    let cb = m[(0, 0)].hypot(m[(1, 0)]);
    let pitch = (-m[(2, 0)]).atan2(cb);
    if cb > 1e-12 {
        (
            m[(1, 0)].atan2(m[(0, 0)]),
            pitch,
            m[(2, 1)].atan2(m[(2, 2)]),
        )
    } else {
        // R = Rz(roll ∓ yaw)·Ry(±π/2): only the combination is defined.
        ((-m[(0, 1)]).atan2(m[(1, 1)]), pitch, 0.0)
    }
}

/// The matrix `E` with `ω = E·(roll', pitch', yaw')`: angular velocity in {B}
/// produced by rates of the seed's roll (Z), pitch (Y), yaw (X) angles.
pub fn rpy_rate_matrix(roll: f64, pitch: f64) -> Matrix3<f64> {
    let (sa, ca) = roll.sin_cos();
    let (sb, cb) = pitch.sin_cos();
    // columns: z, Rz(roll)·y, Rz(roll)·Ry(pitch)·x
    Matrix3::new(0.0, -sa, ca * cb, 0.0, ca, sa * cb, 1.0, 0.0, -sb)
}

impl Pose {
    /// The plate at the base origin with no rotation.
    pub fn identity() -> Self {
        Pose {
            position: Vector3::zeros(),
            rotation: Rotation3::identity(),
        }
    }

    /// Pose from position and rotation.
    pub fn new(position: Vector3<f64>, rotation: Rotation3<f64>) -> Self {
        Pose { position, rotation }
    }

    /// Pose from position and the seed's roll (Z), pitch (Y), yaw (X) in radians.
    pub fn from_rpy(x: f64, y: f64, z: f64, roll: f64, pitch: f64, yaw: f64) -> Self {
        Pose {
            position: Vector3::new(x, y, z),
            rotation: rotation_from_rpy(roll, pitch, yaw),
        }
    }

    /// Pose from position and roll (Z), pitch (Y), yaw (X) in degrees.
    pub fn from_rpy_deg(x: f64, y: f64, z: f64, roll: f64, pitch: f64, yaw: f64) -> Self {
        Self::from_rpy(
            x,
            y,
            z,
            roll.to_radians(),
            pitch.to_radians(),
            yaw.to_radians(),
        )
    }

    /// Pose from the 6-vector `[x, y, z, roll, pitch, yaw]` (radians).
    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self::from_rpy(v[0], v[1], v[2], v[3], v[4], v[5])
    }

    /// The 6-vector `[x, y, z, roll, pitch, yaw]` (radians).
    pub fn to_vector(&self) -> Vector6<f64> {
        let (r, p, y) = self.rpy();
        Vector6::new(self.position.x, self.position.y, self.position.z, r, p, y)
    }

    /// `[x, y, z, roll_deg, pitch_deg, yaw_deg]`, the CSV and command-line form.
    pub fn to_array_deg(&self) -> [f64; 6] {
        let (r, p, y) = self.rpy();
        [
            self.position.x,
            self.position.y,
            self.position.z,
            r.to_degrees(),
            p.to_degrees(),
            y.to_degrees(),
        ]
    }

    /// Pose from position and a unit quaternion.
    pub fn from_quaternion(position: Vector3<f64>, q: &UnitQuaternion<f64>) -> Self {
        Pose {
            position,
            rotation: q.to_rotation_matrix(),
        }
    }

    /// Orientation as a unit quaternion (w ≥ 0).
    pub fn quaternion(&self) -> UnitQuaternion<f64> {
        let q = UnitQuaternion::from_rotation_matrix(&self.rotation);
        if q.w < 0.0 {
            UnitQuaternion::new_unchecked(-q.into_inner())
        } else {
            q
        }
    }

    /// Roll (Z), pitch (Y), yaw (X) in radians; see [`rpy_from_rotation`].
    pub fn rpy(&self) -> (f64, f64, f64) {
        rpy_from_rotation(&self.rotation)
    }

    /// `|cos(pitch)|`: how far the pose is from the roll/yaw singularity of
    /// the seed's angles at pitch ±90° (where [`rpy_rate_matrix`] is
    /// singular, roll and yaw are no longer separate, and anything
    /// differentiated through the angles is unbounded). 1 at pitch 0.
    pub fn angle_singularity_margin(&self) -> f64 {
        self.rpy().1.cos().abs()
    }

    /// The 4×4 homogeneous transform `X = [R q; 0 1]`.
    pub fn homogeneous(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(self.rotation.matrix());
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.position);
        m
    }

    /// The pose moved by a twist `(v, ω)` expressed in {B}:
    /// `q' = q + v`, `R' = exp([ω]×)·R`. This is the update the forward
    /// kinematics solvers use; the manipulator Jacobian is taken with
    /// respect to the same twist.
    pub fn moved_by(&self, twist: &Vector6<f64>) -> Self {
        let v = Vector3::new(twist[0], twist[1], twist[2]);
        let w = Vector3::new(twist[3], twist[4], twist[5]);
        Pose {
            position: self.position + v,
            rotation: Rotation3::from_matrix_unchecked(exp_so3(&w) * self.rotation.matrix()),
        }
    }

    /// Pose deviation of eqs. (5.5)–(5.7) from this (commanded or computed)
    /// pose `X` to a `measured` (or reached) pose `Xᵐ`, as the 6-vector
    /// `(δp, δr)`: **translation first**, the order of every 6-vector of
    /// this crate (twists `(v, ω)`, poses `[x, y, z, roll, pitch, yaw]`).
    /// The dissertation writes `δx = (δr, δp)` (eq. 5.5); swap the halves to
    /// compare with it.
    ///
    /// `ΔX = X⁻¹(Xᵐ − X)` gives `ΔR = RᵀRᵐ − I` and `δp = Rᵀ(qᵐ − q)`;
    /// `δr` is read from the skew-symmetric part of `ΔR` (eq. 5.6, with `S`
    /// of eq. 5.7). Both parts are expressed in the plate frame of `X`.
    /// The result is first order in the deviation, as in the dissertation;
    /// see [`Pose::exact_deviation_to`] for the exact rotation vector and
    /// [`PoseDeviation`] for the named components.
    pub fn deviation_to(&self, measured: &Pose) -> Vector6<f64> {
        let rt = self.rotation.matrix().transpose();
        let dr = rt * measured.rotation.matrix();
        let dp = rt * (measured.position - self.position);
        Vector6::new(
            dp.x,
            dp.y,
            dp.z,
            0.5 * (dr[(2, 1)] - dr[(1, 2)]),
            0.5 * (dr[(0, 2)] - dr[(2, 0)]),
            0.5 * (dr[(1, 0)] - dr[(0, 1)]),
        )
    }

    /// Exact pose deviation `(Rᵀ(qᵐ − q), log(RᵀRᵐ))` in the plate frame of
    /// this pose, in the order of [`Pose::deviation_to`]: the rotation
    /// vector instead of the first-order skew part.
    pub fn exact_deviation_to(&self, measured: &Pose) -> Vector6<f64> {
        let w = log_so3(&(self.rotation.matrix().transpose() * measured.rotation.matrix()));
        let dp = self.rotation.inverse() * (measured.position - self.position);
        Vector6::new(dp.x, dp.y, dp.z, w.x, w.y, w.z)
    }

    /// Distance between positions.
    pub fn position_distance(&self, other: &Pose) -> f64 {
        (self.position - other.position).norm()
    }

    /// Angle of the relative rotation `M = RᵀR_other` (radians), computed as
    /// `atan2(|vee(M − Mᵀ)|/2, (tr M − 1)/2)`, accurate to rounding also for
    /// tiny angles (the `acos` of the trace loses half the digits there).
    pub fn rotation_distance(&self, other: &Pose) -> f64 {
        let m = self.rotation.matrix().transpose() * other.rotation.matrix();
        let s = Vector3::new(
            m[(2, 1)] - m[(1, 2)],
            m[(0, 2)] - m[(2, 0)],
            m[(1, 0)] - m[(0, 1)],
        )
        .norm()
            * 0.5;
        let c = (m.trace() - 1.0) * 0.5;
        s.atan2(c)
    }
}

/// Serialisable form of a pose, as written in JSON: position and roll (Z),
/// pitch (Y), yaw (X) in degrees, plus the quaternion `[w, x, y, z]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct PoseRecord {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub roll_deg: f64,
    pub pitch_deg: f64,
    pub yaw_deg: f64,
    pub quaternion_wxyz: [f64; 4],
}

impl From<&Pose> for PoseRecord {
    fn from(p: &Pose) -> Self {
        let a = p.to_array_deg();
        let q = p.quaternion();
        PoseRecord {
            x: a[0],
            y: a[1],
            z: a[2],
            roll_deg: a[3],
            pitch_deg: a[4],
            yaw_deg: a[5],
            quaternion_wxyz: [q.w, q.i, q.j, q.k],
        }
    }
}

/// The named components of a pose deviation (eqs. 5.5–5.7) from a
/// commanded pose `x_n` to the reached pose `x_a`, in the plate frame of
/// `x_n`, named as in the dissertation's figures (not an error type: a
/// measured quantity).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PoseDeviation {
    /// `δp_x` (length unit).
    pub dx: f64,
    /// `δp_y`.
    pub dy: f64,
    /// `δp_z`.
    pub dz: f64,
    /// `dl = |δp|`.
    pub dl: f64,
    /// `dR`: rotation about Z (radians), `δr_z`.
    pub d_roll: f64,
    /// `dP`: about Y, `δr_y`.
    pub d_pitch: f64,
    /// `dY`: about X, `δr_x`.
    pub d_yaw: f64,
}

impl PoseDeviation {
    /// Names of the components in the order of [`PoseDeviation::to_array`].
    pub const NAMES: [&'static str; 7] = ["dx", "dy", "dz", "dl", "dR", "dP", "dY"];

    /// From `(δp, δr)` as returned by [`Pose::deviation_to`].
    pub fn from_vector(e: &Vector6<f64>) -> Self {
        PoseDeviation {
            dx: e[0],
            dy: e[1],
            dz: e[2],
            dl: (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt(),
            d_roll: e[5],
            d_pitch: e[4],
            d_yaw: e[3],
        }
    }

    /// The deviation from `commanded` to `reached`.
    pub fn between(commanded: &Pose, reached: &Pose) -> Self {
        Self::from_vector(&commanded.deviation_to(reached))
    }

    /// `[dx, dy, dz, dl, dR, dP, dY]`.
    pub fn to_array(&self) -> [f64; 7] {
        [
            self.dx,
            self.dy,
            self.dz,
            self.dl,
            self.d_roll,
            self.d_pitch,
            self.d_yaw,
        ]
    }

    /// Largest of `|dR|, |dP|, |dY|` (radians).
    pub fn max_angle(&self) -> f64 {
        self.d_roll
            .abs()
            .max(self.d_pitch.abs())
            .max(self.d_yaw.abs())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn rz(a: f64) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&Vector3::z_axis(), a)
    }
    fn ry(a: f64) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&Vector3::y_axis(), a)
    }
    fn rx(a: f64) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&Vector3::x_axis(), a)
    }

    #[test]
    fn rpy_is_z_y_x_product() {
        let (a, b, c) = (0.3, -0.7, 1.1);
        let r = rotation_from_rpy(a, b, c);
        let expect = rz(a) * ry(b) * rx(c);
        assert!((r.matrix() - expect.matrix()).norm() < 1e-15);
        let (a2, b2, c2) = rpy_from_rotation(&r);
        assert!((a - a2).abs() < 1e-14 && (b - b2).abs() < 1e-14 && (c - c2).abs() < 1e-14);
    }

    #[test]
    fn gimbal_lock_roundtrip_keeps_rotation() {
        let r = rotation_from_rpy(0.4, FRAC_PI_2, 0.25);
        let (a, b, c) = rpy_from_rotation(&r);
        let back = rotation_from_rpy(a, b, c);
        assert!(r.angle_to(&back) < 1e-7);
    }

    #[test]
    fn rate_matrix_matches_finite_differences() {
        let (a, b, c) = (0.3, -0.4, 0.9);
        let e = rpy_rate_matrix(a, b);
        let r0 = rotation_from_rpy(a, b, c);
        let h = 1e-7;
        for k in 0..3 {
            let mut d = [a, b, c];
            d[k] += h;
            let r1 = rotation_from_rpy(d[0], d[1], d[2]);
            let w = log_so3(&(r1 * r0.inverse()).into_inner()) / h;
            assert!((w - e.column(k)).norm() < 1e-6, "column {k}");
        }
    }

    #[test]
    fn exp_so3_matches_axis_angle() {
        for w in [
            Vector3::new(0.3, -0.2, 0.9),
            Vector3::new(1e-6, 2e-6, -3e-6),
            Vector3::new(1e-3, 0.0, 0.0),
            Vector3::zeros(),
        ] {
            let expect = Rotation3::new(w);
            assert!((exp_so3(&w) - expect.matrix()).norm() < 1e-15, "{w}");
        }
    }

    #[test]
    fn log_so3_inverts_exp_so3() {
        for w in [
            Vector3::new(0.3, -0.2, 0.9),
            Vector3::new(1e-9, 2e-9, -3e-9),
            Vector3::new(2e-5, 0.0, 1e-5),
            Vector3::new(0.0, 3.1, 0.0),
            Vector3::new(1.8, -1.8, 1.2),
        ] {
            let back = log_so3(&exp_so3(&w));
            assert!(
                (back - w).norm() < 1e-13 * w.norm().max(1e-3),
                "{w} -> {back}"
            );
        }
    }

    #[test]
    fn rpy_is_accurate_near_gimbal_lock() {
        let (a, c) = (0.3, -0.2);
        for b in [89.9999f64.to_radians(), -89.99999f64.to_radians(), 0.7] {
            let r = rotation_from_rpy(a, b, c);
            let (a2, b2, c2) = rpy_from_rotation(&r);
            assert!((b2 - b).abs() < 1e-15, "pitch {b}: {b2}");
            assert!((a2 - a).abs() < 1e-9 && (c2 - c).abs() < 1e-9);
        }
        // nalgebra's asin-based pitch is measurably worse there, which is why
        // rpy_from_rotation keeps its own formula.
        let b = 89.9999f64.to_radians();
        let r = rotation_from_rpy(a, b, c);
        let worst = (r.euler_angles().1 - b).abs();
        assert!(worst > 1e-13, "{worst}");
    }

    #[test]
    fn pose_deviation_names_follow_the_dissertation() {
        let e = PoseDeviation::from_vector(&Vector6::new(3.0, 4.0, 0.0, 0.1, 0.2, 0.3));
        assert_eq!((e.d_yaw, e.d_pitch, e.d_roll), (0.1, 0.2, 0.3));
        assert_eq!(e.dl, 5.0);
        assert_eq!(e.to_array()[3], 5.0);
        let x = Pose::from_rpy_deg(0.0, 0.0, 5.0, 0.0, 0.0, 0.0);
        let y = Pose::from_rpy_deg(0.1, 0.0, 5.0, 0.0, 0.0, 0.0);
        assert_eq!(PoseDeviation::between(&x, &y).dx, 0.1);
    }

    #[test]
    fn quaternion_roundtrip() {
        let p = Pose::from_rpy_deg(1.0, 2.0, 3.0, 10.0, -20.0, 30.0);
        let q = p.quaternion();
        let p2 = Pose::from_quaternion(p.position, &q);
        assert!(p.rotation_distance(&p2) < 1e-14);
        let turned = Pose::new(
            p.position,
            p.rotation * Rotation3::from_axis_angle(&Vector3::x_axis(), 1e-11),
        );
        assert!((p.rotation_distance(&turned) - 1e-11).abs() < 1e-15);
        let far = Pose::new(
            p.position,
            p.rotation * Rotation3::from_axis_angle(&Vector3::y_axis(), 2.5),
        );
        assert!((p.rotation_distance(&far) - 2.5).abs() < 1e-12);
        assert!(q.w >= 0.0);
    }

    #[test]
    fn pose_error_first_order_matches_exact_for_small_errors() {
        let x = Pose::from_rpy_deg(0.1, -0.2, 5.0, 5.0, 3.0, -2.0);
        let d = Vector6::new(1e-5, -2e-5, 3e-5, 1e-4, 2e-4, -1e-4);
        // perturb in the plate frame: Xm = X·exp(d), d = (δp, δr)
        let v = Vector3::new(d[0], d[1], d[2]);
        let w = Vector3::new(d[3], d[4], d[5]);
        let m = Pose::new(x.position + x.rotation * v, x.rotation * Rotation3::new(w));
        let e1 = x.deviation_to(&m);
        let e2 = x.exact_deviation_to(&m);
        assert!((e2 - d).norm() < 1e-12);
        assert!((e1 - d).norm() < 1e-9);
        // zero error for identical poses
        assert!(x.deviation_to(&x).norm() < 1e-15);
    }

    #[test]
    fn homogeneous_inverse_gives_error_matrix() {
        let x = Pose::from_rpy_deg(0.5, 0.1, 4.0, 12.0, 1.0, -3.0);
        let m = Pose::from_rpy_deg(0.5001, 0.0999, 4.0002, 12.01, 1.0, -3.02);
        let dx = x.homogeneous().try_inverse().unwrap() * (m.homogeneous() - x.homogeneous());
        let e = x.deviation_to(&m);
        assert!((dx[(0, 3)] - e[0]).abs() < 1e-14);
        assert!((dx[(2, 1)] - dx[(1, 2)] - 2.0 * e[3]).abs() < 1e-14);
    }
}
