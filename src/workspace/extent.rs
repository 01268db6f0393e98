//! The z extent of the workspace: lowest and highest feasible heights.

use super::line::{IntervalSet, LegFrame, LineOptions};
use super::orientation::SetMode;
use super::set::set_on_line;
use nalgebra::Vector3;
use rayon::prelude::*;

/// Lowest (`lower`) or highest feasible height over vertical lines, by a
/// compass search in `(x, y)` from `start` with steps halved down to
/// `1e-12·Lmax`. The extreme point of a workspace is typically a vertex
/// where several spheres meet, which the search handles (it needs no
/// derivatives).
#[allow(clippy::too_many_arguments)]
pub(super) fn extreme_z(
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

/// The true z extent over the feasible set (issue 8), `(z_min, z_max)`: the
/// compass search of [`extreme_z`] started from the extreme boundary points
/// the rays met (`start_lo`, `start_hi`) and from the six lowest (highest)
/// vertical lines of one `grid × grid` scan of the bounding box, keeping the
/// best. The rays alone miss the lowest point when it lies between them (a
/// vertex where several spheres and cones meet, e.g. with nominal mounting);
/// the grid starts find basins the ray start is not in.
#[allow(clippy::too_many_arguments)]
pub(super) fn z_extent(
    frames: &[LegFrame],
    mode: SetMode,
    opts: &LineOptions,
    lo: &Vector3<f64>,
    hi: &Vector3<f64>,
    start_lo: [f64; 2],
    start_hi: [f64; 2],
    grid: usize,
) -> (f64, f64) {
    let height = hi.z - lo.z;
    // one row of the scan per rayon task
    let rows: Vec<Vec<(f64, f64, [f64; 2])>> = (0..grid)
        .into_par_iter()
        .map(|i| {
            let mut set = IntervalSet::empty();
            let mut out = Vec::new();
            for j in 0..grid {
                let x = lo.x + (hi.x - lo.x) * (i as f64 + 0.5) / grid as f64;
                let y = lo.y + (hi.y - lo.y) * (j as f64 + 0.5) / grid as f64;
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
                if !set.is_empty() {
                    out.push((
                        lo.z + set.get(0).0.t,
                        -(lo.z + set.get(set.len() - 1).1.t),
                        [x, y],
                    ));
                }
            }
            out
        })
        .collect();
    let mut lows: Vec<(f64, [f64; 2])> = rows.iter().flatten().map(|r| (r.0, r.2)).collect();
    let mut highs: Vec<(f64, [f64; 2])> = rows.iter().flatten().map(|r| (r.1, r.2)).collect();
    lows.sort_by(|a, b| a.0.total_cmp(&b.0));
    highs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut z_min = extreme_z(frames, mode, opts, lo, hi, start_lo, true);
    for (_, s) in lows.iter().take(6) {
        z_min = z_min.min(extreme_z(frames, mode, opts, lo, hi, *s, true));
    }
    let mut z_max = extreme_z(frames, mode, opts, lo, hi, start_hi, false);
    for (_, s) in highs.iter().take(6) {
        z_max = z_max.max(extreme_z(frames, mode, opts, lo, hi, *s, false));
    }
    (z_min, z_max)
}
