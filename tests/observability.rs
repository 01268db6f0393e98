//! Observability of the identification Jacobian (chapter 7, item 3): the
//! rank and null space of the 132-parameter accurate model at nominal
//! parameters, the conventional model's full rank, and the regularised
//! 132-parameter identification.

use std::path::Path;
use stewart_opt::calibration::simulate::{measure, perturbed_parameters, spread_poses, Noise};
use stewart_opt::calibration::{
    analyse, identification_jacobian, identify, scales, IdentifyOptions, Regularisation,
    ResidualKind,
};
use stewart_opt::model::accurate::AccurateModel;
use stewart_opt::tolerance::Tolerances;
use stewart_opt::units::Unit;
use stewart_opt::{ConventionalModel, FkOptions, KinematicModel, Platform};

fn fau() -> Platform {
    Platform::from_file(Path::new("problems/fau.toml")).unwrap()
}

/// At nominal parameters the 132-parameter Jacobian has rank 54, 9 a leg.
///
/// Why: with nominal parameters every joint axis of a train passes through
/// its joint centre (Table 3.1: α = 90°, a = d = 0 inside the U- and ball
/// joints), and a reading is, to first order, the distance between the two
/// centres along the leg. A parameter that only tilts an axis about a
/// centre (α0, α1, α2, α3, θ3, α4, α5, α6) or shifts the prismatic axis or
/// the ball joint perpendicular to the leg (a2, d2, a4, d5) moves no centre
/// along the leg and changes no reading to first order: 12 single-parameter
/// null directions a leg. And d1 (a shift of the U-joint centre along the
/// first U-joint axis, tangential to the base circle) does exactly what a
/// rotation θ0 of the base point by `dθ0 = −d1/a0` does: one combination of
/// d1 and θ0 a leg. 22 − 12 − 1 = 9 determined a leg: the U-joint centre
/// (a0, d0, θ0 ∼ d1), a1, a5, the ball-joint centre (px, py, pz) and off.
#[test]
fn rank_and_null_space_of_the_132_parameter_jacobian_at_nominal() {
    let m = AccurateModel::new(&fau());
    let data = measure(
        &m,
        &spread_poses(40, 5.8, 1.2, 0.7, 12.0, 3),
        None,
        &Noise::default(),
        0,
    )
    .unwrap();
    let free: Vec<usize> = (0..132).collect();
    let j = identification_jacobian(
        &m,
        &data,
        &free,
        &m.default_scales(),
        ResidualKind::Pose,
        m.characteristic_length(),
        &FkOptions::default(),
    )
    .unwrap();
    let o = analyse(&j, &m.parameter_names(), 40, &Default::default()).unwrap();
    assert_eq!(o.rank, 54);
    assert_eq!(o.null_space.len(), 78);
    assert_eq!(o.condition_number, None);
    // A clear gap: the determined singular values are far above round-off.
    assert!(o.singular_values[53] > 1e-6 * o.singular_values[0]);
    assert!(o.singular_values[54] < 1e-14 * o.singular_values[0]);
    let single = [
        "alpha0", "alpha1", "alpha2", "alpha3", "theta3", "alpha4", "alpha5", "alpha6", "a2", "d2",
        "a4", "d5",
    ];
    let a0: f64 = 3.0; // Rb = 3 ft
    let l = m.characteristic_length();
    for leg in 1..=6 {
        for name in single {
            let full = format!("leg{leg}.{name}");
            assert!(
                o.null_space
                    .iter()
                    .any(|c| c.len() == 1 && c[0].0 == full && (c[0].1 - 1.0).abs() < 1e-9),
                "{full} is not a null direction by itself"
            );
        }
        // d1 and θ0: in scaled units z = u/s, the direction (s_θ0·a0, s_d1)
        // (d1 leading, coefficient 1), i.e. d1·s_d1 = −a0·dθ0 with both coefficients positive.
        let pair = o
            .null_space
            .iter()
            .find(|c| c.len() == 2 && c.iter().any(|(n, _)| *n == format!("leg{leg}.d1")))
            .unwrap_or_else(|| panic!("no d1 combination for leg {leg}"));
        let get = |n: &str| {
            pair.iter()
                .find(|(k, _)| *k == format!("leg{leg}.{n}"))
                .unwrap()
                .1
        };
        // canonical form: the pivot (d1, the larger leverage) has 1, so
        // θ0/d1 = s_d1/(s_θ0·a0)
        let (sd1, st0): (f64, f64) = (1e-3 * l, 1e-3);
        assert_eq!(get("d1"), 1.0, "{pair:?}");
        let expected = sd1 / (a0 * st0);
        assert!((get("theta0") - expected).abs() < 1e-6, "{pair:?}");
        assert!(get("d1") * get("theta0") > 0.0);
        for n in ["a0", "d0", "a1", "a5", "px", "py", "pz", "off"] {
            assert!(
                o.base_set.contains(&format!("leg{leg}.{n}")),
                "leg{leg}.{n} not in the base set"
            );
        }
    }
    assert_eq!(o.base_set.len(), 54);
}

