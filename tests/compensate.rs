//! Compensation (chapter 6): noise-free compensation drives the simulated
//! real platform to the targets for both models, the predicted error of the
//! uncompensated readings matches a direct simulation, targets outside the
//! workspace are reported, and the conventional controller path does not
//! allocate.

use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use stewart_opt::calibration::compensate::{
    compensate, conventional_from_array, conventional_readings, TargetOutcome,
};
use stewart_opt::calibration::select::{sample_candidates, CandidateOptions};
use stewart_opt::constraints::ConstraintKind;
use stewart_opt::model::accurate::AccurateModel;
use stewart_opt::{ConventionalModel, FkOptions, KinematicModel, Platform, Pose};
#[path = "common/cli.rs"]
mod cli;
use cli::run_code as run;

fn tmpdir(name: &str) -> std::path::PathBuf {
    cli::tmp("compensate", name)
}

#[path = "common/counting_alloc.rs"]
mod counting_alloc;

fn fau() -> Platform {
    Platform::from_file(std::path::Path::new("problems/fau.toml")).unwrap()
}

fn targets(p: &Platform, n: usize) -> Vec<Pose> {
    sample_candidates(
        p,
        &CandidateOptions {
            count: n,
            margin: 0.02,
            seed: 17,
            ..CandidateOptions::default()
        },
        &(),
    )
    .unwrap()
    .candidates
    .iter()
    .map(|c| c.pose)
    .collect()
}

fn tight() -> FkOptions {
    FkOptions {
        tolerance: 1e-14,
        max_iterations: 100,
        ..FkOptions::default()
    }
}

/// The seed's Case 1 error levels (section 5.3), in feet.
fn perturbed_conventional(p: &Platform, seed: u64) -> ConventionalModel {
    let m = ConventionalModel::new(p);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut u = m.parameters();
    let inch = 1.0 / 12.0;
    for i in 0..6 {
        u[3 * i] += rng.random_range(-0.24..0.24) * inch;
        u[3 * i + 1] += rng.random_range(-0.24..0.24) * inch;
        u[3 * i + 2] += rng.random_range(-0.12..0.12) * inch;
        for c in 0..3 {
            u[18 + 3 * i + c] += rng.random_range(-0.012..0.012) * inch;
        }
        u[36 + i] += rng.random_range(-0.024..0.024) * inch;
    }
    m.with_parameters(&u).unwrap()
}

#[test]
fn noise_free_conventional_compensation_reaches_the_targets() {
    let p = fau();
    let nominal = ConventionalModel::new(&p);
    let actual = perturbed_conventional(&p, 3);
    let identified = actual.clone(); // noise-free: identified = actual
    let ts = targets(&p, 40);
    let out = compensate(&p, &identified, &nominal, &ts, &tight()).unwrap();
    let mut worst_before: f64 = 0.0;
    for (t, o) in ts.iter().zip(&out) {
        let TargetOutcome::Compensated {
            readings,
            uncompensated,
            residual,
        } = o
        else {
            panic!("{o:?}")
        };
        // simulate the real platform: forward kinematics of the actual model
        let r = nalgebra::Vector6::from_column_slice(readings);
        let reached = actual.forward(&r, None, &tight()).unwrap().pose;
        assert!(
            t.position_distance(&reached) < 1e-9,
            "{}",
            t.position_distance(&reached)
        );
        assert!(t.rotation_distance(&reached) < 1e-9);
        assert!(residual.position < 1e-9 && residual.rotation_deg < 1e-7);
        // the model built from the bare parameter vector is the same model
        // (a round trip through `conventional_from_array`), and its readings
        // are the leg lengths of the geometry: |plate joint in {B} − base
        // joint| − offset, with the plate joint moved by the pose as a point
        let mut u = [0.0; 42];
        u.copy_from_slice(actual.parameters().as_slice());
        let rebuilt = conventional_from_array(&u).unwrap();
        assert_eq!(rebuilt.parameters(), actual.parameters());
        let direct = conventional_readings(&rebuilt, t);
        for i in 0..6 {
            let joint = nalgebra::Point3::from(actual.plate[i]);
            let in_base = t.rotation.transform_point(&joint) + t.position;
            let length = (in_base - nalgebra::Point3::from(actual.base[i])).norm();
            assert!((direct[i] - (length - actual.offsets[i])).abs() < 1e-12);
            assert!((r[i] - direct[i]).abs() < 1e-12);
        }
        // predicted uncompensated error = the real platform at nominal readings
        let rn = nominal.readings(t).unwrap();
        let at_nominal = actual.forward(&rn, None, &tight()).unwrap().pose;
        assert!((uncompensated.position - t.position_distance(&at_nominal)).abs() < 1e-10);
        worst_before = worst_before.max(uncompensated.position);
    }
    // the parameter errors matter: the seed's Case 1 gives pose errors of
    // a fraction of an inch before compensation
    assert!(worst_before > 0.2 / 12.0, "worst before {worst_before} ft");
}

