//! Allocation-free damped Newton solver for square 6×6 systems on a
//! manifold, independent of any model.
//!
//! A problem implements [`SquareSystem`]: the residual `f(x)` and its
//! Jacobian `J = ∂f/∂ξ` with respect to the local coordinates `ξ` of a
//! *retraction* `x ⊕ ξ` (for forward kinematics, `x` is a pose and `ξ` the
//! base-frame twist of [`crate::pose::Pose::moved_by`]). The step solves
//! `J·δ = −f` by LU, and is halved while it does not lower the merit
//! `‖f‖₂` (down to [`NewtonOptions::min_step`], then taken anyway).
//!
//! The numerical outcome is a [`NewtonStatus`] in the result (clarabel
//! style): converged, iteration limit, singular Jacobian, or a non-finite
//! residual. `Err` is only the system's own error (e.g. a pose the model
//! cannot evaluate). A solve never reports convergence with a non-finite
//! point residual: `Converged` means `residual ≤ tolerance` with `residual`
//! finite.
//!
//! Fixed-size nalgebra types only, so the solve does not allocate when the
//! system's evaluation does not.

use nalgebra::{Matrix6, Vector6};

/// A square system `f(x) = 0` of six equations in six local coordinates.
pub trait SquareSystem {
    /// The point type (`Copy`, fixed size: e.g. a pose).
    type Point: Copy;
    /// The system's own evaluation error.
    type Error;

    /// `f(x)` and `J = ∂f/∂ξ` at `ξ = 0` of `x ⊕ ξ`.
    fn residual_and_jacobian(
        &self,
        x: &Self::Point,
    ) -> Result<(Vector6<f64>, Matrix6<f64>), Self::Error>;

    /// The retraction `x ⊕ ξ`.
    fn retract(&self, x: &Self::Point, xi: &Vector6<f64>) -> Self::Point;

    /// Size of a residual compared with the tolerance (default `max_i |f_i|`).
    fn residual_norm(&self, f: &Vector6<f64>) -> f64 {
        f.amax()
    }

    /// Merit a step must lower to be taken whole (default `‖f‖₂`).
    fn merit(&self, f: &Vector6<f64>) -> f64 {
        f.norm()
    }
}

/// Newton settings (plain data with [`Default`] and [`NewtonOptions::validate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOptions {
    /// Iteration limit (Jacobian factorisations).
    pub max_iterations: usize,
    /// Converged when [`SquareSystem::residual_norm`] `≤ tolerance` (absolute).
    pub tolerance: f64,
    /// Smallest step fraction tried by step halving; below it the last
    /// halved step is taken anyway (1/64: six halvings).
    pub min_step: f64,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        NewtonOptions {
            max_iterations: 50,
            tolerance: 1e-12,
            min_step: 1.0 / 64.0,
        }
    }
}

impl NewtonOptions {
    /// Check the settings: a positive finite tolerance, at least one
    /// iteration, a step fraction in (0, 1].
    pub fn validate(&self) -> Result<(), String> {
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(format!(
                "tolerance must be a positive finite number (got {})",
                self.tolerance
            ));
        }
        if self.max_iterations == 0 {
            return Err("max_iterations must be at least 1".into());
        }
        if !(self.min_step > 0.0 && self.min_step <= 1.0) {
            return Err(format!(
                "min_step must be in (0, 1] (got {})",
                self.min_step
            ));
        }
        Ok(())
    }
}

/// What a Newton solve ended with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum NewtonStatus {
    /// `residual ≤ tolerance`, residual finite.
    Converged,
    /// The iteration limit was reached first.
    MaxIterations,
    /// The Jacobian could not be factorised (or gave a non-finite step).
    Singular,
    /// The residual became non-finite (NaN or infinite).
    NonFinite,
}

/// Result of a Newton solve: the last point, its status, iterations and residual.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOutcome<P> {
    /// The last point (the solution when `status` is `Converged`).
    pub point: P,
    /// What happened.
    pub status: NewtonStatus,
    /// Newton iterations taken (Jacobian factorisations).
    pub iterations: usize,
    /// [`SquareSystem::residual_norm`] at `point`.
    pub residual: f64,
}

