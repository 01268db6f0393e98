//! The accuracy report folder (section 4.2): figures like the dissertation's
//! 4.2–4.4 along each trajectory, the Monte Carlo against first-order
//! propagation, a map of the error over the grid's workspace slice, the
//! data behind them, and the comparison with the dissertation's
//! conclusions rendered from [`AccuracyFindings`].
//!
//! Lengths are shown in [`error_unit`] of the platform's unit (inches for
//! inch and foot platforms, as the dissertation; millimetres for metric
//! ones), angles in degrees; `summary.json` keeps the platform's unit and
//! says so. A statistic over no converged draw is shown as `—` (and left
//! out of figures), never as a number.

use super::svg::{Mark, Plot, Series};
use super::{Report, ReportError};
use crate::pose::PoseDeviation;
use crate::poses::PoseSet;
use crate::tolerance::findings::{grid_index, relative_margins, trajectory_indices};
use crate::tolerance::{
    AccuracyFindings, AccuracyResult, ErrorSource, FirstOrder, SourceResult, ToleranceProblem,
};
use crate::units::Unit;
use serde_json::json;
use std::fmt::Write as _;
use std::path::PathBuf;

/// The unit deviations are shown in: inches for inch/foot platforms (as the
/// dissertation), millimetres for metric ones.
pub fn error_unit(u: Unit) -> Unit {
    match u {
        Unit::Ft | Unit::In => Unit::In,
        Unit::Mm | Unit::M => Unit::Mm,
    }
}

/// Everything the report shows.
#[derive(Debug, Clone, Copy)]
pub struct AccuracyRun<'a> {
    /// The problem.
    pub problem: &'a ToleranceProblem,
    /// The pose sets the study ran on.
    pub sets: &'a [PoseSet],
    /// Its results.
    pub mc: &'a AccuracyResult,
    /// First-order propagation (all sources) at every pose of every set.
    pub first: &'a [Vec<FirstOrder>],
    /// The findings of the run.
    pub findings: &'a AccuracyFindings,
}

fn axis_label(set: &PoseSet, unit: Unit) -> String {
    format!(
        "end-effector position along the {} trajectory [{unit}]",
        set.name
    )
}

fn along(set: &PoseSet, k: usize) -> f64 {
    set.travel_coordinate(k).unwrap_or(0.0)
}

/// `v` with `d` decimals, or `—` for a statistic of an empty set.
fn opt(v: Option<f64>, d: usize) -> String {
    match v {
        Some(v) if v.is_finite() => format!("{v:.d$}"),
        _ => "—".to_string(),
    }
}

fn cell(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite())
        .map(|x| x.to_string())
        .unwrap_or_default()
}

/// rms `dl` at pose `k` of set `i`, if any draw converged there.
fn rms_dl(s: &SourceResult, i: usize, k: usize) -> Option<f64> {
    s.sets[i].stats[k].rms(3)
}

