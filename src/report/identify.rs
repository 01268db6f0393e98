//! The `identify` section of a calibration report (chapter 5, issue 16):
//! the run in words (model, residual, solver, status, the noise model and
//! where it came from, outliers, warnings, frames, what the data do not
//! determine), the convergence figure (residual RMS, and with the truth
//! the parameter error, per iteration, as the seed's Figs. 5.3, 5.8, 5.9),
//! the parameter errors before and after (Figs. 5.5, 5.7), and the data:
//! history, parameters with standard errors, standardised residuals.
//!
//! The CLI computes, builds an [`IdentifyView`] and calls [`write`]; the
//! JSON result and the folder's index stay with the caller.

use super::svg::{Mark, Plot, Series};
use super::{Report, ReportError};
use crate::calibration::{Identification, IdentifyOptions, Observability, ResidualKind};
use crate::model::ParameterKind;

/// What the section shows.
#[derive(Debug, Clone)]
pub struct IdentifyView<'a, M> {
    /// The identification.
    pub result: &'a Identification<M>,
    /// Its settings.
    pub options: &'a IdentifyOptions,
    /// Model name (`conventional`, `accurate`).
    pub model: &'a str,
    /// Length unit name.
    pub unit: &'a str,
    /// The measurement file, as the user named it.
    pub measurements: String,
    /// Number of measurements.
    pub poses: usize,
    /// Whether the measurement frames were identified.
    pub frames: bool,
    /// Start values of all model parameters (model order).
    pub start: &'a [f64],
    /// True values of all model parameters (simulated data), if known.
    pub truth: Option<&'a [f64]>,
    /// Scales of all model parameters (model order).
    pub scales: &'a [f64],
    /// Where the noise model came from (`command line`, `campaign FILE`,
    /// …); `None`: nothing given (every channel estimated).
    pub noise_source: Option<String>,
}

/// A value in file units: degrees for angles.
pub fn shown(kind: ParameterKind, v: f64) -> f64 {
    match kind {
        ParameterKind::Angle => v.to_degrees(),
        _ => v,
    }
}

