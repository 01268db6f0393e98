//! The trade-off front (issue 18 item 5): the ε-constraint family of a
//! design problem. For each value `ε` of `[objective] front = { against,
//! values }` the design problem with that bound is solved:
//!
//! * `against = "S"` or `"Rb"`: the variable's upper bound becomes `ε` (the
//!   largest workspace for a stroke or footprint budget `≤ ε`);
//! * `against = "min_inverse_condition"`: the workspace-side conditioning
//!   bound becomes `ε` (the largest workspace in which every pose counted
//!   has `κ⁻¹ ≥ ε`).
//!
//! The values are solved in ascending order with warm starts: the first
//! point runs the problem's multistart; every later point starts from the
//! previous successful point's optimum (one start), which is admissible for
//! the next bound (a larger budget, or for the conditioning bound a
//! workspace-side bound that every design meets). Every point carries its
//! own status (a solve that failed or found no feasible design says so); a
//! point is flagged `dominated` when another point is at least as good in
//! the bound's quantity (smaller stroke or footprint actually used, or
//! a larger conditioning bound) and has a larger volume beyond both stated
//! errors.

pub use super::front_spec::{FrontAgainst, FrontSpec, MAX_FRONT_POINTS};
use super::optimise::{optimise, DesignStatus};
use super::options::ScpOptions;
use super::problem::DesignProblem;
use crate::platform::Platform;
use crate::progress::Progress;
use crate::workspace::design::DesignVar;
use serde::Serialize;

impl DesignProblem {
    /// The problem with the front's bound set to `value` (no front of its
    /// own), started from the file values `warm` (clamped into the new
    /// bounds) when given, with `starts` multistart designs.
    pub fn with_front_bound(
        &self,
        against: FrontAgainst,
        value: f64,
        warm: Option<&[f64]>,
        starts: usize,
    ) -> DesignProblem {
        let mut p = self.clone();
        p.front = None;
        p.solver.starts = starts;
        match against {
            FrontAgainst::MinInverseCondition => p.min_inverse_condition = Some(value),
            FrontAgainst::Variable(var) => {
                if let Some(v) = p.variables.iter_mut().find(|v| v.var == var) {
                    v.max = value;
                }
            }
        }
        for (j, v) in p.variables.iter_mut().enumerate() {
            let x = warm.map_or(v.start, |w| w[j]);
            v.start = x.clamp(v.min, v.max);
        }
        let vars: Vec<DesignVar> = p.variables.iter().map(|v| v.var).collect();
        let x: Vec<f64> = p.variables.iter().map(|v| v.start).collect();
        p.start = p.start.with_values(&vars, &x);
        p
    }
}

/// How one point of the front ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PointStatus {
    /// The design solve ended with this status.
    Design(DesignStatus),
    /// The solve failed before a design (e.g. the start's workspace is
    /// empty, or the start breaks a linear constraint at this bound).
    Failed(String),
}

impl PointStatus {
    /// The name used in tables (`solved`, `not_converged`, `infeasible`,
    /// `failed`).
    pub fn as_str(&self) -> &'static str {
        match self {
            PointStatus::Design(s) => s.as_str(),
            PointStatus::Failed(_) => "failed",
        }
    }

    /// Whether the point has a design that meets every constraint.
    pub fn has_design(&self) -> bool {
        matches!(
            self,
            PointStatus::Design(DesignStatus::Solved | DesignStatus::NotConverged)
        )
    }
}

/// One point of the front.
#[derive(Debug, Clone, Serialize)]
pub struct FrontPoint {
    /// The bound `ε`.
    pub value: f64,
    /// The quantity at the optimum: the variable's value (≤ `ε`), or `ε`
    /// for the conditioning bound (every pose counted meets it).
    pub attained: f64,
    /// How the solve ended.
    pub status: PointStatus,
    /// Adaptive volume of the optimum and its stated error (0 for a failed
    /// point).
    pub volume: f64,
    /// Stated error of `volume`.
    pub volume_error: f64,
    /// The optimum's variables (file values, in the problem's order; empty
    /// for a failed point).
    pub x: Vec<f64>,
    /// SCP iterations of the best start.
    pub iterations: usize,
    /// Whether another point of the front is at least as good in the bound's
    /// quantity and has a larger volume beyond both stated errors.
    pub dominated: bool,
    /// Whether this solve started from the previous point's optimum.
    pub warm: bool,
    /// The optimum platform (for the point's design file).
    #[serde(skip)]
    pub platform: Option<Platform>,
}

/// The solved front.
#[derive(Debug, Clone, Serialize)]
pub struct Front {
    /// What is traded against the volume (its file name).
    pub against: &'static str,
    /// The points, in ascending order of the bound.
    pub points: Vec<FrontPoint>,
}

