//! `identify` on a tracker campaign through the command line (issue 16):
//! `--frames` from a tracker standing anywhere, position-only rows, the
//! noise/residuals/outliers/frames/validation JSON keys, `--no-report`,
//! unit slips and swapped legs named, and a failing run that still reports
//! its result and writes its parameters under a not-converged name.

use nalgebra::{Rotation3, Vector3};
use std::path::{Path, PathBuf};
use std::process::Command;
use stewart_opt::calibration::simulate::{measure, perturbed_parameters, spread_poses, Noise};
use stewart_opt::calibration::{scales, Frames, Measurements, Observation};
use stewart_opt::tolerance::Tolerances;
use stewart_opt::units::Unit;
use stewart_opt::{ConventionalModel, KinematicModel, Platform, Pose};
#[path = "common/cli.rs"]
mod cli;
use cli::{run_parsed as run, BIN};

fn tmp(name: &str) -> PathBuf {
    cli::tmp("campaign-cli", name)
}

fn truth() -> ConventionalModel {
    let nominal =
        ConventionalModel::new(&Platform::from_file(Path::new("problems/fau.toml")).unwrap());
    let s = scales::from_tolerances(&nominal, &Tolerances::dissertation(Unit::Ft));
    nominal
        .with_parameters(&perturbed_parameters(&nominal.parameters(), &s, 5))
        .unwrap()
}

fn frames() -> Frames {
    Frames {
        tracker: Pose::new(
            Vector3::new(-7.0, 3.0, 1.5),
            Rotation3::from_axis_angle(&Vector3::z_axis(), 1.7)
                * Rotation3::from_axis_angle(&Vector3::y_axis(), -0.3),
        ),
        target: Pose::new(
            Vector3::new(0.1, 0.2, 0.05),
            Rotation3::from_euler_angles(0.2, 0.1, -0.4),
        ),
    }
}

fn write(data: &Measurements, path: &Path) {
    std::fs::write(path, data.to_csv()).unwrap();
}

fn in_tracker(mut data: Measurements) -> Measurements {
    let f = frames();
    for m in &mut data.rows {
        m.observation = match m.observation {
            Observation::Pose(x) => Observation::Pose(f.measure(&x)),
            Observation::Position(c) => {
                Observation::Position(f.tracker.position + f.tracker.rotation * c)
            }
        };
    }
    data
}

