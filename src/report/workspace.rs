//! Report folders of the workspace commands (issue 3): the workspace of a
//! problem (sections coloured by the binding constraint, 3-D view, sampling
//! convergence) and the parameter sweeps of section 2.3.

use super::svg::{self, Cloud, Mark, Plot, Series};
use super::{Report, ReportError};
use crate::constraints::ConstraintKind;
use crate::workspace::problem::Problem;
use crate::workspace::sections::{section, Plane, SectionPoint};
use crate::workspace::sweep::{SweepKind, SweepResult};
use crate::workspace::{
    boundary_points, BoundaryPoint, ConvergencePoint, LineOptions, OrientationSet, VolumeResult,
    WorkspaceError,
};
use nalgebra::Vector3;
use std::path::{Path, PathBuf};

/// Errors of the workspace reports.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WorkspaceReportError {
    /// Writing failed.
    #[error(transparent)]
    Report(#[from] ReportError),
    /// A section could not be computed.
    #[error(transparent)]
    Workspace(#[from] WorkspaceError),
}

/// Constraint kinds in legend order, with their legend names.
pub const KINDS: [(ConstraintKind, &str); 5] = [
    (ConstraintKind::LegMax, "L = Lmax (upper dome)"),
    (ConstraintKind::BaseJoint, "base joint angle (cone)"),
    (ConstraintKind::PlateJoint, "plate joint angle (cone)"),
    (ConstraintKind::LegMin, "L = Lmin (bottom dome)"),
    (ConstraintKind::Interference, "link interference"),
];

fn kind_name(k: ConstraintKind) -> &'static str {
    match k {
        ConstraintKind::LegMin => "leg_min",
        ConstraintKind::LegMax => "leg_max",
        ConstraintKind::BaseJoint => "base_joint",
        ConstraintKind::PlateJoint => "plate_joint",
        ConstraintKind::Interference => "interference",
    }
}

fn categorised(points: &[SectionPoint]) -> Vec<Series> {
    KINDS
        .iter()
        .enumerate()
        .filter_map(|(c, &(k, name))| {
            let pts: Vec<(f64, f64)> = points
                .iter()
                .filter(|p| p.kind == k)
                .map(|p| (p.a, p.b))
                .collect();
            (!pts.is_empty()).then(|| {
                Series::new(name, pts)
                    .with_mark(Mark::Points)
                    .with_colour(c)
            })
        })
        .collect()
}

fn fmt(x: f64) -> String {
    format!("{x}")
}

/// Everything the workspace command computed.
#[derive(Debug, Clone)]
pub struct WorkspaceRun {
    /// The orientation set used.
    pub set: OrientationSet,
    /// The volume result.
    pub result: VolumeResult,
    /// The sampling study (may be empty).
    pub convergence: Vec<ConvergencePoint>,
}

