//! Closed-form feasible set of the plate centre along one line, at a fixed
//! orientation (section 2.2, done exactly).
//!
//! At a fixed rotation `R` the leg vector of eq. (2.2) is `l_i = q − c_i` with
//! `c_i = b_i − R p_i`, so along the line `q(t) = o + t u` (`|u| = 1`)
//!
//! * the leg-length conditions of eq. (2.4) are `Lmin² ≤ |a_i + t u|² ≤ Lmax²`
//!   with `a_i = o − c_i`: spherical shells about `c_i`, quadratic in `t`;
//! * each joint-angle condition of eqs. (2.5)/(2.6), `l_i·n ≥ cos θmax |l_i|`
//!   (`n = n_b_i`, or `R n_p_i` for the plate), is a circular cone with apex
//!   `c_i` and axis `n`. For `θmax ≤ 90°` it is `l_i·n ≥ 0` and
//!   `(l_i·n)² − cos²θmax |l_i|² ≥ 0`; for `θmax > 90°` it is `l_i·n ≥ 0` or
//!   `(l_i·n)² − cos²θmax |l_i|² ≤ 0`. Both are quadratic in `t`;
//! * the interference condition `D_i ≥ D` of eq. (2.7) is not algebraic of low
//!   degree, but the segment distance is 1-Lipschitz in `q` (moving `q` by `δ`
//!   moves every point of both legs by at most `|δ|`), which gives a root
//!   search along the line that cannot miss a crossing ([`trace_interference`]).
//!
//! The feasible set on `[t_min, t_max]` is therefore a finite union of closed
//! intervals. Every interval end carries the constraint that defines it, so
//! the workspace boundary and the share bound by each constraint come out of
//! the same computation. Nothing here allocates: sets are fixed-capacity
//! arrays of [`INTERVAL_CAPACITY`] intervals.

use super::interval::quadratic_set;
pub use super::interval::{Bound, End, IntervalSet, Pieces, INTERVAL_CAPACITY};
use crate::constraints::{segment_distance, ConstraintKind};
use crate::platform::Platform;
use nalgebra::{Rotation3, Vector3};

/// Everything about one orientation that the line computations need.
#[derive(Debug, Clone, Copy)]
pub struct LegFrame {
    /// Apexes `c_i = b_i − R p_i` of the shells and cones.
    pub centres: [Vector3<f64>; 6],
    /// Base joint axes `n_b_i`.
    pub base_axes: [Vector3<f64>; 6],
    /// Plate joint axes `R n_p_i` in {B}.
    pub plate_axes: [Vector3<f64>; 6],
    /// Base joints `b_i`.
    pub base_joints: [Vector3<f64>; 6],
    /// `R p_i`: plate joints relative to the plate centre, in {B}.
    pub plate_offsets: [Vector3<f64>; 6],
    l_min2: f64,
    l_max2: f64,
    cos_b: f64,
    cos_p: f64,
    link_diameter: f64,
    /// Length scale (`Lmax`) for tolerances.
    pub scale: f64,
    /// Plate radius `s` (mean `|p_i|`), the scale of the rotational columns
    /// of the manipulator Jacobian (as `ik` reports its condition number).
    plate_scale: f64,
    /// Number of this orientation in its set (written into the bounds).
    pub orientation: u16,
    /// A point from which many lines start (the ray centre) and the pair
    /// margins `D_i − D` there, so that rays do not recompute them.
    origin: Vector3<f64>,
    origin_margins: [f64; 6],
}

impl LegFrame {
    /// The frame of `platform` at rotation `r`.
    pub fn new(platform: &Platform, r: &Rotation3<f64>) -> Self {
        let rm = r.matrix();
        let plate_offsets: [Vector3<f64>; 6] =
            std::array::from_fn(|i| rm * platform.plate_joints()[i]);
        let lim = &platform.limits();
        LegFrame {
            centres: std::array::from_fn(|i| platform.base_joints()[i] - plate_offsets[i]),
            base_axes: *platform.base_directions(),
            plate_axes: std::array::from_fn(|i| rm * platform.plate_directions()[i]),
            base_joints: *platform.base_joints(),
            plate_offsets,
            l_min2: lim.l_min * lim.l_min,
            l_max2: lim.l_max * lim.l_max,
            cos_b: lim.theta_b_max.cos(),
            cos_p: lim.theta_p_max.cos(),
            link_diameter: lim.link_diameter,
            scale: lim.l_max,
            plate_scale: platform.plate_radius(),
            orientation: 0,
            origin: Vector3::repeat(f64::NAN),
            origin_margins: [f64::NAN; 6],
        }
    }

