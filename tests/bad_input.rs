//! Bad input on the command line: a clear message naming the file, the field
//! (and line), exit code 2, and never a panic.

use std::path::PathBuf;
#[path = "common/cli.rs"]
mod cli;
use cli::output as run;

const GOOD: &str = r#"name = "t"
units = "in"

[geometry]
Rb = 3.0
Rp = 1.0
alpha_b = 30.0
alpha_p = 15.0

[limits]
Lmin = 4.5
Lmax = 7.5
theta_b_max = 45.0
theta_p_max = 45.0
D = 0.1
"#;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("stewart-opt-bad-input-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(name: &str, text: &str) -> PathBuf {
    let p = dir().join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Run `ik` on a platform file made from `text`; expect exit 2 and a message with all of `needles`.
fn rejects(name: &str, text: &str, needles: &[&str]) {
    let p = write(name, text);
    let out = run(&["ik", p.to_str().unwrap(), "--pose", "0,0,5,0,0,0"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{name}: {err}");
    assert!(!err.contains("panicked"), "{name}: {err}");
    assert!(
        err.contains(name),
        "{name}: message must name the file: {err}"
    );
    for n in needles {
        assert!(err.contains(n), "{name}: message must contain '{n}': {err}");
    }
    assert!(out.stdout.is_empty(), "{name}: nothing on stdout");
}

#[test]
fn good_file_is_accepted() {
    let p = write("good.toml", GOOD);
    let out = run(&["ik", p.to_str().unwrap(), "--pose", "0,0,5,0,0,0", "--json"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["units"], "in");
}

#[test]
fn lmin_not_below_lmax() {
    rejects(
        "lmin.toml",
        &GOOD.replace("Lmin = 4.5", "Lmin = 7.5"),
        &["limits.Lmin", ":11", "less than limits.Lmax"],
    );
}

#[test]
fn non_positive_radius() {
    rejects(
        "radius.toml",
        &GOOD.replace("Rp = 1.0", "Rp = -1.0"),
        &["geometry.Rp", ":6", "> 0"],
    );
    rejects(
        "radius0.toml",
        &GOOD.replace("Rb = 3.0", "Rb = 0.0"),
        &["geometry.Rb", ":5"],
    );
}

#[test]
fn not_a_number() {
    rejects(
        "nan.toml",
        &GOOD.replace("Lmax = 7.5", "Lmax = nan"),
        &["limits.Lmax", ":12", "finite"],
    );
    rejects(
        "inf.toml",
        &GOOD.replace("D = 0.1", "D = inf"),
        &["limits.D", ":15", "finite"],
    );
}

#[test]
fn unknown_field() {
    rejects(
        "unknown.toml",
        &GOOD.replace("Rp = 1.0", "Rp = 1.0\nRq = 2.0"),
        &["Rq", ":7", "unknown field"],
    );
    rejects(
        "unknown_section.toml",
        &format!("{GOOD}\n[extra]\nx = 1\n"),
        &["extra", "unknown field"],
    );
}

#[test]
fn unknown_unit() {
    rejects(
        "unit.toml",
        &GOOD.replace("units = \"in\"", "units = \"cm\""),
        &["cm", ":2", "ft"],
    );
}

#[test]
fn alpha_out_of_range() {
    rejects(
        "alpha.toml",
        &GOOD.replace("alpha_b = 30.0", "alpha_b = 60.0"),
        &["geometry.alpha_b", ":7", "between 0 and 60"],
    );
}

fn explicit(b2: &str) -> String {
    format!(
        r#"name = "e"
units = "mm"

[geometry]
b1 = [100.0, 0.0, 0.0]
b2 = {b2}
b3 = [-50.0, 86.0, 0.0]
b4 = [-50.0, -86.0, 0.0]
b5 = [0.0, -100.0, 0.0]
b6 = [50.0, -86.0, 0.0]
p1 = [30.0, 0.0, 0.0]
p2 = [15.0, 26.0, 0.0]
p3 = [-15.0, 26.0, 0.0]
p4 = [-30.0, 0.0, 0.0]
p5 = [-15.0, -26.0, 0.0]
p6 = [15.0, -26.0, 0.0]

[limits]
S = 100.0
C = 50.0
theta_b_max = 40.0
theta_p_max = 40.0
D = 5.0
"#
    )
}

#[test]
fn explicit_joints_and_stroke_are_accepted() {
    let p = write("explicit.toml", &explicit("[50.0, 86.0, 0.0]"));
    let out = run(&[
        "check",
        p.to_str().unwrap(),
        "--pose",
        "0,0,180,0,0,0",
        "--json",
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // Lmin = S + C = 150, Lmax = 2S + C = 250 (eqs. 2.16-2.17)
    let m = &v["results"][0]["margins"];
    let lmin = m
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["name"] == "leg_min[1]")
        .unwrap();
    assert_eq!(lmin["limit"], 150.0);
    let lmax = m
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["name"] == "leg_max[1]")
        .unwrap();
    assert_eq!(lmax["limit"], 250.0);
}

#[test]
fn coincident_joints() {
    rejects(
        "coincident.toml",
        &explicit("[100.0, 0.0, 0.0]"),
        &["geometry.b2", "coincides with geometry.b1", ":6"],
    );
}

#[test]
fn incomplete_or_mixed_geometry() {
    let text = explicit("[50.0, 86.0, 0.0]").replace("p6 = [15.0, -26.0, 0.0]\n", "");
    rejects("missing_p6.toml", &text, &["geometry.p6", "is missing"]);
    let text = explicit("[50.0, 86.0, 0.0]").replace("[geometry]", "[geometry]\nRb = 3.0");
    rejects("mixed.toml", &text, &["geometry", "not both"]);
    let text = explicit("[50.0, 86.0, 0.0]").replace("S = 100.0", "Lmin = 100.0");
    rejects("mixed_limits.toml", &text, &["limits", "not both"]);
}

fn with_directions(np3: &str) -> String {
    let mut s = GOOD.to_string();
    s.push_str("\n[joints]\nmounting = \"explicit\"\n");
    for i in 1..=6 {
        s.push_str(&format!("nb{i} = [0.0, 0.0, 1.0]\n"));
    }
    for i in 1..=6 {
        if i == 3 {
            s.push_str(&format!("np3 = {np3}\n"));
        } else {
            s.push_str(&format!("np{i} = [0.0, 0.6, 0.8]\n"));
        }
    }
    s
}

#[test]
fn explicit_directions() {
    let p = write("dirs.toml", &with_directions("[0.0, 0.0, 1.0]"));
    let out = run(&["check", p.to_str().unwrap(), "--pose", "0,0,5,0,0,0"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    rejects(
        "nonunit.toml",
        &with_directions("[0.0, 0.0, 2.0]"),
        &["joints.np3", "unit vector", ":27"],
    );
    rejects(
        "zero.toml",
        &with_directions("[0.0, 0.0, 0.0]"),
        &["joints.np3", "zero vector"],
    );
    rejects(
        "no_dirs.toml",
        &format!("{GOOD}\n[joints]\nmounting = \"explicit\"\n"),
        &["joints.nb1", "is missing"],
    );
    rejects(
        "bad_mounting.toml",
        &format!("{GOOD}\n[joints]\nmounting = \"sideways\"\n"),
        &["sideways", "normal", "nominal", "explicit"],
    );
}

#[test]
fn syntax_error_has_a_line() {
    rejects(
        "syntax.toml",
        &GOOD.replace("Lmax = 7.5", "Lmax = = 7.5"),
        &[":12"],
    );
}

#[test]
fn missing_file() {
    let out = run(&["ik", "/nonexistent/platform.toml", "--pose", "0,0,5,0,0,0"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("/nonexistent/platform.toml") && err.contains("cannot read"),
        "{err}"
    );
}

#[test]
fn bad_pose_and_legs_arguments() {
    let p = write("args.toml", GOOD);
    let p = p.to_str().unwrap();
    for (args, needle) in [
        (vec!["ik", p, "--pose", "0,0,5"], "expected 6"),
        (
            vec!["ik", p, "--pose", "0,0,five,0,0,0"],
            "`z` is not a number",
        ),
        (vec!["ik", p, "--pose", "0,0,NaN,0,0,0"], "must be finite"),
        (vec!["ik", p], "give exactly one of --pose"),
        (vec!["fk", p, "--legs", "5,5,5,5,5"], "expected 6"),
        (
            vec!["fk", p, "--legs", "5,5,5,5,5,5", "--tolerance", "0"],
            "--tolerance",
        ),
        (
            vec!["check", p, "--pose", "1,2,3,4,5,6", "--poses", "x.csv"],
            "exactly one",
        ),
        (
            vec!["ik", p, "--pose", "0,0,5,0,0,0", "--params", "x.toml"],
            "--params",
        ),
        (vec!["frobnicate", p], "unrecognized subcommand"),
    ] {
        let out = run(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn bad_csv_files() {
    let p = write("csv.toml", GOOD);
    let p = p.to_str().unwrap();
    let cases = [
        (
            "cols.csv",
            "x,y,z,roll_deg,pitch_deg\n0,0,5,0,0\n",
            "missing column `yaw_deg`",
        ),
        (
            "extra.csv",
            "x,y,z,roll_deg,pitch_deg,yaw_deg,w\n0,0,5,0,0,0,1\n",
            "unknown column `w`",
        ),
        (
            "value.csv",
            "x,y,z,roll_deg,pitch_deg,yaw_deg\n0,0,5,0,0,0\n0,0,abc,0,0,0\n",
            ":3: column `z`",
        ),
        (
            "short.csv",
            "x,y,z,roll_deg,pitch_deg,yaw_deg\n0,0,5,0,0\n",
            ":2",
        ),
        (
            "empty.csv",
            "x,y,z,roll_deg,pitch_deg,yaw_deg\n",
            "no data rows",
        ),
    ];
    for (name, text, needle) in cases {
        let f = write(name, text);
        let out = run(&["ik", p, "--poses", f.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(name) && err.contains(needle), "{name}: {err}");
    }
    let f = write("legs.csv", "l1,l2,l3,l4,l5\n5,5,5,5,5\n");
    let out = run(&["fk", p, "--lengths", f.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing column `l6`"));
}

#[test]
fn failed_forward_kinematics_exits_1_with_residual() {
    let p = write("fail.toml", GOOD);
    let out = run(&[
        "fk",
        p.to_str().unwrap(),
        "--legs",
        "40,5,5,5,5,5",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["failures"], 1);
    assert_eq!(v["results"][0]["status"], "failed");
    let e = v["results"][0]["error"].as_str().unwrap();
    assert!(e.contains("residual"), "{e}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("failed"));
}
