//! The `observe` section of a calibration report (issue 17): the
//! recommendation first, then per parameter (expected standard error
//! against the scale), the weak combinations (top coefficients by name),
//! per pose (leverage, criterion loss, the poses in the workspace coloured
//! by contribution), several pose sets side by side, and the numerical
//! observability (spectrum with the noise floor, O1–O5).
//!
//! Figures use the helpers of [`super::svg`]; values that span decades are
//! drawn on log axes.

use super::svg::{Mark, Plot, Series};
use super::{Report, ReportError};
use crate::calibration::pose_set::Assessment;
use crate::calibration::precision::{ParameterStatus, WeakCombination};
use crate::model::ParameterKind;
use crate::pose::Pose;

/// One pose set of the report.
#[derive(Debug, Clone)]
pub struct SetView<'a> {
    /// Its name (the pose file).
    pub label: String,
    /// Short name for file names and legends (`set1`, …).
    pub key: String,
    /// The poses, in file order.
    pub poses: &'a [Pose],
    /// The analysis.
    pub assessment: &'a Assessment,
    /// The recommendation in words.
    pub recommendation: String,
}

/// What the section shows.
#[derive(Debug, Clone)]
pub struct ObserveView<'a> {
    /// Model name (`conventional`, `accurate`).
    pub model: &'a str,
    /// Length unit name.
    pub unit: &'a str,
    /// Kind of each unknown (column order).
    pub kinds: &'a [ParameterKind],
    /// Where the scales come from (`tolerances of FILE`, `default scales`).
    pub scales_from: String,
    /// The noise model in words.
    pub noise: String,
    /// The pose sets (one or more).
    pub sets: Vec<SetView<'a>>,
    /// With several sets: the comparison in words.
    pub comparison: Option<String>,
    /// Markdown appended at the end (index definitions, frames notes).
    pub notes: String,
}

/// A value in file units (degrees for angles).
pub fn shown(kind: ParameterKind, v: f64) -> f64 {
    match kind {
        ParameterKind::Angle => v.to_degrees(),
        _ => v,
    }
}

/// The unit of a parameter kind.
pub fn unit_of(kind: ParameterKind, unit: &str) -> &str {
    match kind {
        ParameterKind::Angle => "deg",
        _ => unit,
    }
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.3e}")).unwrap_or_else(|| "—".into())
}

fn combination_rows(c: &[WeakCombination], kind: &str) -> Vec<Vec<String>> {
    c.iter()
        .enumerate()
        .map(|(i, w)| {
            let mut r = vec![
                kind.to_string(),
                (i + 1).to_string(),
                w.std_error.map(|s| format!("{s:e}")).unwrap_or_default(),
            ];
            for k in 0..5 {
                match w.top.get(k) {
                    Some((n, v)) => {
                        r.push(n.clone());
                        r.push(format!("{v:.6}"));
                    }
                    None => {
                        r.push(String::new());
                        r.push(String::new());
                    }
                }
            }
            r.push(w.rest_count.to_string());
            r.push(format!("{:.6}", w.rest_max));
            r.push(format!("{:.6}", w.rest_share));
            r
        })
        .collect()
}

