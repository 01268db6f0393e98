//! Denavit–Hartenberg transforms, eqs. (3.1)–(3.3), and the allocation-free
//! frame walk the joint-link train is evaluated with.
//!
//! A D-H transform from frame `{i−1}` to `{i}` is
//! `T_i = Rz(θ_i)·Tz(d_i)·Tx(a_i)·Rx(α_i)`: rotation
//! `R_i = Rz(θ_i)·Rx(α_i)` (eq. 3.2) and translation
//! `q_i = [a_i cos θ_i, a_i sin θ_i, d_i]` (eq. 3.3).

use nalgebra::{Matrix3, Matrix4, Vector3};

/// The four D-H parameters of one transform (lengths in the platform's unit,
/// angles in radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dh {
    /// Link length `a`: distance between `Z_{i−1}` and `Z_i`.
    pub a: f64,
    /// Link offset `d`: distance from `X_{i−1}` to `X_i` along `Z_{i−1}`.
    pub d: f64,
    /// Twist `α`: angle from `Z_{i−1}` to `Z_i` about `X_i`.
    pub alpha: f64,
    /// Joint angle `θ`: angle from `X_{i−1}` to `X_i` about `Z_{i−1}`.
    pub theta: f64,
}

impl Dh {
    /// A transform from its parameters.
    pub fn new(a: f64, d: f64, alpha: f64, theta: f64) -> Self {
        Dh { a, d, alpha, theta }
    }

    /// `R_i` of eq. (3.2).
    pub fn rotation(&self) -> Matrix3<f64> {
        let (st, ct) = self.theta.sin_cos();
        let (sa, ca) = self.alpha.sin_cos();
        Matrix3::new(ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca)
    }

    /// `q_i` of eq. (3.3).
    pub fn translation(&self) -> Vector3<f64> {
        let (st, ct) = self.theta.sin_cos();
        Vector3::new(self.a * ct, self.a * st, self.d)
    }

    /// The homogeneous transform `T_i` of eq. (3.1).
    pub fn matrix(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation());
        m.fixed_view_mut::<3, 1>(0, 3)
            .copy_from(&self.translation());
        m
    }
}

/// A frame `{k}` of the train expressed in {B}: its axes (the columns of
/// `r`) and its origin `o`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Axes `[x_k y_k z_k]` in {B}.
    pub r: Matrix3<f64>,
    /// Origin `o_k` in {B}.
    pub o: Vector3<f64>,
}

impl Frame {
    /// The base frame {B}.
    #[inline]
    pub fn base() -> Self {
        Frame {
            r: Matrix3::identity(),
            o: Vector3::zeros(),
        }
    }

    /// `z` axis of this frame.
    #[inline]
    pub fn z(&self) -> Vector3<f64> {
        self.r.column(2).into_owned()
    }

    /// `x` axis of this frame.
    #[inline]
    pub fn x(&self) -> Vector3<f64> {
        self.r.column(0).into_owned()
    }

    /// Move to the next frame by the D-H transform with `cos θ, sin θ`, `d`,
    /// `a`, `cos α, sin α`: `F ← F·Rz(θ)·Tz(d)·Tx(a)·Rx(α)`, done on the
    /// columns (about 40 flops, no matrix product).
    #[inline]
    pub fn step(&mut self, ct: f64, st: f64, d: f64, a: f64, ca: f64, sa: f64) {
        let x = self.r.column(0).into_owned();
        let y = self.r.column(1).into_owned();
        let z = self.r.column(2).into_owned();
        let xn = x * ct + y * st;
        let yn = y * ct - x * st;
        self.o += z * d + xn * a;
        let y2 = yn * ca + z * sa;
        let z2 = z * ca - yn * sa;
        self.r.set_column(0, &xn);
        self.r.set_column(1, &y2);
        self.r.set_column(2, &z2);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matrix_is_rz_tz_tx_rx() {
        let dh = Dh::new(0.7, -0.3, 0.4, 1.1);
        let rz = Matrix4::new_rotation(Vector3::new(0.0, 0.0, dh.theta));
        let tz = Matrix4::new_translation(&Vector3::new(0.0, 0.0, dh.d));
        let tx = Matrix4::new_translation(&Vector3::new(dh.a, 0.0, 0.0));
        let rx = Matrix4::new_rotation(Vector3::new(dh.alpha, 0.0, 0.0));
        assert!((dh.matrix() - rz * tz * tx * rx).norm() < 1e-15);
    }

    #[test]
    fn frame_step_equals_matrix_product() {
        let a = Dh::new(0.7, -0.3, 0.4, 1.1);
        let b = Dh::new(-0.2, 0.5, -1.3, 2.4);
        let mut f = Frame::base();
        for dh in [a, b] {
            let (st, ct) = dh.theta.sin_cos();
            let (sa, ca) = dh.alpha.sin_cos();
            f.step(ct, st, dh.d, dh.a, ca, sa);
        }
        let m = a.matrix() * b.matrix();
        assert!((f.r - m.fixed_view::<3, 3>(0, 0)).norm() < 1e-15);
        assert!((f.o - m.fixed_view::<3, 1>(0, 3)).norm() < 1e-15);
    }
}
