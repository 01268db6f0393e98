//! The design functions at a point, as the SCP sees them: the fixed-node
//! volume on a frozen rule and its shape derivative
//! ([`crate::workspace::gradient`]), the nonlinear constraint margins
//! `c_j ≥ 0` (relative: `value/min − 1`; joint distances of eq. (2.1) and the
//! inverse condition numbers of [`super::conditioning`]) with their central
//! differences (both are cheap, quadrature-free functions of the design, so
//! the differences are accurate), and the constraints' names.

use super::conditioning::{inverse_conditions, CONDITION_SAMPLE};
use super::error::DesignError;
use super::problem::DesignProblem;
use super::scp::Scp;
use crate::input::FileError;
use crate::workspace::gradient::{volume_gradient, FrozenRule};

/// One evaluation of the design functions at a point.
pub(super) struct Eval {
    pub(super) volume: f64,
    /// `∂V/∂s` (scaled).
    pub(super) grad: Vec<f64>,
    /// Nonlinear constraint margins `c_j ≥ 0` and their names.
    pub(super) cons: Vec<f64>,
    pub(super) cons_grad: Vec<Vec<f64>>,
}

/// Names of the nonlinear constraints of a problem, in order.
pub fn constraint_names(p: &DesignProblem) -> Vec<String> {
    let mut out = Vec::new();
    if p.joint_gap.is_some() {
        for s in ["base 1-2", "base 6-1", "plate 1-2", "plate 6-1"] {
            out.push(format!("joint_gap ({s})"));
        }
    }
    if p.min_inverse_condition.is_some() {
        for k in 0..CONDITION_SAMPLE * p.objective.rotations.len() {
            out.push(format!("min_inverse_condition (pose {})", k + 1));
        }
    }
    out
}

impl Scp<'_> {
    pub(super) fn constraints(&self, s: &[f64], rule: &FrozenRule) -> Vec<f64> {
        let p = &self.problem;
        let d = self.design(s);
        let mut out = Vec::new();
        if let Some(g) = p.joint_gap {
            for x in d.joint_distances() {
                out.push(x / g - 1.0);
            }
        }
        if let Some(m) = p.min_inverse_condition {
            let ics = match d.platform() {
                Ok(pl) => inverse_conditions(&pl, &p.objective, &rule.centre, &self.line),
                Err(_) => vec![0.0; CONDITION_SAMPLE * p.objective.rotations.len()],
            };
            out.extend(ics.into_iter().map(|ic| ic / m - 1.0));
        }
        out
    }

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
            (
                g.volume,
                g.gradient.iter().zip(&self.w).map(|(g, w)| g * w).collect(),
            )
        } else {
            let p = design.platform().map_err(FileError::from)?;
            (
                crate::workspace::gradient::fixed_node_volume(
                    &p,
                    &self.problem.objective,
                    rule,
                    &self.line,
                )?,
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

    pub(super) fn violation(c: &[f64]) -> f64 {
        c.iter().map(|c| (-c).max(0.0)).fold(0.0, f64::max)
    }
}
