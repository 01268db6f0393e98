//! Estimates that hold (issue 20, class 7): on each shipped problem a
//! command runs (the README's own commands), the work estimate it prints
//! before the work — pilot-timed at start-up — states a bracket
//! `[low_seconds, high_seconds]` of its wall time, and the measured wall
//! time of the whole run (start-up, work, report) lies in it.
//!
//! The bracket is `[units·c/(3·T), 3·typical·c + 1 s]` for the per-unit cost `c`
//! timed on the pilot (one thread) and `T` the threads the work runs on (`stewart_opt::work::PILOT_SPREAD`, the 1 s is
//! `estimate::OVERHEAD_SECONDS` for start-up, reading and writing): a width
//! of 9× (more for iterations whose count is only bounded: from their
//! fewest to their limit) plus one second. Each command's estimate is also
//! printed on stderr, with the same bracket.
//!
//! The runs are the shipped problems the README runs, one at a time (the
//! machine's two cores are not shared with another run of this file).
//!
//! On a shared machine the load can change between the pilot (at start-up)
//! and the work it prices: a run whose wall time misses its bracket is run
//! once more, pilot and work again on the same load, and only a run that
//! misses both times fails. The brackets are not tuned here: each is
//! checked to be the derived one, no wider than `9·T·max/units` times its
//! low end (plus the overhead), so a widened bracket fails too.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

const BIN: &str = env!("CARGO_BIN_EXE_stewart-opt");

/// Run `args` with `--json` in the crate root; return the wall time and
/// the estimate object (its line on stderr is checked too).
fn measured(args: &[&str]) -> (f64, serde_json::Value) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let t = Instant::now();
    let out = Command::new(BIN)
        .args(args)
        .arg("--json")
        .current_dir(root)
        .output()
        .unwrap();
    let wall = t.elapsed().as_secs_f64();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.code().is_some_and(|c| c <= 1),
        "{args:?}: {stderr}\n{stdout}"
    );
    let v: serde_json::Value = serde_json::from_str(&stdout)
        .unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}): {stdout}"));
    let e = v["estimate"].clone();
    assert!(e.is_object(), "{args:?}: no estimate in the JSON: {stdout}");
    // stderr carries the same estimate, with its bracket, before the work
    assert!(
        stderr.contains("wall time in ["),
        "{args:?}: no estimate on stderr: {stderr}"
    );
    (wall, e)
}