/// Write the workspace section of `reports/<name>/` (or `out`): XY slices,
/// XZ and YZ sections, a 3-D view, the sampling convergence, with CSV data.
pub fn write_workspace_report(
    problem: &Problem,
    run: &WorkspaceRun,
    out: &Path,
) -> Result<PathBuf, WorkspaceReportError> {
    let p = &problem.platform;
    let u = p.units().as_str();
    let r = &run.result;
    let mut rep = Report::new(out, "workspace", "Workspace (stewart-opt workspace)")?;
    let w = &problem.workspace;
    let s = &r.boundary_share;
    rep.text(&format!(
        "Platform `{}` ({} mounting), orientation box roll {:?}°, pitch {:?}°, yaw {:?}° sampled with {} value(s) per axis \
         ({} orientation(s), mode `{}`).\n\n\
         * volume **{:.6} ± {:.2e} {u}³** (relative {:.1e}; exact-line method, {} rays, {} polar panels, {} azimuths)\n\
         * z from {:.4} to {:.4} {u}\n\
         * boundary area bound by: Lmax dome {:.1}%, base joint cones {:.1}%, plate joint cones {:.1}%, Lmin dome {:.1}%, interference {:.1}%\n",
        p.name(),
        p.mounting(),
        w.rpy.roll,
        w.rpy.pitch,
        w.rpy.yaw,
        w.samples,
        run.set.rotations.len(),
        serde_json::to_value(run.set.mode)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default(),
        r.volume,
        r.volume_error,
        if r.volume > 0.0 { r.volume_error / r.volume } else { 0.0 },
        r.rays,
        r.panels,
        r.azimuth,
        r.z_min,
        r.z_max,
        100.0 * s.leg_max,
        100.0 * s.base_joint,
        100.0 * s.plate_joint,
        100.0 * s.leg_min,
        100.0 * s.interference
    ));
    rep.json(
        "workspace.json",
        &serde_json::to_value(r).map_err(|e| ReportError::Data(e.to_string()))?,
        "the volume result: volume, error estimate, z-range, boundary shares, resolution",
    )?;
    let lines = LineOptions::default();
    let c = Vector3::from(r.centre);
    if r.volume > 0.0 {
        let heights = match &w.slices {
            Some(h) => h.clone(),
            None => (1..=5)
                .map(|k| r.z_min + (r.z_max - r.z_min) * k as f64 / 6.0)
                .collect(),
        };
        let mut rows = Vec::new();
        let mut slice_plot = Plot::new(
            format!("XY slices of the workspace of {}", p.name()),
            format!("x ({u})"),
            format!("y ({u})"),
        )
        .colour_label(format!("slice height z ({u})"));
        slice_plot.equal_aspect = true;
        for (k, &z) in heights.iter().enumerate() {
            let (pts, area) = section(p, &run.set, Plane::Xy(z), 160, &lines)?;
            let mut plot = Plot::new(
                format!(
                    "XY slice at z = {} {u} (area {} {u}²)",
                    svg::show(z),
                    svg::show(area)
                ),
                format!("x ({u})"),
                format!("y ({u})"),
            );
            plot.equal_aspect = true;
            plot.series = categorised(&pts);
            let name = format!("slice_xy_{k}.svg");
            rep.plot(&name, &plot, &format!("boundary of the XY slice at z = {z:.4} {u}, coloured by the binding constraint (data: slices_xy.csv)"))?;
            // heights are continuous: the colour map and its bar, no legend
            slice_plot.series.push(
                Series::points("", pts.iter().map(|q| (q.a, q.b)).collect())
                    .with_value(z)
                    .with_size(2),
            );
            rows.extend(pts.iter().map(|q| {
                vec![
                    fmt(z),
                    fmt(q.a),
                    fmt(q.b),
                    kind_name(q.kind).into(),
                    q.index.to_string(),
                ]
            }));
        }
        rep.plot(
            "slices_xy.svg",
            &slice_plot,
            "all XY slices on one plot, coloured by height (Fig. 2.8b style)",
        )?;
        rep.csv(
            "slices_xy.csv",
            &["z", "x", "y", "constraint", "leg"],
            rows,
            "boundary points of the XY slices with the binding constraint and leg",
        )?;
        for (plane, name, a, b, what) in [
            (
                Plane::Xz(c.y),
                "section_xz",
                "x",
                "z",
                format!("y = {}", svg::show(c.y)),
            ),
            (
                Plane::Yz(c.x),
                "section_yz",
                "y",
                "z",
                format!("x = {}", svg::show(c.x)),
            ),
        ] {
            let (pts, area) = section(p, &run.set, plane, 200, &lines)?;
            let mut plot = Plot::new(
                format!(
                    "{} section at {what} {u} (area {} {u}²)",
                    name[8..].to_uppercase(),
                    svg::show(area)
                ),
                format!("{a} ({u})"),
                format!("{b} ({u})"),
            );
            plot.equal_aspect = true;
            plot.series = categorised(&pts);
            rep.plot(&format!("{name}.svg"), &plot, &format!("boundary of the section at {what} {u} through the ray centre, coloured by the binding constraint (Fig. 2.8a style)"))?;
            rep.csv(
                &format!("{name}.csv"),
                &[a, b, "constraint", "leg"],
                pts.iter().map(|q| {
                    vec![
                        fmt(q.a),
                        fmt(q.b),
                        kind_name(q.kind).into(),
                        q.index.to_string(),
                    ]
                }),
                &format!("boundary points of the {what} section"),
            )?;
        }
        let pts: Vec<BoundaryPoint> = boundary_points(p, &run.set, &c, 48, &lines)?;
        let clouds: Vec<Cloud> = KINDS
            .iter()
            .enumerate()
            .filter_map(|(c, &(k, name))| {
                let v: Vec<[f64; 3]> = pts
                    .iter()
                    .filter(|q| q.kind == k)
                    .map(|q| q.position)
                    .collect();
                (!v.is_empty()).then(|| Cloud {
                    name: name.into(),
                    points: v,
                    colour: Some(c),
                })
            })
            .collect();
        let s3 = svg::view_3d(
            &format!("Workspace boundary of {} (3-D view)", p.name()),
            &clouds,
            30.0,
            20.0,
            u,
        )?;
        rep.file("boundary_3d.svg", s3.as_bytes(), "3-D view of the boundary points met by rays from the centre, coloured by the binding constraint (Fig. 2.8a/c style)")?;
        rep.csv(
            "boundary_3d.csv",
            &["x", "y", "z", "constraint", "leg"],
            pts.iter().map(|q| {
                vec![
                    fmt(q.position[0]),
                    fmt(q.position[1]),
                    fmt(q.position[2]),
                    kind_name(q.kind).into(),
                    q.index.to_string(),
                ]
            }),
            "boundary points of the 3-D view",
        )?;
    }
    if !run.convergence.is_empty() {
        let pts: Vec<(f64, f64)> = run
            .convergence
            .iter()
            .map(|c| (c.n as f64, c.volume))
            .collect();
        // the differences between samplings against the stated error: bars
        let plot = Plot::new(
            "Volume vs orientation samples per axis (bars: ± the stated error)",
            "samples per axis n (n³ orientations)",
            format!("volume ({u}³)"),
        )
        .linear_y()
        .with(
            Series::points("dexterous volume ± error estimate", pts)
                .with_errors(run.convergence.iter().map(|c| c.volume_error).collect()),
        );
        rep.plot(
            "convergence.svg",
            &plot,
            "workspace volume of the orientation box against the sampling n per axis",
        )?;
        rep.csv(
            "convergence.csv",
            &[
                "n",
                "orientations",
                "volume",
                "volume_error",
                "relative_change",
            ],
            run.convergence.iter().map(|c| {
                vec![
                    c.n.to_string(),
                    c.orientations.to_string(),
                    fmt(c.volume),
                    fmt(c.volume_error),
                    fmt(c.relative_change),
                ]
            }),
            "the sampling convergence study; relative_change is against the densest sampling",
        )?;
        let mut t = String::from("\nOrientation sampling study (end points included, so n = 2 is the box's eight vertices):\n\n| n | orientations | volume | error | change vs densest |\n|---|---|---|---|---|\n");
        for c in &run.convergence {
            t.push_str(&format!(
                "| {} | {} | {:.6} | {:.1e} | {:.1e} |\n",
                c.n, c.orientations, c.volume, c.volume_error, c.relative_change
            ));
        }
        rep.text(&t);
    }
    Ok(rep.finish(
        &format!("Reports of problem `{}`", problem.name),
        problem.notes.as_deref(),
    )?)
}

