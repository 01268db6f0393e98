//! The search for where the inverse condition number `κ⁻¹` (as
//! [`conditioning`](super::conditioning) defines it) crosses a bound `c`
//! along a line, certified or sampled.
//!
//! # The certified search
//!
//! There is no closed form for `{t : κ⁻¹(o + t u) ≥ c}`. The search rests on
//! a Lipschitz bound: moving `q` by `δ` changes `û_i` by at most
//! `|δ|/ρ_i` when `|l_i| ≥ ρ_i` along the way (radial projection onto the
//! ball is 1-Lipschitz), hence row `i` of `M` by at most
//! `|δ|/ρ_i·√(1 + |p_i|²/s²)`, hence (Weyl) every singular value by at most
//! `Λ|δ|` with `Λ = (Σ_i (1 + |p_i|²/s²)/ρ_i²)^{1/2}` (a Frobenius bound of
//! the change of `M`). `ρ_i` is the exact distance from the apex `c_i` to
//! the interval's segment of the line. If `σ_min − cσ_max = m` at `t`, then
//! `(σ_min ∓ Λh)/(σ_max ± Λh)` stays on the side of `c` of `t` for
//! `h < r(t) = |m|/((1 + c)Λ)`. So `[a, b]` with the same sign at both ends and
//! `r(a) + r(b) ≥ b − a` cannot contain a crossing; other intervals are
//! halved, and a sign change is closed in by the Illinois (safeguarded
//! regula falsi) iteration to the line's root tolerance. No crossing wider
//! than that tolerance can be missed.
//!
//! # The pencil certificate
//!
//! Beside a crossing the Lipschitz radius vanishes, so halving by it alone
//! costs about 300 evaluations per crossing ray. There ([`Certificate::Pencil`],
//! the default) the stretch from an evaluated point `t₀` to `t₀ + s` is
//! certified by a first-order model along the line: `M(t₀ + s') = P(s') +
//! R(s')` with `P = M₀ + s'E` (`E = dM/dt`, exact) and `‖R‖ ≤ d₂ s'²/2`
//! (`|û_i''| ≤ √(4/3)/|l_i|²`, so `d₂ = (Σ w_i (√(4/3)/ρ_i²)²)^{1/2}`).
//! Where `m > 0`: `PᵀP = G₀ + s'H + s'²F` (`F = EᵀE ⪰ 0`); a tangent of
//! `s'²` bounds `λ_min` below by a linear pencil (concave in `s'`), the
//! secant bounds `λ_max` above by a linear pencil (convex), so
//! `ψ = λ_min − c²λ_max` is bounded below by its values at the two ends,
//! and `σ_min − cσ_max ≥ ψ/D − (1+c)d₂s'²/2` with `D ≥ σ_min + cσ_max`
//! (`|P x₁|` is convex in `s'`): positive on the stretch where positive at
//! both ends (one or two 6×6 eigenvalue solves). Where `m < 0`:
//! `σ_min ≤ |P x₁|` (convex), `σ_max ≥ |P x₆|` ≥ its tangent, so the upper
//! bound of `m` is convex and negative where negative at both ends (no
//! solve). Gap-based second-derivative bounds were tried and fail here: the
//! two smallest singular values of the Standard Platform are within
//! 0.001–0.01 of each other almost everywhere.

use super::bracket::{bracket, estimate, gram, Warm};
use super::conditioning::{scaled_jacobian, singular_extremes};
use super::line::{Bound, End, IntervalSet, LegFrame};
use nalgebra::{Matrix6, Vector3, Vector6};
use std::cell::Cell;

/// Evaluations allowed per line and orientation; only degenerate lines
/// (`κ⁻¹` within rounding of `c` over a stretch) reach it, and the set is
/// then flagged [`IntervalSet::overflowed`].
const TRACE_BUDGET: usize = 4096;

/// Stretches narrower than this (relative to `Lmax`) next to a located
/// crossing are not certified: a second and third crossing closer together
/// than that could be missed. Certifying to the root tolerance itself would
/// cost a bisection down to it beside every crossing (the Lipschitz radius
/// vanishes there).
pub const CERTIFIED_WIDTH: f64 = 1e-6;

/// The pencil certificate is tried on a stretch whose smaller end radius is
/// below this fraction of its width (measured: see `reports/BENCHMARKS.md`).
const PENCIL_RATIO: f64 = 0.05;

