//! The z extent of the workspace: lowest and highest feasible heights.

use super::line::{IntervalSet, LegFrame, LineOptions};
use super::orientation::SetMode;
use super::set::set_on_line;
use nalgebra::Vector3;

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