/// Solve `f(x) = 0` from `start` by damped Newton (see the module docs).
/// The options are assumed valid ([`NewtonOptions::validate`]).
#[inline]
pub fn solve<S: SquareSystem + ?Sized>(
    system: &S,
    start: S::Point,
    options: &NewtonOptions,
) -> Result<NewtonOutcome<S::Point>, S::Error> {
    let mut x = start;
    let (mut f, mut j) = system.residual_and_jacobian(&x)?;
    let mut merit = system.merit(&f);
    let mut iterations = 0;
    let outcome = |point, status, iterations, residual| NewtonOutcome {
        point,
        status,
        iterations,
        residual,
    };
    loop {
        let res = system.residual_norm(&f);
        if !res.is_finite() || !merit.is_finite() {
            return Ok(outcome(x, NewtonStatus::NonFinite, iterations, res));
        }
        if res <= options.tolerance {
            return Ok(outcome(x, NewtonStatus::Converged, iterations, res));
        }
        if iterations >= options.max_iterations {
            return Ok(outcome(x, NewtonStatus::MaxIterations, iterations, res));
        }
        iterations += 1;
        let delta = match j.lu().solve(&(-f)) {
            Some(d) if d.iter().all(|v| v.is_finite()) => d,
            _ => return Ok(outcome(x, NewtonStatus::Singular, iterations, res)),
        };
        let mut alpha = 1.0;
        loop {
            let xn = system.retract(&x, &(delta * alpha));
            let (fnew, jn) = system.residual_and_jacobian(&xn)?;
            let mn = system.merit(&fnew);
            if mn < merit || alpha < options.min_step {
                x = xn;
                j = jn;
                f = fnew;
                merit = mn;
                break;
            }
            alpha *= 0.5;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `f(x) = (x_i² − i)`: roots `√i`, Jacobian `diag(2 x_i)`; the point is
    /// a plain vector and the retraction `x + ξ`.
    struct Squares;
    impl SquareSystem for Squares {
        type Point = Vector6<f64>;
        type Error = ();
        fn residual_and_jacobian(
            &self,
            x: &Vector6<f64>,
        ) -> Result<(Vector6<f64>, Matrix6<f64>), ()> {
            let f = Vector6::from_fn(|i, _| x[i] * x[i] - (i + 1) as f64);
            Ok((f, Matrix6::from_diagonal(&(2.0 * x))))
        }
        fn retract(&self, x: &Vector6<f64>, xi: &Vector6<f64>) -> Vector6<f64> {
            x + xi
        }
    }

    #[test]
    fn converges_quadratically_to_the_roots() {
        let o = solve(&Squares, Vector6::repeat(3.0), &NewtonOptions::default()).unwrap();
        assert_eq!(o.status, NewtonStatus::Converged);
        for i in 0..6 {
            assert!((o.point[i] - ((i + 1) as f64).sqrt()).abs() < 1e-12);
        }
        assert!(o.residual <= 1e-12 && o.iterations < 10, "{o:?}");
    }

    #[test]
    fn statuses_say_what_happened() {
        // A zero start makes the Jacobian singular.
        let o = solve(&Squares, Vector6::zeros(), &NewtonOptions::default()).unwrap();
        assert_eq!(o.status, NewtonStatus::Singular);
        // One iteration is not enough from far away.
        let one = NewtonOptions {
            max_iterations: 1,
            ..Default::default()
        };
        let o = solve(&Squares, Vector6::repeat(100.0), &one).unwrap();
        assert_eq!((o.status, o.iterations), (NewtonStatus::MaxIterations, 1));
        assert!(o.residual > 1.0);
        // A non-finite start is never converged.
        let o = solve(
            &Squares,
            Vector6::repeat(f64::INFINITY),
            &NewtonOptions::default(),
        )
        .unwrap();
        assert_eq!(o.status, NewtonStatus::NonFinite);
        let o = solve(
            &Squares,
            Vector6::repeat(f64::NAN),
            &NewtonOptions::default(),
        )
        .unwrap();
        assert_eq!(o.status, NewtonStatus::NonFinite);
    }

    #[test]
    fn options_are_validated() {
        assert!(NewtonOptions::default().validate().is_ok());
        for o in [
            NewtonOptions {
                tolerance: 0.0,
                ..Default::default()
            },
            NewtonOptions {
                tolerance: f64::NAN,
                ..Default::default()
            },
            NewtonOptions {
                max_iterations: 0,
                ..Default::default()
            },
            NewtonOptions {
                min_step: 0.0,
                ..Default::default()
            },
        ] {
            assert!(o.validate().is_err(), "{o:?}");
        }
    }
}