    /// The same frame with the interference margins at `o` cached (for
    /// lines starting at `o`).
    pub fn with_origin(mut self, o: Vector3<f64>) -> Self {
        self.origin_margins = std::array::from_fn(|i| self.pair_margin(i, &o));
        self.origin = o;
        self
    }

    /// The shortest leg length `Lmin`.
    pub fn l_min(&self) -> f64 {
        self.l_min2.sqrt()
    }

    /// Whether the interference condition applies to this frame with
    /// `opts` (a link diameter `D > 0` and `opts.interference`), and the
    /// absolute root tolerance of its search.
    pub fn interference_tolerance(&self, opts: &LineOptions) -> Option<f64> {
        (opts.interference && self.link_diameter > 0.0).then_some(opts.root_tolerance * self.scale)
    }

    /// Plate radius (mean `|p_i|`), the scale of the conditioning bound.
    pub fn plate_scale(&self) -> f64 {
        self.plate_scale
    }

    /// The same frame numbered `k` in an orientation set.
    pub fn numbered(mut self, k: u16) -> Self {
        self.orientation = k;
        self
    }

    fn bound(&self, kind: ConstraintKind, index: u8) -> Bound {
        Bound::Constraint {
            kind,
            index,
            orientation: self.orientation,
        }
    }

    /// Axis-aligned box containing the workspace of this orientation: the
    /// intersection of the boxes of the balls `|q − c_i| ≤ Lmax`.
    /// `None` when the balls' boxes do not overlap (empty workspace).
    pub fn bounding_box(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let r = self.l_max2.sqrt();
        let mut lo = Vector3::repeat(f64::NEG_INFINITY);
        let mut hi = Vector3::repeat(f64::INFINITY);
        for c in &self.centres {
            lo = lo.sup(&(c - Vector3::repeat(r)));
            hi = hi.inf(&(c + Vector3::repeat(r)));
        }
        (0..3).all(|k| lo[k] < hi[k]).then_some((lo, hi))
    }

    /// `D_i − D` for the pair of legs `i`, `i+1` at plate centre `q`.
    #[inline]
    pub fn pair_margin(&self, i: usize, q: &Vector3<f64>) -> f64 {
        let j = (i + 1) % 6;
        let pi = q + self.plate_offsets[i];
        let pj = q + self.plate_offsets[j];
        segment_distance(&self.base_joints[i], &pi, &self.base_joints[j], &pj).0
            - self.link_diameter
    }

    /// Minimum over adjacent leg pairs of `D_i − D` at plate centre `q`, with
    /// the pair index and the closest-point parameters `(s, t)` of that pair.
    #[inline]
    pub fn interference_margin(&self, q: &Vector3<f64>) -> (f64, usize, f64, f64) {
        let mut best = (f64::INFINITY, 0, 0.0, 0.0);
        for i in 0..6 {
            let j = (i + 1) % 6;
            let pi = q + self.plate_offsets[i];
            let pj = q + self.plate_offsets[j];
            let (d, s, t) = segment_distance(&self.base_joints[i], &pi, &self.base_joints[j], &pj);
            if d < best.0 {
                best = (d, i, s, t);
            }
        }
        (best.0 - self.link_diameter, best.1, best.2, best.3)
    }

    /// Outward normal (unnormalised direction of increasing violation) of the
    /// constraint `bound` at the point `q`, for boundary-area weights (`None`
    /// for the conditioning bound: see
    /// [`conditioning::outward_normal`](super::conditioning::outward_normal)).
    pub fn outward_normal(&self, bound: Bound, q: &Vector3<f64>) -> Option<Vector3<f64>> {
        let Bound::Constraint { kind, index, .. } = bound else {
            return None;
        };
        let i = index as usize;
        let l = q - self.centres[i];
        let n = match kind {
            ConstraintKind::LegMax => l,
            ConstraintKind::LegMin => -l,
            // margin l·n − cos θ |l| decreases outward
            ConstraintKind::BaseJoint => -(self.base_axes[i] - l * (self.cos_b / l.norm())),
            ConstraintKind::PlateJoint => -(self.plate_axes[i] - l * (self.cos_p / l.norm())),
            ConstraintKind::Interference => {
                // ∇D = (s − t)(P_s − P_t)/|P_s − P_t|: a point at parameter s
                // of leg i moves by s·δ when q moves by δ (envelope theorem).
                let j = (i + 1) % 6;
                let pi = q + self.plate_offsets[i];
                let pj = q + self.plate_offsets[j];
                let (_, s, t) =
                    segment_distance(&self.base_joints[i], &pi, &self.base_joints[j], &pj);
                let a = self.base_joints[i] + (pi - self.base_joints[i]) * s;
                let b = self.base_joints[j] + (pj - self.base_joints[j]) * t;
                -(a - b) * (s - t)
            }
        };
        let nn = n.norm();
        (nn > 0.0 && nn.is_finite()).then(|| n / nn)
    }
}

