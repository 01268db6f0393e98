//! Forward kinematics: the pose from six leg readings, eq. (4.1).
//!
//! The problem is the least-squares problem of eq. (4.1),
//! `min_x Σ_j (d_j − φ_j(x))²`, with `φ_j` the leg readings at pose `x`.
//! It is square (6 readings, 6 pose coordinates), so at a solution the
//! residual is zero. Three solvers are offered:
//!
//! - [`FkMethod::Newton`] (default): allocation-free Newton on the base-frame
//!   twist with the analytic manipulator Jacobian ([`crate::solve::newton`]);
//! - [`FkMethod::GaussNewton`] and [`FkMethod::LevenbergMarquardt`]: the same
//!   problem posed for argmin ([`FkProblem`], operator + Jacobian over the
//!   pose vector `[x, y, z, roll, pitch, yaw]`), solved by argmin's
//!   Gauss–Newton or by [`crate::solve::LevenbergMarquardt`];
//! - [`FkMethod::SeedFiniteDifference`]: the seed's procedure (section
//!   4.1.1, steps 1–7) with the gradient of step 5 by forward differences,
//!   36 leg evaluations an iteration; kept as the baseline.
//!
//! **Assembly mode.** A Stewart platform has up to 40 assembly modes for one
//! set of leg lengths. Every method is local: it returns the mode whose basin
//! of attraction holds the start. From the seed's start (eq. 4.2: unrotated,
//! centre above the base at the mean leg length) this is the upright mode
//! with the plate above the base that the workspace analysis of chapter 2
//! assumes. The round-trip tests show it is the commanded pose for every
//! feasible pose of the standard platform with angles up to ±60° (10,000 and
//! 20,000 random poses). Only close to the rotation singularity of Fichter
//! (roll ±90° about Z, where the manipulator Jacobian is singular and two
//! modes meet) can Newton land on the neighbouring mode: about 1 pose in 400
//! of those drawn with angles up to ±90°, each with roll beyond 80°; the
//! pose it returns still reproduces the readings. From a warm start it is
//! the mode nearest that start, which is what trajectory following needs.
//!
//! Every method checks its answer: a solve whose leg residual exceeds the
//! tolerance is an error ([`ModelError::NotConverged`]) carrying the residual.

use super::error::ModelError;
use crate::pose::{rpy_rate_matrix, Pose};
use crate::solve::newton::{self, NewtonStatus, SquareSystem};
use crate::solve::LevenbergMarquardt;
use argmin::core::{Executor, Jacobian, Operator, State};
use argmin::solver::gaussnewton::GaussNewton;
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};
use serde::Serialize;

/// What forward kinematics needs of a model: the leg readings of eq. (4.1)
/// at a pose, the manipulator Jacobian, and the starts. Every
/// [`KinematicModel`](super::KinematicModel) is one (a blanket
/// implementation forwards to the trait), so forward kinematics does not
/// depend on the whole model trait, whose default `forward` calls it.
pub trait FkModel {
    /// The six leg readings at `pose`
    /// ([`KinematicModel::readings`](super::KinematicModel::readings)).
    fn readings(&self, pose: &Pose) -> Result<Vector6<f64>, ModelError>;

    /// The manipulator Jacobian `∂r/∂(v, ω)` at `pose`.
    fn readings_jacobian(&self, pose: &Pose) -> Result<Matrix6<f64>, ModelError>;

    /// Readings and Jacobian together.
    fn readings_and_jacobian(
        &self,
        pose: &Pose,
    ) -> Result<(Vector6<f64>, Matrix6<f64>), ModelError>;

    /// The seed's start of eq. (4.2).
    fn seed_start(&self, readings: &Vector6<f64>) -> Pose;

    /// The start used when none is given.
    fn default_start(&self, readings: &Vector6<f64>) -> Pose;
}

/// Which forward kinematics solver to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum FkMethod {
    /// Allocation-free Newton with the analytic Jacobian (fast path).
    #[default]
    Newton,
    /// argmin's Gauss–Newton on [`FkProblem`].
    GaussNewton,
    /// [`LevenbergMarquardt`] (an argmin solver) on [`FkProblem`].
    LevenbergMarquardt,
    /// The seed's procedure with a finite-difference gradient (baseline).
    SeedFiniteDifference,
}

