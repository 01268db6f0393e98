//! The design interface (named variables ↔ platform, the tilt identities)
//! and the shape-derivative volume gradient against central differences of
//! the fixed-node volume, for every variable kind.

use stewart_opt::platform::{MountingSpec, Platform};
use stewart_opt::workspace::{
    fixed_node_volume, volume, volume_gradient, Design, DesignVar, FrozenRule, LineOptions,
    OrientationSet, RpyBox, SetMode, VolumeOptions,
};

fn rule_for(p: &Platform, set: &OrientationSet) -> FrozenRule {
    let r = volume(p, set, &VolumeOptions::default()).unwrap();
    FrozenRule {
        centre: r.centre.into(),
        panels: 3,
        azimuth: 32,
    }
}

fn check_gradient(design: &Design, vars: &[DesignVar], set: &OrientationSet, rel: f64) {
    let p = design.platform().unwrap();
    let rule = rule_for(&p, set);
    let line = LineOptions::default();
    let g = volume_gradient(design, vars, set, &rule, &line).unwrap();
    let v0 = fixed_node_volume(&p, set, &rule, &line).unwrap();
    assert!((g.volume - v0).abs() <= 1e-12 * v0, "{} vs {v0}", g.volume);
    for (j, &v) in vars.iter().enumerate() {
        let h = if v.is_angle() { 2e-3 } else { 2e-4 };
        let x = design.get(v);
        let fp = fixed_node_volume(
            &design.with(v, x + h).platform().unwrap(),
            set,
            &rule,
            &line,
        )
        .unwrap();
        let fm = fixed_node_volume(
            &design.with(v, x - h).platform().unwrap(),
            set,
            &rule,
            &line,
        )
        .unwrap();
        let cd = (fp - fm) / (2.0 * h);
        // scale: the largest gradient entry per unit, so that entries that are
        // nearly zero are compared absolutely
        let scale = g.gradient.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(
            (g.gradient[j] - cd).abs() <= rel * cd.abs() + 2e-3 * scale,
            "{}: shape derivative {} vs central difference {cd}",
            v.name(),
            g.gradient[j]
        );
    }
}

#[test]
fn gradient_matches_fixed_node_central_differences_normal_mounting() {
    // tilts zero: the normal mounting. The tilts are left out here: at t = 0
    // the base and plate cones coincide (see the kink test below).
    let d = Design::from_platform(&Platform::standard()).unwrap();
    let vars = [
        DesignVar::Rb,
        DesignVar::Rp,
        DesignVar::AlphaB,
        DesignVar::AlphaP,
        DesignVar::Stroke,
    ];
    check_gradient(&d, &vars, &OrientationSet::identity(), 2e-2);
}

#[test]
fn normal_mounting_is_a_kink_in_the_base_tilt() {
    // With n_b = n_p = z and the plate unrotated, the base and plate cones
    // of a leg are the same cone, so the volume is bound by both at once.
    // Tilting the base sockets toward the legs (t > 0) relaxes the base cone
    // but the plate cone still binds: V is flat for t > 0 and falls for
    // t < 0. The volume has a kink there, the central difference averages
    // the two sides, and the shape derivative (which sees the base cone
    // labelled as binding) is the left one-sided derivative.
    let d = Design::from_platform(&Platform::standard()).unwrap();
    let set = OrientationSet::identity();
    let p = d.platform().unwrap();
    let rule = rule_for(&p, &set);
    let line = LineOptions::default();
    let v = |t: f64| {
        fixed_node_volume(
            &d.with(DesignVar::TiltB, t).platform().unwrap(),
            &set,
            &rule,
            &line,
        )
        .unwrap()
    };
    let h = 1e-3;
    let right = (v(h) - v(0.0)) / h;
    let left = (v(0.0) - v(-h)) / h;
    assert!(
        right.abs() < 1e-6 * left.abs(),
        "flat to the right: {right}"
    );
    assert!(left > 1.0, "falls to the left: {left}");
    let g = volume_gradient(&d, &[DesignVar::TiltB], &set, &rule, &line).unwrap();
    assert!((g.gradient[0] - left).abs() < 1e-2 * left);
}

#[test]
fn gradient_matches_fixed_node_central_differences_tilted_sockets() {
    // tilted sockets, so that the joint-angle cones bind with moving axes
    let d = Design::from_platform(&Platform::standard())
        .unwrap()
        .with(DesignVar::TiltB, 12.0)
        .with(DesignVar::TiltP, 8.0)
        .with(DesignVar::Rb, 2.6)
        .with(DesignVar::Rp, 1.4);
    check_gradient(&d, &DesignVar::ALL, &OrientationSet::identity(), 2e-2);
}

