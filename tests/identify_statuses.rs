//! Every `identify` status, what it exits with and what it writes (issue
//! 20, class 4; issue 16 item 7), against the README's own sentence: the
//! successes (`converged`, `converged-regularised`) exit 0 and write
//! `--out-params` as given; the failures (`not-converged`,
//! `rank-deficient`, `failed`) exit 1, print their result beside the error
//! (`--json`) and write the parameters under `NAME.not-converged.toml`; bad
//! input is refused (exit 2) before any solve and writes neither.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
#[path = "common/cli.rs"]
mod cli;
use cli::BIN;

fn tmp(name: &str) -> PathBuf {
    cli::tmp("statuses", name)
}

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
const CASE2: &str = "problems/calibration_case2/measurements.csv";

/// Case 2 with the readings of its first six rows off by 0.3 ft (row k's
/// leg k): the start is consistent, but the fit's steps reach readings the
/// forward kinematics cannot meet (a model evaluation fails mid-solve).
fn spoiled(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(Path::new(ROOT).join(CASE2)).unwrap();
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        if i == 0 || i > 6 || line.is_empty() {
            out.push_str(line);
        } else {
            let mut c: Vec<String> = line.split(',').map(str::to_string).collect();
            let v: f64 = c[5 + i].parse().unwrap();
            c[5 + i] = format!("{:?}", v + 0.3);
            out.push_str(&c.join(","));
        }
        out.push('\n');
    }
    let p = dir.join("spoiled.csv");
    std::fs::write(&p, out).unwrap();
    p
}

struct Outcome {
    code: i32,
    json: Value,
    written: bool,
    not_converged_written: bool,
}

fn identify(dir: &Path, measurements: &str, extra: &[&str]) -> Outcome {
    let p = dir.join("params.toml");
    let o = Command::new(BIN)
        .args(["identify", "problems/fau.toml", measurements])
        .args(extra)
        .args(["--no-report", "--json", "--quiet", "--out-params"])
        .arg(&p)
        .current_dir(ROOT)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    Outcome {
        code: o.status.code().unwrap_or(-1),
        json: serde_json::from_str(&out).unwrap_or_else(|e| panic!("not JSON ({e}): {out}")),
        written: p.exists(),
        not_converged_written: dir.join("params.not-converged.toml").exists(),
    }
}

#[test]
fn each_status_exits_and_writes_as_the_readme_says() {
    // The README's sentence, as the code below checks it.
    let md = std::fs::read_to_string(Path::new(ROOT).join("README.md")).unwrap();
    let md = md.split_whitespace().collect::<Vec<_>>().join(" ");
    for s in [
        "`converged` (every free parameter determined by the data) and `converged-regularised`",
        "exit 0 and write `--out-params`; `not-converged`, `rank-deficient` and `failed` exit 1 and write the parameters under `NAME.not-converged.toml` instead",
        "Bad input (exit 2, e.g. readings no platform near the start can reach) is refused before any solve and writes neither.",
    ] {
        assert!(md.contains(s), "README lacks: {s}");
    }
    let tol = ["--tolerances", "problems/tolerances.toml"];
    let cases: Vec<(&str, Vec<&str>, bool)> = vec![
        ("converged", vec![], false),
        (
            "converged-regularised",
            [
                &[
                    "--model",
                    "accurate",
                    "--free",
                    "leg*.*",
                    "--regularise",
                    "tikhonov",
                ][..],
                &tol,
            ]
            .concat(),
            false,
        ),
        ("not-converged", vec!["--max-iterations", "1"], false),
        (
            "rank-deficient",
            vec![
                "--model",
                "accurate",
                "--free",
                "leg*.*",
                "--regularise",
                "none",
            ],
            false,
        ),
        ("failed", vec!["--regularise", "tikhonov"], true),
    ];
    for (status, extra, spoil) in cases {
        let d = tmp(status);
        let m = if spoil {
            spoiled(&d).to_string_lossy().into_owned()
        } else {
            CASE2.to_string()
        };
        let o = identify(&d, &m, &extra);
        let success = status.starts_with("converged");
        // The result: the object itself on success, beside the error otherwise.
        let result = if success {
            &o.json
        } else {
            assert_eq!(o.json["error"]["kind"], "failed", "{status}: {}", o.json);
            &o.json["result"]
        };
        assert_eq!(result["status"], status, "{}", o.json);
        assert_eq!(o.code, if success { 0 } else { 1 }, "{status}");
        assert_eq!(o.written, success, "{status}: --out-params as given");
        assert_eq!(
            o.not_converged_written, !success,
            "{status}: not-converged name"
        );
        let named = result["out_params"].as_str().unwrap();
        assert_eq!(
            named.ends_with("params.not-converged.toml"),
            !success,
            "{status}: {named}"
        );
        let _ = std::fs::remove_dir_all(&d);
    }
    // Bad input: refused before any solve, nothing written.
    let d = tmp("input");
    let bad = d.join("unreachable.csv");
    let text = std::fs::read_to_string(Path::new(ROOT).join(CASE2)).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut c: Vec<String> = lines[1].split(',').map(str::to_string).collect();
    let v: f64 = c[6].parse().unwrap();
    c[6] = format!("{:?}", v + 1.0);
    lines[1] = c.join(",");
    std::fs::write(&bad, lines.join("\n") + "\n").unwrap();
    let o = identify(&d, bad.to_str().unwrap(), &[]);
    assert_eq!(o.code, 2, "{}", o.json);
    assert!(!o.written && !o.not_converged_written);
    assert!(o.json["result"].is_null(), "{}", o.json);
    let _ = std::fs::remove_dir_all(&d);
}
