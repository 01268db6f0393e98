//! Ray geometry shared by the quadrature, the boundary points and the
//! gradient: the direction of `(μ, φ)` and the ray length that reaches the
//! whole bounding box (a leaf module: it imports no sibling).

use nalgebra::Vector3;

/// Unit direction for `μ = cos(polar)` and azimuth `φ`.
#[inline]
pub fn direction(mu: f64, phi: f64) -> Vector3<f64> {
    let s = (1.0 - mu * mu).max(0.0).sqrt();
    let (sp, cp) = phi.sin_cos();
    Vector3::new(s * cp, s * sp, mu)
}

/// Ray length that reaches every corner of the box from `o`.
pub fn ray_length(o: &Vector3<f64>, lo: &Vector3<f64>, hi: &Vector3<f64>) -> f64 {
    let mut m: f64 = 0.0;
    for k in 0..8 {
        let c = Vector3::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        );
        m = m.max((c - o).norm());
    }
    m * (1.0 + 1e-12) + 1e-12
}
