//! The rows of the linearised design problem at an iterate, `h(d) = aᵀd − b
//! ≤ 0` in the scaled step `d`: the box bounds `0 ≤ s + d ≤ 1`, the linear
//! constraints `aᵀ(x + W d) ≤ max` and the linearised nonlinear constraints
//! `c_j + ∇c_jᵀd ≥ 0`, each with its typed identity ([`RowKind`]). Built
//! once per iterate and read by the subproblem, by the ε-active set of the
//! gradient sample and by the multipliers' report ([`record_active`]).

use super::constraint::ConstraintId;
use super::outcome::{Active, Binding};
use super::problem::DesignProblem;
use super::scaling::Scaling;

/// What a row is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum RowKind {
    /// Nonlinear constraint `j` (an index into the evaluation's margins).
    Nonlinear(usize, ConstraintId),
    /// `s_i + d_i ≤ 1`.
    Upper(usize),
    /// `s_i + d_i ≥ 0`.
    Lower(usize),
    /// Linear constraint `k` of the problem file.
    Linear(usize),
}

/// One row `aᵀd ≤ b` (design part only).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Row {
    pub(super) a: Vec<f64>,
    pub(super) b: f64,
    pub(super) kind: RowKind,
}

/// The bound rows (`Upper(i)`, `Lower(i)` for each `i`) and then the linear
/// rows at scaled `s`.
pub(super) fn box_and_linear_rows(problem: &DesignProblem, sc: &Scaling, s: &[f64]) -> Vec<Row> {
    let n = sc.len();
    let w = sc.widths();
    let mut rows = Vec::with_capacity(2 * n + problem.linear.len());
    for i in 0..n {
        let mut a = vec![0.0; n];
        a[i] = 1.0;
        rows.push(Row {
            a: a.clone(),
            b: 1.0 - s[i],
            kind: RowKind::Upper(i),
        });
        a[i] = -1.0;
        rows.push(Row {
            a,
            b: s[i],
            kind: RowKind::Lower(i),
        });
    }
    let x = sc.unscale(s);
    for (k, l) in problem.linear.iter().enumerate() {
        let mut a = vec![0.0; n];
        let mut ax = 0.0;
        for i in 0..n {
            a[i] = l.coefficients[i] * w[i];
            ax += l.coefficients[i] * x[i];
        }
        rows.push(Row {
            a,
            b: l.max - ax,
            kind: RowKind::Linear(k),
        });
    }
    rows
}

/// The rows of the nonlinear constraints `−∇c_jᵀd ≤ c_j` (design part; the
/// subproblem adds the elastic slack).
pub(super) fn nonlinear_rows(ids: &[ConstraintId], cons: &[f64], grads: &[Vec<f64>]) -> Vec<Row> {
    ids.iter()
        .zip(cons)
        .zip(grads)
        .enumerate()
        .map(|(j, ((id, c), g))| Row {
            a: g.iter().map(|g| -g).collect(),
            b: *c,
            kind: RowKind::Nonlinear(j, *id),
        })
        .collect()
}

/// Add the multiplier `z` of the row `kind` (relative volume per unit of
/// the scaled row) to `active`, in volume per unit relaxation of the bound
/// or budget; every pose / pair of one nonlinear budget is relaxed together,
/// so the family's multipliers add up.
pub(super) fn record_active(
    active: &mut Vec<Active>,
    problem: &DesignProblem,
    sc: &Scaling,
    kind: RowKind,
    z: f64,
    v0: f64,
) {
    let vars = &problem.variables;
    let w = sc.widths();
    let (name, mult, binding) = match kind {
        RowKind::Upper(i) => (
            format!("{} <= {}", vars[i].var.name(), vars[i].max),
            z * v0 / w[i],
            Binding::Upper(i),
        ),
        RowKind::Lower(i) => (
            format!("{} >= {}", vars[i].var.name(), vars[i].min),
            z * v0 / w[i],
            Binding::Lower(i),
        ),
        RowKind::Linear(j) => (problem.linear[j].label.clone(), z * v0, Binding::Linear(j)),
        RowKind::Nonlinear(_, id) => {
            let family = id.family();
            let m = z * v0 / family.bound(problem);
            if let Some(a) = active
                .iter_mut()
                .find(|a| a.binding == Binding::Family(family))
            {
                a.multiplier += m;
                return;
            }
            (family.as_str().to_string(), m, Binding::Family(family))
        }
    };
    active.push(Active {
        name,
        binding,
        multiplier: mult,
    });
}
