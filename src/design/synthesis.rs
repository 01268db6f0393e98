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
        /// clarabel's status.
        status: String,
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

/// Overall status of a synthesis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SynthesisStatus {
    /// Converged, and the result passes the dense verification with no
    /// interference at the task samples.
    Solved,
    /// The iteration limit was reached (the result is feasible at every
    /// sample but the objective was still moving).
    NotConverged,
    /// Some pose of the task samples or of the finer grid fails a leg or
    /// joint constraint (the task is under-sampled there).
    VerificationFailed,
    /// Legs interfere (eq. 2.7) at some task sample.
    Interference,
}

impl SynthesisStatus {
    /// The name used in JSON and reports.
    pub fn as_str(self) -> &'static str {
        match self {
            SynthesisStatus::Solved => "solved",
            SynthesisStatus::NotConverged => "not_converged",
            SynthesisStatus::VerificationFailed => "verification_failed",
            SynthesisStatus::Interference => "interference",
        }
    }
}

/// One convex–concave iteration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SynthesisIteration {
    /// Iteration number (1-based).
    pub iteration: usize,
    /// Objective (the minimised variable) after this iteration.
    pub objective: f64,
    /// The free variables after this iteration.
    pub values: Vec<f64>,
    /// clarabel's status of this iteration's subproblem.
    pub clarabel_status: ConeStatus,
    /// clarabel's iterations.
    pub clarabel_iterations: u32,
    /// Smallest relative margin of a leg or joint constraint over the task
    /// samples, by the project's checker (≥ 0: the iterate is feasible).
    pub min_relative_margin: f64,
    /// Whether every task sample holds every leg and joint constraint.
    pub feasible: bool,
}

/// A constraint with a non-zero multiplier at the optimum.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Binding {
    /// What binds (`leg_max[3]`, `S >= 0.5`, `joint_gap (base)`, …).
    pub name: String,
    /// The task sample (0-based index into the task's poses), if any.
    pub pose: Option<usize>,
    /// The sample, described.
    pub at: Option<String>,
    /// Decrease of the objective per unit relaxation (see `unit`).
    pub multiplier: f64,
    /// What the multiplier is per (`S per unit of Lmax`, …).
    pub unit: String,
}

/// The dense check of a design on a set of poses.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verification {
    /// Poses checked.
    pub poses: usize,
    /// Poses failing a leg or joint constraint.
    pub failing: usize,
    /// Smallest relative margin of a leg or joint constraint.
    pub min_relative_margin: f64,
    /// Where that margin is, and which constraint.
    pub worst: String,
    /// Poses where legs interfere (eq. 2.7; 0 when `D = 0`).
    pub interference_failing: usize,
    /// Smallest relative interference margin (`None` when `D = 0`).
    pub min_interference_margin: Option<f64>,
}

impl Verification {
    /// Whether every pose holds every leg and joint constraint.
    pub fn passed(&self) -> bool {
        self.failing == 0
    }
}

/// The result of [`synthesise`].
#[derive(Debug, Clone, Serialize)]
pub struct SynthesisResult {
    /// Overall status.
    pub status: SynthesisStatus,
    /// Whether the objective change fell below the tolerance.
    pub converged: bool,
    /// The minimised variable's name.
    pub minimised: &'static str,
    /// The optimum objective.
    pub objective: f64,
    /// The start objective.
    pub start_objective: f64,
    /// Names of the free variables.
    pub names: Vec<&'static str>,
    /// Their values at the optimum.
    pub values: Vec<f64>,
    /// Their start values.
    pub start_values: Vec<f64>,
    /// Iterations.
    pub iterations: usize,
    /// Whether every iterate held every task sample (convex–concave property).
    pub all_iterates_feasible: bool,
    /// Subproblems clarabel solved only to `AlmostSolved`.
    pub almost_solved: usize,
    /// History.
    pub history: Vec<SynthesisIteration>,
    /// Constraints with a non-zero multiplier in the last subproblem,
    /// largest first.
    pub binding: Vec<Binding>,
    /// The check at the task samples.
    pub task_check: Verification,
    /// The check on the finer grid.
    pub verify_check: Verification,
    /// The result platform.
    #[serde(skip)]
    pub platform: Platform,
    /// The start platform (frozen directions).
    #[serde(skip)]
    pub start_platform: Platform,
}

