//! Analytic Jacobians against central finite differences, over random poses
//! and perturbed geometries (proptest).

use nalgebra::{DVector, Vector6};
use proptest::prelude::*;
use stewart_opt::model::forward::FkProblem;
use stewart_opt::{ConventionalModel, KinematicModel, Platform, Pose};

fn pose_strategy() -> impl Strategy<Value = Pose> {
    (
        -2.0..2.0f64,
        -2.0..2.0f64,
        4.0..7.0f64,
        -40.0..40.0f64,
        -30.0..30.0f64,
        -30.0..30.0f64,
    )
        .prop_map(|(x, y, z, r, p, w)| Pose::from_rpy_deg(x, y, z, r, p, w))
}

fn model_strategy() -> impl Strategy<Value = ConventionalModel> {
    proptest::collection::vec(-0.05..0.05f64, 42).prop_map(|d| {
        let m = ConventionalModel::new(&Platform::standard());
        m.with_parameters(&(m.parameters() + DVector::from_vec(d)))
            .unwrap()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn manipulator_jacobian_is_the_twist_derivative(pose in pose_strategy(), model in model_strategy()) {
        let j = model.readings_jacobian(&pose).unwrap();
        let h = 1e-6;
        for k in 0..6 {
            let mut t = Vector6::zeros();
            t[k] = h;
            let fd = (model.readings(&pose.moved_by(&t)).unwrap() - model.readings(&pose.moved_by(&-t)).unwrap()) / (2.0 * h);
            prop_assert!((fd - j.column(k)).amax() < 1e-8, "column {}", k);
        }
    }

    #[test]
    fn parameter_jacobian_is_the_parameter_derivative(pose in pose_strategy(), model in model_strategy()) {
        let j = model.parameter_jacobian(&pose).unwrap();
        let u = model.parameters();
        let h = 1e-6;
        for k in 0..42 {
            let (mut up, mut um) = (u.clone(), u.clone());
            up[k] += h;
            um[k] -= h;
            let fd = (model.with_parameters(&up).unwrap().readings(&pose).unwrap()
                - model.with_parameters(&um).unwrap().readings(&pose).unwrap()) / (2.0 * h);
            prop_assert!((fd - j.column(k)).amax() < 1e-8, "parameter {}", k);
        }
    }

    #[test]
    fn argmin_problem_jacobian_is_the_pose_vector_derivative(pose in pose_strategy()) {
        let model = ConventionalModel::new(&Platform::standard());
        let problem = FkProblem { model: &model, readings: Vector6::repeat(5.5) };
        let x = pose.to_vector();
        let j = problem.jacobian6(&x).unwrap();
        let h = 1e-6;
        for k in 0..6 {
            let (mut xp, mut xm) = (x, x);
            xp[k] += h;
            xm[k] -= h;
            let fd = (model.readings(&Pose::from_vector(&xp)).unwrap() - model.readings(&Pose::from_vector(&xm)).unwrap()) / (2.0 * h);
            prop_assert!((fd - j.column(k)).amax() < 1e-8, "column {}", k);
        }
    }
}
