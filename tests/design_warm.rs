//! Warm starts of the SCP (issue 18 item 6): a run resumed from an optimum's
//! state ([`Scp::start_warm`]) equals a cold solve within the stated
//! errors, and the CLI's sensitivity re-solve, warm-started, agrees with a
//! cold re-solve of the relaxed problem and takes fewer iterations.

use std::path::{Path, PathBuf};
use stewart_opt::design::scp::Scp;
use stewart_opt::design::{
    check_sensitivity, optimise, Binding, DesignProblem, LocalOptimum, ScpOptions,
};

fn problems() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems")
}

const HEAD: &str = "name = \"t\"\nplatform = \"standard.toml\"\n";

/// Two variables with a budget that binds (`Rp ≤ 1.1`, a linear row), so
/// that the sensitivity check has a multiplier to check.
fn problem() -> DesignProblem {
    DesignProblem::from_toml_str(
        &format!(
            "{HEAD}[variables]\nRp = {{ min = 0.6, max = 2.0 }}\nalpha_p = {{ min = 5.0, max = 55.0 }}\n\
             [[linear]]\ncoefficients = {{ Rp = 1.0 }}\nmax = 1.1\n[solver]\nstarts = 1\n"
        ),
        &problems().join("test_warm.toml"),
    )
    .unwrap()
}

fn run_to_end(scp: &Scp, warm: Option<&LocalOptimum>, s: &[f64]) -> LocalOptimum {
    let mut run = match warm.and_then(|w| w.warm.as_ref()) {
        Some(w) => scp.start_warm(0, s, w).unwrap(),
        None => scp.start(0, s).unwrap(),
    };
    while !run.done() {
        run.step().unwrap();
    }
    run.finish().unwrap()
}

#[test]
fn a_warm_start_at_the_optimum_reproduces_the_cold_solve() {
    let p = problem();
    let opts = ScpOptions::default();
    let scp = Scp::new(&p, opts).unwrap();
    let s0 = scp
        .scaling()
        .scale(&p.variables.iter().map(|v| v.start).collect::<Vec<_>>());
    let cold = run_to_end(&scp, None, &s0);
    assert!(cold.stop.converged(), "{:?}", cold.stop);
    assert!(cold.warm.is_some());
    let s = scp.scaling().scale(&cold.x);
    let warm = run_to_end(&scp, Some(&cold), &s);
    assert!(warm.stop.converged(), "{:?}", warm.stop);
    let tol = cold.final_volume.volume_error + warm.final_volume.volume_error;
    assert!(
        (warm.final_volume.volume - cold.final_volume.volume).abs() <= tol,
        "warm {} vs cold {} (tolerance {tol})",
        warm.final_volume.volume,
        cold.final_volume.volume
    );
    for (a, b) in warm.x.iter().zip(&cold.x) {
        assert!(
            (a - b).abs() <= 0.02 * (1.0 + b.abs()),
            "{:?} vs {:?}",
            warm.x,
            cold.x
        );
    }
    assert!(
        warm.iterations < cold.iterations,
        "warm {} iterations, cold {}",
        warm.iterations,
        cold.iterations
    );
}

#[test]
fn the_warm_sensitivity_re_solve_equals_a_cold_re_solve() {
    let p = problem();
    let opts = ScpOptions::default();
    let r = optimise(&p, &opts, 1e-3, &()).unwrap();
    let best = r.optimum();
    let c = check_sensitivity(&p, &opts, best)
        .unwrap()
        .expect("the linear budget binds");
    // the same relaxation, solved cold from the optimum
    let mut relaxed = p.clone();
    match c.binding {
        Binding::Upper(i) => relaxed.variables[i].max += c.relaxation,
        Binding::Lower(i) => relaxed.variables[i].min -= c.relaxation,
        Binding::Linear(j) => relaxed.linear[j].max += c.relaxation,
        other => panic!("unexpected binding {other:?}"),
    }
    let scp = Scp::new(&relaxed, opts).unwrap();
    let s: Vec<f64> = scp
        .scaling()
        .scale(&best.x)
        .into_iter()
        .map(|v| v.clamp(0.0, 1.0))
        .collect();
    let cold = run_to_end(&scp, None, &s);
    let warm_volume = best.final_volume.volume + c.actual;
    let tol = c.actual_error + cold.final_volume.volume_error;
    assert!(
        (warm_volume - cold.final_volume.volume).abs() <= tol,
        "warm re-solve {warm_volume} vs cold {} (tolerance {tol})",
        cold.final_volume.volume
    );
    assert!(c.stop.converged(), "{:?}", c.stop);
    assert!(
        c.iterations <= cold.iterations,
        "warm {} iterations, cold {}",
        c.iterations,
        cold.iterations
    );
    // the prediction and the re-solve agree to first order (a gain, within
    // the errors and a second-order remainder of a third of the prediction)
    assert!(c.predicted > 0.0 && c.actual > 0.0, "{c:?}");
    assert!(
        (c.actual - c.predicted).abs() <= c.actual_error + 0.35 * c.predicted,
        "{c:?}"
    );
}
