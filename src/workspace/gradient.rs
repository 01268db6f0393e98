//! The volume's gradient with respect to the design variables by the shape
//! derivative (`shared/notes/design-gradient.md`), on a frozen rule.
//!
//! In ray coordinates from a fixed centre `c`,
//!
//! ```text
//! V(θ)     = ∫_{S²} Σ_k (t_hi,k³ − t_lo,k³)/3 dΩ(u)
//! ∂V/∂θ    = ∫_{S²} Σ_k (t_hi,k² ∂t_hi,k/∂θ − t_lo,k² ∂t_lo,k/∂θ) dΩ(u)
//! ∂t*/∂θ   = −(∂g/∂θ) / (∇ₓg · u)     at the ray end x* = c + t* u, g(x*; θ) = 0,
//! ```
//!
//! the boundary-integral (Reynolds/Hadamard) form `dV/dθ = ∮ v_n dA` of the
//! volume's derivative, evaluated at every ray end the exact-line method
//! already finds. The constraint functions (feasible where `g ≤ 0`, leg `i`,
//! leg vector `l = x + R p_i − b_i`, `δl = R δp_i − δb_i`) and their partials,
//! in closed form:
//!
//! | constraint | `g` | `∇ₓg` | `∂g/∂θ` |
//! |---|---|---|---|
//! | `L ≤ Lmax` (2.4) | `|l|² − Lmax²` | `2l` | `2l·δl − 2Lmax δLmax` |
//! | `L ≥ Lmin` (2.4) | `Lmin² − |l|²` | `−2l` | `−2l·δl + 2Lmin δLmin` |
//! | base joint (2.5/2.6) | `cos θb |l| − l·n_b` | `cos θb l̂ − n_b` | `∇ₓg·δl − l·δn_b` |
//! | plate joint | `cos θp |l| − l·R n_p` | `cos θp l̂ − R n_p` | `∇ₓg·δl − l·R δn_p` |
//! | interference (2.7) | `D − d_ij` | `−(s − t) e` | `−e·((1−s)δb_i + s R δp_i − (1−t)δb_j − t R δp_j)` |
//! | conditioning `κ⁻¹ ≥ c` | `c − κ⁻¹` | `−∇ₓκ⁻¹` | `−∂κ⁻¹/∂θ` (perturbation of σ_min, σ_max) |
//!
//! with `d_ij` the distance of the leg segments, `s`, `t` the parameters of
//! the closest points and `e` the unit vector between them (envelope
//! theorem). The geometry derivatives `δb, δp, δn, δL` per variable come from
//! [`Design::geometry_derivatives`].
//!
//! # Why not plain finite differences of the volume
//!
//! The adaptive quadrature of [`volume`](super::volume) chooses its panels
//! and its kink-bisection nodes from the design, so its result is a
//! piecewise-smooth function of the design with jumps at the level of its
//! tolerance: central differences of it with a small step are dominated by
//! those jumps, and with a large step by truncation. The gradient here is
//! the exact derivative of the *fixed-node* sum below (uniform Gauss–Kronrod
//! panels in `μ`, `azimuth` trapezoidal nodes, fixed centre), and the tests
//! check it against central differences of that same sum.
//!
//! Where a ray grazes the boundary (`∇ₓg·u → 0`) one ray's term is unbounded
//! although the integral is not; `|n̂·u|` is floored at [`GRAZING_FLOOR`].

#[cfg(doc)]
use super::conditioning::ray_condition_moment;
use super::conditioning::{
    inverse_condition, inverse_condition_derivatives, inverse_condition_gradient,
    inverse_condition_with_derivatives, piecewise_moment,
};
use super::design::{Design, DesignVar, GeometryDerivative};
use super::line::{Bound, IntervalSet, LegFrame, LineOptions};
use super::orientation::OrientationSet;
use super::quadrature::kronrod_nodes;
use super::rays::{direction, ray_length};
use super::set::{frames, set_bounding_box, set_on_line};
use super::WorkspaceError;
use crate::constraints::interference::segment_distance;
use crate::constraints::ConstraintKind;
use crate::platform::Platform;
use nalgebra::{Rotation3, Vector3};
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::PI;

/// Floor of `|n̂·u|` in `∂t*/∂θ` (grazing rays).
pub const GRAZING_FLOOR: f64 = 1e-3;

/// The fixed nodes of a frozen rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrozenRule {
    /// Ray centre.
    pub centre: Vector3<f64>,
    /// Uniform Gauss–Kronrod panels in `μ = cos(polar)`.
    pub panels: usize,
    /// Trapezoidal azimuths per row.
    pub azimuth: usize,
}