/// Which row of the program a constraint is.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Row {
    LegMin(usize, usize),
    LegMax(usize, usize),
    BaseJoint(usize, usize),
    PlateJoint(usize, usize),
    GapBase,
    GapPlate,
    Lower(usize),
    Upper(usize),
    Linear(usize),
}

/// The fixed data of a synthesis, taken once from the start platform (the
/// only contact with [`Platform`]'s data).
#[derive(Debug, Clone)]
struct Frozen {
    name: String,
    units: crate::units::Unit,
    alpha_b: f64,
    alpha_p: f64,
    limits: Limits,
    constant: f64,
    normal: bool,
    nb: [Vector3<f64>; 6],
    np: [Vector3<f64>; 6],
    u: [Vector3<f64>; 6],
    v: [Vector3<f64>; 6],
}

impl Frozen {
    fn new(p: &Platform) -> Result<Self, SynthesisError> {
        let g = p.generator().ok_or_else(|| {
            SynthesisError::File(
                PlatformError::invalid("geometry", "a synthesis needs an eq. (2.1) platform")
                    .into(),
            )
        })?;
        let dir = |a: f64| Vector3::new(a.cos(), a.sin(), 0.0);
        Ok(Frozen {
            name: p.name().to_string(),
            units: p.units(),
            alpha_b: g.alpha_b,
            alpha_p: g.alpha_p,
            limits: p.limits(),
            constant: 2.0 * p.limits().l_min - p.limits().l_max,
            normal: p.mounting() == MountingKind::Normal,
            nb: *p.base_directions(),
            np: *p.plate_directions(),
            u: Generator::joint_angles(g.alpha_p).map(dir),
            v: Generator::joint_angles(g.alpha_b).map(dir),
        })
    }
}

/// The synthesis of one problem: fixed data, the variables' map, the poses.
pub struct Synthesis<'a> {
    problem: &'a TaskProblem,
    opts: SynthesisOptions,
    frozen: Frozen,
    /// Slots of Rb, Rp, S among the free variables.
    slot: [Option<usize>; 3],
    /// Values of Rb, Rp, S at the start (the fixed ones stay there).
    fixed: [f64; 3],
    poses: Vec<TaskPose>,
    delta: f64,
}

struct Solved {
    z: Vec<f64>,
    status: ConeStatus,
    iterations: u32,
    duals: Vec<(Row, f64)>,
}

/// Rows `s = b − A z` of the program: a nonnegative block, then 4-row
/// second-order cones.
#[derive(Default)]
struct Program {
    nonneg: Vec<(Coeffs, f64, Row)>,
    soc: Vec<([Coeffs; 4], [f64; 4], Row)>,
}

/// Sparse coefficients `(column, value)` of one row of `A`.
type Coeffs = Vec<(usize, f64)>;

impl<'a> Synthesis<'a> {
    /// The synthesis of `problem`.
    pub fn new(problem: &'a TaskProblem, opts: SynthesisOptions) -> Result<Self, SynthesisError> {
        opts.validate()?;
        let frozen = Frozen::new(&problem.platform)?;
        let slot_of = |v: DesignVar| problem.variables.iter().position(|s| s.var == v);
        let slot = [
            slot_of(DesignVar::Rb),
            slot_of(DesignVar::Rp),
            slot_of(DesignVar::Stroke),
        ];
        let fixed = [
            problem.start.get(DesignVar::Rb),
            problem.start.get(DesignVar::Rp),
            problem.start.get(DesignVar::Stroke),
        ];
        let delta = opts.back_off * frozen.limits.l_max;
        Ok(Synthesis {
            problem,
            opts,
            frozen,
            slot,
            fixed,
            poses: problem.task.poses(),
            delta,
        })
    }

    /// The task samples.
    pub fn poses(&self) -> &[TaskPose] {
        &self.poses
    }

    /// `(Rb, Rp, S)` of free values `z`.
    fn rrs(&self, z: &[f64]) -> [f64; 3] {
        std::array::from_fn(|k| self.slot[k].map_or(self.fixed[k], |j| z[j]))
    }

