//! Inverse kinematics of the standard platform against values worked by hand.

use stewart_opt::{ConventionalModel, KinematicModel, Platform, Pose};

fn legs(pose: Pose) -> [f64; 6] {
    let m = ConventionalModel::new(&Platform::standard());
    let r = m.readings(&pose).unwrap();
    std::array::from_fn(|i| r[i])
}

/// At (0, 0, 5) unrotated every leg has length
/// sqrt(Rb² + Rp² − 2·Rb·Rp·cos(αb − αp) + z²) = sqrt(35 − 6 cos 15°)
/// = sqrt(35 − 5.795555) = 5.404114 (by hand).
#[test]
fn centred_unrotated_pose() {
    let l = legs(Pose::from_rpy_deg(0.0, 0.0, 5.0, 0.0, 0.0, 0.0));
    let closed = (35.0 - 6.0 * 15f64.to_radians().cos()).sqrt();
    for li in l {
        assert!((li - 5.404114).abs() < 1e-6, "{li}");
        assert!((li - closed).abs() < 1e-13);
    }
}

/// At (1, 0, 5): leg 1 runs from b1 = (2.598076, 1.5, 0) to
/// p1 + q = (1.965926, 0.258819, 5): l1 = (−0.632150, −1.241181, 5),
/// L1² = 0.399614 + 1.540530 + 25 = 26.940144, L1 = 5.190389 (by hand).
/// Leg 3: b3 = 3(cos150°, sin150°) = (−2.598076, 1.5), p3 = (cos135°, sin135°) = (−0.707107, 0.707107):
/// l3 = (2.890969, −0.792893, 5), L3² = 8.357702 + 0.628680 + 25 = 33.986382, L3 = 5.829784.
#[test]
fn translated_pose() {
    let l = legs(Pose::from_rpy_deg(1.0, 0.0, 5.0, 0.0, 0.0, 0.0));
    assert!((l[0] - 5.190389).abs() < 2e-6, "{}", l[0]);
    assert!((l[2] - 5.829784).abs() < 2e-6, "{}", l[2]);
}

/// A pure roll φ (about Z) at (0, 0, z) turns each plate joint by φ:
/// L_i² = Rb² + Rp² − 2·Rb·Rp·cos(α_bi − α_pi − φ) + z², with
/// α_b1 − α_p1 = +15° and α_b2 − α_p2 = −15°. For φ = 15°: L1² = 10 − 6 + 25 = 29
/// (L1 = 5.385165) and L2² = 10 − 6 cos 30° + 25 = 29.803848 (L2 = 5.459290).
#[test]
fn rolled_pose() {
    let l = legs(Pose::from_rpy_deg(0.0, 0.0, 5.0, 15.0, 0.0, 0.0));
    assert!((l[0] - 29f64.sqrt()).abs() < 1e-13);
    assert!((l[0] - 5.385165).abs() < 1e-6);
    assert!((l[1] - 5.459290).abs() < 1e-6, "{}", l[1]);
    // the pattern repeats every 120° (legs 3, 5 like leg 1; 4, 6 like leg 2)
    assert!((l[2] - l[0]).abs() < 1e-13 && (l[4] - l[0]).abs() < 1e-13);
    assert!((l[3] - l[1]).abs() < 1e-13 && (l[5] - l[1]).abs() < 1e-13);
}

/// Pitch of 90° about Y turns plate X into −Z: p1 = (cos15°, sin15°, 0) → (0, sin15°, −cos15°).
/// At (0, 0, 5): l1 = (−2.598076, 0.258819 − 1.5, 5 − 0.965926),
/// L1² = 6.75 + 1.540530 + 16.273754 = 24.564284, L1 = 4.956237.
#[test]
fn pitched_pose() {
    let l = legs(Pose::from_rpy_deg(0.0, 0.0, 5.0, 0.0, 90.0, 0.0));
    assert!((l[0] - 4.956237).abs() < 2e-6, "{}", l[0]);
}
