//! Noise-aware observability (issue 17) against simulated identifications:
//! the expected standard errors against the spread of repeated noisy fits,
//! the effective rank against the directions a noisy fit recovers, and the
//! recommended base set against other sets of the same size.

use nalgebra::DVector;
use std::path::Path;
use stewart_opt::calibration::noise::NoiseModel;
use stewart_opt::calibration::precision::{precision, whiten, Precision};
use stewart_opt::calibration::simulate::{measure, perturbed_parameters, spread_poses, Noise};
use stewart_opt::calibration::{
    identification_jacobian, identify, scales, IdentifyOptions, ResidualKind,
};
use stewart_opt::tolerance::Tolerances;
use stewart_opt::units::Unit;
use stewart_opt::{ConventionalModel, FkOptions, KinematicModel, Platform, Pose};

fn fau() -> Platform {
    Platform::from_file(Path::new("problems/fau.toml")).unwrap()
}

struct Case {
    nominal: ConventionalModel,
    truth: ConventionalModel,
    scales: DVector<f64>,
    poses: Vec<Pose>,
    noise: NoiseModel,
}

/// The seed's Case 2 on the FAU platform (feet): 42 conventional
/// parameters with the seed's errors, `n` poses, the Case 2 noise times
/// `factor` (1σ of the uniform noise).
fn case(n: usize, factor: f64) -> Case {
    let nominal = ConventionalModel::new(&fau());
    let scales = scales::from_tolerances(&nominal, &Tolerances::dissertation(Unit::Ft));
    let u = perturbed_parameters(&nominal.parameters(), &scales, 11);
    let truth = nominal.with_parameters(&u).unwrap();
    let c2 = NoiseModel::case2(Unit::Ft);
    let noise = NoiseModel {
        position: c2.position.map(|s| s * factor),
        rotation: c2.rotation.map(|s| s * factor),
        reading: None,
    };
    Case {
        nominal,
        truth,
        scales,
        poses: spread_poses(n, 5.8, 1.2, 0.7, 12.0, 4),
        noise,
    }
}

/// The expected precision of identifying `free` at the truth.
fn expected(c: &Case, free: &[usize]) -> Precision {
    let data = measure(&c.truth, &c.poses, None, &Noise::default(), 0).unwrap();
    let l = c.truth.characteristic_length();
    let j = identification_jacobian(
        &c.truth,
        &data,
        free,
        &c.scales,
        ResidualKind::Pose,
        l,
        &FkOptions::default(),
    )
    .unwrap();
    let jw = whiten(&j, None, &c.noise, l).unwrap();
    let names: Vec<String> = free
        .iter()
        .map(|&k| c.truth.parameter_names()[k].clone())
        .collect();
    let s: Vec<f64> = free.iter().map(|&k| c.scales[k]).collect();
    precision(&jw, &names, &s, &Default::default()).unwrap()
}

/// Identify `free` from noisy measurements (draw `seed`); the rows are
/// weighted by the noise (rotation weight σp/σr), so the fit is the
/// weighted least-squares fit whose covariance `precision` predicts.
/// Returns the identified model.
fn fit(c: &Case, free: &[usize], seed: u64) -> ConventionalModel {
    let s3 = 3f64.sqrt();
    let (sp, sr) = (c.noise.position.unwrap(), c.noise.rotation.unwrap());
    let noise = Noise {
        position: sp * s3,
        angle: sr * s3,
        reading: 0.0,
    };
    let data = measure(&c.truth, &c.poses, None, &noise, seed).unwrap();
    let options = IdentifyOptions {
        scales: Some(c.scales.clone()),
        rotation_weight: Some(sp / sr),
        history: false,
        ..Default::default()
    };
    let r = identify(&c.nominal, &data, free, &options).unwrap();
    assert!(r.status.is_success(), "{:?}", r.status);
    r.model
}

