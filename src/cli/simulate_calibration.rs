//! `stewart-opt simulate-calibration PROBLEM.toml`: the end-to-end
//! calibration study (issue 11; library: `calibration::study`). Prints the
//! pose errors before and after compensation and writes the report folder
//! (figures, CSV/JSON data, README.md). Exit 1 (after the output) when our
//! identification did not converge.

use super::progress::bar;
use super::{print_json, CliError, Global};
use serde_json::json;
use std::path::PathBuf;
use stewart_opt::calibration::study::{load_problem, run, StudyResult};
use stewart_opt::report::svg::{Plot, Series};
use stewart_opt::report::Report;

#[derive(Debug, clap::Args)]
pub struct Args {
    // --force (report folders only)
    #[command(flatten)]
    pub write: super::ForceArg,
    /// Study problem file (TOML).
    pub problem: PathBuf,
    /// Report folder (default: reports/<problem file name>/).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Seed of every draw (overrides the file's `seed`).
    #[arg(long)]
    pub seed: Option<u64>,
}

pub fn run_cmd(args: &Args, global: Global) -> Result<(), CliError> {
    // File errors keep the file, the line and the key path.
    let problem = load_problem(&args.problem, args.seed)?;
    let stem = args
        .problem
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "calibration".into());
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("reports").join(&stem));
    let out_dir = super::output_dir(&out, global)?;
    // The work counted by every factor and capped, then estimated from a
    // pilot of the same work.
    problem.check_work()?;
    let estimate = problem.estimate();
    super::announce(&estimate, global);
    let pb = bar(global.quiet, "calibration study");
    // A bad value met during the run names the file, its field and line.
    let r = run(&problem, &pb).map_err(|e| match e {
        stewart_opt::calibration::CalibrationError::BadInput(m) => {
            CliError::File(problem.file_error(m))
        }
        e => CliError::Failed(e.to_string()),
    })?;
    pb.finish_and_clear();
    let u = r.units.clone();
    out_dir.create().map_err(CliError::from)?;
    write_report(
        &out,
        &stem,
        &r,
        problem.platform.name(),
        problem.notes.as_deref(),
    )
    .map_err(|e| CliError::Failed(e.to_string()))?;
    if global.json {
        print_json(&json!({
            "units": u,
            "before": r.before,
            "after": r.after,
            "parameter_error_norm": r.parameter_error_norm,
            "initial_parameter_error_norm": r.initial_parameter_error_norm,
            "identification": {
                "status": r.status,
                "iterations": r.iterations,
                "residual_rms_before": r.residual_rms_before,
                "residual_rms_after": r.residual_rms_after,
                "rank": r.rank,
            },
            "failed_solves": { "before": r.before.failed, "after": r.after.failed },
            "references": r.references,
            "convergence": r.convergence,
            "gain": r.gain,
            "poses": r.poses.len(),
            "targets": r.targets.len(),
            "report": out.display().to_string(),
            "estimate": estimate,
        }));
    } else {
        println!(
            "identification: {} after {} iterations, rms residual {:.3e} -> {:.3e} {u}, rank {}",
            r.status.name(),
            r.iterations,
            r.residual_rms_before,
            r.residual_rms_after,
            r.rank
        );
        for (name, s) in [("before", &r.before), ("after", &r.after)] {
            println!(
                "{name:>7}: position max {:.6e} {u}, median {:.6e} {u}, rotation max {:.6e} deg, failed {}",
                s.position_max, s.position_median, s.rotation_max_deg, s.failed
            );
        }
        println!(
            "parameter error norm: {:.6e} {u} (nominal: {:.6e} {u})",
            r.parameter_error_norm, r.initial_parameter_error_norm
        );
        for x in &r.references {
            println!(
                "reference {}: after position max {:.6e} {u}, parameter error norm {:.6e} {u}",
                x.name, x.after.position_max, x.parameter_error_norm
            );
        }
        if let Some(g) = &r.gain {
            println!(
                "selected vs random at {} poses: {:.6e} vs median {:.6e} {u} (x{:.2})",
                g.count, g.selected, g.random_median, g.ratio
            );
        }
        println!("report: {}", out.display());
    }
    if !r.status.is_success() {
        return Err(CliError::Failed(format!(
            "identification {} (rms residual {:.3e} {u}); the compensation above uses its last estimate",
            r.status.name(),
            r.residual_rms_after
        )));
    }
    Ok(())
}