    /// The platform of free values `z`: eq. (2.1) joints with the fixed
    /// angles, `Lmin = C + S`, `Lmax = C + 2S`, the frozen socket directions.
    pub fn platform(&self, z: &[f64]) -> Result<Platform, SynthesisError> {
        let [rb, rp, s] = self.rrs(z);
        let f = &self.frozen;
        let limits = Limits {
            l_min: f.constant + s,
            l_max: f.constant + 2.0 * s,
            ..f.limits
        };
        let mounting = if f.normal {
            MountingSpec::Normal
        } else {
            MountingSpec::Explicit(f.nb, f.np)
        };
        Ok(Platform::new(
            f.name.clone(),
            f.units,
            JointSpec::Generated(Generator {
                rb,
                rp,
                alpha_b: f.alpha_b,
                alpha_p: f.alpha_p,
            }),
            limits,
            mounting,
        )
        .map_err(FileError::from)?)
    }

    /// Leg `i` at pose `k` as `c0 + Σ_j z_j g_j` (eq. 2.3 with eq. 2.1).
    fn affine(&self, k: usize, i: usize) -> (Vector3<f64>, [Vector3<f64>; 3]) {
        let pose = &self.poses[k].pose;
        let ru = pose.rotation * self.frozen.u[i];
        let v = self.frozen.v[i];
        let mut c0 = pose.position;
        let mut g = [Vector3::zeros(); 3];
        for (slot, col, fixed) in [
            (self.slot[0], -v, self.fixed[0]),
            (self.slot[1], ru, self.fixed[1]),
        ] {
            match slot {
                Some(j) => g[j] = col,
                None => c0 += col * fixed,
            }
        }
        (c0, g)
    }

    fn n(&self) -> usize {
        self.problem.variables.len()
    }

    /// The program at linearisation directions `uhat` (`None`: the convex
    /// relaxation without `Lmin`).
    fn program(&self, uhat: Option<&[[Vector3<f64>; 6]]>) -> Program {
        let n = self.n();
        let f = &self.frozen;
        let c = f.constant;
        let d = self.delta;
        let (cb, cp) = (f.limits.theta_b_max.cos(), f.limits.theta_p_max.cos());
        let mut p = Program::default();
        let lin = |g: &[Vector3<f64>; 3], w: &Vector3<f64>, s: f64| -> Vec<(usize, f64)> {
            (0..n)
                .map(|j| (j, -s * w.dot(&g[j])))
                .filter(|x| x.1 != 0.0)
                .collect()
        };
        let comp = |g: &[Vector3<f64>; 3], a: usize, s: f64| -> Vec<(usize, f64)> {
            (0..n)
                .map(|j| (j, -s * g[j][a]))
                .filter(|x| x.1 != 0.0)
                .collect()
        };
        let s_slot = self.slot[2];
        for k in 0..self.poses.len() {
            let r = self.poses[k].pose.rotation;
            for i in 0..6 {
                let (c0, g) = self.affine(k, i);
                if let Some(uh) = uhat {
                    let u = uh[k][i];
                    let mut a = lin(&g, &u, 1.0);
                    let mut b = u.dot(&c0) - c - d;
                    match s_slot {
                        Some(js) => a.push((js, 1.0)),
                        None => b -= self.fixed[2],
                    }
                    p.nonneg.push((a, b, Row::LegMin(k, i)));
                }
                // ‖l‖ ≤ C + 2S − δ
                let (a0, b0) = match s_slot {
                    Some(js) => (vec![(js, -2.0)], c - d),
                    None => (vec![], c + 2.0 * self.fixed[2] - d),
                };
                p.soc.push((
                    [a0, comp(&g, 0, 1.0), comp(&g, 1, 1.0), comp(&g, 2, 1.0)],
                    [b0, c0.x, c0.y, c0.z],
                    Row::LegMax(k, i),
                ));
                for (w, cs, row) in [
                    (f.nb[i], cb, Row::BaseJoint(k, i)),
                    (r * f.np[i], cp, Row::PlateJoint(k, i)),
                ] {
                    p.soc.push((
                        [
                            lin(&g, &w, 1.0),
                            comp(&g, 0, cs),
                            comp(&g, 1, cs),
                            comp(&g, 2, cs),
                        ],
                        [w.dot(&c0) - d, cs * c0.x, cs * c0.y, cs * c0.z],
                        row,
                    ));
                }
            }
        }
        if let Some(gap) = self.problem.joint_gap {
            for (slot, alpha, row) in [
                (self.slot[0], f.alpha_b, Row::GapBase),
                (self.slot[1], f.alpha_p, Row::GapPlate),
            ] {
                if let Some(j) = slot {
                    let kf = 2.0 * alpha.sin().min((std::f64::consts::FRAC_PI_3 - alpha).sin());
                    p.nonneg.push((vec![(j, -kf)], -gap, row));
                }
            }
        }
        for (j, v) in self.problem.variables.iter().enumerate() {
            p.nonneg.push((vec![(j, -1.0)], -v.min, Row::Lower(j)));
            p.nonneg.push((vec![(j, 1.0)], v.max, Row::Upper(j)));
        }
        for (m, l) in self.problem.linear.iter().enumerate() {
            let a = l
                .coefficients
                .iter()
                .enumerate()
                .filter(|x| *x.1 != 0.0)
                .map(|(j, &x)| (j, x))
                .collect();
            p.nonneg.push((a, l.max, Row::Linear(m)));
        }
        p
    }

