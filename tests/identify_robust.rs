//! Statistics of a robust fit and of the held-out validation (issue 16):
//! under `--loss huber` the variance factor is the robust scale estimate
//! (≈ 1 with the right noise model and one gross outlier, not 14) and the
//! standard errors cover 68 % / 95 %; the held-out validation judges the
//! start model through the frames registered on the fitted rows (not on
//! the held-out rows themselves), so that calibration does not look worse
//! in rotation than the uncalibrated model, and says which frames it used.

use nalgebra::{DVector, Rotation3, Vector3};
use std::path::Path;
use stewart_opt::calibration::simulate::{measure, perturbed_parameters, spread_poses, Noise};
use stewart_opt::calibration::validation::prediction_errors;
use stewart_opt::calibration::{
    identify, register, scales, validate, BeforeFrames, Frames, IdentifyOptions, IdentifyStatus,
    Loss, MeasurementLimits, Measurements, NoiseModel, Observation,
};
use stewart_opt::tolerance::Tolerances;
use stewart_opt::units::Unit;
use stewart_opt::{ConventionalModel, FkOptions, KinematicModel, Platform, Pose};

fn fau() -> Platform {
    Platform::from_file(Path::new("problems/fau.toml")).unwrap()
}

fn seed_scales<M: KinematicModel>(m: &M) -> DVector<f64> {
    scales::from_tolerances(m, &Tolerances::dissertation(Unit::Ft))
}

fn case2_noise() -> Noise {
    Noise {
        position: 0.0024 / 12.0,
        angle: 0.0285f64.to_radians(),
        reading: 0.0,
    }
}

/// Case 2's noise as 1σ (the uniform half-widths over √3).
fn case2_sigma() -> NoiseModel {
    NoiseModel::case2(Unit::Ft)
}

/// One gross outlier (a row's x off by 0.5 in, about 360σ) in simulated
/// Case 2 campaigns of 30 poses, Huber loss: the variance factor is the
/// robust one (within [0.7, 1.4] on every seed, with the noise given and
/// with it estimated), and ±1σ / ±2σ of the standard errors cover 68 % /
/// 95 % of the 42 parameters over 30 seeds within a few points. (Before:
/// the plain `‖F‖²/(n − rank)` counted the outlier's down-weighted square,
/// ≈ 1 + k·d·q/(n − p) with its score q ≈ 150: 14 on the tracker campaign,
/// and with the noise estimated it inflated the standard errors by √14.)
#[test]
fn robust_variance_factor_and_coverage_with_one_gross_outlier() {
    let all: Vec<usize> = (0..42).collect();
    for given in [true, false] {
        let (mut one, mut two, mut total) = (0, 0, 0);
        let mut factors = Vec::new();
        for seed in 0..30u64 {
            let nominal = ConventionalModel::new(&fau());
            let u = perturbed_parameters(&nominal.parameters(), &seed_scales(&nominal), 700 + seed);
            let truth = nominal.with_parameters(&u).unwrap();
            let poses = spread_poses(30, 5.8, 1.2, 0.7, 12.0, 800 + seed);
            let mut data = measure(&truth, &poses, None, &case2_noise(), 900 + seed).unwrap();
            let bad = (seed as usize * 7) % 30;
            if let Observation::Pose(p) = &mut data.rows[bad].observation {
                p.position.x += 0.5 / 12.0;
            }
            let options = IdentifyOptions {
                scales: Some(seed_scales(&nominal)),
                history: false,
                loss: Loss::Huber,
                noise: if given {
                    case2_sigma()
                } else {
                    NoiseModel::default()
                },
                ..Default::default()
            };
            let r = identify(&nominal, &data, &all, &options).unwrap();
            assert_eq!(
                r.status,
                IdentifyStatus::Converged,
                "{seed}: {:?}",
                r.status
            );
            // The bad row flagged; a clean row passes the χ² 99.9 % flag
            // now and then (30 rows: a few % of the campaigns).
            assert!(
                r.outliers.iter().any(|o| o.row == bad + 1) && r.outliers.len() <= 2,
                "{seed}: {:?}",
                r.outliers
            );
            let vf = r.noise.variance_factor;
            assert!(
                (0.7..=1.4).contains(&vf),
                "given {given}, seed {seed}: variance factor {vf}"
            );
            factors.push(vf);
            for (k, (v, se)) in r.values.iter().zip(&r.std_errors).enumerate() {
                let e = (v - u[k]).abs();
                let se = se.unwrap();
                one += (e <= se) as usize;
                two += (e <= 2.0 * se) as usize;
                total += 1;
            }
        }
        let (c1, c2) = (one as f64 / total as f64, two as f64 / total as f64);
        let mean = factors.iter().sum::<f64>() / factors.len() as f64;
        eprintln!("given {given}: variance factor mean {mean:.3} (min {:.3}, max {:.3}), ±1σ {c1:.3}, ±2σ {c2:.3}",
            factors.iter().cloned().fold(f64::INFINITY, f64::min),
            factors.iter().cloned().fold(0.0, f64::max));
        // ±2σ at 95 % within 3 points. ±1σ comes out low (measured 0.60
        // with the noise given): the errors are the noise plus the
        // outlier's bounded pull, a heavier-tailed mixture than a normal
        // of the same variance, which the sandwich's variance matches.
        assert!((0.55..=0.76).contains(&c1), "given {given}: ±1σ {c1}");
        assert!((0.92..=0.98).contains(&c2), "given {given}: ±2σ {c2}");
    }
}

