//! One joint-link train (leg) of the accurate model: the eight transforms of
//! eq. (3.4), its closed-form inverse kinematics with nominal joints
//! (eqs. 4.5–4.17), its general inverse kinematics by Newton–Raphson
//! (section 6.1) and the derivatives of its reading by implicit
//! differentiation.
//!
//! The train is `{B} → T0 → {0} → T1(θ1) → {1} → T2(θ2) → {2} → T3(d3) → {3}
//! → T4(θ4) → {4} → T5(θ5) → {5} → T6(θ6) → {6} → T_P → {P}`, every `T_k` a
//! D-H transform (eqs. 3.1–3.3) and `T_P = {I, −p}` (eqs. 3.5–3.6). Frames
//! {0}, {1} belong to the U-joint, {2} to the prismatic joint, {3}–{5} to
//! the ball joint (Fig. 3.3).
//!
//! **Joint vector.** `v = (θ1, θ2, d3, θ4, θ5, θ6)`, lengths in the
//! platform's unit and angles in radians.
//!
//! **Twists.** Every Jacobian here is taken with respect to the twist
//! `(v, ω)` of the plate frame {P} expressed in {B}, `v` the velocity of
//! the plate centre, as in [`Pose::moved_by`].

use super::dh::Frame;
pub use super::leg_parameters::{LegParameters, LEG_PARAMETER_IS_ANGLE, LEG_PARAMETER_NAMES};
use crate::model::ModelError;
use crate::pose::Pose;
use crate::solve::newton::{self, NewtonOptions, NewtonStatus, SquareSystem};
use nalgebra::{Matrix3, Matrix6, RowVector6, Vector3, Vector6};

/// Options of the general leg inverse kinematics (Newton–Raphson, section 6.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegIkOptions {
    /// Iteration limit.
    pub max_iterations: usize,
    /// Convergence tolerance on the pose residual of the train,
    /// `max(|Δq|, s·|Δω|) ≤ tolerance·s`, with `s` the leg's length scale
    /// `|o0| + |p|`.
    pub tolerance: f64,
}

impl Default for LegIkOptions {
    fn default() -> Self {
        LegIkOptions {
            max_iterations: 30,
            tolerance: 1e-13,
        }
    }
}

/// A solved leg: the joint vector for a plate pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegSolution {
    /// `(θ1, θ2, d3, θ4, θ5, θ6)`.
    pub joints: Vector6<f64>,
    /// Newton iterations taken (0 when the closed form was exact).
    pub iterations: usize,
    /// Final pose residual `max(|Δq|, s·|Δω|)` (length units).
    pub residual: f64,
    /// The chain Jacobian `∂(v, ω)/∂(θ1, θ2, d3, θ4, θ5, θ6)` at the solution.
    pub jacobian: Matrix6<f64>,
}

/// The frames {0}…{6} of a train in {B} for one joint vector, and the plate
/// pose they give.
#[derive(Debug, Clone, Copy)]
struct Walk {
    f: [Frame; 7],
    rotation: Matrix3<f64>,
    centre: Vector3<f64>,
}

/// Joint state of the solver: `d3` and the cosines and sines of the five
/// joint angles (index 2 unused), so that a walk needs no trigonometry and
/// a Newton update is an angle addition.
#[derive(Debug, Clone, Copy)]
struct State {
    c: [f64; 6],
    s: [f64; 6],
    d3: f64,
}

/// `(sin Δ, cos Δ)`, by Taylor series for the small steps of Newton's method
/// (truncation below 1e-22 for |Δ| ≤ 0.01) and `sin_cos` otherwise.
#[inline]
fn sin_cos_step(x: f64) -> (f64, f64) {
    if x.abs() <= 0.01 {
        let x2 = x * x;
        let s = x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0)));
        let c = 1.0 - x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0 * (1.0 - x2 / 56.0)));
        (s, c)
    } else {
        x.sin_cos()
    }
}

impl State {
    fn from_vector(v: &Vector6<f64>) -> Self {
        let mut st = State {
            c: [1.0; 6],
            s: [0.0; 6],
            d3: v[2],
        };
        for k in [0, 1, 3, 4, 5] {
            let (s, c) = v[k].sin_cos();
            st.c[k] = c;
            st.s[k] = s;
        }
        st
    }

    fn to_vector(self) -> Vector6<f64> {
        let a = |k: usize| self.s[k].atan2(self.c[k]);
        Vector6::new(a(0), a(1), self.d3, a(3), a(4), a(5))
    }

