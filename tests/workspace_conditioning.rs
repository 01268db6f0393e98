//! Conditioning as a workspace property (issue 18): the well-conditioned
//! workspace volume against a dense grid evaluation of `ik`'s condition
//! number, the global conditioning index against Monte Carlo, and the volume
//! gradient where the conditioning bound binds against central differences
//! of the fixed-node volume.

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use stewart_opt::constraints::is_feasible;
use stewart_opt::model::{condition_number, ConventionalModel, KinematicModel};
use stewart_opt::platform::Platform;
use stewart_opt::pose::Pose;
use stewart_opt::workspace::{
    fixed_node_volume, volume, volume_gradient, Design, DesignVar, FrozenRule, LineOptions,
    OrientationSet, VolumeOptions, VolumeStatus,
};

/// `1/condition_number` as `ik` computes it (0 at a singular pose).
fn ik_inverse_condition(model: &ConventionalModel, scale: f64, pose: &Pose) -> f64 {
    let c = condition_number(&model.readings_jacobian(pose).unwrap(), scale);
    if c.is_finite() {
        1.0 / c
    } else {
        0.0
    }
}

/// The bound of these tests: it cuts the standard platform's zero-rotation
/// workspace (whose `κ⁻¹` runs from about 0.069 to 0.117, median 0.083).
const C: f64 = 0.085;

fn conditioned(c: f64) -> VolumeOptions {
    VolumeOptions {
        line: LineOptions {
            min_inverse_condition: c,
            ..Default::default()
        },
        ..Default::default()
    }
}

#[test]
fn well_conditioned_volume_matches_a_dense_grid() {
    let p = Platform::standard();
    let set = OrientationSet::identity();
    let plain = volume(&p, &set, &VolumeOptions::default()).unwrap();
    let opts = VolumeOptions {
        azimuth: 64,
        ..conditioned(C)
    };
    let wc = volume(&p, &set, &opts).unwrap();
    assert_eq!(wc.status, VolumeStatus::Solved, "{wc:?}");
    assert!(
        wc.volume < 0.9 * plain.volume && wc.volume > 0.1 * plain.volume,
        "the bound must cut: {} of {}",
        wc.volume,
        plain.volume
    );
    assert!(
        wc.boundary_share.conditioning > 0.05,
        "{:?}",
        wc.boundary_share
    );
    // the dense grid: cell midpoints of a box around the workspace, each
    // tested with is_feasible and ik's condition number
    let model = ConventionalModel::new(&p);
    let scale = p.plate_radius();
    let (lo, hi) = (Vector3::new(-3.0, -3.0, 3.5), Vector3::new(3.0, 3.0, 7.5));
    let n = [120usize, 120, 80];
    let h = Vector3::new(
        (hi.x - lo.x) / n[0] as f64,
        (hi.y - lo.y) / n[1] as f64,
        (hi.z - lo.z) / n[2] as f64,
    );
    let count: usize = (0..n[2])
        .into_par_iter()
        .map(|k| {
            let mut c = 0;
            for j in 0..n[1] {
                for i in 0..n[0] {
                    let q = lo
                        + Vector3::new(
                            (i as f64 + 0.5) * h.x,
                            (j as f64 + 0.5) * h.y,
                            (k as f64 + 0.5) * h.z,
                        );
                    let pose = Pose::new(q, nalgebra::Rotation3::identity());
                    if is_feasible(&p, &pose) && ik_inverse_condition(&model, scale, &pose) >= C {
                        c += 1;
                    }
                }
            }
            c
        })
        .sum();
    let grid = count as f64 * h.x * h.y * h.z;
    // a cell count errs by at most the cells the boundary crosses:
    // area × cell diagonal; in practice far less (the errors cancel)
    let bound = 0.1 * wc.boundary_area * h.norm();
    assert!(
        (grid - wc.volume).abs() < bound,
        "grid {grid} vs line {} ± {} (bound {bound})",
        wc.volume,
        wc.volume_error
    );
    assert!((grid - wc.volume).abs() < 2e-3 * wc.volume);
}

