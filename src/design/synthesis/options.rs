//! The synthesis's options: plain data with defaults and a validation.

#[allow(unused_imports)]
use super::*;

/// Options of [`synthesise`], plain data with defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SynthesisOptions {
    /// Iteration limit of the convex–concave procedure.
    pub max_iterations: usize,
    /// Stop when the objective changes by less than `tolerance·max(1, |f|)`.
    pub tolerance: f64,
    /// Back-off `δ` of every conic constraint, relative to the start's
    /// `Lmax` (so an absolute length `back_off·Lmax`): clarabel's solutions
    /// are accurate to about 1e-8, so the constraints are tightened by a
    /// little more to make every iterate pass the exact checker.
    pub back_off: f64,
    /// clarabel's iteration limit per subproblem.
    pub subproblem_max_iter: u32,
}

impl Default for SynthesisOptions {
    fn default() -> Self {
        SynthesisOptions {
            max_iterations: 50,
            tolerance: 1e-9,
            back_off: 1e-7,
            subproblem_max_iter: 200,
        }
    }
}

impl SynthesisOptions {
    /// Check every option.
    pub fn validate(&self) -> Result<(), SynthesisError> {
        let bad = |field: &'static str, message: String| {
            Err(SynthesisError::InvalidOption { field, message })
        };
        if !(1..=1000).contains(&self.max_iterations) {
            return bad(
                "max_iterations",
                format!("must be in 1..=1000 (got {})", self.max_iterations),
            );
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0 && self.tolerance <= 1e-2) {
            return bad(
                "tolerance",
                format!("must be in (0, 1e-2] (got {})", self.tolerance),
            );
        }
        if !(self.back_off.is_finite() && self.back_off >= 0.0 && self.back_off <= 1e-3) {
            return bad(
                "back_off",
                format!("must be in [0, 1e-3] (got {})", self.back_off),
            );
        }
        if self.subproblem_max_iter == 0 {
            return bad("subproblem_max_iter", "must be >= 1".into());
        }
        Ok(())
    }
}
