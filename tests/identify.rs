//! Parameter identification on simulated data (section 5.3): the seed's
//! Cases 1, 2/3 and 4, both residuals, the analytic identification Jacobian
//! against the seed's perturbation method (eq. 5.11), and bad inputs.

use nalgebra::DVector;
use std::path::Path;
use stewart_opt::calibration::simulate::{measure, perturbed_parameters, spread_poses, Noise};
use stewart_opt::calibration::{
    identify, scales, CalibrationError, IdentifyOptions, IdentifyStatus, Measurements, Method,
    ResidualKind,
};
use stewart_opt::model::accurate::AccurateModel;
use stewart_opt::model::check::perturbation_pose_error_jacobian;
use stewart_opt::model::sensitivity::pose_error_jacobian;
use stewart_opt::model::Model;
use stewart_opt::tolerance::Tolerances;
use stewart_opt::units::Unit;
use stewart_opt::{ConventionalModel, FkOptions, KinematicModel, Platform, Pose};

fn fau() -> Platform {
    Platform::from_file(Path::new("problems/fau.toml")).unwrap()
}

fn poses(n: usize, seed: u64) -> Vec<Pose> {
    spread_poses(n, 5.8, 1.2, 0.7, 12.0, seed)
}

/// The seed's section 5.3 error magnitudes (inches, converted to feet).
fn seed_scales<M: KinematicModel>(m: &M) -> DVector<f64> {
    scales::from_tolerances(m, &Tolerances::dissertation(Unit::Ft))
}

/// The conventional model with the seed's random errors on all 42 parameters.
fn case_conventional(seed: u64) -> (ConventionalModel, ConventionalModel) {
    let nominal = ConventionalModel::new(&fau());
    let u = perturbed_parameters(&nominal.parameters(), &seed_scales(&nominal), seed);
    let truth = nominal.with_parameters(&u).unwrap();
    (nominal, truth)
}

#[test]
fn case1_42_parameters_from_8_poses_both_residuals() {
    let (nominal, truth) = case_conventional(1);
    let data = measure(&truth, &poses(8, 11), None, &Noise::default(), 0).unwrap();
    let all: Vec<usize> = (0..42).collect();
    for residual in [ResidualKind::Pose, ResidualKind::Inverse] {
        for method in [Method::GaussNewton, Method::LevenbergMarquardt] {
            let options = IdentifyOptions {
                residual,
                method,
                scales: Some(seed_scales(&nominal)),
                ..Default::default()
            };
            let r = identify(&nominal, &data, &all, &options).unwrap();
            let err = (r.model.parameters() - truth.parameters()).amax();
            assert_eq!(
                r.status,
                IdentifyStatus::Converged,
                "{residual:?} {method:?}"
            );
            assert!(err < 1e-9, "{residual:?} {method:?}: max error {err:e} ft");
            assert_eq!(r.rank, 42);
            assert!(r.residual_rms_after < 1e-11 && r.residual_rms_before > 1e-4);
            assert!(
                r.iterations <= 10,
                "{residual:?} {method:?}: {} iterations",
                r.iterations
            );
            // Errors before identification were of the size of the tolerances.
            assert!((nominal.parameters() - truth.parameters()).amax() > 1e-3);
            // The history starts at the start and ends at the answer.
            assert_eq!(r.history[0].residual_rms, r.residual_rms_before);
        }
    }
}

#[test]
fn case4_42_conventional_equivalent_parameters_inside_the_132_model() {
    let platform = fau();
    let nominal = AccurateModel::new(&platform);
    let free = nominal
        .select_parameters("leg*.a0,leg*.d0,leg*.theta0,leg*.px,leg*.py,leg*.pz,leg*.off")
        .unwrap();
    assert_eq!(free.len(), 42);
    // Only those 42 deviate (the seed: "assuming that the other parameters are accurate").
    let mut half = DVector::zeros(132);
    let s = seed_scales(&nominal);
    for &k in &free {
        half[k] = s[k];
    }
    for leg in 0..6 {
        half[leg * 22 + 3] = 0.24 / 12.0 / 3.0; // θ0: 0.24 in at Rb = 3 ft
    }
    let u = perturbed_parameters(&nominal.parameters(), &half, 4);
    let truth = nominal.with_parameters(&u).unwrap();
    let data = measure(&truth, &poses(8, 12), None, &Noise::default(), 0).unwrap();
    let options = IdentifyOptions {
        scales: Some(s),
        ..Default::default()
    };
    let r = identify(&nominal, &data, &free, &options).unwrap();
    let err = (r.model.parameters() - truth.parameters()).amax();
    assert_eq!(r.status, IdentifyStatus::Converged);
    assert!(err < 1e-9, "max error {err:e}");
    assert!(r.iterations <= 8, "{}", r.iterations);
}

