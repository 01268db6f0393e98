//! Conditioning as a workspace property (issue 18): the inverse condition
//! number of the manipulator Jacobian as `ik` reports it, the certified
//! search for where it crosses a bound `c` along a line, and its derivatives
//! (for boundary normals and the shape-derivative gradient).
//!
//! # The quantity
//!
//! Row `i` of the conventional manipulator Jacobian is `[û_iᵀ, (R p_i × û_i)ᵀ]`
//! with `û_i = l_i/|l_i|`, `l_i = q + R p_i − b_i` (eq. 2.2); with its
//! rotational columns divided by the plate radius `s`
//! ([`Platform::plate_radius`](crate::platform::Platform::plate_radius)) it is
//! `M(q)`, and `κ⁻¹ = σ_min(M)/σ_max(M)` (0 at a singular pose), exactly
//! [`crate::model::condition_number`]'s inverse. On the line `κ⁻¹` is
//! computed from the extreme eigenvalues of the 6×6 Gram matrix `MᵀM`
//! (`κ⁻¹ = √(λ_min/λ_max)`): the same number to about `1e-16/κ⁻²` relative,
//! checked against `condition_number` in the tests, and about three times
//! cheaper than the SVD.
//!
//! The search for where `κ⁻¹` crosses `c` along a line is in
//! [`condition_search`](super::condition_search) (which imports this file).

pub use super::certificate::Certificate;
use super::line::{IntervalSet, LegFrame};
use nalgebra::{Matrix6, Vector3};

/// The scaled manipulator Jacobian `M(q)` of `frame`'s orientation at plate
/// centre `q` (rows `[û_i, (R p_i × û_i)/s]`), see the module docs.
#[inline]
pub fn scaled_jacobian(frame: &LegFrame, q: &Vector3<f64>) -> Matrix6<f64> {
    let inv_s = 1.0 / frame.plate_scale();
    let mut j = Matrix6::zeros();
    for i in 0..6 {
        let rp = frame.plate_offsets[i];
        let l = q - frame.centres[i];
        let u = l / l.norm();
        let m = rp.cross(&u) * inv_s;
        for c in 0..3 {
            j[(i, c)] = u[c];
            j[(i, c + 3)] = m[c];
        }
    }
    j
}