/// `(σ_min − c σ_max, r)`: the signed margin of `κ⁻¹ ≥ c` scaled by
/// `σ_max` and the radius `r` around `t` on which its sign cannot change
/// (module docs), for the Lipschitz constant `lip`.
#[inline]
fn margin(frame: &LegFrame, q: &Vector3<f64>, c: f64, lip: f64) -> (f64, f64) {
    let (lo, hi) = singular_extremes(frame, q);
    let m = lo - c * hi;
    (m, m.abs() / ((1.0 + c) * lip))
}

/// `|f''| ≤ F2/|l|²` for the radial projection `f = l/|l|` of a point moving
/// at unit speed along a line: `f'' = −(2 f' cos θ + f sin²θ/|l|)/|l|` with
/// `θ` the angle between `l` and the line and `f' ⟂ f`, `|f'| = sin θ/|l|`,
/// so `|f''| = sin θ √(1 + 3cos²θ)/|l|² ≤ √(4/3)/|l|²` (the maximum at
/// `cos²θ = 1/3`); rounded up.
const F2: f64 = 1.154_701;

pub use super::certificate::Certificate;

/// Cut `set` by `κ⁻¹ ≥ c` along `o + t u` (module docs), writing the result
/// to `out`; `tol` is the absolute root tolerance. Returns the number of
/// condition numbers evaluated (each certificate test counted as one). The
/// pencil certificate.
pub fn trace_conditioning(
    frame: &LegFrame,
    o: &Vector3<f64>,
    u: &Vector3<f64>,
    set: &IntervalSet,
    out: &mut IntervalSet,
    c: f64,
    tol: f64,
) -> usize {
    trace_conditioning_with(frame, o, u, set, out, c, tol, Certificate::Pencil)
}

/// [`trace_conditioning`] with the choice of certificate.
#[allow(clippy::too_many_arguments)]
pub fn trace_conditioning_with(
    frame: &LegFrame,
    o: &Vector3<f64>,
    u: &Vector3<f64>,
    set: &IntervalSet,
    out: &mut IntervalSet,
    c: f64,
    tol: f64,
    certificate: Certificate,
) -> usize {
    trace_conditioning_seeded(frame, o, u, set, out, c, tol, certificate, &Cell::new(None))
}

/// [`trace_conditioning_with`] warm-started from `seed`: the eigenvalue
/// bracket's (and the sampled estimate's) vectors at the first point of the
/// search start from `seed` instead of a cold eigen-solve, and `seed` is
/// left holding the vectors at this search's first point. For the
/// orientations of a set along one line ([`set_on_line`](super::set::set_on_line)):
/// orientation `k + 1` starts where orientation `k` started, at a matrix a
/// few degrees of rotation away, so the vectors are close and the cold
/// eigen-solve of every orientation but the first is saved (issue 18 item 4:
/// "the orientations share each line's interval work").
///
/// What it changes: the certified search ([`Certificate::Pencil`]) only
/// where the bracket from the seeded vectors decides a sign the eigen-solve
/// would have decided (both are certified; a bracket that does not decide
/// falls back to the eigen-solve as before), so its certificate is
/// unchanged; its points move by at most the root tolerance. The sampled
/// search's first estimate is a Ritz value of one block inverse-iteration
/// step from the seed instead of the exact eigenvalue (an upper bound of
/// `λ_min` within rounding of it for a seed this close; tested against the
/// cold search in `seeded_search_matches_cold`).
#[allow(clippy::too_many_arguments)]
pub fn trace_conditioning_seeded(
    frame: &LegFrame,
    o: &Vector3<f64>,
    u: &Vector3<f64>,
    set: &IntervalSet,
    out: &mut IntervalSet,
    c: f64,
    tol: f64,
    certificate: Certificate,
    seed: &Cell<Option<Warm>>,
) -> usize {
    out.clear_from(set);
    let mut budget = TRACE_BUDGET;
    let warm = Cell::new(seed.get());
    let first = Cell::new(None);
    let s = frame.plate_scale();
    let weights: [f64; 6] = std::array::from_fn(|i| {
        let p = frame.plate_offsets[i].norm() / s;
        1.0 + p * p
    });
    for (lo, hi) in set.iter() {
        // Λ and ‖M''‖ from the exact distances of the apexes to this segment
        let (mut lip2, mut d2) = (0.0, 0.0);
        for (i, w) in weights.iter().enumerate() {
            let a = o - frame.centres[i];
            let b = a.dot(u);
            let t = (-b).clamp(lo.t, hi.t);
            let rho2 = (a + u * t).norm_squared().max(1e-300);
            lip2 += w / rho2;
            d2 += w * (F2 / rho2).powi(2);
        }
        let tr = Tracer {
            frame,
            o,
            u,
            c,
            lip: lip2.sqrt(),
            d2: d2.sqrt(),
            tol,
            cert: tol.max(CERTIFIED_WIDTH * frame.scale),
            orientation: frame.orientation,
            pencil: matches!(certificate, Certificate::Pencil | Certificate::PencilEigen),
            fast: matches!(certificate, Certificate::Pencil | Certificate::Sampled),
            sampled: certificate == Certificate::Sampled,
            warm: &warm,
            first: &first,
        };
        if certificate == Certificate::Sampled {
            tr.sampled(lo, hi, out, &mut budget);
            continue;
        }
        let mut pa = tr.at(lo.t, &mut budget);
        let mut pb = tr.at(hi.t, &mut budget);
        let mut open = (pa.m >= 0.0).then_some(lo);
        tr.refine(&mut pa, &mut pb, &mut open, out, &mut budget);
        if let Some(st) = open {
            out.push_end(st, hi);
        }
    }
    if budget == 0 {
        out.mark_overflowed();
    }
    if let Some(w) = first.get() {
        seed.set(Some(w));
    }
    TRACE_BUDGET - budget
}

