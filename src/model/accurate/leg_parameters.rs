//! The 22 geometric parameters of one joint-link train of the accurate
//! model (Table 3.2 and the leg offset): their names, which are angles, the
//! nominal train of Tables 3.1 and 3.3, and the vector form the model's
//! parameter vector is built from. The train's kinematics is [`super::leg`].

use nalgebra::Vector3;
use std::f64::consts::FRAC_PI_2;

/// Names of the 22 parameters of a leg (Table 3.2 plus the leg offset), in
/// the order of [`LegParameters::to_array`]. The model's parameter names are
/// these prefixed by `leg<j>.`.
pub const LEG_PARAMETER_NAMES: [&str; 22] = [
    "a0", "d0", "alpha0", "theta0", "a1", "d1", "alpha1", "a2", "d2", "alpha2", "alpha3", "theta3",
    "a4", "alpha4", "a5", "d5", "alpha5", "alpha6", "px", "py", "pz", "off",
];

/// Whether each parameter of [`LEG_PARAMETER_NAMES`] is an angle (radians in
/// code, degrees in files) rather than a length.
pub const LEG_PARAMETER_IS_ANGLE: [bool; 22] = [
    false, false, true, true, false, false, true, false, false, true, true, true, false, true,
    false, false, true, true, false, false, false, false,
];

/// The 22 geometric parameters of one joint-link train (Table 3.2 and the
/// offset `δd3`). Lengths in the platform's unit, angles in radians.
///
/// Constant parameters not listed are those the seed fixes (section 3.3):
/// `a3 = 0`, `d4 = 0` (joint 3 is prismatic), `a6 = d6 = 0` ({6} has the
/// origin of {5}) and `R_P = I`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegParameters {
    /// `T0` (base → U-joint frame {0}): dimensional errors of the base.
    pub a0: f64,
    pub d0: f64,
    pub alpha0: f64,
    pub theta0: f64,
    /// `T1`: errors in the U-joint (θ1 is the joint variable).
    pub a1: f64,
    pub d1: f64,
    pub alpha1: f64,
    /// `T2`: installation errors between the actuator and the U-joint.
    pub a2: f64,
    pub d2: f64,
    pub alpha2: f64,
    /// `T3`: installation errors between the actuator and the ball joint
    /// (d3 is the joint variable).
    pub alpha3: f64,
    pub theta3: f64,
    /// `T4`, `T5`: errors in the ball joint.
    pub a4: f64,
    pub alpha4: f64,
    pub a5: f64,
    pub d5: f64,
    pub alpha5: f64,
    /// `T6`: dimensional errors of the moving plate.
    pub alpha6: f64,
    /// `p`: origin of {6} (the ball-joint centre) in {P}; `T_P = {I, −p}`.
    pub p: Vector3<f64>,
    /// Leg offset `δd3`: `d3 = reading + off`.
    pub off: f64,
}

impl LegParameters {
    /// The nominal train of Tables 3.1 and 3.3 for a U-joint at `o0 =
    /// (a0 cos θ0, a0 sin θ0, d0)` and a ball joint at `p` in {P}:
    /// `α0 = α1 = α2 = α4 = α5 = α6 = 90°`, every other joint parameter 0.
    pub fn nominal_dh(a0: f64, d0: f64, theta0: f64, p: Vector3<f64>) -> Self {
        LegParameters {
            a0,
            d0,
            alpha0: FRAC_PI_2,
            theta0,
            a1: 0.0,
            d1: 0.0,
            alpha1: FRAC_PI_2,
            a2: 0.0,
            d2: 0.0,
            alpha2: FRAC_PI_2,
            alpha3: 0.0,
            theta3: 0.0,
            a4: 0.0,
            alpha4: FRAC_PI_2,
            a5: 0.0,
            d5: 0.0,
            alpha5: FRAC_PI_2,
            alpha6: FRAC_PI_2,
            p,
            off: 0.0,
        }
    }

    /// The nominal train for an explicit base joint `b` (in {B}) and plate
    /// joint `p` (in {P}). Table 3.3 covers only eq. (2.1) platforms, whose
    /// joints lie on a circle in the base plane; for any `b` this module
    /// chooses `a0 = |(b_x, b_y)|`, `θ0 = atan2(b_y, b_x)` (0 when `b` is on
    /// the Z axis) and `d0 = b_z`, which puts the origin of {0} at `b` and
    /// reduces to Table 3.3 for eq. (2.1) joints.
    pub fn nominal(b: &Vector3<f64>, p: &Vector3<f64>) -> Self {
        let a0 = b.x.hypot(b.y);
        let theta0 = if a0 > 0.0 { b.y.atan2(b.x) } else { 0.0 };
        Self::nominal_dh(a0, b.z, theta0, *p)
    }

    /// The parameters in the order of [`LEG_PARAMETER_NAMES`].
    pub fn to_array(&self) -> [f64; 22] {
        [
            self.a0,
            self.d0,
            self.alpha0,
            self.theta0,
            self.a1,
            self.d1,
            self.alpha1,
            self.a2,
            self.d2,
            self.alpha2,
            self.alpha3,
            self.theta3,
            self.a4,
            self.alpha4,
            self.a5,
            self.d5,
            self.alpha5,
            self.alpha6,
            self.p.x,
            self.p.y,
            self.p.z,
            self.off,
        ]
    }

    /// Inverse of [`LegParameters::to_array`].
    pub fn from_array(u: &[f64; 22]) -> Self {
        LegParameters {
            a0: u[0],
            d0: u[1],
            alpha0: u[2],
            theta0: u[3],
            a1: u[4],
            d1: u[5],
            alpha1: u[6],
            a2: u[7],
            d2: u[8],
            alpha2: u[9],
            alpha3: u[10],
            theta3: u[11],
            a4: u[12],
            alpha4: u[13],
            a5: u[14],
            d5: u[15],
            alpha5: u[16],
            alpha6: u[17],
            p: Vector3::new(u[18], u[19], u[20]),
            off: u[21],
        }
    }

    /// Origin of {0} (the U-joint position) in {B}: `(a0 cos θ0, a0 sin θ0, d0)`.
    pub fn base_joint(&self) -> Vector3<f64> {
        let (s, c) = self.theta0.sin_cos();
        Vector3::new(self.a0 * c, self.a0 * s, self.d0)
    }

    /// Whether the joint parameters of `T1`…`T6` have their nominal values
    /// (to 1e-15 relative to `scale` for lengths, 1e-15 rad for angles), so
    /// that the closed form of eqs. (4.5)–(4.17) is exact. `T0`, `p` and the
    /// offset may take any value: the closed form handles them exactly.
    pub fn joints_nominal(&self, scale: f64) -> bool {
        let len = [
            self.a1, self.d1, self.a2, self.d2, self.a4, self.a5, self.d5,
        ];
        let right = [
            self.alpha1,
            self.alpha2,
            self.alpha4,
            self.alpha5,
            self.alpha6,
        ];
        len.iter().all(|v| v.abs() <= 1e-15 * scale)
            && right.iter().all(|v| (v - FRAC_PI_2).abs() <= 1e-15)
            && self.alpha3.abs() <= 1e-15
            && self.theta3.abs() <= 1e-15
    }
}
