//! Forward kinematics: IK → FK round trips over the standard platform's
//! workspace, warm starts along a trajectory, agreement of the solvers, and
//! failures reported with their residual.

mod common;

use nalgebra::Vector6;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use stewart_opt::constraints::is_feasible;
use stewart_opt::model::forward::forward_kinematics;
use stewart_opt::{
    ConventionalModel, FkMethod, FkOptions, KinematicModel, ModelError, Platform, Pose,
};

fn feasible_poses(n: usize, seed: u64) -> Vec<Pose> {
    common::feasible_poses(&Platform::standard(), n, 20.0, seed)
}

#[test]
fn ten_thousand_poses_from_the_seeds_start() {
    let model = ConventionalModel::new(&Platform::standard());
    let poses = feasible_poses(10_000, 1);
    let options = FkOptions::default();
    let results: Vec<_> = poses
        .par_iter()
        .map(|pose| {
            let r = model.readings(pose).unwrap();
            (pose, forward_kinematics(&model, &r, None, &options))
        })
        .collect();
    let mut failures = 0;
    let mut worst_pos = 0f64;
    let mut worst_rot = 0f64;
    let mut max_iter = 0;
    for (pose, res) in &results {
        match res {
            Ok(s) => {
                worst_pos = worst_pos.max(s.pose.position_distance(pose));
                worst_rot = worst_rot.max(s.pose.rotation_distance(pose));
                max_iter = max_iter.max(s.iterations);
            }
            Err(_) => failures += 1,
        }
    }
    // The seed's start converges to the commanded pose for every feasible pose.
    assert_eq!(failures, 0, "failures from the seed's start");
    assert!(worst_pos < 1e-9, "worst position error {worst_pos:e}");
    assert!(worst_rot < 1e-9, "worst orientation error {worst_rot:e}");
    assert!(max_iter <= 12, "max iterations {max_iter}");
}

#[test]
fn warm_start_along_a_smooth_trajectory() {
    let model = ConventionalModel::new(&Platform::standard());
    let options = FkOptions::default();
    let mut previous: Option<Pose> = None;
    let mut total = 0;
    let mut total_cold = 0;
    let n = 500;
    for k in 0..n {
        let t = k as f64 / n as f64 * std::f64::consts::TAU;
        let pose = Pose::from_rpy(
            1.2 * t.cos(),
            1.2 * t.sin(),
            5.5 + 0.5 * (2.0 * t).sin(),
            0.15 * t.sin(),
            0.1 * t.cos(),
            0.05 * (3.0 * t).sin(),
        );
        let r = model.readings(&pose).unwrap();
        let s = forward_kinematics(&model, &r, previous.as_ref(), &options).unwrap();
        assert!(s.pose.position_distance(&pose) < 1e-9);
        assert!(s.pose.rotation_distance(&pose) < 1e-9);
        total += s.iterations;
        total_cold += forward_kinematics(&model, &r, None, &options)
            .unwrap()
            .iterations;
        previous = Some(s.pose);
    }
    // A warm start from the previous pose (steps of about 0.015) needs fewer
    // iterations than the seed's start: quadratic convergence from 1e-2 takes three.
    let (warm, cold) = (total as f64 / n as f64, total_cold as f64 / n as f64);
    assert!(
        warm <= 3.05 && warm < cold,
        "mean iterations warm {warm}, cold {cold}"
    );
}

#[test]
fn argmin_and_seed_methods_agree_with_the_fast_solver() {
    let model = ConventionalModel::new(&Platform::standard());
    for pose in feasible_poses(200, 7) {
        let r = model.readings(&pose).unwrap();
        let fast = forward_kinematics(&model, &r, None, &FkOptions::default()).unwrap();
        for method in [
            FkMethod::GaussNewton,
            FkMethod::LevenbergMarquardt,
            FkMethod::SeedFiniteDifference,
        ] {
            let opts = FkOptions {
                method,
                ..FkOptions::default()
            };
            let s = forward_kinematics(&model, &r, None, &opts)
                .unwrap_or_else(|e| panic!("{method:?}: {e}"));
            assert!(s.pose.position_distance(&fast.pose) < 1e-9, "{method:?}");
            assert!(s.pose.rotation_distance(&fast.pose) < 1e-9, "{method:?}");
            assert_eq!(s.method, method);
        }
    }
}

