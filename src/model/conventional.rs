//! The conventional model: joints as points, chapter 2 and section 4.1.

use super::{KinematicModel, ModelError, ParameterKind};
use crate::platform::Platform;
use crate::pose::Pose;
use nalgebra::{DMatrix, DVector, Matrix6, Vector3, Vector6};

/// The conventional (joints-as-points) model: leg `i` runs from the base
/// joint `b_i` to the plate joint `p_i`, and its reading is its length minus
/// the offset `off_i`. Its 42 parameters follow Table C.1:
/// `b1x … b6z, p1x … p6z, off1 … off6`.
#[derive(Debug, Clone, PartialEq)]
pub struct ConventionalModel {
    /// Base joint centres `b_i` in {B}.
    pub base: [Vector3<f64>; 6],
    /// Plate joint centres `p_i` in {P}.
    pub plate: [Vector3<f64>; 6],
    /// Leg offsets: actual length = reading + `offsets[i]`.
    pub offsets: [f64; 6],
    /// The nominal parameters (42, model order) the actual ones deviate from.
    nominal: [f64; 42],
}

impl ConventionalModel {
    /// The readings at `pose` in closed form, `r_i = |R p_i + q − b_i| −
    /// off_i` (eqs. 2.2–2.3): infallible, no allocation, no iteration (the
    /// controller's compensation path calls it directly).
    #[inline]
    pub fn leg_readings(&self, pose: &Pose) -> Vector6<f64> {
        let r = pose.rotation.matrix();
        Vector6::from_fn(|i, _| {
            (r * self.plate[i] + pose.position - self.base[i]).norm() - self.offsets[i]
        })
    }

    /// The nominal model of a platform (zero offsets).
    pub fn new(platform: &Platform) -> Self {
        Self::from_parts(*platform.base_joints(), *platform.plate_joints(), [0.0; 6])
    }

    /// A model from joint centres and offsets, which are also its nominal
    /// parameters.
    pub fn from_parts(
        base: [Vector3<f64>; 6],
        plate: [Vector3<f64>; 6],
        offsets: [f64; 6],
    ) -> Self {
        // Filled without a heap allocation: the accurate model builds one of
        // these for every forward kinematics start (`conventional_equivalent`).
        let mut nominal = [0.0; 42];
        for i in 0..6 {
            for c in 0..3 {
                nominal[3 * i + c] = base[i][c];
                nominal[18 + 3 * i + c] = plate[i][c];
            }
            nominal[36 + i] = offsets[i];
        }
        ConventionalModel {
            base,
            plate,
            offsets,
            nominal,
        }
    }

    /// The same actual parameters with other nominal ones (42, model order).
    pub fn with_nominal(mut self, nominal: &DVector<f64>) -> Result<Self, ModelError> {
        if nominal.len() != 42 || nominal.iter().any(|v| !v.is_finite()) {
            return Err(ModelError::BadInput(
                "the conventional model needs 42 finite nominal parameters".into(),
            ));
        }
        self.nominal.copy_from_slice(nominal.as_slice());
        Ok(self)
    }

    /// Leg vectors `l_i = R p_i + q − b_i`, eq. (2.2).
    #[inline]
    pub fn leg_vectors(&self, pose: &Pose) -> [Vector3<f64>; 6] {
        let r = pose.rotation.matrix();
        std::array::from_fn(|i| r * self.plate[i] + pose.position - self.base[i])
    }

    /// Leg lengths `L_i = |R p_i + q − b_i|`, eq. (2.3).
    #[inline]
    pub fn leg_lengths(&self, pose: &Pose) -> Vector6<f64> {
        let l = self.leg_vectors(pose);
        Vector6::from_fn(|i, _| l[i].norm())
    }

    #[inline]
    fn readings_and_jacobian_impl(&self, pose: &Pose) -> (Vector6<f64>, Matrix6<f64>) {
        let r = pose.rotation.matrix();
        let mut out = Vector6::zeros();
        let mut j = Matrix6::zeros();
        for i in 0..6 {
            let rp = r * self.plate[i];
            let l = rp + pose.position - self.base[i];
            let len = l.norm();
            let u = l / len;
            let m = rp.cross(&u);
            out[i] = len - self.offsets[i];
            j[(i, 0)] = u.x;
            j[(i, 1)] = u.y;
            j[(i, 2)] = u.z;
            j[(i, 3)] = m.x;
            j[(i, 4)] = m.y;
            j[(i, 5)] = m.z;
        }
        (out, j)
    }
}

impl KinematicModel for ConventionalModel {
    /// `r_i = |R p_i + q − b_i| − off_i`, eqs. (2.2)–(2.3).
    #[inline]
    fn readings(&self, pose: &Pose) -> Result<Vector6<f64>, ModelError> {
        Ok(self.leg_readings(pose))
    }

    /// Row `i`: `[u_iᵀ, (R p_i × u_i)ᵀ]` with `u_i = l_i/|l_i|`.
    #[inline]
    fn readings_jacobian(&self, pose: &Pose) -> Result<Matrix6<f64>, ModelError> {
        Ok(self.readings_and_jacobian_impl(pose).1)
    }

    #[inline]
    fn readings_and_jacobian(
        &self,
        pose: &Pose,
    ) -> Result<(Vector6<f64>, Matrix6<f64>), ModelError> {
        Ok(self.readings_and_jacobian_impl(pose))
    }

