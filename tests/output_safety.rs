//! Output safety (issue 8, class 4): a folder holding a user's file is
//! refused without `--force` and nothing in it changes; a bad output path is
//! found before any work and nothing is written; a folder this program wrote
//! (its marker) is written again; writes leave no temporary files.

use std::path::{Path, PathBuf};
#[path = "common/cli.rs"]
mod cli;
use cli::output as run;

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("stewart-opt-out-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A quick workspace problem (one orientation, coarse) next to its platform.
fn problem(dir: &Path) -> PathBuf {
    let platform = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/standard.toml");
    let p = dir.join("quick.toml");
    std::fs::write(
        &p,
        format!(
            "name = \"quick\"\nplatform = {:?}\n\n[workspace]\ntolerance = 1e-2\nazimuth = 8\nslices = [5.0]\n",
            platform.display().to_string()
        ),
    )
    .unwrap();
    p
}

fn listing(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let bytes = std::fs::read(e.path()).unwrap_or_default();
            (e.file_name().to_string_lossy().into_owned(), bytes)
        })
        .collect();
    v.sort();
    v
}

#[test]
fn a_folder_with_a_users_file_is_refused_without_force() {
    let dir = scratch("user");
    let p = problem(&dir);
    let out = dir.join("mine");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("README.md"), "my own notes").unwrap();
    let before = listing(&out);
    for json in [false, true] {
        let mut args = vec![
            "workspace",
            p.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        if json {
            args.push("--json");
        }
        let o = run(&args);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("--force") && err.contains("mine"), "{err}");
        if json {
            let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            assert_eq!(v["error"]["kind"], "output");
            assert_eq!(v["error"]["file"], out.to_str().unwrap());
        }
        assert_eq!(listing(&out), before, "nothing in the folder may change");
    }
    // The same for sweep.
    let o = run(&["sweep", p.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(listing(&out), before);

    // With --force the report is written and the user's other files stay.
    std::fs::write(out.join("keep.txt"), "keep me").unwrap();
    let o = run(&[
        "workspace",
        p.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--force",
        "--quiet",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(out.join("keep.txt")).unwrap(),
        "keep me"
    );
    assert!(out.join("workspace.json").exists());
    assert!(out.join(".stewart-opt-report").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_folder_this_program_wrote_is_written_again() {
    let dir = scratch("again");
    let p = problem(&dir);
    let out = dir.join("report");
    for _ in 0..2 {
        let o = run(&[
            "workspace",
            p.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let names: Vec<String> = listing(&out).into_iter().map(|(n, _)| n).collect();
    assert!(names.iter().any(|n| n == "README.md") && names.iter().any(|n| n == "index.json"));
    assert!(
        names
            .iter()
            .all(|n| !n.contains(".tmp") && !n.contains("probe")),
        "temporary files left: {names:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn nothing_is_written_when_the_output_path_is_bad() {
    let dir = scratch("bad");
    let p = problem(&dir);
    let file = dir.join("a_file");
    std::fs::write(&file, "x").unwrap();
    let under_file = file.join("sub");
    let ro = dir.join("read_only");
    std::fs::create_dir_all(&ro).unwrap();
    let mut perms = std::fs::metadata(&ro).unwrap().permissions();
    use std::os::unix::fs::PermissionsExt;
    perms.set_mode(0o555);
    std::fs::set_permissions(&ro, perms).unwrap();
    // root can write anywhere: the read-only case only counts when the probe fails
    let root = std::fs::write(ro.join("probe"), b"").is_ok();
    let _ = std::fs::remove_file(ro.join("probe"));
    let mut bad = vec![
        file.clone(),
        under_file,
        PathBuf::from("/proc/stewart-opt/x"),
    ];
    if !root {
        bad.push(ro.join("new"));
    }
    let before = listing(&dir);
    for out in &bad {
        for cmd in ["workspace", "sweep"] {
            let t = std::time::Instant::now();
            let o = run(&[
                cmd,
                p.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--json",
            ]);
            assert_eq!(
                o.status.code(),
                Some(2),
                "{cmd} {}: {}",
                out.display(),
                String::from_utf8_lossy(&o.stderr)
            );
            let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            assert_eq!(v["error"]["kind"], "output", "{v}");
            // found before the work: well under the time of the computation
            assert!(t.elapsed().as_secs_f64() < 2.0);
        }
    }
    assert_eq!(listing(&dir), before, "nothing may be written");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
    let mut perms = std::fs::metadata(&ro).unwrap().permissions();
    perms.set_mode(0o755);
    std::fs::set_permissions(&ro, perms).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}
