//! The accuracy analysis when forward kinematics fails for some or all
//! draws (tolerances larger than the platform), and the caps on the work a
//! user can ask for: failures are counted in the library result, the text,
//! the JSON and the report; a source with no converged solve has no
//! statistic (null / `—`, never a number) and makes the command exit 1;
//! the caps end the command at once with exit 2 and the field named.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use stewart_opt::model::accurate::AccurateModel;
use stewart_opt::tolerance::{
    monte_carlo, AccuracyOptions, ErrorSource, PoseSet, PoseSetKind, ToleranceProblem, Tolerances,
};
use stewart_opt::{Platform, Pose, Unit};
#[path = "common/cli.rs"]
mod cli;
use cli::run_code as run;

fn dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn work() -> PathBuf {
    let d = std::env::temp_dir().join(format!("stewart-hostile-accuracy-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    // Tests run in parallel: copy under a unique name and rename into
    // place, so no test reads a half-copied platform file.
    let tmp = d.join(format!("fau.toml.{:?}", std::thread::current().id()));
    std::fs::copy(dir().join("problems/fau.toml"), &tmp).unwrap();
    std::fs::rename(&tmp, d.join("fau.toml")).unwrap();
    d
}

fn problem(name: &str, body: &str) -> PathBuf {
    let p = work().join(name);
    std::fs::write(
        &p,
        format!("platform = \"fau.toml\"\nseed = 1\nunits = \"in\"\n{body}"),
    )
    .unwrap();
    p
}

const X: &str = "[[trajectory]]\nname = \"X\"\nfrom = [-1.0, 0.0, 5.5, 0.0, 0.0, 0.0]\nto = [1.0, 0.0, 5.5, 0.0, 0.0, 0.0]\npoints = 5\n";

fn no_nan_or_inf(what: &str, text: &str) {
    let bad = text
        .split(|c: char| !c.is_ascii_alphanumeric())
        .find(|w| matches!(w.to_lowercase().as_str(), "nan" | "inf" | "infinity"));
    assert!(bad.is_none(), "{what} contains {bad:?}");
}

#[test]
fn library_counts_failures_and_gives_no_statistic_of_an_empty_set() {
    let platform = Platform::from_file(&dir().join("problems/fau.toml")).unwrap();
    let model = AccurateModel::new(&platform);
    // Offsets of up to ±2 ft on legs of 4.5–7.5 ft: no draw reaches the poses.
    let tol = Tolerances {
        offset: 2.0,
        ..Tolerances::dissertation(Unit::Ft).scaled(0.0)
    };
    let sets = vec![PoseSet::new(
        "p",
        PoseSetKind::Listed,
        vec![
            Pose::from_rpy_deg(0.0, 0.0, 5.5, 0.0, 0.0, 0.0),
            Pose::from_rpy_deg(0.5, 0.0, 5.5, 0.0, 0.0, 0.0),
        ],
    )];
    let opts = AccuracyOptions {
        draws: 6,
        rng_seed: 1,
        ..AccuracyOptions::default()
    };
    let sources = [ErrorSource::Offsets, ErrorSource::Joints];
    let mc = monte_carlo(&model, &tol, &sets, &sources, &opts, &()).unwrap();
    let off = mc.source(ErrorSource::Offsets).unwrap();
    assert_eq!(off.evaluations, 12);
    assert_eq!(off.failures, 12);
    assert_eq!(off.failed_draws, 6);
    assert_eq!(off.empty_poses, 2);
    assert!(off.max_abs.is_none() && !off.any_converged());
    for st in &off.sets[0].stats {
        assert_eq!((st.count, st.failures), (0, 6));
        assert!(st.errors.is_none());
    }
    assert!(off.sets[0].example.iter().all(Option::is_none));
    let first = off.first_failure.as_ref().unwrap();
    assert_eq!((first.draw, first.pose, first.set.as_str()), (0, 0, "p"));
    assert!(!first.reason.is_empty());
    assert!(mc
        .source(ErrorSource::Joints)
        .unwrap()
        .first_failure
        .is_none());
    // The joints source has zero tolerance here: every solve converges, to
    // the commanded pose.
    let j = mc.source(ErrorSource::Joints).unwrap();
    assert_eq!(j.failures, 0);
    assert!(j.max_abs.unwrap()[3] < 1e-9);
    assert!(mc.some_source_empty());
}

#[test]
fn all_draws_failing_exits_1_with_counts_and_no_statistic() {
    let p = problem(
        "all_fail.toml",
        // 30 in of leg offset (within the platform's size, 36 in, the
        // largest tolerance a file may give) puts every draw out of reach
        &format!("draws = 4\n[tolerances]\noffset = 30.0\n{X}"),
    );
    let out = work().join("all_fail_report");
    let _ = std::fs::remove_dir_all(&out);
    let (code, stdout, stderr) = run(&[
        "accuracy",
        p.to_str().unwrap(),
        "--quiet",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("no forward kinematics converged"),
        "{stderr}"
    );
    assert!(
        stderr.contains("offsets") && stderr.contains("20 of 20"),
        "{stderr}"
    );
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("one JSON object");
    let src = |n: &str| {
        v["sources"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["source"] == n)
            .unwrap()
            .clone()
    };
    for n in ["offsets", "all"] {
        let s = src(n);
        assert_eq!(s["failures"], 20, "{n}");
        assert_eq!(s["evaluations"], 20, "{n}");
        assert_eq!(s["failed_draws"], 4, "{n}");
        assert!(
            s["max_dl"].is_null() && s["max_dR_deg"].is_null(),
            "{n}: {s}"
        );
    }
    assert_eq!(src("base")["failures"], 0);
    no_nan_or_inf("stdout", &stdout);
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(readme.contains("Failed forward kinematics"), "{readme}");
    assert!(readme.contains("| offsets | — | — |"), "{readme}");
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let s: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert_eq!(s["length_unit"], "ft");
    assert_eq!(s["angle_unit"], "deg");
    let offsets = s["sources"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["source"] == "offsets")
        .unwrap();
    assert!(offsets["max_abs"].is_null());
    for f in ["README.md", "summary.json", "errors.csv"] {
        no_nan_or_inf(f, &std::fs::read_to_string(out.join(f)).unwrap());
    }
    // Text mode: the same exit code, counts and no number for an empty set.
    let (code, text, _) = run(&[
        "accuracy",
        p.to_str().unwrap(),
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(1));
    let line = text.lines().find(|l| l.starts_with("offsets")).unwrap();
    assert!(line.contains('—') && line.contains("20/20"), "{line}");
    no_nan_or_inf("text", &text);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn some_draws_failing_are_counted_and_the_rest_summarised() {
    // Base tolerances of a foot on a 3 ft base: most solves fail, some converge.
    let p = problem(
        "some_fail.toml",
        &format!("draws = 6\n[tolerances]\nbase_a = 12.0\noffset = 1.0\n{X}"),
    );
    let out = work().join("some_fail_report");
    let _ = std::fs::remove_dir_all(&out);
    let (code, stdout, stderr) = run(&[
        "accuracy",
        p.to_str().unwrap(),
        "--quiet",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let base = v["sources"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["source"] == "base")
        .unwrap()
        .clone();
    let failures = base["failures"].as_u64().unwrap();
    assert!(failures > 0 && failures < 30, "{base}");
    assert!(base["max_dl"].as_f64().unwrap() > 0.0);
    assert!(
        stderr.contains("warning: base: forward kinematics failed in"),
        "{stderr}"
    );
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(
        readme.contains(&format!("base: {failures} of 30 solves failed")),
        "{readme}"
    );
    no_nan_or_inf("stdout", &stdout);
    no_nan_or_inf("README", &readme);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn caps_refuse_huge_requests_before_any_work() {
    let ok = problem(
        "ok.toml",
        &format!("draws = 4\n[tolerances]\nplate = 0.01\n{X}"),
    );
    let start = Instant::now();
    let (code, _, stderr) = run(&[
        "accuracy",
        ok.to_str().unwrap(),
        "--draws",
        "10000001",
        "--quiet",
    ]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("--draws") && stderr.contains("10000000"),
        "{stderr}"
    );
    let (code, _, stderr) = run(&["accuracy", ok.to_str().unwrap(), "--draws", "0", "--quiet"]);
    assert_eq!(code, Some(2), "{stderr}");
    // Within the draw cap but beyond the cap on solves: refused at once.
    let (code, _, stderr) = run(&[
        "accuracy",
        ok.to_str().unwrap(),
        "--draws",
        "9000000",
        "--quiet",
    ]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("forward kinematics solves") && stderr.contains("100,000,000"),
        "{stderr}"
    );
    let grid = problem(
        "grid.toml",
        "draws = 4\n[tolerances]\nplate = 0.01\n[grid]\nx = [-1.0, 1.0, 1000]\ny = [-1.0, 1.0, 1000]\nz = [5.0, 6.0, 1000]\n",
    );
    let (code, _, stderr) = run(&["accuracy", grid.to_str().unwrap(), "--quiet"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("grid.toml:8") && stderr.contains("`grid`") && stderr.contains("100000"),
        "{stderr}"
    );
    assert!(start.elapsed() < Duration::from_secs(20));
}

#[test]
fn names_that_become_file_names_are_checked() {
    for (name, needle) in [
        ("../up", "trajectory[0].name"),
        ("a/b", "trajectory[0].name"),
        ("", "trajectory[0].name"),
        ("grid", "is taken"),
    ] {
        let body = format!("draws = 2\n[tolerances]\nplate = 0.01\n[[trajectory]]\nname = \"{name}\"\nfrom = [-1.0, 0.0, 5.5, 0.0, 0.0, 0.0]\nto = [1.0, 0.0, 5.5, 0.0, 0.0, 0.0]\npoints = 3\n");
        let e = ToleranceProblem::from_toml_str(
            &format!("platform = \"fau.toml\"\n{body}"),
            &dir().join("problems/x.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains(needle) && e.contains("x.toml:"), "{name}: {e}");
    }
    let twice = format!("draws = 2\n[tolerances]\nplate = 0.01\n{X}{X}");
    let e = ToleranceProblem::from_toml_str(
        &format!("platform = \"fau.toml\"\n{twice}"),
        &dir().join("problems/x.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("trajectory[1].name") && e.contains("is taken"),
        "{e}"
    );
}

/// Bad problem files: exit code 2, the field and the line named, no panic.
#[test]
fn bad_problem_files_exit_2_naming_the_field() {
    let t = "[tolerances]\nplate = 0.01\n";
    let many: String = (0..1001)
        .map(|i| format!("[[trajectory]]\nname = \"t{i}\"\nfrom = [-1.0, 0.0, 5.5, 0.0, 0.0, 0.0]\nto = [1.0, 0.0, 5.5, 0.0, 0.0, 0.0]\npoints = 2\n"))
        .collect();
    let cases: Vec<(String, &str)> = vec![
        (format!("draws = 0\n{t}{X}"), "draws"),
        (format!("draws = 10000001\n{t}{X}"), "draws"),
        (format!("draws = -3\n{t}{X}"), ":4: field `draws`: invalid value: integer `-3`"),
        (format!("draws = 2\n[tolerances]\nplate = -0.01\n{X}"), "tolerances.plate"),
        (format!("draws = 2\n[tolerances]\noffset = nan\n{X}"), "tolerances.offset"),
        (format!("draws = 2\n[tolerances]\nbase_a = inf\n{X}"), "tolerances.base_a"),
        (format!("draws = 2\n[tolerances]\njoint_angle = 720.0\n{X}"), "tolerances.joint_angle"),
        (format!("draws = 2\n[tolerances]\nbase_alpha = 91.0\n{X}"), "tolerances.base_alpha"),
        (format!("draws = 2\n[tolerances]\nplates = 0.01\n{X}"), "plates"),
        (format!("draws = 2\n{t}[[trajectory]]\nname = \"X\"\nfrom = [-1.0, 0.0, 5.5, 0.0, 0.0, 0.0]\nto = [1.0, 0.0, 5.5, 0.0, 0.0, 0.0]\npoints = 1\n"), "trajectory[0].points"),
        (format!("draws = 2\n{t}[[trajectory]]\nname = \"X\"\nfrom = [-1.0, 0.0, 5.5, 0.0, 0.0, 0.0]\nto = [1.0, 0.0, 5.5, 0.0, 0.0, 0.0]\npoints = 100001\n"), "trajectory[0].points"),
        (format!("draws = 2\n{t}[[trajectory]]\nname = \"X\"\nfrom = [-1.0, 0.0, nan, 0.0, 0.0, 0.0]\nto = [1.0, 0.0, 5.5, 0.0, 0.0, 0.0]\npoints = 3\n"), "trajectory[0].from"),
        (format!("draws = 2\n{t}[[trajectory]]\nname = \"X\"\nfrom = [-1.0, 0.0, 5.5, 0.0, 0.0]\nto = [1.0, 0.0, 5.5, 0.0, 0.0, 0.0]\npoints = 3\n"), ":9: field `trajectory[0].from`: invalid length 5"),
        (format!("draws = 2\n{t}[[trajectory]]\nname = \"X\\u0000\"\nfrom = [-1.0, 0.0, 5.5, 0.0, 0.0, 0.0]\nto = [1.0, 0.0, 5.5, 0.0, 0.0, 0.0]\npoints = 3\n"), "trajectory[0].name"),
        (format!("draws = 2\n{t}[grid]\nx = [1.0, -1.0, 3]\ny = [0.0, 0.0, 1]\nz = [5.5, 5.5, 1]\n"), "grid.x"),
        (format!("draws = 2\n{t}[grid]\nx = [-1.0, 1.0, 2.5]\ny = [0.0, 0.0, 1]\nz = [5.5, 5.5, 1]\n"), "grid.x"),
        (format!("draws = 2\n{t}[grid]\nx = [-1.0, 1.0, 3]\ny = [0.0, 0.0, 0]\nz = [5.5, 5.5, 1]\n"), "grid.y"),
        (format!("draws = 2\n{t}[grid]\nx = [-1.0, 1.0, 3]\ny = [0.0, 0.0, 1]\nz = [5.5, 1e400, 1]\n"), ":10: field `grid.z`: floating-point number overflowed"),
        (format!("draws = 2\n{t}[grid]\nx = [-1.0, 1.0, 3]\ny = [0.0, 0.0, 1]\nz = [5.5, 5.5, 1]\nrpy = [0.0, 1000.0, 0.0]\n"), "grid.rpy"),
        (format!("draws = 2\n{t}[grid]\nx = [-1.0, 1.0, 300]\ny = [-1.0, 1.0, 300]\nz = [5.0, 6.0, 300]\n"), "`grid`"),
        (format!("draws = 2\n{t}"), "trajectory"),
        (format!("draws = 2\n{t}{many}"), "at most 1000 trajectories"),
        (format!("draws = 2\n{t}{X}[extra]\nfoo = 1\n"), "unknown field `extra`"),
    ];
    for (i, (body, needle)) in cases.iter().enumerate() {
        let p = problem(&format!("bad{i}.toml"), body);
        let (code, stdout, stderr) = run(&["accuracy", p.to_str().unwrap(), "--quiet"]);
        assert_eq!(code, Some(2), "case {i} ({needle}): {stderr}");
        assert!(
            stderr.contains(needle) && stderr.contains(&format!("bad{i}.toml")),
            "case {i}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "case {i}: {stderr}");
        assert!(stdout.is_empty(), "case {i}: {stdout}");
    }
}
