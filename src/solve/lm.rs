//! Levenberg–Marquardt for argmin least-squares problems.
//!
//! argmin 0.11 has Gauss–Newton but no Levenberg–Marquardt; this is one,
//! written as an argmin [`Solver`] so the executor's iteration limit,
//! timeout and observers apply. Problems implement [`Operator`] (the
//! residual `r(x)`) and [`Jacobian`] (`J = ∂r/∂x`); the step solves
//! `(JᵀJ + λ·D)·δ = −Jᵀr` with `D` the diagonal of `JᵀJ`, floored at
//! `1e-12·max(diag)` so that rank-deficient problems (unobservable
//! parameters) still give a regularised step instead of failing.

use argmin::core::{
    Error, IterState, Jacobian, Operator, Problem, Solver, State, TerminationReason,
    TerminationStatus, KV,
};
use nalgebra::{DMatrix, DVector};

/// The start of the [`TerminationReason::SolverExit`] text with which the
/// solver stops when no damping in [`LevenbergMarquardt::max_damping_tries`]
/// lowers the cost: a *stall*, not a convergence (the point is the best
/// found, the gradient and step tests were not met).
pub const STALLED: &str = "stalled";

/// Levenberg–Marquardt settings (plain data with [`Default`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LevenbergMarquardt {
    /// Initial damping `λ₀`.
    pub lambda_initial: f64,
    /// Factor dividing `λ` after an accepted step.
    pub lambda_decrease: f64,
    /// Factor multiplying `λ` after a rejected step.
    pub lambda_increase: f64,
    /// Stop when `‖r‖ ≤ cost_tolerance`.
    pub cost_tolerance: f64,
    /// Stop when `‖Jᵀr‖∞ ≤ gradient_tolerance`.
    pub gradient_tolerance: f64,
    /// Stop when an accepted step has `‖δ‖ ≤ step_tolerance·(‖x‖ + step_tolerance)`.
    pub step_tolerance: f64,
    /// Damping increases tried in one iteration before the solver stalls.
    pub max_damping_tries: usize,
    /// A statistical stop for least-squares fits: stop when an accepted
    /// step moves every unknown by at most this fraction of its standard
    /// error `σ0·√((JᵀJ)⁻¹)_cc`, `σ0² = ‖r‖²/(rows − unknowns)` (from the
    /// damped normal matrix of the step, whose inverse is the smaller, so
    /// the test is the stricter). Where Gauss–Newton converges only
    /// linearly (a fit whose residual curvature is comparable with `JᵀJ` in
    /// weakly determined directions), the relative-step test spends
    /// iterations moving the answer by far less than its uncertainty.
    /// `None`: off.
    pub significance: Option<f64>,
    lambda: f64,
    stalled: bool,
    significant: bool,
    last_step: f64,
    last_gradient: f64,
}

impl Default for LevenbergMarquardt {
    fn default() -> Self {
        LevenbergMarquardt {
            lambda_initial: 1e-3,
            lambda_decrease: 3.0,
            lambda_increase: 4.0,
            cost_tolerance: 0.0,
            gradient_tolerance: 1e-14,
            step_tolerance: 1e-15,
            max_damping_tries: 30,
            significance: None,
            lambda: f64::NAN,
            stalled: false,
            significant: true,
            last_step: f64::INFINITY,
            last_gradient: f64::INFINITY,
        }
    }
}

type LmState = IterState<DVector<f64>, (), DMatrix<f64>, (), DVector<f64>, f64>;

impl LevenbergMarquardt {
    /// Damping in use (after the last iteration).
    pub fn lambda(&self) -> f64 {
        self.lambda
    }
}

