//! The end-to-end calibration study (issue 11): compensation gains, the
//! noise-free round trip, parameter errors against pose count, bad files.

use std::path::{Path, PathBuf};
use std::process::Command;
use stewart_opt::calibration::study::{load_problem, run, NoiseKind, StudyNoise, StudyProblem};

fn problem(name: &str) -> StudyProblem {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("problems")
        .join(name);
    load_problem(&p, None).unwrap()
}

/// Smaller settings so that the tests stay fast.
fn small(mut p: StudyProblem) -> StudyProblem {
    p.options.candidates = 120;
    p.options.counts.clear();
    p.options.seeds_per_count = 1;
    p
}

#[test]
fn case2_on_table_c1_compensation_gains_an_order_of_magnitude() {
    let p = small(problem("table_c1.toml"));
    assert!(p.options.noise.position > 0.0 && p.options.noise.kind == NoiseKind::Uniform);
    // Case 2 in ft: 0.0024 in = 0.0002 ft.
    assert!((p.options.noise.position - 0.0002).abs() < 1e-15);
    let r = run(&p, &()).unwrap();
    assert!(r.status.is_success(), "{:?}", r.status);
    assert_eq!(r.before.failed + r.after.failed, 0);
    assert_eq!(r.targets.len(), 20);
    // An order of magnitude, with a factor 1.5 of margin.
    assert!(
        r.after.position_max * 15.0 < r.before.position_max,
        "before {:?} after {:?}",
        r.before,
        r.after
    );
    assert!(r.after.position_median * 15.0 < r.before.position_median);
    assert!(r.after.rotation_max_deg * 15.0 < r.before.rotation_max_deg);
    // Parameter errors shrink less than pose errors (the seed's own Iden1:
    // 0.0256 → 0.0056 ft): the least-determined combinations barely move the
    // plate.
    assert!(r.parameter_error_norm * 3.0 < r.initial_parameter_error_norm);
    // The table's own identified sets are compensated too.
    assert_eq!(r.references.len(), 2);
    assert!(r.references.iter().all(|x| x.after.failed == 0));
    // Our converged least-squares set compensates better than Table C.1's Iden1
    // (same noise level, Case 2).
    assert!(r.after.position_max * 3.0 < r.references[0].after.position_max);
    // Table C.1's A-N column norm, recomputed from its Actual and Nominal columns.
    assert!((r.initial_parameter_error_norm - 0.025598).abs() < 1e-5);
    // Table C.1: |Actual − Iden1| = 0.005584 ft, |Actual − Iden2| = 0.000555 ft.
    assert!((r.references[0].parameter_error_norm - 0.005584).abs() < 1e-5);
    assert!((r.references[1].parameter_error_norm - 0.000555).abs() < 1e-5);
}

#[test]
fn noise_free_compensation_reaches_the_targets() {
    let mut p = small(problem("calibration.toml"));
    p.options.noise = StudyNoise::default();
    let r = run(&p, &()).unwrap();
    assert!(r.status.is_success(), "{:?}", r.status);
    assert_eq!(r.after.failed, 0);
    assert!(r.before.position_max > 1e-3, "{:?}", r.before);
    assert!(r.after.position_max <= 1e-9, "{:?}", r.after);
    assert!(r.after.rotation_max_deg <= 1e-7, "{:?}", r.after);
    assert!(r.parameter_error_norm <= 1e-8, "{}", r.parameter_error_norm);
}

#[test]
fn parameter_errors_shrink_as_poses_are_added() {
    let mut p = problem("calibration.toml");
    p.options.candidates = 150;
    p.options.counts = vec![8, 16, 40];
    p.options.seeds_per_count = 4;
    let r = run(&p, &()).unwrap();
    let means: Vec<f64> = r
        .convergence
        .iter()
        .map(|c| c.random_mean.expect("identified"))
        .collect();
    for w in means.windows(2) {
        assert!(w[1] <= 1.1 * w[0], "not monotone: {means:?}");
    }
    assert!(means[2] < 0.7 * means[0], "{means:?}");
    let sel: Vec<f64> = r
        .convergence
        .iter()
        .filter_map(|c| c.selected_mean)
        .collect();
    assert_eq!(sel.len(), 3);
    assert!(sel[2] < sel[0], "{sel:?}");
}

