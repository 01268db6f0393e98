//! The start of an identification: the input checked, the channels of the
//! data and the first noise model, the frames' closed-form start
//! (registration, [`super::register`]), the gauge fixed, the Tikhonov
//! prior, and the least-squares [`Problem`] built from them.

use super::super::measurements::Measurements;
use super::super::noise::{row_channels, Channel, NoiseModel};
use super::super::observability::{self, Observability};
use super::super::CalibrationError;
use super::problem::{FrameUnknowns, Problem};
use super::{register, Frames, IdentifyOptions, Regularisation, ResidualKind, FRAME_NAMES};
use crate::model::{KinematicModel, ParameterKind};
use crate::pose::Pose;
use nalgebra::{DMatrix, DVector, Vector3};

/// Everything the passes need that does not change between them.
pub(super) struct Setup<'a, M> {
    pub start: &'a M,
    pub data: &'a Measurements,
    pub options: &'a IdentifyOptions,
    pub kind: ResidualKind,
    /// The model's characteristic length.
    pub length: f64,
    /// The channels the data have.
    pub present: Vec<Channel>,
    /// The channels whose noise is estimated (not given).
    pub estimated: Vec<Channel>,
    /// The first noise model: the given σ, guesses for the others.
    pub noise: NoiseModel,
    pub u0: DVector<f64>,
    /// Free parameters (model indices) after the gauge fixing.
    pub free: Vec<usize>,
    /// Their scales.
    pub scales: Vec<f64>,
    pub target: Option<(Vector3<f64>, f64)>,
    pub frames_start: Option<Frames>,
    pub frames: Option<FrameUnknowns>,
    /// The prior rows (Tikhonov): `√w` and the scaled start offsets.
    pub prior: Option<(f64, DVector<f64>)>,
    pub gauge_fixed: Vec<String>,
    /// Names and kinds of the unknowns.
    pub names: Vec<String>,
    pub kinds: Vec<ParameterKind>,
    /// Row index ranges `(first, count)` of each measurement.
    pub spans: Vec<(usize, usize)>,
    /// The channel of every residual row.
    pub channel_of: Vec<Channel>,
}

impl<'a, M: KinematicModel + Clone> Setup<'a, M> {
    /// The weights `1/σ` of every residual row under `noise`.
    pub fn noise_weights(&self, noise: &NoiseModel) -> Vec<f64> {
        noise
            .row_weights(self.kind, &self.data.rows)
            .unwrap_or_default()
    }

    /// The least-squares problem of the free set, weighted by the first
    /// noise model.
    pub fn problem(&self) -> Problem<'_, M> {
        Problem {
            start: self.start,
            u0: self.u0.clone(),
            free: &self.free,
            scales: self.scales.clone(),
            data: &self.data.rows,
            kind: self.kind,
            weights: self.noise_weights(&self.noise),
            fk: self.options.fk,
            target: self.target,
            prior: self.prior.clone(),
            frames: self.frames,
            cache: Default::default(),
        }
    }
}

