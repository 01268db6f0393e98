//! The design run's work counts the trade-off front (issue 20 classes 6–7):
//! the front's first value runs the multistart, every later value one warm
//! start, and both the cap and the estimate include those starts.

use std::path::Path;
use stewart_opt::design::{
    check_design_work, design_factors, front_factors, front_starts, DesignProblem, ScpOptions,
};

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