/// Write the section's text, figures and data into `rep`.
pub fn write(rep: &mut Report, v: &ObserveView) -> Result<(), ReportError> {
    let several = v.sets.len() > 1;
    // 1. The recommendation, first.
    let mut t = String::new();
    if let Some(c) = &v.comparison {
        t.push_str(&format!("**Comparison.** {c}\n\n"));
    }
    for s in &v.sets {
        if several {
            t.push_str(&format!(
                "**{}** (`{}`): {}\n\n",
                s.key, s.label, s.recommendation
            ));
        } else {
            t.push_str(&format!("**Recommendation.** {}\n\n", s.recommendation));
        }
    }
    t.push_str(&format!(
        "Noise (1σ): {}. Model `{}`, {} unknowns; scales: {}. Lengths in {}, angles in degrees. A parameter is *determined* when its expected standard error (σ·√diag((JᵀWJ)⁺), W the inverse noise covariance) is below its scale, *poor* when above, *undetermined* when no pose set of this kind can separate it (numerical null space). The recommended set holds the parameters outside the *effective rank* (the directions resolvable above the noise floor); identify it with `identify --free <the recommended set>`.\n",
        v.noise,
        v.model,
        v.sets[0].assessment.names.len(),
        v.scales_from,
        v.unit
    ));
    rep.text(&t);
    // 2. Several sets side by side.
    if several {
        let mut t = String::from("\n### Pose sets side by side\n\n| set | file | poses | rank | effective rank | determined | poor | undetermined | median σ/scale | worst σ/scale | O1 |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
        let mut plot = Plot::new(
            "Expected standard error of each parameter, sorted, per pose set (lower is better)",
            "parameters, best determined first (count)",
            "expected standard error / scale (dimensionless)",
        )
        .log_y();
        for (k, s) in v.sets.iter().enumerate() {
            let p = &s.assessment.precision;
            let (d, po, u) = p.counts();
            let mut r: Vec<f64> = p.ratios.iter().flatten().copied().collect();
            r.sort_by(f64::total_cmp);
            let med = r.get(r.len() / 2).copied();
            t.push_str(&format!(
                "| {} | `{}` | {} | {} | {} | {d} | {po} | {u} | {} | {} | {:.4e} |\n",
                s.key,
                s.label,
                p.poses,
                p.rank,
                p.effective_rank,
                fmt_opt(med),
                fmt_opt(r.last().copied()),
                s.assessment.observability.indices.O1
            ));
            plot = plot.with(
                Series::new(
                    format!("{} ({})", s.key, s.label),
                    r.iter()
                        .enumerate()
                        .filter(|(_, x)| **x > 0.0)
                        .map(|(i, x)| ((i + 1) as f64, *x))
                        .collect(),
                )
                .with_colour(k),
            );
        }
        let n = v.sets[0].assessment.names.len() as f64;
        plot = plot.with(
            Series::new("scale (tolerance)", vec![(1.0, 1.0), (n, 1.0)])
                .with_mark(Mark::Line)
                .with_colour(7),
        );
        t.push_str("\nUndetermined parameters have no standard error and are left out of the sorted curves; a curve that ends early has more of them.\n");
        rep.text(&t);
        rep.plot(
            "observe_sets.svg",
            &plot,
            "the pose sets compared: each parameter's expected standard error over its scale, sorted (below 0: determined to better than the tolerance)",
        )?;
    }
    for (k, s) in v.sets.iter().enumerate() {
        write_set(rep, v, s, k, several)?;
    }
    write_spectrum(rep, v)?;
    rep.text(&v.notes);
    Ok(())
}

fn write_set(
    rep: &mut Report,
    v: &ObserveView,
    s: &SetView,
    k: usize,
    several: bool,
) -> Result<(), ReportError> {
    let a = s.assessment;
    let p = &a.precision;
    let sfx = if several {
        format!("_{}", s.key)
    } else {
        String::new()
    };
    let head = if several {
        format!(" — {} (`{}`)", s.key, s.label)
    } else {
        String::new()
    };
    // Per parameter.
    let m = a.names.len();
    let mut t = format!("\n### Per parameter{head}\n\n");
    let rows: Vec<usize> = if m <= 60 {
        (0..m).collect()
    } else {
        t.push_str(&format!("{m} unknowns: the table lists those not determined; all are in `observe_parameters{sfx}.csv`.\n\n"));
        (0..m)
            .filter(|&c| p.status[c] != ParameterStatus::Determined)
            .collect()
    };
    t.push_str("| parameter | unit | scale | expected σ | σ / scale | status | σ, recommended set only |\n|---|---|---|---|---|---|---|\n");
    for &c in &rows {
        let kind = v.kinds[c];
        let sh = |x: Option<f64>| fmt_opt(x.map(|x| shown(kind, x)));
        t.push_str(&format!(
            "| {} | {} | {:.3e} | {} | {} | {} | {} |\n",
            a.names[c],
            unit_of(kind, v.unit),
            shown(kind, a.scales[c]),
            sh(p.expected_std_errors[c]),
            p.ratios[c]
                .map(|r| format!("{r:.3}"))
                .unwrap_or_else(|| "—".into()),
            p.status[c].name(),
            sh(p.base_std_errors[c])
        ));
    }
    rep.text(&t);
    // parameters are discrete items: markers, on an axis named by parameter
    // where the names fit (else by their row in the table)
    let named = m <= 48;
    let x_of = |c: usize| if named { c as f64 } else { (c + 1) as f64 };
    let mut plot = Plot::new(
        format!("Expected standard error per parameter{head}"),
        if named {
            "parameter"
        } else {
            "parameter (row of the table)"
        },
        "expected standard error / scale (dimensionless)",
    )
    .log_y();
    if named {
        plot = plot.named_x(a.names.clone());
    }
    for (status, colour) in [(ParameterStatus::Determined, 2), (ParameterStatus::Poor, 1)] {
        let pts: Vec<(f64, f64)> = (0..m)
            .filter(|&c| p.status[c] == status)
            .filter_map(|c| p.ratios[c].filter(|r| *r > 0.0).map(|r| (x_of(c), r)))
            .collect();
        if !pts.is_empty() {
            plot = plot.with(
                Series::new(status.name(), pts)
                    .with_mark(Mark::Points)
                    .with_colour(colour),
            );
        }
    }
    plot = plot.with(
        Series::new(
            "scale (tolerance)",
            vec![(x_of(0), 1.0), (x_of(m.saturating_sub(1)), 1.0)],
        )
        .with_mark(Mark::Line)
        .with_colour(7),
    );
    rep.plot(
        &format!("observe_parameters{sfx}.svg"),
        &plot,
        "each parameter's expected standard error over its scale (log axis; below 1: determined to better than its tolerance); undetermined parameters are not drawn",
    )?;
    rep.csv(
        &format!("observe_parameters{sfx}.csv"),
        &[
            "parameter",
            "unit",
            "scale",
            "expected_std_error",
            "ratio",
            "status",
            "in_recommended_set",
            "std_error_recommended_set",
        ],
        (0..m).map(|c| {
            let kind = v.kinds[c];
            let o = |x: Option<f64>| x.map(|x| format!("{:e}", shown(kind, x))).unwrap_or_default();
            vec![
                a.names[c].clone(),
                unit_of(kind, v.unit).to_string(),
                format!("{:e}", shown(kind, a.scales[c])),
                o(p.expected_std_errors[c]),
                p.ratios[c].map(|r| format!("{r:e}")).unwrap_or_default(),
                p.status[c].name().to_string(),
                p.base_columns.contains(&c).to_string(),
                o(p.base_std_errors[c]),
            ]
        }),
        "per parameter: scale, expected standard error at this noise (empty: undetermined), ratio, status, and the standard error when only the recommended set is identified",
    )?;
    // Weak combinations.
    let mut t = format!("\n### Weak combinations{head}\n\n");
    if p.poor_combinations.is_empty() && p.null_combinations.is_empty() {
        t.push_str("None: every direction is resolvable above the noise floor.\n");
    } else {
        t.push_str(&format!(
            "{} poorly identifiable (resolvable numerically, below the noise floor; expected standard error along each in scale units) and {} unidentifiable (null space, canonical: the leading parameter has coefficient 1) combinations, in scaled units (z = u/scale), largest coefficients first, the rest counted.\n\n",
            p.poor_combinations.len(),
            p.null_combinations.len()
        ));
        let show = 12;
        for w in p.poor_combinations.iter().take(show) {
            t.push_str(&format!(
                "- poor (σ {:.2} scale units): {}\n",
                w.std_error.unwrap_or(f64::NAN),
                w.text()
            ));
        }
        if p.poor_combinations.len() > show {
            t.push_str(&format!(
                "- … {} more poorly identifiable\n",
                p.poor_combinations.len() - show
            ));
        }
        for w in p.null_combinations.iter().take(show) {
            t.push_str(&format!("- unidentifiable: {}\n", w.text()));
        }
        if p.null_combinations.len() > show {
            t.push_str(&format!(
                "- … {} more unidentifiable\n",
                p.null_combinations.len() - show
            ));
        }
        t.push_str(&format!(
            "\nAll of them: `observe_weak_combinations{sfx}.csv`.\n"
        ));
    }
    rep.text(&t);
    let mut rows = combination_rows(&p.poor_combinations, "poor");
    rows.extend(combination_rows(&p.null_combinations, "unidentifiable"));
    let mut header = vec!["kind", "number", "std_error_scaled"];
    let names: Vec<String> = (1..=5)
        .flat_map(|i| [format!("parameter{i}"), format!("coefficient{i}")])
        .collect();
    header.extend(names.iter().map(String::as_str));
    header.extend(["rest_count", "rest_max", "rest_share"]);
    rep.csv(
        &format!("observe_weak_combinations{sfx}.csv"),
        &header,
        rows,
        "weak combinations (scaled units): the five largest coefficients by name, then how many more, their largest magnitude and their share of the vector's norm",
    )?;
    // Per pose.
    let pc = &p.pose_contributions;
    let mut ranked: Vec<&_> = pc.iter().collect();
    ranked.sort_by_key(|c| c.rank);
    let name = |r: usize| format!("#{r}");
    let top: Vec<String> = ranked.iter().take(5).map(|c| name(c.row)).collect();
    let red = p.redundant();
    let mut t = format!(
        "\n### Per pose{head}\n\nContribution of each pose to the recommended set ({} parameters): leverage (0–6, sums to {}) and the loss of the D criterion (log det of the whitened information matrix) if it is dropped; ranked in `observe_poses{sfx}.csv`. Most informative: {}. ",
        p.base_columns.len(),
        p.base_columns.len(),
        top.join(", ")
    );
    let essential = pc.iter().filter(|c| c.criterion_loss.is_none()).count();
    if essential > 0 {
        t.push_str(&format!("{essential} poses are essential (without one of them the recommended set is no longer determined). "));
    }
    if red.is_empty() {
        t.push_str("No pose is redundant.\n");
    } else {
        t.push_str(&format!(
            "Redundant (loss below {:.0} % of the mean): {}.\n",
            100.0 * p.redundant_fraction,
            red.iter().map(|r| name(*r)).collect::<Vec<_>>().join(", ")
        ));
    }
    rep.text(&t);
    rep.csv(
        &format!("observe_poses{sfx}.csv"),
        &[
            "row",
            "x",
            "y",
            "z",
            "roll_deg",
            "pitch_deg",
            "yaw_deg",
            "leverage",
            "criterion_loss",
            "rank",
            "redundant",
        ],
        ranked.iter().map(|c| {
            let mut r = vec![c.row.to_string()];
            r.extend(s.poses[c.row - 1].to_array_deg().iter().map(|x| format!("{x}")));
            r.push(format!("{:.6e}", c.leverage));
            r.push(
                c.criterion_loss
                    .map(|l| format!("{l:.6e}"))
                    .unwrap_or_default(),
            );
            r.push(c.rank.to_string());
            r.push(c.redundant.to_string());
            r
        }),
        &format!("per pose, most informative first: the pose ({}, degrees), leverage, D loss if dropped (empty: essential, the recommended set is not determined without it), rank, redundant", v.unit),
    )?;
    let n = pc.len();
    let group = |c: &crate::calibration::precision::PoseContribution| -> usize {
        if c.redundant {
            3
        } else if c.rank <= n.div_ceil(4) {
            0
        } else if c.rank <= n - n / 4 {
            1
        } else {
            2
        }
    };
    let labels = [
        "top quarter (most informative)",
        "middle half",
        "bottom quarter",
        "redundant",
    ];
    for (file, (ia, ib), (la, lb)) in [
        ("xy", (0usize, 1usize), ("x", "y")),
        ("xz", (0, 2), ("x", "z")),
    ] {
        let mut plot = Plot::new(
            format!(
                "Poses coloured by their contribution (D loss if dropped), {la}{lb} view{head}"
            ),
            format!("{la} [{}]", v.unit),
            format!("{lb} [{}]", v.unit),
        );
        plot.equal_aspect = true;
        for (g, label) in labels.iter().enumerate() {
            let pts: Vec<(f64, f64)> = pc
                .iter()
                .filter(|c| group(c) == g)
                .map(|c| {
                    let q = &s.poses[c.row - 1].position;
                    (q[ia], q[ib])
                })
                .collect();
            if !pts.is_empty() {
                plot = plot.with(
                    Series::new(*label, pts)
                        .with_mark(Mark::Points)
                        .with_colour([1, 3, 0, 7][g]),
                );
            }
        }
        rep.plot(
            &format!("observe_poses_{file}{sfx}.svg"),
            &plot,
            &format!(
                "the poses in the workspace ({la}{lb} view, {}), coloured by contribution rank",
                v.unit
            ),
        )?;
    }
    let _ = k;
    Ok(())
}

fn write_spectrum(rep: &mut Report, v: &ObserveView) -> Result<(), ReportError> {
    let several = v.sets.len() > 1;
    let mut plot = Plot::new(
        "Spectrum of the whitened scaled identification Jacobian, with the noise floor",
        "direction, strongest first (count)",
        "whitened singular value (signal per unit of noise)",
    )
    .log_y();
    let mut m = 1.0f64;
    for (k, s) in v.sets.iter().enumerate() {
        let p = &s.assessment.precision;
        m = m.max(p.whitened_singular_values.len() as f64);
        let pts: Vec<(f64, f64)> = p
            .whitened_singular_values
            .iter()
            .enumerate()
            .filter(|(_, x)| **x > 0.0)
            .map(|(i, x)| ((i + 1) as f64, *x))
            .collect();
        let name = if several {
            format!("{} whitened singular values", s.key)
        } else {
            "whitened singular values".into()
        };
        plot = plot.with(Series::new(name, pts).with_colour(k));
    }
    let p0 = &v.sets[0].assessment.precision;
    let f = p0.noise_floor;
    plot = plot.with(
        Series::new(
            "noise floor (standard error = 1 scale unit)",
            vec![(1.0, f), (m, f)],
        )
        .with_mark(Mark::Line)
        .with_colour(3),
    );
    // the round-off line only where something is below it (else it only
    // squeezes the scale)
    if p0.threshold > 0.0 && p0.rank < p0.whitened_singular_values.len() {
        let th = p0.threshold;
        plot = plot.with(
            Series::new(
                "round-off threshold (numerical rank)",
                vec![(1.0, th), (m, th)],
            )
            .with_mark(Mark::Line)
            .with_colour(7),
        );
    }
    let mut t = String::from("\n### Numerical observability\n\n");
    for s in &v.sets {
        let o = &s.assessment.observability;
        let p = &s.assessment.precision;
        t.push_str(&format!(
            "{}Rank {} of {} (numerical, threshold {:.3e}), effective rank **{}** (above the noise floor); condition number {}. | O1 {:.4e} | O2 {:.4e} | O3 {:.4e} | O4 {:.4e} | O5 {:.4e} |\n\n",
            if several { format!("{}: ", s.key) } else { String::new() },
            o.rank,
            o.names.len(),
            o.threshold,
            p.effective_rank,
            o.condition_number
                .map(|c| format!("{c:.4e}"))
                .unwrap_or_else(|| "infinite (rank-deficient)".into()),
            o.indices.O1,
            o.indices.O2,
            o.indices.O3,
            o.indices.O4,
            o.indices.O5,
        ));
    }
    t.push_str("Directions below the noise floor are known to worse than one scale unit; values below the round-off threshold are reported as 0 and not drawn.\n");
    rep.text(&t);
    rep.plot(
        "observe_spectrum.svg",
        &plot,
        "singular values of the whitened scaled Jacobian (log axis) with the noise floor (directions above it are resolvable: the effective rank) and the round-off threshold (the numerical rank)",
    )?;
    let rows: Vec<Vec<String>> = v
        .sets
        .iter()
        .flat_map(|s| {
            let o = &s.assessment.observability;
            let p = &s.assessment.precision;
            (0..o.singular_values.len()).map(move |i| {
                vec![
                    s.key.clone(),
                    (i + 1).to_string(),
                    format!("{:e}", o.singular_values[i]),
                    format!("{:e}", p.whitened_singular_values[i]),
                ]
            })
        })
        .collect();
    rep.csv(
        "observe_singular_values.csv",
        &["set", "index", "singular_value", "whitened_singular_value"],
        rows,
        "the data of observe_spectrum.svg: singular values of J·S and of the whitened J̃ (0: below the round-off threshold)",
    )
}
