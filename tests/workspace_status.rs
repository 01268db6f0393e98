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
