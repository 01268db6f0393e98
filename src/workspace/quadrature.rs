//! The quadrature over ray directions and its rows: Gauss–Kronrod 7–15
//! panels in `μ = cos(polar)`, each row of constant `μ` integrated in azimuth
//! by the kink-corrected periodic trapezoidal rule (see the module docs of
//! [`workspace`](crate::workspace)).

use super::boundary::BoundaryShare;
use super::conditioning;
use super::line::LineOptions;
use super::line::{Bound, IntervalSet, LegFrame};
use super::orientation::SetMode;
use super::rays::direction;
use super::set::set_on_line;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Gauss–Kronrod 7–15 nodes on `[−1, 1]` (QUADPACK `qk15`): the abscissae
/// `x_k ≥ 0`, the Kronrod weights and, for odd `k`, the Gauss weights.
#[allow(clippy::excessive_precision)]
const XGK: [f64; 8] = [
    0.991455371120812639206854697526329,
    0.949107912342758524526189684047851,
    0.864864423359769072789712788640926,
    0.741531185599394439863864773280788,
    0.586087235467691130294144845693013,
    0.405845151377397166906606412076961,
    0.207784955007898467600689403773245,
    0.0,
];
#[allow(clippy::excessive_precision)]
const WGK: [f64; 8] = [
    0.022935322010529224963732008058970,
    0.063092092629978553290700663189204,
    0.104790010322250183839876322541518,
    0.140653259715525918745189590510238,
    0.169004726639267902826583426598550,
    0.190350578064785409913256402421014,
    0.204432940075298892414161999234649,
    0.209482141084727828012999174891714,
];
#[allow(clippy::excessive_precision)]
const WG: [f64; 4] = [
    0.129484966168869693270611432679082,
    0.279705391489276667901467771423780,
    0.381830050505118944950369775488975,
    0.417959183673469387755102040816327,
];

#[inline]
pub(super) fn mix(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e3779b97f4a7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    z ^ (z >> 31)
}

/// The 15 Kronrod nodes of `[a, b]` with Kronrod and Gauss weights.
pub(super) fn kronrod_nodes(a: f64, b: f64) -> [(f64, f64, f64); 15] {
    let c = 0.5 * (a + b);
    let h = 0.5 * (b - a);
    let mut out = [(0.0, 0.0, 0.0); 15];
    for k in 0..8 {
        let wg = if k % 2 == 1 { WG[k / 2] } else { 0.0 };
        out[k] = (c - h * XGK[k], h * WGK[k], h * wg);
        if k < 7 {
            out[14 - k] = (c + h * XGK[k], h * WGK[k], h * wg);
        }
    }
    out
}

/// Largest azimuthal resolution of a row (stack arrays of this size).
pub const MAX_AZIMUTH: usize = 1024;

/// Bisection steps locating a kink inside an azimuthal panel.
const KINK_BISECTIONS: usize = 4;

/// What one ray contributes, with a signature of the constraints that bound
/// its intervals (a change of signature between neighbouring rays marks a
/// kink of the integrand).
#[inline]
pub(super) fn signature(set: &IntervalSet) -> u64 {
    let mut h: u64 = set.len() as u64;
    for (a, b) in set.iter() {
        for e in [a, b] {
            let code = match e.bound {
                Bound::Domain => 0u64,
                Bound::Constraint {
                    kind,
                    index,
                    orientation,
                } => 1 + kind as u64 + 8 * (index as u64 + 8 * orientation as u64),
                // 7 is no ConstraintKind code (1..=5) and index 7 no leg
                Bound::Conditioning { orientation } => 7 + 8 * (7 + 8 * orientation as u64),
            };
            h = h.wrapping_mul(0x100000001b3).wrapping_add(code);
        }
    }
    h
}

