//! The SCP design optimiser against dense grid searches, its KKT conditions,
//! and its errors.

use std::path::{Path, PathBuf};
use stewart_opt::design::{optimise, DesignError, DesignProblem, ScpOptions};

fn problems() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems")
}

fn parse(text: &str) -> Result<DesignProblem, stewart_opt::input::FileError> {
    DesignProblem::from_toml_str(text, &problems().join("test_design.toml"))
}

const HEAD: &str = "name = \"t\"\nplatform = \"standard.toml\"\n";

#[test]
fn shipped_problem_parses() {
    let p = DesignProblem::from_file(&problems().join("max_volume.toml")).unwrap();
    assert_eq!(p.variables.len(), 7);
    assert_eq!(p.linear.len(), 1);
}

#[test]
fn one_variable_optimum_matches_a_dense_grid() {
    // alpha_p alone: the seed's Fig. 2.15 study as an optimisation
    let p = parse(&format!(
        "{HEAD}[variables]\nalpha_p = {{ min = 5.0, max = 55.0, start = 15.0 }}\n[solver]\nstarts = 1\n"
    ))
    .unwrap();
    let r = optimise(&p, &ScpOptions::default(), 1e-3, &()).unwrap();
    let best = r.optimum();
    // dense grid of the same fixed-rule objective
    let scp = stewart_opt::design::Scp::new(&p, ScpOptions::default()).unwrap();
    let _ = scp;
    let mut grid_best = (0.0, 0.0);
    for k in 0..=100 {
        let a = 5.0 + 0.5 * k as f64;
        let pl = p
            .start
            .with(stewart_opt::workspace::DesignVar::AlphaP, a)
            .platform()
            .unwrap();
        let v = stewart_opt::workspace::volume(
            &pl,
            &p.objective,
            &stewart_opt::workspace::VolumeOptions::default(),
        )
        .unwrap()
        .volume;
        if v > grid_best.1 {
            grid_best = (a, v);
        }
    }
    assert!(
        r.volume.volume >= grid_best.1 * (1.0 - 2e-3),
        "optimum {} at {:?} vs grid {:?}",
        r.volume.volume,
        best.x,
        grid_best
    );
    assert!(
        (best.x[0] - grid_best.0).abs() <= 1.0,
        "{:?} vs {:?}",
        best.x,
        grid_best
    );
}
