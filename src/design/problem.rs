//! The design problem file (issue 9): which platform to start from, the
//! workspace whose volume is maximised, the design variables with their
//! bounds, linear constraints and the nonlinear constraints. Validated
//! completely before any work; errors name the file, the field and its line.
//!
//! ```toml
//! name = "max_volume"                  # report folder reports/<name>/
//! platform = "standard.toml"           # fixed data and the starting design
//!
//! [objective]                          # same keys as [workspace]
//! kind = "volume"                      # or "gci" (design/objective.rs; needs
//!                                      # [constraints] min_volume)
//! mode = "all"
//! roll = [0.0, 0.0]
//! pitch = [0.0, 0.0]
//! yaw = [0.0, 0.0]
//! samples = 1
//! # optional: the trade-off front (design/front.rs), the design re-solved
//! # with S <= each value (or Rb, or min_inverse_condition = each value)
//! front = { against = "S", values = [2.0, 2.5, 3.0] }
//!
//! [variables]                          # any subset; { min, max, start? }
//! Rb = { min = 2.0, max = 3.5 }
//! S = { min = 1.0, max = 3.0 }
//!
//! [[linear]]                           # sum of coefficient * variable <= max
//! coefficients = { Rp = 1.0, Rb = -0.8 }
//! max = 0.0
//!
//! [constraints]
//! joint_gap = 0.25
//! min_inverse_condition = 0.05         # every pose counted has κ⁻¹ ≥ this
//! sample_inverse_condition = 0.05      # optional: κ⁻¹ ≥ this on the 15-pose sample
//! # min_volume = 120.0                 # kind = "gci" only: V ≥ this (unit³)
//!
//! [solver]                             # optional
//! starts = 4                           # multistart designs (1..=16)
//! max_iterations = 40
//! seed = 1
//! ```

use super::front_spec::{front_spec, RawFront};
pub use super::front_spec::{FrontAgainst, FrontSpec, MAX_FRONT_POINTS};
use super::objective::ObjectiveKind;
pub(crate) use super::variables::{linear_constraints, variable_specs, RawLinear, RawVariable};
pub use super::variables::{LinearConstraint, VariableSpec};
/// The shared spanned-field context of every problem file.
pub(crate) use crate::input::Spans as Ctx;
use crate::input::{show, FileError};
use crate::platform::Platform;
use crate::workspace::certificate::Certificate;
use crate::workspace::design::Design;
use crate::workspace::line::LineOptions;
use crate::workspace::orientation::{OrientationSet, RpyBox, SetMode};
use crate::workspace::VolumeOptions;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSpec {
    /// Multistart designs (the start of the file is the first).
    pub starts: usize,
    /// SCP iterations per start.
    pub max_iterations: usize,
    /// Seed of the space-filling start set.
    pub seed: u64,
}

impl Default for SolverSpec {
    fn default() -> Self {
        SolverSpec {
            starts: 4,
            max_iterations: 40,
            seed: 1,
        }
    }
}

/// A validated design problem.
#[derive(Debug, Clone)]
pub struct DesignProblem {
    /// Report folder name.
    pub name: String,
    /// The problem file.
    pub file: PathBuf,
    /// The template / start platform and its file.
    pub platform: Platform,
    /// The platform file.
    pub platform_file: PathBuf,
    /// The start design (all seven values; the free ones set to their start).
    pub start: Design,
    /// The free variables.
    pub variables: Vec<VariableSpec>,
    /// Linear constraints.
    pub linear: Vec<LinearConstraint>,
    /// Minimum distance between neighbouring joints on each plate.
    pub joint_gap: Option<f64>,
    /// `[constraints] min_inverse_condition`: the workspace-side bound
    /// `κ⁻¹ ≥ c` on every pose counted (issue 18): the objective is the
    /// volume of the well-conditioned workspace, the bound is found along
    /// each line by the certified search of
    /// [`crate::workspace::conditioning`] and enters the shape-derivative
    /// gradient ([`LineOptions::min_inverse_condition`]).
    pub min_inverse_condition: Option<f64>,
    /// `[constraints] sample_inverse_condition`: the optional sampled proxy,
    /// `κ⁻¹ ≥ c` at the 15 poses per orientation of
    /// [`super::conditioning::CONDITION_SAMPLE`] (nonlinear constraint rows,
    /// checked about the final design's own centre before any status).
    pub sample_inverse_condition: Option<f64>,
    /// `[objective] kind`: what is maximised (the volume or the GCI over
    /// the same workspace, [`ObjectiveKind`]).
    pub kind: ObjectiveKind,
    /// `[constraints] min_volume` (file unit cubed; `kind = "gci"` only,
    /// and required there): the volume floor `V ≥ min_volume`, a nonlinear
    /// constraint with the volume's shape derivative as its gradient (see
    /// [`super::objective`]).
    pub min_volume: Option<f64>,
    /// The orientation set of the objective.
    pub objective: OrientationSet,
    /// Its description.
    pub rpy: RpyBox,
    /// Its samples per axis.
    pub samples: usize,
    /// Solver options.
    pub solver: SolverSpec,
    /// `[objective] front`: the trade-off front to solve after the design
    /// ([`super::front`]), if any.
    pub front: Option<FrontSpec>,
}