/// Forward kinematics settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkOptions {
    /// Solver.
    pub method: FkMethod,
    /// Iteration limit.
    pub max_iterations: usize,
    /// Convergence tolerance on `max_i |d_i − φ_i(x)|`, relative to the mean
    /// actual leg length (so 1e-12 means 6e-12 for legs of length 6).
    pub tolerance: f64,
}

impl Default for FkOptions {
    fn default() -> Self {
        FkOptions {
            method: FkMethod::Newton,
            max_iterations: 50,
            tolerance: 1e-12,
        }
    }
}

/// A converged forward kinematics solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkSolution {
    /// The pose found.
    pub pose: Pose,
    /// Iterations taken.
    pub iterations: usize,
    /// Leg residual `max_i |d_i − φ_i(pose)|` (length units).
    pub residual: f64,
    /// The solver used.
    pub method: FkMethod,
}

/// Solve forward kinematics for `readings`, from `start` or, when `None`,
/// from the model's [`FkModel::default_start`] (the seed's start of
/// eq. (4.2) for the conventional model and for the seed's procedure).
pub fn forward_kinematics<M: FkModel + ?Sized>(
    model: &M,
    readings: &Vector6<f64>,
    start: Option<&Pose>,
    options: &FkOptions,
) -> Result<FkSolution, ModelError> {
    if readings.iter().any(|r| !r.is_finite()) {
        return Err(ModelError::BadInput("leg readings must be finite".into()));
    }
    let start = start.copied().unwrap_or_else(|| match options.method {
        FkMethod::SeedFiniteDifference => model.seed_start(readings),
        _ => model.default_start(readings),
    });
    let scale = model
        .seed_start(readings)
        .position
        .z
        .abs()
        .max(f64::MIN_POSITIVE);
    let tol = options.tolerance * scale;
    if !(tol.is_finite() && tol > 0.0) {
        return Err(ModelError::BadInput(format!(
            "forward kinematics: tolerance {} × leg scale {scale} is not a positive finite number",
            options.tolerance
        )));
    }
    let (pose, iterations) = match options.method {
        FkMethod::Newton => {
            let system = FkSystem {
                model,
                target: *readings,
            };
            let newton_options = newton::NewtonOptions {
                max_iterations: options.max_iterations,
                tolerance: tol,
                ..Default::default()
            };
            let o = newton::solve(&system, start, &newton_options)?;
            let what = "forward kinematics (Newton)";
            match o.status {
                NewtonStatus::Converged => (o.point, o.iterations),
                NewtonStatus::Singular => {
                    return Err(ModelError::Singular {
                        what,
                        iterations: o.iterations,
                        residual: o.residual,
                    })
                }
                NewtonStatus::NonFinite => {
                    return Err(ModelError::Solver(format!(
                        "{what}: the leg residual became non-finite after {} iterations (no pose near the start has these readings)",
                        o.iterations
                    )))
                }
                NewtonStatus::MaxIterations => {
                    return Err(ModelError::NotConverged {
                        what,
                        iterations: o.iterations,
                        residual: o.residual,
                        tolerance: tol,
                    })
                }
            }
        }
        FkMethod::GaussNewton | FkMethod::LevenbergMarquardt => {
            solve_with_argmin(model, readings, &start, options, tol)?
        }
        FkMethod::SeedFiniteDifference => {
            seed_finite_difference(model, readings, &start, options.max_iterations, tol)?
        }
    };
    let residual = (model.readings(&pose)? - readings).amax();
    // Never report convergence with a non-finite state or residual.
    let finite_pose = pose.position.iter().all(|v| v.is_finite())
        && pose.rotation.matrix().iter().all(|v| v.is_finite());
    if !finite_pose || !residual.is_finite() || residual > tol {
        return Err(ModelError::NotConverged {
            what: "forward kinematics",
            iterations,
            residual,
            tolerance: tol,
        });
    }
    Ok(FkSolution {
        pose,
        iterations,
        residual,
        method: options.method,
    })
}