/// Options of the line computation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineOptions {
    /// Include the interference condition (skipped anyway when `D = 0`).
    pub interference: bool,
    /// Absolute tolerance of interference roots, relative to `Lmax`.
    pub root_tolerance: f64,
    /// Lower bound `c` on the inverse condition number `κ⁻¹` of the
    /// manipulator Jacobian (as `ik` reports it: rotational columns scaled by
    /// the plate radius) at every pose counted; `0` (the default) is no
    /// bound. Found along each line by the certified search of
    /// [`conditioning`](super::conditioning), after the other constraints
    /// (in [`set_on_line`](super::set::set_on_line); [`feasible_on_line`]
    /// is the closed-form part only).
    pub min_inverse_condition: f64,
    /// The certificate of that search (the pencil certificate by default;
    /// the Lipschitz one is kept for comparison).
    pub conditioning_certificate: super::certificate::Certificate,
}

impl Default for LineOptions {
    fn default() -> Self {
        LineOptions {
            interference: true,
            root_tolerance: 1e-10,
            min_inverse_condition: 0.0,
            conditioning_certificate: super::certificate::Certificate::Pencil,
        }
    }
}

/// Feasible set on the line `o + t u`, `t ∈ [t_min, t_max]` (`u` unit), at
/// the orientation of `frame`; written to `out`. `tmp` is scratch space.
#[allow(clippy::too_many_arguments)]
pub fn feasible_on_line(
    frame: &LegFrame,
    o: &Vector3<f64>,
    u: &Vector3<f64>,
    t_min: f64,
    t_max: f64,
    opts: &LineOptions,
    out: &mut IntervalSet,
    tmp: &mut IntervalSet,
) {
    *out = IntervalSet::domain(t_min, t_max);
    let mut cur: &mut IntervalSet = out;
    let mut nxt: &mut IntervalSet = tmp;
    let mut swapped = false;
    'legs: for i in 0..6 {
        let a = o - frame.centres[i];
        let b = a.dot(u);
        let aa = a.norm_squared();
        let idx = i as u8;
        // |l|² = t² + 2 b t + |a|²
        let conds = [
            quadratic_set(
                1.0,
                b,
                aa - frame.l_max2,
                false,
                t_min,
                t_max,
                frame.bound(ConstraintKind::LegMax, idx),
            ),
            quadratic_set(
                1.0,
                b,
                aa - frame.l_min2,
                true,
                t_min,
                t_max,
                frame.bound(ConstraintKind::LegMin, idx),
            ),
            cone_set(
                &a,
                u,
                b,
                aa,
                &frame.base_axes[i],
                frame.cos_b,
                (t_min, t_max),
                frame.bound(ConstraintKind::BaseJoint, idx),
            ),
            cone_set(
                &a,
                u,
                b,
                aa,
                &frame.plate_axes[i],
                frame.cos_p,
                (t_min, t_max),
                frame.bound(ConstraintKind::PlateJoint, idx),
            ),
        ];
        for p in &conds {
            cur.intersect_into(p, nxt);
            std::mem::swap(&mut cur, &mut nxt);
            swapped = !swapped;
            if cur.is_empty() {
                break 'legs;
            }
        }
    }
    if opts.interference && frame.link_diameter > 0.0 {
        // one adjacent pair at a time, each only where the others allow
        for pair in 0..6 {
            if cur.is_empty() {
                break;
            }
            trace_interference(
                frame,
                pair,
                o,
                u,
                cur,
                nxt,
                opts.root_tolerance * frame.scale,
            );
            std::mem::swap(&mut cur, &mut nxt);
            swapped = !swapped;
        }
    }
    if swapped {
        *nxt = *cur;
    }
}

