//! Workspace volumes against closed forms, a second method (the seed's) and
//! Monte Carlo (chapter 2, section 2.2).

use nalgebra::Vector3;
use std::f64::consts::PI;
use stewart_opt::platform::{Generator, JointSpec, Limits, MountingSpec, Platform};
use stewart_opt::workspace::montecarlo::{monte_carlo_volume, MonteCarloOptions};
use stewart_opt::workspace::slice::{seed_volume, SeedOptions, SeedSearch};
use stewart_opt::workspace::{volume, OrientationSet, VolumeOptions, VolumeStatus};
use stewart_opt::Unit;

/// `Rb = Rp`, `alpha_b = alpha_p`: every leg centre `c_i = b_i − p_i` is the
/// origin at zero rotation, so the workspace is the shell `Lmin ≤ |q| ≤ Lmax`
/// cut by the cone `angle(q, z) ≤ θ` (both joint cones coincide).
fn concentric(l_min: f64, l_max: f64, theta_deg: f64) -> Platform {
    Platform::new(
        "concentric",
        Unit::In,
        JointSpec::Generated(Generator {
            rb: 2.0,
            rp: 2.0,
            alpha_b: 20f64.to_radians(),
            alpha_p: 20f64.to_radians(),
        }),
        Limits {
            l_min,
            l_max,
            theta_b_max: theta_deg.to_radians(),
            theta_p_max: theta_deg.to_radians(),
            link_diameter: 0.0,
        },
        MountingSpec::Normal,
    )
    .unwrap()
}