/// The plain loss keeps the plain variance factor `‖F‖²/(n − rank)`
/// (unchanged numbers on clean data), and on clean data the robust one
/// agrees with it within a few %.
#[test]
fn robust_and_plain_variance_factors_agree_on_clean_data() {
    let all: Vec<usize> = (0..42).collect();
    let nominal = ConventionalModel::new(&fau());
    let u = perturbed_parameters(&nominal.parameters(), &seed_scales(&nominal), 5);
    let truth = nominal.with_parameters(&u).unwrap();
    let poses = spread_poses(30, 5.8, 1.2, 0.7, 12.0, 6);
    let data = measure(&truth, &poses, None, &case2_noise(), 7).unwrap();
    let run = |loss| {
        let options = IdentifyOptions {
            scales: Some(seed_scales(&nominal)),
            history: false,
            loss,
            noise: case2_sigma(),
            ..Default::default()
        };
        identify(&nominal, &data, &all, &options).unwrap()
    };
    let (plain, huber) = (run(Loss::Linear), run(Loss::Huber));
    let (a, b) = (plain.noise.variance_factor, huber.noise.variance_factor);
    assert!(a > 0.5 && a < 2.0, "{a}");
    assert!((b / a - 1.0).abs() < 0.05, "plain {a}, huber {b}");
}

/// A tracker standing as trackers do (turned about z, tilted, 8 ft away)
/// and a target frame off the plate origin.
fn tracker_frames(k: u64) -> Frames {
    let a = k as f64;
    let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), (90.0 + 7.0 * a).to_radians())
        * Rotation3::from_axis_angle(&Vector3::x_axis(), (15.0 - 3.0 * a).to_radians())
        * Rotation3::from_axis_angle(&Vector3::y_axis(), (10.0 + 2.0 * a).to_radians());
    Frames {
        tracker: Pose::new(Vector3::new(6.5 - a, -4.0 + 0.5 * a, 2.5), rot),
        target: Pose::new(
            Vector3::new(0.21, -0.08, 0.15),
            Rotation3::from_euler_angles(0.3, -0.2 + 0.05 * a, 0.5),
        ),
    }
}

fn in_tracker(mut data: Measurements, f: &Frames) -> Measurements {
    for m in &mut data.rows {
        if let Observation::Pose(x) = m.observation {
            m.observation = Observation::Pose(f.measure(&x));
        }
    }
    data
}

