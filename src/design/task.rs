//! The prescribed-workspace synthesis problem file (issue 9): the smallest
//! stroke `S` (or base radius `Rb`) such that a required task region — a box
//! of positions times a box of orientations, both sampled — lies inside the
//! workspace, with the joint angles `alpha_b`, `alpha_p`, the limits
//! `theta_b_max`, `theta_p_max`, `D`, the constant `C = Lmin − S` of
//! eqs. (2.16)–(2.17) and the socket directions fixed. Validated completely
//! before any work; errors name the file, the field and its line.
//!
//! A design file is a synthesis problem when it has a `[task]` table
//! ([`is_task_file`]); the `design` command dispatches on that.
//!
//! ```toml
//! name = "task_box"                  # report folder reports/<name>/
//! platform = "standard.toml"         # fixed data, mounting, start design
//! minimise = "S"                     # or "Rb" (S then fixed at the platform's value)
//!
//! [task]                             # the required region
//! x = [-0.5, 0.5]                    # platform units
//! y = [-0.5, 0.5]
//! z = [5.5, 6.0]
//! points = [3, 3, 3]                 # samples per axis, ends included (1..=21, <= 2000 poses)
//! roll = [-5.0, 5.0]                 # degrees, as [objective] of max_volume
//! pitch = [-5.0, 5.0]
//! yaw = [0.0, 0.0]
//! samples = 2                        # orientation samples per axis (1..=4)
//!
//! [variables]                        # a subset of Rb, Rp, S; { min, max, start? }
//! Rb = { min = 2.0, max = 4.0 }
//! S = { min = 0.5, max = 3.0 }
//!
//! [[linear]]                         # optional, as in max_volume
//! coefficients = { Rp = 1.0, Rb = -0.8 }
//! max = 0.0
//!
//! [constraints]
//! joint_gap = 0.25                   # neighbouring joints on each plate
//!
//! [verify]                           # the finer grid of the dense check
//! points = [9, 9, 9]                 # 1..=41 per axis
//! samples = 4                        # 1..=7 per orientation axis (<= 500000 poses)
//!
//! [solver]                           # optional
//! max_iterations = 50                # convex-concave iterations (1..=200)
//! tolerance = 1e-9                   # relative change of the objective
//! ```
//!
//! The orientations of the task are all required at every position (the
//! `all` mode of the workspace). The socket directions of the start platform
//! are frozen: with nominal mounting (eq. 2.6) they are the nominal
//! directions *at the start design*, and they do not follow the radii.

use super::problem::{
    linear_constraints, variable_specs, Ctx, LinearConstraint, RawLinear, RawVariable, Sp,
    VariableSpec,
};
pub use super::task_grid::{TaskGrid, TaskPose};
use crate::input::{show, FileError};
use crate::platform::Platform;
use crate::workspace::design::{Design, DesignVar};
use crate::workspace::orientation::RpyBox;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Largest number of samples per position axis of `[task]`.
pub const MAX_TASK_POINTS: usize = 21;
/// Largest number of task poses (positions × orientations): each is 6 × 13
/// rows of the second-order-cone program.
pub const MAX_TASK_POSES: usize = 2000;
/// Largest number of samples per position axis of `[verify]`.
pub const MAX_VERIFY_POINTS: usize = 41;
/// Largest number of poses of the dense verification.
pub const MAX_VERIFY_POSES: usize = 500_000;

/// What is minimised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Minimise {
    /// The stroke `S` (`Lmin = C + S`, `Lmax = C + 2S`).
    #[serde(rename = "S")]
    Stroke,
    /// The base radius `Rb`, with `S` fixed at the platform's value.
    #[serde(rename = "Rb")]
    BaseRadius,
}

impl Minimise {
    /// The design variable minimised.
    pub fn var(self) -> DesignVar {
        match self {
            Minimise::Stroke => DesignVar::Stroke,
            Minimise::BaseRadius => DesignVar::Rb,
        }
    }
}

/// Options of the convex–concave iteration from the file's `[solver]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskSolverSpec {
    /// Iteration limit.
    pub max_iterations: usize,
    /// Stop when the objective changes by less than `tolerance·max(1, |f|)`.
    pub tolerance: f64,
}

