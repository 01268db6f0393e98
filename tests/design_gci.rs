//! The global conditioning index as a design objective (issue 18 item 1):
//! the adaptive GCI against an independent Monte Carlo estimate with `ik`'s
//! condition number, the frozen-rule GCI gradient against central
//! differences on the same rule for every design variable, and a GCI design
//! with a volume floor against a seeded random search of its box.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};
use stewart_opt::constraints::is_feasible;
use stewart_opt::design::{optimise, DesignProblem, DesignStatus, ObjectiveKind, ScpOptions};
use stewart_opt::model::{condition_number, ConventionalModel, KinematicModel};
use stewart_opt::platform::Platform;
use stewart_opt::workspace::{
    fixed_node_gci, fixed_node_volume, gci_gradient, volume, volume_gradient, Design, DesignVar,
    FrozenRule, LineOptions, OrientationSet, RpyBox, SetMode, VolumeOptions,
};
use stewart_opt::Pose;

fn problems() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems")
}

/// `1/κ` as `ik` reports it (0 at a singular pose).
fn ik_inverse_condition(p: &Platform, pose: &Pose) -> f64 {
    match ConventionalModel::new(p).readings_jacobian(pose) {
        Ok(j) => {
            let c = condition_number(&j, p.plate_radius());
            if c.is_finite() {
                1.0 / c
            } else {
                0.0
            }
        }
        Err(_) => 0.0,
    }
}

fn gci_options(tol: f64) -> VolumeOptions {
    VolumeOptions {
        tolerance: tol,
        gci: true,
        ..VolumeOptions::default()
    }
}

/// The Monte Carlo GCI of `p` at the identity orientation: uniform points
/// in a box around the workspace, kept where every constraint holds
/// (`is_feasible`), averaged `1/κ` by `ik`'s Jacobian; with its standard
/// error and the volume (box share).
fn monte_carlo_gci(p: &Platform, lo: [f64; 3], hi: [f64; 3], n: usize, seed: u64) -> (f64, f64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut s, mut s2, mut k) = (0.0, 0.0, 0usize);
    for _ in 0..n {
        let q = nalgebra::Vector3::new(
            rng.random_range(lo[0]..hi[0]),
            rng.random_range(lo[1]..hi[1]),
            rng.random_range(lo[2]..hi[2]),
        );
        let pose = Pose::new(q, nalgebra::Rotation3::identity());
        if is_feasible(p, &pose) {
            let f = ik_inverse_condition(p, &pose);
            s += f;
            s2 += f * f;
            k += 1;
        }
    }
    assert!(k > 1000, "{k} of {n} points inside");
    let mean = s / k as f64;
    let var = (s2 / k as f64 - mean * mean).max(0.0);
    (mean, (var / k as f64).sqrt())
}

#[test]
fn gci_agrees_with_monte_carlo_on_ik_condition_numbers() {
    let p = Platform::standard();
    let r = volume(&p, &OrientationSet::identity(), &gci_options(1e-3)).unwrap();
    let (g, e) = (r.gci.unwrap(), r.gci_error.unwrap());
    assert!(g > 0.0 && g < 1.0 && e < 1e-3 * g, "{g} ± {e}");
    let l = p.limits().l_max;
    let (mc, se) = monte_carlo_gci(
        &p,
        [-l, -l, r.z_min - 1e-9],
        [l, l, r.z_max + 1e-9],
        200_000,
        7,
    );
    // 4 standard errors of the sample mean plus the quadrature's stated error
    assert!(
        (g - mc).abs() <= 4.0 * se + e,
        "quadrature {g} ± {e} vs Monte Carlo {mc} ± {se}"
    );
    // a resolving test: the two errors are small against the GCI's spread
    assert!(4.0 * se + e < 0.01 * g, "{se} {e}");
}

fn rule_for(p: &Platform, set: &OrientationSet) -> FrozenRule {
    let r = volume(p, set, &VolumeOptions::default()).unwrap();
    FrozenRule {
        centre: r.centre.into(),
        panels: 2,
        azimuth: 24,
    }
}