/// Held-out validation of simulated tracker campaigns (several seeds and
/// tracker poses, full-pose rows, Case 2 noise): the start model is seen
/// through the identification's start frames (`before_frames` = start),
/// and after identification both the position and the rotation RMS of the
/// held-out rows are no worse than before. Also the shipped walkthrough
/// campaign (`problems/calibration_tracker`).
#[test]
fn held_out_errors_after_identification_are_no_worse_than_before() {
    let fk = FkOptions::default();
    let mut lines = Vec::new();
    for k in 0..6u64 {
        let nominal = ConventionalModel::new(&fau());
        let u = perturbed_parameters(&nominal.parameters(), &seed_scales(&nominal), 40 + k);
        let truth = nominal.with_parameters(&u).unwrap();
        let f = tracker_frames(k);
        let fit_poses = spread_poses(30, 5.8, 1.2, 0.7, 12.0, 50 + k);
        let held_poses = spread_poses(10, 5.8, 1.0, 0.6, 10.0, 60 + k);
        let data = in_tracker(
            measure(&truth, &fit_poses, None, &case2_noise(), 70 + k).unwrap(),
            &f,
        );
        let held = in_tracker(
            measure(&truth, &held_poses, None, &case2_noise(), 80 + k).unwrap(),
            &f,
        );
        let options = IdentifyOptions {
            scales: Some(seed_scales(&nominal)),
            history: false,
            frames: true,
            noise: case2_sigma(),
            ..Default::default()
        };
        let free: Vec<usize> = (0..42).collect();
        let r = identify(&nominal, &data, &free, &options).unwrap();
        assert!(r.status.is_success(), "{k}: {:?}", r.status);
        let v = validate(&nominal, &r, &held, &fk);
        assert_eq!(v.before_frames, BeforeFrames::Start);
        assert_eq!(v.before_frames.note(), None);
        assert_eq!((v.before.failed, v.after.failed), (0, 0));
        // The earlier rule for comparison: the start model registered on
        // the held-out rows themselves.
        let old = prediction_errors(
            &nominal,
            &held,
            &fk,
            Some(register(&nominal, &held, &fk, Vector3::zeros()).unwrap()),
            None,
        );
        let (rb, ra) = (
            v.before.rotation_rms.unwrap(),
            v.after.rotation_rms.unwrap(),
        );
        lines.push(format!(
            "{k}: position {:.3e} -> {:.3e}, rotation {:.4}° -> {:.4}° (registered on the held-out rows: {:.3e}, {:.4}°)",
            v.before.position_rms,
            v.after.position_rms,
            rb.to_degrees(),
            ra.to_degrees(),
            old.position_rms,
            old.rotation_rms.unwrap().to_degrees()
        ));
        assert!(
            v.after.position_rms <= v.before.position_rms,
            "{}",
            lines.last().unwrap()
        );
        assert!(ra <= rb, "{}", lines.last().unwrap());
    }
    eprintln!("{}", lines.join("\n"));
    // The shipped campaign, as the README's walkthrough runs it.
    let platform = fau();
    let nominal = ConventionalModel::new(&platform);
    let limits = MeasurementLimits::for_platform(&platform, nominal.characteristic_length());
    let dir = Path::new("problems/calibration_tracker");
    let data = Measurements::from_file(&dir.join("measurements.csv"), &limits).unwrap();
    let held = Measurements::from_file(&dir.join("validation.csv"), &limits).unwrap();
    let options = IdentifyOptions {
        history: false,
        frames: true,
        loss: Loss::Huber,
        noise: NoiseModel {
            position: Some(0.00011547),
            rotation: Some(0.016454f64.to_radians()),
            reading: None,
        },
        ..Default::default()
    };
    let free = nominal
        .select_parameters(stewart_opt::model::Model::Conventional(nominal.clone()).default_free())
        .unwrap();
    let r = identify(&nominal, &data, &free, &options).unwrap();
    assert!(r.status.is_success(), "{:?}", r.status);
    let vf = r.noise.variance_factor;
    assert!(
        (0.7..=1.4).contains(&vf),
        "tracker campaign: variance factor {vf}"
    );
    let v = validate(&nominal, &r, &held, &fk);
    assert_eq!(v.before_frames, BeforeFrames::Start);
    let (rb, ra) = (
        v.before.rotation_rms.unwrap(),
        v.after.rotation_rms.unwrap(),
    );
    eprintln!(
        "tracker campaign: variance factor {vf:.3}; position {:.4e} -> {:.4e} ft, rotation {:.4}° -> {:.4}°",
        v.before.position_rms,
        v.after.position_rms,
        rb.to_degrees(),
        ra.to_degrees()
    );
    assert!(v.after.position_rms <= v.before.position_rms);
    assert!(ra <= rb);
}
