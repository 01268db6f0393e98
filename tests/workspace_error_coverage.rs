//! Coverage of the stated volume error (issue 8, class 8): across requested
//! tolerances 1e-2 … 1e-5 and three platforms (normal mounting, nominal
//! mounting, an orientation set), the stated `volume_error` covers the
//! difference from a tight reference, and the status says whether the
//! tolerance was met.

use stewart_opt::platform::{MountingSpec, Platform};
use stewart_opt::workspace::{
    volume, OrientationSet, RpyBox, SetMode, VolumeOptions, VolumeStatus,
};

#[test]
fn stated_error_covers_the_true_error_across_tolerances_and_platforms() {
    let normal = Platform::standard();
    let nominal = normal.with_mounting(MountingSpec::Nominal).unwrap();
    let cases = [
        ("normal", normal.clone(), OrientationSet::identity()),
        ("nominal", nominal, OrientationSet::identity()),
        (
            "box 0..5 deg",
            normal,
            OrientationSet::sampled_box(&RpyBox::uniform(0.0, 5.0), 2, SetMode::All),
        ),
    ];
    for (name, p, set) in &cases {
        let reference = volume(
            p,
            set,
            &VolumeOptions {
                tolerance: 1e-7,
                azimuth: 256,
                max_panels: 128,
                boundary: false,
                ..Default::default()
            },
        )
        .unwrap();
        for tol in [1e-2, 1e-3, 1e-4, 1e-5] {
            for azimuth in [32, 64] {
                let r = volume(
                    p,
                    set,
                    &VolumeOptions {
                        tolerance: tol,
                        azimuth,
                        boundary: false,
                        ..Default::default()
                    },
                )
                .unwrap();
                let actual = (r.volume - reference.volume).abs();
                assert!(
                    actual <= r.volume_error + reference.volume_error,
                    "{name}, tol {tol}, azimuth {azimuth}: V = {} ± {:.2e} (polar {:.2e}, azimuth {:.2e}) vs reference {} ± {:.2e}: actual error {actual:.2e}",
                    r.volume,
                    r.volume_error,
                    r.polar_error,
                    r.azimuth_error,
                    reference.volume,
                    reference.volume_error
                );
                match r.status {
                    VolumeStatus::Solved => assert!(r.volume_error <= tol * r.volume),
                    VolumeStatus::ToleranceNotMet => assert!(r.volume_error > tol * r.volume),
                    VolumeStatus::Empty => panic!("{name}: empty"),
                }
            }
        }
    }
}
