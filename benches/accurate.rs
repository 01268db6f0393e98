//! The accurate model (issue 4) on the FAU platform with every parameter
//! perturbed within the seed's tolerances (section 4.2): general leg inverse
//! kinematics, readings with the implicit-differentiation Jacobian, and
//! general forward kinematics by Newton with that Jacobian from the seed's
//! start (eq. 4.2) and from the conventional prediction (`default_start`, used by `forward` without a start), against the seed's nested perturbation procedure
//! (section 4.1.1: finite-difference gradient from 36 perturbed general
//! inverse solutions an iteration) and argmin-based solvers in the same run.

mod common;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::{DVector, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::path::Path;
use stewart_opt::model::accurate::{
    AccurateModel, LEG_PARAMETERS, LEG_PARAMETER_IS_ANGLE, PARAMETERS,
};
use stewart_opt::model::forward::forward_kinematics;
use stewart_opt::{ConventionalModel, FkMethod, FkOptions, KinematicModel, Platform, Pose};

fn poses(platform: &Platform) -> Vec<Pose> {
    common::feasible_poses(platform, 1.5, (5.75, 1.25))
}

/// Deviations uniform within the seed's tolerances (inches converted to ft):
/// base D-H lengths 0.24 in (a0) and 0.12 in (d0), base angles 1°, joint
/// lengths 0.004 in, joint angles 0.1°, plate joints 0.012 in, offsets 0.024 in.
fn deviations(seed: u64) -> DVector<f64> {
    let inch = 1.0 / 12.0;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    DVector::from_fn(PARAMETERS, |i, _| {
        let k = i % LEG_PARAMETERS;
        let half = match k {
            0 => 0.24 * inch,
            1 => 0.12 * inch,
            2 | 3 => 1f64.to_radians(),
            18..=20 => 0.012 * inch,
            21 => 0.024 * inch,
            _ if LEG_PARAMETER_IS_ANGLE[k] => 0.1f64.to_radians(),
            _ => 0.004 * inch,
        };
        rng.random_range(-half..half)
    })
}

fn bench(c: &mut Criterion) {
    let platform =
        Platform::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/fau.toml"))
            .unwrap();
    let model = AccurateModel::new(&platform)
        .with_deviations(&deviations(1))
        .unwrap();
    let conventional = ConventionalModel::new(&platform);
    let ps = poses(&platform);
    let readings: Vec<Vector6<f64>> = ps.iter().map(|p| model.readings(p).unwrap()).collect();

    let mut i = 0usize;
    c.bench_function("accurate/ik-general", |b| {
        b.iter(|| {
            i = (i + 1) % ps.len();
            black_box(model.readings(black_box(&ps[i])).unwrap())
        })
    });
    let mut i = 0usize;
    c.bench_function("accurate/readings-and-implicit-jacobian", |b| {
        b.iter(|| {
            i = (i + 1) % ps.len();
            black_box(model.readings_and_jacobian(black_box(&ps[i])).unwrap())
        })
    });

    let mut g = c.benchmark_group("accurate/fk-seed-start");
    for (name, method) in [
        ("newton-implicit-jacobian", FkMethod::Newton),
        ("argmin-gauss-newton", FkMethod::GaussNewton),
        ("levenberg-marquardt", FkMethod::LevenbergMarquardt),
        ("seed-nested-perturbation", FkMethod::SeedFiniteDifference),
    ] {
        let opts = FkOptions {
            method,
            ..FkOptions::default()
        };
        let mut i = 0usize;
        g.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| {
                i = (i + 1) % readings.len();
                let start = model.seed_start(&readings[i]);
                black_box(
                    forward_kinematics(&model, black_box(&readings[i]), Some(&start), &opts)
                        .unwrap(),
                )
            })
        });
    }
    let opts = FkOptions::default();
    let mut i = 0usize;
    g.bench_function(
        BenchmarkId::from_parameter("newton-implicit-jacobian-predicted-start"),
        |b| {
            b.iter(|| {
                i = (i + 1) % readings.len();
                black_box(model.forward(black_box(&readings[i]), None, &opts).unwrap())
            })
        },
    );
    let mut i = 0usize;
    g.bench_function(BenchmarkId::from_parameter("conventional-newton"), |b| {
        b.iter(|| {
            i = (i + 1) % readings.len();
            black_box(
                forward_kinematics(&conventional, black_box(&readings[i]), None, &opts).unwrap(),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
