//! `stewart-opt fk`: poses from leg readings.

use super::{build_model, io, load_platform, print_json, CliError, Global, ModelArgs};
use clap::ValueEnum;
use serde_json::json;
use std::path::PathBuf;
use stewart_opt::pose::PoseRecord;
use stewart_opt::KinematicModel;
use stewart_opt::{FkMethod, FkOptions, Pose};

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
    #[arg(long, default_value_t = 1e-12)]
    pub tolerance: f64,
    #[command(flatten)]
    pub model: ModelArgs,
}

pub fn run(args: &Args, global: Global) -> Result<(), CliError> {
    let platform = load_platform(&args.platform)?;
    let rows = io::legs(&args.legs, &args.lengths)?;
    if !(args.tolerance > 0.0 && args.tolerance < 1.0) {
        return Err(CliError::Input(format!(
            "--tolerance must be in (0, 1) (got {})",
            args.tolerance
        )));
    }
    if args.max_iterations == 0 {
        return Err(CliError::Input(
            "--max-iterations must be at least 1".into(),
        ));
    }
    let start = match &args.start {
        Some(s) => Some(io::pose_from(io::parse_six(
            "--start",
            s,
            &io::POSE_COLUMNS,
        )?)),
        None => None,
    };
    let model = build_model(&platform, &args.model)?;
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
    let mut previous: Option<Pose> = start;
    let mut out = Vec::with_capacity(rows.len());
    let mut failures = 0;
    for (source, r) in &rows {
        let from = if args.cold { start } else { previous };
        let mut res = model.forward(r, from.as_ref(), &options);
        if res.is_err() && from.is_some() {
            // A warm start that fails (e.g. a jump in the readings) is retried from the seed's start.
            res = model.forward(r, None, &options);
        }
        match &res {
            Ok(s) => previous = Some(s.pose),
            Err(_) => failures += 1,
        }
        out.push((source, r, res));
    }
    if global.json {
        let results: Vec<_> = out
            .iter()
            .map(|(source, r, res)| match res {
                Ok(s) => json!({
                    "source": source, "readings": r.as_slice(), "status": "converged",
                    "pose": PoseRecord::from(&s.pose), "iterations": s.iterations, "residual": s.residual,
                }),
                Err(e) => json!({
                    "source": source, "readings": r.as_slice(), "status": "failed", "error": e.to_string(),
                }),
            })
            .collect();
        print_json(&json!({
            "command": "fk",
            "platform": platform.name,
            "units": platform.units.as_str(),
            "model": format!("{:?}", args.model.model).to_lowercase(),
            "method": options.method,
            "results": results,
            "failures": failures,
        }));
    } else {
        println!("# poses in {} and degrees (roll about Z, pitch about Y, yaw about X); residual = max leg error", platform.units);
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
