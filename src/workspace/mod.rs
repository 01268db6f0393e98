//! Workspace evaluation (chapter 2): volume, boundary and the share of the
//! boundary bound by each constraint, for one orientation or an orientation
//! set.
//!
//! # Default method: exact along lines, quadrature over directions
//!
//! The workspace `W` is the set of plate-centre positions at which every
//! constraint of section 2.1.2 holds (section 2.2). Along any line the
//! feasible set is a union of intervals found in closed form ([`line`](mod@line)).
//! Taking the lines as rays `o + t u` from a centre `o`,
//!
//! ```text
//! V = ∫_{S²} dΩ(u) Σ_k (t_hi,k³ − t_lo,k³) / 3
//! ```
//!
//! is exact for any `o` (the rays cover space), including slices that are
//! not simply connected and holes (Fig. 2.7, conclusion 2 of section 2.4):
//! every interval of every ray is counted. Only the 2-D quadrature over
//! directions is approximate. With `o` inside `W` the integrand has no edge
//! where lines stop meeting `W` (a family of parallel lines has one, with a
//! square-root behaviour at the silhouette); it is continuous with kinks
//! along the edges of `W` (where the `L_max` dome meets the joint-angle
//! cones, Fig. 2.8a–b).
//!
//! The quadrature over directions is nested. The polar variable
//! `μ = cos(polar angle)` is integrated by adaptive Gauss–Kronrod 7–15
//! panels (the panel with the largest error estimate is halved until the
//! total is below `tolerance·V`). Each row of constant `μ` is integrated in
//! azimuth by the periodic trapezoidal rule on `azimuth` nodes, corrected at
//! every kink: where the constraints that bound neighbouring rays differ, the
//! kink is located by bisection and the leading Euler–Maclaurin error term
//! `−h²B₂(θ)[F']/2` of a slope jump `[F']` is added back. Orders: the
//! corrected trapezoidal rule is exact for a constant row, spectrally
//! accurate for smooth periodic rows and at least second order across kinks
//! (observed third; tested in `tests/workspace_volume.rs`); the Kronrod rule
//! is exact to degree 22 on smooth panels and the adaptive halving isolates
//! polar kinks.
//!
//! The error estimate is `polar + azimuthal`: per panel `|K15 − G7|` plus a
//! bound `|[G']|d²/8` for every pair of neighbouring rows whose runs of
//! binding constraints differ (a kink of the row integral `G(μ)` that the
//! panel does not resolve), and per row `|T_n − T_{n/2}|` (the same rule on
//! every other azimuth). It is checked against closed forms (it covered the
//! true error in every case of the tests, typically by a factor 3–10) and
//! against the seed's method and Monte Carlo.
//!
//! # Reference methods
//!
//! [`slice`](mod@slice) is the seed's program (slices in `z`, polar search, eqs.
//! 2.14–2.15, Appendix B) and [`montecarlo`] is a Monte Carlo estimate; both
//! are used to test the default method.

pub mod line;
pub mod montecarlo;
pub mod orientation;
pub mod problem;
pub mod sections;
pub mod slice;
pub mod sweep;

pub use line::{feasible_on_line, Bound, End, IntervalSet, LegFrame, LineOptions};
pub use orientation::{OrientationSet, RpyBox, SetMode};

use crate::constraints::ConstraintKind;
use crate::platform::Platform;
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::PI;

/// Errors of the workspace computations (bad options; a computation whose
/// workspace is empty is not an error but a [`VolumeStatus`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WorkspaceError {
    /// An option is out of range.
    #[error("workspace option `{field}`: {message}")]
    InvalidOption {
        field: &'static str,
        message: String,
    },
    /// The orientation set is empty.
    #[error("the orientation set has no orientation")]
    NoOrientation,
    /// A varied platform (in a sweep) is invalid.
    #[error(transparent)]
    Platform(#[from] crate::platform::PlatformError),
}