impl FrozenRule {
    /// Check the rule's sizes (bounded work) and centre.
    pub fn validate(&self) -> Result<(), WorkspaceError> {
        if !(1..=256).contains(&self.panels) {
            return Err(WorkspaceError::InvalidOption {
                field: "panels",
                message: format!("must be in 1..=256 (got {})", self.panels),
            });
        }
        if !(4..=super::MAX_AZIMUTH).contains(&self.azimuth) {
            return Err(WorkspaceError::InvalidOption {
                field: "azimuth",
                message: format!(
                    "must be in 4..={} (got {})",
                    super::MAX_AZIMUTH,
                    self.azimuth
                ),
            });
        }
        if !self.centre.iter().all(|x| x.is_finite()) {
            return Err(WorkspaceError::InvalidOption {
                field: "centre",
                message: "must have finite coordinates".into(),
            });
        }
        Ok(())
    }
}

/// The fixed-node volume and its gradient.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VolumeGradient {
    /// The fixed-node volume (length unit cubed).
    pub volume: f64,
    /// `∂V/∂θ_j` per unit of each variable (length unit² or unit³/degree).
    pub gradient: Vec<f64>,
    /// Rays traced.
    pub rays: usize,
}

/// Everything one ray end needs to differentiate its root.
struct Differ<'a> {
    frames: &'a [LegFrame],
    rotations: &'a [Rotation3<f64>],
    platform: &'a Platform,
    derivs: &'a [GeometryDerivative],
    /// `∂s/∂θ` of the plate radius `s = mean |p_i|`: `mean(p̂_i·δp_i)`.
    ds: Vec<f64>,
}

impl Differ<'_> {
    /// `∂t*/∂θ_j` for every variable at the ray end `q = c + t u` bound by
    /// `bound`, written to `out[..n]`.
    fn root_derivative(&self, bound: Bound, q: &Vector3<f64>, u: &Vector3<f64>, out: &mut [f64]) {
        out.iter_mut().for_each(|x| *x = 0.0);
        if let Bound::Conditioning { orientation } = bound {
            self.conditioning_root_derivative(orientation, q, u, out);
            return;
        }
        let Bound::Constraint {
            kind,
            index,
            orientation,
        } = bound
        else {
            return;
        };
        let k = (orientation as usize).min(self.frames.len() - 1);
        let fr = &self.frames[k];
        let r = self.rotations[k].matrix();
        let i = index as usize;
        let pl = self.platform;
        let l = q + fr.plate_offsets[i] - fr.base_joints[i];
        let ln = l.norm();
        let lim = &pl.limits();
        let grad: Vector3<f64> = match kind {
            ConstraintKind::LegMax => 2.0 * l,
            ConstraintKind::LegMin => -2.0 * l,
            ConstraintKind::BaseJoint => l * (lim.theta_b_max.cos() / ln) - fr.base_axes[i],
            ConstraintKind::PlateJoint => l * (lim.theta_p_max.cos() / ln) - fr.plate_axes[i],
            ConstraintKind::Interference => {
                let j = (i + 1) % 6;
                let pi = q + fr.plate_offsets[i];
                let pj = q + fr.plate_offsets[j];
                let (_, s, t) = segment_distance(&fr.base_joints[i], &pi, &fr.base_joints[j], &pj);
                let a = fr.base_joints[i] + (pi - fr.base_joints[i]) * s;
                let b = fr.base_joints[j] + (pj - fr.base_joints[j]) * t;
                let e = (a - b) / (a - b).norm().max(1e-300);
                let gx = -e * (s - t);
                let gn = gx.norm();
                let den = gx.dot(u);
                let den = if den.abs() < GRAZING_FLOOR * gn {
                    GRAZING_FLOOR * gn * den.signum()
                } else {
                    den
                };
                if gn == 0.0 || !den.is_finite() {
                    return;
                }
                for (o, d) in out.iter_mut().zip(self.derivs) {
                    let dg = -e.dot(
                        &((1.0 - s) * d.base_joints[i] + s * (r * d.plate_joints[i])
                            - (1.0 - t) * d.base_joints[j]
                            - t * (r * d.plate_joints[j])),
                    );
                    *o = -dg / den;
                }
                return;
            }
        };
        let gn = grad.norm();
        if gn == 0.0 || !gn.is_finite() {
            return;
        }
        let den = grad.dot(u);
        let den = if den.abs() < GRAZING_FLOOR * gn {
            GRAZING_FLOOR * gn * if den < 0.0 { -1.0 } else { 1.0 }
        } else {
            den
        };
        for (o, d) in out.iter_mut().zip(self.derivs) {
            let dl = r * d.plate_joints[i] - d.base_joints[i];
            let dg = match kind {
                ConstraintKind::LegMax => 2.0 * l.dot(&dl) - 2.0 * lim.l_max * d.l_max,
                ConstraintKind::LegMin => -2.0 * l.dot(&dl) + 2.0 * lim.l_min * d.l_min,
                ConstraintKind::BaseJoint => grad.dot(&dl) - l.dot(&d.base_axes[i]),
                ConstraintKind::PlateJoint => grad.dot(&dl) - l.dot(&(r * d.plate_axes[i])),
                ConstraintKind::Interference => 0.0,
            };
            *o = -dg / den;
        }
    }
}

