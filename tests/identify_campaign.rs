//! Identification on simulated tracker campaigns (issue 16): tracker frames
//! anywhere (full-pose and position-only rows), the closed-form
//! registration, the gauge warning, per-channel noise weights, coverage of
//! the standard errors over 30 seeds, outliers and robust losses.

use nalgebra::{DVector, Rotation3, Vector3};
use std::path::Path;
use stewart_opt::calibration::simulate::{measure, perturbed_parameters, spread_poses, Noise};
use stewart_opt::calibration::{
    identify, register, scales, Frames, IdentifyOptions, IdentifyStatus, Loss, Measurements,
    NoiseModel, Observation,
};
use stewart_opt::tolerance::Tolerances;
use stewart_opt::units::Unit;
use stewart_opt::{ConventionalModel, FkOptions, KinematicModel, Platform, Pose};

fn fau() -> Platform {
    Platform::from_file(Path::new("problems/fau.toml")).unwrap()
}

fn poses(n: usize, seed: u64) -> Vec<Pose> {
    spread_poses(n, 5.8, 1.2, 0.7, 12.0, seed)
}

fn seed_scales<M: KinematicModel>(m: &M) -> DVector<f64> {
    scales::from_tolerances(m, &Tolerances::dissertation(Unit::Ft))
}

fn case(seed: u64) -> (ConventionalModel, ConventionalModel) {
    let nominal = ConventionalModel::new(&fau());
    let u = perturbed_parameters(&nominal.parameters(), &seed_scales(&nominal), seed);
    let truth = nominal.with_parameters(&u).unwrap();
    (nominal, truth)
}

/// A tracker standing as trackers do: turned 90° about z plus 15° about x
/// and 10° about y, 8 ft away; a target frame off the plate origin.
fn tracker_frames() -> Frames {
    let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), 90f64.to_radians())
        * Rotation3::from_axis_angle(&Vector3::x_axis(), 15f64.to_radians())
        * Rotation3::from_axis_angle(&Vector3::y_axis(), 10f64.to_radians());
    Frames {
        tracker: Pose::new(Vector3::new(6.5, -4.0, 2.5), rot),
        target: Pose::new(
            Vector3::new(0.21, -0.08, 0.15),
            Rotation3::from_euler_angles(0.3, -0.2, 0.5),
        ),
    }
}

/// Rows of `data` seen by a tracker with `frames` (full poses, or the
/// target point `G·(q + R·t)` of position-only rows).
fn in_tracker(data: &Measurements, frames: &Frames) -> Measurements {
    let mut out = data.clone();
    for m in &mut out.rows {
        m.observation = match m.observation {
            Observation::Pose(x) => Observation::Pose(frames.measure(&x)),
            Observation::Position(c) => {
                Observation::Position(frames.tracker.position + frames.tracker.rotation * c)
            }
        };
    }
    out
}

/// RMS position error of `model` through `frames` predicting the tracker's
/// readings of the true platform at fresh poses.
fn prediction_error(
    model: &ConventionalModel,
    frames: &Frames,
    truth: &ConventionalModel,
    true_frames: &Frames,
) -> f64 {
    let fk = FkOptions::default();
    let mut s = 0.0;
    let test = poses(12, 999);
    for p in &test {
        let d = truth.readings(p).unwrap();
        let x = model.forward(&d, Some(p), &fk).unwrap().pose;
        let y = frames.measure(&x);
        let yt = true_frames.measure(p);
        s += (y.position - yt.position).norm_squared();
    }
    (s / test.len() as f64).sqrt()
}

#[test]
fn registration_recovers_a_tracker_frame_anywhere_in_closed_form() {
    let (_, truth) = case(1);
    let f = tracker_frames();
    let data = measure(&truth, &poses(10, 3), None, &Noise::default(), 0).unwrap();
    let r = register(
        &truth,
        &in_tracker(&data, &f),
        &FkOptions::default(),
        Vector3::zeros(),
    )
    .unwrap();
    assert!((r.tracker.position - f.tracker.position).norm() < 1e-9);
    assert!(r.tracker.rotation_distance(&f.tracker) < 1e-10);
    assert!((r.target.position - f.target.position).norm() < 1e-9);
    assert!(r.target.rotation_distance(&f.target) < 1e-10);
    // Position-only rows: the tracker frame and the target point.
    let t = Vector3::new(0.31, -0.12, 0.05);
    let data = measure(&truth, &poses(10, 3), Some(t), &Noise::default(), 0).unwrap();
    let r = register(
        &truth,
        &in_tracker(&data, &f),
        &FkOptions::default(),
        Vector3::zeros(),
    )
    .unwrap();
    assert!((r.tracker.position - f.tracker.position).norm() < 1e-9);
    assert!(r.tracker.rotation_distance(&f.tracker) < 1e-10);
    assert!(
        (r.target.position - t).norm() < 1e-9,
        "{:?}",
        r.target.position
    );
}

