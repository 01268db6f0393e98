//! `observe --frames` says the gauge the way an engineer reads it (issue
//! 16): the identifiable directions determined, the gauge directions that
//! `identify --frames` holds itself, and no count of "determined"
//! parameters that the gauge makes meaningless ("6 of 54").

use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_stewart-opt");

#[test]
fn observe_frames_counts_identifiable_directions_and_the_gauge() {
    let d = std::env::temp_dir().join(format!("stewart-observe-frames-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    let o = Command::new(BIN)
        .args([
            "observe",
            "problems/fau.toml",
            "--poses",
            "problems/calibration_tracker/poses.csv",
            "--frames",
            "--json",
            "--out",
            d.join("r").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["gauge_dimension"], 12);
    assert_eq!(v["rank"], 42);
    let rec = v["recommendation"].as_str().unwrap();
    assert!(
        rec.contains(
            "42 of the 42 identifiable directions are determined (42 above the noise floor)"
        ),
        "{rec}"
    );
    assert!(
        rec.contains("the other 12 of the 54 unknowns' directions are the gauge"),
        "{rec}"
    );
    assert!(
        rec.contains("identification with the frames holds 12 joint parameters"),
        "{rec}"
    );
    assert!(!rec.contains("of 54 parameters are determined"), "{rec}");
    // With the gauge held, every identified parameter is determined to
    // better than its scale on these 30 poses (the count is of the base
    // set's standard errors against the scales, not of the gauge-blind
    // per-parameter status).
    assert!(
        rec.contains("of the 42 identified parameters are determined"),
        "{rec}"
    );
    let readme = std::fs::read_to_string(d.join("r/README.md")).unwrap();
    assert!(readme.contains("identifiable directions"), "{readme}");
    assert!(
        !readme.contains("-b1*,-b2*"),
        "the old gauge advice: {readme}"
    );
    let _ = std::fs::remove_dir_all(&d);
}
