//! The accurate model of chapter 3: six joint-link trains of eight
//! transforms each (eqs. 3.4, 3.7), 22 parameters a leg, 132 in all.
//!
//! Built from a conventional [`Platform`] by [`AccurateModel::new`], it
//! reproduces the conventional model: with nominal parameters its readings
//! are `|R p_i + q − b_i|` computed by the same expression as
//! [`crate::ConventionalModel`] (equal to round-off, bit for bit for eq. (2.1)
//! platforms), so its forward kinematics equals the conventional one as well
//! (section 3.4 and remark 4 of section 4.1.1; the tests
//! `tests/accurate_model.rs` check both on random poses).
//!
//! **Frame choices** where the seed's tables leave them open:
//! - `T0` for explicit base joints `b_i`: `a0 = |(b_x, b_y)|`, `θ0 =
//!   atan2(b_y, b_x)`, `d0 = b_z`, `α0 = 90°` ([`LegParameters::nominal`]);
//!   eq. (2.1) joints give Table 3.3 exactly (`a0 = R_b`, `θ0` the joint's
//!   angle of eq. 2.1).
//! - `p_j` are the platform's plate joints in {P} (eq. 2.1 or explicit).
//!   The nominal plate joints of Table C.1 are those of eq. (2.1) turned
//!   180° about Z (a different plate frame); the platform file decides.
//! - Joint zero references follow Table 3.1 (every joint angle measured by
//!   the D-H convention from the previous `X` axis); with them the closed
//!   form of section 4.1.2 selects the branch `θ1, θ2, θ5 ∈ (0°, 180°)` of
//!   Fig. 4.1 ([`Leg::closed_form`]).
//!
//! **Reading.** The seed's `d3` is the prismatic joint variable and `δd3`
//! the offset between it and the transducer reading (section 3.3). A leg's
//! reading is `d3 − off`: the nominal chain gives `d3 = |l_i|` (eqs. 4.6,
//! 4.9) and nominal `off = 0`, so nominal readings equal the conventional
//! leg lengths, and `off` plays the role of Table C.1's `off_i` (actual
//! length = reading + off).
//!
//! **Jacobians.** The manipulator Jacobian is obtained by implicit
//! differentiation of the six trains (the d3 row of each inverse chain
//! Jacobian, [`Leg::reading_and_gradient`]), so forward kinematics by
//! [`crate::model::forward::forward_kinematics`] needs one general inverse
//! solution per leg an iteration instead of the 36 perturbed ones of the
//! seed's procedure (kept as [`crate::FkMethod::SeedFiniteDifference`]).

pub mod dh;
pub mod leg;
pub mod leg_parameters;
pub mod params;

pub use leg::{
    Leg, LegIkOptions, LegParameters, LegSolution, LEG_PARAMETER_IS_ANGLE, LEG_PARAMETER_NAMES,
};
pub use params::{ParamsError, ParamsFile, ParamsMode};

use super::forward::forward_kinematics;
use super::{ConventionalModel, FkOptions, KinematicModel, ModelError, ParameterKind};
use crate::platform::Platform;
use crate::pose::Pose;
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

/// Number of parameters of one leg.
pub const LEG_PARAMETERS: usize = 22;
/// Number of parameters of the model.
pub const PARAMETERS: usize = 6 * LEG_PARAMETERS;

/// The accurate (joint-link train) model: actual parameters of the six legs,
/// the nominal ones they deviate from, and the leg inverse kinematics options.
#[derive(Debug, Clone, PartialEq)]
pub struct AccurateModel {
    legs: [Leg; 6],
    nominal: [LegParameters; 6],
    /// Options of the general leg inverse kinematics.
    pub ik: LegIkOptions,
}

impl AccurateModel {
    /// The nominal accurate model of a platform (Tables 3.1 and 3.3; for
    /// explicit joints see [`LegParameters::nominal`]).
    pub fn new(platform: &Platform) -> Self {
        let nominal: [LegParameters; 6] = match platform.generator() {
            Some(g) => {
                let angles = crate::platform::Generator::joint_angles(g.alpha_b);
                std::array::from_fn(|i| {
                    LegParameters::nominal_dh(g.rb, 0.0, angles[i], platform.plate_joints()[i])
                })
            }
            None => std::array::from_fn(|i| {
                LegParameters::nominal(&platform.base_joints()[i], &platform.plate_joints()[i])
            }),
        };
        let legs = nominal.map(|p| Leg::new(p).expect("a validated platform has finite joints"));
        AccurateModel {
            legs,
            nominal,
            ik: LegIkOptions::default(),
        }
    }

    /// A model from nominal and actual leg parameters.
    pub fn from_legs(
        nominal: [LegParameters; 6],
        actual: [LegParameters; 6],
    ) -> Result<Self, ModelError> {
        for n in &nominal {
            Leg::new(*n)?;
        }
        let mut legs = [Leg::new(actual[0])?; 6];
        for i in 1..6 {
            legs[i] = Leg::new(actual[i])?;
        }
        Ok(AccurateModel {
            legs,
            nominal,
            ik: LegIkOptions::default(),
        })
    }

