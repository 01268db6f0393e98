//! The design run's work counts the trade-off front (issue 20 classes 6–7):
//! the front's first value runs the multistart, every later value one warm
//! start, and both the cap and the estimate include those starts. A GCI
//! design's estimate also prices its adaptive GCI evaluations (issue 18).

use std::path::Path;
use std::time::Instant;
use stewart_opt::design::{
    adaptive_gci_evaluations, check_design_work, design_estimate, design_factors, front_factors,
    front_starts, DesignProblem, ScpOptions, ADAPTIVE_CHECKS_PER_RUN,
};
use stewart_opt::workspace::volume;

fn product(f: &[(&str, u64)]) -> u64 {
    f.iter().map(|(_, v)| *v).product()
}

#[test]
fn the_front_adds_its_starts_to_the_counted_work() {
    let p = DesignProblem::from_file(Path::new("problems/max_volume.toml")).unwrap();
    let opts = ScpOptions::default();
    let values = p
        .front
        .as_ref()
        .expect("the shipped problem has a front")
        .values
        .len() as u64;
    let starts = p.solver.starts as u64;
    // first value: the multistart; later values: one warm start each
    assert_eq!(front_starts(&p), starts + values - 1);
    let main = design_factors(&p, &opts);
    let front = front_factors(&p, &opts).unwrap();
    assert!(front
        .iter()
        .any(|(k, v)| *k == "objective.front.values" && *v == starts + values - 1));
    assert!(!front.iter().any(|(k, _)| *k == "solver.starts"));
    let total = check_design_work(&p, &opts).unwrap();
    assert_eq!(total, product(&main) + product(&front));
    assert!(total > product(&main));
}

#[test]
fn a_problem_without_a_front_counts_only_its_starts() {
    let mut p = DesignProblem::from_file(Path::new("problems/max_volume.toml")).unwrap();
    p.front = None;
    let opts = ScpOptions::default();
    assert_eq!(front_starts(&p), 0);
    assert!(front_factors(&p, &opts).is_none());
    assert_eq!(
        check_design_work(&p, &opts).unwrap(),
        product(&design_factors(&p, &opts))
    );
}

/// `problems/max_gci.toml`: every start and the sensitivity re-solve end
/// with an adaptive GCI (up to six with the confirmations before a stop),
/// and the start's and optimum's reported GCI are two more; the estimate
/// prices them with a pilot of one, so its time covers at least the fewest
/// of them at the cost timed here (a factor 3 for the load, as the
/// estimate's own bracket allows). The volume objective has none.
#[test]
fn a_gci_design_estimate_prices_its_adaptive_gci_evaluations() {
    let p = DesignProblem::from_file(Path::new("problems/max_gci.toml")).unwrap();
    let opts = ScpOptions::for_problem(&p);
    let k = p.solver.starts as u64;
    let (fewest, most) = adaptive_gci_evaluations(&p).unwrap();
    assert_eq!(fewest, k + 1);
    assert_eq!(most, (k + 1) * ADAPTIVE_CHECKS_PER_RUN + 2);
    let v = DesignProblem::from_file(Path::new("problems/max_volume.toml")).unwrap();
    assert!(adaptive_gci_evaluations(&v).is_none());
    let e = design_estimate(&p, &opts).unwrap();
    assert!(
        e.detail.contains("adaptive GCI evaluations"),
        "{}",
        e.detail
    );
    let platform = p.start.platform().unwrap();
    let t = Instant::now();
    let r = volume(
        &platform,
        &p.objective,
        &p.volume_options(opts.volume_tolerance),
    )
    .unwrap();
    let one = t.elapsed().as_secs_f64();
    assert!(r.gci.is_some_and(|g| g > 0.0));
    assert!(
        e.seconds >= fewest as f64 * one / 3.0,
        "estimate {} s for {fewest} adaptive GCIs of {one} s each",
        e.seconds
    );
    assert!(e.max_seconds >= most as f64 * one / 3.0);
}