    /// Eq. (4.2): `x = [0, 0, d_ave]`, no rotation, `d_ave` the mean actual leg length.
    fn seed_start(&self, readings: &Vector6<f64>) -> Pose {
        let d_ave = (0..6).map(|i| readings[i] + self.offsets[i]).sum::<f64>() / 6.0;
        Pose::from_rpy(0.0, 0.0, d_ave, 0.0, 0.0, 0.0)
    }

    fn parameter_count(&self) -> usize {
        42
    }

    fn parameter_names(&self) -> Vec<String> {
        let mut names = Vec::with_capacity(42);
        for prefix in ["b", "p"] {
            for i in 1..=6 {
                for c in ["x", "y", "z"] {
                    names.push(format!("{prefix}{i}{c}"));
                }
            }
        }
        for i in 1..=6 {
            names.push(format!("off{i}"));
        }
        names
    }

    fn parameters(&self) -> DVector<f64> {
        let mut v = DVector::zeros(42);
        for i in 0..6 {
            for c in 0..3 {
                v[3 * i + c] = self.base[i][c];
                v[18 + 3 * i + c] = self.plate[i][c];
            }
            v[36 + i] = self.offsets[i];
        }
        v
    }

    fn with_parameters(&self, u: &DVector<f64>) -> Result<Self, ModelError> {
        if u.len() != 42 {
            return Err(ModelError::BadInput(format!(
                "the conventional model has 42 parameters, got {}",
                u.len()
            )));
        }
        if u.iter().any(|x| !x.is_finite()) {
            return Err(ModelError::BadInput("parameters must be finite".into()));
        }
        Ok(ConventionalModel {
            base: std::array::from_fn(|i| Vector3::new(u[3 * i], u[3 * i + 1], u[3 * i + 2])),
            plate: std::array::from_fn(|i| {
                Vector3::new(u[18 + 3 * i], u[19 + 3 * i], u[20 + 3 * i])
            }),
            offsets: std::array::from_fn(|i| u[36 + i]),
            nominal: self.nominal,
        })
    }

    fn nominal_parameters(&self) -> DVector<f64> {
        DVector::from_column_slice(&self.nominal)
    }

    /// `b*`, `p*` lengths, `off*` offsets.
    fn parameter_kinds(&self) -> Vec<ParameterKind> {
        (0..42)
            .map(|k| {
                if k < 36 {
                    ParameterKind::Length
                } else {
                    ParameterKind::Offset
                }
            })
            .collect()
    }

    fn characteristic_length(&self) -> f64 {
        let n = &self.nominal;
        let s: f64 = (0..12)
            .map(|i| Vector3::new(n[3 * i], n[3 * i + 1], n[3 * i + 2]).norm())
            .sum();
        (s / 12.0).max(f64::MIN_POSITIVE)
    }

    fn model_name(&self) -> &'static str {
        "conventional"
    }

    /// `∂r_i/∂b_i = −u_i`, `∂r_i/∂p_i = Rᵀu_i`, `∂r_i/∂off_i = −1`.
    fn parameter_jacobian(&self, pose: &Pose) -> Result<DMatrix<f64>, ModelError> {
        let r = pose.rotation.matrix();
        let l = self.leg_vectors(pose);
        let mut j = DMatrix::zeros(6, 42);
        for i in 0..6 {
            let u = l[i].normalize();
            let up = r.transpose() * u;
            for c in 0..3 {
                j[(i, 3 * i + c)] = -u[c];
                j[(i, 18 + 3 * i + c)] = up[c];
            }
            j[(i, 36 + i)] = -1.0;
        }
        Ok(j)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobians_match_finite_differences() {
        let m = ConventionalModel::new(&Platform::standard());
        let pose = Pose::from_rpy_deg(0.3, -0.2, 5.5, 7.0, -4.0, 3.0);
        let j = m.readings_jacobian(&pose).unwrap();
        let h = 1e-6;
        for k in 0..6 {
            let mut t = Vector6::zeros();
            t[k] = h;
            let fd = (m.readings(&pose.moved_by(&t)).unwrap()
                - m.readings(&pose.moved_by(&-t)).unwrap())
                / (2.0 * h);
            assert!((fd - j.column(k)).norm() < 1e-8, "pose column {k}");
        }
        let ju = m.parameter_jacobian(&pose).unwrap();
        let u0 = m.parameters();
        for k in 0..42 {
            let mut up = u0.clone();
            let mut um = u0.clone();
            up[k] += h;
            um[k] -= h;
            let fd = (m.with_parameters(&up).unwrap().readings(&pose).unwrap()
                - m.with_parameters(&um).unwrap().readings(&pose).unwrap())
                / (2.0 * h);
            assert!((fd - ju.column(k)).norm() < 1e-8, "parameter {k}");
        }
    }

    #[test]
    fn parameter_roundtrip_and_names() {
        let m = ConventionalModel::new(&Platform::standard());
        let names = m.parameter_names();
        assert_eq!(names.len(), 42);
        assert_eq!(names[0], "b1x");
        assert_eq!(names[20], "p1z");
        assert_eq!(names[41], "off6");
        let back = m.with_parameters(&m.parameters()).unwrap();
        assert_eq!(back, m);
    }
}
