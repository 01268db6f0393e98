//! What the calibration commands `identify` and `observe` share: the
//! free-parameter and scale flags, the free set and scales they give, the
//! null space as JSON and the indices' definitions for the reports.

use super::{CliError, ModelKind};
use serde_json::{json, Map, Value};
use std::path::PathBuf;
use stewart_opt::calibration::{scales, Observability};
use stewart_opt::model::Model;
use stewart_opt::tolerance::ToleranceProblem;
use stewart_opt::KinematicModel;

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

/// The null-space combinations, one `{name: coefficient}` object each.
pub fn null_space_json(o: &Observability) -> Vec<Value> {
    o.null_space
        .iter()
        .map(|c| {
            let mut m = Map::new();
            for (n, v) in c {
                m.insert(n.clone(), json!(v));
            }
            Value::Object(m)
        })
        .collect()
}

/// Markdown definitions of the indices, for the report.
pub const INDEX_DEFINITIONS: &str = "Indices of the scaled identification Jacobian J·S (S = parameter scales, so the unknowns are dimensionless), with m parameters, s poses and singular values σ1 ≥ … ≥ σm:\n\n- O1 (Borm–Menq): (σ1·…·σm)^(1/m)/√s — larger is better;\n- O2: σm/σ1, the inverse condition number;\n- O3: σm, the minimum singular value;\n- O4 (noise amplification): σm²/σ1;\n- O5: 1/Σ(1/σi).\n\nRank: number of σi above the threshold (relative tolerance × σ1). Null-space combinations are in scaled units (z = u/scale): moving the parameters along one changes no residual to first order.\n";