/// Whether a volume was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum VolumeStatus {
    /// A non-empty workspace was integrated.
    Solved,
    /// No feasible position was found by the centre search (volume 0).
    Empty,
}

/// Options of [`volume`], in the style of solver settings: plain data with
/// defaults that state a relative error below 1e-3 on the standard platform
/// (true error about 3e-4) in about 5 ms on two cores.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VolumeOptions {
    /// Azimuths per row (even, 8..=[`MAX_AZIMUTH`]); the azimuthal error
    /// estimate uses every other one.
    pub azimuth: usize,
    /// Relative tolerance of the adaptive `μ` quadrature.
    pub tolerance: f64,
    /// Initial Gauss–Kronrod panels in `μ`.
    pub initial_panels: usize,
    /// Largest number of panels.
    pub max_panels: usize,
    /// Accumulate boundary shares and the z-range (a little slower).
    pub boundary: bool,
    /// Line options (interference on/off, root tolerance).
    pub line: LineOptions,
    /// Ray centre; `None` searches for a central feasible point.
    pub centre: Option<Vector3<f64>>,
    /// Vertical lines per axis of the coarse grid of the centre search.
    pub centre_grid: usize,
    /// Lower bound on `|n·u|` in the boundary-area weight `t²/|n·u|`, which
    /// is singular where rays graze the boundary.
    pub grazing_floor: f64,
}

impl Default for VolumeOptions {
    fn default() -> Self {
        VolumeOptions {
            azimuth: 32,
            tolerance: 1e-3,
            initial_panels: 2,
            max_panels: 64,
            boundary: true,
            line: LineOptions::default(),
            centre: None,
            centre_grid: 12,
            grazing_floor: 0.1,
        }
    }
}

impl VolumeOptions {
    fn validate(&self) -> Result<(), WorkspaceError> {
        if self.azimuth < 8 || self.azimuth > MAX_AZIMUTH || !self.azimuth.is_multiple_of(2) {
            return Err(WorkspaceError::InvalidOption {
                field: "azimuth",
                message: format!(
                    "must be even and in 8..={MAX_AZIMUTH} (got {})",
                    self.azimuth
                ),
            });
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(WorkspaceError::InvalidOption {
                field: "tolerance",
                message: format!("must be in (0, 1) (got {})", self.tolerance),
            });
        }
        if self.initial_panels < 1 || self.max_panels < self.initial_panels {
            return Err(WorkspaceError::InvalidOption {
                field: "max_panels",
                message: format!(
                    "need 1 <= initial_panels <= max_panels (got {} and {})",
                    self.initial_panels, self.max_panels
                ),
            });
        }
        if self.centre_grid < 2 {
            return Err(WorkspaceError::InvalidOption {
                field: "centre_grid",
                message: format!("must be >= 2 (got {})", self.centre_grid),
            });
        }
        if !(self.line.root_tolerance > 0.0 && self.line.root_tolerance < 1e-2) {
            return Err(WorkspaceError::InvalidOption {
                field: "line.root_tolerance",
                message: format!("must be in (0, 1e-2) (got {})", self.line.root_tolerance),
            });
        }
        if !(self.grazing_floor > 0.0 && self.grazing_floor <= 1.0) {
            return Err(WorkspaceError::InvalidOption {
                field: "grazing_floor",
                message: format!("must be in (0, 1] (got {})", self.grazing_floor),
            });
        }
        if let Some(c) = self.centre {
            if !c.iter().all(|x| x.is_finite()) {
                return Err(WorkspaceError::InvalidOption {
                    field: "centre",
                    message: "must have finite coordinates".into(),
                });
            }
        }
        Ok(())
    }
}

/// Share of the boundary area bound by each kind of constraint (sums to 1
/// for a non-empty workspace).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct BoundaryShare {
    /// The upper dome, `L_i = Lmax`.
    pub leg_max: f64,
    /// The bottom dome, `L_i = Lmin`.
    pub leg_min: f64,
    /// The cones of the base joints.
    pub base_joint: f64,
    /// The cones of the plate joints.
    pub plate_joint: f64,
    /// Link interference.
    pub interference: f64,
}

