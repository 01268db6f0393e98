//! The shipped platform files load and match the seed.

// Table C.1 prints 0.7071068 etc.: the table's values, not approximations of constants.
#![allow(clippy::approx_constant)]

use nalgebra::Vector3;
use std::path::PathBuf;
use stewart_opt::platform::MountingKind;
use stewart_opt::{Platform, Unit};

fn load(name: &str) -> Platform {
    Platform::from_file(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("problems")
            .join(name),
    )
    .unwrap()
}

#[test]
fn standard_file_is_the_seeds_standard_platform() {
    let p = load("standard.toml");
    let s = Platform::standard();
    assert_eq!(p.base_joints(), s.base_joints());
    assert_eq!(p.plate_joints(), s.plate_joints());
    assert_eq!(p.limits(), s.limits());
    assert_eq!(p.mounting(), MountingKind::Normal);
    assert!((p.limits().theta_b_max.to_degrees() - 45.0).abs() < 1e-12);
}

/// Table C.1, "Nominal" column (feet): b1..b6 and p1..p6.
const TABLE_C1_B: [[f64; 3]; 6] = [
    [2.5980762, 1.5, 0.0],
    [0.0, 3.0, 0.0],
    [-2.598076, 1.5, 0.0],
    [-2.598076, -1.5, 0.0],
    [0.0, -3.0, 0.0],
    [2.5980762, -1.5, 0.0],
];
const TABLE_C1_P: [[f64; 3]; 6] = [
    [-0.965926, -0.258819, 0.0],
    [0.2588191, -0.965926, 0.0],
    [0.7071068, -0.707107, 0.0],
    [0.7071068, 0.7071068, 0.0],
    [0.258819, 0.9659258, 0.0],
    [-0.965926, 0.2588191, 0.0],
];

#[test]
fn fau_file_matches_table_c1() {
    let p = load("fau.toml");
    assert_eq!(p.units(), Unit::Ft);
    assert_eq!((p.limits().l_min, p.limits().l_max), (4.5, 7.5));
    for i in 0..6 {
        let b = Vector3::from(TABLE_C1_B[i]);
        let t = Vector3::from(TABLE_C1_P[i]);
        assert!((p.base_joints()[i] - b).norm() < 1e-6, "b{}", i + 1);
        // Table C.1's plate frame is turned 180° about Z relative to eq. (2.1).
        assert!((p.plate_joints()[i] + t).norm() < 1e-6, "p{}", i + 1);
    }
}