/// The first-order model of `M` at a point (module docs, "the pencil
/// certificate"): `M(t₀ + s) = M₀ + s E + R(s)`, `‖R(s)‖ ≤ d₂ s²/2`.
#[derive(Clone, Copy)]
struct Pencil {
    /// `G₀ = M₀ᵀ M₀`.
    g: Matrix6<f64>,
    /// `H = M₀ᵀ E + Eᵀ M₀`.
    h: Matrix6<f64>,
    /// `F = EᵀE` and `‖E‖_F² ≥ ‖F‖`.
    f: Matrix6<f64>,
    e2: f64,
    /// The extreme eigenvalues of `G₀` (or certified bounds: `λ₁` from
    /// below, `λ₆` from above).
    lam1: f64,
    lam6: f64,
    /// `M₀ x₁` and `E x₁` for the unit eigenvector `x₁` of `λ₁` (or the
    /// bracket's Ritz vector standing for it), and `|M₀ x₁|`.
    w1: Vector6<f64>,
    ew1: Vector6<f64>,
    n10: f64,
    /// `σ_max` and the slope `(M₀x₆)·(E x₆)/σ_max` of `|M(t) x₆|`.
    s6: f64,
    ds6: f64,
    /// The bracket's warm vectors at this point (for the certificate's
    /// eigenvalue bounds).
    warm: Option<Warm>,
}

/// One evaluated point of the search.
#[derive(Clone, Copy)]
struct Point {
    t: f64,
    /// The margin `σ_min − c σ_max`.
    m: f64,
    /// The Lipschitz radius about `t` (module docs).
    r: f64,
    /// The pencil (the pencil certificate only, and not at a singular pose).
    d: Option<Pencil>,
    /// The pencil was computed (or found not to exist).
    full: bool,
}

struct Tracer<'a> {
    frame: &'a LegFrame,
    o: &'a Vector3<f64>,
    u: &'a Vector3<f64>,
    c: f64,
    lip: f64,
    /// `‖M''‖_F ≤ d2` on the segment.
    d2: f64,
    tol: f64,
    cert: f64,
    orientation: u16,
    pencil: bool,
    /// Evaluate by the certified bracket ([`Self::margin`]).
    fast: bool,
    /// The uncertified sampled search (estimates instead of brackets).
    sampled: bool,
    /// The bracket's warm vectors (from the previous point of the line).
    warm: &'a Cell<Option<Warm>>,
    /// The warm vectors after the search's first point (the next
    /// orientation's seed, [`trace_conditioning_seeded`]).
    first: &'a Cell<Option<Warm>>,
}

