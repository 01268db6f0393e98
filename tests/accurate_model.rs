//! The accurate model of chapter 3: equality with the conventional model at
//! nominal parameters (IK and FK), leg FK ∘ IK round trips with perturbed
//! parameters, and its Jacobians (chain, manipulator by implicit
//! differentiation, forward kinematics, parameters) against finite
//! differences.

use nalgebra::{DVector, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use stewart_opt::constraints::is_feasible;
use stewart_opt::model::accurate::{
    AccurateModel, LegIkOptions, LEG_PARAMETERS, LEG_PARAMETER_IS_ANGLE, PARAMETERS,
};
use stewart_opt::model::forward::forward_kinematics;
use stewart_opt::platform::{JointSpec, MountingSpec};
use stewart_opt::{
    ConventionalModel, FkMethod, FkOptions, KinematicModel, ModelError, Platform, Pose,
};

#[path = "common/counting_alloc.rs"]
mod counting_alloc;

fn fau() -> Platform {
    Platform::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/fau.toml")).unwrap()
}

/// A platform with explicit, irregular joints (base joints off the base
/// plane, one on the Y axis), so that T0 is not of Table 3.3's form.
fn explicit() -> Platform {
    let s = Platform::standard();
    let mut b = *s.base_joints();
    let mut p = *s.plate_joints();
    b[0].z = 0.3;
    b[1] = Vector3::new(0.0, 3.2, -0.2);
    b[4].x += 0.4;
    p[2].z = -0.1;
    p[3] *= 1.2;
    Platform::new(
        "explicit",
        s.units(),
        JointSpec::Explicit(b, p),
        s.limits(),
        MountingSpec::Normal,
    )
    .unwrap()
}

/// Feasible poses: x, y within ±r, z in [z0, z1], angles within ±a degrees.
fn poses(platform: &Platform, n: usize, seed: u64, r: f64, z: (f64, f64), a: f64) -> Vec<Pose> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(n);
    let a = a.to_radians();
    while out.len() < n {
        let pose = Pose::from_rpy(
            rng.random_range(-r..r),
            rng.random_range(-r..r),
            rng.random_range(z.0..z.1),
            rng.random_range(-a..a),
            rng.random_range(-a..a),
            rng.random_range(-a..a),
        );
        if is_feasible(platform, &pose) {
            out.push(pose);
        }
    }
    out
}

/// Uniform deviations within `scale` times the seed's tolerances (section
/// 4.2) in the unit `inch` (one inch in the platform's unit): T0 lengths
/// 0.24 in, T0 angles 1°, joint lengths 0.004 in, joint angles 0.1°, plate
/// joints 0.012 in, offsets 0.024 in.
fn deviations(rng: &mut ChaCha8Rng, inch: f64, scale: f64) -> DVector<f64> {
    let mut d = DVector::zeros(PARAMETERS);
    for i in 0..PARAMETERS {
        let k = i % LEG_PARAMETERS;
        let half = match k {
            0 | 1 => 0.24 * inch,
            2 | 3 => 1f64.to_radians(),
            18..=20 => 0.012 * inch,
            21 => 0.024 * inch,
            _ if LEG_PARAMETER_IS_ANGLE[k] => 0.1f64.to_radians(),
            _ => 0.004 * inch,
        } * scale;
        d[i] = rng.random_range(-half..half);
    }
    d
}

fn pose_distance(a: &Pose, b: &Pose) -> (f64, f64) {
    (a.position_distance(b), a.rotation_distance(b))
}

