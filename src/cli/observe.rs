//! `stewart-opt observe`: observability of a parameter set from a pose set.

use super::identify::{
    check_out_dir, free_set, observability_json, parameter_scales, spectrum_plot, FreeArgs,
    INDEX_DEFINITIONS,
};
use super::{build_model, io, load_platform, print_json, CliError, Global, ModelArgs};
use serde_json::json;
use std::path::PathBuf;
use stewart_opt::calibration::{
    analyse, identification_jacobian, identification_jacobian_with_frames, simulate, Observability,
    ObservabilityOptions, ResidualKind, FRAME_NAMES,
};
use stewart_opt::report::Report;
use stewart_opt::{FkOptions, KinematicModel};

#[derive(Debug, clap::Args)]
pub struct Args {
    // --force (report folders only)
    #[command(flatten)]
    pub write: super::ForceArg,
    /// Platform file (TOML).
    pub platform: PathBuf,
    /// CSV file of poses (x,y,z,roll_deg,pitch_deg,yaw_deg) at which the parameters would be identified.
    #[arg(long, value_name = "FILE.csv")]
    pub poses: PathBuf,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub free: FreeArgs,
    /// Add the tracker-to-{B} and target-to-{P} transforms (6 + 6 unknowns) and show the gauge freedom they bring.
    #[arg(long)]
    pub frames: bool,
    /// Relative rank threshold (σ_i > tol·σ_1).
    #[arg(long, default_value = "1e-9")]
    pub rank_tolerance: f64,
    /// Report folder (default: reports/<platform name>_calibration/).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

pub fn run(args: &Args, global: Global) -> Result<(), CliError> {
    let platform = load_platform(&args.platform)?;
    let options = ObservabilityOptions {
        rank_tolerance: args.rank_tolerance,
        ..Default::default()
    };
    options
        .validate()
        .map_err(|e| CliError::Input(format!("--rank-tolerance: {e}")))?;
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("reports").join(format!("{}_calibration", platform.name()))
    });
    let out_dir = check_out_dir(&out, global)?;
    let model = build_model(&platform, &args.model)?;
    let free = free_set(&model, &args.free, args.model.model)?;
    let scales = parameter_scales(&model, &args.free)?;
    let poses: Vec<_> = io::poses(&None, &Some(args.poses.clone()))?
        .into_iter()
        .map(|(_, p)| p)
        .collect();
    if poses.is_empty() || poses.len() > 100_000 {
        return Err(CliError::Input(format!(
            "{}: needs 1 to 100000 poses, has {}",
            args.poses.display(),
            poses.len()
        )));
    }
    // Exact readings at the poses: the Jacobian of the pose residual there.
    let data = simulate::measure(&model, &poses, None, &Default::default(), 0).map_err(|e| {
        CliError::Failed(format!("{}: inverse kinematics: {e}", args.poses.display()))
    })?;
    let l = model.characteristic_length();
    let fk = FkOptions::default();
    let j = if args.frames {
        identification_jacobian_with_frames(&model, &data, &free, &scales, l, &fk)
    } else {
        identification_jacobian(&model, &data, &free, &scales, ResidualKind::Pose, l, &fk)
    }
    .map_err(|e| CliError::Failed(e.to_string()))?;
    let mut names: Vec<String> = free
        .iter()
        .map(|&k| model.parameter_names()[k].clone())
        .collect();
    if args.frames {
        names.extend(FRAME_NAMES.iter().map(|n| n.to_string()));
    }
    let o =
        analyse(&j, &names, poses.len(), &options).map_err(|e| CliError::Failed(e.to_string()))?;
    let mut doc = observability_json(&o);
    doc["command"] = json!("observe");
    doc["platform"] = json!(platform.name());
    doc["model"] = json!(model.model_name());
    doc["poses"] = json!(poses.len());
    doc["rank_tolerance"] = json!(args.rank_tolerance);
    doc["frames"] = json!(args.frames);
    if args.frames {
        doc["gauge_dimension"] = json!(o.null_space.len());
    }
    let fail = |e: stewart_opt::report::ReportError| CliError::Failed(e.to_string());
    out_dir.create().map_err(fail)?;
    let mut rep = Report::new(&out, "observe", "Observability").map_err(fail)?;
    rep.text(&format!(
        "Model `{}`, {} parameters, {} poses from `{}`. Rank **{}** (threshold {:.3e}); condition number {}.\n\n| index | value |\n|---|---|\n| O1 | {:.4e} |\n| O2 | {:.4e} |\n| O3 | {:.4e} |\n| O4 | {:.4e} |\n| O5 | {:.4e} |\n\n{INDEX_DEFINITIONS}\n",
        model.model_name(), names.len(), poses.len(), args.poses.display(), o.rank, o.threshold,
        o.condition_number.map(|c| format!("{c:.4e}")).unwrap_or_else(|| "infinite (rank-deficient)".into()),
        o.indices.O1, o.indices.O2, o.indices.O3, o.indices.O4, o.indices.O5,
    ));
    if args.frames {
        rep.text(&format!("With `--frames` the tracker-to-{{B}} (`tracker.*`) and target-to-{{P}} (`plate_target.*`) transforms are unknowns (at the identity). Rigid motions of all base joints (compensated by the tracker frame) and of all plate joints (compensated by the target frame) then change no measurement: a gauge freedom of up to 6 + 6 directions; here the null space has dimension {}. Fix it explicitly by holding parameters that define {{B}} and {{P}} (e.g. `--free '*,-b1*,-b2*,-b3*,-p1*,-p2*,-p3*'` for the conventional model: three base and three plate joints) at their values.\n", o.null_space.len()));
    }
    if !o.null_space.is_empty() {
        let mut t = String::from("Unidentifiable combinations (scaled units):\n\n");
        for c in &o.null_space {
            t.push_str(&format!("- {}\n", Observability::combination_text(c)));
        }
        rep.text(&t);
    }
    rep.text(&format!(
        "Recommended base set (column-pivoted QR, {} parameters): {}\n",
        o.base_set.len(),
        o.base_set.join(", ")
    ));
    rep.plot(
        "observe_spectrum.svg",
        &spectrum_plot(&o),
        "singular value spectrum of the scaled identification Jacobian with the rank threshold",
    )
    .map_err(fail)?;
    rep.csv(
        "observe_singular_values.csv",
        &["index", "singular_value"],
        o.singular_values
            .iter()
            .enumerate()
            .map(|(i, s)| vec![(i + 1).to_string(), format!("{s:e}")]),
        "the data of observe_spectrum.svg",
    )
    .map_err(fail)?;
    rep.csv(
        "observe_null_space.csv",
        &["combination", "parameter", "coefficient"],
        o.null_space.iter().enumerate().flat_map(|(i, c)| {
            c.iter()
                .map(move |(n, v)| vec![(i + 1).to_string(), n.clone(), format!("{v:.6}")])
        }),
        "null-space combinations by parameter name (scaled units)",
    )
    .map_err(fail)?;
    rep.json("observe.json", &doc, "the JSON result of observe")
        .map_err(fail)?;
    let dir = rep
        .finish(&format!("stewart-opt reports: {}", platform.name()), None)
        .map_err(fail)?;
    if global.json {
        print_json(&doc);
    } else {
        println!(
            "rank {} of {} (threshold {:.3e}), condition number {}",
            o.rank,
            names.len(),
            o.threshold,
            o.condition_number
                .map(|c| format!("{c:.4e}"))
                .unwrap_or_else(|| "infinite".into())
        );
        println!(
            "O1 {:.4e}  O2 {:.4e}  O3 {:.4e}  O4 {:.4e}  O5 {:.4e}",
            o.indices.O1, o.indices.O2, o.indices.O3, o.indices.O4, o.indices.O5
        );
        for c in &o.null_space {
            println!("unidentifiable: {}", Observability::combination_text(c));
        }
        println!("base set: {}", o.base_set.join(","));
        println!("report: {}", dir.display());
    }
    Ok(())
}