    /// The state moved by `δv` (angles added, `(c, s)` renormalised).
    #[inline]
    fn advanced(&self, dv: &Vector6<f64>) -> Self {
        let mut n = *self;
        n.d3 += dv[2];
        for k in [0, 1, 3, 4, 5] {
            let (sd, cd) = sin_cos_step(dv[k]);
            let c = self.c[k] * cd - self.s[k] * sd;
            let s = self.s[k] * cd + self.c[k] * sd;
            let f = 1.5 - 0.5 * (c * c + s * s);
            n.c[k] = c * f;
            n.s[k] = s * f;
        }
        n
    }
}

/// One joint-link train with its constants precomputed (cosines and sines
/// of the constant angles, the constant frame {0}).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leg {
    params: LegParameters,
    f0: Frame,
    /// cos/sin of α1, α2, α3, α4, α5, α6.
    ca: [f64; 6],
    sa: [f64; 6],
    ct3: f64,
    st3: f64,
    /// `R_3 = Rz(θ3)·Rx(α3)`, constant.
    r3: Matrix3<f64>,
    scale: f64,
    joints_nominal: bool,
}

#[inline]
fn revolute(z: &Vector3<f64>, o: &Vector3<f64>, q: &Vector3<f64>) -> Vector6<f64> {
    let v = z.cross(&(q - o));
    Vector6::new(v.x, v.y, v.z, z.x, z.y, z.z)
}

#[inline]
fn prismatic(z: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(z.x, z.y, z.z, 0.0, 0.0, 0.0)
}

/// `R_i` of eq. (3.2) from `cos θ, sin θ, cos α, sin α`.
#[inline]
fn dh_rotation(c: f64, s: f64, ca: f64, sa: f64) -> Matrix3<f64> {
    Matrix3::new(c, -s * ca, s * sa, s, c * ca, -c * sa, 0.0, sa, ca)
}

/// A converged solve in solver form: the state and the walk at it.
struct Solved {
    state: State,
    walk: Walk,
    iterations: usize,
    residual: f64,
}

/// A point of the leg Newton: the joint state and its walk (kept together
/// so that the walk of an accepted step is not recomputed).
#[derive(Debug, Clone, Copy)]
struct LegPoint {
    state: State,
    walk: Walk,
}

/// The leg inverse kinematics `ᴮT_P(v) = X` as a [`SquareSystem`]:
/// residual `f = −e` with `e = (q* − q, ω)` the error twist of
/// [`Leg::error`], Jacobian the chain Jacobian (so the Newton step solves
/// `J δv = e`), retraction [`State::advanced`]; residual and merit both
/// `max(|Δq|, s·|Δω|)`, so a step is halved while it does not lower it
/// (down to 1/32, then taken anyway).
struct LegSystem<'a> {
    leg: &'a Leg,
    pose: &'a Pose,
}

impl SquareSystem for LegSystem<'_> {
    type Point = LegPoint;
    type Error = std::convert::Infallible;

    #[inline]
    fn residual_and_jacobian(
        &self,
        x: &LegPoint,
    ) -> Result<(Vector6<f64>, Matrix6<f64>), Self::Error> {
        let (_, e) = self.leg.error(self.pose, &x.walk);
        Ok((-e, Leg::joint_jacobian(&x.walk)))
    }

    #[inline]
    fn retract(&self, x: &LegPoint, xi: &Vector6<f64>) -> LegPoint {
        let state = x.state.advanced(xi);
        LegPoint {
            state,
            walk: self.leg.walk(&state),
        }
    }

    #[inline]
    fn residual_norm(&self, f: &Vector6<f64>) -> f64 {
        let dq = Vector3::new(f[0], f[1], f[2]);
        let om = Vector3::new(f[3], f[4], f[5]);
        dq.norm().max(self.leg.scale * om.norm())
    }

    #[inline]
    fn merit(&self, f: &Vector6<f64>) -> f64 {
        self.residual_norm(f)
    }
}

