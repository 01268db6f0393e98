//! The study driver ([`run`]) and its results: the main campaign, the
//! compensated targets, the parameter error against the number of poses
//! and the gain of selected poses over random ones.

#[allow(unused_imports)]
use super::*;

/// Pose errors over the compensated targets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorSummary {
    /// Largest position error (platform unit).
    pub position_max: f64,
    /// Median position error (platform unit).
    pub position_median: f64,
    /// Largest rotation error (degrees).
    pub rotation_max_deg: f64,
    /// Targets whose forward kinematics failed (not in the statistics).
    pub failed: usize,
}

/// Errors at one target: `[position, rotation_deg]`, `None` if FK failed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TargetErrors {
    /// The target.
    pub target: [f64; 6],
    /// Driven by the nominal readings.
    pub before: Option<[f64; 2]>,
    /// Driven by our identified readings.
    pub after: Option<[f64; 2]>,
    /// Driven by each reference set's readings.
    pub references: Vec<Option<[f64; 2]>>,
}

/// One reference set's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReferenceOutcome {
    /// Name.
    pub name: String,
    /// Errors after compensating with it.
    pub after: ErrorSummary,
    /// `|u_ref − u_actual|` over the length parameters (platform unit).
    pub parameter_error_norm: f64,
    /// The reference parameters (conventional order).
    pub parameters: Vec<f64>,
}

/// Parameter errors at one pose count.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CountPoint {
    /// Number of poses.
    pub count: usize,
    /// `|u_id − u_actual|` of each random set (seeds `0..`), `None` if failed.
    pub random: Vec<Option<f64>>,
    /// Mean over the random sets that identified.
    pub random_mean: Option<f64>,
    /// The selected set (same noise seeds), mean over noise draws.
    pub selected_mean: Option<f64>,
    /// Identifications that did not converge (random and selected).
    pub not_converged: usize,
}

/// The result of [`run`].
#[derive(Debug, Clone, Serialize)]
pub struct StudyResult {
    /// Length unit of every length.
    pub units: String,
    /// Parameter names.
    pub names: Vec<String>,
    /// Nominal, actual and identified parameters.
    pub nominal: Vec<f64>,
    /// See `nominal`.
    pub actual: Vec<f64>,
    /// See `nominal`.
    pub identified: Vec<f64>,
    /// The measurement poses `[x, y, z, roll°, pitch°, yaw°]`.
    pub poses: Vec<[f64; 6]>,
    /// Status of the identification.
    pub status: IdentifyStatus,
    /// Iterations of the identification.
    pub iterations: u64,
    /// RMS data residual before and after identification (platform unit).
    pub residual_rms_before: f64,
    /// See `residual_rms_before`.
    pub residual_rms_after: f64,
    /// Rank of the identification Jacobian at the answer.
    pub rank: usize,
    /// Errors of the targets driven by the nominal readings.
    pub before: ErrorSummary,
    /// Errors of the targets driven by the identified readings.
    pub after: ErrorSummary,
    /// `|u_nominal − u_actual|`, length parameters (platform unit).
    pub initial_parameter_error_norm: f64,
    /// `|u_identified − u_actual|`, length parameters (platform unit).
    pub parameter_error_norm: f64,
    /// Per target.
    pub targets: Vec<TargetErrors>,
    /// Reference sets.
    pub references: Vec<ReferenceOutcome>,
    /// Parameter error against pose count.
    pub convergence: Vec<CountPoint>,
    /// Selected-versus-random at the study's count: `(selected, median random)`
    /// parameter error norms; `None` for listed poses.
    pub gain: Option<Gain>,
}

/// Selected poses against random ones at the same count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Gain {
    /// Pose count.
    pub count: usize,
    /// Parameter error norm with the selected set.
    pub selected: f64,
    /// Median parameter error norm over the random sets.
    pub random_median: f64,
    /// Random sets whose identification failed (not in the median).
    pub random_failed: usize,
    /// `random_median / selected`.
    pub ratio: f64,
}