/// The joint cone `l·n ≥ k|l|` along `a + t u` (`k = cos θmax`).
#[inline]
#[allow(clippy::too_many_arguments)]
fn cone_set(
    a: &Vector3<f64>,
    u: &Vector3<f64>,
    b: f64,
    aa: f64,
    n: &Vector3<f64>,
    k: f64,
    range: (f64, f64),
    bound: Bound,
) -> Pieces {
    let alpha = a.dot(n);
    let beta = u.dot(n);
    let k2 = k * k;
    // Q(t) = (α + βt)² − k²|l|²
    let qa = beta * beta - k2;
    let qb = alpha * beta - k2 * b;
    let qc = alpha * alpha - k2 * aa;
    let (t0, t1) = range;
    let half = quadratic_set(0.0, 0.5 * beta, alpha, true, t0, t1, bound);
    if k >= 0.0 {
        Pieces::intersect(half, quadratic_set(qa, qb, qc, true, t0, t1, bound))
    } else {
        Pieces::union(half, quadratic_set(qa, qb, qc, false, t0, t1, bound))
    }
}

/// Cut `set` by `D_pair ≥ D` (legs `pair`, `pair+1`), writing the result to
/// `out`. Pairs are traced one at a time, each only where the previous ones
/// left the line feasible.
///
/// `g(t) = D_pair(q(t)) − D` is 1-Lipschitz in `t` (moving the plate centre
/// by `δ` moves every point of both legs by at most `|δ|`), so on `[a, b]`
/// with `g(a)`, `g(b)` of one sign and `|g(a)| + |g(b)| ≥ b − a` the sign
/// cannot change: `g` would have to reach 0 and come back, which takes more
/// length than that. Intervals without this certificate are halved; a sign
/// change is bisected to `tol`. No crossing wider than `tol` can be missed.
#[allow(clippy::too_many_arguments)]
pub fn trace_interference(
    frame: &LegFrame,
    pair: usize,
    o: &Vector3<f64>,
    u: &Vector3<f64>,
    set: &IntervalSet,
    out: &mut IntervalSet,
    tol: f64,
) {
    out.len = 0;
    out.overflowed = set.overflowed;
    let tracer = Tracer {
        frame,
        pair,
        o,
        u,
        tol,
        budget: std::cell::Cell::new(TRACE_BUDGET),
    };
    for (lo, hi) in set.iter() {
        let ga = tracer.g(lo.t);
        let gb = tracer.g(hi.t);
        let mut open = (ga >= 0.0).then_some(lo);
        tracer.refine(lo.t, ga, hi.t, gb, &mut open, out);
        if let Some(s) = open {
            out.push(s, hi);
        }
    }
    if tracer.budget.get() == 0 {
        out.overflowed = true;
    }
}

/// Evaluations allowed per pair and line. Only degenerate lines reach it:
/// legs that stay within rounding of distance `D` over a stretch (e.g. base
/// joints exactly `D` apart) leave every interval uncertified. The rest of
/// such a line is then decided by the sign at the interval ends, and the
/// set is flagged as [`IntervalSet::overflowed`].
const TRACE_BUDGET: usize = 2048;

struct Tracer<'a> {
    frame: &'a LegFrame,
    pair: usize,
    o: &'a Vector3<f64>,
    u: &'a Vector3<f64>,
    tol: f64,
    budget: std::cell::Cell<usize>,
}