impl Leg {
    /// A train from its parameters. Errors on non-finite values.
    pub fn new(params: LegParameters) -> Result<Self, ModelError> {
        if params.to_array().iter().any(|v| !v.is_finite()) {
            return Err(ModelError::BadInput("leg parameters must be finite".into()));
        }
        let mut f0 = Frame::base();
        let (st0, ct0) = params.theta0.sin_cos();
        let (sa0, ca0) = params.alpha0.sin_cos();
        f0.step(ct0, st0, params.d0, params.a0, ca0, sa0);
        let alphas = [
            params.alpha1,
            params.alpha2,
            params.alpha3,
            params.alpha4,
            params.alpha5,
            params.alpha6,
        ];
        let ca = alphas.map(f64::cos);
        let sa = alphas.map(f64::sin);
        let (st3, ct3) = params.theta3.sin_cos();
        let s = f0.o.norm() + params.p.norm();
        let scale = if s > 0.0 { s } else { 1.0 };
        Ok(Leg {
            params,
            f0,
            ca,
            sa,
            ct3,
            st3,
            r3: dh_rotation(ct3, st3, ca[2], sa[2]),
            scale,
            joints_nominal: params.joints_nominal(scale),
        })
    }

    /// The parameters of this train.
    pub fn parameters(&self) -> &LegParameters {
        &self.params
    }

    /// Whether the closed form is exact for this train (see
    /// [`LegParameters::joints_nominal`]).
    pub fn has_nominal_joints(&self) -> bool {
        self.joints_nominal
    }

    /// Length scale `s = |o0| + |p|` of the convergence test.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// Origin of {0} in {B} (the U-joint).
    pub fn base_joint(&self) -> Vector3<f64> {
        self.f0.o
    }

    #[inline]
    fn walk(&self, st: &State) -> Walk {
        let p = &self.params;
        let (ca, sa) = (&self.ca, &self.sa);
        let mut f = [self.f0; 7];
        let mut cur = self.f0;
        cur.step(st.c[0], st.s[0], p.d1, p.a1, ca[0], sa[0]);
        f[1] = cur;
        cur.step(st.c[1], st.s[1], p.d2, p.a2, ca[1], sa[1]);
        f[2] = cur;
        cur.step(self.ct3, self.st3, st.d3, 0.0, ca[2], sa[2]);
        f[3] = cur;
        cur.step(st.c[3], st.s[3], 0.0, p.a4, ca[3], sa[3]);
        f[4] = cur;
        cur.step(st.c[4], st.s[4], p.d5, p.a5, ca[4], sa[4]);
        f[5] = cur;
        cur.step(st.c[5], st.s[5], 0.0, 0.0, ca[5], sa[5]);
        f[6] = cur;
        Walk {
            f,
            rotation: cur.r,
            centre: cur.o - cur.r * p.p,
        }
    }

    /// Forward kinematics of the train, eq. (3.4): the plate pose
    /// `ᴮT_P = ᴮT_0·T_1⋯T_6·T_P` for joints `v`.
    pub fn forward(&self, v: &Vector6<f64>) -> Pose {
        self.forward_and_jacobian(v).0
    }

    /// The chain Jacobian `∂(v, ω)/∂v` of the plate twist in {B} with respect
    /// to the joints: column `k` is `(z × (q − o), z)` for a revolute joint
    /// about axis `z` through `o`, `(z, 0)` for the prismatic joint, with the
    /// axes `z_{k−1}` of the D-H convention.
    #[inline]
    fn joint_jacobian(w: &Walk) -> Matrix6<f64> {
        let q = &w.centre;
        let f = &w.f;
        let mut j = Matrix6::zeros();
        j.set_column(0, &revolute(&f[0].z(), &f[0].o, q));
        j.set_column(1, &revolute(&f[1].z(), &f[1].o, q));
        j.set_column(2, &prismatic(&f[2].z()));
        j.set_column(3, &revolute(&f[3].z(), &f[3].o, q));
        j.set_column(4, &revolute(&f[4].z(), &f[4].o, q));
        j.set_column(5, &revolute(&f[5].z(), &f[5].o, q));
        j
    }

    /// [`Leg::forward`] and the chain Jacobian at `v`.
    pub fn forward_and_jacobian(&self, v: &Vector6<f64>) -> (Pose, Matrix6<f64>) {
        let w = self.walk(&State::from_vector(v));
        (
            Pose::new(
                w.centre,
                nalgebra::Rotation3::from_matrix_unchecked(w.rotation),
            ),
            Self::joint_jacobian(&w),
        )
    }