fn write_report(
    out: &std::path::Path,
    stem: &str,
    r: &StudyResult,
    platform: &str,
    notes: Option<&str>,
) -> Result<PathBuf, stewart_opt::report::ReportError> {
    let u = &r.units;
    let mut rep = Report::new(out, "simulate_calibration", "Calibration study")?;
    let mut t = String::new();
    t.push_str(&format!(
        "Problem `{stem}`, platform `{platform}`; lengths in {u}, angles in degrees.\n\n"
    ));
    t.push_str(&format!(
        "Identification: **{}** after {} iterations; RMS data residual {:.3e} → {:.3e} {u}; rank {} of {}.\n\n",
        r.status.name(), r.iterations, r.residual_rms_before, r.residual_rms_after, r.rank, r.names.len()
    ));
    t.push_str(&format!("| {n} targets | position max [{u}] | position median [{u}] | rotation max [deg] | failed |\n|---|---|---|---|---|\n", n = r.targets.len()));
    for (name, s) in [
        ("before (nominal readings)", &r.before),
        ("after (our identified model)", &r.after),
    ] {
        t.push_str(&format!(
            "| {name} | {:.4e} | {:.4e} | {:.4e} | {} |\n",
            s.position_max, s.position_median, s.rotation_max_deg, s.failed
        ));
    }
    for x in &r.references {
        t.push_str(&format!(
            "| after ({}) | {:.4e} | {:.4e} | {:.4e} | {} |\n",
            x.name,
            x.after.position_max,
            x.after.position_median,
            x.after.rotation_max_deg,
            x.after.failed
        ));
    }
    t.push_str(&format!(
        "\nParameter error norm |u − u_actual| (length parameters): nominal {:.4e} {u}, ours {:.4e} {u}",
        r.initial_parameter_error_norm, r.parameter_error_norm
    ));
    for x in &r.references {
        t.push_str(&format!(", {} {:.4e} {u}", x.name, x.parameter_error_norm));
    }
    t.push_str(".\n");
    if let Some(g) = &r.gain {
        t.push_str(&format!(
            "\nSelected against random poses at {} poses: parameter error norm {:.4e} {u} (selected) vs median {:.4e} {u} over random sets ({} failed): ratio {:.2}.\n",
            g.count, g.selected, g.random_median, g.random_failed, g.ratio
        ));
    }
    rep.text(&t);
    // Per-target errors (Figs. 6.1–6.3).
    let mut header = vec![
        "target",
        "x",
        "y",
        "z",
        "roll_deg",
        "pitch_deg",
        "yaw_deg",
        "before_position",
        "before_rotation_deg",
        "after_position",
        "after_rotation_deg",
    ];
    let ref_cols: Vec<String> = r
        .references
        .iter()
        .flat_map(|x| {
            [
                format!("{}_position", x.name),
                format!("{}_rotation_deg", x.name),
            ]
        })
        .collect();
    header.extend(ref_cols.iter().map(|s| s.as_str()));
    let cell = |e: Option<[f64; 2]>, k: usize| e.map(|v| format!("{}", v[k])).unwrap_or_default();
    let rows: Vec<Vec<String>> = r
        .targets
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let mut row = vec![format!("{}", i + 1)];
            row.extend(t.target.iter().map(|v| format!("{v}")));
            row.extend([
                cell(t.before, 0),
                cell(t.before, 1),
                cell(t.after, 0),
                cell(t.after, 1),
            ]);
            for e in &t.references {
                row.extend([cell(*e, 0), cell(*e, 1)]);
            }
            row
        })
        .collect();
    rep.csv("targets.csv", &header, rows, &format!("pose errors of each compensated target (position in {u}, rotation in degrees); empty: forward kinematics failed"))?;
    // Position errors of a platform in feet are drawn in inches, the unit of
    // the seed's Figs. 6.1-6.3 and of the reports' text (the CSV keeps feet).
    let (fu, ff) = if u == "ft" {
        ("in", 12.0)
    } else {
        (u.as_str(), 1.0)
    };
    // targets are discrete items (markers, no lines); before and after
    // differ by decades (log axis)
    let series =
        |name: &str,
         k: usize,
         f: &dyn Fn(&stewart_opt::calibration::study::TargetErrors) -> Option<[f64; 2]>| {
            Series::points(
                name,
                r.targets
                    .iter()
                    .enumerate()
                    .filter_map(|(i, t)| {
                        f(t).map(|e| ((i + 1) as f64, e[k] * if k == 0 { ff } else { 1.0 }))
                    })
                    .collect(),
            )
        };
    let mut pos = Plot::new(
        "Position error of the targets before and after compensation (Figs. 6.1-6.3)",
        "target (number)",
        format!("position error [{fu}]"),
    )
    .log_y()
    .with(series("before", 0, &|t| t.before))
    .with(series("after (ours)", 0, &|t| t.after));
    let mut rot = Plot::new(
        "Rotation error of the targets before and after compensation",
        "target (number)",
        "rotation error [deg]",
    )
    .log_y()
    .with(series("before", 1, &|t| t.before))
    .with(series("after (ours)", 1, &|t| t.after));
    for (k, x) in r.references.iter().enumerate() {
        pos = pos.with(series(&format!("after ({})", x.name), 0, &|t| {
            t.references[k]
        }));
        rot = rot.with(series(&format!("after ({})", x.name), 1, &|t| {
            t.references[k]
        }));
    }
    rep.plot(
        "position_errors.svg",
        &pos,
        "position error per target, before and after",
    )?;
    rep.plot(
        "rotation_errors.svg",
        &rot,
        "rotation error per target, before and after",
    )?;
    // Parameter errors.
    let prow: Vec<Vec<String>> = (0..r.names.len())
        .map(|k| {
            let mut row = vec![
                r.names[k].clone(),
                format!("{}", r.nominal[k]),
                format!("{}", r.actual[k]),
                format!("{}", r.identified[k]),
                format!("{}", r.actual[k] - r.nominal[k]),
                format!("{}", r.actual[k] - r.identified[k]),
            ];
            for x in &r.references {
                row.push(format!("{}", r.actual[k] - x.parameters[k]));
            }
            row
        })
        .collect();
    let mut pheader: Vec<String> = [
        "name",
        "nominal",
        "actual",
        "identified",
        "actual_minus_nominal",
        "actual_minus_identified",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    pheader.extend(
        r.references
            .iter()
            .map(|x| format!("actual_minus_{}", x.name)),
    );
    let pheader: Vec<&str> = pheader.iter().map(|s| s.as_str()).collect();
    if !r.references.is_empty() {
        // Number by number: our A-Id against the references' (Table C.1's A-Id1, A-Id2).
        let mut t = format!("\n| parameter | A-N [{u}] | A-Id ours [{u}] |");
        for x in &r.references {
            t.push_str(&format!(" A-{} [{u}] |", x.name));
        }
        t.push_str(" ours / first reference |\n|---|---|---|");
        for _ in &r.references {
            t.push_str("---|");
        }
        t.push_str("---|\n");
        for k in 0..r.names.len() {
            let ours = r.actual[k] - r.identified[k];
            t.push_str(&format!(
                "| {} | {:.3e} | {:.3e} |",
                r.names[k],
                r.actual[k] - r.nominal[k],
                ours
            ));
            for x in &r.references {
                t.push_str(&format!(" {:.3e} |", r.actual[k] - x.parameters[k]));
            }
            let first = r.actual[k] - r.references[0].parameters[k];
            t.push_str(&format!(" {:.2} |\n", (ours / first).abs()));
        }
        rep.text(&t);
    }
    rep.csv(
        "parameters.csv",
        &pheader,
        prow,
        &format!("nominal, actual and identified parameters ({u}), as Table C.1's columns"),
    )?;
    if !r.convergence.is_empty() {
        let crow: Vec<Vec<String>> = r
            .convergence
            .iter()
            .map(|c| {
                vec![
                    format!("{}", c.count),
                    c.random_mean.map(|v| format!("{v}")).unwrap_or_default(),
                    c.selected_mean.map(|v| format!("{v}")).unwrap_or_default(),
                    format!("{}", c.random.len()),
                    format!("{}", c.not_converged),
                ]
            })
            .collect();
        rep.csv(
            "convergence.csv",
            &[
                "poses",
                "random_mean",
                "selected_mean",
                "seeds",
                "not_converged",
            ],
            crow,
            &format!("parameter error norm ({u}) against the number of poses (Figs. 5.4, 5.6)"),
        )?;
        let pts = |f: &dyn Fn(&stewart_opt::calibration::study::CountPoint) -> Option<f64>| {
            r.convergence
                .iter()
                .filter_map(|c| f(c).map(|v| (c.count as f64, v)))
                .collect::<Vec<_>>()
        };
        let plot = Plot::new(
            "Parameter error against the number of measured poses (Figs. 5.4, 5.6)",
            "measured poses (count)",
            format!("|u_id - u_actual| [{u}]"),
        )
        .with(Series::new("random poses (mean)", pts(&|c| c.random_mean)))
        .with(Series::new("selected poses", pts(&|c| c.selected_mean)));
        rep.plot(
            "convergence.svg",
            &plot,
            "parameter error norm against pose count",
        )?;
    }
    rep.json(
        "study.json",
        &serde_json::to_value(r).unwrap_or_default(),
        "the whole result",
    )?;
    rep.finish(&format!("stewart-opt reports: {stem}"), notes)
}
