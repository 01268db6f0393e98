//! Prescribed-workspace synthesis (issue 9): the smallest stroke `S` (or
//! base radius `Rb`) whose workspace holds every sampled pose of a task
//! region, by a convex–concave sequence of second-order-cone programs
//! solved by clarabel.
//!
//! # Formulation
//!
//! The joint half-angles, the joint-angle limits, the constant
//! `C = Lmin − S` (eqs. 2.16–2.17: `Lmin = C + S`, `Lmax = C + 2S`) and the
//! socket directions `n_b,i`, `n_p,i` are fixed (the directions are those
//! of the start platform, frozen — with nominal mounting, eq. 2.6, the
//! nominal directions *at the start design*). The free variables `z` are a
//! subset of `(Rb, Rp, S)`. At a sample pose `(R, p)` the leg vector of
//! eq. (2.3) is affine in the radii:
//!
//! ```text
//! l_i = p + Rp·R·u_i − Rb·v_i,    u_i, v_i the unit eq. (2.1) directions.
//! ```
//!
//! so, with a back-off `δ` (a small absolute length, see
//! [`SynthesisOptions::back_off`]) that keeps clarabel's solutions strictly
//! inside:
//!
//! - `‖l_i‖ ≤ C + 2S − δ` (eq. 2.4, upper) is a second-order cone;
//! - `n_b,i·l_i − cos θb_max ‖l_i‖ ≥ δ` (eq. 2.5b/2.6b) is the cone
//!   `‖cos θb_max · l_i‖ ≤ n_b,i·l_i − δ`; the plate joint (eq. 2.5a/2.6a) is
//!   the same with `R·n_p,i` (the project's sign, [`crate::constraints`]).
//!   Both are convex only for limits up to 90° (checked by the problem file);
//! - `‖l_i‖ ≥ C + S + δ` (eq. 2.4, lower) is *not* convex. It is replaced by
//!   its supporting half-space at the current iterate, `û_i·l_i ≥ C + S + δ`
//!   with `û_i = l_i/‖l_i‖` of the iterate. Since `û·l ≤ ‖l‖` for every `l`,
//!   the half-space lies inside the true set: every iterate is feasible, and
//!   the current iterate is feasible for the next subproblem (there
//!   `û·l = ‖l‖`), so the objective never increases (convex–concave
//!   procedure);
//! - the joint gap (`2 Rb min(sin αb, sin(60° − αb)) ≥ gap`, the same on the
//!   plate), the variables' bounds and the linear constraints are linear.
//!
//! The objective is the minimised variable. The iteration stops when the
//! objective changes by less than the tolerance; every subproblem's
//! clarabel status is kept, and anything but `Solved`/`AlmostSolved` is an
//! error ([`SynthesisError::Subproblem`]), never a design.
//!
//! # Start, infeasibility, unboundedness
//!
//! The start design (the problem file's) must hold every task sample. If it
//! does not, the *convex relaxation* (every constraint but `Lmin`, which is
//! the only non-convex one) is solved: if clarabel proves it infeasible, no
//! design in the variables' box reaches the task ([`SynthesisError::Unreachable`],
//! a finding); otherwise the start is at fault and the error names the
//! first failing pose and constraint ([`SynthesisError::BadStart`]). Every
//! variable has finite bounds, so the program itself cannot be unbounded;
//! when the optimum sits on the lower bound of the minimised variable, the
//! task does not determine it, which is reported as [`SynthesisError::Unbounded`].
//!
//! # Checks on the result
//!
//! Interference (eq. 2.7, the leg–leg distance `≥ D`) is not convex and is
//! not in the program: it is checked on the result at every task sample.
//! The result is then checked densely with the project's constraint
//! checker ([`crate::constraints::check`], the one `check` uses) at every
//! task sample and on the finer `[verify]` grid; the status is not `solved`
//! unless both pass.

use super::task::{TaskPose, TaskProblem};
use crate::constraints::{check, ConstraintKind};
use crate::input::FileError;
use crate::platform::{
    Generator, JointSpec, Limits, MountingKind, MountingSpec, Platform, PlatformError,
};
use crate::solve::cone::{self, Cone, ConeError, ConeSettings, ConeStatus, StatusPolicy, Triplets};
use crate::workspace::design::DesignVar;
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::Serialize;

mod driver;
mod options;
mod program;
mod result;
mod verify;
mod work;

pub use driver::Synthesis;
pub use options::SynthesisOptions;
use program::{Frozen, Program, Row};
pub use result::{Binding, SynthesisIteration, SynthesisResult, SynthesisStatus, Verification};
use verify::first_failure;
pub use verify::verify;
pub use work::{check_synthesis_work, synthesis_estimate, MAX_SYNTHESIS_SAMPLE_SOLVES};

/// Errors of the synthesis.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SynthesisError {
    /// A bad problem or platform file.
    #[error(transparent)]
    File(#[from] FileError),
    /// The start design does not hold the task (but some design might):
    /// the message names the first failing pose and constraint.
    #[error(transparent)]
    BadStart(FileError),
    /// The optimum sits on the lower bound of the minimised variable: the
    /// task does not determine it.
    #[error(transparent)]
    Unbounded(FileError),
    /// No design in the variables' box reaches the task: clarabel proved
    /// the convex relaxation (everything but `Lmin`) infeasible.
    #[error("no design in the variables' box holds the task region: {message}")]
    Unreachable {
        /// What was proved, with the relaxation's clarabel status.
        message: String,
    },
    /// clarabel did not solve a subproblem.
    #[error(
        "the convex subproblem at iteration {iteration} was not solved: clarabel status {status}"
    )]
    Subproblem {
        /// Iteration (1-based; 0 = the relaxation).
        iteration: usize,
        /// What clarabel did: a status other than `Solved`/`AlmostSolved`
        /// ([`ConeError::Rejected`], with its iterations and residuals), a
        /// setup error or a non-finite solution; displayed as the status.
        status: ConeError,
    },
    /// An option is out of range.
    #[error("synthesis option `{field}`: {message}")]
    InvalidOption {
        /// The option.
        field: &'static str,
        /// Why.
        message: String,
    },
}

/// Solve a synthesis problem with the file's solver options.
pub fn synthesise(problem: &TaskProblem) -> Result<SynthesisResult, SynthesisError> {
    let opts = SynthesisOptions {
        max_iterations: problem.solver.max_iterations,
        tolerance: problem.solver.tolerance,
        ..Default::default()
    };
    Synthesis::new(problem, opts)?.run()
}
