//! Solver statuses tell the truth (issue 8, class 8): argmin Gauss–Newton's
//! iteration count is the number of steps it needed, Levenberg–Marquardt
//! converges in as few, and no method reports convergence with a
//! non-finite pose or residual.

use nalgebra::Vector6;
use stewart_opt::{
    ConventionalModel, FkMethod, FkOptions, KinematicModel, ModelError, Platform, Pose,
};

fn readings(model: &ConventionalModel, pose: &Pose) -> Vector6<f64> {
    model.readings(pose).unwrap()
}

#[test]
fn iteration_counts_are_the_steps_needed() {
    let p = Platform::standard();
    let m = ConventionalModel::new(&p);
    let pose = Pose::from_rpy_deg(0.3, -0.2, 5.6, 4.0, -3.0, 2.0);
    let r = readings(&m, &pose);
    let mut counts = Vec::new();
    for method in [
        FkMethod::Newton,
        FkMethod::GaussNewton,
        FkMethod::LevenbergMarquardt,
    ] {
        let o = FkOptions {
            method,
            ..Default::default()
        };
        let s = m.forward(&r, None, &o).unwrap();
        assert!(
            (s.pose.position - pose.position).norm() < 1e-9,
            "{method:?}"
        );
        assert!(s.residual <= 1e-12 * 6.0, "{method:?}: {}", s.residual);
        counts.push(s.iterations);
    }
    // Newton takes a handful of steps; the argmin solvers stop as soon as
    // the residual meets the tolerance, not at the iteration limit (50).
    assert!(counts[0] <= 8, "{counts:?}");
    assert!(counts[1] <= counts[0] + 2, "Gauss-Newton: {counts:?}");
    assert!(
        counts[2] <= counts[0] + 4,
        "Levenberg-Marquardt: {counts:?}"
    );
    // With an iteration limit of one, a solve that needs more is not converged.
    let o = FkOptions {
        method: FkMethod::GaussNewton,
        max_iterations: 1,
        ..Default::default()
    };
    assert!(matches!(
        m.forward(&r, None, &o),
        Err(ModelError::NotConverged { .. })
    ));
}

#[test]
fn no_convergence_on_absurd_or_non_finite_readings() {
    let p = Platform::standard();
    let m = ConventionalModel::new(&p);
    for method in [
        FkMethod::Newton,
        FkMethod::GaussNewton,
        FkMethod::LevenbergMarquardt,
        FkMethod::SeedFiniteDifference,
    ] {
        let o = FkOptions {
            method,
            ..Default::default()
        };
        for legs in [1e308, f64::INFINITY, f64::NAN, -1e308] {
            let r = Vector6::repeat(legs);
            match m.forward(&r, None, &o) {
                Ok(s) => panic!("{method:?} at legs {legs}: converged to {:?}", s.pose),
                Err(e) => assert!(!e.to_string().is_empty()),
            }
        }
    }
}

#[test]
fn unreachable_readings_stall_or_fail_with_their_residual() {
    // One leg far longer than the others: no pose has these readings.
    let p = Platform::standard();
    let m = ConventionalModel::new(&p);
    let r = Vector6::new(40.0, 5.0, 5.0, 5.0, 5.0, 5.0);
    for method in [
        FkMethod::Newton,
        FkMethod::GaussNewton,
        FkMethod::LevenbergMarquardt,
    ] {
        let o = FkOptions {
            method,
            ..Default::default()
        };
        match m.forward(&r, None, &o) {
            Err(ModelError::NotConverged { residual, .. })
            | Err(ModelError::Singular { residual, .. }) => {
                assert!(residual > 1e-6, "{method:?}: {residual}")
            }
            other => panic!("{method:?}: {other:?}"),
        }
    }
}

#[test]
fn a_singular_start_is_reported_as_singular_by_every_method() {
    // Base and plate joints one above the other: from the seed's start every
    // leg is vertical, so the Jacobian has zero columns for x and y.
    use stewart_opt::platform::{Generator, JointSpec, Limits, MountingSpec};
    let p = Platform::new(
        "vertical",
        stewart_opt::Unit::In,
        JointSpec::Generated(Generator {
            rb: 2.0,
            rp: 2.0,
            alpha_b: 20f64.to_radians(),
            alpha_p: 20f64.to_radians(),
        }),
        Limits {
            l_min: 4.5,
            l_max: 7.5,
            theta_b_max: 45f64.to_radians(),
            theta_p_max: 45f64.to_radians(),
            link_diameter: 0.1,
        },
        MountingSpec::Normal,
    )
    .unwrap();
    let m = ConventionalModel::new(&p);
    let r = Vector6::new(6.0, 6.1, 6.0, 6.1, 6.0, 6.1);
    for method in [FkMethod::Newton, FkMethod::GaussNewton] {
        let o = FkOptions {
            method,
            ..Default::default()
        };
        match m.forward(&r, None, &o) {
            Err(ModelError::Singular { .. }) => {}
            other => panic!("{method:?}: expected a singular Jacobian, got {other:?}"),
        }
    }
}
