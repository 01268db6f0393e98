//! Simulated calibration campaigns (section 5.3): measurements of a "true"
//! model at chosen poses, with optional uniform measurement noise, from a
//! seeded random number generator.

use super::measurements::{Measurement, Measurements, Observation};
use crate::model::{KinematicModel, ModelError};
use crate::pose::Pose;
use nalgebra::{DVector, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;

/// Uniform measurement noise half-widths (the seed's Case 2: ±0.0024 in
/// and ±0.0285°; Case 3 one tenth of that).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Noise {
    /// Position half-width (length unit).
    pub position: f64,
    /// Orientation half-width per axis (radians), applied as a small
    /// rotation `exp([ε]×)` after the true rotation.
    pub angle: f64,
    /// Reading half-width (length unit).
    pub reading: f64,
}

/// `n` poses spread over a box around `(0, 0, z)`: positions uniform in
/// `±radius` (x, y) and `±height` (z), angles uniform in `±angle_deg`.
pub fn spread_poses(
    n: usize,
    z: f64,
    radius: f64,
    height: f64,
    angle_deg: f64,
    seed: u64,
) -> Vec<Pose> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut u = |h: f64| {
        if h > 0.0 {
            rng.random_range(-h..=h)
        } else {
            0.0
        }
    };
    (0..n)
        .map(|_| {
            let (x, y, dz) = (u(radius), u(radius), u(height));
            let (a, b, c) = (u(angle_deg), u(angle_deg), u(angle_deg));
            Pose::from_rpy_deg(x, y, z + dz, a, b, c)
        })
        .collect()
}

/// Measurements of `truth` at `poses`: the true readings by inverse
/// kinematics, and the poses (or, with `target = Some(t)`, the target point
/// `q + R·t`) with uniform noise drawn from `seed`.
pub fn measure<M: KinematicModel + ?Sized>(
    truth: &M,
    poses: &[Pose],
    target: Option<Vector3<f64>>,
    noise: &Noise,
    seed: u64,
) -> Result<Measurements, ModelError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    measure_with(truth, poses, target, noise, |h| rng.random_range(-h..=h))
}

/// The one simulation of a measurement campaign, with the noise drawn by
/// `draw(h)` (one value of half-width `h`; called only for `h > 0`, so a
/// zero half-width draws nothing and does not shift the stream of the
/// others): per pose, in this order, six reading noises (added to the true
/// readings), three position noises `δq`, and for a pose observation three
/// angle noises `ε`; the observed pose is `(q + δq, R·exp([ε]×))`, the
/// observed target point `q + R·t + δq`. Rows are numbered from 1 (their
/// "line"), the file is `<simulated>`. [`measure`] draws uniform noise from
/// a seed; the study's campaign ([`super::study::campaign`]) its uniform or
/// Gaussian noise from its own stream.
pub fn measure_with<M: KinematicModel + ?Sized>(
    truth: &M,
    poses: &[Pose],
    target: Option<Vector3<f64>>,
    noise: &Noise,
    mut draw: impl FnMut(f64) -> f64,
) -> Result<Measurements, ModelError> {
    let mut u = |h: f64| if h > 0.0 { draw(h) } else { 0.0 };
    let mut rows = Vec::with_capacity(poses.len());
    for (k, pose) in poses.iter().enumerate() {
        let mut readings = truth.readings(pose)?;
        for i in 0..6 {
            readings[i] += u(noise.reading);
        }
        let dq = Vector3::new(u(noise.position), u(noise.position), u(noise.position));
        let observation = match target {
            Some(t) => Observation::Position(pose.position + pose.rotation * t + dq),
            None => {
                let e = Vector3::new(u(noise.angle), u(noise.angle), u(noise.angle));
                let r = pose.rotation.matrix() * crate::pose::exp_so3(&e);
                Observation::Pose(Pose::new(
                    pose.position + dq,
                    nalgebra::Rotation3::from_matrix_unchecked(r),
                ))
            }
        };
        rows.push(Measurement {
            line: k + 1,
            observation,
            readings,
        });
    }
    Ok(Measurements {
        file: PathBuf::from("<simulated>"),
        rows,
    })
}

/// `nominal + δ` with `δ_k` uniform in `±half_widths[k]`, drawn from `seed`
/// (the seed's "actual" parameters of section 5.3).
pub fn perturbed_parameters(
    nominal: &DVector<f64>,
    half_widths: &DVector<f64>,
    seed: u64,
) -> DVector<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    DVector::from_fn(nominal.len(), |k, _| {
        let h = half_widths[k];
        nominal[k]
            + if h > 0.0 {
                rng.random_range(-h..=h)
            } else {
                0.0
            }
    })
}