/// Norm of the free parameters' errors against `truth` in units of their
/// scales, `‖(u_F − u*_F)/s_F‖` (`values` in the order of `free`).
pub fn parameter_error(truth: &[f64], scales: &[f64], free: &[usize], values: &[f64]) -> f64 {
    values
        .iter()
        .zip(free)
        .map(|(v, &k)| ((v - truth[k]) / scales[k]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The noise model of a fit in words: σ per channel, given or estimated,
/// and the variance factor.
pub fn noise_text<M>(r: &Identification<M>, units: &str) -> String {
    let n = &r.noise;
    let mut parts = Vec::new();
    let tag = |e: bool| if e { "estimated" } else { "given" };
    if let Some(s) = n.sigma.position {
        parts.push(format!(
            "position {s:.3e} {units} ({})",
            tag(n.estimated[0])
        ));
    }
    if let Some(s) = n.sigma.rotation {
        parts.push(format!(
            "rotation {:.3e}° ({})",
            s.to_degrees(),
            tag(n.estimated[1])
        ));
    }
    if let Some(s) = n.sigma.reading {
        parts.push(format!("reading {s:.3e} {units} ({})", tag(n.estimated[2])));
    }
    format!(
        "{}; variance factor {:.3}",
        parts.join(", "),
        n.variance_factor
    )
}

/// Write the section's text, figures and data into `rep`.
pub fn write<M>(rep: &mut Report, v: &IdentifyView<'_, M>) -> Result<(), ReportError> {
    let r = v.result;
    let options = v.options;
    let units = v.unit;
    let kind_of = |c: usize| r.kinds[c];
    let free_error = |vals: &[f64]| -> Option<f64> {
        v.truth.map(|t| parameter_error(t, v.scales, &r.free, vals))
    };
    let noise_from = match &v.noise_source {
        Some(s) => format!(" Noise given in {s}; channels not given estimated from the residuals."),
        None => String::new(),
    };
    rep.text(&format!(
        "Model `{}`, {} free parameters, {} measurements from `{}`, residual `{}` ({}), solver `{:?}`, regularisation `{:?}`.\n\nStatus: **{}**; rank {} of {}; {} iterations; residual RMS {:.4e} → {:.4e} {units} (unweighted; rotation rows in rad).\n\nThe pose residual is the right choice when the pose measurement carries the noise; the inverse residual when the leg readings do. Lengths in {units}, angles in degrees; residual rows weighted by 1/σ of their channel; standard errors from the weighted fit.\n\nNoise model (1σ): {}.{noise_from}\n",
        v.model,
        r.names.len(),
        v.poses,
        v.measurements,
        match options.residual {
            ResidualKind::Pose => "pose",
            ResidualKind::Inverse => "inverse",
        },
        match options.residual {
            ResidualKind::Pose => "measured pose vs forward kinematics, eqs. 5.3-5.12",
            ResidualKind::Inverse => "readings vs inverse kinematics of the measured pose",
        },
        options.method,
        options.regularisation,
        r.status.name(),
        r.rank,
        r.names.len(),
        r.iterations,
        r.residual_rms_before,
        r.residual_rms_after,
        noise_text(r, units),
    ));
    if !r.outliers.is_empty() {
        rep.text(&format!(
            "Outliers (standardised residual beyond the χ² 99.9 % quantile of their row): {}.\n",
            r.outliers
                .iter()
                .map(|o| format!("row {} (line {}, score {:.1})", o.row, o.line, o.score))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    for w in &r.warnings {
        rep.text(&format!("**Warning:** {w}\n"));
    }
    if v.frames {
        rep.text(&format!("Measurement frames identified (`tracker.*`: pose of {{B}} in the tracker frame; `plate_target.*`: target frame in {{P}}; translations in {units}, rotation vectors in degrees). Their gauge freedom (rigid motions of the base and plate joints that the frames absorb) was fixed by holding {} at their start values.\n", if r.gauge_fixed.is_empty() { "nothing".to_string() } else { r.gauge_fixed.join(", ") }));
    }
    if !r.observability.null_space.is_empty() {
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
    // one quantity per axis: the residual and (with the truth) the
    // parameter error in panels of their own, each on a log axis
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
    if v.truth.is_some() {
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
    rep.panels("identify_convergence.svg", "Identification convergence", &conv, "residual RMS (and parameter error norm with --truth) vs iteration, as the seed's Figs. 5.3, 5.8, 5.9")?;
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
    )?;
    rep.csv(
        "identify_parameters.csv",
        &["name", "kind", "start", "identified", "std_error", "truth"],
        r.names.iter().enumerate().map(|(c, n)| {
            let k = kind_of(c);
            let st = if c < r.free.len() {
                shown(k, v.start[r.free[c]])
            } else {
                f64::NAN
            };
            let tr = v
                .truth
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
    )?;
    if let Some(t) = v.truth {
        let pts = |vals: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
            r.free
                .iter()
                .enumerate()
                .map(|(c, &k)| (c as f64, (vals(c) - t[k]) / v.scales[k]))
                .collect()
        };
        let plot = Plot::new(
            "Parameter errors before and after identification (in units of the parameter scales)",
            "parameter",
            "error / scale (dimensionless)",
        )
        .linear_y()
        .named_x(r.names[..r.free.len()].to_vec())
        .with(Series::new("initial", pts(&|c| v.start[r.free[c]])).with_mark(Mark::Points))
        .with(Series::new("final", pts(&|c| r.values[c])).with_mark(Mark::Points));
        rep.plot(
            "identify_errors.svg",
            &plot,
            "initial and final parameter errors, as the seed's Figs. 5.5 and 5.7",
        )?;
    }
    rep.csv(
        "identify_residuals.csv",
        &["row", "line", "score", "weight", "s1", "s2", "s3", "s4", "s5", "s6"],
        r.residuals.iter().map(|q| {
            let mut row = vec![
                q.row.to_string(),
                q.line.to_string(),
                format!("{:e}", q.score),
                format!("{:e}", q.weight),
            ];
            let comps: Vec<f64> = q
                .position
                .iter()
                .flatten()
                .chain(q.rotation.iter().flatten())
                .chain(q.reading.iter().flatten())
                .copied()
                .collect();
            row.extend(comps.iter().map(|c| format!("{c:e}")));
            row.resize(10, String::new());
            row
        }),
        "standardised residuals per measurement row (position then rotation components, or readings), their RMS score and robust weight",
    )?;
    Ok(())
}