impl BoundaryShare {
    fn add(&mut self, kind: ConstraintKind, w: f64) {
        match kind {
            ConstraintKind::LegMax => self.leg_max += w,
            ConstraintKind::LegMin => self.leg_min += w,
            ConstraintKind::BaseJoint => self.base_joint += w,
            ConstraintKind::PlateJoint => self.plate_joint += w,
            ConstraintKind::Interference => self.interference += w,
        }
    }
    fn merge(&mut self, o: &BoundaryShare) {
        self.leg_max += o.leg_max;
        self.leg_min += o.leg_min;
        self.base_joint += o.base_joint;
        self.plate_joint += o.plate_joint;
        self.interference += o.interference;
    }
    fn total(&self) -> f64 {
        self.leg_max + self.leg_min + self.base_joint + self.plate_joint + self.interference
    }
    fn normalised(mut self) -> Self {
        let t = self.total();
        if t > 0.0 {
            self.leg_max /= t;
            self.leg_min /= t;
            self.base_joint /= t;
            self.plate_joint /= t;
            self.interference /= t;
        }
        self
    }
}

/// A workspace volume with its error estimate and the resolution used.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VolumeResult {
    /// Whether a workspace was found.
    pub status: VolumeStatus,
    /// Volume (length unit cubed).
    pub volume: f64,
    /// Estimated absolute error of `volume`: `polar_error + azimuth_error`.
    pub volume_error: f64,
    /// Azimuthal part: `Σ w |F_n − F_{n/2}|` over the rows.
    pub azimuth_error: f64,
    /// Polar part: `Σ (|K15 − G7| + kink bounds)` over the panels.
    pub polar_error: f64,
    /// Azimuths per row.
    pub azimuth: usize,
    /// Gauss–Kronrod panels in `μ` (15 rows each).
    pub panels: usize,
    /// Rays traced.
    pub rays: usize,
    /// Ray centre.
    pub centre: [f64; 3],
    /// Lowest point of the workspace: a compass search over vertical lines
    /// (closed form along each) from the lowest boundary point the rays met.
    pub z_min: f64,
    /// Highest point of the workspace, found the same way.
    pub z_max: f64,
    /// Share of the boundary area bound by each constraint kind.
    pub boundary_share: BoundaryShare,
    /// Boundary area (with the grazing floor of the options).
    pub boundary_area: f64,
    /// Rays on which an interval set overflowed its capacity.
    pub overflowed_rays: usize,
}

/// The per-orientation frames of a set, numbered.
pub fn frames(platform: &Platform, set: &OrientationSet) -> Result<Vec<LegFrame>, WorkspaceError> {
    if set.rotations.is_empty() {
        return Err(WorkspaceError::NoOrientation);
    }
    Ok(set
        .rotations
        .iter()
        .enumerate()
        .map(|(k, r)| LegFrame::new(platform, r).numbered(k.min(u16::MAX as usize) as u16))
        .collect())
}

/// Box containing the workspace of the set: the intersection (mode All) or
/// the union (mode Any) of the per-orientation boxes. `None` if empty.
pub fn set_bounding_box(
    frames: &[LegFrame],
    mode: SetMode,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let mut acc: Option<(Vector3<f64>, Vector3<f64>)> = None;
    for f in frames {
        let b = f.bounding_box();
        acc = match (mode, acc, b) {
            (SetMode::All, _, None) => return None,
            (SetMode::All, None, Some(b)) => Some(b),
            (SetMode::All, Some((lo, hi)), Some((l2, h2))) => {
                let (lo, hi) = (lo.sup(&l2), hi.inf(&h2));
                if (0..3).any(|k| lo[k] >= hi[k]) {
                    return None;
                }
                Some((lo, hi))
            }
            (SetMode::Any, a, None) => a,
            (SetMode::Any, None, Some(b)) => Some(b),
            (SetMode::Any, Some((lo, hi)), Some((l2, h2))) => Some((lo.inf(&l2), hi.sup(&h2))),
        };
    }
    acc
}

