//! One simulated measurement campaign (seeded noise on the actual platform's
//! poses) and the pose errors of a driven platform.

#[allow(unused_imports)]
use super::*;
use crate::calibration::simulate;

fn draw(r: &mut ChaCha8Rng, h: f64, kind: NoiseKind) -> f64 {
    if h <= 0.0 {
        return 0.0;
    }
    match kind {
        NoiseKind::Uniform => r.random_range(-h..=h),
        NoiseKind::Gaussian => h / 3f64.sqrt() * crate::sampling::standard_normal(r),
    }
}

/// Simulated measurements of `actual` at `poses`: exact readings, measured
/// poses with noise (module docs), from `seed`: [`simulate::measure_with`]
/// with the study's noise shape on the study's stream of `seed`.
pub fn campaign<M: KinematicModel + ?Sized>(
    actual: &M,
    poses: &[Pose],
    noise: &StudyNoise,
    seed: u64,
) -> Result<Measurements, CalibrationError> {
    let mut r = crate::sampling::draw_rng(seed, 0x0c4a_3a19);
    let half_widths = simulate::Noise {
        position: noise.position,
        angle: noise.angle,
        reading: 0.0,
    };
    Ok(simulate::measure_with(
        actual,
        poses,
        None,
        &half_widths,
        |h| draw(&mut r, h, noise.kind),
    )?)
}

/// `|a − b|` over the length and offset parameters.
pub fn length_error_norm(kinds: &[ParameterKind], a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    kinds
        .iter()
        .enumerate()
        .filter(|(_, k)| **k != ParameterKind::Angle)
        .map(|(i, _)| (a[i] - b[i]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Pose error `[position, rotation°]` of the actual platform driven by
/// `driver`'s readings at `target`; `None` if a kinematic solve failed.
pub(super) fn drive<A: KinematicModel + ?Sized, D: KinematicModel + ?Sized>(
    actual: &A,
    driver: &D,
    target: &Pose,
    fk: &FkOptions,
) -> Option<[f64; 2]> {
    let r: Vector6<f64> = driver.readings(target).ok()?;
    let reached = actual.forward(&r, Some(target), fk).ok()?.pose;
    let e = [
        target.position_distance(&reached),
        target.rotation_distance(&reached).to_degrees(),
    ];
    e.iter().all(|v| v.is_finite()).then_some(e)
}

/// Max, median and max rotation of the errors that exist.
pub fn summarise(errors: &[Option<[f64; 2]>]) -> ErrorSummary {
    let ok: Vec<[f64; 2]> = errors.iter().flatten().copied().collect();
    let mut pos: Vec<f64> = ok.iter().map(|e| e[0]).collect();
    pos.sort_by(f64::total_cmp);
    let median = if pos.is_empty() {
        0.0
    } else if pos.len() % 2 == 1 {
        pos[pos.len() / 2]
    } else {
        0.5 * (pos[pos.len() / 2 - 1] + pos[pos.len() / 2])
    };
    ErrorSummary {
        position_max: pos.last().copied().unwrap_or(0.0),
        position_median: median,
        rotation_max_deg: ok.iter().map(|e| e[1]).fold(0.0, f64::max),
        failed: errors.len() - ok.len(),
    }
}

pub(super) fn pose_row(p: &Pose) -> [f64; 6] {
    let (r, pi, y) = p.rpy();
    [
        p.position.x,
        p.position.y,
        p.position.z,
        r.to_degrees(),
        pi.to_degrees(),
        y.to_degrees(),
    ]
}
