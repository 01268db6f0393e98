//! `stewart-opt fk`: poses from leg readings.

use super::{
    build_model, check_rows, io, leg_checks, leg_offsets, legs_out_of_limits, load_platform,
    out_of_limits_json, pose_checks, print_json, warn, CliError, Global, ModelArgs,
};
use clap::ValueEnum;
use serde_json::json;
use std::path::PathBuf;
use stewart_opt::input;
use stewart_opt::pose::PoseRecord;
use stewart_opt::poses::{forward_track, TrackOptions};
use stewart_opt::{FkMethod, FkOptions};

/// Forward kinematics solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Method {
    /// Allocation-free Newton with the analytic Jacobian (default).
    Newton,
    /// argmin's Gauss-Newton on the least-squares problem of eq. (4.1).
    GaussNewton,
    /// Levenberg-Marquardt (an argmin solver) on the same problem.
    LevenbergMarquardt,
    /// The seed's procedure with a finite-difference gradient.
    Seed,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Platform file (TOML).
    pub platform: PathBuf,
    /// One set of leg readings: l1,...,l6.
    #[arg(long, allow_hyphen_values = true, value_name = "L1,...,L6")]
    pub legs: Option<String>,
    /// CSV file of leg readings with columns l1..l6; each row starts from the previous row's
    /// solution (and from the seed's start if that fails).
    #[arg(long, value_name = "FILE.csv")]
    pub lengths: Option<PathBuf>,
    /// Start pose x,y,z,roll,pitch,yaw (degrees) instead of the seed's start (eq. 4.2).
    #[arg(long, allow_hyphen_values = true, value_name = "X,Y,Z,ROLL,PITCH,YAW")]
    pub start: Option<String>,
    /// Start every row from the seed's start (eq. 4.2) instead of the previous solution.
    #[arg(long)]
    pub cold: bool,
    /// Solver.
    #[arg(long, value_enum, default_value = "newton")]
    pub method: Method,
    /// Iteration limit.
    #[arg(long, default_value_t = 50)]
    pub max_iterations: usize,
    /// Tolerance on the leg residual, relative to the mean leg length.
    #[arg(long, default_value = "1e-12")]
    pub tolerance: f64,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// Largest `--max-iterations`: forward kinematics converges in a handful of
/// iterations or not at all; the cap bounds the work of a bad request.
const MAX_ITERATIONS: u64 = 10_000;