/// Sums over a set of rays.
#[derive(Debug, Clone, Copy)]
pub(super) struct Sums {
    pub(super) volume: f64,
    pub(super) gauss: f64,
    pub(super) azimuth_error: f64,
    pub(super) share: BoundaryShare,
    pub(super) z_min: f64,
    pub(super) z_max: f64,
    pub(super) overflowed: usize,
    pub(super) rays: usize,
    /// For one row: the unweighted row integral and a hash of the runs of
    /// equal signature along it (a change between rows marks a polar kink).
    pub(super) row_value: f64,
    pub(super) row_runs: u64,
    pub(super) xy_min: [f64; 2],
    pub(super) xy_max: [f64; 2],
    /// `∫ κ̄ dV` by the Kronrod and Gauss weights and its azimuthal error
    /// (zero unless the rays integrate `κ⁻¹`).
    pub(super) gci_volume: f64,
    pub(super) gci_gauss: f64,
    pub(super) gci_azimuth_error: f64,
    /// For one row: the part of its estimate from signature changes the
    /// kink correction did not remove (unweighted).
    pub(super) row_unresolved: f64,
    /// Largest azimuth count used by a row.
    pub(super) azimuth_used: usize,
}

impl Sums {
    pub(super) fn empty() -> Self {
        Sums {
            volume: 0.0,
            gauss: 0.0,
            azimuth_error: 0.0,
            share: BoundaryShare::default(),
            z_min: f64::INFINITY,
            z_max: f64::NEG_INFINITY,
            overflowed: 0,
            rays: 0,
            row_value: 0.0,
            row_runs: 0,
            xy_min: [0.0; 2],
            xy_max: [0.0; 2],
            gci_volume: 0.0,
            gci_gauss: 0.0,
            gci_azimuth_error: 0.0,
            row_unresolved: 0.0,
            azimuth_used: 0,
        }
    }
    pub(super) fn merge(mut self, o: Sums) -> Self {
        self.volume += o.volume;
        self.gauss += o.gauss;
        self.azimuth_error += o.azimuth_error;
        self.gci_volume += o.gci_volume;
        self.gci_gauss += o.gci_gauss;
        self.gci_azimuth_error += o.gci_azimuth_error;
        self.share.merge(&o.share);
        if o.z_min < self.z_min {
            self.z_min = o.z_min;
            self.xy_min = o.xy_min;
        }
        if o.z_max > self.z_max {
            self.z_max = o.z_max;
            self.xy_max = o.xy_max;
        }
        self.overflowed += o.overflowed;
        self.rays += o.rays;
        self.azimuth_used = self.azimuth_used.max(o.azimuth_used);
        self
    }
}

/// Everything a row needs.
pub(super) struct Rays<'a> {
    pub(super) frames: &'a [LegFrame],
    pub(super) mode: SetMode,
    pub(super) centre: Vector3<f64>,
    pub(super) t_max: f64,
    /// The row rule's three fields: azimuths per row, the floor of `|n·u|`
    /// in the boundary-area weight, and the line options.
    pub(super) azimuth: usize,
    pub(super) grazing_floor: f64,
    pub(super) line: LineOptions,
    /// Also integrate `κ⁻¹` for the global conditioning index.
    pub(super) gci: bool,
    /// Advanced by one as each row finishes.
    pub(super) progress: &'a dyn crate::progress::Progress,
}