/// Feasible set of the whole orientation set along `o + t u`, `t ∈ [t0, t1]`:
/// the intersection (All) or union (Any) of the per-orientation sets. For
/// All, later orientations are evaluated only on the hull of what is left.
#[allow(clippy::too_many_arguments)]
pub fn set_on_line(
    frames: &[LegFrame],
    mode: SetMode,
    o: &Vector3<f64>,
    u: &Vector3<f64>,
    t0: f64,
    t1: f64,
    opts: &LineOptions,
    out: &mut IntervalSet,
) {
    let mut tmp = IntervalSet::empty();
    if let [f] = frames {
        feasible_on_line(f, o, u, t0, t1, opts, out, &mut tmp);
        return;
    }
    let mut one = IntervalSet::empty();
    let mut first = true;
    for f in frames {
        match mode {
            SetMode::All => {
                if first {
                    feasible_on_line(f, o, u, t0, t1, opts, out, &mut tmp);
                    first = false;
                } else {
                    let (a, _) = out.get(0);
                    let (_, b) = out.get(out.len() - 1);
                    feasible_on_line(f, o, u, a.t, b.t, opts, &mut one, &mut tmp);
                    out.intersect_set_into(&one, &mut tmp);
                    *out = tmp;
                }
                if out.is_empty() {
                    return;
                }
            }
            SetMode::Any => {
                if first {
                    feasible_on_line(f, o, u, t0, t1, opts, out, &mut tmp);
                    first = false;
                } else {
                    feasible_on_line(f, o, u, t0, t1, opts, &mut one, &mut tmp);
                    out.union_set_into(&one, &mut tmp);
                    *out = tmp;
                }
            }
        }
    }
}

/// Search for a central feasible point: the centroid of the feasible
/// segments of a coarse grid of vertical lines, moved onto the nearest
/// feasible point of the vertical line through it (or, if that line misses
/// the workspace, the midpoint of the longest coarse segment).
pub fn find_centre(
    frames: &[LegFrame],
    mode: SetMode,
    grid: usize,
    opts: &LineOptions,
) -> Option<Vector3<f64>> {
    let (lo, hi) = set_bounding_box(frames, mode)?;
    let len_z = hi.z - lo.z;
    let u = Vector3::z();
    let mut set = IntervalSet::empty();
    let (mut w, mut sx, mut sy, mut sz) = (0.0, 0.0, 0.0, 0.0);
    let mut longest: Option<(f64, Vector3<f64>)> = None;
    for i in 0..grid {
        for j in 0..grid {
            let x = lo.x + (hi.x - lo.x) * (i as f64 + 0.5) / grid as f64;
            let y = lo.y + (hi.y - lo.y) * (j as f64 + 0.5) / grid as f64;
            let o = Vector3::new(x, y, lo.z);
            set_on_line(frames, mode, &o, &u, 0.0, len_z, opts, &mut set);
            for (a, b) in set.iter() {
                let l = b.t - a.t;
                w += l;
                sx += x * l;
                sy += y * l;
                sz += (lo.z + 0.5 * (a.t + b.t)) * l;
                if longest.is_none_or(|(m, _)| l > m) {
                    longest = Some((l, Vector3::new(x, y, lo.z + 0.5 * (a.t + b.t))));
                }
            }
        }
    }
    if w <= 0.0 {
        return None;
    }
    let (cx, cy, cz) = (sx / w, sy / w, sz / w);
    let o = Vector3::new(cx, cy, lo.z);
    set_on_line(frames, mode, &o, &u, 0.0, len_z, opts, &mut set);
    let mut best: Option<(f64, f64)> = None;
    for (a, b) in set.iter() {
        let (za, zb) = (lo.z + a.t, lo.z + b.t);
        let z = if (za..=zb).contains(&cz) {
            cz
        } else {
            0.5 * (za + zb)
        };
        let d = (z - cz).abs();
        if best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, z));
        }
    }
    match best {
        Some((_, z)) => Some(Vector3::new(cx, cy, z)),
        None => longest.map(|(_, p)| p),
    }
}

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
fn mix(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e3779b97f4a7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    z ^ (z >> 31)
}