impl Default for TaskSolverSpec {
    fn default() -> Self {
        TaskSolverSpec {
            max_iterations: 50,
            tolerance: 1e-9,
        }
    }
}

/// A validated prescribed-workspace synthesis problem.
#[derive(Debug, Clone)]
pub struct TaskProblem {
    /// Report folder name.
    pub name: String,
    /// The problem file.
    pub file: PathBuf,
    /// The start platform (fixed data, frozen socket directions).
    pub platform: Platform,
    /// Its file.
    pub platform_file: PathBuf,
    /// What is minimised.
    pub minimise: Minimise,
    /// The start design (the free values at their start).
    pub start: Design,
    /// The free variables (a subset of `Rb`, `Rp`, `S`), in file order.
    pub variables: Vec<VariableSpec>,
    /// Linear constraints over the free variables.
    pub linear: Vec<LinearConstraint>,
    /// Minimum distance between neighbouring joints on each plate.
    pub joint_gap: Option<f64>,
    /// The required region as sampled for the optimisation.
    pub task: TaskGrid,
    /// The finer grid of the dense verification.
    pub verify: TaskGrid,
    /// Iteration options.
    pub solver: TaskSolverSpec,
    /// Line of `[task]` in the file (for messages about the task).
    pub task_line: usize,
    /// Line of each free variable's entry (same order as `variables`).
    pub variable_lines: Vec<usize>,
}