/// The frozen-rule GCI gradient against central differences of the
/// frozen-rule GCI on the same rule, for every variable in `vars`:
/// relative `rel` of the entry plus `abs` of the largest entry.
fn check_gci_gradient(
    design: &Design,
    vars: &[DesignVar],
    set: &OrientationSet,
    line: &LineOptions,
    rel: f64,
    abs: f64,
) {
    let p = design.platform().unwrap();
    let rule = rule_for(&p, set);
    let g = gci_gradient(design, vars, set, &rule, line).unwrap();
    let f0 = fixed_node_gci(&p, set, &rule, line).unwrap();
    assert_eq!(g.gci, f0.gci, "same sum with and without derivatives");
    assert_eq!(g.volume, fixed_node_volume(&p, set, &rule, line).unwrap());
    // the volume's gradient is the volume module's
    let vg = volume_gradient(design, vars, set, &rule, line).unwrap();
    assert_eq!(vg.gradient, g.gradient);
    assert!(g.gci > 0.0 && g.gci < 1.0);
    let scale = g.gci_gradient.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(scale > 0.0);
    for (j, &v) in vars.iter().enumerate() {
        let h = if v.is_angle() { 1e-4 } else { 1e-5 };
        let x = design.get(v);
        let at = |y: f64| {
            fixed_node_gci(&design.with(v, y).platform().unwrap(), set, &rule, line)
                .unwrap()
                .gci
        };
        let cd = (at(x + h) - at(x - h)) / (2.0 * h);
        let err = (g.gci_gradient[j] - cd).abs();
        eprintln!(
            "{}: analytic {:.9e}, central {cd:.9e}, rel {:.2e}",
            v.name(),
            g.gci_gradient[j],
            err / cd.abs().max(1e-300)
        );
        assert!(
            err <= rel * cd.abs() + abs * scale,
            "{}: gradient {} vs central difference {cd}",
            v.name(),
            g.gci_gradient[j]
        );
    }
}

#[test]
fn gci_gradient_matches_central_differences_for_every_variable() {
    // tilted sockets and moved joints: every variable moves the boundary
    // and the integrand
    let d = Design::from_platform(&Platform::standard())
        .unwrap()
        .with(DesignVar::TiltB, 12.0)
        .with(DesignVar::TiltP, 8.0)
        .with(DesignVar::Rb, 2.6)
        .with(DesignVar::Rp, 1.4);
    check_gci_gradient(
        &d,
        &DesignVar::ALL,
        &OrientationSet::identity(),
        &LineOptions::default(),
        1e-4,
        1e-5,
    );
}

#[test]
fn gci_gradient_matches_central_differences_on_the_well_conditioned_workspace() {
    // the conditioning bound cuts the workspace: ray ends bound by
    // κ⁻¹ = c, and an orientation set (the mean of κ⁻¹ over it)
    let d = Design::from_platform(&Platform::standard())
        .unwrap()
        .with(DesignVar::TiltB, 10.0)
        .with(DesignVar::AlphaP, 15.0);
    let set = OrientationSet::sampled_box(&RpyBox::uniform(0.0, 5.0), 2, SetMode::All);
    let line = LineOptions {
        min_inverse_condition: 0.085,
        ..LineOptions::default()
    };
    // the conditioning ends are roots found to the line's tolerance: the
    // smallest entries agree to 5e-5 of the largest
    check_gci_gradient(&d, &DesignVar::ALL, &set, &line, 1e-4, 5e-5);
}

#[test]
fn problem_files_validate_the_gci_objective() {
    let base =
        "name = \"t\"\nplatform = \"standard.toml\"\n[variables]\nRp = { min = 0.5, max = 2.5 }\n";
    let file = problems().join("t.toml");
    let parse = |extra: &str| DesignProblem::from_toml_str(&format!("{base}{extra}"), &file);
    let p = parse("[objective]\nkind = \"gci\"\n[constraints]\nmin_volume = 50.0\n").unwrap();
    assert_eq!(p.kind, ObjectiveKind::Gci);
    assert_eq!(p.min_volume, Some(50.0));
    assert_eq!(parse("").unwrap().kind, ObjectiveKind::Volume);
    for (extra, field, line) in [
        ("[objective]\nkind = \"conditioning\"\n", "objective.kind", 6),
        ("[objective]\nkind = \"gci\"\n", "constraints.min_volume", 6),
        (
            "[objective]\nkind = \"gci\"\n[constraints]\nmin_volume = -1.0\n",
            "constraints.min_volume",
            8,
        ),
        (
            "[objective]\nkind = \"gci\"\n[constraints]\nmin_volume = 1e9\n",
            "constraints.min_volume",
            8,
        ),
        ("[constraints]\nmin_volume = 50.0\n", "constraints.min_volume", 6),
        (
            "[objective]\nkind = \"gci\"\nfront = { against = \"min_inverse_condition\", values = [0.05] }\n[constraints]\nmin_volume = 50.0\n",
            "objective.front",
            6,
        ),
    ] {
        let e = parse(extra).unwrap_err().to_string();
        assert!(e.contains(field), "{extra}: {e}");
        assert!(e.contains(&format!(".toml:{line}:")), "{extra}: {e}");
    }
}