/// Volume of `{Lmin ≤ |q| ≤ Lmax, angle(q, z) ≤ θ}`.
fn cone_shell(l_min: f64, l_max: f64, theta_deg: f64) -> f64 {
    2.0 * PI / 3.0 * (1.0 - theta_deg.to_radians().cos()) * (l_max.powi(3) - l_min.powi(3))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn ball_and_shell_are_exact_from_the_centre() {
    // θ = 180°: no joint constraint; Lmin tiny: a ball. Rays from the
    // centre meet one interval of constant length: the quadrature is exact.
    for (lmin, lmax) in [(1e-3, 3.0), (2.0, 3.0)] {
        let p = concentric(lmin, lmax, 180.0);
        let o = VolumeOptions {
            centre: Some(Vector3::zeros()),
            ..Default::default()
        };
        let r = volume(&p, &OrientationSet::identity(), &o).unwrap();
        let exact = 4.0 * PI / 3.0 * (lmax.powi(3) - lmin.powi(3));
        assert!(rel(r.volume, exact) < 1e-12, "{} vs {exact}", r.volume);
        assert!(r.volume_error < 1e-10 * exact);
        assert!(
            (r.boundary_share.leg_max - lmax * lmax / (lmax * lmax + lmin * lmin)).abs() < 1e-9
        );
    }
}

#[test]
fn shell_from_an_off_centre_point_within_its_error() {
    // rays from a point inside the shell graze the inner ball: the integrand
    // has square-root points there, the hardest case for the quadrature
    let p = concentric(2.0, 3.0, 180.0);
    let exact = 4.0 * PI / 3.0 * (27.0 - 8.0);
    let r = volume(&p, &OrientationSet::identity(), &VolumeOptions::default()).unwrap();
    assert_eq!(r.status, VolumeStatus::Solved);
    let err = (r.volume - exact).abs();
    assert!(
        err <= r.volume_error,
        "error {err} above estimate {}",
        r.volume_error
    );
    assert!(rel(r.volume, exact) < 1e-2, "{} vs {exact}", r.volume);
}

#[test]
fn cone_caps_within_their_error_estimates() {
    for theta in [30.0, 45.0, 90.0, 120.0] {
        let p = concentric(1.0, 3.0, theta);
        let exact = cone_shell(1.0, 3.0, theta);
        let r = volume(&p, &OrientationSet::identity(), &VolumeOptions::default()).unwrap();
        let err = (r.volume - exact).abs();
        assert!(
            err <= r.volume_error,
            "θ = {theta}: error {err} above estimate {}",
            r.volume_error
        );
        assert!(
            rel(r.volume, exact) < 1e-3,
            "θ = {theta}: {} vs {exact}",
            r.volume
        );
        // the three constraints of conclusion 1 bound the boundary
        let s = r.boundary_share;
        let sum = s.leg_max + s.leg_min + s.base_joint + s.plate_joint;
        assert!(
            (sum - 1.0).abs() < 1e-12 && s.leg_max > 0.2 && s.leg_min > 0.0,
            "{s:?}"
        );
    }
}

#[test]
fn azimuthal_quadrature_order_is_at_least_two() {
    // Cone cap seen from an off-axis centre: the rim (cone ∩ spheres) gives
    // kinks in every row. The kink-corrected trapezoidal rule should converge
    // at least like h² (documented order 2, observed higher).
    let p = concentric(1.0, 3.0, 45.0);
    let exact = cone_shell(1.0, 3.0, 45.0);
    let centre = Some(Vector3::new(0.3, 0.2, 2.0));
    let errs: Vec<f64> = [16, 32, 64]
        .iter()
        .map(|&n| {
            let o = VolumeOptions {
                azimuth: n,
                tolerance: 1e-8,
                max_panels: 200,
                centre,
                ..Default::default()
            };
            let r = volume(&p, &OrientationSet::identity(), &o).unwrap();
            (r.volume - exact).abs()
        })
        .collect();
    assert!(
        errs[0] / errs[1] > 3.5 || errs[1] < 1e-7 * exact,
        "{errs:?}"
    );
    assert!(
        errs[1] / errs[2] > 3.5 || errs[2] < 1e-7 * exact,
        "{errs:?}"
    );
}

#[test]
fn three_methods_agree_on_the_standard_platform() {
    let p = Platform::standard();
    let set = OrientationSet::identity();
    let line = volume(&p, &set, &VolumeOptions::default()).unwrap();
    assert!(line.volume_error < 1e-3 * line.volume, "{line:?}");
    // the lowest and highest points lie on the Z axis, where every leg has
    // the same horizontal run |c_xy| = |(b_i − p_i)_xy|: z = √(L² − |c_xy|²)
    let c = (p.base_joints()[0] - p.plate_joints()[0])
        .xy()
        .norm_squared();
    assert!(
        (line.z_min - (4.5f64.powi(2) - c).sqrt()).abs() < 1e-9,
        "z_min {}",
        line.z_min
    );
    assert!(
        (line.z_max - (7.5f64.powi(2) - c).sqrt()).abs() < 1e-9,
        "z_max {}",
        line.z_max
    );
    let mc = monte_carlo_volume(
        &p,
        &set,
        &MonteCarloOptions {
            samples: 400_000,
            seed: 7,
        },
    )
    .unwrap();
    let d = (line.volume - mc.volume).abs();
    assert!(
        d < 4.0 * mc.volume_error + line.volume_error,
        "line {} vs MC {} ± {}",
        line.volume,
        mc.volume,
        mc.volume_error
    );
    // the seed's method with every transition recorded (eq. 2.15), started
    // below the workspace as the seed says
    let opts = SeedOptions {
        dz: 0.04,
        dr: 0.01,
        dgamma_deg: 2.0,
        search: SeedSearch::Full,
        r_max: Some(3.5),
        z0: Some(3.9),
        z1: Some(7.6),
    };
    let seed = seed_volume(&p, &set, &opts).unwrap();
    let d = (line.volume - seed.volume).abs();
    assert!(
        d < 2.0 * seed.volume_error + line.volume_error,
        "line {} vs seed {} ± {}",
        line.volume,
        seed.volume,
        seed.volume_error
    );
    assert!(seed.volume_error < 1e-3 * seed.volume);
    // The fast search of Fig. 2.6 follows one boundary per ray and misses the
    // holes of the lower slices (Fig. 2.7): it over-estimates.
    let fast = seed_volume(
        &p,
        &set,
        &SeedOptions {
            search: SeedSearch::Fast,
            ..opts
        },
    )
    .unwrap();
    let tight = volume(
        &p,
        &set,
        &VolumeOptions {
            // 256 azimuths: the stated error includes the azimuthal
            // discretisation honestly (issue 8), which at 64 was 1.5e-3
            azimuth: 256,
            tolerance: 1e-5,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(tight.volume_error < 1e-4 * tight.volume);
    assert!(
        fast.volume - tight.volume > 20.0 * tight.volume_error,
        "fast {} vs {} ± {}",
        fast.volume,
        tight.volume,
        tight.volume_error
    );
}

#[test]
fn empty_workspace_is_a_status_not_an_error() {
    // legs too short to reach any joint-feasible position
    let p = Platform::standard();
    let lim = Limits {
        l_min: 0.5,
        l_max: 1.0,
        ..p.limits()
    };
    let p = p.with_limits(lim).unwrap();
    let r = volume(&p, &OrientationSet::identity(), &VolumeOptions::default()).unwrap();
    assert_eq!(r.status, VolumeStatus::Empty);
    assert_eq!(r.volume, 0.0);
}

#[test]
fn orientation_box_volumes_agree_with_monte_carlo() {
    // Figs. 2.8c-d: roll, pitch, yaw in 0..10°, sampled at the 8 vertices;
    // dexterous (all feasible) and reachable (some feasible) workspaces
    use stewart_opt::workspace::{RpyBox, SetMode};
    let p = Platform::standard();
    let b = RpyBox::uniform(0.0, 10.0);
    let mut vols = Vec::new();
    for mode in [SetMode::All, SetMode::Any] {
        let set = OrientationSet::sampled_box(&b, 2, mode);
        let line = volume(&p, &set, &VolumeOptions::default()).unwrap();
        let mc = monte_carlo_volume(
            &p,
            &set,
            &MonteCarloOptions {
                samples: 200_000,
                seed: 11,
            },
        )
        .unwrap();
        let d = (line.volume - mc.volume).abs();
        assert!(
            d < 4.0 * mc.volume_error + line.volume_error,
            "{mode:?}: line {} ± {} vs MC {} ± {}",
            line.volume,
            line.volume_error,
            mc.volume,
            mc.volume_error
        );
        vols.push(line.volume);
    }
    let zero = volume(&p, &OrientationSet::identity(), &VolumeOptions::default())
        .unwrap()
        .volume;
    // conclusion 3 of section 2.3.1: the dexterous workspace shrinks, the
    // reachable one contains the zero-rotation workspace
    assert!(vols[0] < 0.5 * zero && vols[1] > zero, "{vols:?} vs {zero}");
}

#[test]
fn sections_are_exact_on_their_lines() {
    // concentric legs, θ = 45°: the slice z = 1.5 is the disc ρ ≤ 1.5 cut by
    // the joint cones (the shell 1 ≤ |q| ≤ 3 does not bind there)
    use stewart_opt::constraints::ConstraintKind;
    use stewart_opt::workspace::sections::{section, Plane};
    use stewart_opt::workspace::LineOptions;
    let p = concentric(1.0, 3.0, 45.0);
    let (pts, area) = section(
        &p,
        &OrientationSet::identity(),
        Plane::Xy(1.5),
        400,
        &LineOptions::default(),
    )
    .unwrap();
    assert!(pts.len() > 500);
    for q in &pts {
        assert!((q.a.hypot(q.b) - 1.5).abs() < 1e-9, "{q:?}");
        assert!(matches!(
            q.kind,
            ConstraintKind::BaseJoint | ConstraintKind::PlateJoint
        ));
    }
    assert!(rel(area, PI * 2.25) < 2e-3, "{area}");
    // the XZ section through the axis: the sector between the cone lines and
    // the arcs of radius 1 and 3, area (π/4)(3² − 1²)
    let (pts, area) = section(
        &p,
        &OrientationSet::identity(),
        Plane::Xz(0.0),
        400,
        &LineOptions::default(),
    )
    .unwrap();
    assert!(
        pts.iter().any(|q| q.kind == ConstraintKind::LegMax)
            && pts.iter().any(|q| q.kind == ConstraintKind::LegMin)
    );
    assert!(rel(area, PI / 4.0 * 8.0) < 2e-3, "{area}");
}
