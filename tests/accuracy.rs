//! Accuracy analysis (section 4.2): Monte Carlo against first-order
//! propagation for small tolerances, reproducibility of the draws, the
//! problem file, and the seed's qualitative findings on the FAU platform.

use nalgebra::{DVector, Vector6};
use std::path::Path;
use stewart_opt::model::accurate::AccurateModel;
use stewart_opt::tolerance::{
    error_jacobian, first_order, monte_carlo, reached_pose, AccuracyOptions, ErrorSource,
    PoseDeviation, PoseSet, PoseSetKind, ToleranceProblem, Tolerances,
};
use stewart_opt::{KinematicModel, Platform, Pose, Unit};

fn dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn fau() -> Platform {
    Platform::from_file(&dir().join("problems/fau.toml")).unwrap()
}

fn set(poses: Vec<Pose>) -> Vec<PoseSet> {
    vec![PoseSet::new("test", PoseSetKind::Listed, poses)]
}

/// With tolerances a hundredth of the seed's the error is linear in the
/// deviations, so the Monte Carlo covariance and the first-order one agree
/// to the sampling error of a variance, and the mean error is zero to its
/// sampling error.
#[test]
fn monte_carlo_agrees_with_first_order_for_small_tolerances() {
    let platform = fau();
    let model = AccurateModel::new(&platform);
    let tol = Tolerances::dissertation(Unit::Ft).scaled(0.01);
    let poses = vec![
        Pose::from_rpy_deg(0.0, 0.0, 5.5, 0.0, 0.0, 0.0),
        Pose::from_rpy_deg(2.0, -1.0, 5.0, 10.0, -5.0, 5.0),
        Pose::from_rpy_deg(-0.5, 1.5, 6.5, -8.0, 6.0, 0.0),
    ];
    let sets = set(poses.clone());
    let opts = AccuracyOptions {
        draws: 2000,
        rng_seed: 99,
        ..AccuracyOptions::default()
    };
    let sources = [ErrorSource::All, ErrorSource::Base, ErrorSource::Joints];
    let mc = monte_carlo(&model, &tol, &sets, &sources, &opts, &()).unwrap();
    for source in sources {
        let res = mc.source(source).unwrap();
        assert_eq!(res.failures, 0);
        for (pose, stats) in poses.iter().zip(&res.sets[0].stats) {
            let fo = first_order(&model, pose, &tol.half_widths(source)).unwrap();
            assert_eq!(stats.count, 2000);
            let e = stats.errors.as_ref().unwrap();
            let cov = e.covariance.unwrap();
            for k in 0..6 {
                let s2 = cov[k][k];
                let f2 = fo.covariance[k][k];
                let se = e.variance_standard_error[k];
                assert!(
                    (s2 - f2).abs() <= 5.0 * se + 1e-3 * f2,
                    "{source:?} component {k}: Monte Carlo {s2:e}, first order {f2:e}, standard error {se:e}"
                );
                // Mean error zero to sampling error (first-order theory);
                // (δp, δr) against [dx, dy, dz, dl, dR, dP, dY].
                let mean = [
                    e.mean[0], e.mean[1], e.mean[2], e.mean[6], e.mean[5], e.mean[4],
                ][k];
                assert!(
                    mean.abs() <= 5.0 * (f2 / 2000.0).sqrt() + 1e-12,
                    "{source:?} mean {k}: {mean:e}"
                );
            }
        }
    }
}

/// The error Jacobian against finite differences of the reached pose.
#[test]
fn error_jacobian_matches_finite_differences() {
    let platform = fau();
    let nominal = AccurateModel::new(&platform);
    let pose = Pose::from_rpy_deg(1.0, 0.5, 5.8, 8.0, -4.0, 3.0);
    let j = error_jacobian(&nominal, &pose).unwrap();
    let h = 1e-6;
    let fk = Default::default();
    for k in (0..132).step_by(5) {
        let mut d = DVector::zeros(132);
        d[k] = h;
        let xp = reached_pose(&nominal, &nominal.with_deviations(&d).unwrap(), &pose, &fk).unwrap();
        let xm =
            reached_pose(&nominal, &nominal.with_deviations(&-d).unwrap(), &pose, &fk).unwrap();
        let fd = (pose.deviation_to(&xp) - pose.deviation_to(&xm)) / (2.0 * h);
        let col: Vector6<f64> = j.column(k).fixed_rows::<6>(0).into_owned();
        assert!(
            (fd - col).amax() < 1e-6,
            "{}: {}",
            nominal.parameter_names()[k],
            (fd - col).amax()
        );
    }
}