#[test]
fn nominal_readings_equal_the_conventional_model() {
    for (platform, r, z) in [
        (Platform::standard(), 2.0, (4.0, 7.5)),
        (fau(), 2.0, (4.0, 7.5)),
        (explicit(), 1.5, (4.5, 7.0)),
    ] {
        let conv = ConventionalModel::new(&platform);
        let acc = AccurateModel::new(&platform);
        for pose in poses(&platform, 2000, 7, r, z, 20.0) {
            let (rc, jc) = conv.readings_and_jacobian(&pose).unwrap();
            let ra = acc.readings(&pose).unwrap();
            let (rg, jg) = acc.readings_and_jacobian_general(&pose).unwrap();
            assert!(
                (ra - rc).amax() <= 1e-12,
                "{}: readings differ by {}",
                platform.name(),
                (ra - rc).amax()
            );
            assert!(
                (rg - rc).amax() <= 1e-12,
                "{}: chain readings differ by {}",
                platform.name(),
                (rg - rc).amax()
            );
            assert!(
                (jg - jc).amax() <= 1e-10,
                "{}: chain Jacobian differs by {}",
                platform.name(),
                (jg - jc).amax()
            );
        }
    }
}

#[test]
fn nominal_forward_kinematics_equals_the_conventional_model() {
    for platform in [fau(), explicit()] {
        let conv = ConventionalModel::new(&platform);
        let acc = AccurateModel::new(&platform);
        for (k, pose) in poses(&platform, 300, 11, 1.5, (4.5, 7.0), 15.0)
            .iter()
            .enumerate()
        {
            let r = conv.readings(pose).unwrap();
            let method = [FkMethod::Newton, FkMethod::SeedFiniteDifference][k % 2];
            let opt = FkOptions {
                method,
                ..FkOptions::default()
            };
            let a = forward_kinematics(&acc, &r, None, &opt).unwrap();
            let c = forward_kinematics(&conv, &r, None, &opt).unwrap();
            let (dp, dr) = pose_distance(&a.pose, &c.pose);
            assert!(
                dp <= 1e-12 && dr <= 1e-12,
                "{} {method:?}: FK differs by {dp:e}, {dr:e}",
                platform.name()
            );
            let (dp, dr) = pose_distance(&a.pose, pose);
            assert!(
                dp <= 1e-10 && dr <= 1e-10,
                "{}: FK misses the commanded pose",
                platform.name()
            );
        }
    }
}

/// The closed form of eqs. (4.5)–(4.17) inverts the train exactly at
/// nominal joints and picks the branch θ1, θ2, θ5 ∈ (0°, 180°) of Fig. 4.1.
#[test]
fn closed_form_inverts_the_nominal_train_on_the_seeds_branch() {
    for platform in [fau(), explicit()] {
        let acc = AccurateModel::new(&platform);
        for pose in poses(&platform, 500, 3, 1.5, (4.5, 7.0), 20.0) {
            for i in 0..6 {
                let leg = acc.leg(i);
                let v = leg.closed_form(&pose).unwrap();
                let (dp, dr) = pose_distance(&leg.forward(&v), &pose);
                assert!(dp < 1e-12 && dr < 1e-12, "leg {i}: {dp:e} {dr:e}");
                for (name, t) in [
                    ("theta1", v[0]),
                    ("theta2", v[1]),
                    ("theta5", v[4]),
                    ("theta6", v[5]),
                ] {
                    assert!(t > 0.0 && t < std::f64::consts::PI, "leg {i} {name} = {t}");
                }
                let sol = leg.inverse(&pose, &LegIkOptions::default()).unwrap();
                assert_eq!(sol.iterations, 0, "the closed form needs no Newton step");
            }
        }
    }
}

#[test]
fn leg_round_trip_with_perturbed_parameters() {
    let platform = fau();
    let inch = 1.0 / 12.0;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut max_iter = 0;
    for scale in [1.0, 10.0] {
        for draw in 0..5 {
            let model = AccurateModel::new(&platform)
                .with_deviations(&deviations(&mut rng, inch, scale))
                .unwrap();
            for pose in poses(&platform, 100, 100 + draw, 1.5, (4.5, 7.0), 15.0) {
                for i in 0..6 {
                    let leg = model.leg(i);
                    assert!(!leg.has_nominal_joints());
                    // IK then FK gives the pose back.
                    let sol = leg.inverse(&pose, &model.ik).unwrap();
                    max_iter = max_iter.max(sol.iterations);
                    let (dp, dr) = pose_distance(&leg.forward(&sol.joints), &pose);
                    assert!(dp < 1e-10 && dr < 1e-10, "leg {i}: {dp:e} {dr:e}");
                    // FK then IK gives the joints back.
                    let v = sol.joints + Vector6::new(0.01, -0.02, 0.05, 0.03, 0.02, -0.01);
                    let back = leg.inverse(&leg.forward(&v), &model.ik).unwrap();
                    assert!(
                        (back.joints - v).amax() < 1e-10,
                        "leg {i}: joints {}",
                        (back.joints - v).amax()
                    );
                }
            }
        }
    }
    assert!(
        (1..=6).contains(&max_iter),
        "Newton from the closed form took {max_iter} iterations"
    );
}