#[test]
fn the_42_conventional_parameters_are_observable_from_7_poses() {
    let m = ConventionalModel::new(&fau());
    let free: Vec<usize> = (0..42).collect();
    for (n, rank) in [(6, 36), (7, 42), (28, 42)] {
        let data = measure(
            &m,
            &spread_poses(n, 5.8, 1.2, 0.7, 12.0, 9),
            None,
            &Noise::default(),
            0,
        )
        .unwrap();
        let j = identification_jacobian(
            &m,
            &data,
            &free,
            &m.default_scales(),
            ResidualKind::Pose,
            m.characteristic_length(),
            &FkOptions::default(),
        )
        .unwrap();
        let o = analyse(&j, &m.parameter_names(), n, &Default::default()).unwrap();
        assert_eq!(o.rank, rank, "{n} poses");
        assert_eq!(o.condition_number.is_some(), rank == 42);
        if rank == 42 {
            assert!(o.indices.O1 > 0.0 && o.indices.O2 > 0.0 && o.indices.O4 <= o.indices.O3);
        }
    }
}

/// All 132 parameters from 40 poses, with Tikhonov toward nominal (the
/// seed's tolerances as prior): converges, says it is regularised and
/// which directions the data leave to the prior; the determined ones are
/// recovered far better than the prior knew them.
#[test]
fn regularised_132_parameter_identification_converges_and_says_what_is_undetermined() {
    let nominal = AccurateModel::new(&fau());
    let s = scales::from_tolerances(&nominal, &Tolerances::dissertation(Unit::Ft));
    let u = perturbed_parameters(&nominal.parameters(), &s, 21);
    let truth = nominal.with_parameters(&u).unwrap();
    let data = measure(
        &truth,
        &spread_poses(40, 5.8, 1.2, 0.7, 12.0, 4),
        None,
        &Noise::default(),
        0,
    )
    .unwrap();
    let free: Vec<usize> = (0..132).collect();
    for regularisation in [
        Regularisation::Tikhonov { weight: 1e-6 },
        Regularisation::TruncatedSvd { tolerance: 1e-6 },
    ] {
        let options = IdentifyOptions {
            scales: Some(s.clone()),
            regularisation,
            history: false,
            ..Default::default()
        };
        let r = identify(&nominal, &data, &free, &options).unwrap();
        assert!(r.status.is_success(), "{regularisation:?}: {:?}", r.status);
        assert!(
            r.residual_rms_after < 5e-3 * r.residual_rms_before,
            "{regularisation:?}: {} → {}",
            r.residual_rms_before,
            r.residual_rms_after
        );
        assert!(r.rank < 132 && !r.observability.null_space.is_empty());
        // What calibration is for: poses predicted from readings at fresh
        // poses. (Single parameters such as `off` are not all well
        // determined: a1 and a5 shift the joint centres nearly along the leg
        // for the small joint angles of a workspace, so off, a1 and a5 are
        // nearly collinear; their combination is what the data fix.)
        let fk = FkOptions::default();
        let (mut before, mut after) = (0.0f64, 0.0f64);
        for pose in spread_poses(20, 5.8, 1.0, 0.6, 10.0, 99) {
            let d = truth.readings(&pose).unwrap();
            let xn = nominal.forward(&d, Some(&pose), &fk).unwrap().pose;
            let xi = r.model.forward(&d, Some(&pose), &fk).unwrap().pose;
            before = before.max(xn.position_distance(&pose));
            after = after.max(xi.position_distance(&pose));
        }
        assert!(
            after < 0.02 * before,
            "{regularisation:?}: pose error {before:e} -> {after:e} ft"
        );
    }
}