#[test]
fn frames_from_anywhere_with_the_campaign_keys_and_no_report() {
    let d = tmp("frames");
    let t = truth();
    let noise = Noise {
        position: 0.0024 / 12.0,
        angle: 0.0285f64.to_radians(),
        reading: 0.0,
    };
    let data = in_tracker(
        measure(
            &t,
            &spread_poses(24, 5.8, 1.2, 0.7, 12.0, 3),
            None,
            &noise,
            4,
        )
        .unwrap(),
    );
    let m = d.join("tracker.csv");
    write(&data, &m);
    let held = in_tracker(
        measure(
            &t,
            &spread_poses(10, 5.8, 1.0, 0.6, 10.0, 9),
            None,
            &noise,
            5,
        )
        .unwrap(),
    );
    let v = d.join("held.csv");
    write(&held, &v);
    let out = d.join("report");
    let (code, j, stderr) = run(&[
        "identify",
        "problems/fau.toml",
        m.to_str().unwrap(),
        "--frames",
        "--validate",
        v.to_str().unwrap(),
        "--no-report",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(j["status"], "converged", "{j}");
    assert!(!out.exists(), "--no-report wrote {}", out.display());
    // The identified tracker frame is the true one up to the gauge (the
    // held joints stay at nominal, so the frame absorbs their errors, of
    // the size of the joint tolerances, 0.24 in), and it has standard errors.
    let fr = &j["frames"]["tracker"];
    let f = frames().tracker;
    for (k, key) in ["x", "y", "z"].iter().enumerate() {
        let e = (fr[key].as_f64().unwrap() - f.position[k]).abs();
        assert!(e < 0.05, "{key}: {e} ft");
        assert!(fr["std_errors"][key].as_f64().unwrap() > 0.0);
    }
    assert_eq!(j["noise"]["estimated"]["position"], true);
    let sp = j["noise"]["position"].as_f64().unwrap();
    let truth_sp = 0.0024 / 12.0 / 3f64.sqrt();
    assert!((sp / truth_sp - 1.0).abs() < 0.3, "{sp} vs {truth_sp}");
    assert_eq!(j["residuals"].as_array().unwrap().len(), 24);
    assert!(j["residuals"][0]["position"].is_array() && j["residuals"][0]["line"] == 2);
    assert!(j["outliers"].is_array());
    let val = &j["validation"];
    let (b, a) = (
        val["before"]["position_rms"].as_f64().unwrap(),
        val["after"]["position_rms"].as_f64().unwrap(),
    );
    assert!(a < 0.2 * b, "validation {b} -> {a}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn position_only_rows_from_anywhere() {
    let d = tmp("points");
    let t = truth();
    let data = in_tracker(
        measure(
            &t,
            &spread_poses(24, 5.8, 1.2, 0.7, 12.0, 3),
            Some(Vector3::new(0.3, -0.1, 0.05)),
            &Noise::default(),
            0,
        )
        .unwrap(),
    );
    let m = d.join("points.csv");
    write(&data, &m);
    let (code, j, stderr) = run(&[
        "identify",
        "problems/fau.toml",
        m.to_str().unwrap(),
        "--frames",
        "--no-report",
        "--json",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(j["status"], "converged", "{j}");
    assert!(j["frames"]["target"]["x"].as_f64().is_some());
    assert!(j["residual_rms_after"].as_f64().unwrap() < 1e-8);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn unit_slips_and_swapped_legs_are_named() {
    let d = tmp("units");
    let t = truth();
    let mut data = measure(
        &t,
        &spread_poses(12, 5.8, 1.2, 0.7, 12.0, 3),
        None,
        &Noise::default(),
        0,
    )
    .unwrap();
    data.scale_lengths(304.8); // a file in mm against a platform in ft
    let m = d.join("mm.csv");
    write(&data, &m);
    let (code, _, stderr) = run(&[
        "identify",
        "problems/fau.toml",
        m.to_str().unwrap(),
        "--no-report",
    ]);
    assert_eq!(code, 2);
    assert!(stderr.contains("unit as mm"), "{stderr}");
    let (code, j, stderr) = run(&[
        "identify",
        "problems/fau.toml",
        m.to_str().unwrap(),
        "--units",
        "mm",
        "--no-report",
        "--json",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(j["status"], "converged");
    // The same with a header comment.
    let text = format!("# units = mm\n{}", std::fs::read_to_string(&m).unwrap());
    let m2 = d.join("mm2.csv");
    std::fs::write(&m2, text).unwrap();
    let (code, _, stderr) = run(&[
        "identify",
        "problems/fau.toml",
        m2.to_str().unwrap(),
        "--no-report",
        "--json",
    ]);
    assert_eq!(code, 0, "{stderr}");
    // Swapped leg columns.
    let mut sw = measure(
        &t,
        &spread_poses(12, 5.8, 1.2, 0.7, 12.0, 3),
        None,
        &Noise::default(),
        0,
    )
    .unwrap();
    for r in &mut sw.rows {
        r.readings.swap_rows(0, 3);
    }
    let m3 = d.join("swapped.csv");
    write(&sw, &m3);
    let (_, _, stderr) = run(&[
        "identify",
        "problems/fau.toml",
        m3.to_str().unwrap(),
        "--no-report",
    ]);
    assert!(stderr.contains("l1 and l4 swapped"), "{stderr}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_failing_run_reports_its_result_and_keeps_its_parameters() {
    let d = tmp("fail");
    let p = d.join("id.toml");
    let (code, j, _) = run(&[
        "identify",
        "problems/fau.toml",
        "problems/calibration_case2/measurements.csv",
        "--max-iterations",
        "1",
        "--no-report",
        "--json",
        "--out-params",
        p.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert_eq!(j["error"]["kind"], "failed", "{j}");
    assert_eq!(j["result"]["status"], "not-converged", "{j}");
    assert!(!j["result"]["status_detail"]["reason"]
        .as_str()
        .unwrap()
        .contains("Solver converged"));
    assert!(!p.exists());
    assert!(d.join("id.not-converged.toml").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_zero_tolerance_is_held_under_the_tikhonov_prior() {
    let o = Command::new(BIN)
        .args([
            "identify",
            "problems/fau.toml",
            "problems/calibration_case1/measurements.csv",
            "--model",
            "accurate",
            "--free",
            "leg*.theta0,leg*.off",
            "--regularise",
            "tikhonov",
            "--tolerances",
            "problems/tolerances.toml",
            "--no-report",
            "--json",
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("zero tolerance") && stderr.contains("leg1.theta0"),
        "{stderr}"
    );
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let result = if j["result"].is_object() {
        &j["result"]
    } else {
        &j
    };
    let p = result["parameters"].as_object().unwrap();
    assert!(p.contains_key("leg1.off") && !p.contains_key("leg1.theta0"));
}

/// `--campaign FILE.toml` gives the noise (and the measurement file's
/// unit); a flag overrides the file channel by channel; the JSON says where
/// each σ came from; a bad value names the file, the field and the line.
#[test]
fn campaign_file_gives_the_noise_and_flags_override_it() {
    let d = tmp("campaign");
    let data = "problems/calibration_case2/measurements.csv";
    let camp = d.join("campaign.toml");
    std::fs::write(
        &camp,
        "# Case 2 tracker\n[noise]\nposition = 0.0001155\nrotation_deg = 0.016454\n",
    )
    .unwrap();
    let c = camp.to_str().unwrap();
    let args = |extra: &[&str]| {
        let mut a = vec![
            "identify",
            "problems/fau.toml",
            data,
            "--no-report",
            "--json",
            "--quiet",
            "--campaign",
            c,
        ];
        a.extend_from_slice(extra);
        run(&a)
    };
    // Both channels from the file: nothing estimated, one pass, the σ as given.
    let (code, doc, err) = args(&[]);
    assert_eq!(code, 0, "{err}");
    let n = &doc["noise"];
    assert_eq!(n["estimated"]["position"], false, "{n}");
    assert_eq!(n["estimated"]["rotation"], false, "{n}");
    assert_eq!(n["passes"], 1, "{n}");
    assert_eq!(n["position"].as_f64(), Some(0.0001155));
    assert!((n["rotation_deg"].as_f64().unwrap() - 0.016454).abs() < 1e-12);
    let given = n["given_in"]["position"].as_str().unwrap();
    assert!(given.contains("campaign.toml"), "{given}");
    // The same fit as the flags give.
    let (code2, flags, _) = run(&[
        "identify",
        "problems/fau.toml",
        data,
        "--no-report",
        "--json",
        "--quiet",
        "--noise-position",
        "0.0001155",
        "--noise-rotation-deg",
        "0.016454",
    ]);
    assert_eq!(code2, 0);
    assert_eq!(doc["parameters"], flags["parameters"]);
    assert_eq!(doc["std_errors"], flags["std_errors"]);
    // A flag overrides the file for its channel only.
    let (code, over, _) = args(&["--noise-position", "0.0002"]);
    assert_eq!(code, 0);
    assert_eq!(over["noise"]["position"].as_f64(), Some(0.0002));
    assert_eq!(over["noise"]["given_in"]["position"], "the command line");
    assert!(over["noise"]["given_in"]["rotation"]
        .as_str()
        .unwrap()
        .contains("campaign.toml"));
    // The report says which noise model was used and from where.
    let out = d.join("rep");
    let (code, _, err) = run(&[
        "identify",
        "problems/fau.toml",
        data,
        "--quiet",
        "--campaign",
        c,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(
        readme.contains("Noise given in position and rotation from campaign file"),
        "{readme}"
    );
    // A bad value: exit 2, file, field and line.
    std::fs::write(&camp, "[noise]\nposition = 0.0001\nrotation_deg = -2\n").unwrap();
    let (code, doc, _) = args(&[]);
    assert_eq!(code, 2, "{doc}");
    let msg = doc["error"]["message"]
        .as_str()
        .unwrap_or_default()
        .to_string()
        + &doc.to_string();
    assert!(msg.contains("campaign.toml:3"), "{msg}");
    assert!(msg.contains("noise.rotation_deg"), "{msg}");
    // The file's unit: readings and positions in inches against the ft platform.
    let inches = d.join("in.csv");
    let mut m = Measurements::from_file(Path::new(data), &Default::default()).unwrap();
    m.scale_lengths(12.0);
    std::fs::write(&inches, m.to_csv()).unwrap();
    std::fs::write(&camp, "units = \"in\"\n").unwrap();
    let (code, doc, err) = run(&[
        "identify",
        "problems/fau.toml",
        inches.to_str().unwrap(),
        "--no-report",
        "--json",
        "--quiet",
        "--campaign",
        c,
    ]);
    assert_eq!(code, 0, "{err} {doc}");
    assert_eq!(doc["status"], "converged");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_library_reader_gives_the_error_and_hint_the_command_line_prints() {
    use stewart_opt::calibration::reading::{MeasurementReader, ReadingError};
    let d = tmp("reader");
    let platform = Platform::from_file(Path::new("problems/fau.toml")).unwrap();
    let mut data = measure(
        &truth(),
        &spread_poses(12, 5.8, 1.2, 0.7, 12.0, 3),
        None,
        &Noise::default(),
        0,
    )
    .unwrap();
    data.scale_lengths(304.8); // mm against a platform in ft
    let m = d.join("mm.csv");
    write(&data, &m);
    let e = MeasurementReader::for_platform(&platform, None)
        .read(&m)
        .unwrap_err();
    assert!(
        matches!(&e, ReadingError::Implausible { hint: Some(h), .. } if h.contains("unit as mm")),
        "{e:?}"
    );
    // the command line prints the library's message itself, as bad input
    let (code, _, stderr) = run(&[
        "identify",
        "problems/fau.toml",
        m.to_str().unwrap(),
        "--no-report",
    ]);
    assert_eq!(code, 2);
    assert!(stderr.contains(&e.to_string()), "{stderr}\nvs\n{e}");
    let (code, j, _) = run(&[
        "identify",
        "problems/fau.toml",
        m.to_str().unwrap(),
        "--no-report",
        "--json",
    ]);
    assert_eq!(code, 2);
    assert_eq!(j["error"]["kind"], "input");
    assert_eq!(
        j["error"]["message"].as_str().unwrap(),
        stewart_opt::input::short_numbers(&e.to_string())
    );
    // read in its unit, the library's hints on swapped columns are the
    // command line's warning
    let mut sw = data.clone();
    for r in &mut sw.rows {
        r.readings.swap_rows(0, 3);
    }
    let m2 = d.join("mm_swapped.csv");
    std::fs::write(&m2, format!("# units = mm\n{}", sw.to_csv())).unwrap();
    let reader = MeasurementReader::for_platform(&platform, None);
    let back = reader.read(&m2).unwrap();
    let model = ConventionalModel::new(&platform);
    let hints = reader.hints(&model, &back, false);
    assert_eq!(hints.swapped, Some((1, 4)));
    assert!(hints.unit.is_none(), "{hints:?}");
    let (_, _, stderr) = run(&[
        "identify",
        "problems/fau.toml",
        m2.to_str().unwrap(),
        "--no-report",
    ]);
    assert!(
        stderr.contains(&hints.text()),
        "{stderr}\nvs\n{}",
        hints.text()
    );
    let _ = std::fs::remove_dir_all(&d);
}