/// `κ⁻¹` at `q` from the Gram matrix's extreme eigenvalues, with `σ_min`
/// and `σ_max` (module docs). Does not allocate.
#[inline]
pub fn singular_extremes(frame: &LegFrame, q: &Vector3<f64>) -> (f64, f64) {
    let j = scaled_jacobian(frame, q);
    let g = super::bracket::gram(&j);
    let ev = g.symmetric_eigenvalues();
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for &x in ev.iter() {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    (lo.max(0.0).sqrt(), hi.max(0.0).sqrt())
}

/// The inverse condition number `κ⁻¹ = σ_min/σ_max` at plate centre `q`
/// for `frame`'s orientation (0 at a singular pose).
#[inline]
pub fn inverse_condition(frame: &LegFrame, q: &Vector3<f64>) -> f64 {
    let (lo, hi) = singular_extremes(frame, q);
    if hi.is_nan() || hi <= 0.0 || lo <= hi * 1e-15 {
        0.0
    } else {
        lo / hi
    }
}

/// `∇_q κ⁻¹` at `q` by first-order perturbation of the extreme singular
/// values (`δσ_k = u_kᵀ δM v_k`), with `κ⁻¹`. `None` where `σ_min` or
/// `σ_max` is not simple (not differentiable) or the pose is singular.
pub fn inverse_condition_gradient(
    frame: &LegFrame,
    q: &Vector3<f64>,
) -> Option<(f64, Vector3<f64>)> {
    let mut d = [0.0; 3];
    let k = inverse_condition_derivatives(
        frame,
        q,
        3,
        |n, _| {
            let mut e = Vector3::zeros();
            e[n] = 1.0;
            (e, Vector3::zeros())
        },
        &[0.0; 3],
        &mut d,
    )?;
    Some((k, Vector3::new(d[0], d[1], d[2])))
}

/// Outward unit normal of the conditioning boundary at `q` (`κ⁻¹`
/// decreases outward), for boundary-area weights.
pub fn outward_normal(frame: &LegFrame, q: &Vector3<f64>) -> Option<Vector3<f64>> {
    let (_, g) = inverse_condition_gradient(frame, q)?;
    let nn = g.norm();
    (nn > 0.0 && nn.is_finite()).then(|| -g / nn)
}

/// `κ⁻¹` at `q` (bit for bit [`inverse_condition`]) and whether its
/// derivatives (as [`inverse_condition_derivatives`] defines them) were
/// written to `out` (zero otherwise), from **one** symmetric
/// eigen-decomposition of the Gram matrix `MᵀM = V Λ Vᵀ` per call: the
/// value from the extreme eigenvalues as [`singular_extremes`] takes them
/// (nalgebra's eigenvalues do not depend on whether the vectors are
/// accumulated), the right singular vectors `v_k` as the eigenvectors and
/// the left ones as `u_k = M v_k/σ_k`, so that `δσ_k = u_kᵀ δM v_k`
/// (first-order perturbation of a simple singular value). One
/// decomposition replaces the eigenvalue solve of the value and the SVD of
/// the derivatives (the GCI's integrand, issue 18); the vectors of the
/// Gram matrix are accurate to about `1e-16·σ_max²/(σ_k² − σ_min²)`, within
/// a factor `σ_max/(σ_k + σ_min) ≤ κ` of the SVD's: on workspace poses the
/// derivatives agree with the SVD's to a few 1e-12 of their scale (tested
/// at 2000 nodes), far below the gradient's own quadrature error. Fixed
/// size; does not allocate.
pub fn inverse_condition_with_derivatives(
    frame: &LegFrame,
    q: &Vector3<f64>,
    directions: usize,
    dir: impl Fn(usize, usize) -> (Vector3<f64>, Vector3<f64>),
    ds: &[f64],
    out: &mut [f64],
) -> (f64, bool) {
    out.iter_mut().for_each(|x| *x = 0.0);
    let s = frame.plate_scale();
    let m = scaled_jacobian(frame, q);
    let eig = super::bracket::gram(&m).symmetric_eigen();
    let ev = &eig.eigenvalues;
    let (mut imin, mut imax) = (0, 0);
    for k in 1..6 {
        if ev[k] < ev[imin] {
            imin = k;
        }
        if ev[k] > ev[imax] {
            imax = k;
        }
    }
    // exactly singular_extremes' fold: the extreme values of the same
    // eigenvalues (NaN-ignoring min/max)
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for &x in ev.iter() {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    let (smin, smax) = (lo.max(0.0).sqrt(), hi.max(0.0).sqrt());
    if smax.is_nan() || smax <= 0.0 || smin <= smax * 1e-15 {
        return (0.0, false);
    }
    let value = smin / smax;
    if ev[imin].max(0.0).sqrt() != smin || ev[imax].max(0.0).sqrt() != smax {
        // a NaN eigenvalue skipped by the fold: no vectors to trust
        return (value, false);
    }
    for k in 0..6 {
        let sk = ev[k].max(0.0).sqrt();
        if (k != imin && (sk - smin).abs() <= 1e-9 * smax)
            || (k != imax && (sk - smax).abs() <= 1e-9 * smax)
        {
            return (value, false);
        }
    }
    let vmin = eig.eigenvectors.column(imin).into_owned();
    let vmax = eig.eigenvectors.column(imax).into_owned();
    let umin = m * vmin / smin;
    let umax = m * vmax / smax;
    let row = |du: &Vector3<f64>, dm: &Vector3<f64>, v: &nalgebra::Vector6<f64>| {
        du.x * v[0] + du.y * v[1] + du.z * v[2] + dm.x * v[3] + dm.y * v[4] + dm.z * v[5]
    };
    for i in 0..6 {
        let rp = frame.plate_offsets[i];
        let l = q - frame.centres[i];
        let ln = l.norm();
        let uh = l / ln;
        let mrow = rp.cross(&uh);
        for (n, o) in out.iter_mut().enumerate().take(directions) {
            let (dl, drp) = dir(n, i);
            let du = (dl - uh * uh.dot(&dl)) / ln;
            let dm = (rp.cross(&du) + drp.cross(&uh)) / s - mrow * (ds[n] / (s * s));
            let dmin = umin[i] * row(&du, &dm, &vmin);
            let dmax = umax[i] * row(&du, &dm, &vmax);
            *o += (dmin * smax - smin * dmax) / (smax * smax);
        }
    }
    (value, true)
}

/// `κ⁻¹` at `q` and its derivatives in `out.len()` directions. Direction
/// `n` moves leg `i`'s vector `l_i` by `dir(n, i).0` and its plate joint
/// `R p_i` (in {B}) by `dir(n, i).1`, and the plate radius by `ds[n]`; the
/// rows `[û_i, (R p_i × û_i)/s]` are differentiated in full and
/// `δσ_k = u_kᵀ δM v_k` for the simple extreme singular values, from one
/// 6×6 SVD. `None` at a singular pose or where an extreme singular value is
/// (numerically, 1e-9 relative) multiple; `out` is then zero. Used at the
/// conditioning boundary's ray ends (few; the volume's gradient keeps its
/// bits); the GCI's integrand, at every node, uses the one-decomposition
/// [`inverse_condition_with_derivatives`], against which this is the
/// reference of the tests.
pub fn inverse_condition_derivatives(
    frame: &LegFrame,
    q: &Vector3<f64>,
    directions: usize,
    dir: impl Fn(usize, usize) -> (Vector3<f64>, Vector3<f64>),
    ds: &[f64],
    out: &mut [f64],
) -> Option<f64> {
    out.iter_mut().for_each(|x| *x = 0.0);
    let s = frame.plate_scale();
    let m = scaled_jacobian(frame, q);
    let svd = m.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let sv = svd.singular_values;
    let (mut imin, mut imax) = (0, 0);
    for k in 0..6 {
        if sv[k] < sv[imin] {
            imin = k;
        }
        if sv[k] > sv[imax] {
            imax = k;
        }
    }
    let (smin, smax) = (sv[imin], sv[imax]);
    if smax.is_nan() || smax <= 0.0 || smin <= smax * 1e-15 {
        return None;
    }
    for k in 0..6 {
        if (k != imin && (sv[k] - smin).abs() <= 1e-9 * smax)
            || (k != imax && (sv[k] - smax).abs() <= 1e-9 * smax)
        {
            return None;
        }
    }
    let (vmin, vmax) = (vt.row(imin), vt.row(imax));
    for i in 0..6 {
        let rp = frame.plate_offsets[i];
        let l = q - frame.centres[i];
        let ln = l.norm();
        let uh = l / ln;
        let mrow = rp.cross(&uh);
        for (n, o) in out.iter_mut().enumerate().take(directions) {
            let (dl, drp) = dir(n, i);
            let du = (dl - uh * uh.dot(&dl)) / ln;
            let dm = (rp.cross(&du) + drp.cross(&uh)) / s - mrow * (ds[n] / (s * s));
            let row = |v: &nalgebra::Matrix1x6<f64>| {
                du.x * v[0] + du.y * v[1] + du.z * v[2] + dm.x * v[3] + dm.y * v[4] + dm.z * v[5]
            };
            let dmin = u[(i, imin)] * row(&vmin.into_owned());
            let dmax = u[(i, imax)] * row(&vmax.into_owned());
            *o += (dmin * smax - smin * dmax) / (smax * smax);
        }
    }
    Some(smin / smax)
}

/// Gauss–Legendre 8-point abscissae (≥ 0) and weights on `[−1, 1]`.
#[allow(clippy::excessive_precision)]
const GL8: [(f64, f64); 4] = [
    (
        0.183434642495649804939476142360184,
        0.362683783378361982965150449277196,
    ),
    (
        0.525532409916328985817739049189246,
        0.313706645877887287337962201986601,
    ),
    (
        0.796666477413626739591553936475830,
        0.222381034453374470544355994426241,
    ),
    (
        0.960289856497536231683560868569473,
        0.101228536290376259152531354309962,
    ),
];

/// `Σ_k ∫_{lo_k}^{hi_k} κ̄(o + t u) t² dt` over the intervals of `set`, with
/// `κ̄` the mean of `κ⁻¹` over the orientations `frames`: a ray's share of
/// `∫_W κ̄ dV` (the numerator of the global conditioning index, Gosselin and
/// Angeles). Each interval is cut into pieces no longer than `Lmin/2` (the
/// scale on which `κ⁻¹` varies is the distance to the joints, at least
/// `Lmin` in the workspace) and integrated by 8-point Gauss–Legendre, exact
/// for `t²` times a polynomial of degree 13. Does not allocate.
pub fn ray_condition_moment(
    frames: &[LegFrame],
    o: &Vector3<f64>,
    u: &Vector3<f64>,
    set: &IntervalSet,
) -> f64 {
    let Some(f0) = frames.first() else {
        return 0.0;
    };
    let piece = 0.5 * f0.l_min();
    let inv = 1.0 / frames.len() as f64;
    let mean = |t: f64| -> f64 {
        let q = o + u * t;
        frames.iter().map(|f| inverse_condition(f, &q)).sum::<f64>() * inv
    };
    piecewise_moment(set, piece, |t, _| mean(t))
}

/// `Σ ∫ g(t) t² dt` over the intervals of `set`, each cut into at most 64
/// pieces no longer than `piece` and integrated by 8-point Gauss–Legendre:
/// the one rule of [`ray_condition_moment`] and of the GCI's gradient
/// (`gradient.rs`), so both integrate the same nodes in the same order.
/// `g(t, hw)` is called at each node `t` with `hw = ½·h·w`, the node's
/// weight without the `t²`, for integrals accumulated beside the value.
pub(crate) fn piecewise_moment(
    set: &IntervalSet,
    piece: f64,
    mut g: impl FnMut(f64, f64) -> f64,
) -> f64 {
    let mut total = 0.0;
    for (lo, hi) in set.iter() {
        let len = hi.t - lo.t;
        if len.is_nan() || len <= 0.0 {
            continue;
        }
        let n = ((len / piece).ceil() as usize).clamp(1, 64);
        let h = len / n as f64;
        for k in 0..n {
            let c = lo.t + (k as f64 + 0.5) * h;
            let mut acc = 0.0;
            for &(x, w) in &GL8 {
                for t in [c - 0.5 * h * x, c + 0.5 * h * x] {
                    acc += w * g(t, 0.5 * h * w) * t * t;
                }
            }
            total += 0.5 * h * acc;
        }
    }
    total
}

/// `1/condition_number` of the model's Jacobian as `ik` computes it: the
/// independent reference of this file's tests and of `set.rs`'s.
#[cfg(test)]
pub(crate) fn ik_inverse_condition(
    p: &crate::platform::Platform,
    q: &Vector3<f64>,
    r: &nalgebra::Rotation3<f64>,
) -> f64 {
    use crate::model::{condition_number, ConventionalModel, KinematicModel};
    let j = ConventionalModel::new(p)
        .readings_jacobian(&crate::pose::Pose::new(*q, *r))
        .unwrap();
    let c = condition_number(&j, p.plate_radius());
    if c.is_finite() {
        1.0 / c
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::platform::Platform;
    use crate::pose::rotation_from_rpy;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn agrees_with_ik_condition_number() {
        let p = Platform::standard();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..200 {
            let r = rotation_from_rpy(
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
            );
            let q = Vector3::new(
                rng.random_range(-2.0..2.0),
                rng.random_range(-2.0..2.0),
                rng.random_range(3.5..7.5),
            );
            let f = LegFrame::new(&p, &r);
            let (a, b) = (inverse_condition(&f, &q), ik_inverse_condition(&p, &q, &r));
            assert!((a - b).abs() < 1e-12 * b.max(1e-3), "{a} vs {b}");
        }
    }

    /// The one-decomposition integrand (the eigen-decomposition of `MᵀM`)
    /// against the previous one (the eigenvalue solve for the value, the
    /// SVD for the derivatives) at 2000 random workspace nodes, 8 random
    /// design directions each: the value bit for bit, the derivatives to
    /// 1e-10 of their scale (observed: a few 1e-12, where the two smallest
    /// singular values are close and the Gram matrix's vectors lose a factor
    /// `σ_max/(σ_k + σ_min)` against the SVD's).
    #[test]
    fn one_eigen_decomposition_matches_the_svd_integrand() {
        let p = Platform::standard();
        let mut rng = ChaCha8Rng::seed_from_u64(18);
        let (mut compared, mut worst, mut lowest) = (0, 0.0f64, f64::INFINITY);
        for _ in 0..2000 {
            let r = rotation_from_rpy(
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
            );
            let f = LegFrame::new(&p, &r);
            let q = Vector3::new(
                rng.random_range(-2.5..2.5),
                rng.random_range(-2.5..2.5),
                rng.random_range(3.0..8.0),
            );
            let dirs: Vec<[Vector3<f64>; 12]> = (0..8)
                .map(|_| {
                    std::array::from_fn(|_| {
                        Vector3::new(
                            rng.random_range(-1.0..1.0),
                            rng.random_range(-1.0..1.0),
                            rng.random_range(-1.0..1.0),
                        )
                    })
                })
                .collect();
            let ds: Vec<f64> = (0..8).map(|_| rng.random_range(-0.5..0.5)).collect();
            let dir = |n: usize, i: usize| (dirs[n][i], dirs[n][6 + i]);
            let (mut a, mut b) = ([0.0; 8], [0.0; 8]);
            let (k, ok) = inverse_condition_with_derivatives(&f, &q, 8, dir, &ds, &mut a);
            assert_eq!(k.to_bits(), inverse_condition(&f, &q).to_bits());
            let reference = inverse_condition_derivatives(&f, &q, 8, dir, &ds, &mut b);
            assert_eq!(ok, reference.is_some(), "differentiable at {q:?}");
            let Some(ks) = reference else {
                assert!(a.iter().all(|&x| x == 0.0));
                continue;
            };
            assert!((k - ks).abs() <= 1e-13 * ks, "{k} vs {ks}");
            let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for (x, y) in a.iter().zip(&b) {
                let e = (x - y).abs() / scale;
                worst = worst.max(e);
                assert!(e < 1e-10, "{x} vs {y} (scale {scale}, κ⁻¹ {k})");
            }
            compared += 1;
            lowest = lowest.min(k);
        }
        assert!(
            compared > 1500 && lowest < 0.05,
            "{compared} nodes, lowest κ⁻¹ {lowest}"
        );
        eprintln!(
            "{compared} nodes, worst relative difference {worst:.1e}, lowest κ⁻¹ {lowest:.3}"
        );
    }

    #[test]
    fn gradient_matches_central_differences() {
        let p = Platform::standard();
        let r = rotation_from_rpy(0.1, -0.05, 0.08);
        let f = LegFrame::new(&p, &r);
        let q = Vector3::new(0.4, -0.3, 5.2);
        let (k, g) = inverse_condition_gradient(&f, &q).unwrap();
        assert!((k - inverse_condition(&f, &q)).abs() < 1e-13);
        for c in 0..3 {
            let mut e = Vector3::zeros();
            e[c] = 1e-5;
            let fd = (inverse_condition(&f, &(q + e)) - inverse_condition(&f, &(q - e))) / 2e-5;
            assert!((fd - g[c]).abs() < 1e-7, "{c}: {fd} vs {}", g[c]);
        }
    }
}