impl Tracer<'_> {
    #[inline]
    fn g(&self, t: f64) -> f64 {
        if t == 0.0 && *self.o == self.frame.origin {
            return self.frame.origin_margins[self.pair];
        }
        self.budget.set(self.budget.get().saturating_sub(1));
        self.frame.pair_margin(self.pair, &(self.o + self.u * t))
    }

    /// Process `[a, b]` left to right: `open` holds the start of the feasible
    /// interval in progress (`Some` exactly when `g(a) ≥ 0`).
    fn refine(
        &self,
        a: f64,
        ga: f64,
        b: f64,
        gb: f64,
        open: &mut Option<End>,
        out: &mut IntervalSet,
    ) {
        let same = (ga >= 0.0) == (gb >= 0.0);
        if same && (ga.abs() + gb.abs() >= b - a || self.budget.get() == 0) {
            return;
        }
        if b - a <= self.tol || self.budget.get() == 0 {
            if !same {
                let root = End {
                    t: 0.5 * (a + b),
                    bound: self
                        .frame
                        .bound(ConstraintKind::Interference, self.pair as u8),
                };
                if ga >= 0.0 {
                    if let Some(s) = open.take() {
                        out.push(s, root);
                    }
                } else {
                    *open = Some(root);
                }
            }
            return;
        }
        let m = 0.5 * (a + b);
        let gm = self.g(m);
        self.refine(a, ga, m, gm, open, out);
        self.refine(m, gm, b, gb, open, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::constraints::is_feasible;
    use crate::platform::{Limits, MountingSpec};
    use crate::pose::{rotation_from_rpy, Pose};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn check_agreement(platform: &Platform, r: Rotation3<f64>, seed: u64) {
        check_agreement_near(platform, r, seed, Vector3::new(0.0, 0.0, 5.0), 3.0);
    }

    fn check_agreement_near(
        platform: &Platform,
        r: Rotation3<f64>,
        seed: u64,
        c: Vector3<f64>,
        w: f64,
    ) {
        let frame = LegFrame::new(platform, &r);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let opts = LineOptions::default();
        let (mut out, mut tmp) = (IntervalSet::empty(), IntervalSet::empty());
        let mut inside = 0;
        for _ in 0..300 {
            let o = c + Vector3::new(
                rng.random_range(-w..w),
                rng.random_range(-w..w),
                rng.random_range(-w..w),
            );
            let u = Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
            .normalize();
            let len = 2.0 * w;
            feasible_on_line(&frame, &o, &u, 0.0, len, &opts, &mut out, &mut tmp);
            for k in 0..200 {
                let t = len * (k as f64 + 0.5) / 200.0;
                let near = out
                    .iter()
                    .any(|(a, b)| (a.t - t).abs() < 1e-7 || (b.t - t).abs() < 1e-7);
                if near {
                    continue;
                }
                let q = o + u * t;
                let pose = Pose::new(q, r);
                let f = is_feasible(platform, &pose);
                assert_eq!(
                    f,
                    out.contains(t),
                    "q = {q:?}, set = {:?}",
                    out.iter().collect::<Vec<_>>()
                );
                inside += f as usize;
            }
        }
        assert!(
            inside > 100,
            "the test must sample feasible points ({inside})"
        );
    }

    #[test]
    fn agrees_with_is_feasible_standard_zero_rotation() {
        check_agreement(&Platform::standard(), Rotation3::identity(), 1);
    }

    #[test]
    fn agrees_with_is_feasible_rotated_nominal_and_wide_joints() {
        let p = Platform::standard()
            .with_mounting(MountingSpec::Nominal)
            .unwrap();
        check_agreement(&p, rotation_from_rpy(0.2, -0.1, 0.15), 2);
        // joint limits above 90° use the union form of the cone condition
        let lim = Limits {
            theta_b_max: 100f64.to_radians(),
            theta_p_max: 120f64.to_radians(),
            ..p.limits()
        };
        check_agreement(
            &p.with_limits(lim).unwrap(),
            rotation_from_rpy(-0.3, 0.2, 0.1),
            3,
        );
    }

    #[test]
    fn agrees_with_is_feasible_when_interference_binds() {
        // thick links and a large rotation about z make the legs collide
        // near (0, 0, 5) (Fig. 2.14: min D_i = 0.18 there at 150°)
        let p = Platform::standard();
        let lim = Limits {
            link_diameter: 0.15,
            ..p.limits()
        };
        let p = p.with_limits(lim).unwrap();
        let r = rotation_from_rpy(150f64.to_radians(), 0.0, 0.0);
        check_agreement_near(&p, r, 4, Vector3::new(0.0, 0.0, 5.0), 1.0);
        // and the interference cut really removes something (D = 0.2 > 0.18)
        let p = p
            .with_limits(Limits {
                link_diameter: 0.2,
                ..p.limits()
            })
            .unwrap();
        let frame = LegFrame::new(&p, &r);
        let (mut with, mut without, mut tmp) = (
            IntervalSet::empty(),
            IntervalSet::empty(),
            IntervalSet::empty(),
        );
        let o = Vector3::new(0.0, 0.0, 5.0);
        feasible_on_line(
            &frame,
            &o,
            &Vector3::x(),
            -3.0,
            3.0,
            &LineOptions::default(),
            &mut with,
            &mut tmp,
        );
        feasible_on_line(
            &frame,
            &o,
            &Vector3::x(),
            -3.0,
            3.0,
            &LineOptions {
                interference: false,
                ..Default::default()
            },
            &mut without,
            &mut tmp,
        );
        assert!(
            with.measure() < without.measure() - 1e-3,
            "{} vs {}",
            with.measure(),
            without.measure()
        );
    }
}