#[test]
fn implicit_manipulator_jacobian_matches_finite_differences() {
    let platform = fau();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let model = AccurateModel::new(&platform)
        .with_deviations(&deviations(&mut rng, 1.0 / 12.0, 10.0))
        .unwrap();
    let h = 1e-6;
    for pose in poses(&platform, 20, 21, 1.5, (4.5, 7.0), 15.0) {
        let j = model.readings_jacobian(&pose).unwrap();
        for k in 0..6 {
            let mut t = Vector6::zeros();
            t[k] = h;
            let fd = (model.readings(&pose.moved_by(&t)).unwrap()
                - model.readings(&pose.moved_by(&-t)).unwrap())
                / (2.0 * h);
            assert!(
                (fd - j.column(k)).amax() < 1e-7,
                "twist {k}: {}",
                (fd - j.column(k)).amax()
            );
        }
    }
}

/// The FK Jacobian `∂x/∂r = J⁻¹` (implicit differentiation) against
/// finite differences of the forward kinematics itself.
#[test]
fn forward_kinematics_jacobian_matches_finite_differences() {
    let platform = fau();
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    let model = AccurateModel::new(&platform)
        .with_deviations(&deviations(&mut rng, 1.0 / 12.0, 1.0))
        .unwrap();
    let opt = FkOptions::default();
    let h = 1e-6;
    for pose in poses(&platform, 10, 22, 1.5, (4.5, 7.0), 15.0) {
        let r = model.readings(&pose).unwrap();
        let jinv = model
            .readings_jacobian(&pose)
            .unwrap()
            .try_inverse()
            .unwrap();
        for k in 0..6 {
            let mut d = Vector6::zeros();
            d[k] = h;
            let xp = forward_kinematics(&model, &(r + d), Some(&pose), &opt)
                .unwrap()
                .pose;
            let xm = forward_kinematics(&model, &(r - d), Some(&pose), &opt)
                .unwrap()
                .pose;
            let dq = (xp.position - xm.position) / (2.0 * h);
            let e = (xp.rotation * xm.rotation.inverse()).into_inner();
            let dw = Vector3::new(
                e[(2, 1)] - e[(1, 2)],
                e[(0, 2)] - e[(2, 0)],
                e[(1, 0)] - e[(0, 1)],
            ) / (4.0 * h);
            let fd = Vector6::new(dq.x, dq.y, dq.z, dw.x, dw.y, dw.z);
            let col = jinv.column(k);
            assert!(
                (fd - col).amax() < 1e-6 * col.amax().max(1.0),
                "reading {k}: {}",
                (fd - col).amax()
            );
        }
    }
}

#[test]
fn parameter_jacobian_matches_finite_differences() {
    let platform = fau();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let model = AccurateModel::new(&platform)
        .with_deviations(&deviations(&mut rng, 1.0 / 12.0, 10.0))
        .unwrap();
    let u = model.parameters();
    let h = 1e-6;
    for pose in poses(&platform, 3, 23, 1.5, (4.5, 7.0), 15.0) {
        let j = model.parameter_jacobian(&pose).unwrap();
        assert_eq!((j.nrows(), j.ncols()), (6, PARAMETERS));
        for k in 0..PARAMETERS {
            let (mut up, mut um) = (u.clone(), u.clone());
            up[k] += h;
            um[k] -= h;
            let fd = (model.with_parameters(&up).unwrap().readings(&pose).unwrap()
                - model.with_parameters(&um).unwrap().readings(&pose).unwrap())
                / (2.0 * h);
            let col: Vector6<f64> = j.column(k).fixed_rows::<6>(0).into_owned();
            assert!(
                (fd - col).amax() < 1e-7,
                "{}: {}",
                model.parameter_names()[k],
                (fd - col).amax()
            );
        }
        // Off-block entries are exactly zero; the offset derivative is −1.
        assert_eq!(j[(0, LEG_PARAMETERS)], 0.0);
        assert_eq!(j[(2, 2 * LEG_PARAMETERS + 21)], -1.0);
    }
}