#[test]
fn draws_do_not_depend_on_threads_and_follow_the_seed() {
    let model = AccurateModel::new(&fau());
    let tol = Tolerances::dissertation(Unit::Ft);
    let sets = set(vec![Pose::from_rpy_deg(0.5, 0.0, 5.5, 0.0, 0.0, 0.0)]);
    let opts = AccuracyOptions {
        draws: 16,
        rng_seed: 3,
        ..AccuracyOptions::default()
    };
    let a = monte_carlo(&model, &tol, &sets, &[ErrorSource::All], &opts, &()).unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let b =
        one.install(|| monte_carlo(&model, &tol, &sets, &[ErrorSource::All], &opts, &()).unwrap());
    let sa = &a.sources[0].sets[0].stats[0];
    let sb = &b.sources[0].sets[0].stats[0];
    let (ea, eb) = (sa.errors.as_ref().unwrap(), sb.errors.as_ref().unwrap());
    assert_eq!(ea.max_abs, eb.max_abs);
    // the same bits, not only the same to round-off: the draws are merged in
    // a fixed order whatever the threads
    assert_eq!(format!("{sa:?}"), format!("{sb:?}"));
    assert_eq!(a.sources[0].sets[0].example, b.sources[0].sets[0].example);
    let c = monte_carlo(
        &model,
        &tol,
        &sets,
        &[ErrorSource::All],
        &AccuracyOptions {
            rng_seed: 4,
            ..opts
        },
        &(),
    )
    .unwrap();
    assert_ne!(
        c.sources[0].sets[0].stats[0]
            .errors
            .as_ref()
            .unwrap()
            .max_abs,
        ea.max_abs
    );
}

/// The shipped problem parses, its trajectories lie in the workspace, and
/// the seed's qualitative findings hold on a few draws: the base tolerance
/// dominates, the joint tolerances are negligible, all sources together
/// are of the order of the base alone.
#[test]
fn shipped_problem_reproduces_the_seeds_ordering() {
    let problem = ToleranceProblem::from_file(&dir().join("problems/tolerances.toml")).unwrap();
    assert_eq!(problem.platform.name(), "fau");
    assert!(
        (problem.tolerances.base_a - 0.02).abs() < 1e-15,
        "0.24 in = 0.02 ft"
    );
    let sets = problem.pose_sets();
    assert_eq!(sets.len(), 4);
    for s in &sets[..3] {
        assert_eq!(
            s.infeasible, 0,
            "trajectory {} leaves the workspace",
            s.name
        );
    }
    assert!(sets[3].poses.len() > 300 && sets[3].infeasible > 0);
    let model = AccurateModel::new(&problem.platform);
    let opts = AccuracyOptions {
        draws: 8,
        rng_seed: problem.rng_seed,
        ..AccuracyOptions::default()
    };
    let mc = monte_carlo(
        &model,
        &problem.tolerances,
        &sets[..3],
        &ErrorSource::EVERY,
        &opts,
        &(),
    )
    .unwrap();
    let max_dl = |s: ErrorSource| mc.source(s).unwrap().max_abs.unwrap()[3];
    for s in ErrorSource::EVERY {
        assert_eq!(mc.source(s).unwrap().failures, 0);
    }
    assert!(max_dl(ErrorSource::Base) > 5.0 * max_dl(ErrorSource::Joints));
    assert!(max_dl(ErrorSource::Base) > 2.0 * max_dl(ErrorSource::Plate));
    assert!(max_dl(ErrorSource::Base) > 2.0 * max_dl(ErrorSource::Offsets));
    assert!(max_dl(ErrorSource::All) > 0.5 * max_dl(ErrorSource::Base));
    assert!(max_dl(ErrorSource::All) < 2.0 * max_dl(ErrorSource::Base));
    let e: PoseDeviation = mc.sources[0].sets[0].example[0].unwrap();
    assert!(e.dl > 0.0 && e.dl < 0.1);
}

#[test]
fn bad_problem_files_name_the_field_and_line() {
    let file = dir().join("problems/bad.toml");
    let base = "platform = \"fau.toml\"\ndraws = 10\n[tolerances]\n";
    let e = ToleranceProblem::from_toml_str(
        &format!(
            "{base}plate = -1.0\n[grid]\nx = [0.0, 1.0, 2]\ny = [0.0, 1.0, 2]\nz = [5.0, 5.0, 1]\n"
        ),
        &file,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("tolerances.plate") && e.contains("bad.toml:4"),
        "{e}"
    );
    let e = ToleranceProblem::from_toml_str(&format!("{base}plates = 1.0\n"), &file)
        .unwrap_err()
        .to_string();
    assert!(e.contains("plates") && e.contains(":4"), "{e}");
    let e = ToleranceProblem::from_toml_str(&format!("{base}plate = 1.0\n"), &file)
        .unwrap_err()
        .to_string();
    assert!(e.contains("trajectory"), "{e}");
    let e = ToleranceProblem::from_toml_str(
        &format!("{base}plate = 1.0\n[[trajectory]]\nname = \"a\"\nfrom = [0.0, 0.0, 5.0, 0.0, 0.0, 0.0]\nto = [1.0, 0.0, 5.0, 0.0, 0.0, 0.0]\npoints = 1\n"),
        &file,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("trajectory[0].points") && e.contains(":9"),
        "{e}"
    );
}