    /// Solve `p` with clarabel. The status is returned, not judged: the
    /// caller applies its policy (the relaxation looks for infeasibility,
    /// the iterations accept `Solved` and `AlmostSolved`); an accepted
    /// status with a non-finite solution is an error here.
    fn solve(&self, p: &Program, iteration: usize) -> Result<Solved, SynthesisError> {
        let n = self.n();
        let mut am = Triplets::new(0, n);
        let mut b = Vec::new();
        let mut push = |coeffs: &[(usize, f64)], rhs: f64, b: &mut Vec<f64>| {
            let r = b.len();
            for &(j, x) in coeffs {
                am.push(r, j, x);
            }
            b.push(rhs);
        };
        for (a, rhs, _) in &p.nonneg {
            push(a, *rhs, &mut b);
        }
        for (rows, rhs, _) in &p.soc {
            for t in 0..4 {
                push(&rows[t], rhs[t], &mut b);
            }
        }
        am.set_rows(b.len());
        let mut q = vec![0.0; n];
        q[self.problem.objective_index()] = 1.0;
        let mut cones = vec![Cone::NonnegativeConeT(p.nonneg.len())];
        cones.extend(std::iter::repeat_n(Cone::SecondOrderConeT(4), p.soc.len()));
        let fail = |e: ConeError| SynthesisError::Subproblem {
            iteration,
            status: e.to_string(),
        };
        let sol = cone::solve(
            &Triplets::new(n, n).upper_triangle().map_err(fail)?,
            &q,
            &am.to_csc().map_err(fail)?,
            &b,
            &cones,
            &ConeSettings::with_max_iter(self.opts.subproblem_max_iter),
        )
        .map_err(fail)?;
        let status = sol.status;
        if let Err(e @ ConeError::NonFinite) = sol.accept(StatusPolicy::AcceptAlmostSolved) {
            return Err(fail(e));
        }
        let mut duals = Vec::with_capacity(p.nonneg.len() + p.soc.len());
        let nn = p.nonneg.len();
        for (r, (_, _, row)) in p.nonneg.iter().enumerate() {
            duals.push((*row, sol.z.get(r).copied().unwrap_or(0.0)));
        }
        for (k, (_, _, row)) in p.soc.iter().enumerate() {
            duals.push((*row, sol.z.get(nn + 4 * k).copied().unwrap_or(0.0)));
        }
        Ok(Solved {
            z: sol.x,
            status,
            iterations: sol.iterations,
            duals,
        })
    }

    /// The unit leg directions of every task sample at `z`.
    fn directions(&self, z: &[f64]) -> Vec<[Vector3<f64>; 6]> {
        (0..self.poses.len())
            .map(|k| {
                std::array::from_fn(|i| {
                    let (c0, g) = self.affine(k, i);
                    let mut l = c0;
                    for (j, zj) in z.iter().enumerate() {
                        l += g[j] * *zj;
                    }
                    l / l.norm().max(1e-300)
                })
            })
            .collect()
    }