impl Differ<'_> {
    /// `∂t*/∂θ` where the conditioning bound `κ⁻¹ ≥ c` binds:
    /// `g = c − κ⁻¹(x; θ)`, so `∂t*/∂θ = −(∂κ⁻¹/∂θ)/(∇ₓκ⁻¹·u)` with both
    /// derivatives from the perturbation of the extreme singular values of
    /// the scaled Jacobian ([`inverse_condition_derivatives`]): a variable
    /// moves `l_i` by `R δp_i − δb_i`, the plate joint `R p_i` by `R δp_i`
    /// and the plate radius `s = mean |p_i|` by `mean(p̂_i·δp_i)`. Zero where
    /// an extreme singular value is multiple (a measure-zero set of ends).
    fn conditioning_root_derivative(
        &self,
        orientation: u16,
        q: &Vector3<f64>,
        u: &Vector3<f64>,
        out: &mut [f64],
    ) {
        let k = (orientation as usize).min(self.frames.len() - 1);
        let fr = &self.frames[k];
        let Some((_, gx)) = inverse_condition_gradient(fr, q) else {
            return;
        };
        let gn = gx.norm();
        let den = gx.dot(u);
        let den = if den.abs() < GRAZING_FLOOR * gn {
            GRAZING_FLOOR * gn * if den < 0.0 { -1.0 } else { 1.0 }
        } else {
            den
        };
        if gn == 0.0 || !den.is_finite() {
            return;
        }
        let n = self.derivs.len();
        if self.condition_derivatives(k, q, out).is_none() {
            return;
        }
        for o in out.iter_mut().take(n) {
            *o = -*o / den;
        }
    }
}

impl Differ<'_> {
    /// `κ⁻¹` at `q` for orientation `k` and its partials `∂κ⁻¹/∂θ_j` (at
    /// fixed `q`) in `out[..n]`, by the perturbation of the extreme singular
    /// values ([`inverse_condition_derivatives`]): a variable moves `l_i` by
    /// `R δp_i − δb_i`, the plate joint `R p_i` by `R δp_i` and the plate
    /// radius by [`Differ::ds`]. `None` (and `out` zero) at a singular pose
    /// or where an extreme singular value is multiple.
    fn condition_derivatives(&self, k: usize, q: &Vector3<f64>, out: &mut [f64]) -> Option<f64> {
        let fr = &self.frames[k];
        let r = self.rotations[k].matrix();
        inverse_condition_derivatives(
            fr,
            q,
            self.derivs.len(),
            |v, i| {
                let drp = r * self.derivs[v].plate_joints[i];
                (drp - self.derivs[v].base_joints[i], drp)
            },
            &self.ds,
            out,
        )
    }

    /// `κ⁻¹` at `q` for orientation `k` (bit for bit [`inverse_condition`])
    /// and whether its partials were written to `out[..n]` (as
    /// [`Differ::condition_derivatives`]; zero otherwise), from one
    /// eigen-decomposition ([`inverse_condition_with_derivatives`]): the
    /// GCI's integrand and its interior derivative at a node in one solve.
    fn condition_with_derivatives(
        &self,
        k: usize,
        q: &Vector3<f64>,
        out: &mut [f64],
    ) -> (f64, bool) {
        let fr = &self.frames[k];
        let r = self.rotations[k].matrix();
        inverse_condition_with_derivatives(
            fr,
            q,
            self.derivs.len(),
            |v, i| {
                let drp = r * self.derivs[v].plate_joints[i];
                (drp - self.derivs[v].base_joints[i], drp)
            },
            &self.ds,
            out,
        )
    }
}