/// Check the input and set up the identification of `free` (model
/// indices) of `start` from `data`; `warnings` collects what the user
/// should know (a `--free` holding more than the gauge needs).
pub(super) fn prepare<'a, M: KinematicModel + Clone>(
    start: &'a M,
    data: &'a Measurements,
    free: &[usize],
    options: &'a IdentifyOptions,
    warnings: &mut Vec<String>,
) -> Result<Setup<'a, M>, CalibrationError> {
    options.validate()?;
    let m = start.parameter_count();
    let names_all = start.parameter_names();
    if free.is_empty() {
        return Err(CalibrationError::Selection(
            crate::model::SelectionError::Empty,
        ));
    }
    let mut seen = vec![false; m];
    for &k in free {
        if k >= m || std::mem::replace(&mut seen[k], true) {
            return Err(CalibrationError::BadInput(format!(
                "free parameter index {k} out of range or repeated"
            )));
        }
    }
    let held_exact = exact_parameters(start, free, options)?;
    if !held_exact.is_empty() {
        warnings.push(format!(
            "held at their start values (zero tolerance: known exactly): {}",
            held_exact
                .iter()
                .map(|&k| names_all[k].as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let free_given: Vec<usize> = free
        .iter()
        .copied()
        .filter(|k| !held_exact.contains(k))
        .collect();
    let free: &[usize] = &free_given;
    if free.is_empty() {
        return Err(CalibrationError::Selection(
            crate::model::SelectionError::Empty,
        ));
    }
    if data.rows.is_empty() {
        return Err(CalibrationError::BadInput(format!(
            "{}: no measurements",
            data.file.display()
        )));
    }
    let positions = !data.all_poses();
    if positions && !data.all_positions() {
        return Err(CalibrationError::BadInput(format!(
            "{}: rows mix full poses and position-only rows",
            data.file.display()
        )));
    }
    if positions && options.residual == ResidualKind::Inverse {
        return Err(CalibrationError::BadInput(format!(
            "{}: position-only rows need `residual` pose (the inverse residual needs full poses)",
            data.file.display()
        )));
    }
    if options.frames && options.residual == ResidualKind::Inverse {
        return Err(CalibrationError::BadInput(
            "measurement frames need `residual` pose".into(),
        ));
    }
    let scales_all = match &options.scales {
        Some(s) if s.len() != m => {
            return Err(CalibrationError::BadInput(format!(
                "{} scales for {m} parameters",
                s.len()
            )))
        }
        Some(s) => s.clone(),
        None => start.default_scales(),
    };
    let length = start.characteristic_length();
    let rotation_weight = options.rotation_weight.unwrap_or(length);
    let u0 = start.parameters();
    // Channels of the data, the given noise and the initial guesses.
    let kind = options.residual;
    let present: Vec<Channel> = Channel::ALL
        .into_iter()
        .filter(|c| {
            data.rows
                .iter()
                .any(|m| row_channels(kind, &m.observation).contains(c))
        })
        .collect();
    let estimated: Vec<Channel> = present
        .iter()
        .copied()
        .filter(|&c| options.noise.sigma(c).is_none())
        .collect();
    let guess = {
        let sp = options
            .noise
            .position
            .or(options.noise.rotation.map(|r| r * rotation_weight))
            .unwrap_or(1e-3 * length);
        NoiseModel {
            position: Some(sp),
            rotation: Some(sp / rotation_weight),
            reading: Some(sp),
        }
    };
    let noise = options.noise.or(&guess);
    let noise_weights = |n: &NoiseModel| n.row_weights(kind, &data.rows).unwrap_or_default();
    // Frames: closed-form start.
    let frames_start = if options.frames {
        Some(match &options.tracker_start {
            Some(g) => Frames {
                tracker: *g,
                target: Pose::new(options.target_start, nalgebra::Rotation3::identity()),
            },
            None => register(start, data, &options.fk, options.target_start)?,
        })
    } else {
        None
    };
    let frames = frames_start.map(|f| FrameUnknowns {
        sl: 1e-3 * length,
        sa: 1e-3,
        start: f.unknowns(),
        count: if positions { 6 } else { 12 },
    });
    let target_start = match frames_start {
        Some(f) if positions => f.target.position,
        _ => options.target_start,
    };
    let target = positions.then_some((target_start, 1e-3 * length));
    // Gauge fixing for the frames (see IdentifyOptions::frames).
    let mut gauge_fixed = Vec::new();
    let probe = |set: &[usize]| -> Result<(Observability, DMatrix<f64>), CalibrationError> {
        let pr = Problem {
            start,
            u0: u0.clone(),
            free: set,
            scales: set.iter().map(|&k| scales_all[k]).collect(),
            data: &data.rows,
            kind,
            weights: noise_weights(&noise),
            fk: options.fk,
            target,
            prior: None,
            frames,
            cache: Default::default(),
        };
        let z = DVector::zeros(pr.unknowns());
        let (_, j) = pr.evaluate(&z, true)?;
        let j = j.unwrap_or_default();
        let names: Vec<String> = (0..pr.unknowns()).map(|c| format!("u{c}")).collect();
        let o = observability::analyse(&j, &names, data.rows.len(), &options.observability)?;
        Ok((o, j))
    };
    let free_owned: Vec<usize> = if frames.is_some() {
        let (o, _) = probe(free)?;
        let k = o.null_vectors.len();
        let held: Vec<usize> = if k > 0 {
            let nm = DMatrix::from_fn(k, free.len(), |r, c| o.null_vectors[r][c]);
            observability::pivot_order(&nm)
                .into_iter()
                .take(k)
                .collect()
        } else {
            Vec::new()
        };
        gauge_fixed = held.iter().map(|&c| names_all[free[c]].clone()).collect();
        let kept: Vec<usize> = (0..free.len())
            .filter(|c| !held.contains(c))
            .map(|c| free[c])
            .collect();
        // A user's set that holds more than the gauge needs: identifiable
        // directions held at their start values.
        if free.len() < m {
            let all: Vec<usize> = (0..m).collect();
            let (oa, ja) = probe(&all)?;
            let lost = oa.rank.saturating_sub(o.rank);
            // The gauge: the null directions the frame columns add.
            let cols = m + if positions { 3 } else { 0 };
            let jm = ja.columns(0, cols).into_owned();
            let names_m: Vec<String> = (0..cols).map(|c| format!("u{c}")).collect();
            let nullity_model =
                observability::analyse(&jm, &names_m, data.rows.len(), &options.observability)?
                    .null_vectors
                    .len();
            let gauge = oa.null_vectors.len().saturating_sub(nullity_model);
            if lost > 0 {
                let held_by_user: Vec<String> = (0..m)
                    .filter(|k| !free.contains(k))
                    .map(|k| names_all[k].clone())
                    .collect();
                warnings.push(format!(
                    "the free set holds {} parameters ({}), {lost} identifiable direction(s) more than the frames' gauge needs ({} directions, which the program fixes itself): those parameters are assumed exact and their errors go into the others; use the default free set with the frames",
                    held_by_user.len(),
                    held_by_user.join(", "),
                    gauge,
                ));
            }
        }
        kept
    } else {
        free.to_vec()
    };
    let free = free_owned;
    if free.is_empty() {
        return Err(CalibrationError::Selection(
            crate::model::SelectionError::Empty,
        ));
    }
    let scales: Vec<f64> = free.iter().map(|&k| scales_all[k]).collect();
    let prior = match options.regularisation {
        Regularisation::TikhonovGcv => {
            let un = start.nominal_parameters();
            Some((
                1.0,
                DVector::from_fn(free.len(), |i, _| (u0[free[i]] - un[free[i]]) / scales[i]),
            ))
        }
        Regularisation::Tikhonov { weight: w } => {
            let un = start.nominal_parameters();
            Some((
                w.sqrt(),
                DVector::from_fn(free.len(), |i, _| (u0[free[i]] - un[free[i]]) / scales[i]),
            ))
        }
        _ => None,
    };
    let mut names: Vec<String> = free.iter().map(|&k| names_all[k].clone()).collect();
    if positions {
        names.extend(["target.x", "target.y", "target.z"].map(String::from));
    }
    if let Some(f) = frames {
        names.extend(FRAME_NAMES.iter().take(f.count).map(|n| n.to_string()));
    }
    let kinds = unknown_kinds(
        start,
        &free,
        positions,
        frames.as_ref().map_or(0, |f| f.count),
    );
    // Row index ranges of each measurement, and the channel of every row.
    let mut spans = Vec::with_capacity(data.rows.len());
    let mut at = 0;
    for mrow in &data.rows {
        let d = row_channels(kind, &mrow.observation).len();
        spans.push((at, d));
        at += d;
    }
    let channel_of: Vec<Channel> = data
        .rows
        .iter()
        .flat_map(|mrow| row_channels(kind, &mrow.observation).iter().copied())
        .collect();
    Ok(Setup {
        start,
        data,
        options,
        kind,
        length,
        present,
        estimated,
        noise,
        u0,
        free,
        scales,
        target,
        frames_start,
        frames,
        prior,
        gauge_fixed,
        names,
        kinds,
        spans,
        channel_of,
    })
}

/// The parameters of `free` whose tolerance in
/// [`IdentifyOptions::tolerances`] is exactly 0 (known exactly: held).
fn exact_parameters<M: KinematicModel>(
    start: &M,
    free: &[usize],
    options: &IdentifyOptions,
) -> Result<Vec<usize>, CalibrationError> {
    let Some(t) = &options.tolerances else {
        return Ok(Vec::new());
    };
    if t.len() != start.parameter_count() {
        return Err(CalibrationError::BadInput(format!(
            "{} tolerances for {} parameters",
            t.len(),
            start.parameter_count()
        )));
    }
    Ok(free.iter().copied().filter(|&k| t[k] == 0.0).collect())
}

/// Without regularisation, fewer residual rows than unknowns: the error
/// naming the combinations the data cannot determine.
pub(super) fn check_enough<M: KinematicModel + Clone>(
    setup: &Setup<'_, M>,
    problem: &Problem<'_, M>,
    z0: &DVector<f64>,
) -> Result<(), CalibrationError> {
    let p = problem.unknowns();
    let n = problem.data_rows();
    if n >= p || setup.options.regularisation != Regularisation::None {
        return Ok(());
    }
    let (_, j) = problem.evaluate(z0, true)?;
    let o = observability::analyse(
        &j.unwrap_or_default(),
        &setup.names,
        setup.data.rows.len(),
        &setup.options.observability,
    )?;
    let shown: Vec<String> = o
        .null_space
        .iter()
        .take(4)
        .map(Observability::combination_text)
        .collect();
    let more = o.null_space.len().saturating_sub(4);
    let per = problem.rows_of(&setup.data.rows[0]);
    Err(CalibrationError::TooFewMeasurements {
        parameters: p,
        needed: p.div_ceil(per),
        per_pose: per,
        got: setup.data.rows.len(),
        rows: n,
        missing: o.null_space.len(),
        unobservable: format!(
            "{}{}",
            shown.join("; "),
            if more > 0 {
                format!("; and {more} more")
            } else {
                String::new()
            }
        ),
    })
}

/// What each unknown measures, in the order of [`super::Identification::names`]:
/// the free parameters' kinds, then the target point's three lengths, then
/// the first `frame_unknowns` of [`FRAME_NAMES`] (translations are lengths,
/// rotation vectors angles).
fn unknown_kinds<M: KinematicModel + ?Sized>(
    model: &M,
    free: &[usize],
    positions: bool,
    frame_unknowns: usize,
) -> Vec<ParameterKind> {
    use crate::model::ParameterKind::{Angle, Length};
    let all = model.parameter_kinds();
    let mut kinds: Vec<_> = free.iter().map(|&k| all[k]).collect();
    if positions {
        kinds.extend([Length; 3]);
    }
    let frame = [Length, Length, Length, Angle, Angle, Angle];
    kinds.extend(frame.iter().cycle().take(frame_unknowns).copied());
    kinds
}
