//! Calibration (issue 10) on the FAU platform (`problems/fau.toml`, feet):
//! the seed's Case 2 (42 conventional parameters from 28 noisy poses, pose
//! residual), all 132 accurate-model parameters from 40 poses with Tikhonov
//! regularisation, the seed's Case 4 (42 parameters of the accurate model
//! from 8 poses; the seed quotes 10–11 h of CPU a Jacobian iteration), and
//! the analytic identification Jacobian against the seed's perturbation
//! method (eq. 5.11, two forward kinematics solutions a column) in the same
//! run.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::DVector;
use std::hint::black_box;
use std::path::Path;
use stewart_opt::calibration::simulate::{measure, perturbed_parameters, spread_poses, Noise};
use stewart_opt::calibration::{
    identification_jacobian, identify, scales, IdentifyOptions, Regularisation, ResidualKind,
};
use stewart_opt::model::accurate::AccurateModel;
use stewart_opt::model::check::perturbation_pose_error_jacobian;
use stewart_opt::tolerance::Tolerances;
use stewart_opt::units::Unit;
use stewart_opt::{ConventionalModel, FkOptions, KinematicModel, Platform};

fn fau() -> Platform {
    Platform::from_file(Path::new("problems/fau.toml")).unwrap()
}

fn case4() -> (AccurateModel, AccurateModel, Vec<usize>, DVector<f64>) {
    let nominal = AccurateModel::new(&fau());
    let free = nominal
        .select_parameters("leg*.a0,leg*.d0,leg*.theta0,leg*.px,leg*.py,leg*.pz,leg*.off")
        .unwrap();
    let s = scales::from_tolerances(&nominal, &Tolerances::dissertation(Unit::Ft));
    let mut half = DVector::zeros(132);
    for &k in &free {
        half[k] = s[k];
    }
    let truth = nominal
        .with_parameters(&perturbed_parameters(&nominal.parameters(), &half, 4))
        .unwrap();
    (nominal, truth, free, s)
}

fn bench(c: &mut Criterion) {
    let platform = fau();
    let fk = FkOptions::default();

    // Case 2: 42 conventional parameters, 28 poses, theodolite noise.
    let nominal = ConventionalModel::new(&platform);
    let s = scales::from_tolerances(&nominal, &Tolerances::dissertation(Unit::Ft));
    let truth = nominal
        .with_parameters(&perturbed_parameters(&nominal.parameters(), &s, 2))
        .unwrap();
    let noise = Noise {
        position: 0.0024 / 12.0,
        angle: 0.0285f64.to_radians(),
        reading: 0.0,
    };
    let data = measure(
        &truth,
        &spread_poses(28, 5.8, 1.2, 0.7, 12.0, 5),
        None,
        &noise,
        6,
    )
    .unwrap();
    let all: Vec<usize> = (0..42).collect();
    let options = IdentifyOptions {
        scales: Some(s.clone()),
        history: false,
        ..Default::default()
    };
    assert!(identify(&nominal, &data, &all, &options)
        .unwrap()
        .status
        .is_success());
    c.bench_function(
        "identify/case2_conventional_42_of_28_poses_pose_residual",
        |b| b.iter(|| black_box(identify(&nominal, &data, &all, &options).unwrap())),
    );
    let inverse = IdentifyOptions {
        residual: ResidualKind::Inverse,
        ..options.clone()
    };
    c.bench_function(
        "identify/case2_conventional_42_of_28_poses_inverse_residual",
        |b| b.iter(|| black_box(identify(&nominal, &data, &all, &inverse).unwrap())),
    );

    // 132 parameters, 40 poses, Tikhonov toward nominal.
    let an = AccurateModel::new(&platform);
    let sa = scales::from_tolerances(&an, &Tolerances::dissertation(Unit::Ft));
    let at = an
        .with_parameters(&perturbed_parameters(&an.parameters(), &sa, 21))
        .unwrap();
    let data132 = measure(
        &at,
        &spread_poses(40, 5.8, 1.2, 0.7, 12.0, 4),
        None,
        &Noise::default(),
        0,
    )
    .unwrap();
    let free132: Vec<usize> = (0..132).collect();
    let opt132 = IdentifyOptions {
        scales: Some(sa.clone()),
        regularisation: Regularisation::Tikhonov { weight: 1e-6 },
        history: false,
        ..Default::default()
    };
    assert!(identify(&an, &data132, &free132, &opt132)
        .unwrap()
        .status
        .is_success());
    let mut g = c.benchmark_group("identify_132");
    g.sample_size(10);
    g.bench_function("accurate_132_of_40_poses_tikhonov", |b| {
        b.iter(|| black_box(identify(&an, &data132, &free132, &opt132).unwrap()))
    });
    g.finish();

    // Case 4: 42 of the accurate model from 8 poses.
    let (n4, t4, free4, s4) = case4();
    let data4 = measure(
        &t4,
        &spread_poses(8, 5.8, 1.2, 0.7, 12.0, 12),
        None,
        &Noise::default(),
        0,
    )
    .unwrap();
    let opt4 = IdentifyOptions {
        scales: Some(s4.clone()),
        history: false,
        ..Default::default()
    };
    assert!(identify(&n4, &data4, &free4, &opt4)
        .unwrap()
        .status
        .is_success());
    c.bench_function("identify/case4_accurate_42_of_8_poses_full_solve", |b| {
        b.iter(|| black_box(identify(&n4, &data4, &free4, &opt4).unwrap()))
    });
    // One iteration's identification Jacobian (8 FK solves + the implicit Jacobian).
    let l = n4.characteristic_length();
    c.bench_function("jacobian/case4_analytic_identification_jacobian", |b| {
        b.iter(|| {
            black_box(
                identification_jacobian(&n4, &data4, &free4, &s4, ResidualKind::Pose, l, &fk)
                    .unwrap(),
            )
        })
    });
    // The seed's perturbation method for the same Jacobian (eq. 5.11): per
    // pose one FK solve and two more a column (central differences).
    let sf: Vec<f64> = free4.iter().map(|&k| s4[k]).collect();
    let xs: Vec<_> = data4
        .rows
        .iter()
        .map(|m| {
            (
                n4.forward(&m.readings, m.pose(), &fk).unwrap().pose,
                m.readings,
            )
        })
        .collect();
    c.bench_function(
        "jacobian/case4_perturbation_identification_jacobian_eq_5_11",
        |b| {
            b.iter(|| {
                for (x, d) in &xs {
                    black_box(
                        perturbation_pose_error_jacobian(&n4, x, d, &free4, &sf, 1e-3, &fk)
                            .unwrap(),
                    );
                }
            })
        },
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