fn cli(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_stewart-opt"))
        .args(args)
        .output()
        .unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn bad_problem_files_exit_2_naming_the_field() {
    let dir = std::env::temp_dir().join(format!("study_bad_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fau = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("problems/fau.toml");
    let head = format!("platform = {:?}\n", fau.display().to_string());
    let cases = [
        ("unknown.toml", format!("{head}colour = 1\n"), "colour"),
        (
            "level.toml",
            format!("{head}[noise]\nlevel = \"loud\"\n"),
            "noise.level",
        ),
        (
            "few.toml",
            format!("{head}[poses]\ncount = 3\n"),
            "poses.count",
        ),
        (
            "targets.toml",
            format!("{head}[compensation]\ntargets = 0\n"),
            "compensation.targets",
        ),
        (
            "huge.toml",
            format!("{head}[compensation]\ntargets = 100000000\n"),
            "compensation.targets",
        ),
        (
            "margin.toml",
            format!("{head}[poses]\nmargin = nan\n"),
            "poses.margin",
        ),
        (
            "half.toml",
            format!("{head}[actual]\nhalf_width = -1.0\n"),
            "actual.half_width",
        ),
        (
            "counts.toml",
            format!("{head}[convergence]\ncounts = [2]\n"),
            "convergence.counts",
        ),
        (
            "noplat.toml",
            "platform = \"nope.toml\"\n".to_string(),
            "platform",
        ),
        (
            "outside.toml",
            format!(
                "{head}[poses]\nsource = \"listed\"\nlist = [{}]\n",
                ["[0.0, 0.0, 0.5, 0.0, 0.0, 0.0]"; 7].join(", ")
            ),
            "poses.list",
        ),
    ];
    for (name, text, field) in cases {
        let p = write(&dir, name, &text);
        let out = cli(&[
            "simulate-calibration",
            p.to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
            "--quiet",
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(field), "{name}: {err}");
        assert!(err.contains(name), "{name}: file not named: {err}");
        assert!(
            !dir.join("out").exists(),
            "{name}: wrote output before failing"
        );
    }
    // A folder that is not ours is refused before any work.
    let theirs = dir.join("theirs");
    std::fs::create_dir_all(&theirs).unwrap();
    std::fs::write(theirs.join("notes.txt"), "mine").unwrap();
    let p = write(&dir, "ok.toml", &head);
    let out = cli(&[
        "simulate-calibration",
        p.to_str().unwrap(),
        "--out",
        theirs.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        std::fs::read_to_string(theirs.join("notes.txt")).unwrap(),
        "mine"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn gaussian_noise_has_the_uniform_variance_and_uniform_stays_in_bounds() {
    use stewart_opt::calibration::study::campaign;
    use stewart_opt::calibration::Observation;
    use stewart_opt::{ConventionalModel, KinematicModel, Pose};
    let p = problem("calibration.toml");
    let model = ConventionalModel::new(&p.platform);
    let poses = vec![Pose::from_rpy_deg(0.1, -0.2, 6.0, 1.0, 2.0, -3.0); 4000];
    for kind in [NoiseKind::Uniform, NoiseKind::Gaussian] {
        let noise = StudyNoise {
            kind,
            ..p.options.noise
        };
        let h = noise.position;
        let data = campaign(&model, &poses, &noise, 7).unwrap();
        let d: Vec<f64> = data
            .rows
            .iter()
            .map(|r| match &r.observation {
                Observation::Pose(q) => q.position.x - poses[0].position.x,
                _ => panic!("pose rows"),
            })
            .collect();
        let var = d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64;
        // Variance h²/3 for both shapes (4000 draws: ±7 % is > 4 standard errors).
        assert!((var / (h * h / 3.0) - 1.0).abs() < 0.07, "{kind:?}: {var}");
        let max = d.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        match kind {
            NoiseKind::Uniform => assert!(max <= h * (1.0 + 1e-12)),
            NoiseKind::Gaussian => assert!(max > h, "gaussian tails exceed the half-width"),
        }
        // Readings are exact.
        assert_eq!(data.rows[0].readings, model.readings(&poses[0]).unwrap());
    }
}

#[test]
fn the_seed_reproduces_and_changes_the_study() {
    let p = small(problem("calibration.toml"));
    let a = run(&p, &()).unwrap();
    let b = run(&p, &()).unwrap();
    assert_eq!(a.identified, b.identified);
    assert_eq!(a.after, b.after);
    let mut q = p.clone();
    q.options.seed = 2;
    let c = run(&q, &()).unwrap();
    assert_ne!(a.actual, c.actual);
}

/// Errors met after reading (a cap, a bad value during the run) are
/// located in the file: the field as spelt in it and its line; a message
/// that names no field of the file is about the file as a whole.
#[test]
fn errors_after_reading_name_the_file_the_field_and_its_line() {
    let p = problem("calibration.toml");
    let e = p.file_error("poses.count: too many".into());
    assert_eq!(e.field(), Some("poses.count"));
    assert_eq!(e.line(), Some(36));
    assert!(e.to_string().contains("calibration.toml:36"), "{e}");
    assert!(e.to_string().ends_with("too many"), "{e}");
    // a field left at its default: the line of its table
    let e = p.file_error("poses.max_exchanges: x".into());
    assert_eq!(e.line(), Some(33), "{e}");
    // a table, and a message about no field
    assert_eq!(p.file_error("noise: bad".into()).field(), Some("noise"));
    let e = p.file_error("measurement noise too large".into());
    assert_eq!(e.field(), None);
    assert!(e.to_string().contains("measurement noise too large"), "{e}");
    // the work of the shipped study is within its caps, and its estimate
    // counts every identification row: (28 + 28 + 28·5 + (8+12+20+28)·2·3)·6
    p.check_work().unwrap();
    let est = p.estimate();
    assert_eq!(est.units, (28 + 28 + 28 * 5 + 68 * 2 * 3) * 6);
    assert!(est.low_seconds > 0.0 && est.low_seconds < est.high_seconds);
}
