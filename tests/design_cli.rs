//! `stewart-opt design`: one JSON object with the documented keys, a
//! platform file every command reads, the report folder, and exit code 2
//! (before any work) for bad problems and output paths.

use std::path::PathBuf;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stewart-opt"))
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("stewart-design-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn small_problem(dir: &std::path::Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems");
    std::fs::copy(root.join("standard.toml"), dir.join("standard.toml")).unwrap();
    let f = dir.join("small.toml");
    std::fs::write(
        &f,
        "name = \"small\"\nplatform = \"standard.toml\"\n[variables]\nRp = { min = 0.6, max = 2.0 }\nalpha_p = { min = 5.0, max = 55.0 }\n[constraints]\njoint_gap = 0.25\n[solver]\nstarts = 2\n",
    )
    .unwrap();
    f
}

#[test]
fn design_json_platform_file_and_report() {
    let dir = temp("ok");
    let f = small_problem(&dir);
    let out = dir.join("report");
    let o = bin()
        .args(["design", "--json", "--quiet", "--out"])
        .arg(&out)
        .arg(&f)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("exactly one JSON object");
    for key in [
        "status",
        "volume",
        "volume_error",
        "start_volume",
        "variables",
        "iterations",
        "active",
        "local_optima",
        "design_file",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    let vol = v["volume"].as_f64().unwrap();
    assert!(vol > v["start_volume"].as_f64().unwrap());
    assert!(v["variables"]["Rp"].as_f64().is_some());
    assert_eq!(v["local_optima"].as_array().unwrap().len(), 2);
    // the work estimate: starts x iterations, counted before the run
    let e = &v["estimate"];
    assert!(e["units"].as_u64().unwrap() >= 2, "{e}");
    assert!(e["seconds"].as_f64().unwrap().is_finite());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(!text.contains("NaN") && !text.contains("inf"));
    // the platform file is read by the other commands, and its workspace is
    // the reported volume
    let design = PathBuf::from(v["design_file"].as_str().unwrap());
    let o = bin()
        .args(["platform", "--json"])
        .arg(&design)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = bin()
        .args(["ik", "--pose", "0,0,5,0,0,0"])
        .arg(&design)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let p = stewart_opt::Platform::from_file(&design).unwrap();
    let r = stewart_opt::workspace::volume(
        &p,
        &stewart_opt::workspace::OrientationSet::identity(),
        &stewart_opt::workspace::VolumeOptions::default(),
    )
    .unwrap();
    assert!(
        (r.volume - vol).abs() <= 1e-9 * vol,
        "{} vs {vol}",
        r.volume
    );
    for f in [
        "README.md",
        "design.json",
        "convergence.csv",
        "section_xz.svg",
        "slice_xy.svg",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // a second run into its own folder is allowed
    let o = bin()
        .args(["design", "--quiet", "--out"])
        .arg(&out)
        .arg(&f)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_users_folder_or_file_is_refused_before_any_work() {
    let dir = temp("refuse");
    let f = small_problem(&dir);
    let user = dir.join("mine");
    std::fs::create_dir_all(&user).unwrap();
    std::fs::write(user.join("README.md"), "my notes").unwrap();
    let o = bin()
        .args(["design", "--quiet", "--out"])
        .arg(&user)
        .arg(&f)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--out"));
    assert_eq!(
        std::fs::read_to_string(user.join("README.md")).unwrap(),
        "my notes"
    );
    assert_eq!(std::fs::read_dir(&user).unwrap().count(), 1);
    let file = dir.join("a_file");
    std::fs::write(&file, "x").unwrap();
    let o = bin()
        .args(["design", "--quiet", "--out"])
        .arg(&file)
        .arg(&f)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_problem_exits_2_naming_file_field_and_line() {
    let dir = temp("bad");
    let _ = small_problem(&dir);
    let f = dir.join("bad.toml");
    std::fs::write(
        &f,
        "name = \"bad\"\nplatform = \"standard.toml\"\n[variables]\nRb = { min = 3.0, max = 2.0 }\n",
    )
    .unwrap();
    let o = bin().args(["design", "--quiet"]).arg(&f).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("bad.toml:4") && e.contains("variables.Rb.min"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_infeasible_design_exits_1_without_a_platform_file() {
    // no platform of the box has 1/κ ≥ 0.95 at every pose of the sample
    let dir = temp("infeasible");
    std::fs::create_dir_all(&dir).unwrap();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems");
    std::fs::copy(root.join("standard.toml"), dir.join("standard.toml")).unwrap();
    let f = dir.join("inf.toml");
    std::fs::write(
        &f,
        "name = \"inf\"\nplatform = \"standard.toml\"\n[variables]\nRp = { min = 0.6, max = 2.0 }\n[constraints]\nsample_inverse_condition = 0.95\n[solver]\nstarts = 1\nmax_iterations = 5\n",
    )
    .unwrap();
    let out = dir.join("report");
    let o = bin()
        .args(["design", "--quiet", "--out"])
        .arg(&out)
        .arg(&f)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("infeasible"), "{err}");
    assert!(!out.join("design.toml").exists());
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(
        readme.contains("infeasible") && readme.contains("no platform file"),
        "{readme}"
    );
}
