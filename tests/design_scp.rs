//! The SCP design optimiser against dense grid searches, its KKT conditions,
//! and its errors.

use std::path::{Path, PathBuf};
use stewart_opt::design::{
    optimise, DesignError, DesignProblem, DesignStatus, ScpOptions, StopReason, SubproblemStatus,
};
use stewart_opt::solve::cone::{ConeError, ConeStatus};
use stewart_opt::workspace::{volume, DesignVar, VolumeOptions};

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
    // dense grid of the quantity the result reports: the adaptive volume
    // (the optimiser's own fixed-rule objective is checked against it by
    // the result's own agreement test)
    let mut grid_best = (0.0, 0.0);
    for k in 0..=100 {
        let a = 5.0 + 0.5 * k as f64;
        let pl = p.start.with(DesignVar::AlphaP, a).platform().unwrap();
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

fn assert_kkt(r: &stewart_opt::design::DesignResult) {
    let l = r.optimum();
    assert!(l.stop.converged(), "stop {:?}", l.stop);
    assert!(l.kkt.stationarity < 2e-3, "stationarity {:?}", l.kkt);
    assert!(l.kkt.min_multiplier > -1e-6, "{:?}", l.kkt);
    assert!(l.kkt.complementarity < 1e-5, "{:?}", l.kkt);
    assert!(l.active.iter().all(|a| a.multiplier > 0.0));
    assert!(l.active.iter().all(|a| !a.name.starts_with("trust region")));
}

#[test]
fn two_variable_optimum_matches_a_dense_grid_and_satisfies_kkt() {
    let p = parse(&format!(
        "{HEAD}[variables]\nRp = {{ min = 0.6, max = 2.0 }}\nalpha_p = {{ min = 5.0, max = 55.0 }}\n[solver]\nstarts = 2\n"
    ))
    .unwrap();
    let r = optimise(&p, &ScpOptions::default(), 1e-3, &()).unwrap();
    assert_kkt(&r);
    assert_unbiased(&r);
    let best = r.optimum();
    let mut grid_best = (0.0, 0.0, 0.0);
    for i in 0..=14 {
        for k in 0..=20 {
            let rp = 0.6 + 0.1 * i as f64;
            let a = 5.0 + 2.5 * k as f64;
            let pl = p
                .start
                .with(DesignVar::Rp, rp)
                .with(DesignVar::AlphaP, a)
                .platform()
                .unwrap();
            let v = volume(&pl, &p.objective, &VolumeOptions::default())
                .unwrap()
                .volume;
            if v > grid_best.2 {
                grid_best = (rp, a, v);
            }
        }
    }
    assert!(
        r.volume.volume >= grid_best.2 * (1.0 - 3e-3),
        "optimum {} at {:?} vs grid {:?}",
        r.volume.volume,
        best.x,
        grid_best
    );
    assert!(
        (best.x[0] - grid_best.0).abs() <= 0.1 + 1e-9,
        "{:?} vs {grid_best:?}",
        best.x
    );
}

#[test]
fn the_shipped_problem_improves_the_start_feasibly_and_says_how_it_stopped() {
    // The shipped problem's optimum lies on kinks of the volume (base and
    // plate cones of a leg coincide when tilt_b = tilt_p at zero rotation):
    // the status must then say that the trust region collapsed, never
    // "solved".
    let p = DesignProblem::from_file(&problems().join("max_volume.toml")).unwrap();
    let opts = ScpOptions {
        max_iterations: p.solver.max_iterations,
        ..Default::default()
    };
    let r = optimise(&p, &opts, 1e-3, &()).unwrap();
    let l = r.optimum();
    match r.status {
        DesignStatus::Solved => assert!(
            (l.stop == StopReason::NonsmoothStationary && l.stationarity.stationary)
                || (l.stop.converged() && l.kkt.stationarity < 2e-3),
            "{:?} {:?} {:?}",
            l.stop,
            l.kkt,
            l.stationarity
        ),
        DesignStatus::NotConverged => assert!(!l.stop.converged() && !l.stationarity.stationary),
        DesignStatus::Infeasible => panic!("infeasible"),
    }
    eprintln!(
        "shipped: {:?}, stationarity {:.2e} at eps {:.0e}, volume {}, starts {:?}",
        l.stop,
        l.stationarity.measure,
        l.stationarity.epsilon,
        r.volume.volume,
        r.local_optima
            .iter()
            .map(|l| (l.stop, l.stationarity.measure, l.volume))
            .collect::<Vec<_>>()
    );
    assert!(r.volume.volume > 1.5 * r.start_volume.volume);
    assert!(l.violation <= 1e-6);
    assert!(
        l.kkt.min_multiplier > -1e-6 && l.kkt.complementarity < 1e-4,
        "{:?}",
        l.kkt
    );
    for (v, x) in p.variables.iter().zip(&l.x) {
        assert!(*x >= v.min - 1e-9 && *x <= v.max + 1e-9);
    }
    for lin in &p.linear {
        let ax: f64 = lin.coefficients.iter().zip(&l.x).map(|(a, x)| a * x).sum();
        assert!(ax <= lin.max + 1e-7, "{ax}");
    }
    let d = stewart_opt::workspace::Design::from_platform(&r.platform).unwrap();
    let (gb, gp) = d.joint_gaps();
    assert!(gb >= 0.25 - 1e-6 && gp >= 0.25 - 1e-6);
    assert_eq!(r.local_optima.len(), p.solver.starts);
    assert_meets_constraints_at_own_centre(&p, &r);
    assert_unbiased(&r);
}

/// The result meets every constraint with the conditioning sample renewed
/// about its own workspace centre (found afresh, independently of the
/// optimiser's rule), and its reported violation says so.
fn assert_meets_constraints_at_own_centre(
    p: &DesignProblem,
    r: &stewart_opt::design::DesignResult,
) {
    let fr = stewart_opt::workspace::set::frames(&r.platform, &p.objective).unwrap();
    let line = p.line_options();
    let c = stewart_opt::workspace::find_centre(&fr, p.objective.mode, 12, &line).unwrap();
    if let Some(bound) = p.sample_inverse_condition {
        let m =
            stewart_opt::design::scp::min_inverse_condition(&r.platform, &p.objective, &c, &line);
        assert!(
            m >= bound * (1.0 - 1e-6),
            "min 1/κ {m} < {bound} at the own centre"
        );
    }
    if let Some(bound) = p.min_inverse_condition {
        // the workspace-side bound: the centre (a counted pose) and every
        // pose of the sample about it (points half-way to the boundary of
        // the well-conditioned workspace) meet it, by ik's condition number
        let at =
            stewart_opt::design::conditioning::inverse_condition_at(&r.platform, &p.objective, &c);
        assert!(at >= bound, "1/κ {at} < {bound} at the own centre");
        let m =
            stewart_opt::design::scp::min_inverse_condition(&r.platform, &p.objective, &c, &line);
        assert!(m >= bound * (1.0 - 1e-9), "min 1/κ {m} < {bound} inside");
    }
    let l = r.optimum();
    assert!(l.violation <= 1e-6, "{}", l.violation);
    assert!(
        l.margins.iter().all(|m| m.margin >= -1e-6),
        "{:?}",
        l.margins
    );
}

/// The optimiser's own volume agrees with the reported adaptive volume
/// within its stated error, every start is ranked by its adaptive volume,
/// and the last iteration shows that same quantity.
fn assert_unbiased(r: &stewart_opt::design::DesignResult) {
    let l = r.optimum();
    // with the workspace-side conditioning bound the starts are ranked by
    // the optimiser's own (sampled-search) adaptive volumes; the headline is
    // the certified one and agrees with it within the stated error
    let ranked = r.sampled_volume.as_ref().unwrap_or(&r.volume);
    assert_eq!(&l.final_volume, ranked);
    assert!((ranked.volume - r.volume.volume).abs() <= r.volume.volume_error);
    assert!(
        (l.volume - r.volume.volume).abs() <= r.volume.volume_error,
        "frozen {} vs adaptive {} ± {}",
        l.volume,
        r.volume.volume,
        r.volume.volume_error
    );
    assert!((l.objective_error - (l.volume - ranked.volume).abs()).abs() < 1e-12);
    for o in &r.local_optima {
        if o.violation <= 1e-6 {
            assert!(
                o.final_volume.volume <= ranked.volume,
                "start {} beats the best",
                o.start_index
            );
        }
    }
    let last = l.history.last().unwrap();
    assert!((last.volume - r.volume.volume).abs() <= r.volume.volume_error);
}

#[test]
fn a_kink_optimum_is_certified_only_by_the_nonsmooth_test() {
    // tilt_b and tilt_p alone: at zero rotation the base and plate cones of
    // a leg coincide when the tilts are equal, so V(tb, tp) has a ridge
    // (kink) along tb = tp and the optimum lies on it.
    let p = parse(&format!(
        "{HEAD}[variables]\ntilt_b = {{ min = 0.0, max = 20.0, start = 2.0 }}\ntilt_p = {{ min = 0.0, max = 20.0, start = 12.0 }}\n[solver]\nstarts = 1\n"
    ))
    .unwrap();
    let r = optimise(&p, &ScpOptions::default(), 1e-3, &()).unwrap();
    let l = r.optimum();
    assert!(r.volume.volume > r.start_volume.volume);
    assert!((l.x[0] - l.x[1]).abs() < 0.5, "on the ridge: {:?}", l.x);
    // never "solved" by the smooth test at a kink: either the nonsmooth
    // certificate or a stall that says so
    assert!(!matches!(
        l.stop,
        StopReason::FirstOrderStep | StopReason::FirstOrderGain
    ));
    if !l.stop.converged() {
        assert_eq!(r.status, DesignStatus::NotConverged);
    } else {
        assert!(l.stationarity.stationary, "{:?}", l.stationarity);
    }
    // the result beats a dense search along the ridge's neighbourhood
    let mut best: f64 = 0.0;
    for k in 0..=40 {
        let t = 0.5 * k as f64;
        let pl = p
            .start
            .with(DesignVar::TiltB, t)
            .with(DesignVar::TiltP, t)
            .platform()
            .unwrap();
        best = best.max(
            volume(&pl, &p.objective, &VolumeOptions::default())
                .unwrap()
                .volume,
        );
    }
    assert!(
        r.volume.volume >= best * (1.0 - 3e-3),
        "{} vs {best}",
        r.volume.volume
    );
}

#[test]
fn a_clarabel_failure_is_an_error_not_a_design() {
    let p = parse(&format!(
        "{HEAD}[variables]\nRp = {{ min = 0.6, max = 2.0 }}\n[solver]\nstarts = 1\n"
    ))
    .unwrap();
    let opts = ScpOptions {
        subproblem_max_iter: 1,
        ..Default::default()
    };
    match optimise(&p, &opts, 1e-3, &()) {
        Err(DesignError::Subproblem { status, .. }) => assert!(
            matches!(
                status,
                SubproblemStatus::Cone(ConeError::Rejected {
                    status: ConeStatus::MaxIterations,
                    ..
                })
            ),
            "{status:?}"
        ),
        other => panic!("expected a subproblem error, got {other:?}"),
    }
}

#[test]
fn bad_problem_files_name_file_field_and_line() {
    let cases: &[(&str, &str, &str)] = &[
        ("[variables]\nRb = { min = 3.0, max = 2.0 }\n", "variables.Rb.min", ":4"),
        ("[variables]\nRb = { min = 3.2, max = 3.5 }\n", "variables.Rb.start", ":4"),
        ("[variables]\nRb = { min = 2.0, max = 3.5, start = 4.0 }\n", "variables.Rb.start", ":4"),
        ("[variables]\nRq = { min = 2.0, max = 3.5 }\n", "variables.Rq", ":4"),
        ("[variables]\nRb = { min = 2.0, max = 3.5 }\n[[linear]]\ncoefficients = { Rp = 1.0 }\nmax = 0.0\n", "linear[1].coefficients.Rp", ":5"),
        ("[variables]\nRb = { min = 2.0, max = 3.5 }\n[[linear]]\ncoefficients = { Rb = 1.0 }\nmax = 1.0\n", "linear[1]", "no point of the variables' box"),
        ("[variables]\nRb = { min = 2.0, max = 1e300 }\n", "variables.Rb.max", ":4"),
        ("[variables]\nalpha_b = { min = 0.0, max = 50.0 }\n", "variables.alpha_b.min", ":4"),
        ("[variables]\nRb = { min = 2.0, max = 3.5 }\n[constraints]\nmin_inverse_condition = 2.0\n", "constraints.min_inverse_condition", ":6"),
        ("[variables]\nRb = { min = 2.0, max = 3.5 }\n[constraints]\nsample_inverse_condition = -1.0\n", "constraints.sample_inverse_condition", ":6"),
        ("[variables]\nRb = { min = 2.0, max = 3.5 }\n[solver]\nstarts = 1000\n", "solver.starts", ":6"),
        ("[variables]\n", "variables", ":3"),
    ];
    for (body, field, what) in cases {
        let e = parse(&format!("{HEAD}{body}")).unwrap_err().to_string();
        assert!(e.contains("test_design.toml"), "{e}");
        assert!(e.contains(field), "{body}: {e}");
        assert!(e.contains(what), "{body}: {e}");
    }
    // a variable without bounds (an unbounded problem) is refused by the schema
    let e = parse(&format!("{HEAD}[variables]\nRb = {{ min = 2.0 }}\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("max") && e.contains(":4"), "{e}");
    // a platform that cannot start a design (explicit joints)
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("design_bad_platform");
    std::fs::create_dir_all(&dir).unwrap();
    let pts: String = (1..=6)
        .map(|i| {
            let a = (i as f64 * 60.0f64).to_radians();
            format!(
                "b{i} = [{}, {}, 0.0]\np{i} = [{}, {}, 0.0]\n",
                3.0 * a.cos(),
                3.0 * a.sin(),
                a.cos(),
                (a + 0.2).sin()
            )
        })
        .collect();
    std::fs::write(
        dir.join("explicit.toml"),
        format!("name = \"e\"\nunits = \"in\"\n[geometry]\n{pts}[limits]\nLmin = 4.5\nLmax = 7.5\ntheta_b_max = 45.0\ntheta_p_max = 45.0\nD = 0.1\n"),
    )
    .unwrap();
    let e = DesignProblem::from_toml_str(
        "name = \"t\"\nplatform = \"explicit.toml\"\n[variables]\nRb = { min = 2.0, max = 3.5 }\n",
        &dir.join("t.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("platform") && e.contains(":2"), "{e}");
}