impl<O> Solver<O, LmState> for LevenbergMarquardt
where
    O: Operator<Param = DVector<f64>, Output = DVector<f64>>
        + Jacobian<Param = DVector<f64>, Jacobian = DMatrix<f64>>,
{
    fn name(&self) -> &str {
        "Levenberg-Marquardt"
    }

    fn init(
        &mut self,
        problem: &mut Problem<O>,
        mut state: LmState,
    ) -> Result<(LmState, Option<KV>), Error> {
        let x = state
            .take_param()
            .ok_or_else(|| Error::msg("Levenberg-Marquardt needs an initial parameter vector"))?;
        let r = problem.apply(&x)?;
        let cost = r.norm();
        self.lambda = self.lambda_initial;
        self.last_step = f64::INFINITY;
        self.last_gradient = f64::INFINITY;
        self.stalled = false;
        self.significant = true;
        if !cost.is_finite() {
            return Err(Error::msg(format!(
                "Levenberg-Marquardt: the residual at the start is not finite ({cost})"
            )));
        }
        Ok((state.param(x).residuals(r).cost(cost), None))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        mut state: LmState,
    ) -> Result<(LmState, Option<KV>), Error> {
        let x = state
            .take_param()
            .ok_or_else(|| Error::msg("param not set"))?;
        let r = state
            .take_residuals()
            .ok_or_else(|| Error::msg("residuals not set"))?;
        let cost = r.norm();
        let j = problem.jacobian(&x)?;
        let a = j.transpose() * &j;
        let g = j.transpose() * &r;
        self.last_gradient = g.amax();
        let dmax = a.diagonal().max().max(f64::MIN_POSITIVE);
        let mut accepted = None;
        // Try increasing damping until a step lowers the cost (bounded).
        for _ in 0..self.max_damping_tries {
            let mut m = a.clone();
            for k in 0..m.nrows() {
                m[(k, k)] += self.lambda * a[(k, k)].max(1e-12 * dmax);
            }
            let (step, chol) = match m.cholesky() {
                Some(c) => (-c.solve(&g), c),
                None => {
                    self.lambda *= self.lambda_increase;
                    continue;
                }
            };
            let xn = &x + &step;
            let rn = problem.apply(&xn)?;
            let cn = rn.norm();
            if cn.is_finite() && cn < cost {
                self.lambda = (self.lambda / self.lambda_decrease).max(1e-15);
                self.last_step = step.norm();
                if let Some(t) = self.significance {
                    self.significant = significant(&step, &chol, cn, j.nrows(), t);
                }
                accepted = Some((xn, rn, cn));
                break;
            }
            if step.norm() <= self.step_tolerance * (x.norm() + self.step_tolerance) {
                // The damped step is below the step tolerance and still does
                // not lower the cost: no progress is possible (a stall).
                break;
            }
            self.lambda *= self.lambda_increase;
        }
        match accepted {
            Some((xn, rn, cn)) => Ok((state.param(xn).residuals(rn).cost(cn).jacobian(j), None)),
            None => {
                self.stalled = true;
                Ok((state.param(x).residuals(r).cost(cost).jacobian(j), None))
            }
        }
    }

    fn terminate(&mut self, state: &LmState) -> TerminationStatus {
        if state.get_cost() <= self.cost_tolerance {
            return TerminationStatus::Terminated(TerminationReason::TargetCostReached);
        }
        if self.stalled {
            return TerminationStatus::Terminated(TerminationReason::SolverExit(format!(
                "{STALLED}: no damping up to λ = {:.1e} lowered the cost {:.3e}",
                self.lambda,
                state.get_cost()
            )));
        }
        if self.last_gradient <= self.gradient_tolerance || !self.significant {
            return TerminationStatus::Terminated(TerminationReason::SolverConverged);
        }
        let xn = state.get_param().map(|p| p.norm()).unwrap_or(0.0);
        if self.last_step <= self.step_tolerance * (xn + self.step_tolerance) {
            return TerminationStatus::Terminated(TerminationReason::SolverConverged);
        }
        TerminationStatus::NotTerminated
    }
}