    /// Closed-form inverse kinematics of the train with nominal joint
    /// parameters, eqs. (4.5)–(4.17), for any `T0`, `p`:
    ///
    /// - `⁰T_6 = T_0⁻¹·ᴮT_P·T_P⁻¹`, so `⁰q_6 = R_0ᵀ(R p + q − o_0)` (eq. 4.6)
    ///   and `⁰R_6 = R_0ᵀ R` (eq. 4.5);
    /// - `⁰q_6 = d3 (cos θ1 sin θ2, sin θ1 sin θ2, −cos θ2)` (eq. 4.8) gives
    ///   `d3 = |⁰q_6|` (4.9), `θ2 = atan2(√(q₁²+q₂²), −q₃)` (4.10) and
    ///   `θ1 = atan2(q₂, q₁)` (4.11) on the branch `θ2 ∈ (0°, 180°)` of
    ///   Fig. 4.1 (then `θ1 ∈ (0°, 180°)` for every leg rising above the
    ///   base plane);
    /// - `M = (R_1 R_2 R_3)ᵀ ⁰R_6 = R_4 R_5 R_6` (eq. 4.13) has
    ///   `m₁₂ = cos θ4 sin θ5`, `m₂₂ = sin θ4 sin θ5`, `m₃₂ = −cos θ5`,
    ///   `m₃₁ = sin θ5 cos θ6`, `m₃₃ = sin θ5 sin θ6`, which give θ4
    ///   (4.15), θ5 ∈ (0°, 180°) (4.16) and θ6 (4.17) as atan2s. θ4 is
    ///   unlimited (the ball joint's turn about the leg); θ6 comes out in
    ///   (0°, 180°) over the workspace as the seed states (the tests check
    ///   θ1, θ2, θ5, θ6 there for orientations up to 20°).
    ///
    /// The seed's eqs. (4.11), (4.15) and (4.17) are written with arccos and
    /// with signs that do not match its eq. (4.8); the atan2 forms above are
    /// derived from eqs. (3.2) and (4.8) directly and checked by the round
    /// trip `forward(closed_form(X)) = X`.
    ///
    /// With non-nominal joint parameters this is the start of
    /// [`Leg::inverse`] (section 6.1, step 1). Errors at a singularity of the
    /// train (zero leg length, leg along the U-joint's first axis, or the
    /// ball joint's first and last axes aligned).
    pub fn closed_form(&self, pose: &Pose) -> Result<Vector6<f64>, ModelError> {
        Ok(self.closed_form_state(pose)?.to_vector())
    }

    #[inline]
    fn closed_form_state(&self, pose: &Pose) -> Result<State, ModelError> {
        let r = pose.rotation.matrix();
        let r0t = self.f0.r.transpose();
        let q6 = r0t * (r * self.params.p + pose.position - self.f0.o);
        let d3 = q6.norm();
        let horiz = (q6.x * q6.x + q6.y * q6.y).sqrt();
        let singular = |what| ModelError::Singular {
            what,
            iterations: 0,
            residual: f64::NAN,
        };
        if d3.is_nan() || d3 <= 0.0 {
            return Err(singular("leg inverse kinematics: zero leg length"));
        }
        if horiz.is_nan() || horiz <= 1e-12 * d3 {
            return Err(singular(
                "leg inverse kinematics: leg along the U-joint's first axis",
            ));
        }
        let (c1, s1) = (q6.x / horiz, q6.y / horiz);
        let (c2, s2) = (-q6.z / d3, horiz / d3);
        let r123 = dh_rotation(c1, s1, self.ca[0], self.sa[0])
            * dh_rotation(c2, s2, self.ca[1], self.sa[1])
            * self.r3;
        let m = r123.transpose() * (r0t * r);
        let s5 = (m[(0, 1)] * m[(0, 1)] + m[(1, 1)] * m[(1, 1)]).sqrt();
        if s5.is_nan() || s5 <= 1e-12 {
            return Err(singular("leg inverse kinematics: ball-joint axes aligned"));
        }
        let c5 = -m[(2, 1)];
        let n5 = (c5 * c5 + s5 * s5).sqrt();
        let n6 = (m[(2, 0)] * m[(2, 0)] + m[(2, 2)] * m[(2, 2)]).sqrt();
        Ok(State {
            c: [c1, c2, 1.0, m[(0, 1)] / s5, c5 / n5, m[(2, 0)] / n6],
            s: [s1, s2, 0.0, m[(1, 1)] / s5, s5 / n5, m[(2, 2)] / n6],
            d3,
        })
    }