/// Write one sweep (figure, CSV, JSON) into the sweep section of the report.
pub fn write_sweep_report(
    problem: &Problem,
    results: &[SweepResult],
    out: &Path,
) -> Result<PathBuf, WorkspaceReportError> {
    let mut rep = Report::new(out, "sweep", "Parameter studies (stewart-opt sweep)")?;
    let mut text = String::new();
    for r in results {
        let mounting = problem
            .sweeps
            .iter()
            .find(|s| s.name == r.name)
            .and_then(|s| s.mounting)
            .unwrap_or(problem.platform.mounting());
        let mut plot = Plot::new(
            format!("{}: {}, {mounting} mounting", r.name, kind_title(r.kind)),
            r.x_label.clone(),
            r.y_label.clone(),
        );
        if r.kind == SweepKind::Stroke {
            // a power law is a straight line on log–log axes
            plot = plot.log_x().log_y();
        }
        for s in &r.series {
            let mark = if s.name.contains('=') && r.kind == SweepKind::RotationZ {
                Mark::Line
            } else {
                Mark::LinePoints
            };
            plot.series.push(
                Series::new(
                    s.name.clone(),
                    s.points.iter().map(|p| (p.x, p.y)).collect(),
                )
                .with_mark(mark),
            );
        }
        if let Some(f) = r.fit {
            // over the points the fit used (positive volumes)
            let xs: Vec<f64> = r.series[0]
                .points
                .iter()
                .filter(|p| p.x > 0.0 && p.y > 0.0)
                .map(|p| p.x)
                .collect();
            let (lo, hi) = (
                xs.iter().copied().fold(f64::INFINITY, f64::min),
                xs.iter().copied().fold(0.0, f64::max),
            );
            if lo < hi {
                // the fitted law over the swept range (straight on log–log)
                plot.series.push(
                    Series::new(
                        format!(
                            "fit V = {}·S^{}",
                            svg::show(f.prefactor),
                            svg::show(f.exponent)
                        ),
                        [lo, hi]
                            .iter()
                            .map(|&x| (x, f.prefactor * x.powf(f.exponent)))
                            .collect(),
                    )
                    .with_mark(Mark::Line),
                );
            }
        }
        let description = format!("{} (data: {}.csv)", kind_title(r.kind), r.name);
        if r.kind == SweepKind::RotationZ && plot.series.len() == 6 {
            // one quantity per axis: distances, leg lengths, joint angles
            let u = problem.platform.units().as_str();
            let panel = |k: usize, what: &str, unit: &str| {
                let mut p = Plot::new(what, r.x_label.clone(), format!("{what} ({unit})"));
                p.series = plot.series[2 * k..2 * k + 2].to_vec();
                for (j, s) in p.series.iter_mut().enumerate() {
                    s.colour = Some(2 * k + j);
                }
                p.linear_y()
            };
            let panels = [
                panel(0, "link distance", u),
                panel(1, "leg length", u),
                panel(2, "joint angle", "deg"),
            ];
            let svg = svg::render_panels(&plot.title, &panels)?;
            rep.file(&format!("{}.svg", r.name), svg.as_bytes(), &description)?;
        } else {
            rep.plot(&format!("{}.svg", r.name), &plot, &description)?;
        }
        let mut rows = Vec::new();
        for s in &r.series {
            for p in &s.points {
                rows.push(vec![s.name.clone(), fmt(p.x), fmt(p.y), fmt(p.error)]);
            }
        }
        rep.csv(
            &format!("{}.csv", r.name),
            &["series", "x", "y", "error"],
            rows,
            &format!(
                "data of {}.svg: {} against {}",
                r.name, r.y_label, r.x_label
            ),
        )?;
        rep.json(
            &format!("{}.json", r.name),
            &serde_json::to_value(r).map_err(|e| ReportError::Data(e.to_string()))?,
            &format!("the full result of sweep {}", r.name),
        )?;
        text.push_str(&format!("* `{}`: {}", r.name, kind_title(r.kind)));
        if let Some(f) = r.fit {
            text.push_str(&format!(
                "; fitted V ≈ {:.4}·S^{:.3}",
                f.prefactor, f.exponent
            ));
        }
        if let Some(v) = r.first_violation_deg {
            let show =
                |x: Option<f64>| x.map(|d| format!("{d}°")).unwrap_or_else(|| "never".into());
            text.push_str(&format!(
                "; first violation: interference {}, leg length {}, joint angle {}",
                show(v[0]),
                show(v[1]),
                show(v[2])
            ));
        }
        text.push('\n');
    }
    rep.text(&text);
    merge_sweeps(&mut rep, problem, results);
    Ok(rep.finish(
        &format!("Reports of problem `{}`", problem.name),
        problem.notes.as_deref(),
    )?)
}