pub(crate) type Sp<T> = Option<Spanned<T>>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDesign {
    name: Spanned<String>,
    platform: Spanned<String>,
    objective: Option<RawObjective>,
    variables: Spanned<BTreeMap<String, Spanned<RawVariable>>>,
    #[serde(default)]
    linear: Vec<Spanned<RawLinear>>,
    constraints: Option<RawConstraints>,
    solver: Option<RawSolver>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObjective {
    kind: Sp<String>,
    mode: Sp<SetMode>,
    roll: Sp<[f64; 2]>,
    pitch: Sp<[f64; 2]>,
    yaw: Sp<[f64; 2]>,
    samples: Sp<i64>,
    front: Option<RawFront>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConstraints {
    joint_gap: Sp<f64>,
    min_inverse_condition: Sp<f64>,
    sample_inverse_condition: Sp<f64>,
    min_volume: Sp<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSolver {
    starts: Sp<i64>,
    max_iterations: Sp<i64>,
    seed: Sp<i64>,
}

impl DesignProblem {
    /// The line options of the optimiser's volumes (frozen-rule and the
    /// adaptive checks inside the SCP): the defaults with the
    /// workspace-side conditioning bound `min_inverse_condition` (0: none),
    /// found along each line by the uncertified sampled search
    /// ([`Certificate::Sampled`]): the certified search costs 10–100× a
    /// plain volume, too much for hundreds of evaluations. The final design's
    /// volume and status use [`Self::certified_line_options`].
    pub fn line_options(&self) -> LineOptions {
        LineOptions {
            min_inverse_condition: self.min_inverse_condition.unwrap_or(0.0),
            conditioning_certificate: Certificate::Sampled,
            ..LineOptions::default()
        }
    }

    /// The line options of the reported volumes (the final design's, the
    /// start's, the report's sections, maps and GCI): the certified search
    /// ([`Certificate::Pencil`]).
    pub fn certified_line_options(&self) -> LineOptions {
        LineOptions {
            conditioning_certificate: Certificate::Pencil,
            ..self.line_options()
        }
    }

    /// The adaptive volume options of the optimiser at relative `tolerance`
    /// (the defaults with [`Self::line_options`]).
    pub fn volume_options(&self, tolerance: f64) -> VolumeOptions {
        VolumeOptions {
            tolerance,
            line: self.line_options(),
            gci: self.kind == ObjectiveKind::Gci,
            ..VolumeOptions::default()
        }
    }

    /// The reported (certified) adaptive volume options at relative
    /// `tolerance` (the defaults with [`Self::certified_line_options`]).
    pub fn certified_volume_options(&self, tolerance: f64) -> VolumeOptions {
        VolumeOptions {
            tolerance,
            line: self.certified_line_options(),
            gci: self.kind == ObjectiveKind::Gci,
            ..VolumeOptions::default()
        }
    }

    /// Read and validate a design problem file and its platform.
    pub fn from_file(path: &Path) -> Result<Self, FileError> {
        Self::from_toml_str(&crate::input::read_text(path)?, path)
    }

    /// Parse and validate design-problem TOML; `file` locates the platform.
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Self, FileError> {
        let raw: RawDesign = crate::input::from_toml(text, file)?;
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
                        "cannot start a design from {}: {e}",
                        platform_file.display()
                    ),
                )
            }
        };
        let scale = platform.limits().l_max;
        let vars = raw.variables.get_ref();
        if vars.is_empty() {
            return c.err(
                "variables",
                raw.variables.span(),
                "name at least one design variable",
            );
        }
        let (variables, start) = variable_specs(&c, vars, &template, scale)?;
        let linear = linear_constraints(&c, &raw.linear, &variables)?;
        let (mut joint_gap, mut min_ic, mut sample_ic) = (None, None, None);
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
                joint_gap = Some(x);
            }
            for (key, v, out) in [
                (
                    "constraints.min_inverse_condition",
                    &k.min_inverse_condition,
                    &mut min_ic,
                ),
                (
                    "constraints.sample_inverse_condition",
                    &k.sample_inverse_condition,
                    &mut sample_ic,
                ),
            ] {
                if let Some(g) = v {
                    let x = *g.get_ref();
                    if !(x.is_finite() && x > 0.0 && x < 1.0) {
                        return c.err(
                            key,
                            g.span(),
                            format!("must be in (0, 1) (got {})", show(x)),
                        );
                    }
                    *out = Some(x);
                }
            }
        }
        let (mode, rpy, samples) = match &raw.objective {
            None => (SetMode::All, RpyBox::point(0.0, 0.0, 0.0), 1),
            Some(o) => (
                o.mode
                    .as_ref()
                    .map(|m| *m.get_ref())
                    .unwrap_or(SetMode::All),
                RpyBox {
                    roll: c.range("objective.roll", &o.roll)?,
                    pitch: c.range("objective.pitch", &o.pitch)?,
                    yaw: c.range("objective.yaw", &o.yaw)?,
                },
                c.count_or("objective.samples", &o.samples, 1, 4, 1)?,
            ),
        };
        let solver = match &raw.solver {
            None => SolverSpec::default(),
            Some(s) => SolverSpec {
                starts: c.count_or("solver.starts", &s.starts, 1, 16, 4)?,
                max_iterations: c.count_or(
                    "solver.max_iterations",
                    &s.max_iterations,
                    1,
                    200,
                    40,
                )?,
                seed: c.count_or("solver.seed", &s.seed, 0, i64::MAX, 1)? as u64,
            },
        };
        if let Err(e) = start.platform() {
            return c.err(
                "variables",
                raw.variables.span(),
                format!("the start design is not a valid platform: {e}"),
            );
        }
        let objective = OrientationSet::sampled_box(&rpy, samples, mode);
        let front = match raw.objective.as_ref().and_then(|o| o.front.as_ref()) {
            Some(f) => {
                let bounds: Vec<_> = variables.iter().map(|v| (v.var, v.min, v.max)).collect();
                Some(front_spec(&c, f, &bounds)?)
            }
            None => None,
        };
        let (kind, min_volume) = objective_kind(&c, &raw, front.is_some(), scale)?;
        Ok(DesignProblem {
            name,
            file: file.to_path_buf(),
            platform,
            platform_file,
            start,
            variables,
            linear,
            joint_gap,
            min_inverse_condition: min_ic,
            sample_inverse_condition: sample_ic,
            kind,
            min_volume,
            objective,
            rpy,
            samples,
            solver,
            front,
        })
    }
}

