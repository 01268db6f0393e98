//! The README's calibration walkthrough runs from shipped files (issue 16,
//! "Done when"): the shipped tracker campaign (`problems/calibration_tracker/`)
//! is what its documented, seeded program makes from the shipped poses, and
//! the walkthrough's before/after table is what the commands print
//! (`tests/readme_commands.rs` runs the commands themselves).

#[allow(dead_code)]
#[path = "../examples/tracker_campaign.rs"]
mod tracker_campaign;

use serde_json::Value;
use std::path::Path;
use std::process::Command;
use stewart_opt::poses::csv::{read_poses, CsvLimits};

const BIN: &str = env!("CARGO_BIN_EXE_stewart-opt");
const ROOT: &str = env!("CARGO_MANIFEST_DIR");
const DIR: &str = "problems/calibration_tracker";

fn run(args: &[&str]) -> (i32, Value) {
    let o = Command::new(BIN)
        .args(args)
        .args(["--json", "--quiet"])
        .current_dir(ROOT)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    let v: Value =
        serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}): {out}"));
    (o.status.code().unwrap_or(-1), v)
}

fn readme() -> String {
    std::fs::read_to_string(Path::new(ROOT).join("README.md")).unwrap()
}

/// `x` as the README's table writes it (4 significant digits, `2.126e-2`).
fn sci(x: f64) -> String {
    format!("{x:.3e}")
}

#[test]
fn the_shipped_tracker_campaign_is_what_its_program_makes() {
    let root = Path::new(ROOT).join(DIR);
    let poses: Vec<_> = read_poses(&root.join("poses.csv"), &CsvLimits::default())
        .unwrap()
        .into_iter()
        .map(|(_, p)| p)
        .collect();
    assert_eq!(poses.len(), 30);
    for (name, text) in tracker_campaign::files(&poses).unwrap() {
        let shipped = std::fs::read_to_string(root.join(name)).unwrap();
        assert!(
            shipped == text,
            "{DIR}/{name} differs from what examples/tracker_campaign.rs makes"
        );
    }
}

#[test]
fn the_tracker_campaign_flags_its_bad_row_and_predicts_held_out_poses() {
    let m = format!("{DIR}/measurements.csv");
    let c = format!("{DIR}/campaign.toml");
    let v = format!("{DIR}/validation.csv");
    let base = [
        "identify",
        "problems/fau.toml",
        &m,
        "--frames",
        "--campaign",
        &c,
        "--validate",
        &v,
        "--no-report",
    ];
    let (code, robust) = run(&[&base[..], &["--loss", "huber"]].concat());
    assert_eq!(code, 0, "{robust}");
    assert_eq!(robust["status"], "converged");
    // Only the bad row is flagged, by its data-row number and file line.
    let rows: Vec<(u64, u64)> = robust["outliers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| (o["row"].as_u64().unwrap(), o["line"].as_u64().unwrap()))
        .collect();
    assert_eq!(
        rows,
        [(
            tracker_campaign::BAD_ROW as u64,
            tracker_campaign::BAD_ROW as u64 + 1
        )]
    );
    let val = |j: &Value, when: &str, key: &str| j["validation"][when][key].as_f64().unwrap();
    let (before, after) = (
        val(&robust, "before", "position_rms"),
        val(&robust, "after", "position_rms"),
    );
    // Held-out poses predicted at the noise (3D RMS of 1.15e-4 ft a
    // coordinate is 2e-4 ft), 80× better than the nominal model.
    assert!(after < 4e-4 && after < before / 50.0, "{before} -> {after}");
    // Without the robust loss the bad row spoils the fit.
    let (code, plain) = run(&base);
    assert_eq!(code, 0, "{plain}");
    let plain_after = val(&plain, "after", "position_rms");
    assert!(plain_after > 5.0 * after, "{plain_after} vs {after}");
    assert_eq!(
        plain["outliers"].as_array().unwrap().len(),
        30,
        "{}",
        plain["outliers"]
    );
    // The README's table says what the commands print.
    let md = readme();
    for x in [
        before,
        after,
        plain_after,
        robust["residual_rms_before"].as_f64().unwrap(),
        robust["residual_rms_after"].as_f64().unwrap(),
    ] {
        assert!(
            md.contains(&sci(x)),
            "README's walkthrough table lacks {}",
            sci(x)
        );
    }
}

#[test]
fn the_case2_calibration_compensates_the_actual_platform() {
    let dir = std::env::temp_dir().join(format!("stewart-walkthrough-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("identified.toml");
    let (code, id) = run(&[
        "identify",
        "problems/fau.toml",
        "problems/calibration_case2/measurements.csv",
        "--campaign",
        "problems/calibration_case2/campaign.toml",
        "--truth",
        "problems/calibration_case2/truth.toml",
        "--no-report",
        "--out-params",
        p.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{id}");
    let h = id["history"].as_array().unwrap();
    let e0 = h[0]["parameter_error_scaled"].as_f64().unwrap();
    let e1 = h.last().unwrap()["parameter_error_scaled"]
        .as_f64()
        .unwrap();
    assert!(e1 < e0 / 3.0, "{e0} -> {e1}");
    let md = readme();
    for x in [
        id["residual_rms_before"].as_f64().unwrap(),
        id["residual_rms_after"].as_f64().unwrap(),
    ] {
        assert!(md.contains(&sci(x)), "README lacks {}", sci(x));
    }
    for x in [e0, e1] {
        assert!(md.contains(&format!("{x:.2}")), "README lacks {x:.2}");
    }
    // Commands: compensated and nominal, each driven on the actual platform.
    let worst = |params: Option<&Path>, name: &str| -> f64 {
        let r = dir.join(name);
        let mut args = vec![
            "compensate",
            "problems/fau.toml",
            "--poses",
            "problems/fau_targets.csv",
            "--out",
            r.to_str().unwrap(),
        ];
        if let Some(p) = params {
            args.extend(["--params", p.to_str().unwrap()]);
        }
        let (code, j) = run(&args);
        assert_eq!(code, 0, "{j}");
        let (code, fk) = run(&[
            "fk",
            "problems/fau.toml",
            "--params",
            "problems/calibration_case2/truth.toml",
            "--lengths",
            r.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{fk}");
        let targets = read_poses(
            &Path::new(ROOT).join("problems/fau_targets.csv"),
            &CsvLimits::default(),
        )
        .unwrap();
        fk["results"]
            .as_array()
            .unwrap()
            .iter()
            .zip(&targets)
            .map(|(r, (_, t))| {
                let q = &r["pose"];
                let d = [
                    q["x"].as_f64().unwrap() - t.position.x,
                    q["y"].as_f64().unwrap() - t.position.y,
                    q["z"].as_f64().unwrap() - t.position.z,
                ];
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
            })
            .fold(0.0, f64::max)
    };
    let after = worst(Some(&p), "readings.csv");
    let before = worst(None, "nominal.csv");
    assert!(after < 5e-4 && before > 1e-2, "{before} -> {after}");
    assert!(
        md.contains(&format!("{before:.2e}")),
        "README lacks {before:.2e}"
    );
    assert!(
        md.contains(&format!("{after:.1e}")),
        "README lacks {after:.1e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