/// Eq. (4.1) as a square system for [`newton::solve`]: `f(x) = φ(x) − d`
/// (readings at pose `x` minus the measured ones), Jacobian the manipulator
/// Jacobian with respect to the base-frame twist, retraction
/// [`Pose::moved_by`].
struct FkSystem<'a, M: ?Sized> {
    model: &'a M,
    target: Vector6<f64>,
}

impl<M: FkModel + ?Sized> SquareSystem for FkSystem<'_, M> {
    type Point = Pose;
    type Error = ModelError;
    #[inline]
    fn residual_and_jacobian(&self, x: &Pose) -> Result<(Vector6<f64>, Matrix6<f64>), ModelError> {
        let (r, j) = self.model.readings_and_jacobian(x)?;
        Ok((r - self.target, j))
    }
    #[inline]
    fn retract(&self, x: &Pose, xi: &Vector6<f64>) -> Pose {
        x.moved_by(xi)
    }
}

/// Eq. (4.1) as an argmin problem over `x = [x, y, z, roll, pitch, yaw]`
/// (radians): residual `r(x) = φ(x) − d` (readings at `x` minus measured)
/// and Jacobian `∂r/∂x = J_m(x)·blockdiag(I, E(roll, pitch))`, where `J_m`
/// is the manipulator Jacobian with respect to the base-frame twist and `E`
/// maps roll/pitch/yaw rates to angular velocity ([`rpy_rate_matrix`]).
pub struct FkProblem<'a, M: ?Sized> {
    /// The model.
    pub model: &'a M,
    /// Measured readings `d`.
    pub readings: Vector6<f64>,
}

impl<M: FkModel + ?Sized> FkProblem<'_, M> {
    fn pose(x: &DVector<f64>) -> Pose {
        Pose::from_rpy(x[0], x[1], x[2], x[3], x[4], x[5])
    }

    /// `∂r/∂x` as a fixed-size matrix.
    pub fn jacobian6(&self, x: &Vector6<f64>) -> Result<Matrix6<f64>, ModelError> {
        let pose = Pose::from_vector(x);
        let jm = self.model.readings_jacobian(&pose)?;
        let e = rpy_rate_matrix(x[3], x[4]);
        let mut t = Matrix6::identity();
        t.fixed_view_mut::<3, 3>(3, 3).copy_from(&e);
        Ok(jm * t)
    }
}

impl<M: FkModel + ?Sized> Operator for FkProblem<'_, M> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, x: &DVector<f64>) -> Result<DVector<f64>, argmin::core::Error> {
        let r = self.model.readings(&Self::pose(x))? - self.readings;
        Ok(DVector::from_column_slice(r.as_slice()))
    }
}

impl<M: FkModel + ?Sized> Jacobian for FkProblem<'_, M> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    /// Fails with [`ModelError::Singular`] where `JᵀJ` has no inverse, the
    /// case in which argmin's Gauss–Newton would fail with its own
    /// (private) error type: the model's error then reaches the caller.
    fn jacobian(&self, x: &DVector<f64>) -> Result<DMatrix<f64>, argmin::core::Error> {
        let j = self.jacobian6(&Vector6::from_column_slice(x.as_slice()))?;
        if (j.transpose() * j).try_inverse().is_none() {
            let r = self.model.readings(&Self::pose(x))? - self.readings;
            return Err(ModelError::Singular {
                what: "forward kinematics (argmin)",
                iterations: 0,
                residual: r.amax(),
            }
            .into());
        }
        Ok(DMatrix::from_column_slice(6, 6, j.as_slice()))
    }
}

/// An argmin error as a model error: the model's own errors (raised in
/// [`FkProblem`], e.g. [`ModelError::Singular`]) come back as they were;
/// anything else is argmin's and becomes [`ModelError::Solver`].
fn from_argmin(e: argmin::core::Error) -> ModelError {
    match e.downcast::<ModelError>() {
        Ok(m) => m,
        Err(e) => ModelError::Solver(format!("argmin: {e}")),
    }
}