#[test]
fn noise_free_accurate_compensation_reaches_the_targets() {
    let p = fau();
    let nominal = AccurateModel::new(&p);
    let actual =
        AccurateModel::from_params_file(&p, std::path::Path::new("problems/fau_deviations.toml"))
            .unwrap();
    // plus deviations on every joint of leg 5, so its train is general
    let mut d = actual.deviations();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for k in 4 * 22..5 * 22 {
        d[k] += rng.random_range(-1e-3..1e-3);
    }
    let actual = actual.with_deviations(&d).unwrap();
    let ts = targets(&p, 12);
    let out = compensate(&p, &actual, &nominal, &ts, &tight()).unwrap();
    for (t, o) in ts.iter().zip(&out) {
        let TargetOutcome::Compensated {
            readings,
            uncompensated,
            ..
        } = o
        else {
            panic!("{o:?}")
        };
        let r = nalgebra::Vector6::from_column_slice(readings);
        let reached = actual.forward(&r, Some(t), &tight()).unwrap().pose;
        assert!(
            t.position_distance(&reached) < 1e-9,
            "{}",
            t.position_distance(&reached)
        );
        assert!(t.rotation_distance(&reached) < 1e-9);
        assert!(
            uncompensated.position > 1e-4,
            "deviations move the platform"
        );
        // readings differ from the nominal ones
        let rn = nominal.readings(t).unwrap();
        assert!((rn - r).norm() > 1e-4);
    }
}

#[test]
fn targets_outside_the_workspace_are_reported_not_compensated() {
    let p = fau();
    let m = ConventionalModel::new(&p);
    let ts = vec![
        Pose::from_rpy_deg(0.0, 0.0, 6.0, 0.0, 0.0, 0.0),
        Pose::from_rpy_deg(0.0, 0.0, 9.0, 0.0, 0.0, 0.0), // legs too long
        Pose::from_rpy_deg(0.0, 0.0, 3.0, 0.0, 0.0, 0.0), // legs too short
    ];
    let out = compensate(&p, &m, &m, &ts, &FkOptions::default()).unwrap();
    assert!(matches!(out[0], TargetOutcome::Compensated { .. }));
    match &out[1] {
        TargetOutcome::OutsideWorkspace { violated } => {
            assert!(!violated.is_empty());
            assert!(violated.iter().all(|v| !v.holds()));
            assert!(violated.iter().any(|v| v.kind == ConstraintKind::LegMax));
        }
        o => panic!("{o:?}"),
    }
    match &out[2] {
        TargetOutcome::OutsideWorkspace { violated } => {
            assert!(violated.iter().any(|v| v.kind == ConstraintKind::LegMin))
        }
        o => panic!("{o:?}"),
    }
    // nominal = identified: no predicted error
    if let TargetOutcome::Compensated { uncompensated, .. } = &out[0] {
        assert!(uncompensated.position < 1e-12);
    }
    assert!(conventional_from_array(&[f64::NAN; 42]).is_err());
    let _ = DVector::<f64>::zeros(1);
}

#[test]
fn conventional_compensation_does_not_allocate() {
    let p = fau();
    let model = perturbed_conventional(&p, 5);
    let ts = targets(&p, 50);
    let (allocs, sink) = counting_alloc::allocations(|| {
        let mut sink = 0.0;
        for t in &ts {
            sink += conventional_readings(&model, t).sum();
        }
        sink
    });
    assert!(sink.is_finite());
    assert_eq!(
        allocs, 0,
        "conventional compensation allocated {allocs} times"
    );
}

// ---- the command line ----