    /// `max(|Δq|, s·|Δω|)` and the error twist `(q* − q, ω)` with
    /// `R* = exp([ω]×)·R` to first order (`ω` from the skew part of `R*Rᵀ`).
    #[inline]
    fn error(&self, target: &Pose, w: &Walk) -> (f64, Vector6<f64>) {
        let dq = target.position - w.centre;
        let e = target.rotation.matrix() * w.rotation.transpose();
        let om = Vector3::new(
            0.5 * (e[(2, 1)] - e[(1, 2)]),
            0.5 * (e[(0, 2)] - e[(2, 0)]),
            0.5 * (e[(1, 0)] - e[(0, 1)]),
        );
        let res = dq.norm().max(self.scale * om.norm());
        (res, Vector6::new(dq.x, dq.y, dq.z, om.x, om.y, om.z))
    }

    /// Newton–Raphson in solver form (see [`Leg::inverse`]): the crate's
    /// model-agnostic [`newton::solve`] on [`LegSystem`].
    #[inline]
    fn solve(&self, pose: &Pose, options: &LegIkOptions) -> Result<Solved, ModelError> {
        let tol = options.tolerance * self.scale;
        let state = self.closed_form_state(pose)?;
        let start = LegPoint {
            state,
            walk: self.walk(&state),
        };
        let newton = NewtonOptions {
            max_iterations: options.max_iterations,
            tolerance: tol,
            min_step: 1.0 / 32.0,
        };
        let system = LegSystem { leg: self, pose };
        let Ok(o) = newton::solve(&system, start, &newton);
        const WHAT: &str = "leg inverse kinematics (Newton-Raphson)";
        match o.status {
            NewtonStatus::Converged => Ok(Solved {
                state: o.point.state,
                walk: o.point.walk,
                iterations: o.iterations,
                residual: o.residual,
            }),
            NewtonStatus::Singular => Err(ModelError::Singular {
                what: WHAT,
                iterations: o.iterations,
                residual: o.residual,
            }),
            NewtonStatus::MaxIterations | NewtonStatus::NonFinite => {
                Err(ModelError::NotConverged {
                    what: WHAT,
                    iterations: o.iterations,
                    residual: o.residual,
                    tolerance: tol,
                })
            }
        }
    }

    /// General inverse kinematics of the train (section 6.1): Newton–Raphson
    /// on `ᴮT_P(v) = X`, started from [`Leg::closed_form`], with the analytic
    /// chain Jacobian: `J δv = (q* − q, ω)`, `v ← v + δv`, halving a step that
    /// does not lower the residual. Converged when `max(|Δq|, s·|Δω|) ≤
    /// tolerance·s`; otherwise [`ModelError::NotConverged`] with the residual.
    pub fn inverse(&self, pose: &Pose, options: &LegIkOptions) -> Result<LegSolution, ModelError> {
        let s = self.solve(pose, options)?;
        Ok(LegSolution {
            joints: s.state.to_vector(),
            iterations: s.iterations,
            residual: s.residual,
            jacobian: Self::joint_jacobian(&s.walk),
        })
    }

    /// The leg reading `d3 − off` at `pose` (inverse kinematics of the leg).
    /// With nominal joints `d3 = |R p + q − o_0|` (eqs. 4.6, 4.9, the same
    /// expression as the conventional eq. 2.3); otherwise by [`Leg::inverse`].
    #[inline]
    pub fn reading(&self, pose: &Pose, options: &LegIkOptions) -> Result<f64, ModelError> {
        if self.joints_nominal {
            let r = pose.rotation.matrix();
            Ok((r * self.params.p + pose.position - self.f0.o).norm() - self.params.off)
        } else {
            Ok(self.solve(pose, options)?.state.d3 - self.params.off)
        }
    }

    /// The reading and its gradient with respect to the plate twist.
    ///
    /// The gradient is the implicit derivative of `d3` through the train:
    /// `ᴮT_P(v) = X` gives `J δv = (δq, δω)`, so `∂d3/∂(v, ω) = e₃ᵀ J⁻¹` (the
    /// d3 row of the inverse chain Jacobian), computed as `(J⁻ᵀ e₃)ᵀ`. With
    /// nominal joints this row is exactly `[uᵀ, ((R p) × u)ᵀ]`, `u` the unit
    /// leg vector (the conventional row), which is used directly;
    /// [`Leg::reading_and_gradient_general`] always goes through the chain.
    #[inline]
    pub fn reading_and_gradient(
        &self,
        pose: &Pose,
        options: &LegIkOptions,
    ) -> Result<(f64, RowVector6<f64>), ModelError> {
        if self.joints_nominal {
            let r = pose.rotation.matrix();
            let rp = r * self.params.p;
            let l = rp + pose.position - self.f0.o;
            let len = l.norm();
            let u = l / len;
            let m = rp.cross(&u);
            Ok((
                len - self.params.off,
                RowVector6::new(u.x, u.y, u.z, m.x, m.y, m.z),
            ))
        } else {
            self.reading_and_gradient_general(pose, options)
        }
    }

