//! The synthesis's work, counted by every factor (issue 20, class 6) and
//! estimated from a pilot of the same work (class 7).
//!
//! Each convex–concave iteration builds and solves one program with the
//! cones of every task sample (6 legs × the leg-length and two joint-angle
//! cones and the linearised `Lmin` row), then checks every sample with the
//! project's checker; the result is checked once more at the task samples
//! and on the `[verify]` grid. So a run does up to `solver.max_iterations ×
//! task samples` sample solves (the samples being `task.points` positions
//! × `task.samples` per non-degenerate orientation axis), capped here
//! before any work, and `task + verify` final checks (each grid within its
//! own cap). The estimate times one iteration on the first task samples
//! and a check of the first verification poses, and prices the run at it.

#[allow(unused_imports)]
use super::*;
use crate::design::task::TaskGrid;
use crate::estimate::{sum_within, thousands, timed, Count, Estimate, OverCap};

/// Largest number of sample solves (iterations × task samples) of a
/// synthesis run: a task sample adds 24 cone rows to a program, which
/// clarabel solves in time about linear in its rows (tens of µs a sample
/// on the 2-core machine), so the cap is a few minutes of work.
pub const MAX_SYNTHESIS_SAMPLE_SOLVES: u64 = 100_000;

/// Iterations a synthesis typically takes: the estimate's typical work
/// (the shipped `problems/task_box.toml` takes 2; the bracket's high end
/// is three times this many at the pilot's cost). Fewer than the limit is
/// the usual case: the convex–concave procedure converges in a handful of
/// steps when the start holds the task.
pub const TYPICAL_SYNTHESIS_ITERATIONS: u64 = 5;

/// The task grid's samples as the file names them: positions
/// (`task.points`, 1 on a degenerate axis) and orientations
/// (`task.samples` per non-degenerate axis).
fn grid_factors(g: &TaskGrid) -> (u64, u64) {
    let n = |r: [f64; 2], k: usize| if r[0] == r[1] { 1 } else { k.max(1) as u64 };
    let positions = (0..3).fold(1u64, |a, k| a.saturating_mul(n(g.ranges[k], g.points[k])));
    let orientations = [g.rpy.roll, g.rpy.pitch, g.rpy.yaw]
        .iter()
        .fold(1u64, |a, r| a.saturating_mul(n(*r, g.samples)));
    (positions, orientations)
}

/// Refuse a synthesis over [`MAX_SYNTHESIS_SAMPLE_SOLVES`] before any
/// work, naming the fields that multiply (`task.points`, `task.samples`,
/// `solver.max_iterations`; the file and line are the caller's:
/// [`crate::work::located`]).
pub fn check_synthesis_work(problem: &TaskProblem) -> Result<u64, OverCap> {
    let (positions, orientations) = grid_factors(&problem.task);
    sum_within(
        "sample solves",
        &[&[
            ("task.points", positions),
            ("task.samples", orientations),
            (
                "solver.max_iterations",
                problem.solver.max_iterations as u64,
            ),
        ]],
        MAX_SYNTHESIS_SAMPLE_SOLVES,
    )
}

/// Samples of the pilot iteration.
const PILOT_SAMPLES: usize = 32;
/// Poses of the pilot check.
const PILOT_CHECKS: usize = 256;

/// The estimate of a synthesis run from a pilot: one iteration on the
/// first [`PILOT_SAMPLES`] task samples and one check of the first
/// [`PILOT_CHECKS`] verification poses, timed now, price every iteration
/// (one at least, [`TYPICAL_SYNTHESIS_ITERATIONS`] typically,
/// `solver.max_iterations` at most) and the final checks.
pub fn synthesis_estimate(problem: &TaskProblem) -> Estimate {
    let samples = problem.task.len() as u64;
    let it = problem.solver.max_iterations.max(1) as u64;
    let opts = SynthesisOptions {
        max_iterations: problem.solver.max_iterations,
        tolerance: problem.solver.tolerance,
        ..Default::default()
    };
    let k = (samples as usize).min(PILOT_SAMPLES);
    let count = Count {
        what: "design (synthesis)".into(),
        unit: "sample solves",
        units: samples,
        typical_units: samples.saturating_mul(TYPICAL_SYNTHESIS_ITERATIONS.min(it)),
        max_units: samples.saturating_mul(it),
        detail: format!(
            "({} task samples × 1 to {it} iterations)",
            thousands(samples)
        ),
        growth: crate::estimate::Growth::Iterations,
    };
    let (iterations, _) = timed(count, k as u64, || {
        Synthesis::pilot_iteration(problem, opts, k)
    });
    let verify_poses = problem.verify.poses();
    let checks = samples + verify_poses.len() as u64;
    let pilot = &verify_poses[..verify_poses.len().min(PILOT_CHECKS)];
    let start = problem.platform.clone();
    let (checked, _) = timed(
        Count::fixed("final checks", "constraint checks", checks, String::new()),
        pilot.len() as u64,
        || verify(&start, pilot),
    );
    iterations.and(&checked)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cap_names_the_fields_that_multiply() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/task_box.toml");
        let mut p = TaskProblem::from_file(&path).unwrap();
        // the shipped problem: 3×3×3 positions × 3×3 orientations × 50
        assert_eq!(check_synthesis_work(&p).unwrap(), 27 * 9 * 50);
        p.solver.max_iterations = 200;
        p.task.points = [21, 21, 21];
        let e = check_synthesis_work(&p).unwrap_err();
        assert_eq!(e.field, "task.points");
        assert!(
            e.message
                .contains("`task.points` 9,261 × `task.samples` 9 × `solver.max_iterations` 200"),
            "{}",
            e.message
        );
        let est = synthesis_estimate(&TaskProblem::from_file(&path).unwrap());
        assert_eq!(est.units, 243);
        assert_eq!(est.max_units, 243 * 50);
        assert!(est.detail.contains("constraint checks"), "{}", est.detail);
        assert!(est.low_seconds > 0.0 && est.low_seconds < est.high_seconds);
    }
}
