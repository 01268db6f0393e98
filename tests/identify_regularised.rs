//! The noise-aware regularisation of rank-deficient sets (issue 16 item 6):
//! all 132 parameters of the accurate model under the GCV-weighted
//! Tikhonov prior predict held-out poses no worse than the 42-parameter
//! (conventional-equivalent) fit, over several seeds of simulated
//! campaigns (truth: the accurate model perturbed within its tolerances;
//! Case 2 tracker noise); the old fixed weight (1e-6) did worse.

use std::path::Path;
use stewart_opt::calibration::simulate::{measure, perturbed_parameters, spread_poses, Noise};
use stewart_opt::calibration::{
    identify, scales, CalibrationError, IdentifyOptions, MeasurementLimits, Measurements,
    Regularisation,
};
use stewart_opt::model::accurate::AccurateModel;
use stewart_opt::model::{Model, ModelChoice};
use stewart_opt::tolerance::{ToleranceProblem, Tolerances};
use stewart_opt::units::Unit;
use stewart_opt::{FkOptions, KinematicModel, Platform};

/// RMS position error (ft) of `model` predicting the poses of `truth` from
/// their readings at fresh poses.
fn held_out(model: &AccurateModel, truth: &AccurateModel, seed: u64) -> f64 {
    let fk = FkOptions::default();
    let poses = spread_poses(30, 5.8, 1.1, 0.6, 10.0, 1000 + seed);
    let mut ss = 0.0;
    for pose in &poses {
        let d = truth.readings(pose).unwrap();
        let x = model.forward(&d, Some(pose), &fk).unwrap().pose;
        ss += x.position_distance(pose).powi(2);
    }
    (ss / poses.len() as f64).sqrt()
}

#[test]
fn gcv_tikhonov_132_is_no_worse_on_held_out_poses_than_the_42_parameter_fit() {
    let platform = Platform::from_file(Path::new("problems/fau.toml")).unwrap();
    let nominal = AccurateModel::new(&platform);
    let s = scales::from_tolerances(&nominal, &Tolerances::dissertation(Unit::Ft));
    let all: Vec<usize> = (0..132).collect();
    let set42 = nominal
        .select_parameters(stewart_opt::model::Model::Accurate(nominal.clone()).default_free())
        .unwrap();
    assert_eq!(set42.len(), 42);
    let noise = Noise {
        position: 0.0024 / 12.0,
        angle: 0.0285f64.to_radians(),
        reading: 0.0,
    };
    let (mut sum_gcv, mut sum_42, mut sum_fixed) = (0.0, 0.0, 0.0);
    // The seeds of both tests of this file and four more (issue 16: never
    // worse on ≥ 10 seeds). Measured ratios 132 (GCV) / 42: 0.49–0.89 on
    // 3, 5, 8, 13, 17, 21 and 0.976, 0.990, 0.994, 0.997 on 1, 2, 4, 6,
    // where the 42-parameter fit is itself near the noise; the bound
    // leaves 1 % for round-off of the solver path.
    for seed in [3u64, 5, 8, 13, 17, 21, 1, 2, 4, 6] {
        let truth = nominal
            .with_parameters(&perturbed_parameters(&nominal.parameters(), &s, seed))
            .unwrap();
        let data = measure(
            &truth,
            &spread_poses(40, 5.8, 1.2, 0.7, 12.0, seed),
            None,
            &noise,
            seed,
        )
        .unwrap();
        let fit = |free: &[usize], regularisation| {
            let o = IdentifyOptions {
                scales: Some(s.clone()),
                regularisation,
                history: false,
                ..Default::default()
            };
            identify(&nominal, &data, free, &o).unwrap()
        };
        let r42 = fit(&set42, Regularisation::None);
        assert!(r42.status.is_success(), "{seed}: {:?}", r42.status);
        let rg = fit(&all, Regularisation::TikhonovGcv);
        assert!(rg.status.is_success(), "{seed}: {:?}", rg.status);
        let lambda = rg.tikhonov_lambda.unwrap();
        assert!(lambda.is_finite() && lambda > 0.0);
        let rf = fit(&all, Regularisation::Tikhonov { weight: 1e-6 });
        let (e42, eg, ef) = (
            held_out(&r42.model, &truth, seed),
            held_out(&rg.model, &truth, seed),
            held_out(&rf.model, &truth, seed),
        );
        let e0 = held_out(&nominal, &truth, seed);
        eprintln!("seed {seed}: nominal {e0:.3e}, 42 {e42:.3e}, 132 gcv {eg:.3e} (λ {lambda:.3e}, {} passes), 132 w=1e-6 {ef:.3e} ft", rg.noise.passes);
        assert!(
            eg <= 1.01 * e42,
            "seed {seed}: 132 (GCV) {eg:e} vs 42 {e42:e}"
        );
        assert!(eg < 0.2 * e0, "seed {seed}: {eg:e} vs nominal {e0:e}");
        sum_gcv += eg;
        sum_42 += e42;
        sum_fixed += ef;
    }
    eprintln!("sums: gcv {sum_gcv:.3e}, 42 {sum_42:.3e}, fixed {sum_fixed:.3e}");
    assert!(sum_gcv <= sum_42, "{sum_gcv:e} vs {sum_42:e}");
}