    /// [`Leg::reading_and_gradient`] through [`Leg::inverse`] and the chain
    /// Jacobian, whatever the parameters.
    #[inline]
    pub fn reading_and_gradient_general(
        &self,
        pose: &Pose,
        options: &LegIkOptions,
    ) -> Result<(f64, RowVector6<f64>), ModelError> {
        let s = self.solve(pose, options)?;
        let row = Self::d3_row(&s)?;
        Ok((s.state.d3 - self.params.off, row))
    }

    /// `e₃ᵀ J⁻¹` at the solution, as `(J⁻ᵀ e₃)ᵀ`.
    #[inline]
    fn d3_row(s: &Solved) -> Result<RowVector6<f64>, ModelError> {
        let e3 = Vector6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
        let j = Self::joint_jacobian(&s.walk);
        match j.transpose().lu().solve(&e3) {
            Some(y) if y.iter().all(|v| v.is_finite()) => Ok(y.transpose()),
            _ => Err(ModelError::Singular {
                what: "leg Jacobian (implicit differentiation)",
                iterations: s.iterations,
                residual: s.residual,
            }),
        }
    }

    /// `∂(reading)/∂u` for the 22 parameters at a fixed pose, by implicit
    /// differentiation: with `J_u` the plate twist produced by each parameter
    /// at fixed joints, `∂d3/∂u = −e₃ᵀ J⁻¹ J_u`, and `∂(reading)/∂off = −1`.
    ///
    /// Twist columns (D-H transform `k`, frames of the walk): `θ_k` rotates
    /// about `z_{k−1}` through `o_{k−1}`; `d_k` translates along `z_{k−1}`;
    /// `a_k` along `x_k`; `α_k` rotates about `x_k` through `o_k`; `p`
    /// moves the plate centre by `−R δp`.
    pub fn parameter_gradient(
        &self,
        pose: &Pose,
        options: &LegIkOptions,
    ) -> Result<[f64; 22], ModelError> {
        let s = self.solve(pose, options)?;
        let y = Self::d3_row(&s)?;
        let w = &s.walk;
        let q = &w.centre;
        let f = &w.f;
        let base = Frame::base();
        let rot_x = |k: usize| revolute(&f[k].x(), &f[k].o, q);
        let along_x = |k: usize| prismatic(&f[k].x());
        let twists: [Vector6<f64>; 21] = [
            along_x(0),                                     // a0
            prismatic(&base.z()),                           // d0
            rot_x(0),                                       // alpha0
            revolute(&base.z(), &base.o, q),                // theta0
            along_x(1),                                     // a1
            prismatic(&f[0].z()),                           // d1
            rot_x(1),                                       // alpha1
            along_x(2),                                     // a2
            prismatic(&f[1].z()),                           // d2
            rot_x(2),                                       // alpha2
            rot_x(3),                                       // alpha3
            revolute(&f[2].z(), &f[2].o, q),                // theta3
            along_x(4),                                     // a4
            rot_x(4),                                       // alpha4
            along_x(5),                                     // a5
            prismatic(&f[4].z()),                           // d5
            rot_x(5),                                       // alpha5
            rot_x(6),                                       // alpha6
            prismatic(&-w.rotation.column(0).into_owned()), // px
            prismatic(&-w.rotation.column(1).into_owned()), // py
            prismatic(&-w.rotation.column(2).into_owned()), // pz
        ];
        let mut g = [0.0; 22];
        for (k, t) in twists.iter().enumerate() {
            g[k] = -(y * t)[0];
        }
        g[21] = -1.0;
        Ok(g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::accurate::dh::Dh;
    use nalgebra::Matrix4;
    use std::f64::consts::FRAC_PI_2;

    fn perturbed() -> LegParameters {
        let mut p =
            LegParameters::nominal(&Vector3::new(2.6, 1.5, 0.0), &Vector3::new(0.96, 0.26, 0.0));
        let u = p.to_array();
        let mut v = u;
        for (k, x) in v.iter_mut().enumerate() {
            *x += 0.01 * ((k as f64) * 1.7).sin();
        }
        p = LegParameters::from_array(&v);
        p
    }

    /// The walk equals the product of the eight 4×4 transforms of eq. (3.4).
    #[test]
    fn walk_is_the_product_of_eq_3_4() {
        let p = perturbed();
        let leg = Leg::new(p).unwrap();
        let v = Vector6::new(1.2, 0.6, 5.3, -0.4, 1.3, 0.9);
        let t = [
            Dh::new(p.a0, p.d0, p.alpha0, p.theta0),
            Dh::new(p.a1, p.d1, p.alpha1, v[0]),
            Dh::new(p.a2, p.d2, p.alpha2, v[1]),
            Dh::new(0.0, v[2], p.alpha3, p.theta3),
            Dh::new(p.a4, 0.0, p.alpha4, v[3]),
            Dh::new(p.a5, p.d5, p.alpha5, v[4]),
            Dh::new(0.0, 0.0, p.alpha6, v[5]),
        ];
        let mut m = Matrix4::identity();
        for dh in t {
            m *= dh.matrix();
        }
        let mut tp = Matrix4::identity();
        tp.fixed_view_mut::<3, 1>(0, 3).copy_from(&(-p.p));
        m *= tp;
        let x = leg.forward(&v).homogeneous();
        assert!((m - x).norm() < 1e-13, "{}", (m - x).norm());
    }

    #[test]
    fn chain_jacobian_matches_finite_differences() {
        let leg = Leg::new(perturbed()).unwrap();
        let v = Vector6::new(1.2, 0.6, 5.3, -0.4, 1.3, 0.9);
        let (_, j) = leg.forward_and_jacobian(&v);
        let h = 1e-6;
        for k in 0..6 {
            let mut vp = v;
            let mut vm = v;
            vp[k] += h;
            vm[k] -= h;
            let (xp, xm) = (leg.forward(&vp), leg.forward(&vm));
            let dq = (xp.position - xm.position) / (2.0 * h);
            let e = (xp.rotation * xm.rotation.inverse()).into_inner();
            let dw = Vector3::new(
                e[(2, 1)] - e[(1, 2)],
                e[(0, 2)] - e[(2, 0)],
                e[(1, 0)] - e[(0, 1)],
            ) / (4.0 * h);
            let col = j.column(k);
            assert!(
                (dq - col.fixed_rows::<3>(0)).norm() < 1e-8,
                "joint {k} position"
            );
            assert!(
                (dw - col.fixed_rows::<3>(3)).norm() < 1e-8,
                "joint {k} rotation"
            );
        }
    }

    #[test]
    fn names_and_array_order_agree() {
        let p = perturbed();
        let a = p.to_array();
        assert_eq!(LegParameters::from_array(&a), p);
        assert_eq!(LEG_PARAMETER_NAMES[2], "alpha0");
        assert_eq!(a[2], p.alpha0);
        assert_eq!(a[11], p.theta3);
        assert_eq!(a[17], p.alpha6);
        assert_eq!(a[20], p.p.z);
        for (n, is_angle) in LEG_PARAMETER_NAMES.iter().zip(LEG_PARAMETER_IS_ANGLE) {
            assert_eq!(
                is_angle,
                n.starts_with("alpha") || n.starts_with("theta"),
                "{n}"
            );
        }
    }

    #[test]
    fn nominal_base_frame_is_table_3_3() {
        let b = Vector3::new(
            3.0 * 30f64.to_radians().cos(),
            3.0 * 30f64.to_radians().sin(),
            0.0,
        );
        let p = LegParameters::nominal(&b, &Vector3::new(1.0, 0.0, 0.0));
        assert!((p.a0 - 3.0).abs() < 1e-15);
        assert!((p.theta0 - 30f64.to_radians()).abs() < 1e-15);
        assert_eq!(p.d0, 0.0);
        assert_eq!(p.alpha0, FRAC_PI_2);
        let leg = Leg::new(p).unwrap();
        assert!((leg.base_joint() - b).norm() < 1e-15);
        assert!(leg.has_nominal_joints());
        assert!(!Leg::new(perturbed()).unwrap().has_nominal_joints());
    }
}
