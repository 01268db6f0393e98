//! Constraints of section 2.1.2: interference cases, joint-angle margins for
//! every mounting option, binding constraint, and the fast feasibility test.

mod common;

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use stewart_opt::constraints::{
    check, evaluate, is_feasible, seed_link_distance, segment_distance, ConstraintKind, SeedCase,
};
use stewart_opt::platform::MountingSpec;
use stewart_opt::{Platform, Pose};

fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

/// Assert the seed's case analysis picks `case` and agrees with the exact
/// segment distance `expect`.
fn assert_case(
    b1: Vector3<f64>,
    p1: Vector3<f64>,
    b2: Vector3<f64>,
    p2: Vector3<f64>,
    case: SeedCase,
    expect: f64,
) {
    let (d_seed, c) = seed_link_distance(&b1, &p1, &b2, &p2);
    let (d_exact, _, _) = segment_distance(&b1, &p1, &b2, &p2);
    assert_eq!(c, case);
    assert!((d_seed - expect).abs() < 1e-12, "seed {d_seed} vs {expect}");
    assert!(
        (d_exact - expect).abs() < 1e-12,
        "exact {d_exact} vs {expect}"
    );
}

#[test]
fn case_1_both_feet_on_the_links() {
    // link 1 on the Z axis, link 2 along X at height 1, 0.5 away in Y: Δ = 0.5 (eq. 2.9)
    assert_case(
        v(0., 0., 0.),
        v(0., 0., 2.),
        v(-1., 0.5, 1.),
        v(1., 0.5, 1.),
        SeedCase::BothOnLinks,
        0.5,
    );
}

#[test]
fn case_2_one_foot_beyond_a_plate_joint() {
    // the common normal meets line 1 at z = 2, beyond P1 = (0,0,1): D = |P1 − (0, 0.5, 2)| (eq. 2.12)
    let d = (0.25f64 + 1.0).sqrt();
    assert_case(
        v(0., 0., 0.),
        v(0., 0., 1.),
        v(-1., 0.5, 2.),
        v(1., 0.5, 2.),
        SeedCase::FirstBeyond,
        d,
    );
    // the same pair in the other order is Fig. 2.4b2 (eq. 2.13)
    assert_case(
        v(-1., 0.5, 2.),
        v(1., 0.5, 2.),
        v(0., 0., 0.),
        v(0., 0., 1.),
        SeedCase::SecondBeyond,
        d,
    );
}

#[test]
fn case_3_both_feet_beyond_neither_foot_of_a_joint_on_a_link() {
    // Fig. 2.4c3: D = |P1 − P2|
    let d = (1.0f64 + 0.25 + 1.0).sqrt();
    assert_case(
        v(0., 0., 0.),
        v(0., 0., 1.),
        v(-3., 0.5, 2.),
        v(-1., 0.5, 2.),
        SeedCase::BothBeyondJoints,
        d,
    );
}

#[test]
fn case_3_both_feet_beyond_foot_of_a_joint_on_the_other_link() {
    // Lines meet (in projection) at X = (0, ·, 1.5), beyond both plate joints.
    // Link 2 runs along u = (1, 0, −1)/√2 from 0.2 to 1.0 past X, 0.5 away in Y;
    // the foot of P1 = (0,0,1) on line 2 is 0.3536 past X, on link 2 (Fig. 2.4c1).
    let u = v(1., 0., -1.) / 2f64.sqrt();
    let x = v(0., 0.5, 1.5);
    let p2 = x + u * 0.2;
    let b2 = x + u * 1.0;
    let in_plane = 0.5 * (0.5f64).sqrt(); // |X P1|·sin 45°
    let d = (in_plane * in_plane + 0.25).sqrt();
    assert_case(
        v(0., 0., 0.),
        v(0., 0., 1.),
        b2,
        p2,
        SeedCase::BothBeyondFootOfFirst,
        d,
    );
    // and Fig. 2.4c2 with the roles swapped
    assert_case(
        b2,
        p2,
        v(0., 0., 0.),
        v(0., 0., 1.),
        SeedCase::BothBeyondFootOfSecond,
        d,
    );
}

#[test]
fn parallel_legs_are_handled() {
    let (d, c) = seed_link_distance(
        &v(0., 0., 0.),
        &v(0., 0., 1.),
        &v(0.3, 0.4, 0.),
        &v(0.3, 0.4, 1.),
    );
    assert_eq!(c, SeedCase::Parallel);
    assert!((d - 0.5).abs() < 1e-14);
    let (e, _, _) = segment_distance(
        &v(0., 0., 0.),
        &v(0., 0., 1.),
        &v(0.3, 0.4, 0.5),
        &v(0.3, 0.4, 3.),
    );
    assert!((e - 0.5).abs() < 1e-14);
}