/// Whether `step` moves some unknown by more than `fraction` of its
/// standard error `σ0·√(M⁻¹)_cc` (`M = L·Lᵀ` the damped normal matrix,
/// `σ0 = cost/√(rows − unknowns)`); `true` (keep iterating) when there is
/// no redundancy to estimate `σ0` from.
fn significant(
    step: &DVector<f64>,
    chol: &nalgebra::Cholesky<f64, nalgebra::Dyn>,
    cost: f64,
    rows: usize,
    fraction: f64,
) -> bool {
    let p = step.len();
    if rows <= p {
        return true;
    }
    let sigma0 = cost / ((rows - p) as f64).sqrt();
    let var = inverse_diagonal(chol.l_dirty());
    (0..p).any(|c| step[c].abs() > fraction * sigma0 * var[c].max(0.0).sqrt())
}

/// `diag(M⁻¹)` of `M = L·Lᵀ` from the lower triangle of `l`: `M⁻¹ =
/// L⁻ᵀL⁻¹`, so `(M⁻¹)_cc` is the squared norm of column `c` of `L⁻¹`
/// ([`lower_triangular_inverse`]: `p³/6` multiply-adds, where the inverse
/// of `M` by two triangular solves with `p` right-hand sides costs `p³`;
/// issue 16 item 7: that inverse was a fifth of an iteration on Case 2).
pub(crate) fn inverse_diagonal(l: &DMatrix<f64>) -> Vec<f64> {
    let inv = lower_triangular_inverse(l);
    inv.column_iter().map(|c| c.norm_squared()).collect()
}