/// Identify from `poses` with noise seed `seed`: the identified parameters
/// and whether the identification converged.
pub(super) fn identify_at(
    nominal: &ConventionalModel,
    actual: &ConventionalModel,
    poses: &[Pose],
    noise: &StudyNoise,
    seed: u64,
    options: &IdentifyOptions,
) -> Result<(DVector<f64>, bool), CalibrationError> {
    let data = campaign(actual, poses, noise, seed)?;
    let free: Vec<usize> = (0..nominal.parameter_count()).collect();
    let id = identify(nominal, &data, &free, options)?;
    Ok((id.model.parameters(), id.status.is_success()))
}

/// Run the study. Bad settings are an `Err`; a failed or non-converged
/// identification is a status in the result (never hidden).
pub fn run(
    problem: &StudyProblem,
    progress: &dyn Progress,
) -> Result<StudyResult, CalibrationError> {
    let o = &problem.options;
    o.validate()?;
    let nominal = ConventionalModel::new(&problem.platform);
    let u0 = nominal.parameters();
    let m = u0.len();
    let kinds = nominal.parameter_kinds();
    let h = problem.actual_half_width;
    if !(h.is_finite() && h >= 0.0) {
        return Err(CalibrationError::BadInput(
            "actual.half_width must be finite and >= 0".into(),
        ));
    }
    let ua = match &problem.actual {
        Some(u) if u.len() == m && u.iter().all(|v| v.is_finite()) => u.clone(),
        Some(u) => {
            return Err(CalibrationError::BadInput(format!(
                "actual.params: need {m} finite values, got {}",
                u.len()
            )))
        }
        None => {
            let mut r = crate::sampling::draw_rng(o.seed, 0xac7a);
            DVector::from_fn(m, |k, _| {
                u0[k] + if h > 0.0 { r.random_range(-h..=h) } else { 0.0 }
            })
        }
    };
    for (name, u) in &problem.references {
        if u.len() != m || u.iter().any(|v| !v.is_finite()) {
            return Err(CalibrationError::BadInput(format!(
                "reference.{name}: need {m} finite values"
            )));
        }
    }
    let actual = nominal.with_parameters(&ua)?;
    let n_work = 3 + o.counts.len() as u64 * o.seeds_per_count as u64;
    progress.set_total(n_work);

    // Candidates (measurement poses) and targets: feasible, seeded, separate streams.
    let need_candidates = !matches!(o.source, PoseSource::Listed(_)) || !o.counts.is_empty();
    let cand_opts = CandidateOptions {
        count: o.candidates,
        margin: o.margin,
        max_angle: o.max_angle,
        seed: o.seed,
        ..Default::default()
    };
    // Errors met during the run name the file's field they come from
    // (`StudyProblem::file_error` adds the file and the line).
    let sel = |field: &'static str| {
        move |e: crate::calibration::select::SelectError| {
            CalibrationError::BadInput(format!("{field}: {e}"))
        }
    };
    let sampling = problem.sampling_platform().map_err(|e| {
        CalibrationError::BadInput(format!(
            "plate_frame_turn_deg: the platform with its plate frame turned by it: {e}"
        ))
    })?;
    let candidates: Vec<Pose> = if need_candidates {
        sample_candidates(&sampling, &cand_opts, &())
            .map_err(sel("poses.candidates"))?
            .candidates
            .iter()
            .map(|c| problem.to_file_frame(&c.pose))
            .collect()
    } else {
        Vec::new()
    };
    let targets: Vec<Pose> = sample_candidates(
        &sampling,
        &CandidateOptions {
            count: o.targets,
            seed: o.seed ^ 0x7a26_e75e,
            ..cand_opts
        },
        &(),
    )
    .map_err(sel("compensation.targets"))?
    .candidates
    .iter()
    .map(|c| problem.to_file_frame(&c.pose))
    .collect();
    let free: Vec<usize> = (0..m).collect();
    // The selected set (at any count) from the candidates' scaled blocks.
    let blocks = if need_candidates {
        Some(
            scaled_blocks(
                &nominal,
                &candidates,
                &free,
                nominal.characteristic_length(),
            )
            .map_err(sel("poses.candidates"))?,
        )
    } else {
        None
    };
    let select_at = |count: usize,
                     criterion: Criterion,
                     field: &'static str|
     -> Result<Vec<Pose>, CalibrationError> {
        let b = blocks.as_ref().expect("candidates exist");
        let s = exchange(
            b,
            &SelectOptions {
                count,
                criterion,
                ..Default::default()
            },
        )
        .map_err(sel(field))?;
        Ok(s.indices.iter().map(|&i| candidates[i]).collect())
    };
    let random_at = |count: usize, draw: u64| -> Vec<Pose> {
        random_set(candidates.len(), count, o.seed, draw)
            .iter()
            .map(|&i| candidates[i])
            .collect()
    };
    let criterion = match o.source {
        PoseSource::Selected(c) => c,
        _ => Criterion::D,
    };
    let poses: Vec<Pose> = match &o.source {
        PoseSource::Listed(p) => {
            // Listed poses must be inside the workspace (checked in the home frame).
            let back =
                nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), problem.plate_frame_turn);
            for (k, pose) in p.iter().enumerate() {
                let home = Pose::new(pose.position, pose.rotation * back);
                let rep = crate::constraints::check(&sampling, &home);
                if !rep.feasible {
                    return Err(CalibrationError::BadInput(format!(
                        "poses.list: pose {} is outside the workspace (binding constraint: {})",
                        k + 1,
                        rep.binding.name()
                    )));
                }
            }
            p.clone()
        }
        PoseSource::Selected(c) => select_at(o.poses, *c, "poses.count")?,
        PoseSource::Random => random_at(o.poses, 0),
    };
    progress.advance(1);

    // The campaign and the identification.
    let data = campaign(&actual, &poses, &o.noise, o.seed)?;
    let id = identify(&nominal, &data, &free, &o.identify)?;
    let ui = id.model.parameters();
    progress.advance(1);

    // Compensation of the targets.
    let fk = o.identify.fk;
    let refs: Vec<ConventionalModel> = problem
        .references
        .iter()
        .map(|(_, u)| nominal.with_parameters(u))
        .collect::<Result<_, _>>()?;
    let per: Vec<TargetErrors> = targets
        .par_iter()
        .map(|t| TargetErrors {
            target: pose_row(t),
            before: drive(&actual, &nominal, t, &fk),
            after: drive(&actual, &id.model, t, &fk),
            references: refs.iter().map(|r| drive(&actual, r, t, &fk)).collect(),
        })
        .collect();
    let before = summarise(&per.iter().map(|t| t.before).collect::<Vec<_>>());
    let after = summarise(&per.iter().map(|t| t.after).collect::<Vec<_>>());
    let references = problem
        .references
        .iter()
        .enumerate()
        .map(|(k, (name, u))| ReferenceOutcome {
            name: name.clone(),
            after: summarise(&per.iter().map(|t| t.references[k]).collect::<Vec<_>>()),
            parameter_error_norm: length_error_norm(&kinds, u, &ua),
            parameters: u.iter().copied().collect(),
        })
        .collect();
    progress.advance(1);

    // Parameter errors against the number of poses (Figs. 5.4, 5.6), random
    // sets and the selected set, averaged over noise seeds; outermost loop
    // in parallel.
    let mut jobs = Vec::new();
    for (ci, &c) in o.counts.iter().enumerate() {
        for s in 0..o.seeds_per_count {
            jobs.push((ci, c, s as u64));
        }
    }
    let selected_sets: Vec<Vec<Pose>> = o
        .counts
        .iter()
        .map(|&c| select_at(c, criterion, "convergence.counts"))
        .collect::<Result<_, _>>()?;
    type Outcome = (usize, Option<(f64, bool)>, Option<(f64, bool)>);
    let outcomes: Vec<Outcome> = jobs
        .par_iter()
        .map(|&(ci, c, s)| {
            let noise_seed = o.seed.wrapping_add(1000 + s);
            let rnd = identify_at(
                &nominal,
                &actual,
                &random_at(c, 1 + s),
                &o.noise,
                noise_seed,
                &o.identify,
            )
            .ok()
            .map(|(u, ok)| (length_error_norm(&kinds, &u, &ua), ok));
            let sel = identify_at(
                &nominal,
                &actual,
                &selected_sets[ci],
                &o.noise,
                noise_seed,
                &o.identify,
            )
            .ok()
            .map(|(u, ok)| (length_error_norm(&kinds, &u, &ua), ok));
            progress.advance(1);
            (ci, rnd, sel)
        })
        .collect();
    let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    let convergence: Vec<CountPoint> = o
        .counts
        .iter()
        .enumerate()
        .map(|(ci, &c)| {
            let mine: Vec<_> = outcomes.iter().filter(|x| x.0 == ci).collect();
            let ok = |x: &Option<(f64, bool)>| x.and_then(|(e, ok)| ok.then_some(e));
            let random: Vec<Option<f64>> = mine.iter().map(|x| ok(&x.1)).collect();
            let sels: Vec<f64> = mine.iter().filter_map(|x| ok(&x.2)).collect();
            let rs: Vec<f64> = random.iter().flatten().copied().collect();
            CountPoint {
                count: c,
                not_converged: mine
                    .iter()
                    .map(|x| ok(&x.1).is_none() as usize + ok(&x.2).is_none() as usize)
                    .sum(),
                random_mean: mean(&rs),
                selected_mean: mean(&sels),
                random,
            }
        })
        .collect();
    let gain = match o.source {
        PoseSource::Listed(_) => None,
        _ => {
            // The study's count: selected set against random sets, same noise seed.
            let sel_poses = select_at(o.poses, criterion, "poses.count")?;
            let s = identify_at(&nominal, &actual, &sel_poses, &o.noise, o.seed, &o.identify)?;
            let draws = o.seeds_per_count.max(5);
            let rnd: Vec<Option<f64>> = (0..draws as u64)
                .into_par_iter()
                .map(|d| {
                    identify_at(
                        &nominal,
                        &actual,
                        &random_at(o.poses, 100 + d),
                        &o.noise,
                        o.seed,
                        &o.identify,
                    )
                    .ok()
                    .and_then(|(u, ok)| ok.then(|| length_error_norm(&kinds, &u, &ua)))
                })
                .collect();
            let mut v: Vec<f64> = rnd.iter().flatten().copied().collect();
            v.sort_by(f64::total_cmp);
            if v.is_empty() || !s.1 {
                None
            } else {
                let med = if v.len() % 2 == 1 {
                    v[v.len() / 2]
                } else {
                    0.5 * (v[v.len() / 2 - 1] + v[v.len() / 2])
                };
                let se = length_error_norm(&kinds, &s.0, &ua);
                Some(Gain {
                    count: o.poses,
                    selected: se,
                    random_median: med,
                    random_failed: draws - v.len(),
                    ratio: if se > 0.0 { med / se } else { f64::INFINITY },
                })
            }
        }
    };
    Ok(StudyResult {
        units: problem.platform.units().as_str().into(),
        names: nominal.parameter_names(),
        nominal: u0.iter().copied().collect(),
        actual: ua.iter().copied().collect(),
        identified: ui.iter().copied().collect(),
        poses: poses.iter().map(pose_row).collect(),
        status: id.status.clone(),
        iterations: id.iterations,
        residual_rms_before: id.residual_rms_before,
        residual_rms_after: id.residual_rms_after,
        rank: id.rank,
        before,
        after,
        initial_parameter_error_norm: length_error_norm(&kinds, &u0, &ua),
        parameter_error_norm: length_error_norm(&kinds, &ui, &ua),
        targets: per,
        references,
        convergence,
        gain,
    })
}
