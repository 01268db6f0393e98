//! Named parameters of a kinematic model: their kind, default scale, and a
//! free/fixed selection by name with globs (`leg*.off,b*z`).
//!
//! A selection replaces index masks: identification, observability and
//! tolerance analysis ask for parameters by the names of
//! [`crate::KinematicModel::parameter_names`] (`b1x … p6z, off1 … off6` for
//! the conventional model, `leg<j>.<name>` for the accurate one).

use serde::Serialize;

/// What a parameter measures; decides its unit in files and its default scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ParameterKind {
    /// A length of the geometry (platform unit).
    Length,
    /// An angle (radians in code, degrees in files).
    Angle,
    /// A leg offset, `actual length = reading + off` (platform unit).
    Offset,
}

impl ParameterKind {
    /// The default scale of a parameter of this kind for a platform of
    /// characteristic length `length` (e.g. its mean leg length): lengths
    /// and offsets `1e-3·length`, angles `1e-3` rad (0.057°). Identification
    /// and observability work in parameters divided by their scales, so that
    /// singular values and condition numbers do not depend on the unit; the
    /// scale is the size of a plausible manufacturing error, not a tolerance
    /// (tolerances, when known, replace it).
    pub fn default_scale(self, length: f64) -> f64 {
        match self {
            ParameterKind::Length | ParameterKind::Offset => 1e-3 * length,
            ParameterKind::Angle => 1e-3,
        }
    }
}

/// A bad parameter selection.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SelectionError {
    /// A name or pattern matched no parameter of the model.
    #[error("`{pattern}` matches no parameter of the {model} model (names are {examples})")]
    Unknown {
        pattern: String,
        model: String,
        examples: String,
    },
    /// The selection is empty.
    #[error("the parameter selection is empty")]
    Empty,
}

/// Whether `name` matches the glob `pattern`: `*` any run of characters
/// (also empty), `?` one character, everything else literally.
pub fn glob_match(pattern: &str, name: &str) -> bool {
    let p: Vec<char> = pattern.chars().collect();
    let n: Vec<char> = name.chars().collect();
    // Iterative matcher with one backtrack point (linear in practice).
    let (mut i, mut j) = (0usize, 0usize);
    let (mut star, mut mark) = (None::<usize>, 0usize);
    while j < n.len() {
        if i < p.len() && (p[i] == '?' || p[i] == n[j]) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some(i);
            mark = j;
            i += 1;
        } else if let Some(s) = star {
            i = s + 1;
            mark += 1;
            j = mark;
        } else {
            return false;
        }
    }
    while i < p.len() && p[i] == '*' {
        i += 1;
    }
    i == p.len()
}

/// The indices (ascending, in model order) of the parameters selected by
/// `spec`, a comma-separated list of names and globs; a term starting
/// with `-` removes what it matches (`leg*.*,-leg*.theta0`). Every term must
/// match at least one of `names`.
pub fn select(names: &[String], spec: &str, model: &str) -> Result<Vec<usize>, SelectionError> {
    if spec.len() > 10_000 {
        return Err(SelectionError::Unknown {
            pattern: format!(
                "{}…",
                &spec[..spec.char_indices().nth(40).map_or(0, |c| c.0)]
            ),
            model: model.to_string(),
            examples: "(selection longer than 10000 characters)".into(),
        });
    }
    let mut chosen = vec![false; names.len()];
    for term in spec.split(',').map(str::trim).filter(|t| !t.is_empty()) {
        let (remove, pattern) = match term.strip_prefix('-') {
            Some(p) => (true, p),
            None => (false, term),
        };
        let mut hit = false;
        for (k, n) in names.iter().enumerate() {
            if glob_match(pattern, n) {
                chosen[k] = !remove;
                hit = true;
            }
        }
        if !hit {
            let examples = match names.len() {
                0 => String::from("none"),
                len => format!("{} … {}", names[0], names[len - 1]),
            };
            return Err(SelectionError::Unknown {
                pattern: term.to_string(),
                model: model.to_string(),
                examples,
            });
        }
    }
    let out: Vec<usize> = (0..names.len()).filter(|&k| chosen[k]).collect();
    if out.is_empty() {
        return Err(SelectionError::Empty);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn globs() {
        assert!(glob_match("leg*.off", "leg3.off"));
        assert!(!glob_match("leg*.off", "leg3.offx"));
        assert!(glob_match("b*z", "b6z"));
        assert!(!glob_match("b*z", "p6z"));
        assert!(glob_match("*", ""));
        assert!(glob_match("p?x", "p1x"));
        assert!(!glob_match("p?x", "p12x"));
    }

    #[test]
    fn selections() {
        let names: Vec<String> = ["b1x", "b1z", "p1x", "off1"].map(String::from).to_vec();
        assert_eq!(select(&names, "b*z,off*", "m").unwrap(), vec![1, 3]);
        assert_eq!(select(&names, "*,-p*", "m").unwrap(), vec![0, 1, 3]);
        let e = select(&names, "b1x,q7", "m").unwrap_err().to_string();
        assert!(e.contains("`q7`"), "{e}");
        assert_eq!(
            select(&names, "*,-*", "m").unwrap_err(),
            SelectionError::Empty
        );
    }
}