#[test]
fn frames_from_any_tracker_pose_full_pose_rows() {
    let (nominal, truth) = case(2);
    let f = tracker_frames();
    let data = in_tracker(
        &measure(&truth, &poses(16, 5), None, &Noise::default(), 0).unwrap(),
        &f,
    );
    let all: Vec<usize> = (0..42).collect();
    let options = IdentifyOptions {
        scales: Some(seed_scales(&nominal)),
        frames: true,
        ..Default::default()
    };
    let r = identify(&nominal, &data, &all, &options).unwrap();
    assert_eq!(r.status, IdentifyStatus::Converged, "{:?}", r.status);
    assert_eq!(r.gauge_fixed.len(), 12, "{:?}", r.gauge_fixed);
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    assert!(r.residual_rms_after < 1e-9, "{}", r.residual_rms_after);
    let frames = r.frames.unwrap();
    let e = prediction_error(&r.model, &frames, &truth, &f);
    assert!(e < 1e-8, "prediction error {e:e} ft");
    // Every frame unknown has a standard error.
    let k = r.names.iter().position(|n| n == "tracker.rx").unwrap();
    assert!(r.std_errors[k].is_some());
}

#[test]
fn frames_from_any_tracker_pose_position_only_rows() {
    let (nominal, truth) = case(3);
    let f = tracker_frames();
    let t = Vector3::new(0.31, -0.12, 0.05);
    let data = in_tracker(
        &measure(&truth, &poses(24, 7), Some(t), &Noise::default(), 0).unwrap(),
        &f,
    );
    let all: Vec<usize> = (0..42).collect();
    let options = IdentifyOptions {
        scales: Some(seed_scales(&nominal)),
        frames: true,
        ..Default::default()
    };
    let r = identify(&nominal, &data, &all, &options).unwrap();
    assert_eq!(r.status, IdentifyStatus::Converged, "{:?}", r.status);
    // 42 joints + target point + tracker frame, less the 12 gauge directions.
    assert_eq!(r.gauge_fixed.len(), 12, "{:?}", r.gauge_fixed);
    assert_eq!(r.names.len(), 42 + 3 + 6 - 12);
    assert!(r.residual_rms_after < 1e-9, "{}", r.residual_rms_after);
    let frames = r.frames.unwrap();
    // The predicted target point at fresh poses.
    let fk = FkOptions::default();
    for p in poses(6, 77) {
        let d = truth.readings(&p).unwrap();
        let x = r.model.forward(&d, Some(&p), &fk).unwrap().pose;
        let y = frames.tracker.position
            + frames.tracker.rotation * (x.position + x.rotation * frames.target.position);
        let yt = f.tracker.position + f.tracker.rotation * (p.position + p.rotation * t);
        assert!((y - yt).norm() < 1e-8, "{:e}", (y - yt).norm());
    }
}

#[test]
fn a_free_set_holding_more_than_the_gauge_is_warned_about() {
    let (nominal, truth) = case(4);
    let f = tracker_frames();
    let data = in_tracker(
        &measure(&truth, &poses(16, 5), None, &Noise::default(), 0).unwrap(),
        &f,
    );
    // The old README advice: hold three base and three plate joints (18).
    let free = nominal
        .select_parameters("*,-b1*,-b2*,-b3*,-p1*,-p2*,-p3*")
        .unwrap();
    let options = IdentifyOptions {
        scales: Some(seed_scales(&nominal)),
        frames: true,
        ..Default::default()
    };
    let r = identify(&nominal, &data, &free, &options).unwrap();
    assert_eq!(r.warnings.len(), 1, "{:?}", r.warnings);
    assert!(
        r.warnings[0].contains("6 identifiable direction") && r.warnings[0].contains("b1x"),
        "{}",
        r.warnings[0]
    );
}

fn case2_noise() -> Noise {
    Noise {
        position: 0.0024 / 12.0,
        angle: 0.0285f64.to_radians(),
        reading: 0.0,
    }
}