#[test]
fn forward_kinematics_round_trip_with_perturbed_parameters_all_methods() {
    let platform = fau();
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let model = AccurateModel::new(&platform)
        .with_deviations(&deviations(&mut rng, 1.0 / 12.0, 1.0))
        .unwrap();
    let methods = [
        FkMethod::Newton,
        FkMethod::GaussNewton,
        FkMethod::LevenbergMarquardt,
        FkMethod::SeedFiniteDifference,
    ];
    for (k, pose) in poses(&platform, 200, 24, 1.5, (4.5, 7.0), 15.0)
        .iter()
        .enumerate()
    {
        let r = model.readings(pose).unwrap();
        let method = methods[k % 4];
        let sol = forward_kinematics(
            &model,
            &r,
            None,
            &FkOptions {
                method,
                ..FkOptions::default()
            },
        )
        .unwrap();
        let (dp, dr) = pose_distance(&sol.pose, pose);
        assert!(dp < 1e-9 && dr < 1e-9, "{method:?}: {dp:e} {dr:e}");
    }
}

#[test]
fn non_convergence_is_an_error_with_its_residual() {
    let platform = fau();
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let model = AccurateModel::new(&platform)
        .with_deviations(&deviations(&mut rng, 1.0 / 12.0, 1.0))
        .unwrap();
    let pose = Pose::from_rpy_deg(0.2, -0.1, 6.0, 5.0, 0.0, 2.0);
    let stingy = model.clone().with_ik_options(LegIkOptions {
        max_iterations: 0,
        ..LegIkOptions::default()
    });
    match stingy.readings(&pose) {
        Err(ModelError::NotConverged {
            residual,
            tolerance,
            iterations,
            ..
        }) => {
            assert_eq!(iterations, 0);
            assert!(residual > tolerance && residual < 0.1, "{residual}");
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
    // Readings no pose can produce: an error, not a pose.
    let r = Vector6::new(4.6, 7.4, 4.6, 7.4, 4.6, 20.0);
    assert!(forward_kinematics(&model, &r, None, &FkOptions::default()).is_err());
    // Non-finite parameters are refused.
    let mut u = model.parameters();
    u[5] = f64::NAN;
    assert!(matches!(
        model.with_parameters(&u),
        Err(ModelError::BadInput(_))
    ));
    assert!(model.with_parameters(&DVector::zeros(3)).is_err());
}

#[test]
fn parameter_names_follow_the_issue() {
    let model = AccurateModel::new(&fau());
    let names = model.parameter_names();
    assert_eq!(names.len(), 132);
    assert_eq!(names[0], "leg1.a0");
    assert_eq!(names[3], "leg1.theta0");
    assert_eq!(names[21], "leg1.off");
    assert_eq!(names[22 + 10], "leg2.alpha3");
    assert_eq!(names[131], "leg6.off");
    assert_eq!(model.with_parameters(&model.parameters()).unwrap(), model);
    // Table 3.3: leg 2 of the FAU platform has theta0 = 120° − 30°, a0 = Rb.
    let u = model.parameters();
    assert!((u[22 + 3] - 90f64.to_radians()).abs() < 1e-15);
    assert_eq!(u[22], 3.0);
}

/// `forward` without a start (the model's `default_start`) starts from the conventional solution with the
/// same joint points: same pose as from the seed's start, fewer iterations.
#[test]
fn predicted_start_gives_the_same_pose_in_fewer_iterations() {
    let platform = fau();
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let model = AccurateModel::new(&platform)
        .with_deviations(&deviations(&mut rng, 1.0 / 12.0, 1.0))
        .unwrap();
    let (mut seed_iters, mut predicted_iters) = (0, 0);
    for pose in poses(&platform, 100, 25, 1.5, (4.5, 7.0), 15.0) {
        let r = model.readings(&pose).unwrap();
        let a = forward_kinematics(
            &model,
            &r,
            Some(&model.seed_start(&r)),
            &FkOptions::default(),
        )
        .unwrap();
        let b = model.forward(&r, None, &FkOptions::default()).unwrap();
        let (dp, dr) = pose_distance(&a.pose, &b.pose);
        assert!(dp < 1e-11 && dr < 1e-11, "{dp:e} {dr:e}");
        seed_iters += a.iterations;
        predicted_iters += b.iterations;
    }
    assert!(
        predicted_iters < seed_iters,
        "{predicted_iters} vs {seed_iters}"
    );
}

/// The hot paths (general leg IK, readings with the implicit Jacobian,
/// Newton forward kinematics from the seed's start, a warm start and the
/// predicted start) do not touch the heap.
#[test]
fn hot_paths_do_not_allocate() {
    let platform = fau();
    let mut rng = ChaCha8Rng::seed_from_u64(16);
    let model = AccurateModel::new(&platform)
        .with_deviations(&deviations(&mut rng, 1.0 / 12.0, 1.0))
        .unwrap();
    let ps = poses(&platform, 20, 26, 1.5, (4.5, 7.0), 15.0);
    let readings: Vec<Vector6<f64>> = ps.iter().map(|p| model.readings(p).unwrap()).collect();
    let options = FkOptions::default();
    let (allocs, sink) = counting_alloc::allocations(|| {
        let mut sink = 0.0;
        for (k, p) in ps.iter().enumerate() {
            let (r, j) = model.readings_and_jacobian(p).unwrap();
            let a = forward_kinematics(&model, &readings[k], None, &options).unwrap();
            let b = forward_kinematics(
                &model,
                &readings[k],
                Some(&ps[k.saturating_sub(1)]),
                &options,
            )
            .unwrap();
            let c = model.forward(&readings[k], None, &options).unwrap();
            let leg = model.leg(k % 6).inverse(p, &model.ik).unwrap();
            sink += r[0] + j[(0, 0)] + a.residual + b.pose.position.z + c.residual + leg.joints[2];
        }
        sink
    });
    assert!(sink.is_finite());
    assert_eq!(allocs, 0, "heap allocations in the hot paths");
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 64, ..Default::default() })]

    /// Property form of the implicit-differentiation check: for any draw of
    /// the parameters within 10× the seed's tolerances and any pose of a box
    /// around the home pose, the manipulator Jacobian matches central
    /// differences of the general inverse kinematics.
    #[test]
    fn implicit_jacobian_matches_finite_differences_everywhere(
        seed in 0u64..1_000_000,
        x in -1.0f64..1.0, y in -1.0f64..1.0, z in 5.0f64..6.5,
        roll in -10.0f64..10.0, pitch in -10.0f64..10.0, yaw in -10.0f64..10.0,
    ) {
        let platform = fau();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let model = AccurateModel::new(&platform).with_deviations(&deviations(&mut rng, 1.0 / 12.0, 10.0)).unwrap();
        let pose = Pose::from_rpy_deg(x, y, z, roll, pitch, yaw);
        let j = model.readings_jacobian(&pose).unwrap();
        let h = 1e-6;
        for k in 0..6 {
            let mut t = Vector6::zeros();
            t[k] = h;
            let fd = (model.readings(&pose.moved_by(&t)).unwrap() - model.readings(&pose.moved_by(&-t)).unwrap()) / (2.0 * h);
            proptest::prop_assert!((fd - j.column(k)).amax() < 1e-7, "twist {}: {}", k, (fd - j.column(k)).amax());
        }
    }
}
