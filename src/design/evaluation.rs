//! The design functions at a point, as the SCP sees them: the fixed-node
//! volume on a frozen rule and its shape derivative
//! ([`crate::workspace::gradient`]) — with `[constraints]
//! min_inverse_condition`, of the well-conditioned workspace (every pose
//! counted has `κ⁻¹ ≥ c`, the bound found along each line and
//! differentiated at its roots like the other constraints) — the nonlinear constraint margins
//! `c_j ≥ 0` (relative: `value/min − 1`; joint distances of eq. (2.1) and the
//! inverse condition numbers of [`super::conditioning`]) with their central
//! differences (both are cheap, quadrature-free functions of the design, so
//! the differences are accurate).

use super::conditioning::{inverse_conditions, CONDITION_SAMPLE};
use super::constraint::{constraint_ids, ConstraintId};
use super::error::DesignError;
use super::problem::DesignProblem;
use super::scaling::Scaling;
use crate::input::FileError;
use crate::workspace::design::Design;
use crate::workspace::find_centre;
use crate::workspace::gradient::{fixed_node_volume, volume_gradient, FrozenRule};
use crate::workspace::line::LineOptions;
use crate::workspace::set::frames;

/// One evaluation of the design functions at a point.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Eval {
    pub(super) volume: f64,
    /// `∂V/∂s` (scaled).
    pub(super) grad: Vec<f64>,
    /// Nonlinear constraint margins `c_j ≥ 0` (in the order of
    /// [`Evaluator::ids`]).
    pub(super) cons: Vec<f64>,
    pub(super) cons_grad: Vec<Vec<f64>>,
}

impl Eval {
    /// The largest relative violation of a nonlinear constraint.
    pub(super) fn violation(&self) -> f64 {
        self.cons.iter().map(|c| (-c).max(0.0)).fold(0.0, f64::max)
    }
}

/// The design functions of a problem in scaled variables.
pub(super) struct Evaluator<'a> {
    pub(super) problem: &'a DesignProblem,
    pub(super) scaling: Scaling,
    pub(super) line: LineOptions,
    /// The nonlinear constraints, in the order of [`Eval::cons`].
    pub(super) ids: Vec<ConstraintId>,
}

impl<'a> Evaluator<'a> {
    pub(super) fn new(problem: &'a DesignProblem) -> Self {
        Evaluator {
            problem,
            scaling: Scaling::new(problem),
            line: problem.line_options(),
            ids: constraint_ids(problem),
        }
    }

    pub(super) fn n(&self) -> usize {
        self.scaling.len()
    }

    /// The design at scaled `s`.
    pub(super) fn design(&self, s: &[f64]) -> Design {
        let vars: Vec<_> = self.problem.variables.iter().map(|v| v.var).collect();
        self.problem
            .start
            .with_values(&vars, &self.scaling.unscale(s))
    }

    /// A frozen rule of `panels` × `azimuth` nodes centred in the workspace
    /// of the design at `s` (`None`: the workspace is empty).
    pub(super) fn rule(
        &self,
        s: &[f64],
        panels: usize,
        azimuth: usize,
    ) -> Result<Option<FrozenRule>, DesignError> {
        let p = self.design(s).platform().map_err(FileError::from)?;
        let fr = frames(&p, &self.problem.objective)?;
        let c = find_centre(&fr, self.problem.objective.mode, 12, &self.line);
        Ok(c.map(|centre| FrozenRule {
            centre,
            panels,
            azimuth,
        }))
    }

    /// The nonlinear constraint margins at `s` (conditioning sample about
    /// the rule's centre).
    pub(super) fn constraints(&self, s: &[f64], rule: &FrozenRule) -> Vec<f64> {
        let p = &self.problem;
        let d = self.design(s);
        let mut out = Vec::with_capacity(self.ids.len());
        if let Some(g) = p.joint_gap {
            for x in d.joint_distances() {
                out.push(x / g - 1.0);
            }
        }
        if let Some(m) = p.sample_inverse_condition {
            let ics = match d.platform() {
                Ok(pl) => inverse_conditions(&pl, &p.objective, &rule.centre, &self.line),
                Err(_) => vec![0.0; CONDITION_SAMPLE * p.objective.rotations.len()],
            };
            out.extend(ics.into_iter().map(|ic| ic / m - 1.0));
        }
        out
    }

    /// The volume (and, with `with_grad`, its gradient and the constraints'
    /// central differences) at `s` on `rule`.
    pub(super) fn evaluate(
        &self,
        s: &[f64],
        rule: &FrozenRule,
        with_grad: bool,
    ) -> Result<Eval, DesignError> {
        let vars: Vec<_> = self.problem.variables.iter().map(|v| v.var).collect();
        let design = self.design(s);
        let (volume, grad) = if with_grad {
            let g = volume_gradient(&design, &vars, &self.problem.objective, rule, &self.line)?;
            (g.volume, self.scaling.to_scaled_gradient(&g.gradient))
        } else {
            let p = design.platform().map_err(FileError::from)?;
            (
                fixed_node_volume(&p, &self.problem.objective, rule, &self.line)?,
                Vec::new(),
            )
        };
        let cons = self.constraints(s, rule);
        let mut cons_grad = vec![vec![0.0; s.len()]; cons.len()];
        if with_grad && !cons.is_empty() {
            let h = 1e-6;
            for i in 0..s.len() {
                let mut sp = s.to_vec();
                let mut sm = s.to_vec();
                sp[i] += h;
                sm[i] -= h;
                let (cp, cm) = (self.constraints(&sp, rule), self.constraints(&sm, rule));
                for j in 0..cons.len() {
                    cons_grad[j][i] = (cp[j] - cm[j]) / (2.0 * h);
                }
            }
        }
        Ok(Eval {
            volume,
            grad,
            cons,
            cons_grad,
        })
    }
}