    /// The check of `platform` at `poses` with the project's checker.
    pub fn verify(platform: &Platform, poses: &[TaskPose]) -> Verification {
        struct One {
            fails: bool,
            worst: (f64, String),
            inter: Option<f64>,
        }
        let ones: Vec<One> = poses
            .par_iter()
            .map(|tp| {
                let rep = check(platform, &tp.pose);
                let mut worst = (f64::INFINITY, String::new());
                let mut inter: Option<f64> = None;
                let mut fails = false;
                for m in &rep.margins {
                    if m.kind == ConstraintKind::Interference {
                        inter = Some(inter.map_or(m.relative, |x: f64| x.min(m.relative)));
                        continue;
                    }
                    fails |= !m.holds();
                    if m.relative < worst.0 {
                        worst = (m.relative, m.name());
                    }
                }
                One {
                    fails,
                    worst,
                    inter,
                }
            })
            .collect();
        let mut v = Verification {
            poses: poses.len(),
            failing: 0,
            min_relative_margin: f64::INFINITY,
            worst: String::new(),
            interference_failing: 0,
            min_interference_margin: None,
        };
        for (o, tp) in ones.iter().zip(poses) {
            v.failing += o.fails as usize;
            if o.worst.0 < v.min_relative_margin {
                v.min_relative_margin = o.worst.0;
                v.worst = format!("{} at {}", o.worst.1, tp.describe());
            }
            if let Some(x) = o.inter {
                v.interference_failing += (x < 0.0) as usize;
                v.min_interference_margin = Some(v.min_interference_margin.map_or(x, |y| y.min(x)));
            }
        }
        if !v.min_relative_margin.is_finite() {
            v.min_relative_margin = 0.0;
        }
        v
    }

    /// The first task sample failing a leg or joint constraint at `z`.
    fn first_failure(&self, platform: &Platform) -> Option<(usize, String, f64)> {
        self.poses.iter().enumerate().find_map(|(k, tp)| {
            let rep = check(platform, &tp.pose);
            rep.margins
                .iter()
                .filter(|m| m.kind != ConstraintKind::Interference && !m.holds())
                .min_by(|a, b| a.relative.total_cmp(&b.relative))
                .map(|m| (k, m.name(), m.margin))
        })
    }

    fn binding(&self, s: &Solved, platform: &Platform) -> Vec<Binding> {
        let u = self.problem.platform.units().as_str();
        let obj = self.problem.minimise.var().name();
        let lim = platform.limits();
        let names: Vec<&str> = self
            .problem
            .variables
            .iter()
            .map(|v| v.var.name())
            .collect();
        let mut out = Vec::new();
        for &(row, z) in &s.duals {
            if z.is_nan() || z <= 1e-6 {
                continue;
            }
            let at = |k: usize| Some(self.poses[k].describe());
            let leg_len = |k: usize, i: usize| {
                let (c0, g) = self.affine(k, i);
                let mut l = c0;
                for (j, zj) in s.z.iter().enumerate() {
                    l += g[j] * *zj;
                }
                l.norm()
            };
            let (name, pose, multiplier, unit) = match row {
                Row::LegMax(k, i) => (
                    format!("leg_max[{}]", i + 1),
                    Some(k),
                    z,
                    format!("{obj} per {u} of Lmax at this pose"),
                ),
                Row::LegMin(k, i) => (
                    format!("leg_min[{}]", i + 1),
                    Some(k),
                    z,
                    format!("{obj} per {u} less Lmin at this pose"),
                ),
                Row::BaseJoint(k, i) => (
                    format!("base_joint[{}]", i + 1),
                    Some(k),
                    z * lim.theta_b_max.sin() * leg_len(k, i) * std::f64::consts::PI / 180.0,
                    format!("{obj} per degree of theta_b_max at this pose"),
                ),
                Row::PlateJoint(k, i) => (
                    format!("plate_joint[{}]", i + 1),
                    Some(k),
                    z * lim.theta_p_max.sin() * leg_len(k, i) * std::f64::consts::PI / 180.0,
                    format!("{obj} per degree of theta_p_max at this pose"),
                ),
                Row::GapBase => (
                    "joint_gap (base)".into(),
                    None,
                    z,
                    format!("{obj} per {u} less joint gap"),
                ),
                Row::GapPlate => (
                    "joint_gap (plate)".into(),
                    None,
                    z,
                    format!("{obj} per {u} less joint gap"),
                ),
                Row::Lower(j) => (
                    format!("{} >= {}", names[j], self.problem.variables[j].min),
                    None,
                    z,
                    format!("{obj} per unit lower bound"),
                ),
                Row::Upper(j) => (
                    format!("{} <= {}", names[j], self.problem.variables[j].max),
                    None,
                    z,
                    format!("{obj} per unit higher bound"),
                ),
                Row::Linear(m) => (
                    self.problem.linear[m].label.clone(),
                    None,
                    z,
                    format!("{obj} per unit of its right-hand side"),
                ),
            };
            out.push(Binding {
                name,
                pose,
                at: pose.and_then(at),
                multiplier,
                unit,
            });
        }
        out.sort_by(|a, b| b.multiplier.total_cmp(&a.multiplier));
        out
    }