impl Tracer<'_> {
    /// `(m, r)` at `q`: the margin `σ_min − cσ_max` and the radius about
    /// `q` on which its sign cannot change. From the certified eigenvalue
    /// bracket ([`super::bracket`], warm-started from the previous point)
    /// where it decides the sign: then `m` is the bound on the side of its
    /// sign nearest zero (`|m|` a lower bound of the true margin's, so the
    /// radius is certified); else the eigen-solve's exact margin, which
    /// re-seeds the warm vectors.
    #[inline]
    fn margin(&self, q: &Vector3<f64>) -> (f64, f64) {
        let scale = (1.0 + self.c) * self.lip;
        if self.fast {
            let j = scaled_jacobian(self.frame, q);
            let g = gram(&j);
            let mut w = self.warm.get();
            if let (Some(w0), true) = (w.as_mut(), self.sampled) {
                // the uncertified search: estimates suffice
                if let Some((lo, hi)) = estimate(&g, w0) {
                    self.warm.set(w);
                    let m = lo.max(0.0).sqrt() - self.c * hi.max(0.0).sqrt();
                    return (m, m.abs() / scale);
                }
            } else if let Some(w0) = w.as_mut() {
                if let Some(b) = bracket(&g, w0) {
                    let (s1lo, s1hi, s6lo, s6hi) = b.singular();
                    let (mlo, mhi) = (s1lo - self.c * s6hi, s1hi - self.c * s6lo);
                    if mlo > 0.0 || mhi < 0.0 {
                        self.warm.set(w);
                        let m = if mlo > 0.0 { mlo } else { mhi };
                        return (m, m.abs() / scale);
                    }
                }
            }
            let e = g.symmetric_eigen();
            self.warm.set(Some(Warm::from_eigen(&e)));
            let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
            for &x in e.eigenvalues.iter() {
                lo = lo.min(x);
                hi = hi.max(x);
            }
            let m = lo.max(0.0).sqrt() - self.c * hi.max(0.0).sqrt();
            return (m, m.abs() / scale);
        }
        margin(self.frame, q, self.c, self.lip)
    }

    /// Keep the warm vectors of the search's first point (the seed of the
    /// next orientation's search).
    #[inline]
    fn note_first(&self) {
        if self.first.get().is_none() {
            self.first.set(self.warm.get());
        }
    }

    /// The margin and Lipschitz radius at `t` (eigenvalues only).
    #[inline]
    fn at(&self, t: f64, budget: &mut usize) -> Point {
        *budget = budget.saturating_sub(1);
        let (m, r) = self.margin(&(self.o + self.u * t));
        self.note_first();
        Point {
            t,
            m,
            r,
            d: None,
            full: false,
        }
    }

    /// [`Self::at`] with the pencil where the pencil certificate is used.
    fn point(&self, t: f64, budget: &mut usize) -> Point {
        if !self.pencil {
            return self.at(t, budget);
        }
        *budget = budget.saturating_sub(1);
        let q = self.o + self.u * t;
        let inv_s = 1.0 / self.frame.plate_scale();
        let mut mm = Matrix6::zeros();
        let mut e = Matrix6::zeros();
        for i in 0..6 {
            let rp = self.frame.plate_offsets[i];
            let l = q - self.frame.centres[i];
            let ln = l.norm();
            let uh = l / ln;
            let du = (self.u - uh * uh.dot(self.u)) / ln;
            let a = rp.cross(&uh) * inv_s;
            let b = rp.cross(&du) * inv_s;
            for k in 0..3 {
                mm[(i, k)] = uh[k];
                mm[(i, k + 3)] = a[k];
                e[(i, k)] = du[k];
                e[(i, k + 3)] = b[k];
            }
        }
        let g = mm.transpose() * mm;
        let scale = (1.0 + self.c) * self.lip;
        // the certified bracket where it decides the sign (its Ritz and
        // power vectors stand for x₁ and x₆: every use of them below is a
        // bound valid for any unit vector), else the eigen-solve
        let fast = self
            .fast
            .then(|| self.warm.get())
            .flatten()
            .and_then(|mut w| {
                let b = bracket(&g, &mut w)?;
                let (s1lo, s1hi, s6lo, s6hi) = b.singular();
                let (mlo, mhi) = (s1lo - self.c * s6hi, s1hi - self.c * s6lo);
                (mlo > 0.0 || mhi < 0.0).then(|| {
                    self.warm.set(Some(w));
                    let m = if mlo > 0.0 { mlo } else { mhi };
                    let (x1, x6) = (w.low[0], w.high);
                    let (w1, w6) = (mm * x1, mm * x6);
                    (m, b.min_lo.max(0.0), b.max_hi, x1, x6, w1.norm(), w6.norm())
                })
            });
        let (m, lam1, lam6, x1, x6, n10, s6) = match fast {
            Some(v) => v,
            None => {
                let eig = g.symmetric_eigen();
                if self.fast {
                    self.warm.set(Some(Warm::from_eigen(&eig)));
                }
                let (mut i1, mut i6) = (0, 0);
                for k in 0..6 {
                    if eig.eigenvalues[k] < eig.eigenvalues[i1] {
                        i1 = k;
                    }
                    if eig.eigenvalues[k] > eig.eigenvalues[i6] {
                        i6 = k;
                    }
                }
                let (lam1, lam6) = (eig.eigenvalues[i1].max(0.0), eig.eigenvalues[i6].max(0.0));
                let (s1, s6) = (lam1.sqrt(), lam6.sqrt());
                (
                    s1 - self.c * s6,
                    lam1,
                    lam6,
                    eig.eigenvectors.column(i1).into_owned(),
                    eig.eigenvectors.column(i6).into_owned(),
                    s1,
                    s6,
                )
            }
        };
        let r = m.abs() / scale;
        self.note_first();
        if !(m.is_finite() && s6 > 0.0) {
            return Point {
                t,
                m,
                r,
                d: None,
                full: true,
            };
        }
        let w6 = mm * x6;
        let met = mm.transpose() * e;
        Point {
            t,
            m,
            r,
            d: Some(Pencil {
                g,
                h: met + met.transpose(),
                f: e.transpose() * e,
                e2: e.norm_squared(),
                lam1,
                lam6,
                w1: mm * x1,
                ew1: e * x1,
                n10,
                s6,
                warm: self.warm.get(),
                ds6: w6.dot(&(e * x6)) / s6,
            }),
            full: true,
        }
    }

    fn end(&self, t: f64) -> End {
        End {
            t,
            bound: Bound::Conditioning {
                orientation: self.orientation,
            },
        }
    }

    /// Whether the pencil at `p` certifies that `m` keeps its sign from
    /// `p.t` to `te` (module docs, "the pencil certificate").
    fn certifies(&self, p: &Point, te: f64, budget: &mut usize) -> bool {
        let Some(d) = &p.d else {
            return false;
        };
        let c = self.c;
        let s = te - p.t;
        let rem = (1.0 + c) * self.d2 * s * s * 0.5;
        if p.m > 0.0 {
            let c2 = c * c;
            let psi0 = d.lam1 - c2 * d.lam6;
            if psi0 <= 0.0 {
                return false;
            }
            // certified bounds (λ_min from below, λ_max from above): the
            // bracket where it succeeds, else the eigen-solve
            let extremes = |m: Matrix6<f64>| {
                if let Some(mut w) = d.warm.filter(|_| self.fast) {
                    if let Some(b) = bracket(&m, &mut w) {
                        return (b.min_lo, b.max_hi);
                    }
                }
                let (mut a, mut b) = (f64::INFINITY, f64::NEG_INFINITY);
                for &x in m.symmetric_eigenvalues().iter() {
                    a = a.min(x);
                    b = b.max(x);
                }
                (a, b)
            };
            *budget = budget.saturating_sub(1);
            // PᵀP(s') = G₀ + s'H + s'²F, F = EᵀE ⪰ 0, for s' between 0 and
            // s: s'² ≤ s's bounds λ_max by the pencil G₀ + s'(H + sF)
            // (convex: its largest value at an end, PᵀP(s) at the far
            // one). A tangent s'² ≥ 2s's_m − s_m² bounds λ_min below by
            // the pencil G₀ − s_m²F + s'(H + 2s_mF) (concave), ≥ λ₁ − s_m²‖F‖
            // at the near end: s_m = s (exact at the far end, one solve)
            // where the near end has room for that loss, else s/2, else 0.
            let g = d.g + d.h * s;
            let fs = s * s;
            let (a, b) = extremes(g + d.f * fs);
            // σ_min(P) + cσ_max(P) ≤ D: |P x₁| is convex in s'
            let n1 = (d.w1 + d.ew1 * s).norm().max(d.n10);
            let den = n1 + c * d.lam6.max(b).sqrt();
            let ok = |near: f64, far: f64| near > 0.0 && far / den - rem > 0.0;
            let near = d.lam1 - fs * d.e2 - c2 * d.lam6;
            if near > 0.0 {
                // ψ_lin/D − (1+c)d₂s'²/2 is concave in s', near/D > 0 at
                // s' = 0: positive between where positive at s' = s
                return ok(near, a - c2 * b);
            }
            *budget = budget.saturating_sub(1);
            let near = d.lam1 - 0.25 * fs * d.e2 - c2 * d.lam6;
            if near > 0.0 {
                let (a, _) = extremes(g + d.f * (0.75 * fs));
                return ok(near, a - c2 * b);
            }
            let (a, _) = extremes(g);
            ok(psi0, a - c2 * b)
        } else {
            // σ_min ≤ |M x₁| (convex in s), σ_max ≥ its tangent at s = 0
            let n1 = (d.w1 + d.ew1 * s).norm();
            n1 - c * (d.s6 + s * d.ds6) + rem < 0.0
        }
    }

    /// Process `[a, b]` left to right; `open` holds the start of the
    /// feasible interval in progress (`Some` exactly when `g(a) ≥ 0`). The
    /// ends' pencils are computed only when the Lipschitz radii do not
    /// certify the stretch (and kept for the neighbouring stretch).
    fn refine(
        &self,
        a: &mut Point,
        b: &mut Point,
        open: &mut Option<End>,
        out: &mut IntervalSet,
        budget: &mut usize,
    ) {
        let same = (a.m >= 0.0) == (b.m >= 0.0);
        if same {
            // certified, or a sliver narrower than the certification width
            if a.r + b.r >= b.t - a.t || b.t - a.t <= self.cert || *budget == 0 {
                return;
            }
            // the pencil where the Lipschitz radius is hopeless: beside a
            // crossing (it vanishes there, and halving would take
            // log(width/cert)/log(1 + r/width) steps); elsewhere halving
            // by the cheap radius costs less than the pencil's solves
            if self.pencil && a.r.min(b.r) < PENCIL_RATIO * (b.t - a.t) {
                self.upgrade(a, budget);
                if self.certifies(a, b.t, budget) {
                    return;
                }
                self.upgrade(b, budget);
                if self.certifies(b, a.t, budget) {
                    return;
                }
            }
            // split in the middle of what the end radii leave uncertified
            let mut m = self.at(0.5 * ((a.t + a.r) + (b.t - b.r)), budget);
            self.refine(a, &mut m, open, out, budget);
            self.refine(&mut m, b, open, out, budget);
            return;
        }
        // a sign change: first the parts certified by the end radii
        let (a1, b1) = (a.t + a.r, b.t - b.r);
        if a1 < b1 && b1 - a1 < 0.5 * (b.t - a.t) {
            let mut pa1 = self.at(a1, budget);
            let mut pb1 = self.at(b1, budget);
            self.refine(a, &mut pa1, open, out, budget);
            self.refine(&mut pa1, &mut pb1, open, out, budget);
            self.refine(&mut pb1, b, open, out, budget);
            return;
        }
        // locate one crossing, then certify what is left on either side
        let (mut xl, mut xr) = self.illinois(a, b, budget);
        self.refine(a, &mut xl, open, out, budget);
        let root = self.end(0.5 * (xl.t + xr.t));
        if xl.m >= 0.0 {
            if let Some(s) = open.take() {
                out.push_end(s, root);
            }
        } else {
            *open = Some(root);
        }
        self.refine(&mut xr, b, open, out, budget);
    }

    /// The uncertified search of [`Certificate::Sampled`] on `[lo, hi]`:
    /// the margin's sign on evenly spaced nodes at most
    /// [`super::certificate::SAMPLED_STEP`]`·Lmin` apart, every sign change
    /// between neighbours closed in by [`Self::illinois`].
    fn sampled(&self, lo: End, hi: End, out: &mut IntervalSet, budget: &mut usize) {
        let len = hi.t - lo.t;
        let step = super::certificate::SAMPLED_STEP * self.frame.l_min();
        let n = if len > 0.0 && step > 0.0 {
            ((len / step).ceil() as usize).clamp(1, 256)
        } else {
            1
        };
        let mut a = self.at(lo.t, budget);
        let mut open = (a.m >= 0.0).then_some(lo);
        for k in 1..=n {
            let t = if k == n {
                hi.t
            } else {
                lo.t + len * k as f64 / n as f64
            };
            let b = self.at(t, budget);
            if (a.m >= 0.0) != (b.m >= 0.0) {
                let (xl, xr) = self.illinois(&a, &b, budget);
                let root = self.end(0.5 * (xl.t + xr.t));
                if a.m >= 0.0 {
                    if let Some(s) = open.take() {
                        out.push_end(s, root);
                    }
                } else {
                    open = Some(root);
                }
            }
            a = b;
        }
        if let Some(st) = open {
            out.push_end(st, hi);
        }
    }

    /// Give `p` its pencil (computed once); the cheap margin's sign is
    /// kept, and the pencil dropped in the rare case that the two
    /// evaluations disagree on it.
    fn upgrade(&self, p: &mut Point, budget: &mut usize) {
        if !self.pencil || p.full {
            return;
        }
        let q = self.point(p.t, budget);
        p.full = true;
        if (q.m >= 0.0) == (p.m >= 0.0) {
            p.d = q.d;
        }
    }

    /// Illinois (safeguarded regula falsi) iteration on a sign change of
    /// `g` between `a` and `b`, to a bracket of width `tol`.
    fn illinois(&self, a: &Point, b: &Point, budget: &mut usize) -> (Point, Point) {
        let (mut a, mut b) = (*a, *b);
        let (mut fa, mut fb) = (a.m, b.m);
        let mut side = 0i8;
        while b.t - a.t > self.tol && *budget > 0 {
            let w = b.t - a.t;
            let d = 0.25 * self.tol.min(0.5 * w);
            let mut x = (a.t * fb - b.t * fa) / (fb - fa);
            if !x.is_finite() {
                x = 0.5 * (a.t + b.t);
            }
            // strictly inside, and never within d of an end (so that the
            // bracket closes from both sides)
            let x = x.clamp(a.t + d, b.t - d);
            let px = self.at(x, budget);
            if (px.m >= 0.0) == (a.m >= 0.0) {
                a = px;
                fa = px.m;
                if side == -1 {
                    fb *= 0.5;
                }
                side = -1;
            } else {
                b = px;
                fb = px.m;
                if side == 1 {
                    fa *= 0.5;
                }
                side = 1;
            }
        }
        (a, b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::platform::Platform;
    use crate::pose::rotation_from_rpy;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The seeded search (each orientation of a [0,5]° box warm-started
    /// from the previous one's first-point vectors, as `set_on_line` does)
    /// finds the same sets as the cold search, one eigen-solve per line
    /// instead of one per orientation: the certified search's ends agree to
    /// the root tolerance, the sampled search's on every line but a rare
    /// one within its node spacing; and the seed is carried.
    #[test]
    fn seeded_search_matches_cold() {
        use crate::workspace::line::feasible_on_line;
        use crate::workspace::LineOptions;
        let p = Platform::standard();
        let d = 5f64.to_radians();
        let frames: Vec<LegFrame> = (0..8)
            .map(|k| {
                let a = |b: usize| if k & b != 0 { d } else { 0.0 };
                LegFrame::new(&p, &rotation_from_rpy(a(1), a(2), a(4)))
            })
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(29);
        let opts = LineOptions::default();
        let (mut ends, mut sampled_off, mut lines) = (0usize, 0usize, 0usize);
        for k in 0..60 {
            let o = Vector3::new(
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
                rng.random_range(5.0..6.0),
            );
            let u = Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
            .normalize();
            let c = [0.05, 0.085][k % 2];
            for cert in [Certificate::Pencil, Certificate::Sampled] {
                let seed = Cell::new(None);
                for (j, f) in frames.iter().enumerate() {
                    let (mut set, mut tmp) = (IntervalSet::empty(), IntervalSet::empty());
                    feasible_on_line(f, &o, &u, 0.0, 6.0, &opts, &mut set, &mut tmp);
                    if set.is_empty() {
                        continue;
                    }
                    lines += 1;
                    let tol = 1e-10 * f.scale;
                    let (mut a, mut b) = (IntervalSet::empty(), IntervalSet::empty());
                    trace_conditioning_with(f, &o, &u, &set, &mut a, c, tol, cert);
                    let had = seed.get().is_some();
                    trace_conditioning_seeded(f, &o, &u, &set, &mut b, c, tol, cert, &seed);
                    assert!(seed.get().is_some(), "line {k} orientation {j}: seed kept");
                    assert!(j == 0 || had || set.is_empty());
                    let same = a.len() == b.len()
                        && a.iter().zip(b.iter()).all(|((a0, a1), (b0, b1))| {
                            (a0.t - b0.t).abs() < 1e-8
                                && (a1.t - b1.t).abs() < 1e-8
                                && a0.bound == b0.bound
                                && a1.bound == b1.bound
                        });
                    ends += 2 * b.len();
                    if cert == Certificate::Pencil {
                        assert!(same, "line {k} orientation {j}: {a:?} vs {b:?}");
                    } else if !same {
                        sampled_off += 1;
                    }
                }
            }
        }
        assert!(ends > 200 && lines > 400, "{ends} ends, {lines} lines");
        assert!(sampled_off * 100 <= lines, "{sampled_off} of {lines}");
    }

    /// The pencil certificate finds the same set as the Lipschitz one
    /// on random lines through the workspace (both are certified; ends
    /// agree to the root tolerance) with far fewer evaluations.
    #[test]
    fn pencil_certificate_agrees_with_lipschitz_and_is_cheaper() {
        use crate::workspace::line::feasible_on_line;
        use crate::workspace::LineOptions;
        let p = Platform::standard();
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let (mut n_lip, mut n_two, mut crossings) = (0usize, 0usize, 0usize);
        let mut sampled_misses = 0usize;
        let opts = LineOptions::default();
        for k in 0..200 {
            let r = if k % 2 == 0 {
                nalgebra::Rotation3::identity()
            } else {
                rotation_from_rpy(
                    rng.random_range(-0.1..0.1),
                    rng.random_range(-0.1..0.1),
                    rng.random_range(-0.1..0.1),
                )
            };
            let f = LegFrame::new(&p, &r);
            let o = Vector3::new(
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
                rng.random_range(5.0..6.0),
            );
            let u = Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
            .normalize();
            let (mut set, mut tmp) = (IntervalSet::empty(), IntervalSet::empty());
            feasible_on_line(&f, &o, &u, 0.0, 6.0, &opts, &mut set, &mut tmp);
            let c = [0.05, 0.085, 0.1][k % 3];
            let tol = 1e-10 * f.scale;
            let (mut a, mut b) = (IntervalSet::empty(), IntervalSet::empty());
            n_lip +=
                trace_conditioning_with(&f, &o, &u, &set, &mut a, c, tol, Certificate::Lipschitz);
            n_two += trace_conditioning_with(&f, &o, &u, &set, &mut b, c, tol, Certificate::Pencil);
            // the bracket's evaluation decides the same set as the
            // eigen-solve's (ends to the root tolerance)
            let mut e = IntervalSet::empty();
            trace_conditioning_with(&f, &o, &u, &set, &mut e, c, tol, Certificate::PencilEigen);
            assert_eq!(e.len(), b.len(), "line {k}: {e:?} vs {b:?}");
            for ((e0, e1), (b0, b1)) in e.iter().zip(b.iter()) {
                assert!((e0.t - b0.t).abs() < 1e-8 && (e1.t - b1.t).abs() < 1e-8);
            }
            // the uncertified sampled search (the optimiser's) finds the
            // same set on almost every line
            let mut sm = IntervalSet::empty();
            trace_conditioning_with(&f, &o, &u, &set, &mut sm, c, tol, Certificate::Sampled);
            if sm.len() != b.len()
                || sm.iter().zip(b.iter()).any(|((s0, s1), (b0, b1))| {
                    (s0.t - b0.t).abs() > 1e-8 || (s1.t - b1.t).abs() > 1e-8
                })
            {
                sampled_misses += 1;
            }
            assert!(!a.overflowed() && !b.overflowed());
            assert_eq!(a.len(), b.len(), "line {k}: {a:?} vs {b:?}");
            for ((a0, a1), (b0, b1)) in a.iter().zip(b.iter()) {
                assert!((a0.t - b0.t).abs() < 1e-8 && (a1.t - b1.t).abs() < 1e-8);
                assert_eq!(a0.bound, b0.bound);
                assert_eq!(a1.bound, b1.bound);
                crossings += [a0, a1]
                    .iter()
                    .filter(|e| matches!(e.bound, Bound::Conditioning { .. }))
                    .count();
            }
        }
        eprintln!("evaluations: Lipschitz {n_lip}, pencil {n_two}, {crossings} crossings");
        assert!(crossings > 50, "{crossings}");
        assert!(sampled_misses <= 4, "{sampled_misses} of 200 lines");
        assert!(2 * n_two < n_lip, "{n_two} vs {n_lip}");
    }
}
