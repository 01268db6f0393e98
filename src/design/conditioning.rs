//! The conditioning sample of a design and the inverse condition number of
//! the manipulator Jacobian on it (the optional `sample_inverse_condition`
//! constraint of the design problem; `min_inverse_condition` is the
//! workspace-side bound, applied inside the volume by
//! [`crate::workspace::conditioning`]): a fixed-size set of poses that moves smoothly with
//! the design, so the constraint is a smooth, quadrature-free function of the
//! design variables (differentiated by central differences in
//! `evaluation.rs`).

use crate::model::{condition_number, ConventionalModel, KinematicModel};
use crate::platform::Platform;
use crate::pose::Pose;
use crate::workspace::line::{IntervalSet, LineOptions};
use crate::workspace::set::{frames, set_on_line};
use nalgebra::Vector3;

/// Poses of the conditioning sample: for each orientation of the set, the
/// ray centre and the points half-way from it to the first boundary along
/// the 6 axis and 8 diagonal directions (the centre itself where a ray
/// starts outside the workspace), so the sample has a fixed size (15 per
/// orientation) and moves smoothly with the design.
pub const CONDITION_SAMPLE: usize = 15;

/// The inverse condition number of the manipulator Jacobian (as `ik`
/// reports it: rotations scaled by the plate radius) at every pose of the
/// conditioning sample (see [`CONDITION_SAMPLE`]); 0 at a singular pose.
/// Each pose is its own constraint of the optimiser (`≥ min`), so that the
/// minimum over the sample, which has kinks, is never differentiated.
pub fn inverse_conditions(
    platform: &Platform,
    set: &crate::workspace::OrientationSet,
    centre: &Vector3<f64>,
    line: &LineOptions,
) -> Vec<f64> {
    let n = CONDITION_SAMPLE * set.rotations.len();
    let Ok(fr) = frames(platform, set) else {
        return vec![0.0; n];
    };
    let model = ConventionalModel::new(platform);
    let scale = platform.plate_radius();
    let t_max = 4.0 * platform.limits().l_max;
    let mut dirs: Vec<Vector3<f64>> = Vec::new();
    for k in 0..3 {
        for s in [-1.0, 1.0] {
            let mut v = Vector3::zeros();
            v[k] = s;
            dirs.push(v);
        }
    }
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                dirs.push(Vector3::new(sx, sy, sz).normalize());
            }
        }
    }
    let mut set_k = IntervalSet::empty();
    let mut points = vec![*centre];
    for u in &dirs {
        set_on_line(&fr, set.mode, centre, u, 0.0, t_max, line, &mut set_k);
        if set_k.is_empty() || set_k.get(0).0.t > 1e-12 {
            points.push(*centre);
        } else {
            points.push(centre + u * (0.5 * set_k.get(0).1.t));
        }
    }
    let mut out = Vec::with_capacity(n);
    for r in &set.rotations {
        for q in &points {
            out.push(inverse_condition(&model, scale, &Pose::new(*q, *r)));
        }
    }
    out
}

/// The inverse condition number at `pose` (rotational columns scaled by
/// `scale`, the plate radius); 0 at a singular pose.
fn inverse_condition(model: &ConventionalModel, scale: f64, pose: &Pose) -> f64 {
    match model.readings_jacobian(pose) {
        Ok(j) => {
            let c = condition_number(&j, scale);
            if c.is_finite() {
                1.0 / c
            } else {
                0.0
            }
        }
        Err(_) => 0.0,
    }
}

/// The smallest inverse condition number over the orientations of `set` at
/// the position `q` (as `ik` reports it; 0 at a singular pose).
pub fn inverse_condition_at(
    platform: &Platform,
    set: &crate::workspace::OrientationSet,
    q: &Vector3<f64>,
) -> f64 {
    let model = ConventionalModel::new(platform);
    let scale = platform.plate_radius();
    set.rotations
        .iter()
        .map(|r| inverse_condition(&model, scale, &Pose::new(*q, *r)))
        .fold(f64::INFINITY, f64::min)
}

/// The smallest inverse condition number over the conditioning sample.
pub fn min_inverse_condition(
    platform: &Platform,
    set: &crate::workspace::OrientationSet,
    centre: &Vector3<f64>,
    line: &LineOptions,
) -> f64 {
    inverse_conditions(platform, set, centre, line)
        .into_iter()
        .fold(f64::INFINITY, f64::min)
}