/// Write the report into `out` (checked before the computation, see
/// [`super::OutputDir::check`]); returns the folder.
pub fn write_accuracy_report(
    run: &AccuracyRun,
    out: &super::OutputDir,
) -> Result<PathBuf, ReportError> {
    let AccuracyRun {
        problem,
        sets,
        mc,
        first,
        findings,
    } = *run;
    let platform = &problem.platform;
    let unit = platform.units();
    let eu = error_unit(unit);
    let lf = unit.factor_to(eu);
    let mut report = Report::in_dir(
        out,
        "accuracy",
        "Accuracy under manufacturing tolerances (section 4.2)",
    )?;
    let src = |s: ErrorSource| {
        mc.source(s)
            .ok_or_else(|| ReportError::Data(format!("source {} was not run", s.name())))
    };
    for s in ErrorSource::EVERY {
        src(s)?;
    }
    let src = |s: ErrorSource| mc.source(s).expect("checked above");
    let trajectories = trajectory_indices(sets);
    let grid = grid_index(sets);

    // Figure 4.2: maximum position error over the draws, per source, along each trajectory.
    for &i in &trajectories {
        let set = &sets[i];
        let mut plot = Plot::new(
            format!(
                "max translation error dl over {} draws, per source ({} trajectory)",
                mc.draws, set.name
            ),
            axis_label(set, unit),
            format!("max dl [{eu}]"),
        );
        for s in &mc.sources {
            let pts = (0..set.poses.len())
                .filter_map(|k| {
                    s.sets[i].stats[k]
                        .max_abs(3)
                        .map(|v| (along(set, k), v * lf))
                })
                .collect();
            plot = plot.with(Series::new(s.source.name(), pts));
        }
        report.plot(
            &format!("fig4_2_sources_{}.svg", set.name),
            &plot,
            &format!("Like the seed's Fig. 4.2: largest translation error dl over the draws for each error source, along the {} trajectory.", set.name),
        )?;
    }
    // Figures 4.3 (base) and 4.4 (all): one realisation (draw 0) along each trajectory.
    for (fig, source) in [
        ("fig4_3_base", ErrorSource::Base),
        ("fig4_4_all", ErrorSource::All),
    ] {
        let s = src(source);
        for &i in &trajectories {
            let set = &sets[i];
            let ex = &s.sets[i].example;
            let comp = |f: &dyn Fn(&PoseDeviation) -> f64| -> Vec<(f64, f64)> {
                (0..set.poses.len())
                    .filter_map(|k| ex[k].as_ref().map(|e| (along(set, k), f(e))))
                    .collect()
            };
            let t = Plot::new(
                format!(
                    "translation error, {} tolerances, draw 0 ({} trajectory)",
                    source.name(),
                    set.name
                ),
                axis_label(set, unit),
                format!("error [{eu}]"),
            )
            .with(Series::new("dx", comp(&|e| e.dx * lf)))
            .with(Series::new("dy", comp(&|e| e.dy * lf)))
            .with(Series::new("dz", comp(&|e| e.dz * lf)))
            .with(Series::new("dl", comp(&|e| e.dl * lf)));
            report.plot(
                &format!("{fig}_translation_{}.svg", set.name),
                &t,
                &format!("Like the seed's Fig. {}: dx, dy, dz, dl of one draw ({} tolerances) along the {} trajectory.", if source == ErrorSource::Base { "4.3" } else { "4.4" }, source.name(), set.name),
            )?;
            let r = Plot::new(
                format!(
                    "orientation error, {} tolerances, draw 0 ({} trajectory)",
                    source.name(),
                    set.name
                ),
                axis_label(set, unit),
                "error [deg]",
            )
            .with(Series::new(
                "dR (about Z)",
                comp(&|e| e.d_roll.to_degrees()),
            ))
            .with(Series::new(
                "dP (about Y)",
                comp(&|e| e.d_pitch.to_degrees()),
            ))
            .with(Series::new("dY (about X)", comp(&|e| e.d_yaw.to_degrees())));
            report.plot(
                &format!("{fig}_orientation_{}.svg", set.name),
                &r,
                &format!(
                    "Like the seed's Fig. {}: dR, dP, dY of the same draw along the {} trajectory.",
                    if source == ErrorSource::Base {
                        "4.3"
                    } else {
                        "4.4"
                    },
                    set.name
                ),
            )?;
        }
    }
    // Monte Carlo against first order along the trajectories (all sources).
    for &i in &trajectories {
        let set = &sets[i];
        let all = src(ErrorSource::All);
        let plot = Plot::new(
            format!(
                "rms dl: Monte Carlo vs first order, all sources ({} trajectory)",
                set.name
            ),
            axis_label(set, unit),
            format!("rms dl [{eu}]"),
        )
        .with(Series::new(
            format!("Monte Carlo ({} draws)", mc.draws),
            (0..set.poses.len())
                .filter_map(|k| rms_dl(all, i, k).map(|v| (along(set, k), v * lf)))
                .collect(),
        ))
        .with(
            Series::new(
                "first order",
                (0..set.poses.len())
                    .map(|k| (along(set, k), first[i][k].std[3] * lf))
                    .collect(),
            )
            .with_mark(Mark::Line),
        );
        report.plot(&format!("first_order_{}.svg", set.name), &plot, &format!("rms translation error over the draws against the first-order propagation J Σ Jᵀ, along the {} trajectory.", set.name))?;
    }
    // The map over the workspace slice, and error against the distance to the boundary.
    if let Some(g) = grid {
        let set = &sets[g];
        let all = src(ErrorSource::All);
        let values: Vec<Option<f64>> = (0..set.poses.len())
            .map(|k| rms_dl(all, g, k).map(|v| v * lf))
            .collect();
        // a continuous value: the colour map with its bar
        let mut map = Plot::new(
            format!(
                "rms dl over the workspace slice z = {} {unit} (all sources)",
                super::svg::show(set.poses.first().map(|p| p.position.z).unwrap_or(0.0))
            ),
            format!("x [{unit}]"),
            format!("y [{unit}]"),
        )
        .colour_label(format!("rms dl [{eu}]"));
        map.equal_aspect = true;
        let ks: Vec<usize> = (0..set.poses.len())
            .filter(|&k| values[k].is_some())
            .collect();
        map = map.with(
            Series::points(
                "",
                ks.iter()
                    .map(|&k| (set.poses[k].position.x, set.poses[k].position.y))
                    .collect(),
            )
            .with_values(ks.iter().filter_map(|&k| values[k]).collect()),
        );
        report.plot("map_rms_dl.svg", &map, "Map of the rms translation error (all sources) over the workspace slice of the grid, on a continuous colour scale (where it is largest: see the table above).")?;
        let margins = relative_margins(platform, set);
        let scatter = Plot::new(
            "rms dl against the relative margin of the binding constraint (grid)",
            "relative margin of the binding constraint (0 = workspace boundary)",
            format!("rms dl [{eu}]"),
        )
        .with(
            Series::new(
                "grid poses",
                margins
                    .iter()
                    .zip(&values)
                    .filter_map(|(m, v)| v.map(|v| (*m, v)))
                    .collect(),
            )
            .with_mark(Mark::Points),
        );
        report.plot("map_margin.svg", &scatter, "The same errors against the distance to the workspace boundary (relative margin of the binding constraint).")?;
        report.csv(
            "grid.csv",
            &["x", "y", "z", "relative_margin", "rms_dl", "max_dl", "first_order_rms_dl", "max_abs_angle_deg", "converged_draws", "failed_draws"],
            (0..set.poses.len()).map(|k| {
                let st = &all.sets[g].stats[k];
                let p = set.poses[k].position;
                vec![
                    p.x.to_string(),
                    p.y.to_string(),
                    p.z.to_string(),
                    margins[k].to_string(),
                    cell(st.rms(3).map(|v| v * lf)),
                    cell(st.max_abs(3).map(|v| v * lf)),
                    (first[g][k].std[3] * lf).to_string(),
                    cell(st.errors.as_ref().map(|e| e.max_abs[4].max(e.max_abs[5]).max(e.max_abs[6]).to_degrees())),
                    st.count.to_string(),
                    st.failures.to_string(),
                ]
            }),
            &format!("The grid map's data: pose, relative margin, rms / max dl ({eu}) over the converged draws (empty where none converged), first-order rms dl, largest angle error (deg), converged and failed draws; all sources."),
        )?;
    }
    // Data of every source, set and pose.
    let mut rows = Vec::new();
    for s in &mc.sources {
        for (i, set) in sets.iter().enumerate() {
            for (k, pose) in set.poses.iter().enumerate() {
                let st = &s.sets[i].stats[k];
                let a = pose.to_array_deg();
                let mut r = vec![s.source.name().to_string(), set.name.clone(), k.to_string()];
                r.extend(a.iter().map(|v| v.to_string()));
                for c in 0..7 {
                    let f = if c < 4 { lf } else { 1f64.to_degrees() };
                    r.push(cell(st.rms(c).map(|v| v * f)));
                    r.push(cell(st.max_abs(c).map(|v| v * f)));
                }
                r.push(st.failures.to_string());
                rows.push(r);
            }
        }
    }
    let mut header = vec![
        "source",
        "set",
        "index",
        "x",
        "y",
        "z",
        "roll_deg",
        "pitch_deg",
        "yaw_deg",
    ];
    let names = ["dx", "dy", "dz", "dl", "dR_deg", "dP_deg", "dY_deg"];
    let cols: Vec<String> = names
        .iter()
        .flat_map(|n| [format!("rms_{n}"), format!("max_abs_{n}")])
        .collect();
    header.extend(cols.iter().map(|s| s.as_str()));
    header.push("failures");
    report.csv("errors.csv", &header, rows, &format!("Every source, pose set and pose: rms and largest |error| over the converged draws (lengths in {eu}, angles in degrees; empty where no draw converged) and FK failures."))?;

    report.text(&markdown(run, eu, lf));
    let deg = |m: &[f64; 7]| -> [f64; 7] {
        std::array::from_fn(|c| if c < 4 { m[c] } else { m[c].to_degrees() })
    };
    let t = &mc.tolerances;
    report.json(
        "summary.json",
        &json!({
            "draws": mc.draws, "seed": mc.rng_seed,
            "length_unit": unit.as_str(), "angle_unit": "deg",
            "tolerances": {
                "joint_length": t.joint_length, "joint_angle_deg": t.joint_angle.to_degrees(),
                "plate": t.plate, "base_a": t.base_a, "base_d": t.base_d,
                "base_alpha_deg": t.base_alpha.to_degrees(), "base_theta_deg": t.base_theta.to_degrees(),
                "offset": t.offset,
            },
            "max_abs_components": PoseDeviation::NAMES,
            "sources": mc.sources.iter().map(|s| json!({
                "source": s.source.name(),
                "max_abs": s.max_abs.as_ref().map(deg),
                "evaluations": s.evaluations,
                "failures": s.failures,
                "failed_draws": s.failed_draws,
                "empty_poses": s.empty_poses,
                "first_failure": s.first_failure,
            })).collect::<Vec<_>>(),
            "findings": findings,
        }),
        &format!("Largest |dx|, |dy|, |dz|, dl ({unit}, the platform's unit) and |dR|, |dP|, |dY| (degrees) of each source over every converged pose and draw (null if none converged), the failure counts, the tolerances (lengths in {unit}, angles in degrees) and the findings (lengths in {unit}, angles in degrees)."),
    )?;
    report.finish(&format!("Platform {}", platform.name()), None)
}

