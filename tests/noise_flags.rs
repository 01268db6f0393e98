//! The one definition of the noise flags (`--noise-position`,
//! `--noise-rotation-deg`, `--noise-reading`, 1σ) in every command that
//! takes them (`observe`, `identify`): one range (lengths from 1e-12 to 1
//! times the platform's longest leg, rotations from 1e-10° to 10°), enforced
//! with exit 2 and an error naming the flag as given; values inside the
//! range are taken.

#[path = "common/cli.rs"]
mod cli;

use cli::{run, run_json, tmp};

const PLATFORM: &str = "problems/fau.toml"; // ft, Lmax = 7.5
const POSES: &str = "problems/calibration_case2/poses.csv";
const MEASUREMENTS: &str = "problems/calibration_case2/measurements.csv";

/// The arguments of `command` before the noise flag.
fn command(name: &str, out: &str) -> Vec<String> {
    match name {
        "observe" => vec!["observe", PLATFORM, "--poses", POSES, "--out", out],
        _ => vec!["identify", PLATFORM, MEASUREMENTS, "--no-report"],
    }
    .into_iter()
    .map(String::from)
    .collect()
}

const FLAGS: [&str; 3] = [
    "--noise-position",
    "--noise-rotation-deg",
    "--noise-reading",
];

#[test]
fn values_outside_the_range_exit_2_naming_the_flag_in_every_command() {
    for name in ["observe", "identify"] {
        let d = tmp("noise-flags", name);
        let out = d.join("out");
        for flag in FLAGS {
            // above the range (the longest leg, 7.5 ft; 10° for rotations),
            // below it (weights 1/σ would overflow), and not a positive number
            let too_big = if flag == "--noise-rotation-deg" {
                "10.5"
            } else {
                "7.6"
            };
            for v in [too_big, "1e13", "1e-300", "0", "-1", "nan", "inf"] {
                // both spellings: `--flag v` and `--flag=v`
                for joined in [false, true] {
                    let mut a = command(name, out.to_str().unwrap());
                    if joined {
                        a.push(format!("{flag}={v}"));
                    } else {
                        a.push(flag.into());
                        a.push(v.into());
                    }
                    let a: Vec<&str> = a.iter().map(String::as_str).collect();
                    let (code, j, err) = run_json(&a);
                    assert_eq!(code, 2, "{a:?}: {err}");
                    assert_eq!(j["error"]["field"], flag, "{a:?}: {j}");
                    let m = j["error"]["message"].as_str().unwrap_or_default();
                    assert!(m.contains(flag), "{a:?}: {m}");
                    assert!(err.contains(flag), "{a:?}: {err}");
                    assert!(!err.contains("panicked"), "{a:?}: {err}");
                    // the range is said, in the platform's unit
                    if flag == "--noise-rotation-deg" {
                        assert!(m.contains("to 10°"), "{m}");
                    } else {
                        assert!(m.contains("to 7.5 ft"), "{m}");
                    }
                }
            }
            // a bad value makes nothing
            assert!(!out.exists(), "{name} {flag}: {out:?} was written");
        }
    }
}

#[test]
fn values_inside_the_range_are_taken_by_every_command() {
    let d = tmp("noise-flags", "inside");
    // the ends of the range and an ordinary value
    for (k, (p, r, l)) in [("7.5", "10", "7.5"), ("1e-4", "0.01", "5e-5")]
        .into_iter()
        .enumerate()
    {
        let out = d.join(format!("observe{k}"));
        let (code, j, err) = run_json(&[
            "observe",
            PLATFORM,
            "--poses",
            POSES,
            "--out",
            out.to_str().unwrap(),
            "--noise-position",
            p,
            "--noise-rotation-deg",
            r,
            "--noise-reading",
            l,
        ]);
        assert_eq!(code, 0, "observe {p} {r} {l}: {err}");
        assert_eq!(j["noise"]["position"], p.parse::<f64>().unwrap(), "{j}");
        let rd = j["noise"]["rotation_deg"].as_f64().unwrap();
        assert!((rd - r.parse::<f64>().unwrap()).abs() < 1e-12, "{rd}");
    }
    // identify takes the given channels as given (not estimated)
    let (code, j, err) = run_json(&[
        "identify",
        PLATFORM,
        MEASUREMENTS,
        "--no-report",
        "--noise-position",
        "1.1547e-4",
        "--noise-rotation-deg",
        "0.016454",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(j["noise"]["position"], 1.1547e-4, "{}", j["noise"]);
    assert_eq!(
        j["noise"]["given_in"]["position"], "the command line",
        "{}",
        j["noise"]
    );
    // and a text run says nothing of a bad value
    let (code, _, err) = run(&[
        "identify",
        PLATFORM,
        MEASUREMENTS,
        "--no-report",
        "--noise-reading",
        "1e-3",
        "--residual",
        "inverse",
    ]);
    assert_eq!(code, 0, "{err}");
}