/// Solve the ε-constraint family of `problem`'s front (see the module
/// docs); `None` when the problem has no front. Each solve is
/// [`optimise`] at `report_tolerance`.
pub fn solve_front(
    problem: &DesignProblem,
    opts: &ScpOptions,
    report_tolerance: f64,
    progress: &dyn Progress,
) -> Option<Front> {
    let spec = problem.front.as_ref()?;
    let mut points: Vec<FrontPoint> = Vec::with_capacity(spec.values.len());
    let mut warm: Option<Vec<f64>> = None;
    for &value in &spec.values {
        let starts = if warm.is_some() {
            1
        } else {
            problem.solver.starts
        };
        let sub = problem.with_front_bound(spec.against, value, warm.as_deref(), starts);
        let point = solve_point(&sub, spec.against, value, opts, report_tolerance, progress);
        let point = FrontPoint {
            warm: warm.is_some(),
            ..point
        };
        if point.status.has_design() {
            warm = Some(point.x.clone());
        }
        points.push(point);
    }
    mark_dominated(&mut points, spec.against.larger_is_better());
    Some(Front {
        against: spec.against.name(),
        points,
    })
}

/// One design solve of the front at bound `value`.
fn solve_point(
    sub: &DesignProblem,
    against: FrontAgainst,
    value: f64,
    opts: &ScpOptions,
    report_tolerance: f64,
    progress: &dyn Progress,
) -> FrontPoint {
    let failed = |message: String| FrontPoint {
        value,
        attained: value,
        status: PointStatus::Failed(message),
        volume: 0.0,
        volume_error: 0.0,
        x: Vec::new(),
        iterations: 0,
        dominated: false,
        warm: false,
        platform: None,
    };
    // the start must meet the linear constraints at this bound
    let x0: Vec<f64> = sub.variables.iter().map(|v| v.start).collect();
    if let Some(l) = sub.linear.iter().find(|l| {
        l.coefficients
            .iter()
            .zip(&x0)
            .map(|(a, x)| a * x)
            .sum::<f64>()
            > l.max + 1e-12 * l.max.abs().max(1.0)
    }) {
        return failed(format!(
            "the start clamped to this bound breaks the linear constraint {}",
            l.label
        ));
    }
    match optimise(sub, opts, report_tolerance, progress) {
        Err(e) => failed(e.to_string()),
        Ok(r) => {
            let best = r.optimum();
            let attained = match against {
                FrontAgainst::MinInverseCondition => value,
                FrontAgainst::Variable(var) => sub
                    .variables
                    .iter()
                    .zip(&best.x)
                    .find(|(v, _)| v.var == var)
                    .map_or(value, |(_, x)| *x),
            };
            FrontPoint {
                value,
                attained,
                status: PointStatus::Design(r.status),
                volume: r.volume.volume,
                volume_error: r.volume.volume_error,
                x: best.x.clone(),
                iterations: best.iterations,
                dominated: false,
                warm: false,
                platform: (r.status != DesignStatus::Infeasible).then(|| r.platform.clone()),
            }
        }
    }
}

/// Flag every point with a design that another point dominates: at least as
/// good in the bound's quantity (`attained`) and a larger volume beyond both
/// stated errors.
pub fn mark_dominated(points: &mut [FrontPoint], larger_is_better: bool) {
    let flags: Vec<bool> = points
        .iter()
        .map(|k| {
            k.status.has_design()
                && points.iter().any(|j| {
                    let as_good = if larger_is_better {
                        j.attained >= k.attained
                    } else {
                        j.attained <= k.attained
                    };
                    j.status.has_design()
                        && as_good
                        && j.volume - j.volume_error > k.volume + k.volume_error
                })
        })
        .collect();
    for (p, d) in points.iter_mut().zip(flags) {
        p.dominated = d;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(attained: f64, volume: f64, err: f64, ok: bool) -> FrontPoint {
        FrontPoint {
            value: attained,
            attained,
            status: if ok {
                PointStatus::Design(DesignStatus::Solved)
            } else {
                PointStatus::Failed("x".into())
            },
            volume,
            volume_error: err,
            x: vec![],
            iterations: 0,
            dominated: false,
            warm: false,
            platform: None,
        }
    }

    #[test]
    fn dominance_uses_the_stated_errors_and_the_direction() {
        // budgets (smaller better): the 2.0 point has more volume than the
        // 2.5 point, so 2.5 is dominated; 3.0 has the most and is not
        let mut p = vec![
            point(2.0, 10.0, 0.1, true),
            point(2.5, 9.0, 0.1, true),
            point(3.0, 12.0, 0.1, true),
            point(3.5, 11.95, 0.1, true), // within the errors of 3.0: kept
            point(4.0, 0.0, 0.0, false),  // failed: never dominated
        ];
        mark_dominated(&mut p, false);
        let d: Vec<bool> = p.iter().map(|x| x.dominated).collect();
        assert_eq!(d, [false, true, false, false, false]);
        // conditioning bounds (larger better): a larger bound with more
        // volume dominates a smaller one
        let mut p = vec![point(0.05, 10.0, 0.1, true), point(0.06, 11.0, 0.1, true)];
        mark_dominated(&mut p, true);
        assert_eq!(
            p.iter().map(|x| x.dominated).collect::<Vec<_>>(),
            [true, false]
        );
    }
}
