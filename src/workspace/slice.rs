//! The seed's method (section 2.2, Figs. 2.5–2.7, eqs. 2.14–2.15, Appendix B),
//! kept as the named reference method.
//!
//! The box that contains the workspace is cut into slices of thickness `ΔZ`
//! from `Z0` (below the workspace) to `Zmax`. In each slice, rays leave the
//! Z axis at polar angles `γ_j = jΔγ` and the pose feasibility test of
//! [`crate::constraints::is_feasible`] is stepped along them in increments
//! `ΔR` up to the search radius `R_max`:
//!
//! * [`SeedSearch::Fast`] is the fast search of Fig. 2.6 / Fig. B.2: the first
//!   boundary point is found by increasing `ρ` from the axis; at the next
//!   angle the search starts from the previous radius and increases `ρ` while
//!   inside or decreases it while outside. It assumes a slice that is
//!   star-shaped about the axis (the seed's "simply connected" case) and, as
//!   in the seed, falls back to the full scan when the axis point is outside.
//! * [`SeedSearch::Full`] records every in/out transition along each ray up to
//!   `R_max`: the multiply connected case of Fig. 2.7, eq. (2.15).
//!
//! A boundary is taken at the midpoint of the step in which the feasibility
//! changes (our reading; it makes the stepped search second order on
//! average). The slice volume is `½ Σ_j Σ (ρ_out² − ρ_in²) Δγ ΔZ`, which is
//! eq. (2.14) for one boundary per ray and eq. (2.15) for several. The error
//! estimate repeats the computation with `ΔZ`, `ΔR`, `Δγ` doubled and takes
//! `|V − V_coarse|/3`.

use super::{frames, set_bounding_box, OrientationSet, SetMode, WorkspaceError};
use crate::constraints::is_feasible;
use crate::platform::Platform;
use crate::pose::Pose;
use nalgebra::{Rotation3, Vector3};
use rayon::prelude::*;
use serde::Serialize;

/// The radial search of a slice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SeedSearch {
    /// Fig. 2.6 / B.2: track one boundary from the previous angle's radius.
    Fast,
    /// Every transition along every ray (eq. 2.15).
    Full,
}

/// Step sizes of the seed's method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedOptions {
    /// Slice thickness `ΔZ`.
    pub dz: f64,
    /// Radius increment `ΔR`.
    pub dr: f64,
    /// Polar angle increment `Δγ`, degrees (2° in Appendix B).
    pub dgamma_deg: f64,
    /// Radial search.
    pub search: SeedSearch,
    /// Maximum search radius `R_max`; `None` takes the farthest corner of the
    /// workspace's bounding box from the Z axis.
    pub r_max: Option<f64>,
    /// Start plane `Z0` (below the workspace); `None` takes the bottom of the
    /// bounding box of the leg-length balls, which is safe but far below.
    pub z0: Option<f64>,
    /// End plane `Zmax`; `None` takes the top of the bounding box.
    pub z1: Option<f64>,
}

impl Default for SeedOptions {
    fn default() -> Self {
        SeedOptions {
            dz: 0.05,
            dr: 0.01,
            dgamma_deg: 2.0,
            search: SeedSearch::Fast,
            r_max: None,
            z0: None,
            z1: None,
        }
    }
}

/// Result of the seed's method.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeedResult {
    /// Volume with the given steps.
    pub volume: f64,
    /// `|V − V_coarse|/3`, the coarse run having every step doubled.
    pub volume_error: f64,
    /// Volume with every step doubled.
    pub coarse_volume: f64,
    /// Feasibility tests done (both runs).
    pub evaluations: u64,
    /// Slices of the fine run.
    pub slices: usize,
    /// Steps used `(ΔZ, ΔR, Δγ in degrees)`.
    pub steps: [f64; 3],
}

struct Run {
    volume: f64,
    evaluations: u64,
    slices: usize,
}

fn feasible_all(
    platform: &Platform,
    rotations: &[Rotation3<f64>],
    mode: SetMode,
    q: Vector3<f64>,
) -> bool {
    match mode {
        SetMode::All => rotations
            .iter()
            .all(|r| is_feasible(platform, &Pose::new(q, *r))),
        SetMode::Any => rotations
            .iter()
            .any(|r| is_feasible(platform, &Pose::new(q, *r))),
    }
}