#[test]
fn segment_distance_matches_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..300 {
        let mut r = || {
            v(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
        };
        let (b1, p1, b2, p2) = (r(), r(), r(), r());
        let (d, s, t) = segment_distance(&b1, &p1, &b2, &p2);
        let mut best = f64::INFINITY;
        let n = 400;
        for i in 0..=n {
            let a = b1 + (p1 - b1) * (i as f64 / n as f64);
            // closest point of segment 2 to a, in closed form
            let w = p2 - b2;
            let tt = ((a - b2).dot(&w) / w.dot(&w)).clamp(0.0, 1.0);
            best = best.min((a - (b2 + w * tt)).norm());
        }
        assert!(d <= best + 1e-12, "exact {d} above sampled {best}");
        assert!(best - d < 1e-4, "exact {d} far below sampled {best}");
        let pt = (b1 + (p1 - b1) * s - (b2 + (p2 - b2) * t)).norm();
        assert!((pt - d).abs() < 1e-14);
    }
}

#[test]
fn seed_analysis_agrees_with_exact_distance_on_the_standard_platform() {
    let platform = Platform::standard();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut checked = 0;
    while checked < 2000 {
        let a = 30f64.to_radians();
        let pose = Pose::from_rpy(
            rng.random_range(-2.0..2.0),
            rng.random_range(-2.0..2.0),
            rng.random_range(4.0..7.0),
            rng.random_range(-3.0 * a..3.0 * a),
            rng.random_range(-a..a),
            rng.random_range(-a..a),
        );
        let vals = evaluate(&platform, &pose);
        for i in 0..6 {
            let j = (i + 1) % 6;
            let pi = pose.rotation * platform.plate_joints()[i] + pose.position;
            let pj = pose.rotation * platform.plate_joints()[j] + pose.position;
            let (d, _) = seed_link_distance(
                &platform.base_joints()[i],
                &pi,
                &platform.base_joints()[j],
                &pj,
            );
            assert!(
                (d - vals.distances[i]).abs() < 1e-9,
                "pair {}: seed {d} exact {}",
                i + 1,
                vals.distances[i]
            );
        }
        checked += 1;
    }
}

#[test]
fn rotation_about_z_brings_adjacent_legs_together() {
    // Section 2.3.2.3 / Fig. 2.14: at x = y = 0, z = 5 the minimum leg distance
    // falls as the plate turns about Z, and interference occurs before 180°.
    let platform = Platform::standard();
    let min_d = |deg: f64| {
        let vals = evaluate(&platform, &Pose::from_rpy_deg(0.0, 0.0, 5.0, deg, 0.0, 0.0));
        vals.distances.iter().cloned().fold(f64::INFINITY, f64::min)
    };
    assert!(min_d(0.0) > 0.5);
    assert!(min_d(90.0) < min_d(0.0));
    assert!(min_d(179.0) < platform.limits().link_diameter);
}

/// Horizontal run of every leg of the standard platform: |p_i − b_i| in the plane.
fn run() -> f64 {
    (10.0 - 6.0 * 15f64.to_radians().cos()).sqrt()
}

#[test]
fn joint_angles_normal_mounting() {
    // eqs. (2.5a/b) with n = z: at (0, 0, z) unrotated θ = atan(run/z) at both joints.
    let platform = Platform::standard();
    for z in [4.5, 5.0, 6.5] {
        let pose = Pose::from_rpy_deg(0.0, 0.0, z, 0.0, 0.0, 0.0);
        let vals = evaluate(&platform, &pose);
        let expect = (run() / z).atan();
        for i in 0..6 {
            assert!((vals.theta_b[i] - expect).abs() < 1e-13);
            assert!((vals.theta_p[i] - expect).abs() < 1e-13);
        }
        let rep = check(&platform, &pose);
        let m = rep
            .margins
            .iter()
            .find(|m| m.kind == ConstraintKind::BaseJoint && m.index == 3)
            .unwrap();
        assert!((m.margin - (45f64.to_radians() - expect)).abs() < 1e-13);
        assert!((m.relative - m.margin / 45f64.to_radians()).abs() < 1e-15);
    }
    // A pitched plate: the plate socket axis turns with it, eq. (2.5a) uses R·n_p.
    let pose = Pose::from_rpy_deg(0.0, 0.0, 5.0, 0.0, 10.0, 0.0);
    let vals = evaluate(&platform, &pose);
    let l1 = pose.rotation * platform.plate_joints()[0] + pose.position - platform.base_joints()[0];
    let expect = (l1.normalize().dot(&(pose.rotation * Vector3::z()))).acos();
    assert!((vals.theta_p[0] - expect).abs() < 1e-13);
    assert!((vals.theta_b[0] - l1.normalize().z.acos()).abs() < 1e-13);
}