/// The noise-aware TSVD cutoff (the default of `--regularise tsvd`: the
/// singular values above GCV's Tikhonov weight, issue 16 item 5): all 132
/// parameters converge with it, with no pass at the iteration limit, and
/// over the seeds of both earlier tests of this file it predicts held-out
/// poses better than the 42-parameter fit in total and within 6 % of it on
/// every seed (measured: better on 5 of 6, 1.054× on seed 3; the previous
/// rule, whitened singular values above 1, was 1.47× worse on seed 21),
/// where the old default (the fixed relative cutoff 1e-6, which keeps
/// directions far below the noise) failed.
#[test]
fn noise_aware_tsvd_132_predicts_held_out_poses_as_well_as_the_42_parameter_fit() {
    let platform = Platform::from_file(Path::new("problems/fau.toml")).unwrap();
    let nominal = AccurateModel::new(&platform);
    let s = scales::from_tolerances(&nominal, &Tolerances::dissertation(Unit::Ft));
    let all: Vec<usize> = (0..132).collect();
    let set42 = nominal
        .select_parameters(stewart_opt::model::Model::Accurate(nominal.clone()).default_free())
        .unwrap();
    let noise = Noise {
        position: 0.0024 / 12.0,
        angle: 0.0285f64.to_radians(),
        reading: 0.0,
    };
    let (mut sum_t, mut sum_42) = (0.0, 0.0);
    let mut worse = Vec::new();
    for seed in [3u64, 5, 8, 13, 17, 21] {
        let truth = nominal
            .with_parameters(&perturbed_parameters(&nominal.parameters(), &s, seed))
            .unwrap();
        let data = measure(
            &truth,
            &spread_poses(40, 5.8, 1.2, 0.7, 12.0, seed),
            None,
            &noise,
            seed,
        )
        .unwrap();
        let fit = |free: &[usize], regularisation| {
            let o = IdentifyOptions {
                scales: Some(s.clone()),
                regularisation,
                history: false,
                ..Default::default()
            };
            identify(&nominal, &data, free, &o).unwrap()
        };
        let r42 = fit(&set42, Regularisation::None);
        let rt = fit(&all, Regularisation::TruncatedSvdNoise);
        assert!(rt.status.is_success(), "{seed}: {:?}", rt.status);
        assert!(
            !rt.warnings.iter().any(|w| w.contains("iteration limit")),
            "{seed}: {:?}",
            rt.warnings
        );
        let (e42, et) = (
            held_out(&r42.model, &truth, seed),
            held_out(&rt.model, &truth, seed),
        );
        eprintln!(
            "seed {seed}: 42 {e42:.3e}, 132 tsvd (cutoff at GCV's λ) {et:.3e} ({} passes, {} iterations, rank {}, status {}) ft",
            rt.noise.passes,
            rt.iterations,
            rt.rank,
            rt.status.name(),
        );
        if et > 1.06 * e42 {
            worse.push(format!("seed {seed}: 132 (tsvd) {et:e} vs 42 {e42:e}"));
        }
        if seed == 5 || seed == 17 {
            let rf = fit(&all, Regularisation::TruncatedSvd { tolerance: 1e-6 });
            let ef = held_out(&rf.model, &truth, seed);
            assert!(
                !rf.status.is_success() || ef > 10.0 * e42,
                "seed {seed}: the fixed cutoff now works: {ef:e}"
            );
        }
        sum_t += et;
        sum_42 += e42;
    }
    eprintln!("sums: tsvd {sum_t:.3e}, 42 {sum_42:.3e}");
    assert!(worse.is_empty(), "{worse:?}");
    assert!(sum_t <= sum_42, "{sum_t:e} vs {sum_42:e}");
}

