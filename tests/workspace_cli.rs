//! The `workspace` and `sweep` commands: one JSON object on stdout, the
//! report folder, and exit code 2 with file, field and line for bad input.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stewart-opt"))
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("stewart-ws-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn workspace_json_and_report() {
    let out = temp("ws");
    let o = bin()
        .args([
            "workspace",
            "problems/standard_workspace.toml",
            "--json",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("exactly one JSON object");
    let vol = v["volume"].as_f64().unwrap();
    let err = v["volume_error"].as_f64().unwrap();
    assert!(
        (vol - 52.434).abs() < err + 0.02 && err < 1e-3 * vol,
        "{vol} ± {err}"
    );
    assert!(
        (v["z_min"].as_f64().unwrap() - 4.0057).abs() < 1e-3
            && (v["z_max"].as_f64().unwrap() - 7.2143).abs() < 1e-3
    );
    for f in [
        "README.md",
        "workspace.json",
        "section_xz.svg",
        "section_yz.svg",
        "slices_xy.csv",
        "boundary_3d.svg",
        "slice_xy_0.svg",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(readme.contains("[section_xz.svg](section_xz.svg)") && readme.contains("one by one"));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn sweep_runs_one_study() {
    let out = temp("sw");
    let o = bin()
        .args([
            "sweep",
            "problems/standard_sweeps.toml",
            "--only",
            "fig_2_14_rotation_z",
            "--json",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        v["sweeps"][0]["first_violation_deg"][0].as_f64(),
        Some(164.0)
    );
    assert!(
        out.join("fig_2_14_rotation_z.svg").is_file()
            && out.join("fig_2_14_rotation_z.csv").is_file()
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_problem_is_exit_code_2_with_file_field_and_line() {
    let dir = temp("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let platform = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/standard.toml");
    let file = dir.join("bad.toml");
    std::fs::write(
        &file,
        format!(
            "name = \"x\"\nplatform = {:?}\n\n[workspace]\ntolerance = 2.0\n",
            platform.display().to_string()
        ),
    )
    .unwrap();
    let o = bin()
        .arg("workspace")
        .arg(&file)
        .arg("--json")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    // With --json the error is one JSON object on stdout (issue 8, class 7).
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["error"]["field"], "workspace.tolerance");
    assert_eq!(j["error"]["line"], 5);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("bad.toml:5") && e.contains("workspace.tolerance") && e.contains("[1e-6, 0.5)"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