/// The fixed-node volume of `platform` on `rule` (no kink corrections, no
/// refinement): the function whose exact derivative [`volume_gradient`]
/// computes.
pub fn fixed_node_volume(
    platform: &Platform,
    set: &OrientationSet,
    rule: &FrozenRule,
    line: &LineOptions,
) -> Result<f64, WorkspaceError> {
    let design = None;
    Ok(run(platform, design, &[], set, rule, line, false)?.volume)
}

/// The fixed-node volume of `design` on `rule` and its gradient with respect
/// to `vars` (see the module docs).
pub fn volume_gradient(
    design: &Design,
    vars: &[DesignVar],
    set: &OrientationSet,
    rule: &FrozenRule,
    line: &LineOptions,
) -> Result<VolumeGradient, WorkspaceError> {
    let platform = design.platform()?;
    let r = run(&platform, Some(design), vars, set, rule, line, false)?;
    Ok(VolumeGradient {
        volume: r.volume,
        gradient: r.gradient,
        rays: r.rays,
    })
}

/// The fixed-node global conditioning index and its gradient (issue 18):
/// the volume and `K = ∫_W κ̄ dV` by the same rays (the same frozen rule as
/// [`fixed_node_volume`], the same line integrand as the adaptive
/// [`VolumeOptions::gci`](super::VolumeOptions::gci)), `GCI = K/V`.
///
/// # The gradient
///
/// With `f = κ̄ = mean_k σ_min/σ_max` over the orientations and `v_n` the
/// boundary's normal speed,
///
/// ```text
/// dK/dθ   = ∫_∂W f v_n dS + ∫_W ∂f/∂θ dV
///         = ∫ dΩ Σ_k [f t² ∂t/∂θ]_{t_lo,k}^{t_hi,k} + ∫ dΩ Σ_k ∫ ∂f/∂θ t² dt
/// dGCI/dθ = (dK/dθ − GCI·dV/dθ)/V
/// ```
///
/// the boundary terms at the ray ends the volume's gradient already
/// differentiates (`∂t*/∂θ` of the binding constraint, module docs), the
/// interior term on the Gauss–Legendre nodes of the integrand.
/// `∂κ⁻¹/∂θ = (σ_max ∂σ_min − σ_min ∂σ_max)/σ_max²` with `∂σ = uᵀ(∂M/∂θ)v`
/// for simple extreme singular values; `∂M/∂θ` is analytic in the geometry
/// derivatives `δb_i, δp_i` (and the plate radius's `δs`), which come from
/// [`Design::geometry_derivatives`] (central differences of the closed-form
/// design map). Where an extreme singular value is multiple (numerically,
/// 1e-9 relative) the node's `∂f/∂θ` is taken as 0: such nodes form a set
/// of measure zero on which `κ⁻¹` is only directionally differentiable; the
/// integral `K` is still differentiable there almost always, and where the
/// objective does have a kink the optimiser's gradient sampling (the bundle
/// phase, as for the volume's kinks) supplies the generalised gradient.
///
/// It is the exact derivative of the fixed-node sum up to the quadrature
/// error of the moving Gauss–Legendre nodes (the continuous Leibniz rule
/// above in place of the discrete one): the tests check it against central
/// differences of [`fixed_node_gci`] on the same rule.
pub fn gci_gradient(
    design: &Design,
    vars: &[DesignVar],
    set: &OrientationSet,
    rule: &FrozenRule,
    line: &LineOptions,
) -> Result<GciGradient, WorkspaceError> {
    let platform = design.platform()?;
    run(&platform, Some(design), vars, set, rule, line, true)
}

/// The fixed-node GCI and volume of `platform` on `rule` (no gradient): the
/// function whose derivative [`gci_gradient`] computes.
pub fn fixed_node_gci(
    platform: &Platform,
    set: &OrientationSet,
    rule: &FrozenRule,
    line: &LineOptions,
) -> Result<GciGradient, WorkspaceError> {
    run(platform, None, &[], set, rule, line, true)
}

/// The fixed-node GCI, the volume and their gradients ([`gci_gradient`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GciGradient {
    /// `K/V` (0 for an empty workspace).
    pub gci: f64,
    /// The fixed-node volume `V` (the same number as [`fixed_node_volume`]).
    pub volume: f64,
    /// `K = ∫_W κ̄ dV` on the rule.
    pub numerator: f64,
    /// `∂GCI/∂θ_j` per unit of each variable (empty without a design).
    pub gci_gradient: Vec<f64>,
    /// `∂V/∂θ_j` (the same numbers as [`volume_gradient`]).
    pub gradient: Vec<f64>,
    /// Rays traced.
    pub rays: usize,
}