/// Whether design-file TOML text is a synthesis problem (has a `[task]`
/// table). Text that is not TOML is not (the volume problem's parser then
/// reports the syntax error).
pub fn is_task_file(text: &str) -> bool {
    text.parse::<toml::Table>()
        .map(|t| t.contains_key("task"))
        .unwrap_or(false)
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTask {
    name: Spanned<String>,
    platform: Spanned<String>,
    minimise: Spanned<String>,
    task: Spanned<RawRegion>,
    variables: Spanned<BTreeMap<String, Spanned<RawVariable>>>,
    #[serde(default)]
    linear: Vec<Spanned<RawLinear>>,
    constraints: Option<RawConstraints>,
    verify: Option<Spanned<RawVerify>>,
    solver: Option<RawSolver>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRegion {
    x: Spanned<[f64; 2]>,
    y: Spanned<[f64; 2]>,
    z: Spanned<[f64; 2]>,
    points: Sp<[i64; 3]>,
    roll: Sp<[f64; 2]>,
    pitch: Sp<[f64; 2]>,
    yaw: Sp<[f64; 2]>,
    samples: Sp<i64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConstraints {
    joint_gap: Sp<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVerify {
    points: Sp<[i64; 3]>,
    samples: Sp<i64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSolver {
    max_iterations: Sp<i64>,
    tolerance: Sp<f64>,
}

fn points(
    c: &Ctx,
    field: &str,
    v: &Sp<[i64; 3]>,
    max: usize,
    default: [usize; 3],
) -> Result<[usize; 3], FileError> {
    let Some(v) = v else { return Ok(default) };
    let p = *v.get_ref();
    if !p.iter().all(|&k| k >= 1 && k as usize <= max) {
        return c.err(
            field,
            v.span(),
            format!(
                "must be three integers in 1..={max} (got [{}, {}, {}])",
                p[0], p[1], p[2]
            ),
        );
    }
    Ok(p.map(|k| k as usize))
}

impl TaskProblem {
    /// Read and validate a synthesis problem file and its platform.
    pub fn from_file(path: &Path) -> Result<Self, FileError> {
        Self::from_toml_str(&crate::input::read_text(path)?, path)
    }

    /// Parse and validate synthesis-problem TOML; `file` locates the platform.
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Self, FileError> {
        let raw: RawTask = crate::input::from_toml(text, file)?;
        let c = Ctx { file, text };
        let name = c.folder_name(&raw.name)?;
        let platform_file = c.sibling_file("platform", &raw.platform)?;
        let platform = Platform::from_file(&platform_file)?;
        let template = match Design::from_platform(&platform) {
            Ok(d) => d,
            Err(e) => {
                return c.err(
                    "platform",
                    raw.platform.span(),
                    format!(
                        "cannot start a synthesis from {}: {e}",
                        platform_file.display()
                    ),
                )
            }
        };
        let lim = platform.limits();
        for (f, t) in [
            ("theta_b_max", lim.theta_b_max),
            ("theta_p_max", lim.theta_p_max),
        ] {
            if t > std::f64::consts::FRAC_PI_2 {
                return c.err(
                    "platform",
                    raw.platform.span(),
                    format!(
                        "limits.{f} of {} is {} degrees: the joint-angle cone is convex only up to 90 degrees",
                        platform_file.display(),
                        t.to_degrees()
                    ),
                );
            }
        }
        let minimise = match raw.minimise.get_ref().as_str() {
            "S" => Minimise::Stroke,
            "Rb" => Minimise::BaseRadius,
            other => {
                return c.err(
                    "minimise",
                    raw.minimise.span(),
                    format!(
                        "must be \"S\" (the stroke) or \"Rb\" (the base radius), got \"{other}\"{}",
                        if other == "Rp" {
                            ": a smaller plate is not a cost here (minimise Rb or S)"
                        } else {
                            ""
                        }
                    ),
                )
            }
        };
        let scale = lim.l_max;
        let vars = raw.variables.get_ref();
        for (k, v) in vars {
            if let Some(var) = DesignVar::from_name(k) {
                if !matches!(var, DesignVar::Rb | DesignVar::Rp | DesignVar::Stroke) {
                    return c.err(
                        format!("variables.{k}"),
                        v.span(),
                        "is fixed in a synthesis (joint angles and mounting are fixed); free variables are Rb, Rp, S",
                    );
                }
                if var == DesignVar::Stroke && minimise == Minimise::BaseRadius {
                    return c.err(
                        format!("variables.{k}"),
                        v.span(),
                        "with minimise = \"Rb\" the stroke S is fixed at the platform's value",
                    );
                }
            }
        }
        let (variables, start) = variable_specs(&c, vars, &template, scale)?;
        let target = minimise.var();
        if !variables.iter().any(|v| v.var == target) {
            return c.err(
                "minimise",
                raw.minimise.span(),
                format!(
                    "the minimised variable {} must be one of [variables] (with its bounds)",
                    target.name()
                ),
            );
        }
        if let Some(s) = variables.iter().find(|v| v.var == DesignVar::Stroke) {
            let cst = template.constant();
            if cst + s.min <= 0.0 {
                return c.err(
                    "variables.S.min",
                    raw.variables.span(),
                    format!(
                        "Lmin = C + S must stay positive: C = Lmin - S = {} of the platform, so S.min must exceed {} (got {})",
                        show(cst),
                        show(-cst),
                        show(s.min)
                    ),
                );
            }
        }
        let linear = linear_constraints(&c, &raw.linear, &variables)?;
        let mut joint_gap = None;
        if let Some(k) = &raw.constraints {
            if let Some(g) = &k.joint_gap {
                let x = *g.get_ref();
                if !(x.is_finite() && x > 0.0 && x <= scale) {
                    return c.err(
                        "constraints.joint_gap",
                        g.span(),
                        format!("must be in (0, Lmax = {scale}] (got {})", show(x)),
                    );
                }
                let (gb, gp) = start.joint_gaps();
                if gb.min(gp) < x {
                    return c.err(
                        "constraints.joint_gap",
                        g.span(),
                        format!(
                            "the start design violates it (neighbouring joints {} apart on the base, {} on the plate)",
                            gb, gp
                        ),
                    );
                }
                joint_gap = Some(x);
            }
        }
        let t = raw.task.get_ref();
        let mut ranges = [[0.0; 2]; 3];
        for (k, (f, v)) in [("x", &t.x), ("y", &t.y), ("z", &t.z)].iter().enumerate() {
            let r = *v.get_ref();
            if !r.iter().all(|x| x.is_finite() && x.abs() <= 10.0 * scale) || r[0] > r[1] {
                return c.err(
                    format!("task.{f}"),
                    v.span(),
                    format!(
                        "must be [lo, hi] with lo <= hi, finite, within 10 Lmax = {} of the origin (got [{}, {}])",
                        10.0 * scale,
                        show(r[0]),
                        show(r[1])
                    ),
                );
            }
            ranges[k] = r;
        }
        let rpy = RpyBox {
            roll: c.range("task.roll", &t.roll)?,
            pitch: c.range("task.pitch", &t.pitch)?,
            yaw: c.range("task.yaw", &t.yaw)?,
        };
        let task = TaskGrid {
            ranges,
            points: points(&c, "task.points", &t.points, MAX_TASK_POINTS, [3, 3, 3])?,
            rpy,
            samples: c.count_or("task.samples", &t.samples, 1, 4, 2)?,
        };
        if task.len() > MAX_TASK_POSES {
            return c.err(
                "task.points",
                raw.task.span(),
                format!(
                    "the task has {} poses (points x orientations); at most {MAX_TASK_POSES}",
                    task.len()
                ),
            );
        }
        let verify = match &raw.verify {
            None => task.resampled(task.points.map(|k| 2 * k + 1), task.samples + 1),
            Some(v) => {
                let r = v.get_ref();
                let g = task.resampled(
                    points(
                        &c,
                        "verify.points",
                        &r.points,
                        MAX_VERIFY_POINTS,
                        task.points.map(|k| 2 * k + 1),
                    )?,
                    c.count_or("verify.samples", &r.samples, 1, 7, task.samples + 1)?,
                );
                if g.len() > MAX_VERIFY_POSES {
                    return c.err(
                        "verify.points",
                        v.span(),
                        format!(
                            "the verification has {} poses; at most {MAX_VERIFY_POSES}",
                            g.len()
                        ),
                    );
                }
                g
            }
        };
        let solver = match &raw.solver {
            None => TaskSolverSpec::default(),
            Some(s) => TaskSolverSpec {
                max_iterations: c.count_or(
                    "solver.max_iterations",
                    &s.max_iterations,
                    1,
                    200,
                    50,
                )?,
                tolerance: match &s.tolerance {
                    None => 1e-9,
                    Some(x) if x.get_ref().is_finite() && (1e-14..=1e-2).contains(x.get_ref()) => {
                        *x.get_ref()
                    }
                    Some(x) => {
                        return c.err(
                            "solver.tolerance",
                            x.span(),
                            format!("must be in [1e-14, 1e-2] (got {})", show(*x.get_ref())),
                        )
                    }
                },
            },
        };
        if let Err(e) = start.platform() {
            return c.err(
                "variables",
                raw.variables.span(),
                format!("the start design is not a valid platform: {e}"),
            );
        }
        let variable_lines = variables
            .iter()
            .map(|v| {
                vars.get(v.var.name())
                    .map(|s| crate::input::line_of(text, s.span().start))
                    .unwrap_or(1)
            })
            .collect();
        Ok(TaskProblem {
            name,
            file: file.to_path_buf(),
            platform,
            platform_file,
            minimise,
            start,
            variables,
            linear,
            joint_gap,
            task,
            verify,
            solver,
            task_line: crate::input::line_of(text, raw.task.span().start),
            variable_lines,
        })
    }

    /// The index of the minimised variable in [`TaskProblem::variables`].
    pub fn objective_index(&self) -> usize {
        let t = self.minimise.var();
        self.variables
            .iter()
            .position(|v| v.var == t)
            .expect("validated: the minimised variable is free")
    }

    /// The start values of the free variables.
    pub fn start_values(&self) -> Vec<f64> {
        self.variables.iter().map(|v| v.start).collect()
    }

    /// An error about the task region, located at `[task]`.
    pub fn task_error(&self, message: impl Into<String>) -> FileError {
        FileError::Invalid {
            file: self.file.clone(),
            field: "task".into(),
            line: Some(self.task_line),
            message: message.into(),
        }
    }

    /// An error about free variable `k`'s `sub` key (`min`, `max`), at its line.
    pub fn variable_error(&self, k: usize, sub: &str, message: impl Into<String>) -> FileError {
        FileError::Invalid {
            file: self.file.clone(),
            field: format!("variables.{}.{sub}", self.variables[k].var.name()),
            line: self.variable_lines.get(k).copied(),
            message: message.into(),
        }
    }

    /// The centre of the task's position box.
    pub fn task_centre(&self) -> Vector3<f64> {
        let r = self.task.ranges;
        Vector3::new(
            0.5 * (r[0][0] + r[0][1]),
            0.5 * (r[1][0] + r[1][1]),
            0.5 * (r[2][0] + r[2][1]),
        )
    }
}
