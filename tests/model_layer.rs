//! The model layer calibration is written against: nominal parameters and
//! deviations, kinds and scales, name selection, the run-time `Model`, and
//! the analytic Jacobians against the shared finite-difference checker.

use nalgebra::DVector;
use std::path::Path;
use stewart_opt::calibration::simulate::{perturbed_parameters, spread_poses};
use stewart_opt::model::accurate::AccurateModel;
use stewart_opt::model::check::{parameter_jacobian_fd, readings_jacobian_fd};
use stewart_opt::model::sensitivity::{pose_error_jacobian, twist_jacobian};
use stewart_opt::model::{Model, ParameterKind};
use stewart_opt::{ConventionalModel, FkOptions, KinematicModel, Platform};

fn models() -> Vec<Model> {
    let p = Platform::from_file(Path::new("problems/fau.toml")).unwrap();
    let c = ConventionalModel::new(&p);
    let a = AccurateModel::new(&p);
    let dc = perturbed_parameters(&c.parameters(), &(c.default_scales() * 5.0), 1);
    let da = perturbed_parameters(&a.parameters(), &(a.default_scales() * 5.0), 2);
    vec![
        Model::Conventional(c.with_parameters(&dc).unwrap()),
        Model::Accurate(a.with_parameters(&da).unwrap()),
    ]
}

#[test]
fn nominal_deviations_kinds_and_scales() {
    for m in models() {
        let n = m.parameter_count();
        assert_eq!(m.nominal_parameters().len(), n);
        let d = m.deviations();
        assert!(d.amax() > 0.0 && d.amax() < 1.0);
        assert_eq!((m.parameters() - m.nominal_parameters() - &d).amax(), 0.0);
        let kinds = m.parameter_kinds();
        assert_eq!(kinds.len(), n);
        assert_eq!(
            kinds
                .iter()
                .filter(|k| **k == ParameterKind::Offset)
                .count(),
            6
        );
        let s = m.default_scales();
        assert!(s.iter().all(|v| *v > 0.0));
        // Back to nominal keeps the nominal.
        let back = m.with_parameters(&m.nominal_parameters()).unwrap();
        assert_eq!(back.deviations().amax(), 0.0);
    }
    let [c, a] = <[Model; 2]>::try_from(models()).unwrap();
    assert_eq!(c.parameter_kinds()[0], ParameterKind::Length);
    assert_eq!(a.parameter_kinds()[2], ParameterKind::Angle); // leg1.alpha0
    assert!((c.characteristic_length() - 2.0).abs() < 1e-12); // (Rb + Rp)/2
}

#[test]
fn selection_by_names_and_globs() {
    let [c, a] = <[Model; 2]>::try_from(models()).unwrap();
    assert_eq!(c.select_parameters("*").unwrap().len(), 42);
    assert_eq!(
        c.select_parameters("b*z,off*").unwrap(),
        vec![2, 5, 8, 11, 14, 17, 36, 37, 38, 39, 40, 41]
    );
    assert_eq!(a.select_parameters("leg*.*").unwrap().len(), 132);
    let s = a.select_parameters("leg*.off,leg2.alpha*").unwrap();
    assert_eq!(s.len(), 6 + 7);
    assert!(a.select_parameters("b1x").is_err());
}

#[test]
fn analytic_jacobians_match_the_shared_finite_difference_checker() {
    for m in models() {
        for pose in spread_poses(4, 5.8, 1.0, 0.6, 12.0, 3) {
            let j = m.readings_jacobian(&pose).unwrap();
            let fd = readings_jacobian_fd(&m, &pose, 1e-6).unwrap();
            assert!((j - fd).amax() < 1e-7, "{} pose Jacobian", m.model_name());
            let ju = m.parameter_jacobian(&pose).unwrap();
            let fu = parameter_jacobian_fd(&m, &pose, 1e-3).unwrap();
            assert!(
                (&ju - &fu).amax() < 1e-7,
                "{} parameter Jacobian: {:e}",
                m.model_name(),
                (&ju - &fu).amax()
            );
        }
    }
}

/// The pose-error Jacobian is the readings-preserving motion: moving the
/// parameters by `du` and the pose by the predicted twist leaves every
/// reading unchanged to second order; columns and scales select and scale.
#[test]
fn sensitivity_keeps_readings_and_selects_columns() {
    for m in models() {
        let pose = spread_poses(1, 5.8, 1.0, 0.6, 12.0, 8)[0];
        let n = m.parameter_count();
        let du = DVector::from_fn(n, |k, _| {
            1e-6 * m.default_scales()[k] * ((k as f64) * 0.7).sin()
        });
        let t = twist_jacobian(&m, &pose, None, None).unwrap() * &du;
        let moved = m.with_parameters(&(m.parameters() + &du)).unwrap();
        let t6 = nalgebra::Vector6::from_column_slice(t.as_slice());
        let change =
            (moved.readings(&pose.moved_by(&t6)).unwrap() - m.readings(&pose).unwrap()).amax();
        assert!(change < 1e-12, "{}: {change:e}", m.model_name());
        let cols = [0usize, 5, n - 1];
        let sc = [2.0, 3.0, 4.0];
        let all = pose_error_jacobian(&m, &pose, None, None).unwrap();
        let some = pose_error_jacobian(&m, &pose, Some(&cols), Some(&sc)).unwrap();
        for (i, &c) in cols.iter().enumerate() {
            assert!((some.column(i) - all.column(c) * sc[i]).amax() <= 1e-13 * all.amax() * sc[i]);
        }
        assert!(pose_error_jacobian(&m, &pose, Some(&[n]), None).is_err());
    }
    let _ = FkOptions::default();
}