    /// Run the convex–concave iteration from the problem's start.
    pub fn run(&self) -> Result<SynthesisResult, SynthesisError> {
        let z0 = self.problem.start_values();
        let start_platform = self.platform(&z0)?;
        let obj = self.problem.objective_index();
        if let Some((k, name, margin)) = self.first_failure(&start_platform) {
            // is any design in the box able to hold the task?
            let relax = self.solve(&self.program(None), 0)?;
            return match relax.status {
                status if status.is_primal_infeasible() => {
                    Err(SynthesisError::Unreachable {
                        message: format!(
                            "even without Lmin (the only non-convex constraint) no values of the variables within their bounds satisfy the leg-length and joint-angle limits at all {} task samples (clarabel: {}); shrink the task region or widen the bounds",
                            self.poses.len(),
                            relax.status
                        ),
                    })
                }
                _ => Err(SynthesisError::BadStart(self.problem.task_error(format!(
                    "the start design ({}) does not hold task sample {} at {}: {name} fails by {:.3e}; the start must hold every sample (choose start values in [variables])",
                    self.problem
                        .variables
                        .iter()
                        .zip(&z0)
                        .map(|(v, x)| format!("{} = {x}", v.var.name()))
                        .collect::<Vec<_>>()
                        .join(", "),
                    k + 1,
                    self.poses[k].describe(),
                    -margin
                )))),
            };
        }
        let mut z = z0.clone();
        let mut history = Vec::new();
        let mut almost = 0;
        let mut converged = false;
        let mut last = None;
        for it in 1..=self.opts.max_iterations {
            let uhat = self.directions(&z);
            let s = self.solve(&self.program(Some(&uhat)), it)?;
            // the convex–concave iterations accept clarabel's reduced
            // accuracy (counted in `almost_solved`, reported)
            match s.status {
                ConeStatus::Solved => {}
                ConeStatus::AlmostSolved => almost += 1,
                other => {
                    return Err(SynthesisError::Subproblem {
                        iteration: it,
                        status: other.to_string(),
                    })
                }
            }
            let p = self.platform(&s.z)?;
            let v = Self::verify(&p, &self.poses);
            let change = (s.z[obj] - z[obj]).abs();
            let scale = z[obj].abs().max(1.0);
            history.push(SynthesisIteration {
                iteration: it,
                objective: s.z[obj],
                values: s.z.clone(),
                clarabel_status: s.status,
                clarabel_iterations: s.iterations,
                min_relative_margin: v.min_relative_margin,
                feasible: v.passed(),
            });
            z = s.z.clone();
            last = Some(s);
            if change <= self.opts.tolerance * scale {
                converged = true;
                break;
            }
        }
        let s = last.expect("at least one iteration");
        let platform = self.platform(&z)?;
        let binding = self.binding(&s, &platform);
        let spec = &self.problem.variables[obj];
        let lower_binds = binding
            .iter()
            .any(|b| b.name == format!("{} >= {}", spec.var.name(), spec.min));
        if lower_binds && z[obj] <= spec.min + 1e-6 * (spec.max - spec.min) {
            return Err(SynthesisError::Unbounded(self.problem.variable_error(
                obj,
                "min",
                format!(
                    "the optimum sits on this bound ({} = {}): the task region does not limit {} from below, so the bound, not the task, decides the answer; lower it",
                    spec.var.name(),
                    spec.min,
                    spec.var.name()
                ),
            )));
        }
        let task_check = Self::verify(&platform, &self.poses);
        let verify_check = Self::verify(&platform, &self.problem.verify.poses());
        let status = if task_check.interference_failing > 0 {
            SynthesisStatus::Interference
        } else if !task_check.passed() || !verify_check.passed() {
            SynthesisStatus::VerificationFailed
        } else if !converged {
            SynthesisStatus::NotConverged
        } else {
            SynthesisStatus::Solved
        };
        Ok(SynthesisResult {
            status,
            converged,
            minimised: spec.var.name(),
            objective: z[obj],
            start_objective: z0[obj],
            names: self
                .problem
                .variables
                .iter()
                .map(|v| v.var.name())
                .collect(),
            values: z,
            start_values: z0,
            iterations: history.len(),
            all_iterates_feasible: history.iter().all(|h| h.feasible),
            almost_solved: almost,
            history,
            binding,
            task_check,
            verify_check,
            platform,
            start_platform,
        })
    }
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
