//! The multipliers' sensitivities checked by one re-solve (issue 18 item 6):
//! the active bound or budget with the largest predicted gain is relaxed by
//! 1 % of its scale and the SCP re-run from the optimum (a warm start: the
//! optimum is feasible for the relaxed problem, and the run resumes from
//! the optimum's metric, trust radii, phase and rule size,
//! [`super::scp::Scp::start_warm`], so it takes a few iterations); the predicted gain
//! `multiplier × relaxation` is reported beside the actual one, the
//! difference of the two adaptive volumes with their stated errors.

use super::constraint::Family;
use super::error::DesignError;
use super::options::ScpOptions;
use super::outcome::{Binding, LocalOptimum, StopReason};
use super::problem::DesignProblem;
use super::scp::Scp;
use serde::Serialize;

/// One multiplier against a re-solve with its bound relaxed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensitivityCheck {
    /// What was relaxed (the [`super::Active`] name).
    pub name: String,
    /// The same, typed.
    pub binding: Binding,
    /// Its multiplier (volume per unit relaxation).
    pub multiplier: f64,
    /// The relaxation (in the bound's unit; 1 % of the variable's range,
    /// of the linear constraint's range over the box, or of the nonlinear
    /// bound).
    pub relaxation: f64,
    /// `multiplier × relaxation`: the first-order prediction.
    pub predicted: f64,
    /// Adaptive volume of the re-solve minus that of the optimum.
    pub actual: f64,
    /// The sum of the two volumes' stated errors.
    pub actual_error: f64,
    /// How the re-solve stopped.
    pub stop: StopReason,
    /// Its iterations (warm-started from the optimum's state).
    pub iterations: usize,
    /// Its largest relative violation.
    pub violation: f64,
}

/// Relax the active entry of `best` with the largest predicted gain by 1 %
/// and re-solve from `best` (`None` when nothing but the trust region
/// binds).
pub fn check_sensitivity(
    problem: &DesignProblem,
    opts: &ScpOptions,
    best: &LocalOptimum,
) -> Result<Option<SensitivityCheck>, DesignError> {
    let width = |i: usize| problem.variables[i].max - problem.variables[i].min;
    let mut pick: Option<(usize, f64, DesignProblem)> = None;
    for (k, a) in best.active.iter().enumerate() {
        let mut p = problem.clone();
        let delta = match a.binding {
            Binding::Upper(i) => {
                let d = 0.01 * width(i);
                p.variables[i].max += d;
                d
            }
            Binding::Lower(i) => {
                let d = 0.01 * width(i);
                p.variables[i].min -= d;
                d
            }
            Binding::Linear(j) => {
                let l = &mut p.linear[j];
                let range: f64 = l
                    .coefficients
                    .iter()
                    .enumerate()
                    .map(|(i, c)| c.abs() * width(i))
                    .sum();
                let d = 0.01 * range;
                l.max += d;
                d
            }
            Binding::Family(Family::JointGap) => {
                let g = problem.joint_gap.unwrap_or(0.0);
                p.joint_gap = Some(0.99 * g);
                0.01 * g
            }
            Binding::Family(Family::SampleInverseCondition) => {
                let g = problem.sample_inverse_condition.unwrap_or(0.0);
                p.sample_inverse_condition = Some(0.99 * g);
                0.01 * g
            }
            Binding::Family(Family::MinVolume) => {
                let g = problem.min_volume.unwrap_or(0.0);
                p.min_volume = Some(0.99 * g);
                0.01 * g
            }
            Binding::TrustRegion => continue,
        };
        let gain = a.multiplier * delta;
        if pick
            .as_ref()
            .is_none_or(|(j, d, _)| gain > best.active[*j].multiplier * d)
        {
            pick = Some((k, delta, p));
        }
    }
    let Some((k, delta, relaxed)) = pick else {
        return Ok(None);
    };
    let a = &best.active[k];
    let scp = Scp::new(&relaxed, *opts)?;
    let s: Vec<f64> = scp
        .scaling()
        .scale(&best.x)
        .into_iter()
        .map(|v| v.clamp(0.0, 1.0))
        .collect();
    // warm: the optimum's metric, radii, phase and rule size (a few
    // iterations, not a second design)
    let mut run = match &best.warm {
        Some(w) => scp.start_warm(0, &s, w)?,
        None => scp.start(0, &s)?,
    };
    while !run.done() {
        run.step()?;
    }
    let r = run.finish()?;
    Ok(Some(SensitivityCheck {
        name: a.name.clone(),
        binding: a.binding,
        multiplier: a.multiplier,
        relaxation: delta,
        predicted: a.multiplier * delta,
        // the objective's change (the volume, or the GCI)
        actual: problem.kind.of(&r.final_volume).0 - problem.kind.of(&best.final_volume).0,
        actual_error: problem.kind.of(&r.final_volume).1 + problem.kind.of(&best.final_volume).1,
        stop: r.stop,
        iterations: r.iterations,
        violation: r.violation,
    }))
}
