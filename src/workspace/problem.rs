//! The workspace / sweep problem file: which platform, which orientation
//! set, which studies. Validated completely before any work; errors name
//! the file, the field and its line.
//!
//! ```toml
//! name = "standard"                 # report folder reports/<name>/
//! platform = "standard.toml"        # relative to this file
//! notes = "standard_notes.md"       # optional: included in the report README
//!
//! [workspace]                       # `stewart-opt workspace`
//! mode = "all"                      # "all" (dexterous) or "any" (reachable)
//! roll = [0.0, 0.0]                 # degrees; R = Rz(roll)·Ry(pitch)·Rx(yaw)
//! pitch = [0.0, 0.0]
//! yaw = [0.0, 0.0]
//! samples = 2                       # per axis, end points included
//! convergence = [2, 3, 4]           # optional sampling study
//! azimuth = 32                      # quadrature options (see VolumeOptions)
//! tolerance = 1e-3
//! slices = [4.5, 5.5, 6.5]          # XY slice heights; default five across z
//!
//! [constraints]                     # optional; the same table as in design files
//! min_inverse_condition = 0.05      # every pose counted has κ⁻¹ ≥ this (as `ik` reports it)
//!
//! [[sweep]]                         # `stewart-opt sweep`
//! name = "fig_2_9"
//! kind = "joint_angle"              # joint_angle | stroke | rotation_z | plate_angle | radius_ratio | orientation_box
//! values = [20.0, 30.0, 40.0]
//! orientations = [[0, 0, 0], [5, 5, 5]]   # roll, pitch, yaw in degrees
//! mounting = "nominal"              # optional override
//! C = 1.5                           # stroke sweeps: Lmin = S + C, Lmax = 2S + C
//! position = [0.0, 0.0, 5.0]        # rotation_z sweeps
//! samples = 2                       # orientation_box sweeps: per axis, end points included
//! ```

use super::orientation::{RpyBox, SetMode};
use super::sweep::{SweepKind, SweepSpec};
use crate::input::FileError;
/// The shared spanned-field context of every problem file.
use crate::input::Spans as Ctx;
use crate::platform::{MountingKind, Platform};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Largest number of samplings in `workspace.convergence` (bounded work).
pub const MAX_CONVERGENCE: usize = 16;
/// Largest number of heights in `workspace.slices` (bounded work).
pub const MAX_SLICES: usize = 32;

/// Errors reading or validating a problem file (or the platform file it names).
pub type ProblemError = FileError;

/// The workspace section, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkspaceSpec {
    /// All or any.
    pub mode: SetMode,
    /// The orientation box.
    pub rpy: RpyBox,
    /// Samples per axis.
    pub samples: usize,
    /// Sampling study (may be empty).
    pub convergence: Vec<usize>,
    /// Azimuths per row.
    pub azimuth: usize,
    /// Relative tolerance.
    pub tolerance: f64,
    /// XY slice heights (`None`: five across the z-range).
    pub slices: Option<Vec<f64>>,
    /// `[constraints] min_inverse_condition`: the bound `κ⁻¹ ≥ c` on every
    /// pose counted (0: none), [`LineOptions::min_inverse_condition`](super::LineOptions::min_inverse_condition).
    pub min_inverse_condition: f64,
}

impl Default for WorkspaceSpec {
    fn default() -> Self {
        WorkspaceSpec {
            mode: SetMode::All,
            rpy: RpyBox::point(0.0, 0.0, 0.0),
            samples: 2,
            convergence: Vec::new(),
            azimuth: 32,
            tolerance: 1e-3,
            slices: None,
            min_inverse_condition: 0.0,
        }
    }
}

/// A validated problem.
#[derive(Debug, Clone)]
pub struct Problem {
    /// Report folder name.
    pub name: String,
    /// The platform.
    pub platform: Platform,
    /// The platform file's path.
    pub platform_file: PathBuf,
    /// Markdown notes to include in the report README.
    pub notes: Option<String>,
    /// The workspace section.
    pub workspace: WorkspaceSpec,
    /// Sweeps, in file order.
    pub sweeps: Vec<SweepSpec>,
}