/// Fractions of |error| ≤ σ and ≤ 2σ over every parameter of 30 seeds.
fn coverage(noise: Noise, given: bool) -> (f64, f64) {
    let all: Vec<usize> = (0..42).collect();
    let (mut one, mut two, mut total) = (0, 0, 0);
    for seed in 0..30u64 {
        let (nominal, truth) = case(100 + seed);
        let data = measure(&truth, &poses(20, 200 + seed), None, &noise, 300 + seed).unwrap();
        let s3 = 3f64.sqrt();
        let options = IdentifyOptions {
            scales: Some(seed_scales(&nominal)),
            history: false,
            noise: if given {
                NoiseModel {
                    position: Some(noise.position / s3),
                    rotation: Some(noise.angle / s3),
                    reading: None,
                }
            } else {
                NoiseModel::default()
            },
            ..Default::default()
        };
        let r = identify(&nominal, &data, &all, &options).unwrap();
        assert_eq!(r.status, IdentifyStatus::Converged, "{:?}", r.status);
        let u = truth.parameters();
        for (k, (v, se)) in r.values.iter().zip(&r.std_errors).enumerate() {
            let e = (v - u[k]).abs();
            let se = se.unwrap();
            one += (e <= se) as usize;
            two += (e <= 2.0 * se) as usize;
            total += 1;
        }
    }
    (one as f64 / total as f64, two as f64 / total as f64)
}

#[test]
fn standard_errors_cover_68_and_95_percent_on_case2_noise() {
    for given in [true, false] {
        let (c1, c2) = coverage(case2_noise(), given);
        assert!((0.62..=0.74).contains(&c1), "given {given}: ±1σ {c1}");
        assert!((0.92..=0.98).contains(&c2), "given {given}: ±2σ {c2}");
    }
}

#[test]
fn standard_errors_cover_68_and_95_percent_with_position_dominated_noise() {
    let noise = Noise {
        position: 10.0 * 0.0024 / 12.0,
        angle: 0.1 * 0.0285f64.to_radians(),
        reading: 0.0,
    };
    for given in [true, false] {
        let (c1, c2) = coverage(noise, given);
        assert!((0.62..=0.74).contains(&c1), "given {given}: ±1σ {c1}");
        assert!((0.92..=0.98).contains(&c2), "given {given}: ±2σ {c2}");
    }
}

#[test]
fn the_noise_weighted_case2_fit_is_no_worse_than_the_seed_unweighted_one() {
    let all: Vec<usize> = (0..42).collect();
    let (mut weighted, mut unweighted) = (0.0, 0.0);
    for seed in 0..8u64 {
        let (nominal, truth) = case(400 + seed);
        let data = measure(
            &truth,
            &poses(28, 500 + seed),
            None,
            &case2_noise(),
            600 + seed,
        )
        .unwrap();
        let run = |noise: NoiseModel| {
            let options = IdentifyOptions {
                scales: Some(seed_scales(&nominal)),
                history: false,
                noise,
                ..Default::default()
            };
            let r = identify(&nominal, &data, &all, &options).unwrap();
            (r.model.parameters() - truth.parameters()).norm()
        };
        weighted += run(NoiseModel::default());
        // The seed's least squares: δx = (δp, δr) unweighted (1 ft per rad).
        unweighted += run(NoiseModel {
            position: Some(1.0),
            rotation: Some(1.0),
            reading: None,
        });
    }
    assert!(weighted <= unweighted, "{weighted} > {unweighted}");
}

#[test]
fn one_bad_pose_is_flagged_and_a_robust_loss_limits_its_cost() {
    let all: Vec<usize> = (0..42).collect();
    let (nominal, truth) = case(7);
    let clean = measure(&truth, &poses(28, 8), None, &case2_noise(), 9).unwrap();
    let mut bad = clean.clone();
    for (i, m) in bad.rows.iter_mut().enumerate() {
        m.line = i + 2;
    }
    if let Observation::Pose(p) = &mut bad.rows[4].observation {
        p.position.x += 0.5 / 12.0; // 0.5 in
    }
    let run = |data: &Measurements, loss: Loss| {
        let options = IdentifyOptions {
            scales: Some(seed_scales(&nominal)),
            history: false,
            loss,
            ..Default::default()
        };
        identify(&nominal, data, &all, &options).unwrap()
    };
    let err = |r: &stewart_opt::calibration::Identification<ConventionalModel>| {
        (r.model.parameters() - truth.parameters()).norm()
    };
    let e_clean = err(&run(&clean, Loss::Linear));
    let plain = run(&bad, Loss::Linear);
    assert!(
        plain.outliers.iter().any(|o| o.row == 5 && o.line == 6),
        "{:?}",
        plain.outliers
    );
    assert_eq!(plain.residuals.len(), 28);
    for loss in [Loss::Huber, Loss::Cauchy, Loss::SoftL1] {
        let r = run(&bad, loss);
        assert!(r.status.is_success(), "{loss:?} {:?}", r.status);
        assert_eq!(r.outliers.len(), 1, "{loss:?} {:?}", r.outliers);
        assert_eq!(r.outliers[0].row, 5);
        let e = err(&r);
        assert!(e < 1.5 * e_clean, "{loss:?}: {e:e} vs clean {e_clean:e}");
    }
}
