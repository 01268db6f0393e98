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
//!
//! With `[objective] kind = "gci"` ([`super::objective`]) the objective is
//! the fixed-node global conditioning index on the same rule and its
//! gradient ([`gci_gradient`]), and the volume floor `[constraints]
//! min_volume` is the last constraint row, its margin and gradient from the
//! same pass of rays (the volume's shape derivative), not from differences.

use super::conditioning::{inverse_conditions, CONDITION_SAMPLE};
use super::constraint::{constraint_ids, ConstraintId};
use super::error::DesignError;
use super::objective::{ObjectiveKind, FLOOR_MARGIN_TOLERANCES};
use super::problem::DesignProblem;
use super::scaling::Scaling;
use crate::input::FileError;
use crate::workspace::design::Design;
use crate::workspace::find_centre;
use crate::workspace::gradient::{
    fixed_node_gci, fixed_node_volume, gci_gradient, volume_gradient, FrozenRule,
};
use crate::workspace::line::LineOptions;
use crate::workspace::set::frames;
use crate::workspace::VolumeResult;

/// One evaluation of the design functions at a point.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Eval {
    /// The objective on the frozen rule: the volume, or with `kind = "gci"`
    /// the GCI (the SCP maximises this number whatever it is).
    pub(super) volume: f64,
    /// `∂/∂s` of the objective (scaled).
    pub(super) grad: Vec<f64>,
    /// The fixed-node volume itself (equal to `volume` for the volume
    /// objective): the floor's value.
    pub(super) region_volume: f64,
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
    /// The volume floor as the optimiser holds it on the frozen rule:
    /// `min_volume·(1 + 2·tol)` (see [`super::objective`]; `None` without
    /// a floor).
    pub(super) floor: Option<f64>,
}

impl<'a> Evaluator<'a> {
    pub(super) fn new(problem: &'a DesignProblem) -> Self {
        Evaluator {
            problem,
            scaling: Scaling::new(problem),
            line: problem.line_options(),
            ids: constraint_ids(problem),
            floor: problem
                .min_volume
                .map(|v| v * (1.0 + FLOOR_MARGIN_TOLERANCES * 1e-3)),
        }
    }

    /// The same with the floor's margin for the relative volume tolerance
    /// `tol` of the optimiser's checks (see [`super::objective`]).
    pub(super) fn with_tolerance(mut self, tol: f64) -> Self {
        self.floor = self
            .problem
            .min_volume
            .map(|v| v * (1.0 + FLOOR_MARGIN_TOLERANCES * tol));
        self
    }

    /// The objective's value and stated error in an adaptive result.
    pub(super) fn objective_of(&self, r: &VolumeResult) -> (f64, f64) {
        self.problem.kind.of(r)
    }

    /// `|frozen − adaptive|` of the objective at evaluation `e` against the
    /// adaptive result `r` of the same design, and whether the two agree
    /// within the adaptive one's stated error — with a volume floor, the
    /// frozen and adaptive volumes too (the floor is held on the frozen
    /// rule).
    pub(super) fn bias(&self, e: &Eval, r: &VolumeResult) -> (f64, bool) {
        let (value, error) = self.objective_of(r);
        let bias = (e.volume - value).abs();
        let volume_agrees = self.floor.is_none()
            || self.problem.kind == ObjectiveKind::Volume
            || (e.region_volume - r.volume).abs() <= r.volume_error;
        (bias, bias <= error && volume_agrees)
    }

    /// The nonlinear constraint margins at the design `s` itself, for the
    /// checks and the result: [`Self::constraints`] about `rule`'s centre
    /// and the floor `V/min_volume − 1` with the adaptive volume of `r`
    /// (the floor itself, without the optimiser's margin).
    pub(super) fn margins(&self, s: &[f64], rule: &FrozenRule, r: &VolumeResult) -> Vec<f64> {
        let mut out = self.constraints(s, rule);
        if let Some(v) = self.problem.min_volume {
            out.push(r.volume / v - 1.0);
        }
        out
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
    /// the rule's centre) that are quadrature-free (every row but the
    /// volume floor, which [`Self::evaluate`] appends).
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
        let obj = &self.problem.objective;
        let sc = |g: &[f64]| self.scaling.to_scaled_gradient(g);
        // (objective, its gradient, volume, the volume's gradient)
        let (volume, grad, region, region_grad) = match (self.problem.kind, with_grad) {
            (ObjectiveKind::Volume, true) => {
                let g = volume_gradient(&design, &vars, obj, rule, &self.line)?;
                let grad = sc(&g.gradient);
                (g.volume, grad.clone(), g.volume, grad)
            }
            (ObjectiveKind::Volume, false) => {
                let p = design.platform().map_err(FileError::from)?;
                let v = fixed_node_volume(&p, obj, rule, &self.line)?;
                (v, Vec::new(), v, Vec::new())
            }
            (ObjectiveKind::Gci, true) => {
                let g = gci_gradient(&design, &vars, obj, rule, &self.line)?;
                (g.gci, sc(&g.gci_gradient), g.volume, sc(&g.gradient))
            }
            (ObjectiveKind::Gci, false) => {
                let p = design.platform().map_err(FileError::from)?;
                let g = fixed_node_gci(&p, obj, rule, &self.line)?;
                (g.gci, Vec::new(), g.volume, Vec::new())
            }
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
        let (mut cons, mut cons_grad) = (cons, cons_grad);
        if let Some(f) = self.floor {
            cons.push(region / f - 1.0);
            cons_grad.push(if with_grad {
                region_grad.iter().map(|g| g / f).collect()
            } else {
                vec![0.0; s.len()]
            });
        }
        Ok(Eval {
            volume,
            grad,
            region_volume: region,
            cons,
            cons_grad,
        })
    }
}