/// The small GCI problem of the design test: the plate radius, the plate
/// joint angle and the stroke of the Standard Platform, a volume floor a
/// little below the start's volume (52.43 in³).
const SMALL: &str = r#"
name = "gci_small"
platform = "standard.toml"

[objective]
kind = "gci"

[variables]
Rp = { min = 0.5, max = 2.4 }
alpha_p = { min = 5.0, max = 55.0 }
S = { min = 1.0, max = 3.0 }

[constraints]
joint_gap = 0.25
min_volume = 45.0

[solver]
starts = 2
max_iterations = 60
seed = 3
"#;

#[test]
fn gci_design_improves_meets_its_floor_and_beats_a_random_search() {
    let p = DesignProblem::from_toml_str(SMALL, &problems().join("gci_small.toml")).unwrap();
    let t = std::time::Instant::now();
    let r = optimise(&p, &ScpOptions::for_problem(&p), 1e-3, &()).unwrap();
    eprintln!("design: {:.1} s", t.elapsed().as_secs_f64());
    let (g, ge) = (r.volume.gci.unwrap(), r.volume.gci_error.unwrap());
    let g0 = r.start_volume.gci.unwrap();
    let o = r.optimum();
    eprintln!(
        "start GCI {g0:.5}, optimum GCI {g:.5} ± {ge:.1e}, volume {:.3} ± {:.3}, x = {:?}, stop {:?}, status {:?}",
        r.volume.volume, r.volume.volume_error, o.x, o.stop, r.status
    );
    assert_eq!(r.status, DesignStatus::Solved);
    assert!(g > g0 + 10.0 * ge, "the GCI improves: {g0} -> {g}");
    // the floor and the joint gap at the final design's own evaluation
    assert!(
        r.volume.volume >= 45.0,
        "floor met by the reported volume: {}",
        r.volume.volume
    );
    assert!(o.violation <= 1e-6);
    let floor = o.margins.iter().find(|m| m.name == "min_volume").unwrap();
    assert!(floor.margin >= 0.0, "{}", floor.margin);
    // a seeded random search of the same box: the best feasible GCI of 80
    // designs (joint gap and floor met) is no better than the optimum's
    // (a quick volume screens out the draws far below the floor; the GCI
    // and the floor are then judged by the same adaptive quadrature as the
    // optimum's)
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let vars: Vec<_> = p.variables.iter().map(|v| v.var).collect();
    let (mut best, mut feasible) = (0.0f64, 0usize);
    let t = std::time::Instant::now();
    let screen = VolumeOptions {
        tolerance: 1e-2,
        ..VolumeOptions::default()
    };
    for _ in 0..80 {
        let x: Vec<f64> = p
            .variables
            .iter()
            .map(|v| rng.random_range(v.min..v.max))
            .collect();
        let d = p.start.with_values(&vars, &x);
        let (b, q) = d.joint_gaps();
        let Ok(pl) = d.platform() else { continue };
        if b.min(q) < 0.25 {
            continue;
        }
        match volume(&pl, &p.objective, &screen) {
            Ok(v) if v.volume >= 0.9 * 45.0 => {}
            _ => continue,
        }
        let Ok(v) = volume(&pl, &p.objective, &gci_options(1e-3)) else {
            continue;
        };
        if v.volume < 45.0 {
            continue;
        }
        feasible += 1;
        best = best.max(v.gci.unwrap_or(0.0));
    }
    eprintln!(
        "random search: {feasible} of 80 feasible, best GCI {best:.5} ({:.1} s)",
        t.elapsed().as_secs_f64()
    );
    assert!(feasible >= 4, "{feasible}");
    assert!(best <= g + ge, "random search {best} beats the optimum {g}");
}