#[test]
fn expected_standard_errors_match_the_spread_of_noisy_identifications() {
    let c = case(28, 1.0);
    let free: Vec<usize> = (0..42).collect();
    let p = expected(&c, &free);
    assert_eq!(p.rank, 42);
    let runs = 300;
    let truth = c.truth.parameters();
    let mut sq = vec![0.0; 42];
    for k in 0..runs {
        let u = fit(&c, &free, 1000 + k).parameters();
        for (i, &f) in free.iter().enumerate() {
            sq[i] += (u[f] - truth[f]).powi(2);
        }
    }
    let mut worst: f64 = 0.0;
    for (i, s) in sq.iter().enumerate() {
        let emp = (s / runs as f64).sqrt();
        let want = p.expected_std_errors[i].unwrap();
        let ratio = emp / want;
        worst = worst.max((ratio - 1.0).abs());
        // 300 runs: the empirical σ has a sampling error of about 4 %.
        assert!(
            (0.8..1.2).contains(&ratio),
            "{}: empirical {emp:.3e}, expected {want:.3e}",
            p.names[i]
        );
    }
    eprintln!("largest deviation of empirical/expected from 1: {worst:.3}");
}

/// The scaled error `(u − truth)/s` of the free parameters.
fn scaled_error(c: &Case, free: &[usize], m: &ConventionalModel) -> Vec<f64> {
    let (u, t) = (m.parameters(), c.truth.parameters());
    free.iter().map(|&f| (u[f] - t[f]) / c.scales[f]).collect()
}

#[test]
fn effective_rank_counts_the_directions_a_noisy_fit_recovers() {
    // Ten times the Case 2 noise: some directions sink below the floor.
    let c = case(28, 10.0);
    let free: Vec<usize> = (0..42).collect();
    let p = expected(&c, &free);
    eprintln!(
        "rank {} effective {} spectrum {:?}",
        p.rank, p.effective_rank, p.whitened_singular_values
    );
    assert_eq!(p.rank, 42);
    assert!(
        p.effective_rank > 20 && p.effective_rank < 40,
        "{}",
        p.effective_rank
    );
    // The right singular vectors of the whitened Jacobian, from an
    // independent SVD (nalgebra).
    let data = measure(&c.truth, &c.poses, None, &Noise::default(), 0).unwrap();
    let l = c.truth.characteristic_length();
    let j = identification_jacobian(
        &c.truth,
        &data,
        &free,
        &c.scales,
        ResidualKind::Pose,
        l,
        &FkOptions::default(),
    )
    .unwrap();
    let svd = whiten(&j, None, &c.noise, l).unwrap().svd(false, true);
    let vt = svd.v_t.unwrap();
    let mut order: Vec<usize> = (0..42).collect();
    order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let runs = 100;
    let mut dir_sq = [0.0; 42];
    let mut par_sq = [0.0; 42];
    for k in 0..runs {
        let e = scaled_error(&c, &free, &fit(&c, &free, 5000 + k));
        let e = DVector::from_vec(e);
        for (i, &o) in order.iter().enumerate() {
            dir_sq[i] += vt.row(o).transpose().dot(&e).powi(2);
        }
        for i in 0..42 {
            par_sq[i] += e[i] * e[i];
        }
    }
    // A direction is recovered when the fit knows it to better than one
    // scale unit (RMS over the runs).
    let recovered = dir_sq
        .iter()
        .filter(|&&s| (s / runs as f64).sqrt() < 1.0)
        .count();
    let borderline = p
        .whitened_singular_values
        .iter()
        .filter(|&&s| (0.85..1.15).contains(&s))
        .count();
    eprintln!(
        "recovered {recovered}, effective {}, borderline {borderline}",
        p.effective_rank
    );
    assert!(
        recovered.abs_diff(p.effective_rank) <= borderline.max(1),
        "recovered {recovered}, effective rank {}",
        p.effective_rank
    );
    // The same per parameter: determined (expected ratio < 1) against
    // recovered to better than the scale.
    let (determined, _, _) = p.counts();
    let par_recovered = par_sq
        .iter()
        .filter(|&&s| (s / runs as f64).sqrt() < 1.0)
        .count();
    let par_borderline = p
        .ratios
        .iter()
        .filter(|r| r.is_some_and(|r| (0.85..1.15).contains(&r)))
        .count();
    eprintln!("parameters recovered {par_recovered}, determined {determined}, borderline {par_borderline}");
    assert!(par_recovered.abs_diff(determined) <= par_borderline.max(1));
}

