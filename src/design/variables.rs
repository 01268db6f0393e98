//! The design variables of a problem file (issue 9): the `[variables]`
//! table (each a known variable with admissible bounds and a start) and the
//! `[[linear]]` constraints over them, validated with their field and line.

use crate::input::{show, FileError, Spans as Ctx};
use crate::workspace::design::{Design, DesignVar};
use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

/// A design variable with its bounds and start (file units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VariableSpec {
    /// Which variable.
    pub var: DesignVar,
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
    /// Start value.
    pub start: f64,
}

/// `Σ coefficient·variable ≤ max`.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearConstraint {
    /// Coefficients, in the order of [`super::problem::DesignProblem::variables`].
    pub coefficients: Vec<f64>,
    /// Right-hand side.
    pub max: f64,
    /// Written as in the file, for reports (`Rp - 0.8 Rb <= 0`).
    pub label: String,
}

/// Solver options of a design problem.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawVariable {
    min: f64,
    max: f64,
    start: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLinear {
    coefficients: BTreeMap<String, f64>,
    max: f64,
}

/// Sensible range of a variable's bounds, relative to the platform's size
/// `l` (its `Lmax`): lengths in `[1e-6·l, 10·l]` (below, round-off rules
/// every step), joint angles in `(0, 60)`
/// degrees (eq. 2.1 joints coincide at 0 and 60), tilts in `[-80, 80]`.
fn admissible(var: DesignVar, v: f64, l: f64) -> Result<(), String> {
    let ok = match var {
        DesignVar::Rb | DesignVar::Rp | DesignVar::Stroke => v >= 1e-6 * l && v <= 10.0 * l,
        DesignVar::AlphaB | DesignVar::AlphaP => v > 0.0 && v < 60.0,
        DesignVar::TiltB | DesignVar::TiltP => v.abs() <= 80.0,
    };
    if ok {
        return Ok(());
    }
    Err(match var {
        DesignVar::Rb | DesignVar::Rp | DesignVar::Stroke => {
            format!(
                "must be in [{}, {}] (1e-6 to 10 Lmax of the platform; got {})",
                show(1e-6 * l),
                show(10.0 * l),
                show(v)
            )
        }
        DesignVar::AlphaB | DesignVar::AlphaP => {
            format!(
                "must be strictly between 0 and 60 degrees (got {})",
                show(v)
            )
        }
        _ => format!("must be in [-80, 80] degrees (got {})", show(v)),
    })
}

/// The `[variables]` table: each a known variable with admissible bounds
/// `min < max` and a start inside them (default: the template's value).
/// Returns the specs (file order) and the start design.
pub(crate) fn variable_specs(
    c: &Ctx,
    vars: &BTreeMap<String, Spanned<RawVariable>>,
    template: &Design,
    scale: f64,
) -> Result<(Vec<VariableSpec>, Design), FileError> {
    let mut variables = Vec::new();
    let mut start = template.clone();
    for (k, v) in vars {
        let field = format!("variables.{k}");
        let Some(var) = DesignVar::from_name(k) else {
            return c.err(
                &field,
                v.span(),
                "unknown design variable (known: Rb, Rp, alpha_b, alpha_p, S, tilt_b, tilt_p)",
            );
        };
        let r = v.get_ref();
        for (sub, x) in [("min", r.min), ("max", r.max)] {
            if let Err(m) = admissible(var, x, scale) {
                return c.err(format!("{field}.{sub}"), v.span(), m);
            }
        }
        if r.min >= r.max {
            return c.err(
                format!("{field}.min"),
                v.span(),
                format!(
                    "must be less than max (got min = {} >= max = {})",
                    r.min, r.max
                ),
            );
        }
        let s = r.start.unwrap_or(template.get(var));
        if !(s >= r.min && s <= r.max) {
            return c.err(
                format!("{field}.start"),
                v.span(),
                format!(
                    "the start {s}{} is outside [{}, {}]",
                    if r.start.is_none() {
                        " (the platform's value)"
                    } else {
                        ""
                    },
                    r.min,
                    r.max
                ),
            );
        }
        start = start.with(var, s);
        variables.push(VariableSpec {
            var,
            min: r.min,
            max: r.max,
            start: s,
        });
    }
    Ok((variables, start))
}

/// The `[[linear]]` constraints over `variables` (at most 32; finite
/// coefficients; satisfiable on the variables' box; satisfied at the start).
pub(crate) fn linear_constraints(
    c: &Ctx,
    raw: &[Spanned<RawLinear>],
    variables: &[VariableSpec],
) -> Result<Vec<LinearConstraint>, FileError> {
    let mut linear = Vec::new();
    if raw.len() > 32 {
        return c.err("linear", raw[32].span(), "at most 32 linear constraints");
    }
    for (j, l) in raw.iter().enumerate() {
        let field = format!("linear[{}]", j + 1);
        let r = l.get_ref();
        let mut coef = vec![0.0; variables.len()];
        let mut label = String::new();
        if r.coefficients.is_empty() {
            return c.err(format!("{field}.coefficients"), l.span(), "is empty");
        }
        for (name, &a) in &r.coefficients {
            let Some(i) = variables.iter().position(|v| v.var.name() == name) else {
                return c.err(
                    format!("{field}.coefficients.{name}"),
                    l.span(),
                    "is not one of the [variables] of this problem",
                );
            };
            if !(a.is_finite() && a.abs() <= 1e6) {
                return c.err(
                    format!("{field}.coefficients.{name}"),
                    l.span(),
                    format!("must be finite with |a| <= 1e6 (got {})", show(a)),
                );
            }
            coef[i] = a;
            if !label.is_empty() {
                label.push_str(if a < 0.0 { " - " } else { " + " });
            } else if a < 0.0 {
                label.push('-');
            }
            label.push_str(&format!("{} {name}", a.abs()));
        }
        if !(r.max.is_finite() && r.max.abs() <= 1e6) {
            return c.err(
                format!("{field}.max"),
                l.span(),
                format!("must be finite with |max| <= 1e6 (got {})", show(r.max)),
            );
        }
        label.push_str(&format!(" <= {}", r.max));
        let lo_sum: f64 = coef
            .iter()
            .zip(variables)
            .map(|(a, v)| if *a >= 0.0 { a * v.min } else { a * v.max })
            .sum();
        if lo_sum > r.max {
            return c.err(
                    &field,
                    l.span(),
                    format!(
                        "no point of the variables' box satisfies {label} (its smallest value on the box is {lo_sum})"
                    ),
                );
        }
        let at_start: f64 = coef.iter().zip(variables).map(|(a, v)| a * v.start).sum();
        if at_start > r.max + 1e-12 * r.max.abs().max(1.0) {
            return c.err(
                &field,
                l.span(),
                format!("the start violates {label} ({at_start} > {})", r.max),
            );
        }
        linear.push(LinearConstraint {
            coefficients: coef,
            max: r.max,
            label,
        });
    }
    Ok(linear)
}
