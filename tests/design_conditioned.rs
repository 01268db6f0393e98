//! Design on the well-conditioned workspace (issue 18 item 1): the
//! optimiser's iterations use the sampled conditioning search, the reported
//! volume the certified one. The final design meets the bound at its own
//! centre, its sampled and certified volumes agree within the stated error
//! when the status is `solved`, and its certified volume agrees with a dense
//! grid evaluation of `ik`'s condition number.

use std::path::{Path, PathBuf};
use stewart_opt::constraints::is_feasible;
use stewart_opt::design::{optimise, DesignProblem, DesignStatus, ScpOptions};
use stewart_opt::model::{condition_number, ConventionalModel, KinematicModel};
use stewart_opt::Pose;

fn problems() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems")
}

/// `1/κ` as `ik` reports it (0 at a singular pose).
fn inverse_condition(p: &stewart_opt::platform::Platform, pose: &Pose) -> f64 {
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

#[test]
fn well_conditioned_design_meets_the_bound_and_a_dense_grid() {
    // the plate joint angle alone, with a bound that cuts the start's
    // workspace (its 1/κ ranges down to 0.069)
    let c = 0.085;
    let text = format!(
        "name = \"t\"\nplatform = \"standard.toml\"\n[variables]\nalpha_p = {{ min = 5.0, max = 55.0, start = 15.0 }}\n\
         [constraints]\nmin_inverse_condition = {c}\n[solver]\nstarts = 1\nmax_iterations = 30\n"
    );
    let p = DesignProblem::from_toml_str(&text, &problems().join("t.toml")).unwrap();
    let r = optimise(&p, &ScpOptions::default(), 1e-3, &()).unwrap();
    assert_ne!(r.status, DesignStatus::Infeasible);
    let v = &r.volume;
    let sampled = r
        .sampled_volume
        .as_ref()
        .expect("the sampled volume is reported");
    if r.status == DesignStatus::Solved {
        assert!(
            (sampled.volume - v.volume).abs() <= v.volume_error,
            "{} vs {} ± {}",
            sampled.volume,
            v.volume,
            v.volume_error
        );
    }
    // the bound at the design's own centre
    let pl = &r.platform;
    let centre = nalgebra::Vector3::from(v.centre);
    let pose = Pose::new(centre, nalgebra::Rotation3::identity());
    assert!(is_feasible(pl, &pose));
    assert!(inverse_condition(pl, &pose) >= c);
    // a dense grid of the well-conditioned workspace (cell centres, every
    // constraint and 1/κ ≥ c by ik's condition number)
    let n = 48usize;
    let (zl, zh) = (v.z_min - 0.05, v.z_max + 0.05);
    let half = 3.0;
    let (hx, hz) = (2.0 * half / n as f64, (zh - zl) / n as f64);
    let mut count = 0usize;
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let q = nalgebra::Vector3::new(
                    centre.x - half + (i as f64 + 0.5) * hx,
                    centre.y - half + (j as f64 + 0.5) * hx,
                    zl + (k as f64 + 0.5) * hz,
                );
                let pose = Pose::new(q, nalgebra::Rotation3::identity());
                if is_feasible(pl, &pose) && inverse_condition(pl, &pose) >= c {
                    count += 1;
                }
            }
        }
    }
    let grid = count as f64 * hx * hx * hz;
    assert!(
        (grid - v.volume).abs() < 0.02 * v.volume,
        "grid {grid} vs certified {} ± {}",
        v.volume,
        v.volume_error
    );
}
