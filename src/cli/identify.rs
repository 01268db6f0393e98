//! `stewart-opt identify`: parameter identification from measurements
//! (chapter 5), and the helpers `observe` shares with it.

use super::{
    build_model, check_new_file, load_platform, print_json, CliError, Global, ModelArgs, ModelKind,
};
use clap::ValueEnum;
use serde_json::{json, Map, Value};
use std::path::{Path, PathBuf};
use stewart_opt::calibration::{
    identify, scales, Identification, IdentifyOptions, MeasurementLimits, Measurements, Method,
    Observability, Regularisation, ResidualKind,
};
use stewart_opt::model::{Model, ParameterKind};
use stewart_opt::report::svg::{Mark, Plot, Series};
use stewart_opt::report::Report;
use stewart_opt::tolerance::ToleranceProblem;
use stewart_opt::{KinematicModel, Platform};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ResidualArg {
    /// Measured pose against forward kinematics of the readings (eqs. 5.3-5.12); right when the pose measurement is noisy.
    Pose,
    /// Readings against inverse kinematics of the measured pose; right when the readings are noisy.
    Inverse,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    GaussNewton,
    LevenbergMarquardt,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RegulariseArg {
    None,
    /// Truncated-SVD Gauss-Newton (undetermined directions stay at their start values).
    Tsvd,
    /// Tikhonov toward nominal, the tolerances (or default scales) as prior widths.
    Tikhonov,
}

/// Flags shared by `identify` and `observe`: parameters and scales.
#[derive(Debug, clap::Args)]
pub struct FreeArgs {
    /// Parameters to identify: comma-separated names and globs (`b*z,off*`, `leg*.off`; a leading `-` removes). Default: all 42 for --model conventional, the 42 conventional-equivalent ones for --model accurate.
    #[arg(long, value_name = "SET", allow_hyphen_values = true)]
    pub free: Option<String>,
    /// Accuracy problem file (e.g. problems/tolerances.toml) whose tolerances scale the parameters and are the Tikhonov prior; default: the model's default scales.
    #[arg(long, value_name = "FILE")]
    pub tolerances: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    // --force (report folders only)
    #[command(flatten)]
    pub write: super::ForceArg,
    /// Platform file (TOML).
    pub platform: PathBuf,
    /// Measurements CSV: x,y,z,roll_deg,pitch_deg,yaw_deg,l1..l6 (or qw,qx,qy,qz for the angles, or x,y,z of a target only).
    pub measurements: PathBuf,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub free: FreeArgs,
    /// Residual.
    #[arg(long, value_enum, default_value = "pose")]
    pub residual: ResidualArg,
    /// Least-squares solver.
    #[arg(long, value_enum, default_value = "levenberg-marquardt")]
    pub method: MethodArg,
    /// Regularisation for rank-deficient parameter sets.
    #[arg(long, value_enum, default_value = "none")]
    pub regularise: RegulariseArg,
    /// Tikhonov weight (prior rows √w·(u − nominal)/scale).
    #[arg(long, default_value = "1e-6")]
    pub tikhonov_weight: f64,
    /// Relative singular value threshold of --regularise tsvd.
    #[arg(long, default_value = "1e-6")]
    pub tsvd_tolerance: f64,
    /// Identify the tracker-to-{B} and target-to-{P} transforms too (6 + 6 unknowns, full-pose rows); their gauge freedom is fixed by holding as many joint parameters at their start values (listed as gauge_fixed).
    #[arg(long)]
    pub frames: bool,
    /// Iteration limit (1..=10000).
    #[arg(long, default_value_t = 50)]
    pub max_iterations: u64,
    /// True parameters (a parameter file) for simulated data: parameter errors before and after, per iteration.
    #[arg(long, value_name = "FILE")]
    pub truth: Option<PathBuf>,
    /// Report folder (default: reports/<platform name>_calibration/).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write the identified parameters as a parameter file (never overwrites).
    #[arg(long, value_name = "FILE")]
    pub out_params: Option<PathBuf>,
}

/// Check a report folder before any work: the one mechanism of
/// [`stewart_opt::report::OutputDir`] (a folder with a user's files is
/// refused unless `--force`; call `create` on the result before writing).
pub fn check_out_dir(
    dir: &Path,
    global: Global,
) -> Result<stewart_opt::report::OutputDir, CliError> {
    super::output_dir(dir, global)
}

/// Write `text` to the new file `path` given to `--out-params` (the one
/// race-free writer, [`super::write_new_file`]).
pub fn write_new(path: &Path, text: &str) -> Result<(), CliError> {
    super::write_new_file(path, "--out-params", text)
}

/// The free parameter indices of `--free` (or the model's default).
pub fn free_set(model: &Model, args: &FreeArgs, kind: ModelKind) -> Result<Vec<usize>, CliError> {
    let _ = kind;
    let spec = args
        .free
        .clone()
        .unwrap_or_else(|| model.default_free().to_string());
    Ok(model.select_parameters(&spec)?)
}

/// Scales of all parameters: tolerances of `--tolerances` or default scales.
pub fn parameter_scales(
    model: &Model,
    args: &FreeArgs,
) -> Result<nalgebra::DVector<f64>, CliError> {
    Ok(match &args.tolerances {
        Some(p) => {
            let t = ToleranceProblem::from_file(p)?;
            scales::from_tolerances(model, &t.tolerances)
        }
        None => model.default_scales(),
    })
}

/// A value in file units: degrees for angles.
pub fn shown(kind: ParameterKind, v: f64) -> f64 {
    match kind {
        ParameterKind::Angle => v.to_degrees(),
        _ => v,
    }
}

/// The observability part of the JSON (keys of the issue).
pub fn observability_json(o: &Observability) -> Value {
    let combos: Vec<Value> = o
        .null_space
        .iter()
        .map(|c| {
            let mut m = Map::new();
            for (n, v) in c {
                m.insert(n.clone(), json!(v));
            }
            Value::Object(m)
        })
        .collect();
    json!({
        "rank": o.rank,
        "parameters": o.names.len(),
        "singular_values": o.singular_values,
        "threshold": o.threshold,
        "condition_number": o.condition_number,
        "condition_number_determined": o.condition_number_determined,
        "indices": o.indices,
        "null_space": combos,
        "null_space_text": o.null_space.iter().map(Observability::combination_text).collect::<Vec<_>>(),
        "base_set": o.base_set,
    })
}

/// Markdown definitions of the indices, for the report.
pub const INDEX_DEFINITIONS: &str = "Indices of the scaled identification Jacobian J·S (S = parameter scales, so the unknowns are dimensionless), with m parameters, s poses and singular values σ1 ≥ … ≥ σm:\n\n- O1 (Borm–Menq): (σ1·…·σm)^(1/m)/√s — larger is better;\n- O2: σm/σ1, the inverse condition number;\n- O3: σm, the minimum singular value;\n- O4 (noise amplification): σm²/σ1;\n- O5: 1/Σ(1/σi).\n\nRank: number of σi above the threshold (relative tolerance × σ1). Null-space combinations are in scaled units (z = u/scale): moving the parameters along one changes no residual to first order.\n";

/// The singular value spectrum figure (observe now draws its own, with the
/// noise floor, in report/observe.rs: unused unless identify takes it up).
#[allow(dead_code)]
pub fn spectrum_plot(o: &Observability) -> Plot {
    let pts: Vec<(f64, f64)> = o
        .singular_values
        .iter()
        .enumerate()
        .map(|(i, s)| ((i + 1) as f64, s.max(1e-20)))
        .collect();
    let n = o.singular_values.len() as f64;
    let t = o.threshold.max(1e-20);
    Plot::new(
        "Singular values of the scaled identification Jacobian",
        "singular value index (1 = largest)",
        "singular value (scaled units)",
    )
    .log_y()
    .with(Series::points("singular values", pts))
    .with(Series::new("rank threshold", vec![(1.0, t), (n, t)]).with_mark(Mark::Line))
}

pub fn run(args: &Args, global: Global) -> Result<(), CliError> {
    let platform = load_platform(&args.platform)?;
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("reports").join(format!("{}_calibration", platform.name()))
    });
    let out_dir = check_out_dir(&out, global)?;
    if let Some(p) = &args.out_params {
        check_new_file(p, "--out-params")?;
    }
    let model = build_model(&platform, &args.model)?;
    let truth = match &args.truth {
        Some(p) => Some(super::load_model(
            &platform,
            args.model.model,
            Some(p),
            "--truth",
        )?),
        None => None,
    };
    let free = free_set(&model, &args.free, args.model.model)?;
    let scales = parameter_scales(&model, &args.free)?;
    let options = IdentifyOptions {
        residual: match args.residual {
            ResidualArg::Pose => ResidualKind::Pose,
            ResidualArg::Inverse => ResidualKind::Inverse,
        },
        method: match args.method {
            MethodArg::GaussNewton => Method::GaussNewton,
            MethodArg::LevenbergMarquardt => Method::LevenbergMarquardt,
        },
        regularisation: match args.regularise {
            RegulariseArg::None => Regularisation::None,
            RegulariseArg::Tsvd => Regularisation::TruncatedSvd {
                tolerance: args.tsvd_tolerance,
            },
            RegulariseArg::Tikhonov => Regularisation::Tikhonov {
                weight: args.tikhonov_weight,
            },
        },
        max_iterations: args.max_iterations,
        scales: Some(scales.clone()),
        frames: args.frames,
        ..Default::default()
    };
    // Every option is checked (the library's one rule) before the data are read.
    options.validate()?;
    let limits = MeasurementLimits::for_platform(&platform, model.characteristic_length());
    let data = Measurements::from_file(&args.measurements, &limits).map_err(CliError::File)?;
    // The work counted as it is done (every factor): a Jacobian of up to
    // 6 rows a measurement and a column an unknown (free parameters, the
    // 12 frame unknowns, a target point's 3), each iteration.
    let columns = free.len() + if args.frames { 12 } else { 0 } + 3;
    stewart_opt::work::check_product(
        "Jacobian entries",
        &[
            ("measurements", data.rows.len() as u64),
            ("", 6),
            ("free", columns as u64),
        ],
        stewart_opt::work::MAX_JACOBIAN_ENTRIES,
    )?;
    // The estimate from a pilot of the same work: one Jacobian of the first
    // rows; an iteration evaluates one of all rows.
    let k = data.rows.len().min(8);
    let pilot_data = Measurements {
        file: data.file.clone(),
        rows: data.rows[..k].to_vec(),
    };
    let (estimate, _) = stewart_opt::work::pilot(
        "identify",
        "Jacobian rows",
        data.rows.len() as u64,
        (data.rows.len() as u64).saturating_mul(args.max_iterations.max(1)),
        k as u64,
        format!(
            "per iteration, {} iteration(s) at most, {columns} columns",
            args.max_iterations
        ),
        || {
            stewart_opt::calibration::identification_jacobian(
                &model,
                &pilot_data,
                &free,
                &scales,
                options.residual,
                model.characteristic_length(),
                &stewart_opt::FkOptions::default(),
            )
        },
    );
    super::announce(&estimate, global);
    let r = identify(&model, &data, &free, &options)?;
    let units = platform.units().as_str();
    let kinds = model.parameter_kinds();
    let kind_of = |c: usize| unknown_kind(&r, &kinds, c);
    let start = model.parameters();
    let mut params = Map::new();
    let mut errs = Map::new();
    for (c, name) in r.names.iter().enumerate() {
        params.insert(name.clone(), json!(shown(kind_of(c), r.values[c])));
        errs.insert(
            name.clone(),
            json!(r.std_errors[c].map(|s| shown(kind_of(c), s))),
        );
    }
    let truth_u = truth.as_ref().map(|t| t.parameters());
    let free_error = |vals: &[f64]| -> Option<f64> {
        truth_u.as_ref().map(|t| {
            vals.iter()
                .zip(&r.free)
                .map(|(v, &k)| ((v - t[k]) / scales[k]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
    };
    let history: Vec<Value> = r
        .history
        .iter()
        .map(|h| json!({"iteration": h.iteration, "residual_rms": h.residual_rms, "parameter_error_scaled": free_error(&h.free_values)}))
        .collect();
    let determined = r.observability.base_set.clone();
    let undetermined = r.observability.undetermined();
    let doc = json!({
        "command": "identify",
        "platform": platform.name(),
        "units": units,
        "angle_unit": "deg",
        "model": model.model_name(),
        "measurements": args.measurements.display().to_string(),
        "poses": data.rows.len(),
        "residual": options.residual,
        "method": options.method,
        "regularisation": options.regularisation,
        "status": r.status.name(),
        "estimate": estimate,
        "status_detail": r.status,
        "parameters": params,
        "std_errors": errs,
        "rank": r.rank,
        "condition_number": r.condition_number,
        "iterations": r.iterations,
        "residual_rms_before": r.residual_rms_before,
        "residual_rms_after": r.residual_rms_after,
        "final_step_scaled": r.final_step,
        "determined": determined,
        "frames": args.frames,
        "gauge_fixed": r.gauge_fixed,
        "undetermined": undetermined,
        "null_space": observability_json(&r.observability)["null_space"],
        "history": history,
        "out_params": args.out_params.as_ref().map(|p| p.display().to_string()),
    });
    // Report folder.
    out_dir
        .create()
        .map_err(|e| CliError::Failed(e.to_string()))?;
    let mut rep = Report::new(&out, "identify", "Parameter identification")
        .map_err(|e| CliError::Failed(e.to_string()))?;
    rep.text(&format!(
        "Model `{}`, {} free parameters, {} measurements from `{}`, residual `{}` ({}), solver `{:?}`, regularisation `{:?}`.\n\nStatus: **{}**; rank {} of {}; {} iterations; residual RMS {:.4e} → {:.4e} {units} (rotation residuals weighted by the characteristic length).\n\nThe pose residual is the right choice when the pose measurement carries the noise; the inverse residual when the leg readings do. Lengths in {units}, angles in degrees; standard errors from the residual variance.\n",
        model.model_name(), r.names.len(), data.rows.len(), args.measurements.display(),
        match options.residual { ResidualKind::Pose => "pose", ResidualKind::Inverse => "inverse" },
        match options.residual { ResidualKind::Pose => "measured pose vs forward kinematics, eqs. 5.3-5.12", ResidualKind::Inverse => "readings vs inverse kinematics of the measured pose" },
        options.method, options.regularisation, r.status.name(), r.rank, r.names.len(), r.iterations, r.residual_rms_before, r.residual_rms_after,
    ));
    if args.frames {
        rep.text(&format!("Measurement frames identified (`tracker.*`: pose of {{B}} in the tracker frame; `plate_target.*`: target frame in {{P}}; translations in {units}, rotation vectors in degrees). Their gauge freedom (rigid motions of the base and plate joints that the frames absorb) was fixed by holding {} at their start values.\n", if r.gauge_fixed.is_empty() { "nothing".to_string() } else { r.gauge_fixed.join(", ") }));
    }
    if !undetermined.is_empty() {
        rep.text(&format!(
            "Not determined by the data (null-space combinations, scaled units): {}\n",
            r.observability
                .null_space
                .iter()
                .map(Observability::combination_text)
                .collect::<Vec<_>>()
                .join("; ")
        ));
    }
    let fail = |e: stewart_opt::report::ReportError| CliError::Failed(e.to_string());
    // one quantity per axis: the residual and (with --truth) the parameter
    // error in panels of their own, each on a log axis
    let mut conv = vec![Plot::new(
        "residual RMS",
        "iteration",
        format!("residual RMS [{units}]"),
    )
    .log_y()
    .with(Series::new(
        "residual RMS",
        r.history
            .iter()
            .map(|h| (h.iteration as f64, h.residual_rms.max(1e-20)))
            .collect(),
    ))];
    if truth_u.is_some() {
        conv.push(
            Plot::new(
                "parameter error against the truth",
                "iteration",
                "parameter error norm (in parameter scales)",
            )
            .log_y()
            .with(Series::new(
                "parameter error norm",
                r.history
                    .iter()
                    .filter_map(|h| {
                        free_error(&h.free_values).map(|e| (h.iteration as f64, e.max(1e-20)))
                    })
                    .collect(),
            )),
        );
    }
    rep.panels("identify_convergence.svg", "Identification convergence", &conv, "residual RMS (and parameter error norm with --truth) vs iteration, as the seed's Figs. 5.3, 5.8, 5.9").map_err(fail)?;
    rep.csv(
        "identify_history.csv",
        &["iteration", "residual_rms", "parameter_error_scaled"],
        r.history.iter().map(|h| {
            vec![
                h.iteration.to_string(),
                format!("{:e}", h.residual_rms),
                free_error(&h.free_values)
                    .map(|e| format!("{e:e}"))
                    .unwrap_or_default(),
            ]
        }),
        "the data of identify_convergence.svg",
    )
    .map_err(fail)?;
    rep.csv(
        "identify_parameters.csv",
        &["name", "kind", "start", "identified", "std_error", "truth"],
        r.names.iter().enumerate().map(|(c, n)| {
            let k = kind_of(c);
            let st = if c < r.free.len() {
                shown(k, start[r.free[c]])
            } else {
                f64::NAN
            };
            let tr = truth_u
                .as_ref()
                .and_then(|t| (c < r.free.len()).then(|| shown(k, t[r.free[c]])));
            vec![
                n.clone(),
                format!("{k:?}").to_lowercase(),
                if st.is_finite() {
                    format!("{st:?}")
                } else {
                    String::new()
                },
                format!("{:?}", shown(k, r.values[c])),
                r.std_errors[c]
                    .map(|s| format!("{:e}", shown(k, s)))
                    .unwrap_or_default(),
                tr.map(|t| format!("{t:?}")).unwrap_or_default(),
            ]
        }),
        &format!("identified parameters ({units}, degrees), standard errors, start and truth"),
    )
    .map_err(fail)?;
    if let Some(t) = &truth_u {
        let pts = |vals: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
            r.free
                .iter()
                .enumerate()
                .map(|(c, &k)| (c as f64, (vals(c) - t[k]) / scales[k]))
                .collect()
        };
        // parameters are discrete items: markers on a named axis
        let plot = Plot::new(
            "Parameter errors before and after identification (in units of the parameter scales)",
            "parameter",
            "error / scale (dimensionless)",
        )
        .linear_y()
        .named_x(r.names[..r.free.len()].to_vec())
        .with(
            Series::new("initial", pts(&|c| start[r.free[c]]))
                .with_mark(stewart_opt::report::svg::Mark::Points),
        )
        .with(
            Series::new("final", pts(&|c| r.values[c]))
                .with_mark(stewart_opt::report::svg::Mark::Points),
        );
        rep.plot(
            "identify_errors.svg",
            &plot,
            "initial and final parameter errors, as the seed's Figs. 5.5 and 5.7",
        )
        .map_err(fail)?;
    }
    rep.json("identify.json", &doc, "the JSON result of identify")
        .map_err(fail)?;
    let dir = rep
        .finish(&format!("stewart-opt reports: {}", platform.name()), None)
        .map_err(fail)?;
    // Parameter file.
    if let Some(p) = &args.out_params {
        if !r.status.is_success() {
            return Err(CliError::Failed(format!(
                "identification {} (rank {} of {}); {} not written",
                r.status.name(),
                r.rank,
                r.names.len(),
                p.display()
            )));
        }
        write_new(p, &r.model.to_params_toml(platform.units()))?;
    }
    if global.json {
        print_json(&doc);
    } else {
        print_text(&r, &platform, &kinds, &dir);
    }
    if r.status.is_success() {
        Ok(())
    } else {
        Err(CliError::Failed(format!(
            "identification {} (rank {} of {}, final step {})",
            r.status.name(),
            r.rank,
            r.names.len(),
            stewart_opt::input::show(r.final_step)
        )))
    }
}

/// Kind of unknown `c`, as the identification reports it
/// ([`Identification::kinds`]).
fn unknown_kind(r: &Identification<Model>, _kinds: &[ParameterKind], c: usize) -> ParameterKind {
    r.kinds[c]
}

fn print_text(r: &Identification<Model>, platform: &Platform, kinds: &[ParameterKind], dir: &Path) {
    let units = platform.units().as_str();
    println!(
        "status: {}  rank {} of {}  iterations {}",
        r.status.name(),
        r.rank,
        r.names.len(),
        r.iterations
    );
    println!(
        "residual RMS: {:.4e} -> {:.4e} {units}",
        r.residual_rms_before, r.residual_rms_after
    );
    println!(
        "{:<12} {:>18} {:>12}   ({units}, deg)",
        "parameter", "identified", "std error"
    );
    for (c, n) in r.names.iter().enumerate() {
        let k = unknown_kind(r, kinds, c);
        let se = r.std_errors[c]
            .map(|s| format!("{:.3e}", shown(k, s)))
            .unwrap_or_else(|| "-".into());
        println!("{n:<12} {:>18.10} {se:>12}", shown(k, r.values[c]));
    }
    for c in &r.observability.null_space {
        println!("undetermined: {}", Observability::combination_text(c));
    }
    if !r.gauge_fixed.is_empty() {
        println!("gauge fixed by holding: {}", r.gauge_fixed.join(", "));
    }
    println!("report: {}", dir.display());
}