    /// The same model with other leg inverse kinematics options.
    pub fn with_ik_options(mut self, ik: LegIkOptions) -> Self {
        self.ik = ik;
        self
    }

    /// Leg `i` (0-based).
    pub fn leg(&self, i: usize) -> &Leg {
        &self.legs[i]
    }

    /// Actual parameters of the six legs.
    pub fn leg_parameters(&self) -> [LegParameters; 6] {
        self.legs.map(|l| *l.parameters())
    }

    /// Nominal parameters of the six legs.
    pub fn nominal_parameters(&self) -> &[LegParameters; 6] {
        &self.nominal
    }

    /// The nominal model (actual parameters set to the nominal ones).
    pub fn nominal_model(&self) -> AccurateModel {
        AccurateModel {
            legs: self
                .nominal
                .map(|p| Leg::new(p).expect("nominal parameters were checked")),
            nominal: self.nominal,
            ik: self.ik,
        }
    }

    /// The nominal parameter vector (132, in the order of
    /// [`KinematicModel::parameter_names`]).
    pub fn nominal_vector(&self) -> DVector<f64> {
        Self::vector_of(&self.nominal)
    }

    /// Actual minus nominal parameters.
    pub fn deviations(&self) -> DVector<f64> {
        self.parameters() - self.nominal_vector()
    }

    /// The model with parameters `nominal + delta`.
    pub fn with_deviations(&self, delta: &DVector<f64>) -> Result<Self, ModelError> {
        if delta.len() != PARAMETERS {
            return Err(ModelError::BadInput(format!(
                "the accurate model has {PARAMETERS} parameters, got {} deviations",
                delta.len()
            )));
        }
        self.with_parameters(&(self.nominal_vector() + delta))
    }

    fn vector_of(legs: &[LegParameters; 6]) -> DVector<f64> {
        let mut v = DVector::zeros(PARAMETERS);
        for (i, l) in legs.iter().enumerate() {
            v.rows_mut(i * LEG_PARAMETERS, LEG_PARAMETERS)
                .copy_from_slice(&l.to_array());
        }
        v
    }

    /// The joint vectors `(θ1, θ2, d3, θ4, θ5, θ6)` of all six legs at
    /// `pose` (general inverse kinematics, [`Leg::inverse`]).
    pub fn joint_solutions(&self, pose: &Pose) -> Result<[LegSolution; 6], ModelError> {
        let first = self.legs[0].inverse(pose, &self.ik)?;
        let mut out = [first; 6];
        for (o, leg) in out.iter_mut().zip(&self.legs).skip(1) {
            *o = leg.inverse(pose, &self.ik)?;
        }
        Ok(out)
    }

    /// The conventional model with this model's joint points: `b_i` the
    /// origin of {0} of leg `i`, `p_i` its plate joint, `off_i` its offset.
    /// It differs from this model only through the joint parameters of
    /// `T1`…`T6`, so its forward kinematics is a close start for this one's.
    pub fn conventional_equivalent(&self) -> ConventionalModel {
        ConventionalModel::from_parts(
            self.legs.map(|l| l.base_joint()),
            self.legs.map(|l| l.parameters().p),
            self.legs.map(|l| l.parameters().off),
        )
    }

    /// The start [`KinematicModel::forward`] uses when none is given: the
    /// forward kinematics of [`AccurateModel::conventional_equivalent`] from
    /// the seed's start (falling back to the seed's start, eq. 4.2, if that
    /// fails).
    pub fn predicted_start(&self, readings: &Vector6<f64>) -> Pose {
        forward_kinematics(
            &self.conventional_equivalent(),
            readings,
            None,
            &FkOptions::default(),
        )
        .map(|s| s.pose)
        .unwrap_or_else(|_| self.seed_start(readings))
    }

    /// Readings and manipulator Jacobian through the chain for every leg
    /// ([`Leg::reading_and_gradient_general`]), even legs whose closed form
    /// is exact: the reference for the fast path.
    pub fn readings_and_jacobian_general(
        &self,
        pose: &Pose,
    ) -> Result<(Vector6<f64>, Matrix6<f64>), ModelError> {
        let mut r = Vector6::zeros();
        let mut j = Matrix6::zeros();
        for (i, leg) in self.legs.iter().enumerate() {
            let (ri, row) = leg.reading_and_gradient_general(pose, &self.ik)?;
            r[i] = ri;
            j.set_row(i, &row);
        }
        Ok((r, j))
    }
}

impl KinematicModel for AccurateModel {
    /// `r_i = d3_i − off_i` with `d3_i` from the general inverse kinematics
    /// of train `i` (closed form when its joints are nominal).
    #[inline]
    fn readings(&self, pose: &Pose) -> Result<Vector6<f64>, ModelError> {
        let mut r = Vector6::zeros();
        for (i, leg) in self.legs.iter().enumerate() {
            r[i] = leg.reading(pose, &self.ik)?;
        }
        Ok(r)
    }

