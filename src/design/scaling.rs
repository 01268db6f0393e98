//! The scaled design variables of the SCP: `s = (x − lo)/(hi − lo) ∈ [0, 1]ⁿ`
//! (a leaf type: every part of the optimiser works in `s`, files and reports
//! in `x`).

use super::problem::DesignProblem;

/// The affine map between file values `x` and scaled values `s` of the free
/// variables.
#[derive(Debug, Clone, PartialEq)]
pub struct Scaling {
    lo: Vec<f64>,
    w: Vec<f64>,
}

impl Scaling {
    /// The scaling of `problem`'s variable box.
    pub fn new(problem: &DesignProblem) -> Self {
        Scaling {
            lo: problem.variables.iter().map(|v| v.min).collect(),
            w: problem.variables.iter().map(|v| v.max - v.min).collect(),
        }
    }

    /// Number of variables.
    pub fn len(&self) -> usize {
        self.lo.len()
    }

    /// Whether there are no variables.
    pub fn is_empty(&self) -> bool {
        self.lo.is_empty()
    }

    /// The box widths `hi − lo` (`∂x/∂s`).
    pub fn widths(&self) -> &[f64] {
        &self.w
    }

    /// File values at scaled `s`.
    pub fn unscale(&self, s: &[f64]) -> Vec<f64> {
        s.iter()
            .zip(&self.lo)
            .zip(&self.w)
            .map(|((s, l), w)| l + w * s)
            .collect()
    }

    /// Scaled values of file values `x`.
    pub fn scale(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(&self.lo)
            .zip(&self.w)
            .map(|((x, l), w)| (x - l) / w)
            .collect()
    }

    /// A derivative with respect to `x` as one with respect to `s`.
    pub fn to_scaled_gradient(&self, g: &[f64]) -> Vec<f64> {
        g.iter().zip(&self.w).map(|(g, w)| g * w).collect()
    }
}