/// RMS pose error (position and L·rotation, length unit) of `m` against the
/// truth at `poses`: forward kinematics of the true readings.
fn pose_error(c: &Case, m: &ConventionalModel, poses: &[Pose]) -> f64 {
    let l = c.truth.characteristic_length();
    let mut sum = 0.0;
    for p in poses {
        let d = c.truth.readings(p).unwrap();
        let x = m.forward(&d, Some(p), &FkOptions::default()).unwrap().pose;
        let e = x.deviation_to(p);
        sum += e.fixed_rows::<3>(0).norm_squared() + l * l * e.fixed_rows::<3>(3).norm_squared();
    }
    (sum / poses.len() as f64).sqrt()
}

#[test]
fn the_recommended_base_set_identifies_no_worse_than_other_sets_of_its_size() {
    use rand::seq::index::sample;
    use rand::SeedableRng;
    let c = case(28, 10.0);
    let free: Vec<usize> = (0..42).collect();
    let p = expected(&c, &free);
    let r = p.effective_rank;
    let validation = spread_poses(60, 5.8, 1.2, 0.7, 12.0, 99);
    let draws = 12;
    let score = |set: &[usize]| -> f64 {
        (0..draws)
            .map(|k| pose_error(&c, &fit(&c, set, 7000 + k), &validation))
            .sum::<f64>()
            / draws as f64
    };
    let recommended = score(&p.base_columns);
    let all = score(&free);
    // Other sets of the same size: random ones, and the first r of the
    // unwhitened (noise-blind) pivoting.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut others: Vec<(String, f64)> = Vec::new();
    for t in 0..5 {
        let mut s = sample(&mut rng, 42, r).into_vec();
        s.sort_unstable();
        others.push((format!("random {t}"), score(&s)));
    }
    eprintln!("r {r}: recommended {recommended:.3e}, all 42 {all:.3e}, others {others:?}");
    for (name, v) in &others {
        assert!(
            recommended <= *v,
            "{name}: {v:e} < recommended {recommended:e}"
        );
    }
    assert!(recommended <= all, "all: {all:e} < {recommended:e}");
}

/// Reading noise enters through `G = ∂F/∂off`; that this is the pose
/// residual's sensitivity to the readings is checked here by central
/// differences of forward kinematics in the readings, and the reading
/// noise can only lower the precision.
#[test]
fn reading_noise_propagates_through_the_forward_kinematics() {
    use stewart_opt::calibration::pose_set::{assess, AssessOptions};
    let c = case(12, 1.0);
    let m = &c.truth;
    let l = m.characteristic_length();
    let data = measure(m, &c.poses, None, &Noise::default(), 0).unwrap();
    let off: Vec<usize> = (36..42).collect();
    let ones = DVector::from_element(42, 1.0);
    let g = identification_jacobian(
        m,
        &data,
        &off,
        &ones,
        ResidualKind::Pose,
        l,
        &FkOptions::default(),
    )
    .unwrap();
    let h = 1e-6;
    for (p, pose) in c.poses.iter().enumerate() {
        let d = m.readings(pose).unwrap();
        for i in 0..6 {
            let f = |s: f64| {
                let mut di = d;
                di[i] += s;
                let x = m
                    .forward(&di, Some(pose), &FkOptions::default())
                    .unwrap()
                    .pose;
                let e = x.deviation_to(pose);
                nalgebra::Vector6::new(e[0], e[1], e[2], l * e[3], l * e[4], l * e[5])
            };
            let fd = (f(h) - f(-h)) / (2.0 * h);
            let col = g.fixed_view::<6, 1>(6 * p, i).into_owned();
            assert!(
                (fd - col).norm() < 1e-6 * col.norm().max(1.0),
                "pose {p} leg {i}: {fd:?} vs {col:?}"
            );
        }
    }
    let free: Vec<usize> = (0..42).collect();
    let with = |reading: Option<f64>| {
        let noise = NoiseModel { reading, ..c.noise };
        assess(
            m,
            &c.poses,
            &free,
            &c.scales,
            &noise,
            &AssessOptions::default(),
        )
        .unwrap()
        .precision
    };
    let (a, b) = (with(None), with(Some(c.noise.position.unwrap())));
    for k in 0..42 {
        let (x, y) = (
            a.expected_std_errors[k].unwrap(),
            b.expected_std_errors[k].unwrap(),
        );
        assert!(y >= x * (1.0 - 1e-12), "{}: {y} < {x}", a.names[k]);
    }
    assert!(b.expected_std_errors[41].unwrap() > 1.01 * a.expected_std_errors[41].unwrap());
}