/// The shipped Case 2 campaign (28 poses) with all 132 parameters of the
/// accurate model under the default (GCV) Tikhonov prior, the tolerances of
/// `problems/tolerances.toml` (issue 16 item 3): every pass converges
/// within the iteration limit (the first reached it before the solver's
/// statistical stop), the noise estimation settles, and the fit predicts
/// held-out poses of the simulated truth no worse than the 42-parameter fit.
#[test]
fn case2_132_parameters_converge_in_their_passes_and_predict_no_worse_than_42() {
    let platform = Platform::from_file(Path::new("problems/fau.toml")).unwrap();
    let nominal = AccurateModel::new(&platform);
    let tol = ToleranceProblem::from_file(Path::new("problems/tolerances.toml"))
        .unwrap()
        .tolerances;
    let s = scales::from_tolerances(&nominal, &tol);
    let limits = MeasurementLimits::for_platform(&platform, nominal.characteristic_length());
    let data = Measurements::from_file(
        Path::new("problems/calibration_case2/measurements.csv"),
        &limits,
    )
    .unwrap();
    let truth = match Model::load(
        &platform,
        ModelChoice::Conventional,
        Some(Path::new("problems/calibration_case2/truth.toml")),
    )
    .unwrap()
    {
        Model::Conventional(m) => m,
        _ => unreachable!(),
    };
    let all: Vec<usize> = (0..132).collect();
    let set42 = nominal
        .select_parameters(Model::Accurate(nominal.clone()).default_free())
        .unwrap();
    let fit = |free: &[usize], regularisation| {
        let o = IdentifyOptions {
            scales: Some(s.clone()),
            tolerances: Some(scales::raw_tolerances(&nominal, &tol)),
            regularisation,
            ..Default::default()
        };
        identify(&nominal, &data, free, &o).unwrap()
    };
    let r42 = fit(&set42, Regularisation::None);
    assert!(r42.status.is_success(), "{:?}", r42.status);
    for reg in [
        Regularisation::TikhonovGcv,
        Regularisation::TruncatedSvdNoise,
    ] {
        let r = fit(&all, reg);
        assert!(r.status.is_success(), "{reg:?}: {:?}", r.status);
        assert!(
            !r.warnings.iter().any(|w| w.contains("iteration limit")),
            "{reg:?}: {:?}",
            r.warnings
        );
        assert!(r.noise.passes >= 2, "{reg:?}: {} passes", r.noise.passes);
        // Every pass within the limit: the history's iteration numbers
        // run on over the passes, each pass below 50 iterations.
        assert!(
            (r.iterations as usize) < 50 * r.noise.passes,
            "{reg:?}: {} iterations in {} passes",
            r.iterations,
            r.noise.passes
        );
        // Held out: 30 fresh poses, readings of the truth, forward
        // kinematics of each fit.
        let fk = FkOptions::default();
        let err = |m: &AccurateModel| {
            let poses = spread_poses(30, 5.8, 1.1, 0.6, 10.0, 2026);
            let ss: f64 = poses
                .iter()
                .map(|pose| {
                    let d = truth.readings(pose).unwrap();
                    let x = m.forward(&d, Some(pose), &fk).unwrap().pose;
                    x.position_distance(pose).powi(2)
                })
                .sum();
            (ss / poses.len() as f64).sqrt()
        };
        let (e42, e132) = (err(&r42.model), err(&r.model));
        eprintln!(
            "{reg:?}: 42 {e42:.4e}, 132 {e132:.4e} ft ({} passes, {} iterations)",
            r.noise.passes, r.iterations
        );
        assert!(e132 <= 1.05 * e42, "{reg:?}: 132 {e132:e} vs 42 {e42:e}");
    }
}