/// The 15 Kronrod nodes of `[a, b]` with Kronrod and Gauss weights.
fn kronrod_nodes(a: f64, b: f64) -> [(f64, f64, f64); 15] {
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
fn signature(set: &IntervalSet) -> u64 {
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
            };
            h = h.wrapping_mul(0x100000001b3).wrapping_add(code);
        }
    }
    h
}

/// Sums over a set of rays.
#[derive(Debug, Clone, Copy)]
struct Sums {
    volume: f64,
    gauss: f64,
    azimuth_error: f64,
    share: BoundaryShare,
    z_min: f64,
    z_max: f64,
    overflowed: usize,
    rays: usize,
    /// For one row: the unweighted row integral and a hash of the runs of
    /// equal signature along it (a change between rows marks a polar kink).
    row_value: f64,
    row_runs: u64,
    xy_min: [f64; 2],
    xy_max: [f64; 2],
}

impl Sums {
    fn empty() -> Self {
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
        }
    }
    fn merge(mut self, o: Sums) -> Self {
        self.volume += o.volume;
        self.gauss += o.gauss;
        self.azimuth_error += o.azimuth_error;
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
        self
    }
}

/// Unit direction for `μ = cos(polar)` and azimuth `φ`.
#[inline]
pub fn direction(mu: f64, phi: f64) -> Vector3<f64> {
    let s = (1.0 - mu * mu).max(0.0).sqrt();
    let (sp, cp) = phi.sin_cos();
    Vector3::new(s * cp, s * sp, mu)
}

/// Ray length that reaches every corner of the box from `o`.
fn ray_length(o: &Vector3<f64>, lo: &Vector3<f64>, hi: &Vector3<f64>) -> f64 {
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

/// Everything a row needs.
struct Rays<'a> {
    frames: &'a [LegFrame],
    mode: SetMode,
    centre: Vector3<f64>,
    t_max: f64,
    opts: &'a VolumeOptions,
}

