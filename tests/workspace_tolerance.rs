//! The volume to any tolerance down to 1e-6 (issue 18, item 3): the
//! adaptive azimuthal rule, a stated error that covers the true error
//! without exceeding it by more than 10×, and the status.

use nalgebra::Vector3;
use std::f64::consts::PI;
use stewart_opt::platform::{Generator, JointSpec, Limits, MountingSpec, Platform};
use stewart_opt::workspace::{volume, OrientationSet, VolumeOptions, VolumeStatus};
use stewart_opt::Unit;

/// `Rb = Rp`, `alpha_b = alpha_p`: at zero rotation the workspace is the
/// shell `Lmin ≤ |q| ≤ Lmax` cut by the cone `angle(q, z) ≤ θ`.
fn concentric() -> Platform {
    Platform::new(
        "concentric",
        Unit::In,
        JointSpec::Generated(Generator {
            rb: 2.0,
            rp: 2.0,
            alpha_b: 20f64.to_radians(),
            alpha_p: 20f64.to_radians(),
        }),
        Limits {
            l_min: 1.0,
            l_max: 3.0,
            theta_b_max: 45f64.to_radians(),
            theta_p_max: 45f64.to_radians(),
            link_diameter: 0.0,
        },
        MountingSpec::Normal,
    )
    .unwrap()
}

#[test]
fn closed_form_to_1e_6_from_an_off_centre_point() {
    // seen from an off-axis centre the rim gives kinks in every row
    let exact = 2.0 * PI / 3.0 * (1.0 - 45f64.to_radians().cos()) * (27.0 - 1.0);
    let r = volume(
        &concentric(),
        &OrientationSet::identity(),
        &VolumeOptions {
            tolerance: 1e-6,
            max_panels: 256,
            centre: Some(Vector3::new(0.3, 0.2, 2.0)),
            boundary: false,
            ..Default::default()
        },
    )
    .unwrap();
    let err = (r.volume - exact).abs();
    assert_eq!(r.status, VolumeStatus::Solved, "{r:?}");
    assert!(r.volume_error <= 1e-6 * r.volume);
    eprintln!(
        "cone shell: true {err:.2e} vs stated {:.2e}",
        r.volume_error
    );
    assert!(
        err <= r.volume_error,
        "true {err:.2e} vs stated {:.2e}",
        r.volume_error
    );
    assert!(
        r.volume_error <= 10.0 * err,
        "not more than 10×: true {err:.2e} vs stated {:.2e}",
        r.volume_error
    );
}

#[test]
fn standard_platform_to_1e_6() {
    let p = Platform::standard();
    let set = OrientationSet::identity();
    let r = volume(
        &p,
        &set,
        &VolumeOptions {
            tolerance: 1e-6,
            max_panels: 256,
            boundary: false,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(r.status, VolumeStatus::Solved, "{r:?}");
    assert!(
        r.azimuth_refined.is_some(),
        "the base rule alone cannot reach 1e-6"
    );
    // Reference: the same exact-line method on entirely different nodes
    // (256 base azimuths, 32 uniform initial panels, tolerance 1e-7), whose
    // own stated error is a tenth of the tolerance tested here.
    let reference = volume(
        &p,
        &set,
        &VolumeOptions {
            tolerance: 1e-7,
            azimuth: 256,
            initial_panels: 32,
            max_panels: 512,
            boundary: false,
            ..Default::default()
        },
    )
    .unwrap();
    let err = (r.volume - reference.volume).abs();
    eprintln!(
        "standard: {} ± {:.2e} vs reference {} ± {:.2e}",
        r.volume, r.volume_error, reference.volume, reference.volume_error
    );
    assert!(
        (r.volume - 52.4343).abs() < 2e-4,
        "52.4343…: {} ± {:.1e}",
        r.volume,
        r.volume_error
    );
    assert!(
        err + reference.volume_error <= r.volume_error,
        "covers: {} ± {:.2e} vs reference {} ± {:.2e}",
        r.volume,
        r.volume_error,
        reference.volume,
        reference.volume_error
    );
    assert!(
        r.volume_error <= 10.0 * (err + reference.volume_error),
        "not more than 10×: stated {:.2e}, true {err:.2e}",
        r.volume_error
    );
}
