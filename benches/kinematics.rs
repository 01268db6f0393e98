//! Conventional kinematics of the standard platform: IK, FK from the seed's
//! start (eq. 4.2), FK from a warm start along a trajectory, and baselines
//! (argmin Gauss–Newton, Levenberg–Marquardt, the seed's finite-difference
//! procedure) in the same run.

mod common;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::Vector6;
use std::hint::black_box;
use stewart_opt::model::forward::forward_kinematics;
use stewart_opt::{ConventionalModel, FkMethod, FkOptions, KinematicModel, Platform, Pose};

fn poses(platform: &Platform) -> Vec<Pose> {
    common::feasible_poses(platform, 2.0, (5.5, 1.5))
}

fn trajectory(n: usize) -> Vec<Pose> {
    (0..n)
        .map(|k| {
            let t = k as f64 / n as f64 * std::f64::consts::TAU;
            Pose::from_rpy(
                1.2 * t.cos(),
                1.2 * t.sin(),
                5.5 + 0.5 * (2.0 * t).sin(),
                0.15 * t.sin(),
                0.1 * t.cos(),
                0.05 * (3.0 * t).sin(),
            )
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let platform = Platform::standard();
    let model = ConventionalModel::new(&platform);
    let ps = poses(&platform);
    let readings: Vec<Vector6<f64>> = ps.iter().map(|p| model.readings(p).unwrap()).collect();

    let mut i = 0usize;
    c.bench_function("ik/conventional", |b| {
        b.iter(|| {
            i = (i + 1) % ps.len();
            black_box(model.readings(black_box(&ps[i])).unwrap())
        })
    });

    let mut g = c.benchmark_group("fk/seed-start");
    for (name, method) in [
        ("newton", FkMethod::Newton),
        ("argmin-gauss-newton", FkMethod::GaussNewton),
        ("levenberg-marquardt", FkMethod::LevenbergMarquardt),
        ("seed-finite-difference", FkMethod::SeedFiniteDifference),
    ] {
        let opts = FkOptions {
            method,
            ..FkOptions::default()
        };
        let mut i = 0usize;
        g.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| {
                i = (i + 1) % readings.len();
                black_box(forward_kinematics(&model, black_box(&readings[i]), None, &opts).unwrap())
            })
        });
    }
    g.finish();

    let traj = trajectory(500);
    let traj_readings: Vec<Vector6<f64>> =
        traj.iter().map(|p| model.readings(p).unwrap()).collect();
    let mut g = c.benchmark_group("fk/warm-start");
    for (name, method) in [
        ("newton", FkMethod::Newton),
        ("seed-finite-difference", FkMethod::SeedFiniteDifference),
    ] {
        let opts = FkOptions {
            method,
            ..FkOptions::default()
        };
        let mut k = 0usize;
        g.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| {
                k = k % (traj.len() - 1) + 1;
                black_box(
                    forward_kinematics(
                        &model,
                        black_box(&traj_readings[k]),
                        Some(&traj[k - 1]),
                        &opts,
                    )
                    .unwrap(),
                )
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