/// A run of some of the problem's sweeps (`sweep --only NAME`) keeps the
/// other sweeps of the folder's index: their files and text lines stay
/// listed, in the problem file's order, with this run's sweeps replaced.
/// A full run lists exactly its own sweeps (what an earlier run listed for
/// a sweep no longer in the problem file is dropped from the index).
fn merge_sweeps(rep: &mut Report, problem: &Problem, results: &[SweepResult]) {
    let ran = |n: &str| results.iter().any(|r| r.name == n);
    if problem.sweeps.iter().all(|s| ran(&s.name)) {
        return;
    }
    let Some(old) = rep.previous() else {
        return;
    };
    let new = rep.section().clone();
    let owner = |file: &str, name: &str| {
        [".svg", ".csv", ".json"]
            .iter()
            .any(|e| file == format!("{name}{e}"))
    };
    let line_of = |text: &str, name: &str| {
        text.lines()
            .find(|l| l.starts_with(&format!("* `{name}`:")))
            .map(str::to_string)
    };
    let mut entries = Vec::new();
    let mut text = String::new();
    for s in &problem.sweeps {
        let from = if ran(&s.name) { &new } else { &old };
        entries.extend(
            from.entries
                .iter()
                .filter(|e| owner(&e.file, &s.name))
                .cloned(),
        );
        if let Some(l) = line_of(&from.text, &s.name) {
            text.push_str(&l);
            text.push('\n');
        }
    }
    rep.set_contents(text, entries);
}

fn kind_title(k: SweepKind) -> &'static str {
    match k {
        SweepKind::JointAngle => "workspace volume vs joint angle limit (Figs. 2.9, 2.11)",
        SweepKind::Stroke => "workspace volume vs stroke, Lmin = S + C, Lmax = 2S + C (Fig. 2.13)",
        SweepKind::RotationZ => "constraints vs rotation about Z at a fixed position (Fig. 2.14)",
        SweepKind::PlateAngle => "workspace volume vs plate joint angle (Fig. 2.15)",
        SweepKind::RadiusRatio => "workspace volume vs Rb/Rp (Fig. 2.16)",
        SweepKind::OrientationBox => "dexterous workspace volume vs orientation box (Figs. 2.8c-f)",
    }
}