fn solve_with_argmin<M: FkModel + ?Sized>(
    model: &M,
    readings: &Vector6<f64>,
    start: &Pose,
    options: &FkOptions,
    tolerance: f64,
) -> Result<(Pose, usize), ModelError> {
    let problem = FkProblem {
        model,
        readings: *readings,
    };
    let x0 = DVector::from_column_slice(start.to_vector().as_slice());
    let iters = options.max_iterations as u64;
    // Both solvers stop when ‖r‖₂ ≤ tolerance (which implies max |r_i| ≤
    // tolerance), so the iteration count is the number of steps needed.
    let (x, n, reason) = if options.method == FkMethod::GaussNewton {
        let solver = GaussNewton::new()
            .with_tolerance(1e-30)
            .map_err(from_argmin)?;
        let res = Executor::new(problem, solver)
            .configure(|s| s.param(x0).max_iters(iters).target_cost(tolerance))
            .ctrlc(false)
            .timer(false)
            .run()
            .map_err(from_argmin)?;
        let st = res.state();
        (
            st.get_best_param().cloned().unwrap_or_default(),
            st.get_iter() as usize,
            st.get_termination_reason().cloned(),
        )
    } else {
        let mut lm = LevenbergMarquardt::default();
        lm.cost_tolerance = tolerance;
        let res = Executor::new(problem, lm)
            .configure(|s| s.param(x0).max_iters(iters))
            .ctrlc(false)
            .timer(false)
            .run()
            .map_err(from_argmin)?;
        let st = res.state();
        (
            st.get_best_param().cloned().unwrap_or_default(),
            st.get_iter() as usize,
            st.get_termination_reason().cloned(),
        )
    };
    if x.len() != 6 || x.iter().any(|v| !v.is_finite()) {
        return Err(ModelError::NotConverged {
            what: "forward kinematics (argmin): no finite solution",
            iterations: n,
            residual: f64::INFINITY,
            tolerance,
        });
    }
    let pose = Pose::from_rpy(x[0], x[1], x[2], x[3], x[4], x[5]);
    if let Some(argmin::core::TerminationReason::SolverExit(why)) = &reason {
        if why.starts_with(crate::solve::lm::STALLED) {
            let residual = (model.readings(&pose)? - readings).amax();
            if residual.is_nan() || residual > tolerance {
                return Err(ModelError::NotConverged {
                    what: "forward kinematics (Levenberg-Marquardt stalled: no damping gave a lower residual)",
                    iterations: n,
                    residual,
                    tolerance,
                });
            }
        }
    }
    Ok((pose, n))
}

/// The seed's procedure, section 4.1.1 steps 1–7: Newton on the pose vector
/// `[x, y, z, roll, pitch, yaw]` with the gradient of eq. (4.3) by forward
/// differences (step 5), six perturbed inverse solutions (36 leg lengths)
/// an iteration.
fn seed_finite_difference<M: FkModel + ?Sized>(
    model: &M,
    readings: &Vector6<f64>,
    start: &Pose,
    max_iterations: usize,
    tolerance: f64,
) -> Result<(Pose, usize), ModelError> {
    let mut x = start.to_vector();
    for k in 0..max_iterations {
        let d = model.readings(&Pose::from_vector(&x))?;
        let f = readings - d;
        let q = f.amax();
        if q <= tolerance {
            return Ok((Pose::from_vector(&x), k));
        }
        let mut grad = Matrix6::zeros();
        for c in 0..6 {
            let h = 1e-7 * x[c].abs().max(1.0);
            let mut xp = x;
            xp[c] += h;
            let dp = model.readings(&Pose::from_vector(&xp))?;
            grad.set_column(c, &((dp - d) / h));
        }
        match grad.lu().solve(&f) {
            Some(dx) => x += dx,
            None => {
                return Err(ModelError::Singular {
                    what: "forward kinematics (seed, finite differences)",
                    iterations: k,
                    residual: q,
                })
            }
        }
    }
    Ok((Pose::from_vector(&x), max_iterations))
}