#[allow(clippy::too_many_arguments)]
fn run(
    platform: &Platform,
    set: &OrientationSet,
    z0: f64,
    z1: f64,
    r_max: f64,
    dz: f64,
    dr: f64,
    dgamma: f64,
    search: SeedSearch,
) -> Run {
    let nz = ((z1 - z0) / dz).ceil().max(1.0) as usize;
    let ng = (2.0 * std::f64::consts::PI / dgamma).round().max(3.0) as usize;
    let dgamma = 2.0 * std::f64::consts::PI / ng as f64;
    let nr = (r_max / dr).ceil() as usize;
    let rot = &set.rotations;
    let (vol, evals) = (0..nz)
        .into_par_iter()
        .map(|k| {
            let z = z0 + (k as f64 + 0.5) * dz;
            let mut evals = 0u64;
            let mut f = |rho: f64, (c, s): (f64, f64)| {
                evals += 1;
                feasible_all(platform, rot, set.mode, Vector3::new(rho * c, rho * s, z))
            };
            let mut sum = 0.0;
            let axis_in = f(0.0, (1.0, 0.0));
            if search == SeedSearch::Fast && axis_in {
                // first boundary by increasing ρ, then track it (Fig. 2.6)
                let mut m = 0usize; // last feasible step index
                for j in 0..ng {
                    let cs = (j as f64 * dgamma).cos_sin_pair();
                    if f(m as f64 * dr, cs) {
                        while m < nr && f((m + 1) as f64 * dr, cs) {
                            m += 1;
                        }
                    } else {
                        while m > 0 {
                            m -= 1;
                            if f(m as f64 * dr, cs) {
                                break;
                            }
                        }
                    }
                    let rho = if m >= nr {
                        m as f64 * dr
                    } else {
                        (m as f64 + 0.5) * dr
                    };
                    sum += 0.5 * rho * rho;
                }
            } else {
                for j in 0..ng {
                    let cs = (j as f64 * dgamma).cos_sin_pair();
                    let mut inside = axis_in;
                    let mut start = 0.0;
                    for m in 1..=nr {
                        let now = f(m as f64 * dr, cs);
                        if now != inside {
                            let rho = (m as f64 - 0.5) * dr;
                            if now {
                                start = rho;
                            } else {
                                sum += 0.5 * (rho * rho - start * start);
                            }
                            inside = now;
                        }
                    }
                    if inside {
                        let rho = nr as f64 * dr;
                        sum += 0.5 * (rho * rho - start * start);
                    }
                }
            }
            (sum * dgamma * dz, evals)
        })
        .collect::<Vec<(f64, u64)>>()
        .into_iter()
        // summed in slice order (reproducible bits, unlike a rayon reduction)
        .fold((0.0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    Run {
        volume: vol,
        evaluations: evals,
        slices: nz,
    }
}

trait CosSin {
    fn cos_sin_pair(self) -> (f64, f64);
}

impl CosSin for f64 {
    fn cos_sin_pair(self) -> (f64, f64) {
        let (s, c) = self.sin_cos();
        (c, s)
    }
}

/// Workspace volume by the seed's method, with the error estimate from a
/// second run at doubled steps.
pub fn seed_volume(
    platform: &Platform,
    set: &OrientationSet,
    opts: &SeedOptions,
) -> Result<SeedResult, WorkspaceError> {
    for (field, v) in [
        ("dz", opts.dz),
        ("dr", opts.dr),
        ("dgamma_deg", opts.dgamma_deg),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(WorkspaceError::InvalidOption {
                field,
                message: format!("must be a positive step (got {v})"),
            });
        }
    }
    if opts.dgamma_deg > 60.0 {
        return Err(WorkspaceError::InvalidOption {
            field: "dgamma_deg",
            message: format!("must be at most 60 degrees (got {})", opts.dgamma_deg),
        });
    }
    let fr = frames(platform, set)?;
    let Some((lo, hi)) = set_bounding_box(&fr, set.mode) else {
        return Ok(SeedResult {
            volume: 0.0,
            volume_error: 0.0,
            coarse_volume: 0.0,
            evaluations: 0,
            slices: 0,
            steps: [opts.dz, opts.dr, opts.dgamma_deg],
        });
    };
    let r_max = match opts.r_max {
        Some(r) if r.is_finite() && r > 0.0 => r,
        Some(r) => {
            return Err(WorkspaceError::InvalidOption {
                field: "r_max",
                message: format!("must be a positive radius (got {r})"),
            })
        }
        None => {
            let rx = lo.x.abs().max(hi.x.abs());
            let ry = lo.y.abs().max(hi.y.abs());
            rx.hypot(ry)
        }
    };
    let z0 = opts.z0.unwrap_or(lo.z).max(lo.z);
    let z1 = opts.z1.unwrap_or(hi.z).min(hi.z);
    if z0 >= z1 || z0.is_nan() || z1.is_nan() {
        return Err(WorkspaceError::InvalidOption {
            field: "z0",
            message: format!(
                "the planes must satisfy z0 < z1 inside the bounding box (got {z0} and {z1})"
            ),
        });
    }
    let g = opts.dgamma_deg.to_radians();
    let fine = run(
        platform,
        set,
        z0,
        z1,
        r_max,
        opts.dz,
        opts.dr,
        g,
        opts.search,
    );
    let coarse = run(
        platform,
        set,
        z0,
        z1,
        r_max,
        2.0 * opts.dz,
        2.0 * opts.dr,
        2.0 * g,
        opts.search,
    );
    Ok(SeedResult {
        volume: fine.volume,
        volume_error: (fine.volume - coarse.volume).abs() / 3.0,
        coarse_volume: coarse.volume,
        evaluations: fine.evaluations + coarse.evaluations,
        slices: fine.slices,
        steps: [opts.dz, opts.dr, opts.dgamma_deg],
    })
}