#[test]
fn analytic_identification_jacobian_matches_the_seed_perturbation_method() {
    let (_, truth) = case_conventional(2);
    let platform = fau();
    let accurate = {
        let n = AccurateModel::new(&platform);
        let u = perturbed_parameters(&n.parameters(), &seed_scales(&n), 3);
        n.with_parameters(&u).unwrap()
    };
    let fk = FkOptions {
        tolerance: 1e-15,
        ..Default::default()
    };
    for model in [Model::Conventional(truth), Model::Accurate(accurate)] {
        let scales = seed_scales(&model);
        let cols: Vec<usize> = (0..model.parameter_count()).collect();
        let s: Vec<f64> = cols.iter().map(|&k| scales[k]).collect();
        for pose in poses(3, 5) {
            let d = model.readings(&pose).unwrap();
            let x = model.forward(&d, Some(&pose), &fk).unwrap().pose;
            let a = pose_error_jacobian(&model, &x, Some(&cols), Some(&s)).unwrap();
            let p = perturbation_pose_error_jacobian(&model, &x, &d, &cols, &s, 1e-3, &fk).unwrap();
            let scale = a.amax();
            let diff = (&a - &p).amax();
            assert!(
                diff < 1e-6 * scale,
                "{}: {diff:e} of {scale:e}",
                model.model_name()
            );
        }
    }
}

#[test]
fn with_noise_parameter_errors_shrink_as_poses_are_added() {
    // Case 2's theodolite noise: ±0.0024 in, ±0.0285°.
    let noise = Noise {
        position: 0.0024 / 12.0,
        angle: 0.0285f64.to_radians(),
        reading: 0.0,
    };
    let all: Vec<usize> = (0..42).collect();
    let mut means = Vec::new();
    // normalised errors (identified − true)/σ of every parameter and trial
    let mut z = Vec::new();
    for n in [10, 20, 40] {
        let mut total = 0.0;
        for trial in 0..3u64 {
            let (nominal, truth) = case_conventional(10 + trial);
            let data = measure(&truth, &poses(n, 100 + trial), None, &noise, 7 + trial).unwrap();
            let options = IdentifyOptions {
                scales: Some(seed_scales(&nominal)),
                history: false,
                ..Default::default()
            };
            let r = identify(&nominal, &data, &all, &options).unwrap();
            assert_eq!(r.status, IdentifyStatus::Converged);
            // Standard errors cover the errors (within 5 σ for every parameter).
            for (k, (v, se)) in r.values.iter().zip(&r.std_errors).enumerate() {
                let e = (v - truth.parameters()[k]).abs();
                let se = se.expect("determined");
                assert!(
                    e < 5.0 * se + 1e-12,
                    "{n} poses, {}: error {e:e} > 5·{se:e}",
                    r.names[k]
                );
                z.push((v - truth.parameters()[k]) / se);
            }
            total += (r.model.parameters() - truth.parameters()).norm();
        }
        means.push(total / 3.0);
    }
    assert!(means[1] < means[0] && means[2] < means[1], "{means:?}");
    // ... and are not overestimated either (the one-sided 5σ bound above
    // passes any σ too large): the normalised errors have RMS ≈ 1 and about
    // 68 % of them lie within ±1σ, as for a calibrated standard error. 378
    // values, correlated within a trial: bounds of ±30 % on the RMS and
    // 50–85 % within 1σ (a σ twice too large gives RMS 0.5 and ~95 %).
    let rms = (z.iter().map(|v| v * v).sum::<f64>() / z.len() as f64).sqrt();
    let within = z.iter().filter(|v| v.abs() < 1.0).count() as f64 / z.len() as f64;
    eprintln!(
        "normalised errors: RMS {rms:.3}, {:.1} % within 1σ",
        100.0 * within
    );
    assert!((0.7..=1.3).contains(&rms), "RMS of (error/σ) = {rms}");
    assert!((0.5..=0.85).contains(&within), "{within} within 1σ");
}