#[test]
fn unreachable_readings_are_an_error_with_residual() {
    let model = ConventionalModel::new(&Platform::standard());
    // Leg 1 far longer than the others can ever be with rigid plates.
    let r = Vector6::new(40.0, 5.0, 5.0, 5.0, 5.0, 5.0);
    for method in [
        FkMethod::Newton,
        FkMethod::GaussNewton,
        FkMethod::LevenbergMarquardt,
        FkMethod::SeedFiniteDifference,
    ] {
        let opts = FkOptions {
            method,
            ..FkOptions::default()
        };
        match forward_kinematics(&model, &r, None, &opts) {
            Err(ModelError::NotConverged { residual, .. }) => {
                assert!(residual > 1e-3, "{method:?}: {residual}")
            }
            Err(ModelError::Singular { .. }) => {}
            other => panic!("{method:?}: expected a failure, got {other:?}"),
        }
    }
}

#[test]
fn non_finite_readings_are_rejected() {
    let model = ConventionalModel::new(&Platform::standard());
    let r = Vector6::new(f64::NAN, 5.0, 5.0, 5.0, 5.0, 5.0);
    assert!(matches!(
        forward_kinematics(&model, &r, None, &FkOptions::default()),
        Err(ModelError::BadInput(_))
    ));
}

#[test]
fn offsets_shift_readings() {
    let platform = Platform::standard();
    let mut model = ConventionalModel::new(&platform);
    model.offsets = [0.01, -0.02, 0.0, 0.03, 0.0, -0.01];
    let pose = Pose::from_rpy_deg(0.2, -0.3, 5.5, 3.0, 2.0, -1.0);
    let r = model.readings(&pose).unwrap();
    let lengths = model.leg_lengths(&pose);
    for i in 0..6 {
        assert!((r[i] + model.offsets[i] - lengths[i]).abs() < 1e-14);
    }
    let s = model.forward(&r, None, &FkOptions::default()).unwrap();
    assert!(s.pose.position_distance(&pose) < 1e-9);
}

/// Beyond the ±20° of the main test: the seed's start finds the commanded
/// pose for every feasible pose with angles up to ±60°. With angles up to
/// ±90° a few poses lie near the rotation singularity of Fichter (roll ±90°
/// about Z, where the condition number diverges); there two assembly modes
/// approach each other and Newton may land on the neighbouring one. Such a
/// pose still reproduces the readings, and it is always close to singular.
#[test]
fn assembly_mode_near_the_rotation_singularity() {
    let platform = Platform::standard();
    let model = ConventionalModel::new(&platform);
    let scale = platform.plate_radius();
    for (deg, seed) in [(60.0f64, 21u64), (90.0, 22)] {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mut n, mut other) = (0, 0);
        while n < 20_000 {
            let pose = common::random_pose(&mut rng, 3.0, (3.0, 8.0), deg);
            if !is_feasible(&platform, &pose) {
                continue;
            }
            n += 1;
            let r = model.readings(&pose).unwrap();
            let s = forward_kinematics(&model, &r, None, &FkOptions::default()).expect("converges");
            if s.pose.position_distance(&pose) > 1e-9 || s.pose.rotation_distance(&pose) > 1e-9 {
                other += 1;
                let (roll, _, _) = pose.rpy();
                let cond = stewart_opt::model::condition_number(
                    &model.readings_jacobian(&pose).unwrap(),
                    scale,
                );
                assert!(
                    roll.to_degrees().abs() > 80.0 && cond > 30.0,
                    "other mode away from the singularity: {pose:?}"
                );
                assert!((model.readings(&s.pose).unwrap() - r).amax() < 1e-11);
            }
        }
        if deg <= 60.0 {
            assert_eq!(other, 0, "±{deg}°");
        } else {
            assert!(other < 200, "±{deg}°: {other} of {n}");
        }
    }
}