#[test]
fn printed_estimates_bracket_the_measured_wall_time() {
    let dir = std::env::temp_dir().join(format!("stewart-opt-estimates-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = |name: &str| dir.join(name).to_string_lossy().into_owned();
    let runs: Vec<Vec<String>> = vec![
        vec![
            "workspace".into(),
            "problems/standard_workspace.toml".into(),
            "--out".into(),
            out("ws"),
        ],
        vec![
            "workspace".into(),
            "problems/standard_box10.toml".into(),
            "--out".into(),
            out("box10"),
        ],
        vec![
            "sweep".into(),
            "problems/standard_sweeps.toml".into(),
            "--only".into(),
            "fig_2_13_stroke".into(),
            "--out".into(),
            out("sweep"),
        ],
        vec![
            "accuracy".into(),
            "problems/tolerances.toml".into(),
            "--draws".into(),
            "20".into(),
            "--out".into(),
            out("accuracy"),
        ],
        vec![
            "design".into(),
            "problems/max_volume.toml".into(),
            "--out".into(),
            out("design"),
        ],
        vec![
            "simulate-calibration".into(),
            "problems/calibration.toml".into(),
            "--out".into(),
            out("study"),
        ],
        vec![
            "select-poses".into(),
            "problems/fau.toml".into(),
            "--count".into(),
            "20".into(),
            "--candidates".into(),
            "500".into(),
            "--report".into(),
            out("select"),
        ],
        vec![
            "observe".into(),
            "problems/fau.toml".into(),
            "--poses".into(),
            "problems/calibration_case2/poses.csv".into(),
            "--model".into(),
            "accurate".into(),
            "--free".into(),
            "leg2.*".into(),
            "--out".into(),
            out("observe"),
        ],
        vec![
            "identify".into(),
            "problems/fau.toml".into(),
            "problems/calibration_case2/measurements.csv".into(),
            "--truth".into(),
            "problems/calibration_case2/truth.toml".into(),
            "--out".into(),
            out("identify"),
        ],
        // the accurate model's 132 parameters (GCV passes, the normal
        // matrix of 129 columns)
        vec![
            "identify".into(),
            "problems/fau.toml".into(),
            "problems/calibration_case2/measurements.csv".into(),
            "--model".into(),
            "accurate".into(),
            "--free".into(),
            "leg*.*".into(),
            "--regularise".into(),
            "tikhonov".into(),
            "--tolerances".into(),
            "problems/tolerances.toml".into(),
            "--no-report".into(),
        ],
        vec![
            "compensate".into(),
            "problems/fau.toml".into(),
            "--params".into(),
            "problems/calibration_case2/truth.toml".into(),
            "--poses".into(),
            "problems/fau_targets.csv".into(),
            "--out".into(),
            out("readings.csv"),
        ],
        // prescribed-workspace synthesis (design with a [task])
        vec![
            "design".into(),
            "problems/task_box.toml".into(),
            "--out".into(),
            out("task_box"),
        ],
    ];
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    let mut failures = Vec::new();
    for args in &runs {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let mut misses = Vec::new();
        for attempt in 0..2 {
            // a second attempt writes elsewhere (outputs are never overwritten)
            let a: Vec<String> = a
                .iter()
                .map(|x| {
                    if attempt > 0 && x.starts_with(dir.to_str().unwrap()) {
                        format!("{x}_again")
                    } else {
                        x.to_string()
                    }
                })
                .collect();
            let a: Vec<&str> = a.iter().map(String::as_str).collect();
            let (wall, e) = measured(&a);
            let low = e["low_seconds"].as_f64().unwrap();
            let high = e["high_seconds"].as_f64().unwrap();
            eprintln!(
                "{} {}: measured {wall:.3} s, bracket [{low:.3}, {high:.3}] s, point {:.3} s",
                a[0],
                a[1],
                e["seconds"].as_f64().unwrap_or(f64::NAN)
            );
            assert!(low.is_finite() && high.is_finite() && low <= high, "{e}");
            // The derived bracket, not a widened one: from `units·c/(3T)` to
            // `3·max·c` (plus the overhead) is at most 9·T·max/units wide.
            let units = e["units"].as_f64().unwrap().max(1.0);
            let max = e["max_units"].as_f64().unwrap();
            let width = (high - 1.0) / low.max(1e-300);
            assert!(
                width <= 9.0 * threads * max / units * (1.0 + 1e-9),
                "{}: bracket {width:.1}× its low end, wider than derived: {e}",
                a.join(" ")
            );
            if low <= wall && wall <= high {
                misses.clear();
                break;
            }
            misses.push(format!(
                "{}: measured {wall:.3} s outside [{low:.3}, {high:.3}] s: {e}",
                a.join(" ")
            ));
        }
        failures.extend(misses);
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A small fit without frames is priced on one thread (`identify_threads`):
/// the library's identification of Case 2 (28 rows, 42 parameters), timed
/// in-process, lies in the bracket `plan_identify` states for it (a second
/// try against a load spike, as above).
#[test]
fn a_small_fits_library_estimate_brackets_its_wall_time() {
    use nalgebra::DVector;
    use stewart_opt::calibration::identify::work::identify_threads;
    use stewart_opt::calibration::identify::{identify, plan_identify};
    use stewart_opt::calibration::{IdentifyOptions, MeasurementLimits, Measurements};
    let platform = stewart_opt::Platform::from_file(Path::new("problems/fau.toml")).unwrap();
    let model = stewart_opt::ConventionalModel::new(&platform);
    let data = Measurements::from_file(
        Path::new("problems/calibration_case2/measurements.csv"),
        &MeasurementLimits::default(),
    )
    .unwrap();
    let plain = IdentifyOptions::default();
    assert_eq!(identify_threads(data.rows.len(), &plain), 1.0);
    let free: Vec<usize> = (0..42).collect();
    let scales = DVector::from_element(42, 1e-3);
    let mut outside = Vec::new();
    for _ in 0..2 {
        let e = plan_identify(&model, &data, &free, &scales, &plain).unwrap();
        let t = Instant::now();
        let r = identify(&model, &data, &free, &plain).unwrap();
        let wall = t.elapsed().as_secs_f64();
        assert!(r.status.is_success(), "{:?}", r.status);
        if e.low_seconds <= wall && wall <= e.high_seconds {
            outside.clear();
            break;
        }
        outside.push(format!(
            "{wall} s outside [{}, {}]",
            e.low_seconds, e.high_seconds
        ));
    }
    assert!(outside.is_empty(), "{outside:?}");
}