#[test]
fn gci_matches_monte_carlo() {
    let p = Platform::standard();
    let set = OrientationSet::identity();
    for c in [0.0, C] {
        let r = volume(
            &p,
            &set,
            &VolumeOptions {
                gci: true,
                ..conditioned(c)
            },
        )
        .unwrap();
        let (gci, err) = (r.gci.unwrap(), r.gci_error.unwrap());
        // Monte Carlo: the mean of ik's κ⁻¹ over uniform feasible points
        let model = ConventionalModel::new(&p);
        let scale = p.plate_radius();
        let draws: Vec<(f64, f64)> = (0..16u64)
            .into_par_iter()
            .flat_map_iter(|b| {
                let mut rng = ChaCha8Rng::seed_from_u64(100 + b);
                let mut out = Vec::new();
                while out.len() < 2000 {
                    let q = Vector3::new(
                        rng.random_range(-3.0..3.0),
                        rng.random_range(-3.0..3.0),
                        rng.random_range(3.5..7.5),
                    );
                    let pose = Pose::new(q, nalgebra::Rotation3::identity());
                    if !is_feasible(&p, &pose) {
                        continue;
                    }
                    let k = ik_inverse_condition(&model, scale, &pose);
                    if k >= c {
                        out.push((k, k * k));
                    }
                }
                out
            })
            .collect();
        let m = draws.len() as f64;
        let mean = draws.iter().map(|d| d.0).sum::<f64>() / m;
        let var = draws.iter().map(|d| d.1).sum::<f64>() / m - mean * mean;
        let se = (var / m).sqrt();
        assert!(
            (gci - mean).abs() < 4.0 * se + err,
            "c = {c}: GCI {gci} ± {err} vs Monte Carlo {mean} ± {se}"
        );
        assert!(err < 1e-2 * gci, "{err}");
        if c > 0.0 {
            assert!(gci > C, "every pose counted meets the bound: {gci}");
        }
    }
}

#[test]
fn conditioning_gradient_matches_central_differences() {
    let d = Design::from_platform(&Platform::standard()).unwrap();
    let set = OrientationSet::identity();
    let p = d.platform().unwrap();
    let opts = conditioned(C);
    let r = volume(&p, &set, &opts).unwrap();
    let rule = FrozenRule {
        centre: r.centre.into(),
        panels: 3,
        azimuth: 32,
    };
    let line = opts.line;
    let vars = [
        DesignVar::Rb,
        DesignVar::Rp,
        DesignVar::AlphaB,
        DesignVar::AlphaP,
        DesignVar::Stroke,
    ];
    let g = volume_gradient(&d, &vars, &set, &rule, &line).unwrap();
    let v0 = fixed_node_volume(&p, &set, &rule, &line).unwrap();
    assert!((g.volume - v0).abs() <= 1e-12 * v0);
    // the plain gradient differs: the conditioning boundary moves with Rp
    let plain = volume_gradient(&d, &vars, &set, &rule, &LineOptions::default()).unwrap();
    let scale = g.gradient.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(
        (g.gradient[1] - plain.gradient[1]).abs() > 0.05 * scale,
        "{:?} vs {:?}",
        g.gradient,
        plain.gradient
    );
    for (j, &v) in vars.iter().enumerate() {
        let h = if v.is_angle() { 2e-3 } else { 2e-4 };
        let x = d.get(v);
        let f = |y: f64| fixed_node_volume(&d.with(v, y).platform().unwrap(), &set, &rule, &line);
        let cd = (f(x + h).unwrap() - f(x - h).unwrap()) / (2.0 * h);
        assert!(
            (g.gradient[j] - cd).abs() <= 2e-2 * cd.abs() + 2e-3 * scale,
            "{}: shape derivative {} vs central difference {cd}",
            v.name(),
            g.gradient[j]
        );
    }
}
