//! `observe` with noise and several pose sets, and `select-poses --add`,
//! end to end (issue 17): the Interface keys, the noise flags acting as
//! the linear theory says, bad flags named, and the augmented set's
//! criterion against the original's.

use std::path::PathBuf;
#[path = "common/cli.rs"]
mod cli;
use cli::run;

fn tmp(name: &str) -> PathBuf {
    cli::tmp("observe-cli", name)
}

fn json(args: &[&str]) -> serde_json::Value {
    let (code, stdout, stderr) = run(args);
    assert_eq!(code, 0, "{stderr}");
    serde_json::from_str(&stdout).unwrap()
}

const CASE1: &str = "problems/calibration_case1/poses.csv";
const CASE2: &str = "problems/calibration_case2/poses.csv";

#[test]
fn observe_reports_expected_errors_that_scale_with_the_noise() {
    let d = tmp("noise");
    let out = d.join("r");
    let o = out.to_str().unwrap();
    let base = [
        "observe",
        "problems/fau.toml",
        "--poses",
        CASE2,
        "--json",
        "--out",
        o,
    ];
    let at = |p: &str, r: &str| {
        let mut a = base.to_vec();
        a.extend(["--noise-position", p, "--noise-rotation-deg", r, "--force"]);
        json(&a)
    };
    let v1 = at("1e-4", "0.01");
    let v2 = at("2e-4", "0.02");
    for key in [
        "expected_std_errors",
        "effective_rank",
        "pose_contributions",
        "recommendation",
        "rank",
        "base_set",
    ] {
        assert!(v1.get(key).is_some(), "missing {key}");
    }
    // Linear theory: twice the noise, twice every expected standard error.
    let e1 = v1["expected_std_errors"].as_object().unwrap();
    assert_eq!(e1.len(), 42);
    for (name, a) in e1 {
        let b = v2["expected_std_errors"][name].as_f64().unwrap();
        let a = a.as_f64().unwrap();
        assert!((b / a - 2.0).abs() < 1e-9, "{name}: {a} {b}");
    }
    // More noise never resolves more directions.
    assert!(v2["effective_rank"].as_u64() <= v1["effective_rank"].as_u64());
    let pc = v1["pose_contributions"].as_array().unwrap();
    assert_eq!(pc.len(), 28);
    let sum: f64 = pc.iter().map(|p| p["leverage"].as_f64().unwrap()).sum();
    let base_len = v1["base_set"].as_array().unwrap().len() as f64;
    assert!((sum - base_len).abs() < 1e-6, "{sum} vs {base_len}");
    for (k, p) in pc.iter().enumerate() {
        assert_eq!(p["row"].as_u64().unwrap() as usize, k + 1);
        assert!(p.get("criterion_loss").is_some());
    }
    let rec = v1["recommendation"].as_str().unwrap();
    assert!(rec.starts_with("With these 28 poses"), "{rec}");
    assert!(rec.contains("select-poses"), "{rec}");
    // The report's first lines are the recommendation.
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    let section = readme.split("## Observability").nth(1).unwrap();
    assert!(
        section
            .trim_start()
            .starts_with("**Recommendation.** With these 28 poses"),
        "{section}"
    );
    for f in [
        "observe_spectrum.svg",
        "observe_parameters.svg",
        "observe_poses_xy.svg",
        "observe_weak_combinations.csv",
        "observe_poses.csv",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn observe_compares_several_pose_sets_side_by_side() {
    let d = tmp("sets");
    let out = d.join("r");
    let v = json(&[
        "observe",
        "problems/fau.toml",
        "--poses",
        CASE1,
        CASE2,
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    let sets = v["sets"].as_array().unwrap();
    assert_eq!(sets.len(), 2);
    for (s, f) in sets.iter().zip([CASE1, CASE2]) {
        assert_eq!(s["file"], f);
        for key in [
            "expected_std_errors",
            "effective_rank",
            "pose_contributions",
            "recommendation",
        ] {
            assert!(s.get(key).is_some(), "missing {key}");
        }
    }
    // 28 poses determine at least as much as 8 of them at the same noise.
    assert!(sets[1]["effective_rank"].as_u64() >= sets[0]["effective_rank"].as_u64());
    assert_eq!(v["best_set"], "set2");
    assert!(v["recommendation"].as_str().unwrap().contains("set2"));
    assert!(out.join("observe_sets.svg").exists());
    assert!(out.join("observe_parameters_set1.csv").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn below_the_rank_tolerance_is_zero_and_bad_noise_is_named() {
    let d = tmp("zero");
    let out = d.join("r");
    let o = out.to_str().unwrap();
    let v = json(&[
        "observe",
        "problems/fau.toml",
        "--poses",
        CASE1,
        "--model",
        "accurate",
        "--free",
        "leg2.*",
        "--json",
        "--out",
        o,
    ]);
    let rank = v["rank"].as_u64().unwrap() as usize;
    assert!(rank < 22);
    assert_eq!(v["indices"]["O3"].as_f64(), Some(0.0));
    let s = v["singular_values"].as_array().unwrap();
    assert!(s[rank..].iter().all(|x| x.as_f64() == Some(0.0)));
    let undetermined = v["expected_std_errors"]
        .as_object()
        .unwrap()
        .values()
        .filter(|x| x.is_null())
        .count();
    assert!(undetermined > 0);
    assert!(!v["unidentifiable"].as_array().unwrap().is_empty());
    for w in v["unidentifiable"].as_array().unwrap() {
        assert!(w["top"].as_object().unwrap().len() <= 5);
    }
    for (flag, val) in [
        ("--noise-position", "-1"),
        ("--noise-rotation-deg", "nan"),
        ("--noise-reading", "0"),
    ] {
        let (code, stdout, _) = run(&[
            "observe",
            "problems/fau.toml",
            "--poses",
            CASE1,
            flag,
            val,
            "--json",
            "--out",
            o,
        ]);
        assert_eq!(code, 2, "{flag}");
        let e: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        assert_eq!(e["error"]["field"], flag, "{stdout}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn select_poses_add_augments_an_existing_set() {
    let d = tmp("add");
    let first = d.join("first.csv");
    let added = d.join("added.csv");
    let (code, _, stderr) = run(&[
        "select-poses",
        "problems/fau.toml",
        "--count",
        "8",
        "--candidates",
        "300",
        "--out",
        first.to_str().unwrap(),
        "--no-report",
        "--quiet",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let v = json(&[
        "select-poses",
        "problems/fau.toml",
        "--add",
        "4",
        "--poses",
        first.to_str().unwrap(),
        "--candidates",
        "300",
        "--seed",
        "2",
        "--out",
        added.to_str().unwrap(),
        "--no-report",
        "--quiet",
        "--json",
    ]);
    assert_eq!(v["mode"], "add");
    assert_eq!(v["existing"]["poses"], 8);
    assert_eq!(v["poses"].as_array().unwrap().len(), 4);
    let (before, after) = (
        v["value_before"].as_f64().unwrap(),
        v["value"].as_f64().unwrap(),
    );
    assert!(after >= before, "{after} < {before}");
    assert!(v["random_additions"]["beaten"].as_u64().unwrap() >= 190);
    let text = std::fs::read_to_string(&added).unwrap();
    assert_eq!(text.lines().count(), 5); // header + 4 poses
                                         // --add needs --poses
    let (code, _, _) = run(&["select-poses", "problems/fau.toml", "--add", "4"]);
    assert_eq!(code, 2);
    let _ = std::fs::remove_dir_all(&d);
}