impl Rays<'_> {
    #[inline]
    pub(super) fn cast(&self, mu: f64, phi: f64, set: &mut IntervalSet) {
        let u = direction(mu, phi);
        set_on_line(
            self.frames,
            self.mode,
            &self.centre,
            &u,
            0.0,
            self.t_max,
            &self.line,
            set,
        );
    }

    /// `∫ dφ Σ (t_hi³ − t_lo³)/3` over one row of constant `μ`: periodic
    /// trapezoidal rule on `n` azimuths with kink corrections, and the same
    /// on every other azimuth for the error estimate.
    ///
    /// A kink of the integrand `F` at `φ* = φ_k + θh` (slope jump `[F']`)
    /// makes the periodic trapezoidal rule err by `−h²B₂(θ)[F']/2`, the
    /// leading Euler–Maclaurin term with `B₂(θ) = θ² − θ + 1/6`; it is added
    /// back. Kinks are found where the signature of
    /// neighbouring rays changes with the same number of intervals, located by
    /// bisection on the signature, and their slope jumps are taken from
    /// one-sided differences of the neighbouring nodes; the correction makes
    /// the row error `O(h³)` instead of `O(h²)`.
    pub(super) fn row(&self, mu: f64, wk: f64, wg: f64, with_boundary: bool, target: f64) -> Sums {
        let mut n = self.azimuth;
        let mut out = self.row_at(mu, wk, wg, with_boundary, n);
        // Adaptive azimuth (issue 18): while the row's estimate exceeds its
        // target, the rule is doubled (recast from scratch: the offset nodes
        // `(k + ½)h` do not nest) and the estimate becomes the difference of
        // the corrected rules at `n` and `2n`, the error of the coarser one
        // (conservative for the finer by `2^p` for a rule of order `p`),
        // plus what the finer rule leaves unresolved.
        // The one-level estimate (corrected and uncorrected rules on every
        // other azimuth) is kept only for the base rule: on the standard
        // platform it missed a bias of 1.6e-4 in some rows at 32 azimuths,
        // which the two-level difference sees; so a refined row is always
        // compared with its doubling.
        let mut first = target.is_finite();
        while (first || out.azimuth_error > wk * target) && 2 * n <= MAX_AZIMUTH {
            first = false;
            n *= 2;
            let mut fine = self.row_at(mu, wk, wg, with_boundary, n);
            fine.azimuth_error =
                wk * ((fine.row_value - out.row_value).abs() / 3.0 + fine.row_unresolved);
            fine.gci_azimuth_error = (fine.gci_volume - out.gci_volume).abs() / 3.0;
            fine.rays += out.rays;
            out = fine;
        }
        out.azimuth_used = n;
        out
    }

    /// One row on `n` azimuths (see [`Rays::row`]).
    fn row_at(&self, mu: f64, wk: f64, wg: f64, with_boundary: bool, n: usize) -> Sums {
        let h = 2.0 * PI / n as f64;
        let mut f = [0.0f64; MAX_AZIMUTH];
        let mut sig = [0u64; MAX_AZIMUTH];
        let mut cnt = [0u8; MAX_AZIMUTH];
        let mut fk = [0.0f64; MAX_AZIMUTH];
        let mut set = IntervalSet::empty();
        let mut out = Sums::empty();
        for k in 0..n {
            let phi = (k as f64 + 0.5) * h;
            self.cast(mu, phi, &mut set);
            f[k] = set.moment(2);
            sig[k] = signature(&set);
            cnt[k] = set.len() as u8;
            if self.gci {
                fk[k] = conditioning::ray_condition_moment(
                    self.frames,
                    &self.centre,
                    &direction(mu, phi),
                    &set,
                );
            }
            out.overflowed += set.overflowed() as usize;
            if with_boundary {
                let u = direction(mu, phi);
                for (a, b) in set.iter() {
                    for e in [a, b] {
                        let (kind, orientation) = match e.bound {
                            Bound::Constraint {
                                kind, orientation, ..
                            } => (Some(kind), orientation),
                            Bound::Conditioning { orientation } => (None, orientation),
                            Bound::Domain => continue,
                        };
                        let q = self.centre + u * e.t;
                        if q.z < out.z_min {
                            out.z_min = q.z;
                            out.xy_min = [q.x, q.y];
                        }
                        if q.z > out.z_max {
                            out.z_max = q.z;
                            out.xy_max = [q.x, q.y];
                        }
                        let fr = &self.frames[(orientation as usize).min(self.frames.len() - 1)];
                        let normal = match kind {
                            Some(_) => fr.outward_normal(e.bound, &q),
                            None => conditioning::outward_normal(fr, &q),
                        };
                        let cos = normal
                            .map(|nrm| nrm.dot(&u).abs())
                            .unwrap_or(1.0)
                            .max(self.grazing_floor);
                        match kind {
                            Some(kind) => out.share.add(kind, wk * h * e.t * e.t / cos),
                            None => out.share.conditioning += wk * h * e.t * e.t / cos,
                        }
                    }
                }
            }
        }
        out.rays = n;
        let mut fine: f64 = h * f[..n].iter().sum::<f64>();
        let mut coarse: f64 = 2.0 * h * f[..n].iter().step_by(2).sum::<f64>();
        // the uncorrected rules' difference, kept for the error estimate
        let raw_difference = (fine - coarse).abs();
        let mut unresolved = 0.0f64;
        let m = |k: isize| ((k % n as isize + n as isize) % n as isize) as usize;
        for k in 0..n {
            let k1 = m(k as isize + 1);
            if sig[k] == sig[k1] {
                continue;
            }
            // a change of the binding constraints between two rays that the
            // correction below does not remove (different interval counts,
            // a third constraint inside, or neighbours that differ) leaves
            // an error of up to `h·|F(φ_k+1) − F(φ_k)|/4` (a kink or an
            // edge anywhere in the panel); it is added to the estimate
            let bound = 0.25 * h * (f[k1] - f[k]).abs();
            if cnt[k] != cnt[k1] {
                unresolved += bound;
                continue;
            }
            let (mut a, mut b) = (0.0f64, 1.0f64);
            let phi0 = (k as f64 + 0.5) * h;
            let mut clean = true;
            for _ in 0..KINK_BISECTIONS {
                let c = 0.5 * (a + b);
                self.cast(mu, phi0 + c * h, &mut set);
                out.rays += 1;
                let s = signature(&set);
                if s == sig[k] {
                    a = c;
                } else if s == sig[k1] {
                    b = c;
                } else {
                    clean = false;
                    break;
                }
            }
            if !clean {
                unresolved += bound;
                continue;
            }
            let theta = 0.5 * (a + b);
            let (km, k2) = (m(k as isize - 1), m(k as isize + 2));
            if sig[km] == sig[k] && sig[k2] == sig[k1] {
                let jump = (f[k2] - f[k1]) / h - (f[k] - f[km]) / h;
                fine += 0.5 * h * h * (theta * theta - theta + 1.0 / 6.0) * jump;
            } else {
                unresolved += bound;
            }
            // the same kink in the coarse panel [k_e, k_e + 2]
            let ke = k - k % 2;
            let (c0, c1) = (ke, m(ke as isize + 2));
            let (cm, c2) = (m(ke as isize - 2), m(ke as isize + 4));
            if sig[cm] == sig[c0] && sig[c2] == sig[c1] && (sig[c0] == sig[k] && sig[c1] == sig[k1])
            {
                let hc = 2.0 * h;
                let tc = ((k - ke) as f64 + 0.5 + theta - 0.5) / 2.0;
                let jump = (f[c2] - f[c1]) / hc - (f[c0] - f[cm]) / hc;
                coarse += 0.5 * hc * hc * (tc * tc - tc + 1.0 / 6.0) * jump;
            }
        }
        out.row_runs = (0..n)
            .filter(|&k| {
                sig[k] != sig[m(k as isize - 1)]
                    || k == 0 && sig.iter().take(n).all(|&x| x == sig[0])
            })
            .map(|k| mix(sig[k]))
            .fold(0u64, u64::wrapping_add);
        if self.gci {
            let gf = h * fk[..n].iter().sum::<f64>();
            let gc = 2.0 * h * fk[..n].iter().step_by(2).sum::<f64>();
            out.gci_volume = wk * gf;
            out.gci_gauss = wg * gf;
            out.gci_azimuth_error = wk * (gf - gc).abs();
        }
        out.row_value = fine;
        out.volume = wk * fine;
        out.gauss = wg * fine;
        // The corrected rules' difference alone understates the error where
        // both rules share an error the corrections do not remove (a kink
        // between rays of different interval counts, an interval that
        // appears): it was a tenth of the true error on the standard
        // platform (issue 8). The uncorrected trapezoidal rules' difference,
        // about three times the uncorrected fine rule's error for a
        // second-order row, bounds the corrected rule's error too.
        out.azimuth_error = wk * ((fine - coarse).abs().max(raw_difference) + unresolved);
        out.row_unresolved = unresolved;
        out
    }

    /// The 15 rows of the Kronrod panel `[a, b]` in `μ`.
    ///
    /// The panel error is `|K15 − G7|` plus, for every pair of neighbouring
    /// rows whose runs of signatures differ (a kink or an edge of a kink
    /// band of the row integral `G(μ)` between them), the bound
    /// `|[G']| d²/8` on what a kink of slope jump `[G']` between nodes `d`
    /// apart can hide from any rule that does not resolve it; `[G']` comes
    /// from one-sided differences. `|K15 − G7|` alone can vanish for some
    /// kink positions.
    ///
    /// `target` is each row's azimuthal target (unweighted; `∞` for the
    /// base rule).
    pub(super) fn panel(&self, a: f64, b: f64, with_boundary: bool, target: f64) -> Panel {
        let nodes = kronrod_nodes(a, b);
        let rows: Vec<(f64, Sums)> = nodes
            .par_iter()
            .map(|&(mu, wk, wg)| {
                let row = self.row(mu, wk, wg, with_boundary, target);
                self.progress.advance(1);
                (mu, row)
            })
            .collect();
        let mut kink = 0.0;
        for k in 0..rows.len() - 1 {
            if rows[k].1.row_runs == rows[k + 1].1.row_runs {
                continue;
            }
            let x = |i: usize| rows[i].0;
            let g = |i: usize| rows[i].1.row_value;
            let d = x(k + 1) - x(k);
            let left = (k >= 1).then(|| (g(k) - g(k - 1)) / (x(k) - x(k - 1)));
            let right = (k + 2 < rows.len()).then(|| (g(k + 2) - g(k + 1)) / (x(k + 2) - x(k + 1)));
            let mid = (g(k + 1) - g(k)) / d;
            let jump = match (left, right) {
                (Some(l), Some(r)) => (r - l).abs(),
                (Some(l), None) => 2.0 * (mid - l).abs(),
                (None, Some(r)) => 2.0 * (r - mid).abs(),
                (None, None) => mid.abs(),
            };
            kink += jump * d * d / 8.0;
        }
        let sums = rows.iter().fold(Sums::empty(), |acc, r| acc.merge(r.1));
        Panel {
            a,
            b,
            error: (sums.volume - sums.gauss).abs() + kink,
            gci_error: (sums.gci_volume - sums.gci_gauss).abs(),
            target,
            sums,
        }
    }
}

/// One adaptive panel of the `μ` quadrature.
#[derive(Debug, Clone, Copy)]
pub(super) struct Panel {
    pub(super) a: f64,
    pub(super) b: f64,
    pub(super) error: f64,
    /// `|K15 − G7|` of `∫ κ̄ dV` (0 unless integrated).
    pub(super) gci_error: f64,
    /// The rows' azimuthal target it was computed with.
    pub(super) target: f64,
    pub(super) sums: Sums,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kronrod_rule_integrates_degree_22_exactly() {
        let nodes = kronrod_nodes(-1.0, 3.0);
        let k: f64 = nodes.iter().map(|&(x, wk, _)| wk * x.powi(22)).sum();
        let g: f64 = nodes.iter().map(|&(x, _, wg)| wg * x.powi(12)).sum();
        let exact = |p: i32| (3f64.powi(p + 1) + 1.0) / (p + 1) as f64;
        assert!((k - exact(22)).abs() < 1e-12 * exact(22));
        assert!(
            (g - exact(12)).abs() < 1e-12 * exact(12),
            "7-point Gauss is exact to degree 13"
        );
    }
}
