//! The centre search: a central feasible point from which the rays of the
//! volume quadrature are cast.

use super::line::{IntervalSet, LegFrame, LineOptions};
use super::orientation::SetMode;
use super::set::{set_bounding_box, set_on_line};
use nalgebra::Vector3;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::platform::Platform;
    use crate::workspace::{frames, OrientationSet};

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