#[test]
fn joint_angles_nominal_mounting() {
    // eqs. (2.6a/b): zero at mid-stroke with no rotation, |atan(run/z) − atan(run/z_mid)| elsewhere.
    let platform = Platform::standard()
        .with_mounting(MountingSpec::Nominal)
        .unwrap();
    let z_mid = (36.0 - run() * run()).sqrt();
    let vals = evaluate(
        &platform,
        &Pose::from_rpy_deg(0.0, 0.0, z_mid, 0.0, 0.0, 0.0),
    );
    for i in 0..6 {
        assert!((vals.lengths[i] - 6.0).abs() < 1e-12);
        assert!(vals.theta_b[i].abs() < 1e-7 && vals.theta_p[i].abs() < 1e-7);
    }
    for z in [4.0, 5.0, 7.0] {
        let vals = evaluate(&platform, &Pose::from_rpy_deg(0.0, 0.0, z, 0.0, 0.0, 0.0));
        let expect = ((run() / z).atan() - (run() / z_mid).atan()).abs();
        for i in 0..6 {
            assert!(
                (vals.theta_b[i] - expect).abs() < 1e-12,
                "{} vs {expect}",
                vals.theta_b[i]
            );
            assert!((vals.theta_p[i] - expect).abs() < 1e-12);
        }
    }
    // A roll about Z of 20° at mid height: the plate socket turns with the plate.
    let pose = Pose::from_rpy_deg(0.0, 0.0, z_mid, 20.0, 0.0, 0.0);
    let vals = evaluate(&platform, &pose);
    let l = pose.rotation * platform.plate_joints()[1] + pose.position - platform.base_joints()[1];
    let ln = platform.base_directions()[1];
    assert!((vals.theta_b[1] - l.normalize().dot(&ln).acos()).abs() < 1e-13);
    assert!((vals.theta_p[1] - l.normalize().dot(&(pose.rotation * ln)).acos()).abs() < 1e-13);
    // Explicit directions equal to the nominal ones reproduce it.
    let explicit = platform
        .with_mounting(MountingSpec::Explicit(
            *platform.base_directions(),
            *platform.plate_directions(),
        ))
        .unwrap();
    let e = evaluate(&explicit, &pose);
    assert_eq!(e.theta_b, vals.theta_b);
    assert_eq!(e.theta_p, vals.theta_p);
}

#[test]
fn nominal_mounting_enlarges_the_feasible_range() {
    // Section 2.3.2.1: with tight joints, mounting along l_n admits poses that normal mounting does not.
    let tight = |m: MountingSpec| {
        let p = Platform::standard().with_mounting(m).unwrap();
        let mut lim = p.limits();
        lim.theta_b_max = 15f64.to_radians();
        lim.theta_p_max = 15f64.to_radians();
        p.with_limits(lim).unwrap()
    };
    let normal = tight(MountingSpec::Normal);
    let nominal = tight(MountingSpec::Nominal);
    let pose = Pose::from_rpy_deg(0.0, 0.0, 5.6, 0.0, 0.0, 0.0);
    assert!(!is_feasible(&normal, &pose));
    assert!(is_feasible(&nominal, &pose));
    let rep = check(&normal, &pose);
    assert!(!rep.feasible);
    assert!(matches!(
        rep.binding.kind,
        ConstraintKind::BaseJoint | ConstraintKind::PlateJoint
    ));
}

#[test]
fn binding_constraint_and_feasibility_agree() {
    let platform = Platform::standard();
    // Too high: every leg beyond Lmax.
    let rep = check(&platform, &Pose::from_rpy_deg(0.0, 0.0, 8.0, 0.0, 0.0, 0.0));
    assert!(!rep.feasible);
    assert_eq!(rep.binding.kind, ConstraintKind::LegMax);
    assert!(rep.binding.margin < 0.0);
    // Too low: Lmin binds.
    let rep = check(&platform, &Pose::from_rpy_deg(0.0, 0.0, 3.5, 0.0, 0.0, 0.0));
    assert_eq!(rep.binding.kind, ConstraintKind::LegMin);
    // The fast test and the full report agree on random poses.
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut feasible = 0;
    for _ in 0..5000 {
        let pose = common::random_pose(&mut rng, 3.0, (3.0, 8.0), 40.0);
        let rep = check(&platform, &pose);
        assert_eq!(rep.feasible, is_feasible(&platform, &pose));
        assert_eq!(rep.feasible, rep.binding.margin >= 0.0);
        feasible += rep.feasible as usize;
    }
    assert!(feasible > 100 && feasible < 4900, "{feasible}");
}
