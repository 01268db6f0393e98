//! Planar sections of the workspace for the figures (Figs. 2.8, 2.10, 2.12):
//! boundary points of an XY slice or an XZ/YZ section, each with the
//! constraint that binds there, from closed-form lines in both directions of
//! the plane.

use super::{
    frames, set_bounding_box, set_on_line, Bound, IntervalSet, LineOptions, OrientationSet,
    WorkspaceError,
};
use crate::constraints::ConstraintKind;
use crate::platform::Platform;
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::Serialize;

/// A section plane.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Plane {
    /// `z = const`; coordinates `(x, y)`.
    Xy(f64),
    /// `y = const`; coordinates `(x, z)`.
    Xz(f64),
    /// `x = const`; coordinates `(y, z)`.
    Yz(f64),
}

/// A boundary point in plane coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SectionPoint {
    /// First plane coordinate.
    pub a: f64,
    /// Second plane coordinate.
    pub b: f64,
    /// The binding constraint.
    pub kind: ConstraintKind,
    /// Leg (or first leg of the pair), 1-based.
    pub index: u8,
}

/// Boundary points of the section by `plane`, from `lines` lines in each of
/// the plane's two directions; also the area of the section (from the first
/// family of lines, midpoint rule). A first scan across the workspace's
/// bounding box finds the section's extent, and the lines are then laid
/// across that extent, so that a small section (a slice near the top or the
/// bottom of the workspace) gets as many boundary points as a large one.
pub fn section(
    platform: &Platform,
    set: &OrientationSet,
    plane: Plane,
    lines: usize,
    opts: &LineOptions,
) -> Result<(Vec<SectionPoint>, f64), WorkspaceError> {
    let fr = frames(platform, set)?;
    let Some((lo, hi)) = set_bounding_box(&fr, set.mode) else {
        return Ok((Vec::new(), 0.0));
    };
    let lines = lines.max(2);
    // plane axes (i, j) and the fixed coordinate
    let (i, j, k, c) = match plane {
        Plane::Xy(z) => (0, 1, 2, z),
        Plane::Xz(y) => (0, 2, 1, y),
        Plane::Yz(x) => (1, 2, 0, x),
    };
    let axes = Axes { i, j, k, c };
    let (first, area) = scan(&fr, set, &axes, (lo, hi), lines, opts);
    if first.is_empty() {
        return Ok((first, area));
    }
    // The extent of the section, widened by one line spacing of the first scan.
    let (mut lo2, mut hi2) = (lo, hi);
    for (ax, get) in [(i, 0usize), (j, 1)] {
        let vals = first.iter().map(|p| if get == 0 { p.a } else { p.b });
        let (mn, mx) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        let h = (hi[ax] - lo[ax]) / lines as f64;
        lo2[ax] = (mn - h).max(lo[ax]);
        hi2[ax] = (mx + h).min(hi[ax]);
    }
    Ok(scan(&fr, set, &axes, (lo2, hi2), lines, opts))
}

/// The plane's in-plane axes `i`, `j`, its normal axis `k` and offset `c`.
struct Axes {
    i: usize,
    j: usize,
    k: usize,
    c: f64,
}

/// Lines across the box `lo..hi` of the plane in both directions: boundary points and area.
fn scan(
    fr: &[super::LegFrame],
    set: &OrientationSet,
    ax: &Axes,
    (lo, hi): (Vector3<f64>, Vector3<f64>),
    lines: usize,
    opts: &LineOptions,
) -> (Vec<SectionPoint>, f64) {
    let Axes { i, j, k, c } = *ax;
    let fam: Vec<(usize, usize)> = (0..lines).flat_map(|m| [(0usize, m), (1, m)]).collect();
    let per: Vec<(Vec<SectionPoint>, f64)> = fam
        .par_iter()
        .map(|&(dir, m)| {
            // dir 0: lines along axis i at varying j; dir 1: along j at varying i
            let (along, across) = if dir == 0 { (i, j) } else { (j, i) };
            let h = (hi[across] - lo[across]) / lines as f64;
            let s = lo[across] + (m as f64 + 0.5) * h;
            let mut o = Vector3::zeros();
            o[k] = c;
            o[across] = s;
            o[along] = lo[along];
            let mut u = Vector3::zeros();
            u[along] = 1.0;
            let mut out = IntervalSet::empty();
            set_on_line(
                fr,
                set.mode,
                &o,
                &u,
                0.0,
                hi[along] - lo[along],
                opts,
                &mut out,
            );
            let mut pts = Vec::new();
            for (a, b) in out.iter() {
                for e in [a, b] {
                    if let Bound::Constraint { kind, index, .. } = e.bound {
                        let q = o + u * e.t;
                        pts.push(SectionPoint {
                            a: q[i],
                            b: q[j],
                            kind,
                            index: index + 1,
                        });
                    }
                }
            }
            let area = if dir == 0 { out.measure() * h } else { 0.0 };
            (pts, area)
        })
        .collect();
    let area = per.iter().map(|p| p.1).sum();
    (per.into_iter().flat_map(|p| p.0).collect(), area)
}