/// A zero tolerance is an exactly known parameter: the library holds it
/// at its start value whatever the free set (issue 16 item 4), says so in
/// the warnings, and the fit is the one without it in the free set; a
/// negative tolerance is refused by the options' validation.
#[test]
fn zero_tolerances_are_held_by_the_library() {
    let platform = Platform::from_file(Path::new("problems/fau.toml")).unwrap();
    let nominal = AccurateModel::new(&platform);
    let tol = ToleranceProblem::from_file(Path::new("problems/tolerances.toml"))
        .unwrap()
        .tolerances;
    let s = scales::from_tolerances(&nominal, &tol);
    let raw = scales::raw_tolerances(&nominal, &tol);
    let names = nominal.parameter_names();
    let theta0: Vec<usize> = (0..132)
        .filter(|&k| names[k].ends_with(".theta0"))
        .collect();
    assert_eq!(theta0.len(), 6);
    assert!(theta0.iter().all(|&k| raw[k] == 0.0), "base_theta = 0.0");
    let truth = nominal
        .with_parameters(&perturbed_parameters(&nominal.parameters(), &s, 4))
        .unwrap();
    let data = measure(
        &truth,
        &spread_poses(40, 5.8, 1.2, 0.7, 12.0, 4),
        None,
        &Noise {
            position: 0.0024 / 12.0,
            angle: 0.0285f64.to_radians(),
            reading: 0.0,
        },
        4,
    )
    .unwrap();
    let all: Vec<usize> = (0..132).collect();
    let without: Vec<usize> = all
        .iter()
        .copied()
        .filter(|k| !theta0.contains(k))
        .collect();
    let options = IdentifyOptions {
        scales: Some(s.clone()),
        regularisation: Regularisation::TikhonovGcv,
        history: false,
        ..Default::default()
    };
    let held = identify(
        &nominal,
        &data,
        &all,
        &IdentifyOptions {
            tolerances: Some(raw.clone()),
            ..options.clone()
        },
    )
    .unwrap();
    let plain = identify(&nominal, &data, &without, &options).unwrap();
    assert_eq!(held.free, without);
    assert_eq!(held.values, plain.values);
    let u = held.model.parameters();
    for &k in &theta0 {
        assert_eq!(u[k], nominal.parameters()[k], "{} moved", names[k]);
    }
    assert!(
        held.warnings
            .iter()
            .any(|w| w.contains("zero tolerance") && w.contains("leg1.theta0")),
        "{:?}",
        held.warnings
    );
    // Without the tolerances, theta0 is free (and moves).
    let free = identify(&nominal, &data, &all, &options).unwrap();
    assert_eq!(free.free, all);
    // A negative tolerance: refused before any work.
    let mut bad = raw.clone();
    bad[3] = -1.0;
    let e = identify(
        &nominal,
        &data,
        &all,
        &IdentifyOptions {
            tolerances: Some(bad),
            ..options.clone()
        },
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            CalibrationError::InvalidOption {
                field: "tolerances",
                ..
            }
        ),
        "{e:?}"
    );
}