/// `--frames`: with the tracker-to-{B} and target-to-{P} transforms free,
/// the 42 conventional parameters lose exactly 12 directions, the rigid
/// motions of the base joints (compensated by the tracker frame) and of the
/// plate joints (compensated by the target frame).
#[test]
fn gauge_freedom_of_the_measurement_frames() {
    use stewart_opt::calibration::{identification_jacobian_with_frames, FRAME_NAMES};
    let m = ConventionalModel::new(&fau());
    let data = measure(
        &m,
        &spread_poses(28, 5.8, 1.2, 0.7, 12.0, 9),
        None,
        &Noise::default(),
        0,
    )
    .unwrap();
    let free: Vec<usize> = (0..42).collect();
    let s = m.default_scales();
    let l = m.characteristic_length();
    let j = identification_jacobian_with_frames(&m, &data, &free, &s, l, &FkOptions::default())
        .unwrap();
    assert_eq!(j.ncols(), 54);
    let mut names = m.parameter_names();
    names.extend(FRAME_NAMES.iter().map(|n| n.to_string()));
    let o = analyse(&j, &names, 28, &Default::default()).unwrap();
    assert_eq!(o.rank, 42, "gauge dimension 12");
    assert_eq!(o.null_space.len(), 12);
    // The analytic gauge directions, in scaled units.
    let (sl, sa) = (1e-3 * l, 1e-3);
    let u = m.parameters();
    let mut gauge = nalgebra::DMatrix::zeros(54, 12);
    for k in 0..3 {
        let mut e = nalgebra::Vector3::zeros();
        e[k] = 1.0;
        for i in 0..6 {
            let b = nalgebra::Vector3::new(u[3 * i], u[3 * i + 1], u[3 * i + 2]);
            let p = nalgebra::Vector3::new(u[18 + 3 * i], u[19 + 3 * i], u[20 + 3 * i]);
            let (rb, rp) = (e.cross(&b), e.cross(&p));
            for c in 0..3 {
                gauge[(3 * i + c, k)] = e[c] / s[3 * i + c]; // base translation
                gauge[(3 * i + c, 3 + k)] = rb[c] / s[3 * i + c]; // base rotation
                gauge[(18 + 3 * i + c, 6 + k)] = e[c] / s[18 + 3 * i + c]; // plate translation
                gauge[(18 + 3 * i + c, 9 + k)] = rp[c] / s[18 + 3 * i + c]; // plate rotation
            }
        }
        gauge[(42 + k, k)] = -1.0 / sl; // tracker translation −τ
        gauge[(45 + k, 3 + k)] = -1.0 / sa; // tracker rotation −ε
        gauge[(48 + k, 6 + k)] = 1.0 / sl; // target translation σ
        gauge[(51 + k, 9 + k)] = 1.0 / sa; // target rotation η
    }
    let jg = &j * &gauge;
    for c in 0..12 {
        let r = jg.column(c).norm() / (j.norm() * gauge.column(c).norm());
        assert!(r < 1e-12, "gauge direction {c}: {r:e}");
    }
    assert_eq!(
        gauge.clone().svd(false, false).rank(1e-9 * gauge.norm()),
        12
    );
    // Offsets are untouched by the gauge and stay individually determined.
    for name in ["off1", "off6"] {
        assert!(
            o.null_space
                .iter()
                .all(|c| c.iter().all(|(n, _)| n != name)),
            "{name}"
        );
    }
    // Fixing the gauge explicitly: holding b1, b2, b3 and p1, p2, p3 (18
    // parameters) at their values leaves every other unknown determined.
    let kept: Vec<usize> = (0..54)
        .filter(|&c| !(c < 9 || (18..27).contains(&c)))
        .collect();
    let jk = nalgebra::DMatrix::from_fn(j.nrows(), kept.len(), |r, c| j[(r, kept[c])]);
    let kept_names: Vec<String> = kept.iter().map(|&c| names[c].clone()).collect();
    let ok = analyse(&jk, &kept_names, 28, &Default::default()).unwrap();
    assert_eq!(ok.rank, kept.len());
}