type Sp<T> = Option<Spanned<T>>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProblem {
    name: Spanned<String>,
    platform: Spanned<String>,
    notes: Sp<String>,
    workspace: Option<RawWorkspace>,
    constraints: Option<RawConstraints>,
    #[serde(default)]
    sweep: Vec<RawSweep>,
}

/// The `[constraints]` table of a workspace problem file (the same key as
/// the design file's).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConstraints {
    min_inverse_condition: Sp<f64>,
}

/// `constraints.min_inverse_condition`: in `[0, 1)` (0: no bound).
pub fn min_inverse_condition(c: &Ctx, v: &Spanned<f64>) -> Result<f64, ProblemError> {
    let x = *v.get_ref();
    if !(x.is_finite() && (0.0..1.0).contains(&x)) {
        return c.err(
            "constraints.min_inverse_condition",
            v.span(),
            format!(
                "must be in [0, 1) (an inverse condition number; got {})",
                crate::input::show(x)
            ),
        );
    }
    Ok(x)
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWorkspace {
    mode: Sp<SetMode>,
    roll: Sp<[f64; 2]>,
    pitch: Sp<[f64; 2]>,
    yaw: Sp<[f64; 2]>,
    samples: Sp<i64>,
    convergence: Sp<Vec<i64>>,
    azimuth: Sp<i64>,
    tolerance: Sp<f64>,
    slices: Sp<Vec<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    name: Spanned<String>,
    kind: Spanned<SweepKind>,
    values: Spanned<Vec<f64>>,
    orientations: Sp<Vec<[f64; 3]>>,
    mounting: Sp<MountingKind>,
    #[serde(rename = "C")]
    constant: Sp<f64>,
    position: Sp<[f64; 3]>,
    azimuth: Sp<i64>,
    tolerance: Sp<f64>,
    samples: Sp<i64>,
}

/// An optional even azimuth count in `8..=MAX_AZIMUTH`, `default` when absent.
fn azimuth(c: &Ctx, field: &str, v: &Sp<i64>, default: usize) -> Result<usize, ProblemError> {
    match v {
        None => Ok(default),
        Some(a) => {
            let n = c.count(field, a, 8, super::MAX_AZIMUTH as i64)?;
            if n % 2 != 0 {
                return c.err(field, a.span(), format!("must be even (got {n})"));
            }
            Ok(n)
        }
    }
}

/// Refuse requests whose estimated work ([`super::work`]) under the
/// initial rule exceeds [`MAX_LINE_SOLVES`], before any
/// work, naming the field that drives it.
fn work_caps(
    c: &Ctx,
    raw: &RawProblem,
    workspace: &WorkspaceSpec,
    sweeps: &[SweepSpec],
) -> Result<(), ProblemError> {
    use super::work::{convergence_line_solves, MAX_LINE_SOLVES};
    use crate::estimate::{thousands, Estimate};
    let too_much = |e: Estimate| {
        format!(
            "asks for about {} line solves ({}), more than the cap of {}; ask for fewer samples, azimuths or values",
            thousands(e.units),
            e.detail,
            thousands(MAX_LINE_SOLVES)
        )
    };
    let opts = super::VolumeOptions {
        azimuth: workspace.azimuth,
        ..Default::default()
    };
    if let Some(w) = &raw.workspace {
        let one = opts.line_solves(workspace.rpy.sample_count(workspace.samples));
        if one.units > MAX_LINE_SOLVES {
            let (field, span) = match (&w.samples, &w.azimuth) {
                (Some(s), _) => ("workspace.samples", s.span()),
                (None, Some(a)) => ("workspace.azimuth", a.span()),
                (None, None) => ("name", raw.name.span()),
            };
            return c.err(field, span, too_much(one));
        }
        let conv = convergence_line_solves(&workspace.rpy, &workspace.convergence, &opts);
        if let (true, Some(v)) = (conv.units > MAX_LINE_SOLVES, &w.convergence) {
            return c.err("workspace.convergence", v.span(), too_much(conv));
        }
    }
    for (k, (s, raw_s)) in sweeps.iter().zip(&raw.sweep).enumerate() {
        let e = s.line_solves();
        if e.units > MAX_LINE_SOLVES {
            let (field, span) = match &raw_s.samples {
                Some(n) if s.kind == super::sweep::SweepKind::OrientationBox => {
                    (format!("sweep[{k}].samples"), n.span())
                }
                _ => (format!("sweep[{k}].values"), raw_s.values.span()),
            };
            return c.err(field, span, too_much(e));
        }
    }
    // The sweeps run one after another: their sum is capped too, naming
    // every sweep's share (each within the cap alone is not enough).
    let total: u64 = sweeps
        .iter()
        .map(|s| s.line_solves().units)
        .fold(0, u64::saturating_add);
    if total > MAX_LINE_SOLVES {
        let shares: Vec<String> = sweeps
            .iter()
            .enumerate()
            .map(|(k, s)| format!("sweep[{k}] {}", thousands(s.line_solves().units)))
            .collect();
        let (k, raw_s) = sweeps
            .iter()
            .zip(&raw.sweep)
            .enumerate()
            .max_by_key(|(_, (s, _))| s.line_solves().units)
            .map(|(k, (_, r))| (k, r))
            .expect("a sum over the cap has a sweep");
        return c.err(
            format!("sweep[{k}].values"),
            raw_s.values.span(),
            format!(
                "the sweeps together ask for about {} line solves ({}), more than the cap of {}; ask for fewer sweeps, values, samples or azimuths",
                thousands(total),
                shares.join(" + "),
                thousands(MAX_LINE_SOLVES)
            ),
        );
    }
    Ok(())
}

impl Problem {
    /// Read and validate a problem file and the platform it references.
    pub fn from_file(path: &Path) -> Result<Problem, ProblemError> {
        Self::from_toml_str(&crate::input::read_text(path)?, path)
    }

    /// Parse and validate problem TOML; `file` locates the platform file and
    /// names errors.
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Problem, ProblemError> {
        let raw: RawProblem = crate::input::from_toml(text, file)?;
        let c = Ctx { file, text };
        // The report folder's name, checked with the other fields (the
        // shared rule: 1..=64 characters, no separator).
        let name = c.folder_name(&raw.name)?;
        let dir = file.parent().unwrap_or(Path::new("."));
        let platform_file = dir.join(raw.platform.get_ref());
        if !platform_file.is_file() {
            return c.err(
                "platform",
                raw.platform.span(),
                format!("no platform file at {}", platform_file.display()),
            );
        }
        let notes = match &raw.notes {
            None => None,
            Some(n) => {
                let p = dir.join(n.get_ref());
                match std::fs::read_to_string(&p) {
                    Ok(s) => Some(s),
                    Err(e) => {
                        return c.err(
                            "notes",
                            n.span(),
                            format!("cannot read {}: {e}", p.display()),
                        )
                    }
                }
            }
        };
        let workspace = match &raw.workspace {
            None => WorkspaceSpec::default(),
            Some(w) => {
                let samples = match &w.samples {
                    None => 2,
                    Some(s) => c.count("workspace.samples", s, 1, 64)?,
                };
                let convergence = match &w.convergence {
                    None => Vec::new(),
                    Some(v) => {
                        if v.get_ref().len() > MAX_CONVERGENCE {
                            return c.err(
                                "workspace.convergence",
                                v.span(),
                                format!(
                                    "at most {MAX_CONVERGENCE} samplings (got {})",
                                    v.get_ref().len()
                                ),
                            );
                        }
                        let mut out = Vec::new();
                        for &n in v.get_ref() {
                            if !(1..=64).contains(&n) {
                                return c.err(
                                    "workspace.convergence",
                                    v.span(),
                                    format!("entries must be integers in 1..=64 (got {n})"),
                                );
                            }
                            out.push(n as usize);
                        }
                        out
                    }
                };
                let slices = match &w.slices {
                    None => None,
                    Some(v) => {
                        if v.get_ref().len() > MAX_SLICES {
                            return c.err(
                                "workspace.slices",
                                v.span(),
                                format!("at most {MAX_SLICES} slices (got {})", v.get_ref().len()),
                            );
                        }
                        if v.get_ref().is_empty() || !v.get_ref().iter().all(|z| z.is_finite()) {
                            return c.err(
                                "workspace.slices",
                                v.span(),
                                "must be a non-empty list of finite heights",
                            );
                        }
                        Some(v.get_ref().clone())
                    }
                };
                WorkspaceSpec {
                    mode: w.mode.as_ref().map(|m| *m.get_ref()).unwrap_or_default(),
                    rpy: RpyBox {
                        roll: c.range("workspace.roll", &w.roll)?,
                        pitch: c.range("workspace.pitch", &w.pitch)?,
                        yaw: c.range("workspace.yaw", &w.yaw)?,
                    },
                    samples,
                    convergence,
                    azimuth: azimuth(&c, "workspace.azimuth", &w.azimuth, 32)?,
                    tolerance: c.tolerance("workspace.tolerance", &w.tolerance, 1e-3)?,
                    slices,
                    min_inverse_condition: 0.0,
                }
            }
        };
        let mut workspace = workspace;
        if let Some(v) = raw
            .constraints
            .as_ref()
            .and_then(|k| k.min_inverse_condition.as_ref())
        {
            workspace.min_inverse_condition = min_inverse_condition(&c, v)?;
        }
        let mut sweeps = Vec::new();
        for (k, s) in raw.sweep.iter().enumerate() {
            let f = |x: &str| format!("sweep[{k}].{x}");
            let sname = s.name.get_ref().trim().to_string();
            if sname.is_empty()
                || !sname
                    .chars()
                    .all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-')
            {
                return c.err(
                    f("name"),
                    s.name.span(),
                    "must be non-empty and use only letters, digits, '_' and '-'",
                );
            }
            if sweeps.iter().any(|x: &SweepSpec| x.name == sname) {
                return c.err(
                    f("name"),
                    s.name.span(),
                    format!("`{sname}` is used by another sweep"),
                );
            }
            let kind = *s.kind.get_ref();
            let values = s.values.get_ref().clone();
            if values.is_empty() || !values.iter().all(|v| v.is_finite()) {
                return c.err(
                    f("values"),
                    s.values.span(),
                    "must be a non-empty list of finite numbers",
                );
            }
            let bad = |msg: String| c.err::<()>(f("values"), s.values.span(), msg);
            match kind {
                SweepKind::JointAngle if values.iter().any(|&v| !(v > 0.0 && v <= 180.0)) => {
                    bad("joint-angle limits must be in (0, 180] degrees".into())?
                }
                SweepKind::PlateAngle if values.iter().any(|&v| !(v > 0.0 && v < 60.0)) => {
                    bad("plate angles alpha_p must be in (0, 60) degrees".into())?
                }
                SweepKind::RadiusRatio | SweepKind::Stroke if values.iter().any(|&v| v <= 0.0) => {
                    bad("values must be > 0".into())?
                }
                SweepKind::RotationZ if values.iter().any(|&v| v.abs() > 360.0) => {
                    bad("rotations must be within ±360 degrees".into())?
                }
                SweepKind::OrientationBox if values.iter().any(|&v| !(0.0..=90.0).contains(&v)) => {
                    bad("box half-ranges must be in [0, 90] degrees".into())?
                }
                _ => {}
            }
            let orientations = match &s.orientations {
                None => vec![[0.0, 0.0, 0.0]],
                Some(o) => {
                    if o.get_ref().is_empty()
                        || !o
                            .get_ref()
                            .iter()
                            .flatten()
                            .all(|x| x.is_finite() && x.abs() <= 180.0)
                    {
                        return c.err(
                            f("orientations"),
                            o.span(),
                            "must be a non-empty list of [roll, pitch, yaw] in degrees within ±180",
                        );
                    }
                    o.get_ref().clone()
                }
            };
            let constant = match (&s.constant, kind) {
                (Some(v), SweepKind::Stroke) => *v.get_ref(),
                (None, SweepKind::Stroke) => 1.5,
                (Some(v), _) => {
                    return c.err(f("C"), v.span(), "is only used by kind = \"stroke\"")
                }
                (None, _) => 0.0,
            };
            if kind == SweepKind::Stroke && values.iter().any(|&sv| sv + constant <= 0.0) {
                return c.err(
                    f("C"),
                    s.values.span(),
                    "gives Lmin = S + C <= 0 for some S (eq. 2.16)",
                );
            }
            let position = match (&s.position, kind) {
                (Some(v), SweepKind::RotationZ) => {
                    if !v.get_ref().iter().all(|x| x.is_finite()) {
                        return c.err(f("position"), v.span(), "must be finite");
                    }
                    *v.get_ref()
                }
                (None, SweepKind::RotationZ) => [0.0, 0.0, 5.0],
                (Some(v), _) => {
                    return c.err(
                        f("position"),
                        v.span(),
                        "is only used by kind = \"rotation_z\"",
                    )
                }
                (None, _) => [0.0, 0.0, 0.0],
            };
            let samples = match (&s.samples, kind) {
                (Some(n), SweepKind::OrientationBox) => c.count(&f("samples"), n, 1, 64)?,
                (None, _) => 2,
                (Some(n), _) => {
                    return c.err(
                        f("samples"),
                        n.span(),
                        "is only used by kind = \"orientation_box\"",
                    )
                }
            };
            sweeps.push(SweepSpec {
                name: sname,
                kind,
                values,
                orientations,
                mounting: s.mounting.as_ref().map(|m| *m.get_ref()),
                constant,
                position,
                azimuth: azimuth(&c, &f("azimuth"), &s.azimuth, 32)?,
                tolerance: c.tolerance(&f("tolerance"), &s.tolerance, 1e-2)?,
                samples,
            });
            if let Some(m) = &s.mounting {
                if *m.get_ref() == MountingKind::Explicit {
                    return c.err(
                        f("mounting"),
                        m.span(),
                        "must be \"normal\" or \"nominal\" in a sweep",
                    );
                }
            }
        }
        work_caps(&c, &raw, &workspace, &sweeps)?;
        let platform = Platform::from_file(&platform_file)?;
        // Every sweep point's platform and pose checked before any work,
        // with the platform's own rules, named by the sweep's field.
        for (k, (spec, raw_sweep)) in sweeps.iter().zip(&raw.sweep).enumerate() {
            let f = |x: &str| format!("sweep[{k}].{x}");
            if let Some(v) = &raw_sweep.constant {
                if !v.get_ref().is_finite() {
                    return c.err(
                        f("C"),
                        v.span(),
                        format!(
                            "must be a finite number (got {})",
                            crate::input::show(*v.get_ref())
                        ),
                    );
                }
            }
            if let (SweepKind::RotationZ, Some(v)) = (spec.kind, &raw_sweep.position) {
                let [x, y, z] = spec.position;
                if let Err((_, m)) = platform.check_pose_values(&[x, y, z, 0.0, 0.0, 0.0]) {
                    return c.err(f("position"), v.span(), m);
                }
            }
            for (j, &v) in spec.values.iter().enumerate() {
                if let Err(e) = crate::workspace::sweep::varied(&platform, spec, v) {
                    return c.err(
                        format!("sweep[{k}].values[{j}]"),
                        raw_sweep.values.span(),
                        format!(
                            "the value {} gives a platform that is not valid: {e}",
                            crate::input::show(v)
                        ),
                    );
                }
            }
        }
        // Slice heights where the plate centre can be: |z| within the
        // longest leg plus the platform's size (beyond, a slice is empty by
        // construction, and 1e308 would only draw an empty figure).
        if let (Some(zs), Some(w)) = (&workspace.slices, &raw.workspace) {
            let reach = platform.limits().l_max + platform.size();
            if let (Some(z), Some(span)) = (
                zs.iter().find(|z| z.abs() > reach),
                w.slices.as_ref().map(|v| v.span()),
            ) {
                return c.err(
                    "workspace.slices",
                    span,
                    format!(
                        "a slice height of {} lies outside every reachable height (|z| <= Lmax + platform size = {})",
                        crate::input::show(*z),
                        crate::input::show(reach)
                    ),
                );
            }
        }
        for (k, s) in raw.sweep.iter().enumerate() {
            if matches!(
                s.kind.get_ref(),
                SweepKind::PlateAngle | SweepKind::RadiusRatio
            ) && platform.generator().is_none()
            {
                return c.err(
                    format!("sweep[{k}].kind"),
                    s.kind.span(),
                    format!("needs a platform generated by eq. (2.1) (Rb, Rp, alpha_b, alpha_p); {} gives explicit joints", platform_file.display()),
                );
            }
        }
        Ok(Problem {
            name,
            platform,
            platform_file,
            notes,
            workspace,
            sweeps,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Problem, ProblemError> {
        Problem::from_toml_str(text, Path::new("problems/test.toml"))
    }

    #[test]
    fn shipped_problems_parse() {
        for f in [
            "problems/standard_workspace.toml",
            "problems/standard_box10.toml",
            "problems/standard_sweeps.toml",
        ] {
            let p = Problem::from_file(Path::new(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
            assert_eq!(p.platform.name(), "standard");
        }
        let s = Problem::from_file(Path::new("problems/standard_sweeps.toml")).unwrap();
        assert_eq!(s.sweeps.len(), 7);
        assert!(s.notes.is_some());
    }

    #[test]
    fn errors_name_file_field_and_line() {
        let e = parse("name = \"a\"\nplatform = \"standard.toml\"\n[workspace]\nsamples = 0\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("problems/test.toml:4")
                && e.contains("workspace.samples")
                && e.contains("1..=64"),
            "{e}"
        );
        let e =
            parse("name = \"a\"\nplatform = \"standard.toml\"\n[workspace]\nroll = [10.0, 0.0]\n")
                .unwrap_err()
                .to_string();
        assert!(e.contains(":4") && e.contains("workspace.roll"), "{e}");
        let e = parse("name = \"a\"\nplatform = \"standard.toml\"\nbogus = 1\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("problems/test.toml:3") && e.contains("bogus"),
            "{e}"
        );
        let e = parse("name = \"a\"\nplatform = \"missing.toml\"\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(":2") && e.contains("platform") && e.contains("missing.toml"),
            "{e}"
        );
        let e = parse("name = \"a\"\nplatform = \"standard.toml\"\n[[sweep]]\nname = \"s\"\nkind = \"joint_angle\"\nvalues = [30.0]\nC = 1.5\n").unwrap_err().to_string();
        assert!(e.contains(":7") && e.contains("sweep[0].C"), "{e}");
        let e = parse("name = \"a\"\nplatform = \"standard.toml\"\n[[sweep]]\nname = \"s\"\nkind = \"stroke\"\nvalues = [0.0]\n").unwrap_err().to_string();
        assert!(e.contains(":6") && e.contains("sweep[0].values"), "{e}");
        let e = parse("name = \"a\"\nplatform = \"standard.toml\"\n[constraints]\nmin_inverse_condition = 1.5\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(":4") && e.contains("constraints.min_inverse_condition"),
            "{e}"
        );
        let p = parse("name = \"a\"\nplatform = \"standard.toml\"\n[constraints]\nmin_inverse_condition = 0.05\n").unwrap();
        assert_eq!(p.workspace.min_inverse_condition, 0.05);
    }
}