/// `[objective] kind` and `[constraints] min_volume` (see
/// [`super::objective`]): the kind `"volume"` (default) or `"gci"`; the
/// floor finite, in `(0, 100·Lmax³]`, and given exactly when the kind is
/// `"gci"` (a floor on the volume objective itself is meaningless, and the
/// GCI alone shrinks the workspace); the GCI has no trade-off front (the
/// front trades the volume).
fn objective_kind(
    c: &Ctx,
    raw: &RawDesign,
    has_front: bool,
    scale: f64,
) -> Result<(ObjectiveKind, Option<f64>), FileError> {
    let kind_field = raw.objective.as_ref().and_then(|o| o.kind.as_ref());
    let kind = match kind_field {
        None => ObjectiveKind::Volume,
        Some(k) => match ObjectiveKind::from_name(k.get_ref()) {
            Some(kind) => kind,
            None => {
                return c.err(
                    "objective.kind",
                    k.span(),
                    format!("unknown objective `{}` (known: volume, gci)", k.get_ref()),
                )
            }
        },
    };
    let floor = raw.constraints.as_ref().and_then(|k| k.min_volume.as_ref());
    let min_volume = match floor {
        None => None,
        Some(v) => {
            let x = *v.get_ref();
            let hi = 100.0 * scale * scale * scale;
            if !(x.is_finite() && x > 0.0 && x <= hi) {
                return c.err(
                    "constraints.min_volume",
                    v.span(),
                    format!("must be in (0, 100 Lmax³ = {}] (got {})", show(hi), show(x)),
                );
            }
            if kind != ObjectiveKind::Gci {
                return c.err(
                    "constraints.min_volume",
                    v.span(),
                    "applies only to [objective] kind = \"gci\" (the volume objective needs no floor)",
                );
            }
            Some(x)
        }
    };
    if kind == ObjectiveKind::Gci {
        let span = kind_field.map(|k| k.span()).unwrap_or(0..0);
        if min_volume.is_none() {
            return c.err(
                "constraints.min_volume",
                span,
                "kind = \"gci\" needs a volume floor [constraints] min_volume (maximising the GCI alone shrinks the workspace toward its best-conditioned poses)",
            );
        }
        if has_front {
            return c.err(
                "objective.front",
                span,
                "a trade-off front trades the volume; it is not available with kind = \"gci\"",
            );
        }
    }
    Ok((kind, min_volume))
}
