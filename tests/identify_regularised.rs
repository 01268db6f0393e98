//! The noise-aware regularisation of rank-deficient sets (issue 16 item 6):
//! all 132 parameters of the accurate model under the GCV-weighted
//! Tikhonov prior predict held-out poses no worse than the 42-parameter
//! (conventional-equivalent) fit, over several seeds of simulated
//! campaigns (truth: the accurate model perturbed within its tolerances;
//! Case 2 tracker noise); the old fixed weight (1e-6) did worse.

use std::path::Path;
use stewart_opt::calibration::simulate::{measure, perturbed_parameters, spread_poses, Noise};
use stewart_opt::calibration::{identify, scales, IdentifyOptions, Regularisation};
use stewart_opt::model::accurate::AccurateModel;
use stewart_opt::tolerance::Tolerances;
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
    for seed in [3u64, 8, 13, 21] {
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
            eg <= 1.05 * e42,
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

/// The noise-aware TSVD cutoff (the default of `--regularise tsvd`): all
/// 132 parameters converge with it and predict held-out poses well, where
/// the old default (the fixed relative cutoff 1e-6, which keeps directions
/// far below the noise) failed.
#[test]
fn noise_aware_tsvd_132_works_where_the_fixed_cutoff_failed() {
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
    for seed in [5u64, 17] {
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
        let rf = fit(&all, Regularisation::TruncatedSvd { tolerance: 1e-6 });
        let (e42, et) = (
            held_out(&r42.model, &truth, seed),
            held_out(&rt.model, &truth, seed),
        );
        let ef = held_out(&rf.model, &truth, seed);
        eprintln!(
            "seed {seed}: 42 {e42:.3e}, 132 tsvd noise-aware {et:.3e} ({} passes, {} iterations, rank {}, status {}), 132 tsvd 1e-6 {ef:.3e} (status {}) ft",
            rt.noise.passes,
            rt.iterations,
            rt.rank,
            rt.status.name(),
            rf.status.name()
        );
        // Where the fixed cutoff fails (forward kinematics of the fitted
        // model does not converge, or the fit is far off), the noise-aware
        // one converges and predicts within 2× of the 42-parameter fit
        // (measured: 1.5× on seed 5; TSVD does not reach the Tikhonov
        // prior's accuracy here, see the report of issue 16).
        assert!(
            !rf.status.is_success() || ef > 10.0 * e42,
            "seed {seed}: the fixed cutoff now works: {ef:e}"
        );
        assert!(
            et <= 2.0 * e42,
            "seed {seed}: 132 (tsvd) {et:e} vs 42 {e42:e}"
        );
        let e0 = held_out(&nominal, &truth, seed);
        assert!(et < 0.02 * e0, "seed {seed}: {et:e} vs nominal {e0:e}");
    }
}
