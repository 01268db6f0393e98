//! Gauss–Newton with a truncated-SVD step, as an argmin [`Solver`]: the
//! regularised solution of a rank-deficient identification.
//!
//! Each step is `δ = −V_k·S_k⁻¹·U_kᵀ·r` over the singular values
//! `σ_i > tolerance·σ_1` of `J`, i.e. the minimum-norm Gauss–Newton step in
//! the determined subspace; the undetermined directions keep their start
//! values (nominal or `--params`). argmin's `GaussNewton` inverts `JᵀJ`
//! and fails on such problems, and Levenberg–Marquardt moves the
//! undetermined directions by its damping, which TSVD does not.

use argmin::core::{
    Error, IterState, Jacobian, Operator, Problem, Solver, State, TerminationReason,
    TerminationStatus, KV,
};
use nalgebra::{DMatrix, DVector};

/// Settings (plain data with [`Default`]).
#[derive(Debug, Clone, PartialEq)]
pub struct TruncatedGaussNewton {
    /// Relative singular value threshold.
    pub tolerance: f64,
    /// Stop when `‖δ‖ ≤ step_tolerance·(1 + ‖x‖)`.
    pub step_tolerance: f64,
    last_step: f64,
}

impl Default for TruncatedGaussNewton {
    fn default() -> Self {
        TruncatedGaussNewton {
            tolerance: 1e-9,
            step_tolerance: 1e-13,
            last_step: f64::INFINITY,
        }
    }
}

impl TruncatedGaussNewton {
    /// With relative threshold `tolerance`.
    pub fn new(tolerance: f64) -> Self {
        TruncatedGaussNewton {
            tolerance,
            ..Default::default()
        }
    }
}

/// The truncated pseudo-inverse step `−J⁺_k·r`.
pub fn truncated_step(j: &DMatrix<f64>, r: &DVector<f64>, tolerance: f64) -> Option<DVector<f64>> {
    let svd = j.clone().svd(true, true);
    let (u, vt) = (svd.u.as_ref()?, svd.v_t.as_ref()?);
    let smax = svd.singular_values.max();
    let mut step = DVector::zeros(j.ncols());
    for (i, &s) in svd.singular_values.iter().enumerate() {
        if s > tolerance * smax && s > 0.0 {
            let c = u.column(i).dot(r) / s;
            step -= vt.row(i).transpose() * c;
        }
    }
    Some(step)
}

type TState = IterState<DVector<f64>, (), DMatrix<f64>, (), DVector<f64>, f64>;

impl<O> Solver<O, TState> for TruncatedGaussNewton
where
    O: Operator<Param = DVector<f64>, Output = DVector<f64>>
        + Jacobian<Param = DVector<f64>, Jacobian = DMatrix<f64>>,
{
    fn name(&self) -> &str {
        "Gauss-Newton (truncated SVD)"
    }

    fn init(
        &mut self,
        problem: &mut Problem<O>,
        mut state: TState,
    ) -> Result<(TState, Option<KV>), Error> {
        let x = state
            .take_param()
            .ok_or_else(|| Error::msg("no initial parameter vector"))?;
        let r = problem.apply(&x)?;
        let c = r.norm();
        self.last_step = f64::INFINITY;
        Ok((state.param(x).residuals(r).cost(c), None))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        mut state: TState,
    ) -> Result<(TState, Option<KV>), Error> {
        let x = state
            .take_param()
            .ok_or_else(|| Error::msg("param not set"))?;
        let r = state
            .take_residuals()
            .ok_or_else(|| Error::msg("residuals not set"))?;
        let j = problem.jacobian(&x)?;
        let step =
            truncated_step(&j, &r, self.tolerance).ok_or_else(|| Error::msg("SVD failed"))?;
        self.last_step = step.norm();
        let xn = &x + &step;
        let rn = problem.apply(&xn)?;
        let c = rn.norm();
        Ok((state.param(xn).residuals(rn).cost(c), None))
    }

    fn terminate(&mut self, state: &TState) -> TerminationStatus {
        let xn = state.get_param().map(|p| p.norm()).unwrap_or(0.0);
        if self.last_step <= self.step_tolerance * (1.0 + xn) {
            return TerminationStatus::Terminated(TerminationReason::SolverConverged);
        }
        TerminationStatus::NotTerminated
    }
}
