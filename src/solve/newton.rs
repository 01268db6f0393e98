//! Allocation-free Newton solver for the square 6×6 forward kinematics system.

use crate::model::{KinematicModel, ModelError};
use crate::pose::Pose;
use nalgebra::Vector6;

/// Outcome of a converged Newton solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOutcome {
    /// The pose found.
    pub pose: Pose,
    /// Newton iterations taken (Jacobian factorisations).
    pub iterations: usize,
    /// `max_i |r_i(pose) − target_i|`.
    pub residual: f64,
}

/// Solve `r(x) = target` for the pose `x` by Newton's method on the base-frame
/// twist (see [`Pose::moved_by`]), with step halving when a full step does not
/// lower `‖r − target‖`. Fixed-size types only: no heap allocation when the
/// model's `readings_and_jacobian` does not allocate.
///
/// Converged when `max_i |r_i − target_i| ≤ tolerance` (absolute, in length
/// units); otherwise [`ModelError::NotConverged`] with the last residual.
pub fn solve<M: KinematicModel + ?Sized>(
    model: &M,
    target: &Vector6<f64>,
    start: Pose,
    max_iterations: usize,
    tolerance: f64,
) -> Result<NewtonOutcome, ModelError> {
    let mut x = start;
    let (r, mut j) = model.readings_and_jacobian(&x)?;
    let mut f = r - target;
    let mut norm = f.norm();
    let mut iterations = 0;
    loop {
        let res = f.amax();
        if res <= tolerance {
            return Ok(NewtonOutcome {
                pose: x,
                iterations,
                residual: res,
            });
        }
        if iterations == max_iterations || !res.is_finite() {
            break;
        }
        iterations += 1;
        let delta = match j.lu().solve(&(-f)) {
            Some(d) if d.iter().all(|v| v.is_finite()) => d,
            _ => {
                return Err(ModelError::Singular {
                    what: "forward kinematics (Newton)",
                    iterations,
                    residual: res,
                })
            }
        };
        let mut alpha = 1.0;
        loop {
            let xn = x.moved_by(&(delta * alpha));
            let (rn, jn) = model.readings_and_jacobian(&xn)?;
            let fnew = rn - target;
            let nn = fnew.norm();
            if nn < norm || alpha < 1.0 / 64.0 {
                x = xn;
                j = jn;
                f = fnew;
                norm = nn;
                break;
            }
            alpha *= 0.5;
        }
    }
    let res = f.amax();
    Err(ModelError::NotConverged {
        what: "forward kinematics (Newton)",
        iterations,
        residual: res,
        tolerance,
    })
}