/// The section's text: settings, the table per source and the comparison
/// with the dissertation's conclusions.
fn markdown(run: &AccuracyRun, eu: Unit, lf: f64) -> String {
    let AccuracyRun {
        problem,
        sets,
        mc,
        findings,
        ..
    } = *run;
    let platform = &problem.platform;
    let unit = platform.units();
    let f = |s: ErrorSource| findings.source(s);
    let len = |v: Option<f64>| v.map(|v| v * lf);
    let mut text = String::new();
    let t = &problem.tolerances;
    let _ = writeln!(
        text,
        "Platform `{}` ({unit}); {} draws, seed {}; tolerances (half-widths of uniform distributions): joint D-H lengths {:.4} {eu}, joint angles {:.3}°, plate joints {:.4} {eu}, base a0 {:.4} {eu}, d0 {:.4} {eu}, α0 {:.3}°, θ0 {:.3}°, offsets {:.4} {eu}.\n",
        platform.name(),
        mc.draws,
        mc.rng_seed,
        t.joint_length * lf,
        t.joint_angle.to_degrees(),
        t.plate * lf,
        t.base_a * lf,
        t.base_d * lf,
        t.base_alpha.to_degrees(),
        t.base_theta.to_degrees(),
        t.offset * lf
    );
    let _ = writeln!(
        text,
        "Commanded poses: {}. Readings come from the nominal inverse kinematics; the reached pose from the general forward kinematics with the drawn parameters (started at the commanded pose); the error is that of eqs. (5.5)–(5.7) in the plate frame of the commanded pose (dR, dP, dY about Z, Y, X).\n",
        sets.iter().map(|s| format!("{} ({} poses, {} outside the workspace left out)", s.name, s.poses.len(), s.infeasible)).collect::<Vec<_>>().join(", ")
    );
    let _ = writeln!(
        text,
        "| source | max dl, all poses [{eu}] | max angle, all poses [deg] | max dl on trajectories [{eu}] | max angle on trajectories [deg] | draw 0: max dl on trajectories [{eu}] | draw 0: max angle on trajectories [deg] | FK failures |\n|---|---|---|---|---|---|---|---|"
    );
    for s in ErrorSource::EVERY {
        let Some(x) = f(s) else { continue };
        let _ = writeln!(
            text,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            s.name(),
            opt(len(x.max_dl), 4),
            opt(x.max_angle_deg, 4),
            opt(len(x.max_dl_trajectories), 4),
            opt(x.max_angle_trajectories_deg, 4),
            opt(len(x.draw0_max_dl_trajectories), 4),
            opt(x.draw0_max_angle_trajectories_deg, 4),
            x.failures
        );
    }
    let _ = writeln!(text, "\n\"all poses\" covers the trajectories and the grid over every draw; draw 0 is one realisation, as in each of the seed's figures.");
    let failing: Vec<&_> = findings.sources.iter().filter(|x| x.failures > 0).collect();
    if !failing.is_empty() {
        let _ = writeln!(
            text,
            "\n**Failed forward kinematics** (statistics are over the converged solves only; `—` where none converged): {}.",
            failing
                .iter()
                .map(|x| format!(
                    "{}: {} of {} solves failed, in {} of {} draws; {} poses without a converged draw{}",
                    x.source.name(),
                    x.failures,
                    x.evaluations,
                    x.failed_draws,
                    mc.draws,
                    x.empty_poses,
                    mc.source(x.source)
                        .and_then(|s| s.first_failure.as_ref())
                        .map(|f| format!(" (first: draw {}, {} pose {}: {})", f.draw, f.set, f.pose, f.reason.replace('|', "/")))
                        .unwrap_or_default()
                ))
                .collect::<Vec<_>>()
                .join("; ")
        );
    }
    let base = f(ErrorSource::Base);
    let base_dl = base.and_then(|b| b.max_dl);
    let _ = writeln!(
        text,
        "\n### Against the seed's conclusions\n\n| finding | seed | this run |\n|---|---|---|"
    );
    let _ = writeln!(
        text,
        "| base tolerance dominates (Fig. 4.2) | base errors \"significantly larger\" than the other sources | max dl: base {} {eu}; next largest source {} {eu} (ratio {}) |",
        opt(len(findings.base_dominance.as_ref().map(|d| d.base_max_dl)), 4),
        opt(len(findings.base_dominance.as_ref().map(|d| d.next_max_dl)), 4),
        opt(findings.base_dominance.as_ref().and_then(|d| d.ratio), 1),
    );
    let _ = writeln!(
        text,
        "| translation error for the quarter-inch base tolerance (Fig. 4.3) | about 1 in (maximum) | draw 0 along the trajectories: {} {eu}; every draw along the trajectories: {} {eu}; every draw and pose (with the grid): {} {eu} |",
        opt(len(base.and_then(|b| b.draw0_max_dl_trajectories)), 4),
        opt(len(base.and_then(|b| b.max_dl_trajectories)), 4),
        opt(len(base_dl), 4)
    );
    let _ = writeln!(
        text,
        "| orientation error for the base tolerance (Fig. 4.3) | about 5° (maximum) | draw 0 along the trajectories: {}°; every draw along the trajectories: {}°; every draw and pose (with the grid): {}° |",
        opt(base.and_then(|b| b.draw0_max_angle_trajectories_deg), 4),
        opt(base.and_then(|b| b.max_angle_trajectories_deg), 4),
        opt(base.and_then(|b| b.max_angle_deg), 4)
    );
    let _ = writeln!(
        text,
        "| orientation errors change sign along a trajectory (\"rocking\") | yes | sign changes of dR, dP, dY in draw 0 (base): {} |",
        findings
            .rocking
            .iter()
            .map(|r| format!("{} {}", r.set, r.changes))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let joints = f(ErrorSource::Joints);
    let _ = writeln!(
        text,
        "| joint errors negligible (conclusion 4) | negligible against the other errors | max dl joints {} {eu} = {}% of base; max angle {}° |",
        opt(len(joints.and_then(|j| j.max_dl)), 5),
        opt(findings.joints_share_of_base.map(|r| 100.0 * r), 1),
        opt(joints.and_then(|j| j.max_angle_deg), 5)
    );
    let all = f(ErrorSource::All);
    let _ = writeln!(
        text,
        "| all sources together (Fig. 4.4) | of the order of the base errors | max dl all {} {eu} ({}× base), max angle {}° |",
        opt(len(all.and_then(|a| a.max_dl)), 4),
        opt(findings.all_over_base, 2),
        opt(all.and_then(|a| a.max_angle_deg), 4)
    );
    if let Some(b) = &findings.boundary {
        let _ = writeln!(
            text,
            "| largest errors at the workspace boundary (conclusion 3) | \"always occur at the workspace boundary\" | grid of {} poses: mean rms dl {:.4} {eu} in the fifth nearest the boundary vs {:.4} {eu} in the fifth farthest from it; largest rms dl {:.4} {eu} at ({:.2}, {:.2}) {unit} (margin {:.3}), smallest {:.4} {eu} at ({:.2}, {:.2}) (margin {:.3}) |",
            b.poses,
            b.near_mean_rms_dl * lf,
            b.far_mean_rms_dl * lf,
            b.largest.rms_dl * lf,
            b.largest.x,
            b.largest.y,
            b.largest.relative_margin,
            b.smallest.rms_dl * lf,
            b.smallest.x,
            b.smallest.y,
            b.smallest.relative_margin,
        );
    }
    let r = findings.monte_carlo_over_first_order.as_ref();
    let _ = writeln!(
        text,
        "| first-order propagation (not in the seed) | — | rms dl Monte Carlo / first order along the trajectories: {} … {} |",
        opt(r.map(|r| r.min), 3),
        opt(r.map(|r| r.max), 3)
    );
    let _ = writeln!(
        text,
        "\nThe seed gives neither its trajectories nor its draw (nor the FAU platform's joint-angle limits; see the platform file), and each of its figures shows one draw. The comparison therefore gives one draw (draw 0) beside the extremes over all draws: a single draw is what the seed's \"about 1 inch\" and \"about 5°\" describe, the extremes bound what another draw could have shown."
    );
    text
}