impl Rays<'_> {
    #[inline]
    fn cast(&self, mu: f64, phi: f64, set: &mut IntervalSet) {
        let u = direction(mu, phi);
        set_on_line(
            self.frames,
            self.mode,
            &self.centre,
            &u,
            0.0,
            self.t_max,
            &self.opts.line,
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
    fn row(&self, mu: f64, wk: f64, wg: f64, with_boundary: bool) -> Sums {
        let n = self.opts.azimuth;
        let h = 2.0 * PI / n as f64;
        let mut f = [0.0f64; MAX_AZIMUTH];
        let mut sig = [0u64; MAX_AZIMUTH];
        let mut cnt = [0u8; MAX_AZIMUTH];
        let mut set = IntervalSet::empty();
        let mut out = Sums::empty();
        for k in 0..n {
            let phi = (k as f64 + 0.5) * h;
            self.cast(mu, phi, &mut set);
            f[k] = set.moment(2);
            sig[k] = signature(&set);
            cnt[k] = set.len() as u8;
            out.overflowed += set.overflowed() as usize;
            if with_boundary {
                let u = direction(mu, phi);
                for (a, b) in set.iter() {
                    for e in [a, b] {
                        let Bound::Constraint {
                            kind, orientation, ..
                        } = e.bound
                        else {
                            continue;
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
                        let cos = fr
                            .outward_normal(e.bound, &q)
                            .map(|nrm| nrm.dot(&u).abs())
                            .unwrap_or(1.0)
                            .max(self.opts.grazing_floor);
                        out.share.add(kind, wk * h * e.t * e.t / cos);
                    }
                }
            }
        }
        out.rays = n;
        let mut fine: f64 = h * f[..n].iter().sum::<f64>();
        let mut coarse: f64 = 2.0 * h * f[..n].iter().step_by(2).sum::<f64>();
        let m = |k: isize| ((k % n as isize + n as isize) % n as isize) as usize;
        for k in 0..n {
            let k1 = m(k as isize + 1);
            if sig[k] == sig[k1] || cnt[k] != cnt[k1] {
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
                continue;
            }
            let theta = 0.5 * (a + b);
            let (km, k2) = (m(k as isize - 1), m(k as isize + 2));
            if sig[km] == sig[k] && sig[k2] == sig[k1] {
                let jump = (f[k2] - f[k1]) / h - (f[k] - f[km]) / h;
                fine += 0.5 * h * h * (theta * theta - theta + 1.0 / 6.0) * jump;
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
        out.row_value = fine;
        out.volume = wk * fine;
        out.gauss = wg * fine;
        out.azimuth_error = wk * (fine - coarse).abs();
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
    fn panel(&self, a: f64, b: f64, with_boundary: bool) -> Panel {
        let nodes = kronrod_nodes(a, b);
        let rows: Vec<(f64, Sums)> = nodes
            .par_iter()
            .map(|&(mu, wk, wg)| (mu, self.row(mu, wk, wg, with_boundary)))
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
            sums,
        }
    }
}

/// Lowest (`lower`) or highest feasible height over vertical lines, by a
/// compass search in `(x, y)` from `start` with steps halved down to
/// `1e-12·Lmax`. The extreme point of a workspace is typically a vertex
/// where several spheres meet, which the search handles (it needs no
/// derivatives).
#[allow(clippy::too_many_arguments)]
fn extreme_z(
    frames: &[LegFrame],
    mode: SetMode,
    opts: &LineOptions,
    lo: &Vector3<f64>,
    hi: &Vector3<f64>,
    start: [f64; 2],
    lower: bool,
) -> f64 {
    let mut set = IntervalSet::empty();
    let height = hi.z - lo.z;
    let mut f = |x: f64, y: f64| -> f64 {
        set_on_line(
            frames,
            mode,
            &Vector3::new(x, y, lo.z),
            &Vector3::z(),
            0.0,
            height,
            opts,
            &mut set,
        );
        if set.is_empty() {
            return f64::INFINITY;
        }
        if lower {
            lo.z + set.get(0).0.t
        } else {
            -(lo.z + set.get(set.len() - 1).1.t)
        }
    };
    let (mut x, mut y) = (start[0], start[1]);
    let mut best = f(x, y);
    if !best.is_finite() {
        return if lower {
            f64::INFINITY
        } else {
            f64::NEG_INFINITY
        };
    }
    let scale = frames.first().map(|f| f.scale).unwrap_or(1.0);
    let mut h = 0.02 * scale;
    for _ in 0..400 {
        if h < 1e-12 * scale {
            break;
        }
        let mut moved = false;
        for (dx, dy) in [(h, 0.0), (-h, 0.0), (0.0, h), (0.0, -h)] {
            let v = f(x + dx, y + dy);
            if v < best {
                best = v;
                x += dx;
                y += dy;
                moved = true;
                break;
            }
        }
        if !moved {
            h *= 0.5;
        }
    }
    if lower {
        best
    } else {
        -best
    }
}

/// One adaptive panel of the `μ` quadrature.
#[derive(Debug, Clone, Copy)]
struct Panel {
    a: f64,
    b: f64,
    error: f64,
    sums: Sums,
}

/// Workspace volume of `platform` for the orientation set `set`, with its
/// error estimate, z-range and boundary shares (see the module docs).
pub fn volume(
    platform: &Platform,
    set: &OrientationSet,
    opts: &VolumeOptions,
) -> Result<VolumeResult, WorkspaceError> {
    opts.validate()?;
    let frames = frames(platform, set)?;
    let empty = |centre: Vector3<f64>| VolumeResult {
        status: VolumeStatus::Empty,
        volume: 0.0,
        volume_error: 0.0,
        azimuth_error: 0.0,
        polar_error: 0.0,
        azimuth: opts.azimuth,
        panels: 0,
        rays: 0,
        centre: centre.into(),
        z_min: f64::NAN,
        z_max: f64::NAN,
        boundary_share: BoundaryShare::default(),
        boundary_area: 0.0,
        overflowed_rays: 0,
    };
    let Some((lo, hi)) = set_bounding_box(&frames, set.mode) else {
        return Ok(empty(Vector3::zeros()));
    };
    let centre = match opts.centre {
        Some(c) => c,
        None => match find_centre(&frames, set.mode, opts.centre_grid, &opts.line) {
            Some(c) => c,
            None => return Ok(empty(0.5 * (lo + hi))),
        },
    };
    let frames: Vec<LegFrame> = frames.into_iter().map(|f| f.with_origin(centre)).collect();
    let rays = Rays {
        frames: &frames,
        mode: set.mode,
        centre,
        t_max: ray_length(&centre, &lo, &hi),
        opts,
    };
    let wb = opts.boundary;
    let p = opts.initial_panels;
    let mut panels: Vec<Panel> = (0..p)
        .into_par_iter()
        .map(|k| {
            let a = -1.0 + 2.0 * k as f64 / p as f64;
            let b = -1.0 + 2.0 * (k + 1) as f64 / p as f64;
            rays.panel(a, b, wb)
        })
        .collect();
    loop {
        let total: f64 = panels.iter().map(|q| q.sums.volume).sum();
        let err: f64 = panels.iter().map(|q| q.error).sum();
        if err <= opts.tolerance * total.abs() || panels.len() >= opts.max_panels {
            break;
        }
        let worst = panels
            .iter()
            .enumerate()
            .max_by(|x, y| x.1.error.total_cmp(&y.1.error))
            .map(|(i, _)| i)
            .unwrap_or(0);
        let q = panels.swap_remove(worst);
        let mid = 0.5 * (q.a + q.b);
        let (l, r) = rayon::join(|| rays.panel(q.a, mid, wb), || rays.panel(mid, q.b, wb));
        panels.push(l);
        panels.push(r);
    }
    let mut sums = panels
        .iter()
        .fold(Sums::empty(), |acc, q| acc.merge(q.sums));
    // refine the extreme heights: compass search over vertical lines, from
    // the lowest (highest) boundary point the rays met
    if sums.z_min.is_finite() {
        sums.z_min =
            extreme_z(&frames, set.mode, &opts.line, &lo, &hi, sums.xy_min, true).min(sums.z_min);
        sums.z_max =
            extreme_z(&frames, set.mode, &opts.line, &lo, &hi, sums.xy_max, false).max(sums.z_max);
    }
    let polar_error: f64 = panels.iter().map(|q| q.error).sum();
    let area = sums.share.total();
    let status = if sums.volume > 0.0 {
        VolumeStatus::Solved
    } else {
        VolumeStatus::Empty
    };
    Ok(VolumeResult {
        status,
        volume: sums.volume,
        volume_error: polar_error + sums.azimuth_error,
        azimuth_error: sums.azimuth_error,
        polar_error,
        azimuth: opts.azimuth,
        panels: panels.len(),
        rays: sums.rays,
        centre: centre.into(),
        z_min: sums.z_min,
        z_max: sums.z_max,
        boundary_share: sums.share.normalised(),
        boundary_area: area,
        overflowed_rays: sums.overflowed,
    })
}

/// A boundary point of the workspace and the constraint that binds there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BoundaryPoint {
    /// Position of the plate centre.
    pub position: [f64; 3],
    /// The binding constraint.
    pub kind: ConstraintKind,
    /// Leg (or leg pair) number, 1-based.
    pub index: u8,
}

/// Boundary points of the workspace seen along rays from `centre`
/// (`n` polar × `2n` azimuthal directions), for the 3-D view.
pub fn boundary_points(
    platform: &Platform,
    set: &OrientationSet,
    centre: &Vector3<f64>,
    n: usize,
    opts: &LineOptions,
) -> Result<Vec<BoundaryPoint>, WorkspaceError> {
    let frames = frames(platform, set)?;
    let Some((lo, hi)) = set_bounding_box(&frames, set.mode) else {
        return Ok(Vec::new());
    };
    let t_max = ray_length(centre, &lo, &hi);
    let n = n.max(2);
    let rows: Vec<Vec<BoundaryPoint>> = (0..n)
        .into_par_iter()
        .map(|i| {
            let theta = PI * (i as f64 + 0.5) / n as f64;
            let mut set_k = IntervalSet::empty();
            let mut pts = Vec::new();
            for k in 0..2 * n {
                let phi = PI * (k as f64 + 0.5) / n as f64;
                let u = direction(theta.cos(), phi);
                set_on_line(&frames, set.mode, centre, &u, 0.0, t_max, opts, &mut set_k);
                for (a, b) in set_k.iter() {
                    for e in [a, b] {
                        if let Bound::Constraint { kind, index, .. } = e.bound {
                            let q = centre + u * e.t;
                            pts.push(BoundaryPoint {
                                position: q.into(),
                                kind,
                                index: index + 1,
                            });
                        }
                    }
                }
            }
            pts
        })
        .collect();
    Ok(rows.into_iter().flatten().collect())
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

    #[test]
    fn bad_options_are_errors() {
        let p = Platform::standard();
        let o = VolumeOptions {
            azimuth: 7,
            ..Default::default()
        };
        assert!(matches!(
            volume(&p, &OrientationSet::identity(), &o),
            Err(WorkspaceError::InvalidOption {
                field: "azimuth",
                ..
            })
        ));
        let empty = OrientationSet {
            rotations: vec![],
            mode: SetMode::All,
        };
        assert!(matches!(
            volume(&p, &empty, &VolumeOptions::default()),
            Err(WorkspaceError::NoOrientation)
        ));
    }

    #[test]
    fn centre_of_standard_platform_is_feasible_and_on_axis() {
        let p = Platform::standard();
        let f = frames(&p, &OrientationSet::identity()).unwrap();
        let c = find_centre(&f, SetMode::All, 12, &LineOptions::default()).unwrap();
        assert!(crate::constraints::is_feasible(
            &p,
            &crate::pose::Pose::new(c, nalgebra::Rotation3::identity())
        ));
        assert!(c.x.abs() < 0.2 && c.y.abs() < 1e-9, "{c:?}");
    }
}

/// One point of an orientation-sampling convergence study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConvergencePoint {
    /// Samples per axis.
    pub n: usize,
    /// Orientations in the sampled set.
    pub orientations: usize,
    /// The volume and its quadrature error.
    pub volume: f64,
    /// Quadrature error estimate of `volume`.
    pub volume_error: f64,
    /// `|V_n − V_last| / V_last` against the densest sampling of the study.
    pub relative_change: f64,
}

/// Volume of the box's workspace for each sampling `n` in `ns` (section 2.2):
/// the dexterous volume decreases towards its limit as `n` grows, and the
/// change against the densest sampling tells which `n` is enough.
pub fn orientation_convergence(
    platform: &Platform,
    rpy: &RpyBox,
    mode: SetMode,
    ns: &[usize],
    opts: &VolumeOptions,
) -> Result<Vec<ConvergencePoint>, WorkspaceError> {
    let mut out = Vec::with_capacity(ns.len());
    for &n in ns {
        let set = OrientationSet::sampled_box(rpy, n, mode);
        let r = volume(platform, &set, opts)?;
        out.push(ConvergencePoint {
            n,
            orientations: set.rotations.len(),
            volume: r.volume,
            volume_error: r.volume_error,
            relative_change: 0.0,
        });
    }
    if let Some(last) = out.last().map(|p| p.volume) {
        for p in &mut out {
            p.relative_change = if last > 0.0 {
                (p.volume - last).abs() / last
            } else {
                0.0
            };
        }
    }
    Ok(out)
}
