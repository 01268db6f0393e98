//! Options of the SCP (trust region, stopping tests, penalty, frozen rule,
//! subproblem solver, gradient sampling), plain data with defaults and a
//! `validate` that checks every field before any work.

use super::error::DesignError;

/// Options of [`optimise`](super::optimise), plain data with defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScpOptions {
    /// Iterations per start.
    pub max_iterations: usize,
    /// Initial trust radius (scaled variables, the box is `[0, 1]ⁿ`).
    pub initial_radius: f64,
    /// The trust region has collapsed below this radius.
    pub min_radius: f64,
    /// First-order test on the step length (scaled).
    pub step_tolerance: f64,
    /// First-order test on the predicted relative gain.
    pub gain_tolerance: f64,
    /// Penalty `ρ` of constraint violation in the merit (relative units).
    pub penalty: f64,
    /// Uniform polar panels of the frozen rule.
    pub panels: usize,
    /// Azimuths of the frozen rule.
    pub azimuth: usize,
    /// clarabel's iteration limit per subproblem.
    pub subproblem_max_iter: u32,
    /// Initial gradient-sampling radius `ε₀` (scaled): the smooth trust
    /// region shrinking below it starts the nonsmooth (bundle) phase.
    pub sampling_radius: f64,
    /// Final sampling radius `ε_min` (scaled): the nonsmooth stop certifies
    /// stationarity at this radius.
    pub min_sampling_radius: f64,
    /// Points sampled in the ε-ball besides the iterate (`m ≥ n + 1`);
    /// 0 means `2n`.
    pub samples: usize,
    /// Tolerance on the nonsmooth stationarity measure `‖d*‖₂` (scaled
    /// variables, relative volume).
    pub stationarity_tolerance: f64,
    /// Relative tolerance of the adaptive volume that a converged stop is
    /// checked against (the frozen rule is refined until it agrees within
    /// the adaptive volume's stated error) and that the result reports.
    pub volume_tolerance: f64,
}

impl Default for ScpOptions {
    fn default() -> Self {
        ScpOptions {
            max_iterations: 40,
            initial_radius: 0.15,
            min_radius: 1e-5,
            step_tolerance: 1e-4,
            gain_tolerance: 1e-7,
            penalty: 10.0,
            panels: 2,
            azimuth: 24,
            subproblem_max_iter: 200,
            sampling_radius: 1e-2,
            min_sampling_radius: 1e-4,
            samples: 0,
            stationarity_tolerance: 2e-3,
            volume_tolerance: 1e-3,
        }
    }
}

impl ScpOptions {
    /// Check every option.
    pub fn validate(&self) -> Result<(), DesignError> {
        let bad = |field: &'static str, message: String| {
            Err(DesignError::InvalidOption { field, message })
        };
        if !(1..=1000).contains(&self.max_iterations) {
            return bad(
                "max_iterations",
                format!("must be in 1..=1000 (got {})", self.max_iterations),
            );
        }
        if !(self.initial_radius > 0.0 && self.initial_radius <= 2.0) {
            return bad(
                "initial_radius",
                format!("must be in (0, 2] (got {})", self.initial_radius),
            );
        }
        if !(self.min_radius > 0.0 && self.min_radius < self.initial_radius) {
            return bad(
                "min_radius",
                format!("must be in (0, initial_radius) (got {})", self.min_radius),
            );
        }
        if !(self.step_tolerance > 0.0 && self.gain_tolerance > 0.0 && self.penalty > 0.0) {
            return bad(
                "step_tolerance",
                "tolerances and penalty must be > 0".into(),
            );
        }
        if self.subproblem_max_iter == 0 {
            return bad("subproblem_max_iter", "must be >= 1".into());
        }
        if !(self.sampling_radius > 0.0 && self.sampling_radius <= 0.5) {
            return bad(
                "sampling_radius",
                format!("must be in (0, 0.5] (got {})", self.sampling_radius),
            );
        }
        if !(self.min_sampling_radius > 0.0 && self.min_sampling_radius <= self.sampling_radius) {
            return bad(
                "min_sampling_radius",
                format!(
                    "must be in (0, sampling_radius] (got {})",
                    self.min_sampling_radius
                ),
            );
        }
        if self.samples > 1000 {
            return bad(
                "samples",
                format!("must be at most 1000 (got {})", self.samples),
            );
        }
        if !(self.stationarity_tolerance > 0.0 && self.stationarity_tolerance.is_finite()) {
            return bad(
                "stationarity_tolerance",
                format!("must be > 0 (got {})", self.stationarity_tolerance),
            );
        }
        if !(self.volume_tolerance >= 1e-6 && self.volume_tolerance < 1.0) {
            return bad(
                "volume_tolerance",
                format!("must be in [1e-6, 1) (got {})", self.volume_tolerance),
            );
        }
        Ok(())
    }
}