/// A ray's contribution: `Σ (t_hi³ − t_lo³)/3`, `∂/∂θ` of it, and with the
/// GCI the moment `∫ κ̄ t² dt` and its `∂/∂θ`.
struct RayTerms {
    v: f64,
    g: Vec<f64>,
    k: f64,
    gk: Vec<f64>,
}

#[allow(clippy::too_many_arguments)]
fn run(
    platform: &Platform,
    design: Option<&Design>,
    vars: &[DesignVar],
    set: &OrientationSet,
    rule: &FrozenRule,
    line: &LineOptions,
    gci: bool,
) -> Result<GciGradient, WorkspaceError> {
    rule.validate()?;
    let n = vars.len();
    let derivs = match design {
        Some(d) => d.geometry_derivatives(vars)?,
        None => Vec::new(),
    };
    let fr = frames(platform, set)?;
    let Some((lo, hi)) = set_bounding_box(&fr, set.mode) else {
        return Ok(GciGradient {
            gci: 0.0,
            volume: 0.0,
            numerator: 0.0,
            gci_gradient: vec![0.0; n],
            gradient: vec![0.0; n],
            rays: 0,
        });
    };
    let centre = rule.centre;
    let fr: Vec<LegFrame> = fr.into_iter().map(|f| f.with_origin(centre)).collect();
    let t_max = ray_length(&centre, &lo, &hi);
    let pj = platform.plate_joints();
    let differ = Differ {
        frames: &fr,
        rotations: &set.rotations,
        platform,
        derivs: &derivs,
        ds: derivs
            .iter()
            .map(|d| {
                (0..6)
                    .map(|i| pj[i].dot(&d.plate_joints[i]) / pj[i].norm())
                    .sum::<f64>()
                    / 6.0
            })
            .collect(),
    };
    let p = rule.panels;
    let rows: Vec<(f64, f64)> = (0..p)
        .flat_map(|k| {
            let a = -1.0 + 2.0 * k as f64 / p as f64;
            let b = -1.0 + 2.0 * (k + 1) as f64 / p as f64;
            kronrod_nodes(a, b).map(|(mu, wk, _)| (mu, wk))
        })
        .collect();
    let az = rule.azimuth;
    let h = 2.0 * PI / az as f64;
    let zero = || RayTerms {
        v: 0.0,
        g: vec![0.0; n],
        k: 0.0,
        gk: vec![0.0; n],
    };
    let total = rows
        .par_iter()
        .map(|&(mu, wk)| {
            let mut set_k = IntervalSet::empty();
            let mut row = zero();
            let mut dt = vec![0.0; n];
            let mut scratch = vec![0.0; n];
            for k in 0..az {
                let phi = (k as f64 + 0.5) * h;
                let u = direction(mu, phi);
                set_on_line(&fr, set.mode, &centre, &u, 0.0, t_max, line, &mut set_k);
                row.v += set_k.moment(2);
                if gci {
                    row.k += gci_moment(&differ, &centre, &u, &set_k, &mut row.gk, &mut scratch);
                }
                if n == 0 {
                    continue;
                }
                for (a, b) in set_k.iter() {
                    for (e, sign) in [(a, -1.0), (b, 1.0)] {
                        if matches!(e.bound, Bound::Domain) {
                            continue;
                        }
                        let q = centre + u * e.t;
                        differ.root_derivative(e.bound, &q, &u, &mut dt);
                        for (x, d) in row.g.iter_mut().zip(&dt) {
                            *x += sign * e.t * e.t * d;
                        }
                        if gci {
                            // the boundary term f v_n dS of dK/dθ
                            let f = mean_inverse_condition(&fr, &q);
                            for (x, d) in row.gk.iter_mut().zip(&dt) {
                                *x += sign * f * e.t * e.t * d;
                            }
                        }
                    }
                }
            }
            let w = wk * h;
            RayTerms {
                v: w * row.v,
                g: row.g.into_iter().map(|x| w * x).collect(),
                k: w * row.k,
                gk: row.gk.into_iter().map(|x| w * x).collect(),
            }
        })
        .collect::<Vec<RayTerms>>()
        .into_iter()
        // summed in row order, not in rayon's reduction tree (whose shape
        // depends on scheduling), so every run gives the same bits
        .fold(zero(), |mut acc, r| {
            acc.g.iter_mut().zip(&r.g).for_each(|(x, y)| *x += y);
            acc.gk.iter_mut().zip(&r.gk).for_each(|(x, y)| *x += y);
            acc.v += r.v;
            acc.k += r.k;
            acc
        });
    let (volume, numerator) = (total.v, total.k);
    let g = if gci && volume > 0.0 {
        numerator / volume
    } else {
        0.0
    };
    let gci_gradient = if gci && volume > 0.0 {
        (0..n)
            .map(|j| (total.gk[j] - g * total.g[j]) / volume)
            .collect()
    } else {
        vec![0.0; n]
    };
    Ok(GciGradient {
        gci: g,
        volume,
        numerator,
        gci_gradient,
        gradient: total.g,
        rays: rows.len() * az,
    })
}