/// `L⁻¹` of the lower triangle of `l` (its upper triangle is ignored; the
/// result's is zero): column `c` solves `L x = e_c` from row `c` down (`x`
/// vanishes above `c`), by columns of `L` (contiguous in column-major
/// storage). No test for a zero diagonal: a Cholesky factor has none.
pub(crate) fn lower_triangular_inverse(l: &DMatrix<f64>) -> DMatrix<f64> {
    let p = l.nrows();
    let a = l.as_slice();
    let mut out = DMatrix::zeros(p, p);
    for (c, mut x) in out.column_iter_mut().enumerate() {
        x[c] = 1.0;
        for k in c..p {
            let col = &a[k * p..(k + 1) * p];
            let xk = x[k] / col[k];
            x[k] = xk;
            for r in k + 1..p {
                x[r] -= col[r] * xk;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use argmin::core::Executor;

    /// Rosenbrock as residuals: r = (10(y − x²), 1 − x), minimum at (1, 1).
    struct Rosen;
    impl Operator for Rosen {
        type Param = DVector<f64>;
        type Output = DVector<f64>;
        fn apply(&self, p: &DVector<f64>) -> Result<DVector<f64>, Error> {
            Ok(DVector::from_vec(vec![
                10.0 * (p[1] - p[0] * p[0]),
                1.0 - p[0],
            ]))
        }
    }
    impl Jacobian for Rosen {
        type Param = DVector<f64>;
        type Jacobian = DMatrix<f64>;
        fn jacobian(&self, p: &DVector<f64>) -> Result<DMatrix<f64>, Error> {
            Ok(DMatrix::from_row_slice(
                2,
                2,
                &[-20.0 * p[0], 10.0, -1.0, 0.0],
            ))
        }
    }

    #[test]
    fn solves_rosenbrock_from_far_start() {
        let res = Executor::new(Rosen, LevenbergMarquardt::default())
            .configure(|s| s.param(DVector::from_vec(vec![-1.2, 1.0])).max_iters(200))
            .run()
            .unwrap();
        let x = res.state().get_best_param().unwrap();
        assert!(
            (x[0] - 1.0).abs() < 1e-10 && (x[1] - 1.0).abs() < 1e-10,
            "{x}"
        );
    }

    /// A rank-deficient linear problem: r = A x − b with a repeated column.
    struct Deficient;
    impl Operator for Deficient {
        type Param = DVector<f64>;
        type Output = DVector<f64>;
        fn apply(&self, p: &DVector<f64>) -> Result<DVector<f64>, Error> {
            Ok(DVector::from_vec(vec![
                p[0] + p[1] - 2.0,
                2.0 * p[0] + 2.0 * p[1] - 4.0,
                p[2] - 1.0,
            ]))
        }
    }
    impl Jacobian for Deficient {
        type Param = DVector<f64>;
        type Jacobian = DMatrix<f64>;
        fn jacobian(&self, _: &DVector<f64>) -> Result<DMatrix<f64>, Error> {
            Ok(DMatrix::from_row_slice(
                3,
                3,
                &[1.0, 1.0, 0.0, 2.0, 2.0, 0.0, 0.0, 0.0, 1.0],
            ))
        }
    }

    /// `r(x) = (x² + 1)`: the cost has its minimum 1 at 0, where the
    /// gradient vanishes; a Jacobian with the wrong sign makes every step
    /// go uphill, so no damping helps: the solver must say "stalled".
    struct Uphill;
    impl Operator for Uphill {
        type Param = DVector<f64>;
        type Output = DVector<f64>;
        fn apply(&self, p: &DVector<f64>) -> Result<DVector<f64>, Error> {
            Ok(DVector::from_vec(vec![p[0] * p[0] + 1.0]))
        }
    }
    impl Jacobian for Uphill {
        type Param = DVector<f64>;
        type Jacobian = DMatrix<f64>;
        fn jacobian(&self, p: &DVector<f64>) -> Result<DMatrix<f64>, Error> {
            Ok(DMatrix::from_row_slice(1, 1, &[-2.0 * p[0]]))
        }
    }

    #[test]
    fn a_stall_is_reported_as_a_stall() {
        let res = Executor::new(Uphill, LevenbergMarquardt::default())
            .configure(|s| s.param(DVector::from_vec(vec![1.0])).max_iters(50))
            .run()
            .unwrap();
        let st = res.state();
        match st.get_termination_reason() {
            Some(TerminationReason::SolverExit(s)) => assert!(s.starts_with(STALLED), "{s}"),
            other => panic!("expected a stall, got {other:?}"),
        }
        assert!(st.get_iter() <= 2, "{}", st.get_iter());
        assert!((st.get_best_cost() - 2.0).abs() < 1e-12);
    }

    /// `diag(M⁻¹)` from the Cholesky factor against nalgebra's inverse.
    #[test]
    fn inverse_diagonal_matches_the_inverse() {
        let p = 9;
        let a = DMatrix::from_fn(14, p, |r, c| {
            ((r * 7 + c * 3) as f64 * 0.37).sin() + (r == c) as u8 as f64
        });
        let m = a.transpose() * &a;
        let chol = m.clone().cholesky().unwrap();
        let inv = m.try_inverse().unwrap();
        let d = inverse_diagonal(chol.l_dirty());
        for c in 0..p {
            assert!(
                (d[c] - inv[(c, c)]).abs() <= 1e-12 * inv[(c, c)].abs(),
                "{c}: {} {}",
                d[c],
                inv[(c, c)]
            );
        }
        // And L⁻¹ is the inverse of L.
        let l = chol.l();
        let li = lower_triangular_inverse(chol.l_dirty());
        let e = (&l * &li - DMatrix::<f64>::identity(p, p)).amax();
        assert!(e < 1e-12, "{e}");
        assert!((0..p).all(|c| (0..c).all(|r| li[(r, c)] == 0.0)));
    }

    #[test]
    fn rank_deficient_problem_reaches_zero_residual() {
        let res = Executor::new(Deficient, LevenbergMarquardt::default())
            .configure(|s| s.param(DVector::zeros(3)).max_iters(100))
            .run()
            .unwrap();
        assert!(res.state().get_best_cost() < 1e-10);
        let x = res.state().get_best_param().unwrap();
        assert!((x[0] + x[1] - 2.0).abs() < 1e-10 && (x[2] - 1.0).abs() < 1e-10);
    }
}
