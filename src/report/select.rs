//! The `select-poses` report folder (issue 15: moved out of the command
//! line): the chosen set against random feasible sets of the same size
//! (CDF), the chosen poses in XY and XZ coloured by tilt, and the criterion
//! against K ([`crate::calibration::select::study`]).

use super::svg::{Mark, Plot, Series};
use super::{Report, ReportError};
use crate::calibration::select::{Criterion, KRow, RandomComparison, Selection};
use crate::pose::Pose;
use std::path::{Path, PathBuf};

/// What the report shows.
#[derive(Debug, Clone)]
pub struct SelectView<'a> {
    /// Platform name.
    pub platform: &'a str,
    /// Length unit name.
    pub unit: &'a str,
    /// Model name (`conventional`, `accurate`).
    pub model: &'a str,
    /// Method name as shown (`Exchange`, `Relax`).
    pub method: &'a str,
    /// The criterion maximised.
    pub criterion: Criterion,
    /// K.
    pub count: usize,
    /// Number of free parameters.
    pub parameters: usize,
    /// Candidate settings: relative margin, largest angle (degrees), seed.
    pub margin: f64,
    /// See `margin`.
    pub max_angle_deg: f64,
    /// See `margin`.
    pub seed: u64,
    /// The length scale of the Jacobian (plate radius).
    pub plate_radius: f64,
    /// The candidates.
    pub poses: &'a [Pose],
    /// The selection.
    pub selection: &'a Selection,
    /// The random sets of the same size.
    pub random: &'a RandomComparison,
    /// Criterion against K.
    pub k_rows: &'a [KRow],
}

/// A value for text output: scientific, or `n/a (rank deficient)`.
pub fn show(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.6e}")
    } else {
        "n/a (rank deficient)".into()
    }
}

