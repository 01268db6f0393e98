//! The `identify` and `observe` commands end to end: JSON keys, exit codes,
//! messages naming file, line and field, and files never overwritten.

use std::path::PathBuf;
#[path = "common/cli.rs"]
mod cli;
use cli::run;

fn tmp(name: &str) -> PathBuf {
    cli::tmp("calib-cli", name)
}

#[test]
fn identify_case1_json_and_parameter_file_round_trip() {
    let d = tmp("case1");
    let params = d.join("identified.toml");
    let out = d.join("report");
    let (code, stdout, stderr) = run(&[
        "identify",
        "problems/fau.toml",
        "problems/calibration_case1/measurements.csv",
        "--truth",
        "problems/calibration_case1/truth.toml",
        "--json",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--out-params",
        params.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    for key in [
        "parameters",
        "std_errors",
        "rank",
        "condition_number",
        "iterations",
        "residual_rms_before",
        "residual_rms_after",
        "status",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["status"], "converged");
    assert_eq!(v["rank"], 42);
    assert_eq!(v["parameters"].as_object().unwrap().len(), 42);
    for f in [
        "README.md",
        "identify_convergence.svg",
        "identify_errors.svg",
        "identify_parameters.csv",
        "identify.json",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // The written file is read by the other commands and equals the truth.
    let truth = std::fs::read_to_string("problems/calibration_case1/truth.toml").unwrap();
    let value = |text: &str, key: &str| -> f64 {
        text.lines()
            .find(|l| l.starts_with(&format!("{key} =")))
            .unwrap()
            .split('=')
            .nth(1)
            .unwrap()
            .trim()
            .parse()
            .unwrap()
    };
    let written = std::fs::read_to_string(&params).unwrap();
    for key in ["b1x", "p3z", "off6"] {
        assert!(
            (value(&written, key) - value(&truth, key)).abs() < 1e-9,
            "{key}"
        );
    }
    let (code, _, stderr) = run(&[
        "ik",
        "problems/fau.toml",
        "--params",
        params.to_str().unwrap(),
        "--pose",
        "0,0,5.5,0,0,0",
    ]);
    assert_eq!(code, 0, "{stderr}");
    // Never overwritten.
    let (code, _, stderr) = run(&[
        "identify",
        "problems/fau.toml",
        "problems/calibration_case1/measurements.csv",
        "--out",
        out.to_str().unwrap(),
        "--out-params",
        params.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(stderr.contains("never overwritten"), "{stderr}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_inputs_exit_2_naming_file_line_and_field() {
    let d = tmp("bad");
    let m = d.join("m.csv");
    let text = std::fs::read_to_string("problems/calibration_case1/measurements.csv").unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    lines[3] = lines[3].replacen(',', ",abc", 1);
    std::fs::write(&m, lines.join("\n")).unwrap();
    let out = d.join("r");
    let (code, _, stderr) = run(&[
        "identify",
        "problems/fau.toml",
        m.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("m.csv:4:") && stderr.contains("`y`"),
        "{stderr}"
    );
    let (code, _, stderr) = run(&[
        "identify",
        "problems/fau.toml",
        "problems/calibration_case1/measurements.csv",
        "--free",
        "b*z,nope",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(stderr.contains("`nope`"), "{stderr}");
    // A folder that stewart-opt did not make is refused before any work.
    let foreign = d.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
    let (code, _, stderr) = run(&[
        "observe",
        "problems/fau.toml",
        "--poses",
        "problems/calibration_case1/poses.csv",
        "--out",
        foreign.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("--out") && stderr.contains("did not write"),
        "{stderr}"
    );
    assert_eq!(std::fs::read_dir(&foreign).unwrap().count(), 1);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn observe_json_has_the_issue_keys() {
    let d = tmp("observe");
    let out = d.join("r");
    let (code, stdout, stderr) = run(&[
        "observe",
        "problems/fau.toml",
        "--poses",
        "problems/calibration_case1/poses.csv",
        "--model",
        "accurate",
        "--free",
        "leg2.*",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    for key in [
        "rank",
        "singular_values",
        "threshold",
        "condition_number",
        "indices",
        "null_space",
        "base_set",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    let s: Vec<f64> = v["singular_values"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(s.windows(2).all(|w| w[0] >= w[1]));
    assert!(v["rank"].as_u64().unwrap() < 22);
    assert!(v["condition_number"].is_null());
    for k in ["O1", "O2", "O3", "O4", "O5"] {
        assert!(v["indices"][k].is_number());
    }
    assert!(v["null_space"][0]
        .as_object()
        .unwrap()
        .keys()
        .all(|k| k.starts_with("leg2.")));
    assert!(out.join("observe_spectrum.svg").exists() && out.join("README.md").exists());
    let _ = std::fs::remove_dir_all(&d);
}

/// A pass of the noise estimation that reaches the iteration limit ends the
/// passes; the answer's status is judged by its remaining step, but the run
/// says that the noise was not re-estimated to its tolerance (the shipped
/// 132-parameter Case 2 run with `--max-iterations 5`). With the default
/// limit every pass converges within it, the noise estimated or given
/// (issue 16 item 3: the first pass took all 50 iterations before the
/// solver's statistical stop), exit 0.
#[test]
fn a_noise_pass_stopped_by_the_iteration_limit_is_said() {
    let base = [
        "identify",
        "problems/fau.toml",
        "problems/calibration_case2/measurements.csv",
        "--model",
        "accurate",
        "--free",
        "leg*.*",
        "--regularise",
        "tikhonov",
        "--tolerances",
        "problems/tolerances.toml",
        "--no-report",
        "--json",
    ];
    let warned = |extra: &[&str]| {
        let mut args = base.to_vec();
        args.extend_from_slice(extra);
        let (code, stdout, stderr) = run(&args);
        let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        let v = if v["result"].is_object() {
            &v["result"]
        } else {
            &v
        };
        let w = v["warnings"].as_array().unwrap();
        let limit = w.iter().any(|s| {
            s.as_str()
                .unwrap()
                .contains("of the noise estimation reached the iteration limit")
        });
        (code, limit, format!("{stdout}{stderr}"))
    };
    let (code, limit, out) = warned(&[]);
    assert_eq!(code, 0, "{out}");
    assert!(!limit, "{out}");
    let (_, limit, out) = warned(&["--max-iterations", "5"]);
    assert!(limit, "{out}");
    let (code, limit, out) = warned(&[
        "--noise-position",
        "1.1547e-4",
        "--noise-rotation-deg",
        "0.016454",
    ]);
    assert_eq!(code, 0, "{out}");
    assert!(!limit, "{out}");
}