/// `κ̄(q)`: the mean of `κ⁻¹` over the orientations `frames` (the GCI's
/// integrand, as [`ray_condition_moment`] averages it).
fn mean_inverse_condition(frames: &[LegFrame], q: &Vector3<f64>) -> f64 {
    let inv = 1.0 / frames.len() as f64;
    frames.iter().map(|f| inverse_condition(f, q)).sum::<f64>() * inv
}

/// `Σ_k ∫ κ̄(o + t u) t² dt` over the intervals of `set`, bit for bit the
/// sum of [`ray_condition_moment`] (the same pieces no longer than `Lmin/2`,
/// the same 8-point Gauss–Legendre nodes, the same order of operations),
/// and, with design derivatives in `differ`, the interior term
/// `Σ_k ∫ ∂κ̄/∂θ t² dt` added to `grad` (`scratch` holds one node's partials).
fn gci_moment(
    differ: &Differ,
    o: &Vector3<f64>,
    u: &Vector3<f64>,
    set: &IntervalSet,
    grad: &mut [f64],
    scratch: &mut [f64],
) -> f64 {
    let frames = differ.frames;
    let Some(f0) = frames.first() else {
        return 0.0;
    };
    let n = differ.derivs.len();
    let piece = 0.5 * f0.l_min();
    let inv = 1.0 / frames.len() as f64;
    piecewise_moment(set, piece, |t, hw| {
        let q = o + u * t;
        if n == 0 {
            return mean_inverse_condition(frames, &q);
        }
        // value and partials from one decomposition per orientation; the
        // values summed in mean_inverse_condition's order from 0 (they are
        // ≥ 0, so the sum's bits do not depend on the starting zero's sign)
        let scale = hw * t * t * inv;
        let mut sum = 0.0;
        for f in 0..frames.len() {
            let (k, differentiable) = differ.condition_with_derivatives(f, &q, scratch);
            sum += k;
            if differentiable {
                for j in 0..n {
                    grad[j] += scale * scratch[j];
                }
            }
        }
        sum * inv
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::workspace::conditioning::ray_condition_moment;
    use crate::workspace::line::feasible_on_line;

    /// The frozen rule's GCI integrand is the adaptive quadrature's, bit for
    /// bit (so the optimiser and the report integrate the same function).
    #[test]
    fn gci_moment_is_the_adaptive_integrand_bit_for_bit() {
        let p = Platform::standard();
        let set = OrientationSet::identity();
        let fr: Vec<LegFrame> = frames(&p, &set).unwrap();
        let o = Vector3::new(0.1, -0.2, 5.6);
        let fr: Vec<LegFrame> = fr.into_iter().map(|f| f.with_origin(o)).collect();
        let differ = Differ {
            frames: &fr,
            rotations: &set.rotations,
            platform: &p,
            derivs: &[],
            ds: Vec::new(),
        };
        let opts = LineOptions::default();
        let mut checked = 0;
        for k in 0..40 {
            let u = direction(-0.95 + 0.05 * k as f64, 0.7 * k as f64);
            let (mut s, mut tmp) = (IntervalSet::empty(), IntervalSet::empty());
            feasible_on_line(&fr[0], &o, &u, 0.0, 8.0, &opts, &mut s, &mut tmp);
            let a = gci_moment(&differ, &o, &u, &s, &mut [], &mut []);
            let b = ray_condition_moment(&fr, &o, &u, &s);
            assert_eq!(a.to_bits(), b.to_bits(), "ray {k}: {a} vs {b}");
            checked += usize::from(a > 0.0);
        }
        assert!(checked > 30, "{checked}");
    }
}
