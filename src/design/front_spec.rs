//! The `[objective] front` table of the design problem file (issue 18
//! item 5): what is traded against the volume and at which values,
//! validated with its field and line. The front itself is solved by
//! [`super::front`].

use crate::input::{show, FileError, Spans as Ctx};
use crate::workspace::design::DesignVar;
use serde::Deserialize;
use toml::Spanned;

/// At most this many values on a front (each value is a design solve).
pub const MAX_FRONT_POINTS: usize = 16;

/// The quantity traded against the volume.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrontAgainst {
    /// `[constraints] min_inverse_condition` (larger is better).
    MinInverseCondition,
    /// A design variable's upper bound (`S` or `Rb`; smaller is better).
    Variable(DesignVar),
}

impl FrontAgainst {
    /// The name in problem files.
    pub fn name(self) -> &'static str {
        match self {
            FrontAgainst::MinInverseCondition => "min_inverse_condition",
            FrontAgainst::Variable(v) => v.name(),
        }
    }

    /// Whether a larger value of the quantity is better.
    pub fn larger_is_better(self) -> bool {
        matches!(self, FrontAgainst::MinInverseCondition)
    }
}

/// `[objective] front`: what is traded against the volume, at which values
/// (validated, sorted ascending, distinct).
#[derive(Debug, Clone, PartialEq)]
pub struct FrontSpec {
    /// The bound varied.
    pub against: FrontAgainst,
    /// Its values, ascending.
    pub values: Vec<f64>,
}

/// The raw `[objective] front` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFront {
    against: Spanned<String>,
    values: Spanned<Vec<f64>>,
}

/// Validate `[objective] front` (`variables`: the problem's variables with
/// their `(min, max)` bounds): `against` one of `min_inverse_condition`,
/// `S`, `Rb` (a variable must be one of the problem's `[variables]`); 1 to
/// [`MAX_FRONT_POINTS`] finite, distinct values, each in `(0, 1)` for the
/// conditioning bound, in `(min, max]` of the variable otherwise; sorted
/// ascending here.
pub(crate) fn front_spec(
    c: &Ctx,
    raw: &RawFront,
    variables: &[(DesignVar, f64, f64)],
) -> Result<FrontSpec, FileError> {
    let name = raw.against.get_ref().as_str();
    let against = match name {
        "min_inverse_condition" => FrontAgainst::MinInverseCondition,
        "S" | "Rb" => {
            let var = DesignVar::from_name(name).expect("S and Rb are design variables");
            if !variables.iter().any(|v| v.0 == var) {
                return c.err(
                    "objective.front.against",
                    raw.against.span(),
                    format!("`{name}` is not one of the [variables] of this problem"),
                );
            }
            FrontAgainst::Variable(var)
        }
        other => {
            return c.err(
                "objective.front.against",
                raw.against.span(),
                format!("unknown front quantity `{other}` (known: min_inverse_condition, S, Rb)"),
            )
        }
    };
    let vals = raw.values.get_ref();
    let span = raw.values.span();
    if vals.is_empty() || vals.len() > MAX_FRONT_POINTS {
        return c.err(
            "objective.front.values",
            span,
            format!("give 1 to {MAX_FRONT_POINTS} values (got {})", vals.len()),
        );
    }
    for &x in vals {
        let ok = match against {
            FrontAgainst::MinInverseCondition => x.is_finite() && x > 0.0 && x < 1.0,
            FrontAgainst::Variable(var) => {
                let v = variables.iter().find(|v| v.0 == var).expect("checked");
                x.is_finite() && x > v.1 && x <= v.2
            }
        };
        if !ok {
            let range = match against {
                FrontAgainst::MinInverseCondition => "(0, 1)".to_string(),
                FrontAgainst::Variable(var) => {
                    let v = variables.iter().find(|v| v.0 == var).expect("checked");
                    format!(
                        "({}, {}] (the bounds of variables.{})",
                        show(v.1),
                        show(v.2),
                        var.name()
                    )
                }
            };
            return c.err(
                "objective.front.values",
                span,
                format!("each value must be in {range} (got {})", show(x)),
            );
        }
    }
    let mut values = vals.clone();
    values.sort_by(f64::total_cmp);
    if values.windows(2).any(|w| w[0] == w[1]) {
        return c.err(
            "objective.front.values",
            span,
            "the values must be distinct",
        );
    }
    Ok(FrontSpec { against, values })
}
