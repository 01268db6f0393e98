//! Figures of the design report a reviewer signs (issue 18 item 6): the
//! joint layout of a design (base and plate joints, legs at mid-stroke, top
//! and side view) and a map of the inverse condition number over a slice of
//! its workspace.

use super::svg::{Mark, Plot, Series};
use crate::design::conditioning::inverse_condition_at;
use crate::platform::Platform;
use crate::workspace::line::{IntervalSet, LineOptions};
use crate::workspace::set::{frames, set_on_line};
use crate::workspace::{OrientationSet, WorkspaceError};
use nalgebra::Vector3;

/// The plate's height above the base at which the legs are at mid-stroke
/// (`(Lmin + Lmax)/2` for leg 1, plate centred above the base, no rotation;
/// bisection on the height, the leg length growing with it).
pub fn mid_stroke_height(p: &Platform) -> f64 {
    let l = p.limits();
    let target = 0.5 * (l.l_min + l.l_max);
    let (b, q) = (p.base_joints()[0], p.plate_joints()[0]);
    let len = |z: f64| (Vector3::new(0.0, 0.0, z) + q - b).norm();
    let (mut lo, mut hi) = (0.0, 2.0 * l.l_max + b.norm() + q.norm());
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if len(m) < target {
            lo = m;
        } else {
            hi = m;
        }
    }
    0.5 * (lo + hi)
}

/// The joint layout of `p` at mid-stroke projected by `proj` (top: `(x,
/// y)`, side: `(x, z)`): the base hexagon with the legs drawn out and back
/// from each base joint, and the plate hexagon.
pub fn layout_series(
    p: &Platform,
    name: &str,
    colour: usize,
    proj: fn(&Vector3<f64>) -> (f64, f64),
) -> [Series; 2] {
    let z = mid_stroke_height(p);
    let b = p.base_joints();
    let q: Vec<Vector3<f64>> = p
        .plate_joints()
        .iter()
        .map(|v| v + Vector3::new(0.0, 0.0, z))
        .collect();
    let mut legs = Vec::new();
    for i in 0..6 {
        legs.push(proj(&b[i]));
        legs.push(proj(&q[i]));
        legs.push(proj(&b[i]));
        legs.push(proj(&b[(i + 1) % 6]));
    }
    let mut plate: Vec<(f64, f64)> = q.iter().map(proj).collect();
    plate.push(proj(&q[0]));
    [
        Series::new(format!("{name}: base and legs"), legs)
            .with_mark(Mark::LinePoints)
            .with_colour(colour),
        Series::new(format!("{name}: plate"), plate)
            .with_mark(Mark::LinePoints)
            .with_colour(colour + 2),
    ]
}

/// The top (`x`–`y`) and side (`x`–`z`) views of the joint layouts of
/// `designs` (name, platform) at mid-stroke.
pub fn layout_plots(designs: &[(&str, &Platform)], unit: &str) -> [Plot; 2] {
    let mut top = Plot::new(
        "Joint layout, top view (legs at mid-stroke)",
        format!("x ({unit})"),
        format!("y ({unit})"),
    );
    let mut side = Plot::new(
        "Joint layout, side view (legs at mid-stroke)",
        format!("x ({unit})"),
        format!("z ({unit})"),
    );
    top.equal_aspect = true;
    side.equal_aspect = true;
    for (k, (name, p)) in designs.iter().enumerate() {
        for s in layout_series(p, name, k, |v| (v.x, v.y)) {
            top = top.with(s);
        }
        for s in layout_series(p, name, k, |v| (v.x, v.z)) {
            side = side.with(s);
        }
    }
    [top, side]
}

/// One point of the conditioning map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapPoint {
    pub x: f64,
    pub y: f64,
    /// The smallest inverse condition number over the orientation set.
    pub inverse_condition: f64,
    /// The point is counted in the volume (it lies in the workspace of the
    /// problem's line options, i.e. with `min_inverse_condition` in the
    /// well-conditioned workspace).
    pub counted: bool,
}

/// The inverse condition number (as `ik` reports it: rotational columns
/// scaled by the plate radius; the smallest over the orientation set) on a
/// `grid × grid` lattice of the horizontal slice `z` of the workspace of
/// `p`, over the square `[c − half, c + half]²` about `(cx, cy)`; only the
/// points of the workspace of the leg and joint constraints, each marked
/// whether it is counted by `counted` (the line options of the volume: with
/// a conditioning bound, whether it lies in the well-conditioned workspace
/// as the certified line search finds it).
pub fn condition_map(
    p: &Platform,
    set: &OrientationSet,
    (cx, cy, z): (f64, f64, f64),
    half: f64,
    grid: usize,
    counted: &LineOptions,
) -> Result<Vec<MapPoint>, WorkspaceError> {
    let fr = frames(p, set)?;
    let line = LineOptions {
        min_inverse_condition: 0.0,
        ..*counted
    };
    let mut out = Vec::new();
    let mut ints = IntervalSet::empty();
    let mut kept = IntervalSet::empty();
    let h = 2.0 * half / (grid - 1) as f64;
    for i in 0..grid {
        let x = cx - half + h * i as f64;
        let o = Vector3::new(x, cy - half, z);
        set_on_line(
            &fr,
            set.mode,
            &o,
            &Vector3::y(),
            0.0,
            2.0 * half,
            &line,
            &mut ints,
        );
        set_on_line(
            &fr,
            set.mode,
            &o,
            &Vector3::y(),
            0.0,
            2.0 * half,
            counted,
            &mut kept,
        );
        for j in 0..grid {
            let t = h * j as f64;
            if ints.iter().any(|(a, b)| a.t <= t && t <= b.t) {
                let q = o + Vector3::y() * t;
                out.push(MapPoint {
                    x,
                    y: q.y,
                    inverse_condition: inverse_condition_at(p, set, &q),
                    counted: kept.iter().any(|(a, b)| a.t <= t && t <= b.t),
                });
            }
        }
    }
    Ok(out)
}

/// The map as a plot: the points in three classes relative to `bound`
/// (below it, up to twice it, above).
pub fn condition_plot(title: &str, map: &[MapPoint], bound: f64, unit: &str) -> Plot {
    let mut plot = Plot::new(title, format!("x ({unit})"), format!("y ({unit})"));
    plot.equal_aspect = true;
    let class = |lo: f64, hi: f64| -> Vec<(f64, f64)> {
        map.iter()
            .filter(|m| m.inverse_condition >= lo && m.inverse_condition < hi)
            .map(|m| (m.x, m.y))
            .collect()
    };
    let classes = [
        (format!("1/κ < {bound}"), f64::NEG_INFINITY, bound, 3),
        (
            format!("{bound} ≤ 1/κ < {}", 2.0 * bound),
            bound,
            2.0 * bound,
            1,
        ),
        (
            format!("1/κ ≥ {}", 2.0 * bound),
            2.0 * bound,
            f64::INFINITY,
            2,
        ),
    ];
    for (name, lo, hi, colour) in classes {
        plot = plot.with(
            Series::new(name, class(lo, hi))
                .with_mark(Mark::Points)
                .with_colour(colour),
        );
    }
    plot
}