/// The command line: `accuracy` writes the report folder and its JSON
/// summary, `ik --model accurate --params` gives the library's readings,
/// and a bad parameter file is an input error (exit code 2).
#[test]
fn command_line_accuracy_and_accurate_ik() {
    let exe = env!("CARGO_BIN_EXE_stewart-opt");
    let out = std::env::temp_dir().join(format!("stewart-accuracy-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let run = std::process::Command::new(exe)
        .args([
            "accuracy",
            "problems/tolerances.toml",
            "--draws",
            "3",
            "--seed",
            "5",
            "--quiet",
            "--json",
            "--out",
        ])
        .arg(&out)
        .current_dir(dir())
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(v["draws"], 3);
    assert_eq!(v["seed"], 5);
    let sources = v["sources"].as_array().unwrap();
    assert_eq!(sources.len(), 5);
    let dl = |name: &str| {
        sources.iter().find(|s| s["source"] == name).unwrap()["max_dl"]
            .as_f64()
            .unwrap()
    };
    assert!(
        dl("base") > 5.0 * dl("joints"),
        "{} vs {}",
        dl("base"),
        dl("joints")
    );
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(readme.contains("Against the seed's conclusions"));
    for f in [
        "fig4_2_sources_X.svg",
        "fig4_3_base_translation_Z.svg",
        "fig4_4_all_orientation_Y.svg",
        "map_rms_dl.svg",
        "errors.csv",
        "grid.csv",
    ] {
        assert!(readme.contains(f) && out.join(f).exists(), "{f}");
    }
    let _ = std::fs::remove_dir_all(&out);

    let pose = Pose::from_rpy_deg(0.5, -0.3, 5.8, 5.0, -3.0, 2.0);
    let model =
        AccurateModel::from_params_file(&fau(), &dir().join("problems/fau_deviations.toml"))
            .unwrap();
    let expect = model.readings(&pose).unwrap();
    let ik = std::process::Command::new(exe)
        .args([
            "ik",
            "problems/fau.toml",
            "--model",
            "accurate",
            "--params",
            "problems/fau_deviations.toml",
            "--pose",
            "0.5,-0.3,5.8,5,-3,2",
            "--json",
        ])
        .current_dir(dir())
        .output()
        .unwrap();
    assert!(
        ik.status.success(),
        "{}",
        String::from_utf8_lossy(&ik.stderr)
    );
    let text = String::from_utf8_lossy(&ik.stdout);
    for r in expect.iter() {
        assert!(
            text.contains(&format!("{:.9}", r)[..10]),
            "{r} not in {text}"
        );
    }
    assert!(
        (expect
            - stewart_opt::ConventionalModel::new(&fau())
                .readings(&pose)
                .unwrap())
        .amax()
            > 1e-3
    );

    let bad = std::env::temp_dir().join(format!("stewart-bad-params-{}.toml", std::process::id()));
    std::fs::write(&bad, "[leg2]\nalpha7 = 1.0\n").unwrap();
    let e = std::process::Command::new(exe)
        .args([
            "ik",
            "problems/fau.toml",
            "--model",
            "accurate",
            "--pose",
            "0,0,6,0,0,0",
            "--params",
        ])
        .arg(&bad)
        .current_dir(dir())
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&bad);
    assert_eq!(e.status.code(), Some(2));
    let msg = String::from_utf8_lossy(&e.stderr);
    assert!(msg.contains(":2:") && msg.contains("alpha7"), "{msg}");
}

/// The propagation is generic over the model: on the conventional model
/// (42 parameters) the error Jacobian matches central differences of the
/// reached pose under `with_parameters`, and the first-order covariance
/// (columns scaled by `h/√3`) equals `J diag(h²/3) Jᵀ` formed densely.
#[test]
fn propagation_is_generic_over_the_model() {
    use stewart_opt::ConventionalModel;
    let platform = fau();
    let model = ConventionalModel::new(&platform);
    let pose = Pose::from_rpy_deg(0.8, -0.4, 5.6, 6.0, 3.0, -4.0);
    let j = error_jacobian(&model, &pose).unwrap();
    let m = model.parameter_count();
    assert_eq!(j.shape(), (6, m));
    let u0 = model.parameters();
    let h = 1e-6;
    let fk = Default::default();
    for k in 0..m {
        let mut d = DVector::zeros(m);
        d[k] = h;
        let plus = model.with_parameters(&(&u0 + &d)).unwrap();
        let minus = model.with_parameters(&(&u0 - &d)).unwrap();
        let xp = reached_pose(&model, &plus, &pose, &fk).unwrap();
        let xm = reached_pose(&model, &minus, &pose, &fk).unwrap();
        let fd = (pose.deviation_to(&xp) - pose.deviation_to(&xm)) / (2.0 * h);
        let col: Vector6<f64> = j.column(k).fixed_rows::<6>(0).into_owned();
        assert!(
            (fd - col).amax() < 1e-6,
            "{}: {}",
            model.parameter_names()[k],
            (fd - col).amax()
        );
    }
    let half = DVector::from_fn(m, |i, _| 1e-3 * (1.0 + (i % 5) as f64));
    let fo = first_order(&model, &pose, &half).unwrap();
    let dense = &j * nalgebra::DMatrix::from_diagonal(&half.map(|x| x * x / 3.0)) * j.transpose();
    for a in 0..6 {
        for b in 0..6 {
            assert!(
                (fo.covariance[a][b] - dense[(a, b)]).abs() <= 1e-14 * dense.amax(),
                "({a}, {b})"
            );
        }
    }
    // dl stands for the root of the trace of the translation block.
    let tr = dense[(0, 0)] + dense[(1, 1)] + dense[(2, 2)];
    assert!((fo.std[3] - tr.sqrt()).abs() <= 1e-14 * tr.sqrt());
    assert!(first_order(&model, &pose, &DVector::zeros(3)).is_err());
    // The Monte Carlo driver runs on it too; the section 4.2 tolerances
    // name the accurate model's parameters only, so nothing moves.
    let sets = set(vec![pose]);
    let mc = monte_carlo(
        &model,
        &Tolerances::dissertation(Unit::Ft),
        &sets,
        &[ErrorSource::All],
        &AccuracyOptions {
            draws: 3,
            ..AccuracyOptions::default()
        },
        &(),
    )
    .unwrap();
    assert_eq!(mc.sources[0].failures, 0);
    assert!(mc.sources[0].max_abs.unwrap()[3] < 1e-12);
}

/// The statistics of the parallel Monte Carlo (Welford per draw, Chan merge
/// across threads) against a two-pass computation over the same draws made
/// one by one with `reached_pose`.
#[test]
fn monte_carlo_statistics_match_a_two_pass_reference() {
    use stewart_opt::sampling::{draw_rng, uniform_deviations};
    let platform = fau();
    let model = AccurateModel::new(&platform);
    let tol = Tolerances::dissertation(Unit::Ft);
    let pose = Pose::from_rpy_deg(0.7, -0.3, 5.7, 4.0, -2.0, 3.0);
    let draws = 40;
    let opts = AccuracyOptions {
        draws,
        rng_seed: 11,
        ..AccuracyOptions::default()
    };
    let mc = monte_carlo(
        &model,
        &tol,
        &set(vec![pose]),
        &[ErrorSource::All],
        &opts,
        &(),
    )
    .unwrap();
    let half = tol.half_widths(ErrorSource::All);
    let fk = Default::default();
    let e: Vec<Vector6<f64>> = (0..draws as u64)
        .map(|k| {
            let d = uniform_deviations(&half, &mut draw_rng(11, k));
            let actual = model.with_deviations(&d).unwrap();
            pose.deviation_to(&reached_pose(&model, &actual, &pose, &fk).unwrap())
        })
        .collect();
    let n = draws as f64;
    let mean = e.iter().fold(Vector6::zeros(), |a, x| a + x) / n;
    let cov = e.iter().fold(nalgebra::Matrix6::zeros(), |a, x| {
        a + (x - mean) * (x - mean).transpose()
    }) / (n - 1.0);
    let st = &mc.sources[0].sets[0].stats[0];
    assert_eq!((st.count, st.failures), (draws, 0));
    let s = st.errors.as_ref().unwrap();
    let c = s.covariance.unwrap();
    for a in 0..6 {
        for b in 0..6 {
            assert!(
                (c[a][b] - cov[(a, b)]).abs() <= 1e-12 * cov.amax(),
                "({a}, {b}): {} vs {}",
                c[a][b],
                cov[(a, b)]
            );
        }
    }
    let dl_rms = (e
        .iter()
        .map(|x| x.fixed_rows::<3>(0).norm_squared())
        .sum::<f64>()
        / n)
        .sqrt();
    assert!((s.rms[3] - dl_rms).abs() <= 1e-12 * dl_rms);
    assert!((s.mean[0] - mean[0]).abs() <= 1e-9 * cov.amax().sqrt());
}