#[test]
fn too_few_poses_say_how_many_and_what_is_unobservable() {
    let (nominal, truth) = case_conventional(1);
    let data = measure(&truth, &poses(6, 11), None, &Noise::default(), 0).unwrap();
    let all: Vec<usize> = (0..42).collect();
    let e = identify(&nominal, &data, &all, &IdentifyOptions::default()).unwrap_err();
    assert!(
        matches!(
            e,
            CalibrationError::TooFewMeasurements {
                needed: 7,
                got: 6,
                missing: 6,
                ..
            }
        ),
        "{e}"
    );
    let s = e.to_string();
    assert!(s.contains("at least 7") && s.contains('·'), "{s}");
}

#[test]
fn unknown_names_and_inconsistent_readings_are_errors() {
    let (nominal, truth) = case_conventional(1);
    let e = nominal
        .select_parameters("b*z,q1x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("`q1x`") && e.contains("conventional"), "{e}");
    let mut data = measure(&truth, &poses(8, 11), None, &Noise::default(), 0).unwrap();
    data.rows[3].line = 5;
    data.rows[3].readings[0] += 4.0; // a leg 4 ft longer than the pose allows
    let all: Vec<usize> = (0..42).collect();
    let e = identify(&nominal, &data, &all, &IdentifyOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 5") && e.contains("inconsistent"), "{e}");
}

#[test]
fn measurements_written_and_read_identify_the_same() {
    let (nominal, truth) = case_conventional(1);
    let data = measure(&truth, &poses(8, 11), None, &Noise::default(), 0).unwrap();
    let text = data.to_csv();
    let back = Measurements::from_csv_str(&text, Path::new("m.csv"), &Default::default()).unwrap();
    let all: Vec<usize> = (0..42).collect();
    let r = identify(&nominal, &back, &all, &IdentifyOptions::default()).unwrap();
    assert_eq!(r.status, IdentifyStatus::Converged);
    assert!((r.model.parameters() - truth.parameters()).amax() < 1e-9);
}

/// Position-only rows (a laser tracker seeing a target point on the plate):
/// the target's offset in {P} is identified with the joints. One point does
/// not see the plate's orientation, so the plate frame is a gauge freedom
/// of 6 directions (move every plate joint and the target by one rigid
/// motion of {P}): with all 45 unknowns free the rank is 39 and the status
/// says so. Fixing the gauge explicitly, by holding three plate joints at
/// known values (here the true ones, as from `--params`), every other
/// unknown is recovered; the inverse residual is refused.
#[test]
fn position_only_rows_identify_the_target_offset_too() {
    let (nominal, truth) = case_conventional(3);
    let target = nalgebra::Vector3::new(0.31, -0.12, 0.05);
    let data = measure(&truth, &poses(20, 31), Some(target), &Noise::default(), 0).unwrap();
    assert!(data.all_positions());
    let all: Vec<usize> = (0..42).collect();
    let options = IdentifyOptions {
        scales: Some(seed_scales(&nominal)),
        ..Default::default()
    };
    let r = identify(&nominal, &data, &all, &options).unwrap();
    assert_eq!(r.names.len(), 45);
    assert_eq!(r.names[44], "target.z");
    assert_eq!(
        r.status,
        IdentifyStatus::RankDeficient {
            rank: 39,
            parameters: 45
        }
    );
    assert_eq!(r.observability.null_space.len(), 6);
    // Gauge fixed: p1, p2, p3 held at known values.
    let mut u = nominal.parameters();
    for k in 18..27 {
        u[k] = truth.parameters()[k];
    }
    let start = nominal.with_parameters(&u).unwrap();
    let free = start.select_parameters("*,-p1*,-p2*,-p3*").unwrap();
    let r = identify(&start, &data, &free, &options).unwrap();
    assert_eq!(r.status, IdentifyStatus::Converged, "{:?}", r.status);
    let t = r.target.unwrap();
    assert!((t - target).amax() < 1e-9, "{t}");
    assert!((r.model.parameters() - truth.parameters()).amax() < 1e-8);
    let few = measure(&truth, &poses(11, 31), Some(target), &Noise::default(), 0).unwrap();
    let e = identify(&start, &few, &free, &options)
        .unwrap_err()
        .to_string();
    assert!(e.contains("at least 12"), "{e}");
    let inverse = IdentifyOptions {
        residual: ResidualKind::Inverse,
        ..options
    };
    let e = identify(&nominal, &data, &all, &inverse)
        .unwrap_err()
        .to_string();
    // The library names the option's field; the command line maps it to its flag.
    assert!(e.contains("`residual` pose"), "{e}");
}

/// `frames`: measurements in a tracker frame of a target frame on the
/// plate, both unknown. The 12-dimensional gauge is fixed explicitly (12
/// model parameters held, listed in `gauge_fixed`); the fit then reproduces
/// the measurements exactly, the gauge-invariant offsets equal the truth,
/// and the identified model with its frames predicts fresh measurements.
#[test]
fn frames_are_identified_with_the_gauge_fixed_explicitly() {
    use stewart_opt::calibration::{Measurement, Observation};
    let (nominal, truth) = case_conventional(5);
    let g = Pose::new(
        nalgebra::Vector3::new(0.05, -0.03, 0.02),
        nalgebra::Rotation3::new(nalgebra::Vector3::new(0.01, -0.004, 0.02)),
    );
    let h = Pose::new(
        nalgebra::Vector3::new(0.02, 0.01, -0.015),
        nalgebra::Rotation3::new(nalgebra::Vector3::new(-0.005, 0.003, 0.008)),
    );
    let compose = |a: &Pose, b: &Pose| {
        Pose::new(
            a.position + a.rotation * b.position,
            a.rotation * b.rotation,
        )
    };
    let seen = |ps: &[Pose]| {
        let mut d = measure(&truth, ps, None, &Noise::default(), 0).unwrap();
        for r in &mut d.rows {
            let x = *r.pose().unwrap();
            *r = Measurement {
                observation: Observation::Pose(compose(&compose(&g, &x), &h)),
                ..*r
            };
        }
        d
    };
    let data = seen(&poses(16, 41));
    let all: Vec<usize> = (0..42).collect();
    let options = IdentifyOptions {
        scales: Some(seed_scales(&nominal)),
        frames: true,
        ..Default::default()
    };
    let r = identify(&nominal, &data, &all, &options).unwrap();
    assert_eq!(r.gauge_fixed.len(), 12, "{:?}", r.gauge_fixed);
    assert!(
        r.gauge_fixed
            .iter()
            .all(|n| n.starts_with('b') || n.starts_with('p')),
        "{:?}",
        r.gauge_fixed
    );
    assert_eq!(r.names.len(), 42 - 12 + 12);
    assert_eq!(r.status, IdentifyStatus::Converged, "{:?}", r.status);
    assert!(r.residual_rms_after < 1e-10, "{}", r.residual_rms_after);
    for k in 36..42 {
        assert!(
            (r.model.parameters()[k] - truth.parameters()[k]).abs() < 1e-9,
            "off{}",
            k - 35
        );
    }
    // Prediction of fresh measurements with the identified model and frames.
    let v = |name: &str| r.values[r.names.iter().position(|n| n == name).unwrap()];
    let vec3 = |p: &str| {
        nalgebra::Vector3::new(
            v(&format!("{p}x")),
            v(&format!("{p}y")),
            v(&format!("{p}z")),
        )
    };
    let gi = Pose::new(
        vec3("tracker."),
        nalgebra::Rotation3::new(vec3("tracker.r")),
    );
    let hi = Pose::new(
        vec3("plate_target."),
        nalgebra::Rotation3::new(vec3("plate_target.r")),
    );
    let fresh = seen(&poses(10, 77));
    for m in &fresh.rows {
        let x = r
            .model
            .forward(&m.readings, None, &FkOptions::default())
            .unwrap()
            .pose;
        let y = compose(&compose(&gi, &x), &hi);
        let e = y.deviation_to(m.pose().unwrap()).amax();
        assert!(e < 1e-9, "prediction error {e:e}");
    }
}
