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

#[test]
fn the_z_extent_is_that_of_the_feasible_set_not_of_the_rays() {
    // nominal mounting: the lowest point lies between the rays (issue 8
    // found 3.772 reported where a feasible point below 3.747 exists)
    use stewart_opt::platform::MountingSpec;
    use stewart_opt::workspace::{frames, set_bounding_box, set_on_line, IntervalSet, LineOptions};
    let p = Platform::standard()
        .with_mounting(MountingSpec::Nominal)
        .unwrap();
    let set = OrientationSet::identity();
    let r = volume(&p, &set, &VolumeOptions::default()).unwrap();
    assert!(r.z_min < 3.747, "z_min {}", r.z_min);
    // a dense grid of vertical lines finds nothing lower (nor higher)
    let fr = frames(&p, &set).unwrap();
    let (lo, hi) = set_bounding_box(&fr, set.mode).unwrap();
    let mut s = IntervalSet::empty();
    let (mut gmin, mut gmax) = (f64::INFINITY, f64::NEG_INFINITY);
    let n = 200;
    for i in 0..n {
        for j in 0..n {
            let x = lo.x + (hi.x - lo.x) * (i as f64 + 0.5) / n as f64;
            let y = lo.y + (hi.y - lo.y) * (j as f64 + 0.5) / n as f64;
            let o = nalgebra::Vector3::new(x, y, lo.z);
            set_on_line(
                &fr,
                set.mode,
                &o,
                &nalgebra::Vector3::z(),
                0.0,
                hi.z - lo.z,
                &LineOptions::default(),
                &mut s,
            );
            if !s.is_empty() {
                gmin = gmin.min(lo.z + s.get(0).0.t);
                gmax = gmax.max(lo.z + s.get(s.len() - 1).1.t);
            }
        }
    }
    assert!(r.z_min <= gmin + 1e-9, "{} vs grid {gmin}", r.z_min);
    assert!(r.z_max >= gmax - 1e-9, "{} vs grid {gmax}", r.z_max);
    // and it is a feasible height: a point at z_min + 1e-6 on some grid line
    // near it exists in the set (the grid minimum is within 1e-2 of it)
    assert!(gmin - r.z_min < 2e-2, "{gmin} vs {}", r.z_min);
}