#[test]
fn cli_compensates_and_fk_of_the_readings_returns_the_targets() {
    let d = tmpdir("cli");
    let targets = d.join("targets.csv");
    std::fs::write(
        &targets,
        "x,y,z,roll_deg,pitch_deg,yaw_deg\n0.2,-0.1,6.0,3,-2,1\n-0.5,0.4,5.5,-4,5,2\n",
    )
    .unwrap();
    let out = d.join("readings.csv");
    let (code, stdout, err) = run(&[
        "compensate",
        "problems/fau.toml",
        "--model",
        "accurate",
        "--params",
        "problems/fau_deviations.toml",
        "--poses",
        targets.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let j: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(j["ok"], true);
    assert_eq!(j["readings"].as_array().unwrap().len(), 2);
    let unc = j["targets"][0]["uncompensated_error"]["position"]
        .as_f64()
        .unwrap();
    assert!(unc > 1e-4, "the deviations move the platform: {unc}");
    // fk of the identified model from the CSV returns the targets
    let (code, stdout, err) = run(&[
        "fk",
        "problems/fau.toml",
        "--model",
        "accurate",
        "--params",
        "problems/fau_deviations.toml",
        "--lengths",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let fk: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let want = [[0.2, -0.1, 6.0], [-0.5, 0.4, 5.5]];
    for (k, w) in want.iter().enumerate() {
        let p = &fk["results"][k]["pose"];
        for (c, name) in ["x", "y", "z"].iter().enumerate() {
            let got = p[*name].as_f64().unwrap();
            assert!((got - w[c]).abs() < 1e-9, "target {k} {name}: {got}");
        }
    }
    // never overwrite
    let (code, _, err) = run(&[
        "compensate",
        "problems/fau.toml",
        "--poses",
        targets.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(2));
    assert!(err.contains("exists"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn cli_reports_targets_outside_the_workspace_by_row() {
    let d = tmpdir("outside");
    let targets = d.join("targets.csv");
    std::fs::write(
        &targets,
        "x,y,z,roll_deg,pitch_deg,yaw_deg\n0,0,6,0,0,0\n0,0,9.5,0,0,0\n",
    )
    .unwrap();
    let out = d.join("readings.csv");
    let (code, stdout, err) = run(&[
        "compensate",
        "problems/fau.toml",
        "--poses",
        targets.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("targets.csv:3"), "{err}");
    assert!(err.contains("leg_max"), "{err}");
    let j: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(j["ok"], false);
    assert_eq!(j["outside_workspace"], 1);
    assert_eq!(j["targets"][1]["status"], "outside_workspace");
    assert!(j["readings"][1].is_null());
    assert!(!out.exists(), "no partial readings file");
    // an accurate-model parameter file with the conventional model is
    // refused, naming the file
    let (code, _, err) = run(&[
        "compensate",
        "problems/fau.toml",
        "--params",
        "problems/fau_deviations.toml",
        "--poses",
        targets.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("fau_deviations.toml"), "{err}");
    // a conventional parameter file: the compensated readings are the
    // identified model's inverse kinematics (checked against `ik` with the
    // same file) and differ from the nominal ones by the deviations
    let params = d.join("identified.toml");
    std::fs::write(
        &params,
        "mode = \"deviations\"\nunits = \"in\"\noff1 = 0.05\nb2x = 0.1\np3z = -0.02\n",
    )
    .unwrap();
    let one = d.join("one.csv");
    std::fs::write(&one, "x,y,z,roll_deg,pitch_deg,yaw_deg\n0.1,0,6,5,0,0\n").unwrap();
    let (code, stdout, err) = run(&[
        "compensate",
        "problems/fau.toml",
        "--params",
        params.to_str().unwrap(),
        "--poses",
        one.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let j: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let comp: Vec<f64> = (0..6)
        .map(|k| j["readings"][0][k].as_f64().unwrap())
        .collect();
    let ik = |extra: &[&str]| -> Vec<f64> {
        let mut a = vec![
            "ik",
            "problems/fau.toml",
            "--pose",
            "0.1,0,6,5,0,0",
            "--json",
        ];
        a.extend_from_slice(extra);
        let (code, stdout, err) = run(&a);
        assert_eq!(code, Some(0), "{err}");
        let j: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        let r = &j["results"][0]["readings"];
        (0..6).map(|k| r[k].as_f64().unwrap()).collect()
    };
    let with = ik(&["--params", params.to_str().unwrap()]);
    let nominal = ik(&[]);
    for k in 0..6 {
        assert!(
            (comp[k] - with[k]).abs() < 1e-12,
            "leg {k}: {comp:?} vs {with:?}"
        );
    }
    // leg 1 reads 0.05 in (in feet) less for the same pose; legs 2 and 3 move
    assert!(
        (nominal[0] - comp[0] - 0.05 / 12.0).abs() < 1e-12,
        "{comp:?} {nominal:?}"
    );
    assert!((nominal[1] - comp[1]).abs() > 1e-4 && (nominal[2] - comp[2]).abs() > 1e-4);
    assert!((nominal[3] - comp[3]).abs() < 1e-12);
    let _ = std::fs::remove_dir_all(&d);
}