#[test]
fn gradient_matches_fixed_node_central_differences_orientation_set() {
    let d = Design::from_platform(&Platform::standard())
        .unwrap()
        .with(DesignVar::TiltB, 10.0);
    let set = OrientationSet::sampled_box(&RpyBox::uniform(0.0, 10.0), 2, SetMode::All);
    check_gradient(&d, &DesignVar::ALL, &set, 3e-2);
}

#[test]
fn zero_tilt_is_the_normal_mounting() {
    let p = Platform::standard();
    let d = Design::from_platform(&p).unwrap();
    assert_eq!(d.get(DesignVar::TiltB), 0.0);
    let q = d.platform().unwrap();
    assert_eq!(q.base_directions(), p.base_directions());
    assert_eq!(q.plate_directions(), p.plate_directions());
    assert_eq!(q.base_joints(), p.base_joints());
    assert_eq!(q.limits(), p.limits());
    // a tiny tilt is explicit but close to normal
    let q = d.with(DesignVar::TiltB, 1e-9).platform().unwrap();
    for i in 0..6 {
        assert!((q.base_directions()[i] - nalgebra::Vector3::z()).norm() < 1e-10);
    }
}

#[test]
fn nominal_tilt_is_the_nominal_mounting_exactly() {
    let p = Platform::standard();
    let nominal = p.with_mounting(MountingSpec::Nominal).unwrap();
    let d = Design::from_platform(&nominal).unwrap();
    let t = d.nominal_tilt();
    assert!((d.get(DesignVar::TiltB) - t).abs() < 1e-9);
    let q = Design::from_platform(&p)
        .unwrap()
        .with(DesignVar::TiltB, t)
        .with(DesignVar::TiltP, t)
        .platform()
        .unwrap();
    for i in 0..6 {
        assert!((q.base_directions()[i] - nominal.base_directions()[i]).norm() < 1e-12);
        assert!((q.plate_directions()[i] - nominal.plate_directions()[i]).norm() < 1e-12);
    }
    // and its volume is the nominal platform's
    let set = OrientationSet::identity();
    let a = volume(&q, &set, &VolumeOptions::default()).unwrap();
    let b = volume(&nominal, &set, &VolumeOptions::default()).unwrap();
    assert!((a.volume - b.volume).abs() < 1e-9 * b.volume);
}

#[test]
fn stroke_keeps_c_fixed_and_round_trips() {
    let p = Platform::standard();
    let d = Design::from_platform(&p).unwrap();
    assert!((d.get(DesignVar::Stroke) - 3.0).abs() < 1e-12);
    assert!((d.constant() - 1.5).abs() < 1e-12);
    let q = d.with(DesignVar::Stroke, 2.0).platform().unwrap();
    assert!((q.limits().l_min - 3.5).abs() < 1e-12);
    assert!((q.limits().l_max - 5.5).abs() < 1e-12);
    let back = Design::from_platform(&q).unwrap();
    for v in DesignVar::ALL {
        assert!((back.get(v) - d.with(DesignVar::Stroke, 2.0).get(v)).abs() < 1e-9);
    }
    // a tilted design round-trips through its explicit axes
    let t = d.with(DesignVar::TiltB, 7.0).with(DesignVar::TiltP, 3.0);
    let back = Design::from_platform(&t.platform().unwrap()).unwrap();
    assert!((back.get(DesignVar::TiltB) - 7.0).abs() < 1e-9);
    assert!((back.get(DesignVar::TiltP) - 3.0).abs() < 1e-9);
}

#[test]
fn invalid_designs_are_errors_not_platforms() {
    let d = Design::from_platform(&Platform::standard()).unwrap();
    assert!(d.with(DesignVar::Rb, -1.0).platform().is_err());
    assert!(d.with(DesignVar::AlphaP, 70.0).platform().is_err());
    assert!(d.with(DesignVar::Rb, f64::NAN).platform().is_err());
}

#[test]
fn gradient_is_the_same_bits_whatever_the_threads() {
    // the rows are summed in a fixed order, so a design run is reproducible
    // to the last bit (its report's multipliers included)
    let d = Design::from_platform(&Platform::standard()).unwrap();
    let set = OrientationSet::identity();
    let p = d.platform().unwrap();
    let rule = rule_for(&p, &set);
    let line = LineOptions::default();
    let vars = [DesignVar::Rb, DesignVar::AlphaP, DesignVar::Stroke];
    let many = volume_gradient(&d, &vars, &set, &rule, &line).unwrap();
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let g = pool.install(|| volume_gradient(&d, &vars, &set, &rule, &line).unwrap());
        assert_eq!(g.volume.to_bits(), many.volume.to_bits());
        for (a, b) in g.gradient.iter().zip(&many.gradient) {
            assert_eq!(a.to_bits(), b.to_bits(), "{threads} threads");
        }
    }
}
