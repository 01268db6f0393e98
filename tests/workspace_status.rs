//! The volume status tells the truth: "tolerance not met" when the panel
//! budget runs out before the requested tolerance (issue 8, class 8).

use stewart_opt::platform::Platform;
use stewart_opt::workspace::{volume, OrientationSet, VolumeOptions, VolumeStatus};

#[test]
fn an_unreachable_tolerance_is_never_solved() {
    let p = Platform::standard();
    let r = volume(
        &p,
        &OrientationSet::identity(),
        &VolumeOptions {
            tolerance: 1e-300,
            max_panels: 8,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(r.status, VolumeStatus::ToleranceNotMet);
    assert!(r.volume > 50.0 && r.volume_error > 1e-300 * r.volume);
}

#[test]
fn a_missed_tolerance_says_so_and_a_met_one_is_solved() {
    let p = Platform::standard();
    let set = OrientationSet::identity();
    let tight = VolumeOptions {
        tolerance: 1e-6,
        initial_panels: 2,
        max_panels: 2,
        ..Default::default()
    };
    let r = volume(&p, &set, &tight).unwrap();
    assert!(r.volume_error > 1e-6 * r.volume, "{r:?}");
    assert_eq!(r.status, VolumeStatus::ToleranceNotMet);
    let r = volume(&p, &set, &VolumeOptions::default()).unwrap();
    assert!(r.volume_error <= 1e-3 * r.volume);
    assert_eq!(r.status, VolumeStatus::Solved);
    let json = serde_json::to_value(VolumeStatus::ToleranceNotMet).unwrap();
    assert_eq!(json, "tolerance_not_met");
}

#[test]
fn problem_lists_are_capped_with_the_cap_and_field_in_the_message() {
    use stewart_opt::workspace::problem::Problem;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems");
    let file = dir.join("capped.toml");
    let many: Vec<String> = (0..17).map(|_| "2".to_string()).collect();
    let text = format!(
        "name = \"x\"\nplatform = \"standard.toml\"\n[workspace]\nconvergence = [{}]\n",
        many.join(", ")
    );
    let e = Problem::from_toml_str(&text, &file)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("workspace.convergence") && e.contains("16") && e.contains(":4"),
        "{e}"
    );
    let many: Vec<String> = (0..33).map(|k| format!("{}.0", 4 + k % 3)).collect();
    let text = format!(
        "name = \"x\"\nplatform = \"standard.toml\"\n[workspace]\nslices = [{}]\n",
        many.join(", ")
    );
    let e = Problem::from_toml_str(&text, &file)
        .unwrap_err()
        .to_string();
    assert!(e.contains("workspace.slices") && e.contains("32"), "{e}");
}