/// A value for CSV output: empty when not finite.
fn cell(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// A pose as CSV cells (lengths, degrees).
pub fn pose_row(p: &Pose) -> Vec<String> {
    p.to_array_deg().iter().map(|v| format!("{v}")).collect()
}

/// Tilt of a pose: the angle of its rotation (degrees).
fn tilt_deg(p: &Pose) -> f64 {
    Pose::identity().rotation_distance(p).to_degrees()
}

/// Write the select-poses report folder `dir` (module docs).
pub fn write(dir: &Path, v: &SelectView) -> Result<PathBuf, ReportError> {
    let (criterion, poses, selection) = (v.criterion, v.poses, v.selection);
    let random_sorted: &[f64] = &v.random.sorted;
    let count = v.count;
    let unit = v.unit;
    let name = criterion.name();
    let mut report = Report::new(dir, "select_poses", "Optimal pose selection")?;

    // 1. the chosen set against the distribution over random sets
    let n = random_sorted.len() as f64;
    let cdf: Vec<(f64, f64)> = random_sorted
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .map(|(k, &v)| (v, (k + 1) as f64 / n))
        .collect();
    let mut plot = Plot::new(
        format!(
            "criterion {name} of {} random feasible sets of {} poses (CDF) and of the selected set",
            random_sorted.len(),
            count
        ),
        format!("criterion {name} (scaled identification Jacobian)"),
        "fraction of random sets below (0 to 1)",
    )
    .with(Series::new("random sets", cdf.clone()).with_mark(Mark::Line));
    if selection.value.is_finite() {
        plot = plot.with(
            Series::new(
                "selected set",
                vec![(selection.value, 0.0), (selection.value, 1.0)],
            )
            .with_mark(Mark::Line)
            .with_colour(3),
        );
    }
    report.plot(
        "criterion_vs_random.svg",
        &plot,
        "Empirical distribution of the criterion over random feasible sets of the same size (same candidates), and the selected set's value (vertical line).",
    )?;
    report.csv(
        "random_sets.csv",
        &["criterion", "fraction_below"],
        cdf.iter()
            .map(|(v, f)| vec![format!("{v}"), format!("{f}")]),
        "The random sets' criterion values, sorted (a value of -inf, i.e. a rank-deficient set, is left out).",
    )?;

    // 2. the chosen poses in XY and XZ (large, coloured by tilt on a
    // continuous scale) over the candidates (small, grey)
    for (file, (a, b), label) in [
        ("poses_xy.svg", (0usize, 1usize), ("x", "y")),
        ("poses_xz.svg", (0usize, 2usize), ("x", "z")),
    ] {
        let mut plot = Plot::new(
            format!(
                "{} selected poses of {} candidates, {}{} view",
                count,
                poses.len(),
                label.0.to_uppercase(),
                label.1.to_uppercase()
            ),
            format!("{} [{unit}]", label.0),
            format!("{} [{unit}]", label.1),
        )
        .colour_label("tilt of the selected pose [deg]");
        plot.equal_aspect = true;
        plot = plot.with(
            Series::new(
                "candidates",
                poses
                    .iter()
                    .map(|p| (p.position[a], p.position[b]))
                    .collect(),
            )
            .with_mark(Mark::Points)
            .with_colour(7)
            .with_size(1),
        );
        let chosen: Vec<_> = selection.indices.iter().map(|&i| &poses[i]).collect();
        plot = plot.with(
            Series::points(
                "selected",
                chosen
                    .iter()
                    .map(|p| (p.position[a], p.position[b]))
                    .collect(),
            )
            .with_values(chosen.iter().map(|p| tilt_deg(p)).collect())
            .with_size(6),
        );
        report.plot(
            file,
            &plot,
            &format!("Selected poses (coloured by the angle of their rotation) among all candidates (grey), {}{} view.", label.0, label.1),
        )?;
    }
    report.csv(
        "selected_poses.csv",
        &[
            "candidate",
            "x",
            "y",
            "z",
            "roll_deg",
            "pitch_deg",
            "yaw_deg",
            "tilt_deg",
        ],
        selection.indices.iter().map(|&i| {
            let mut r = vec![i.to_string()];
            r.extend(pose_row(&poses[i]));
            r.push(format!("{}", tilt_deg(&poses[i])));
            r
        }),
        &format!("The selected poses (lengths in {unit}, angles in degrees)."),
    )?;

    // 3. criterion against K
    let m = v.parameters;
    let rows: Vec<(usize, f64, f64)> = v
        .k_rows
        .iter()
        .map(|r| (r.k, r.selected, r.random_median))
        .collect();
    let finite =
        |v: &[(usize, f64, f64)], pick: fn(&(usize, f64, f64)) -> f64| -> Vec<(f64, f64)> {
            v.iter()
                .filter(|t| pick(t).is_finite())
                .map(|t| (t.0 as f64, pick(t)))
                .collect()
        };
    let plot = Plot::new(
        format!("criterion {name} against the number of poses K"),
        "number of poses K (count)",
        format!("criterion {name} (scaled identification Jacobian)"),
    )
    .with(Series::new("selected (exchange)", finite(&rows, |t| t.1)))
    .with(Series::new(
        "median of 100 random sets",
        finite(&rows, |t| t.2),
    ));
    report.plot(
        "criterion_vs_k.svg",
        &plot,
        "Criterion of the selected set and the median random set against K (the minimum K is the smallest with 6K >= free parameters).",
    )?;
    report.csv(
        "criterion_vs_k.csv",
        &["K", "selected", "random_median"],
        rows.iter()
            .map(|(k, s, r)| vec![k.to_string(), cell(*s), cell(*r)]),
        "Criterion against K (empty: rank-deficient set).",
    )?;
    let c = &selection.criteria;
    report.text(&format!(
        "Platform `{}` ({unit}), {} model, {m} free parameters; {} candidates with relative margin >= {} and |angles| <= {} deg (seed {}). \
Criterion {name} on the scaled identification Jacobian (lengths in units of the plate radius {}, angles in rad).\n\n\
Selected {} poses ({}): {name} = {}; the median of {} random feasible sets of the same size is {}, the best {}.\n\n\
All criteria of the selected set: O1 {}, O3 {}, O4 {}, D {}, A {}, E {}, rank {}/{m}.\n",
        v.platform,
        v.model,
        poses.len(),
        v.margin,
        v.max_angle_deg,
        v.seed,
        v.plate_radius,
        count,
        v.method,
        show(selection.value),
        random_sorted.len(),
        show(random_sorted[random_sorted.len() / 2]),
        show(random_sorted.last().copied().unwrap_or(f64::NAN)),
        show(c.o1), show(c.o3), show(c.o4), show(c.d), show(c.a), show(c.e), c.rank,
    ));
    report.finish(&format!("Platform {}", v.platform), None)
}