pub fn run(args: &Args, global: Global) -> Result<(), CliError> {
    let platform = load_platform(&args.platform)?;
    input::positive("--tolerance", args.tolerance)?;
    input::in_open_range(
        "--tolerance",
        args.tolerance,
        0.0,
        1.0,
        "(relative to the mean leg length)",
    )?;
    input::count(
        "--max-iterations",
        args.max_iterations as u64,
        1,
        MAX_ITERATIONS,
    )?;
    let start = match &args.start {
        Some(s) => {
            let a = io::parse_six("--start", s, &io::POSE_COLUMNS)?;
            pose_checks(&platform, &a).map_err(|(c, message)| CliError::Arg {
                arg: "--start".into(),
                message: format!("`{}` {message}", io::POSE_COLUMNS[c]),
            })?;
            Some(io::pose_from(a))
        }
        None => None,
    };
    let model = build_model(&platform, &args.model)?;
    let off = leg_offsets(&model);
    let rows = match (&args.legs, &args.lengths) {
        (Some(l), None) => {
            let a = io::parse_six("--legs", l, &io::LEG_COLUMNS)?;
            leg_checks(&platform, &off, &a).map_err(|(c, message)| CliError::Arg {
                arg: "--legs".into(),
                message: format!("`{}` {message}", io::LEG_COLUMNS[c]),
            })?;
            vec![(
                "--legs".to_string(),
                nalgebra::Vector6::from_column_slice(&a),
            )]
        }
        (None, Some(f)) => {
            let rows = io::read_csv(f, &io::LEG_COLUMNS)?;
            check_rows(f, &rows, &io::LEG_COLUMNS, |a| {
                leg_checks(&platform, &off, a)
            })?;
            rows.into_iter()
                .map(|(line, a)| {
                    (
                        format!("{}:{line}", f.display()),
                        nalgebra::Vector6::from_column_slice(&a),
                    )
                })
                .collect()
        }
        _ => io::legs(&args.legs, &args.lengths)?,
    };
    let outside: Vec<Vec<(usize, f64)>> = rows
        .iter()
        .map(|(_, r)| legs_out_of_limits(&platform, &off, r.as_slice()))
        .collect();
    let n_outside = outside.iter().filter(|o| !o.is_empty()).count();
    if n_outside > 0 {
        let first = rows.iter().zip(&outside).find(|(_, o)| !o.is_empty());
        if let Some(((source, _), o)) = first {
            warn(&format!(
                "{n_outside} of {} row(s) have legs outside the limits [{}, {}] {} (first: {source}, {}); the poses found are not reachable by this platform",
                rows.len(),
                io::short(platform.limits().l_min),
                io::short(platform.limits().l_max),
                platform.units(),
                o.iter().map(|(i, l)| format!("leg {i} = {}", io::short(*l))).collect::<Vec<_>>().join(", ")
            ));
        }
    }
    let options = FkOptions {
        method: match args.method {
            Method::Newton => FkMethod::Newton,
            Method::GaussNewton => FkMethod::GaussNewton,
            Method::LevenbergMarquardt => FkMethod::LevenbergMarquardt,
            Method::Seed => FkMethod::SeedFiniteDifference,
        },
        max_iterations: args.max_iterations,
        tolerance: args.tolerance,
    };
    let readings: Vec<_> = rows.iter().map(|(_, r)| *r).collect();
    let track = forward_track(
        &model,
        &readings,
        start,
        &TrackOptions {
            fk: options,
            cold: args.cold,
        },
    )
    .map_err(|e| CliError::Input(format!("--tolerance / --max-iterations: {e}")))?;
    let failures = track.iter().filter(|t| t.result.is_err()).count();
    let out: Vec<_> = rows
        .iter()
        .zip(track)
        .map(|((source, r), t)| (source, r, t.result))
        .collect();
    if global.json {
        let results: Vec<_> = out
            .iter()
            .zip(&outside)
            .map(|((source, r, res), o)| match res {
                Ok(s) => json!({
                    "source": source, "readings": r.as_slice(), "status": "converged",
                    "pose": PoseRecord::from(&s.pose), "iterations": s.iterations, "residual": s.residual,
                    "within_limits": o.is_empty(), "out_of_limits": out_of_limits_json(o),
                }),
                Err(e) => json!({
                    "source": source, "readings": r.as_slice(), "status": "failed", "error": e.to_string(),
                    "within_limits": o.is_empty(), "out_of_limits": out_of_limits_json(o),
                }),
            })
            .collect();
        print_json(&json!({
            "command": "fk",
            "platform": platform.name(),
            "units": platform.units().as_str(),
            "model": format!("{:?}", args.model.model).to_lowercase(),
            "method": options.method,
            "results": results,
            "failures": failures,
            "rows_outside_limits": n_outside,
        }));
    } else {
        println!("# poses in {} and degrees (roll about Z, pitch about Y, yaw about X); residual = max leg error", platform.units());
        println!("source,status,x,y,z,roll_deg,pitch_deg,yaw_deg,iterations,residual");
        for (source, _, res) in &out {
            match res {
                Ok(s) => {
                    let a = s.pose.to_array_deg();
                    let cells: Vec<String> = a.iter().map(|v| io::fixed(*v)).collect();
                    println!(
                        "{source},converged,{},{},{:.3e}",
                        cells.join(","),
                        s.iterations,
                        s.residual
                    );
                }
                Err(e) => println!("{source},failed,,,,,,,,\"{e}\""),
            }
        }
    }
    if failures > 0 {
        return Err(CliError::Failed(format!(
            "forward kinematics failed for {failures} of {} row(s)",
            out.len()
        )));
    }
    Ok(())
}