    /// Row `i`: the d3 row of the inverse chain Jacobian of train `i`
    /// (implicit differentiation).
    fn readings_jacobian(&self, pose: &Pose) -> Result<Matrix6<f64>, ModelError> {
        Ok(self.readings_and_jacobian(pose)?.1)
    }

    #[inline]
    fn readings_and_jacobian(
        &self,
        pose: &Pose,
    ) -> Result<(Vector6<f64>, Matrix6<f64>), ModelError> {
        let mut r = Vector6::zeros();
        let mut j = Matrix6::zeros();
        for (i, leg) in self.legs.iter().enumerate() {
            let (ri, row) = leg.reading_and_gradient(pose, &self.ik)?;
            r[i] = ri;
            j.set_row(i, &row);
        }
        Ok((r, j))
    }

    /// Eq. (4.2): unrotated, centre at `(0, 0, d_ave)`, `d_ave` the mean of
    /// `reading + off`.
    fn seed_start(&self, readings: &Vector6<f64>) -> Pose {
        let d_ave = (0..6)
            .map(|i| readings[i] + self.legs[i].parameters().off)
            .sum::<f64>()
            / 6.0;
        Pose::from_rpy(0.0, 0.0, d_ave, 0.0, 0.0, 0.0)
    }

    /// `(θ1, θ2, d3, θ4, θ5, θ6)` of every train ([`AccurateModel::joint_solutions`]).
    fn joint_variables(&self, pose: &Pose) -> Result<Option<[Vector6<f64>; 6]>, ModelError> {
        Ok(Some(self.joint_solutions(pose)?.map(|s| s.joints)))
    }

    fn parameter_count(&self) -> usize {
        PARAMETERS
    }

    /// `leg<j>.<name>` for `j = 1..6` and the names of [`LEG_PARAMETER_NAMES`].
    fn parameter_names(&self) -> Vec<String> {
        (1..=6)
            .flat_map(|j| {
                LEG_PARAMETER_NAMES
                    .iter()
                    .map(move |n| format!("leg{j}.{n}"))
            })
            .collect()
    }

    fn parameters(&self) -> DVector<f64> {
        Self::vector_of(&self.leg_parameters())
    }

    fn nominal_parameters(&self) -> DVector<f64> {
        self.nominal_vector()
    }

    /// Angles where [`LEG_PARAMETER_IS_ANGLE`], `off` an offset, the rest lengths.
    fn parameter_kinds(&self) -> Vec<ParameterKind> {
        (0..PARAMETERS)
            .map(|i| {
                let k = i % LEG_PARAMETERS;
                if LEG_PARAMETER_IS_ANGLE[k] {
                    ParameterKind::Angle
                } else if k == LEG_PARAMETERS - 1 {
                    ParameterKind::Offset
                } else {
                    ParameterKind::Length
                }
            })
            .collect()
    }

    /// Mean of `|o0_i|` (the nominal U-joint centres) and `|p_i|`.
    fn characteristic_length(&self) -> f64 {
        let s: f64 = self
            .nominal
            .iter()
            .map(|p| p.base_joint().norm() + p.p.norm())
            .sum();
        (s / 12.0).max(f64::MIN_POSITIVE)
    }

    fn model_name(&self) -> &'static str {
        "accurate"
    }

    fn with_parameters(&self, u: &DVector<f64>) -> Result<Self, ModelError> {
        if u.len() != PARAMETERS {
            return Err(ModelError::BadInput(format!(
                "the accurate model has {PARAMETERS} parameters, got {}",
                u.len()
            )));
        }
        let mut legs = self.legs;
        for (i, leg) in legs.iter_mut().enumerate() {
            let mut a = [0.0; LEG_PARAMETERS];
            a.copy_from_slice(u.rows(i * LEG_PARAMETERS, LEG_PARAMETERS).as_slice());
            *leg = Leg::new(LegParameters::from_array(&a))?;
        }
        Ok(AccurateModel {
            legs,
            nominal: self.nominal,
            ik: self.ik,
        })
    }

    /// The start of forward kinematics when none is given: the solution of
    /// the conventional model with the same joint points
    /// ([`AccurateModel::predicted_start`], about 2 µs), which saves two or
    /// three iterations of the accurate model over the seed's start.
    fn default_start(&self, readings: &Vector6<f64>) -> Pose {
        self.predicted_start(readings)
    }

    /// Block diagonal: leg `i`'s reading depends only on its own 22
    /// parameters ([`Leg::parameter_gradient`]).
    fn parameter_jacobian(&self, pose: &Pose) -> Result<DMatrix<f64>, ModelError> {
        let mut j = DMatrix::zeros(6, PARAMETERS);
        for (i, leg) in self.legs.iter().enumerate() {
            let g = leg.parameter_gradient(pose, &self.ik)?;
            for (k, v) in g.iter().enumerate() {
                j[(i, i * LEG_PARAMETERS + k)] = *v;
            }
        }
        Ok(j)
    }
}
