//! Optimal pose selection (issue 11): candidates feasible with the margin,
//! the identification Jacobian against finite differences of forward
//! kinematics, selected sets against random sets and exhaustive search, the
//! convex relaxation's bound and KKT check, and bad inputs.

use nalgebra::DVector;
use stewart_opt::calibration::select::{
    criteria, exchange, free_parameters, information, pose_parameter_jacobian, random_set_values,
    relax_a_optimal, round_and_polish, sample_candidates, scaled_blocks, CandidateOptions,
    Criterion, SelectError, SelectOptions, SelectStatus,
};
use stewart_opt::constraints::check;
use stewart_opt::model::accurate::AccurateModel;
use stewart_opt::model::check::perturbation_pose_error_jacobian;
use stewart_opt::solve::cone::ConeStatus;
use stewart_opt::{ConventionalModel, FkOptions, KinematicModel, Platform, Pose};
#[path = "common/cli.rs"]
mod cli;
use cli::run_code as run;

fn tmpdir(name: &str) -> std::path::PathBuf {
    cli::tmp("select-poses", name)
}

fn fau() -> Platform {
    Platform::from_file(std::path::Path::new("problems/fau.toml")).unwrap()
}

fn candidates(platform: &Platform, n: usize, seed: u64) -> Vec<Pose> {
    let opts = CandidateOptions {
        count: n,
        seed,
        ..CandidateOptions::default()
    };
    sample_candidates(platform, &opts, &())
        .unwrap()
        .candidates
        .iter()
        .map(|c| c.pose)
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn candidates_meet_the_margin_and_angle_limits_and_are_reproducible() {
    let p = fau();
    let opts = CandidateOptions {
        count: 400,
        margin: 0.1,
        max_angle: 8f64.to_radians(),
        seed: 7,
        ..CandidateOptions::default()
    };
    let a = sample_candidates(&p, &opts, &()).unwrap();
    assert_eq!(a.candidates.len(), 400);
    assert!(a.attempts >= 400);
    for c in &a.candidates {
        let r = check(&p, &c.pose);
        assert!(r.feasible);
        assert!(r.binding.relative >= 0.1, "margin {}", r.binding.relative);
        assert!((r.binding.relative - c.margin).abs() < 1e-15);
        let (roll, pitch, yaw) = c.pose.rpy();
        for x in [roll, pitch, yaw] {
            assert!(x.abs() <= 8f64.to_radians() + 1e-12);
        }
    }
    let b = sample_candidates(&p, &opts, &()).unwrap();
    assert_eq!(a, b, "same seed, same candidates");
    let c = sample_candidates(&p, &CandidateOptions { seed: 8, ..opts }, &()).unwrap();
    assert_ne!(a.candidates[0], c.candidates[0]);
    // spread: the candidates cover a good part of the workspace height
    let z: Vec<f64> = a.candidates.iter().map(|c| c.pose.position.z).collect();
    let (lo, hi) = z
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    assert!(hi - lo > 1.0, "z spread {lo}..{hi}");
}

#[test]
fn pose_parameter_jacobian_matches_finite_differences_of_forward_kinematics() {
    let p = fau();
    let pose = Pose::from_rpy_deg(0.3, -0.2, 6.0, 4.0, -3.0, 2.0);
    let fk = FkOptions {
        tolerance: 1e-14,
        ..FkOptions::default()
    };
    // conventional model, all 42 parameters
    let m = ConventionalModel::new(&p);
    let j = pose_parameter_jacobian(&m, &pose).unwrap();
    let r = m.readings(&pose).unwrap();
    let h = 1e-6;
    // central differences of forward kinematics, parameter by parameter
    // (the seed's perturbation method, eq. 5.11, with unit scales)
    let all: Vec<usize> = (0..42).collect();
    let fd = perturbation_pose_error_jacobian(&m, &pose, &r, &all, &[1.0; 42], h, &fk).unwrap();
    for k in 0..42 {
        let col = j.column(k);
        assert!(
            (fd.column(k) - col).norm() < 1e-6 * (1.0 + col.norm()),
            "parameter {k}: {} vs {col}",
            fd.column(k)
        );
    }
    // accurate model, a few parameters of leg 2 including angles
    let a = AccurateModel::new(&p);
    let ja = pose_parameter_jacobian(&a, &pose).unwrap();
    let ra = a.readings(&pose).unwrap();
    let some = [22, 24, 25, 30, 40, 43];
    let fda = perturbation_pose_error_jacobian(&a, &pose, &ra, &some, &[1.0; 6], h, &fk).unwrap();
    for (c, &k) in some.iter().enumerate() {
        assert!(
            (fda.column(c) - ja.column(k)).norm() < 1e-5 * (1.0 + ja.column(k).norm()),
            "accurate parameter {k}"
        );
    }
}

#[test]
fn scaling_makes_the_criteria_unit_free() {
    // The same platform in inches and feet gives the same criteria.
    let ft = fau();
    let text = std::fs::read_to_string("problems/fau.toml")
        .unwrap()
        .replace("units = \"ft\"", "units = \"in\"")
        .replace("Rb = 3.0", "Rb = 36.0")
        .replace("Rp = 1.0", "Rp = 12.0")
        .replace("Lmin = 4.5", "Lmin = 54.0")
        .replace("Lmax = 7.5", "Lmax = 90.0")
        .replace("D = 0.1", "D = 1.2");
    let inch = Platform::from_toml_str(&text, std::path::Path::new("fau_in.toml")).unwrap();
    let poses_ft = candidates(&ft, 20, 3);
    let poses_in: Vec<Pose> = poses_ft
        .iter()
        .map(|q| Pose::new(q.position * 12.0, q.rotation))
        .collect();
    let free: Vec<usize> = (0..42).collect();
    let bf = scaled_blocks(
        &ConventionalModel::new(&ft),
        &poses_ft,
        &free,
        ft.plate_radius(),
    )
    .unwrap();
    let bi = scaled_blocks(
        &ConventionalModel::new(&inch),
        &poses_in,
        &free,
        inch.plate_radius(),
    )
    .unwrap();
    let set: Vec<usize> = (0..20).collect();
    let cf = criteria(&information(&bf, &set), 20);
    let ci = criteria(&information(&bi, &set), 20);
    for c in Criterion::ALL {
        let (a, b) = (cf.get(c), ci.get(c));
        assert!(
            (a - b).abs() <= 1e-8 * a.abs().max(1.0),
            "{c:?}: {a} vs {b}"
        );
    }
}

#[test]
fn criteria_match_their_definitions() {
    let p = fau();
    let poses = candidates(&p, 12, 11);
    let free: Vec<usize> = (0..42).collect();
    let blocks =
        scaled_blocks(&ConventionalModel::new(&p), &poses, &free, p.plate_radius()).unwrap();
    let set: Vec<usize> = (0..12).collect();
    // stacked J and its SVD as the independent route
    let mut j = nalgebra::DMatrix::zeros(72, 42);
    for (k, b) in blocks.iter().enumerate() {
        j.view_mut((6 * k, 0), (6, 42)).copy_from(b);
    }
    let s = j.clone().svd(false, false).singular_values;
    let c = criteria(&information(&blocks, &set), 12);
    assert_eq!(c.rank, 42);
    let (smax, smin) = (s.max(), s.min());
    let o1 = (s.iter().map(|x| x.ln()).sum::<f64>() / 42.0).exp() / 12f64.sqrt();
    assert!((c.o1 - o1).abs() < 1e-9 * o1);
    assert!((c.o3 - smin).abs() < 1e-7 * smin);
    assert!((c.o4 - smin * smin / smax).abs() < 1e-7 * c.o4);
    assert!((c.e - smin * smin).abs() < 1e-7 * c.e);
    let d: f64 = s.iter().map(|x| 2.0 * x.ln()).sum();
    assert!((c.d - d).abs() < 1e-9 * d.abs());
    let a: f64 = -s.iter().map(|x| 1.0 / (x * x)).sum::<f64>();
    assert!((c.a - a).abs() < 1e-7 * a.abs());
    // six poses cannot identify 42 parameters
    let c6 = criteria(&information(&blocks, &set[..6]), 6);
    assert!(c6.rank < 42);
    assert_eq!(c6.e, 0.0);
    assert_eq!(c6.d, f64::NEG_INFINITY);
}

#[test]
fn selected_poses_beat_the_median_random_set_and_are_feasible() {
    let p = fau();
    let opts = CandidateOptions {
        count: 300,
        margin: 0.05,
        seed: 5,
        ..CandidateOptions::default()
    };
    let cands = sample_candidates(&p, &opts, &()).unwrap().candidates;
    let poses: Vec<Pose> = cands.iter().map(|c| c.pose).collect();
    let free: Vec<usize> = (0..42).collect();
    let blocks =
        scaled_blocks(&ConventionalModel::new(&p), &poses, &free, p.plate_radius()).unwrap();
    for crit in Criterion::ALL {
        let so = SelectOptions {
            count: 12,
            criterion: crit,
            ..SelectOptions::default()
        };
        let sel = exchange(&blocks, &so).unwrap();
        assert_eq!(sel.indices.len(), 12);
        let mut u = sel.indices.clone();
        u.dedup();
        assert_eq!(u.len(), 12, "distinct poses");
        assert_eq!(sel.status, SelectStatus::LocalOptimum, "{crit:?}");
        for &i in &sel.indices {
            assert!(check(&p, &poses[i]).binding.relative >= 0.05);
        }
        let rnd = random_set_values(&blocks, 12, crit, 200, 9);
        let med = median(rnd.clone());
        let best_random = rnd.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        assert!(sel.value > med, "{crit:?}: {} vs median {med}", sel.value);
        assert!(
            sel.value >= best_random,
            "{crit:?}: {} vs best random {best_random}",
            sel.value
        );
        // the reported value is the criterion of the reported set
        let again = criteria(&information(&blocks, &sel.indices), 12).get(crit);
        assert!((again - sel.value).abs() <= 1e-12 * again.abs().max(1e-300));
    }
}

#[test]
fn exchange_finds_the_exhaustive_optimum_of_a_small_problem() {
    // offsets and base z only (12 parameters), 3 of 14 candidates: 364 sets.
    let p = fau();
    let poses = candidates(&p, 14, 21);
    let m = ConventionalModel::new(&p);
    let free = free_parameters(&m, Some("off*,b?z")).unwrap();
    assert_eq!(free.len(), 12);
    let blocks = scaled_blocks(&m, &poses, &free, p.plate_radius()).unwrap();
    for crit in [Criterion::D, Criterion::A, Criterion::E] {
        let mut best = f64::NEG_INFINITY;
        for a in 0..14 {
            for b in a + 1..14 {
                for c in b + 1..14 {
                    let v = criteria(&information(&blocks, &[a, b, c]), 3).get(crit);
                    best = best.max(v);
                }
            }
        }
        let sel = exchange(
            &blocks,
            &SelectOptions {
                count: 3,
                criterion: crit,
                ..SelectOptions::default()
            },
        )
        .unwrap();
        // D and A: the swap neighbourhood reaches the optimum here; E (not
        // smooth, a single-swap local optimum may be strict) within 1 %.
        let slack = if crit == Criterion::E { 1e-2 } else { 1e-9 };
        assert!(
            sel.value >= best - slack * best.abs(),
            "{crit:?}: exchange {} vs exhaustive {best}",
            sel.value
        );
    }
}

#[test]
fn relaxation_bounds_every_rounded_and_greedy_set_and_passes_its_kkt_check() {
    let p = fau();
    let poses = candidates(&p, 120, 13);
    let free: Vec<usize> = (0..42).collect();
    let blocks =
        scaled_blocks(&ConventionalModel::new(&p), &poses, &free, p.plate_radius()).unwrap();
    let so = SelectOptions {
        count: 10,
        criterion: Criterion::A,
        ..SelectOptions::default()
    };
    let relax = relax_a_optimal(&blocks, &so).unwrap();
    assert_eq!(relax.status, ConeStatus::Solved);
    assert_eq!(relax.pool.len(), 120);
    let sum: f64 = relax.weights.iter().sum();
    assert!((sum - 1.0).abs() < 1e-12);
    assert!(relax.weights.iter().all(|&w| w >= 0.0));
    // KKT: the dual bound and the primal value at the recovered weights agree
    assert!(relax.gap < 1e-5, "duality gap {}", relax.gap);
    let (rounded, polished) = round_and_polish(&blocks, &relax, &so);
    let greedy = exchange(&blocks, &so).unwrap();
    for (name, v) in [
        ("rounded", rounded.value),
        ("polished", polished.value),
        ("exchange", greedy.value),
    ] {
        assert!(
            relax.bound >= v,
            "{name}: {v} above the bound {}",
            relax.bound
        );
    }
    assert!(polished.value >= rounded.value);
    // the bound is not vacuous: the best set is within a factor 2 of it
    assert!(polished.value.max(greedy.value) > 2.0 * relax.bound);
    // a second route to the bound: any weights give a smaller relaxed value
    let uniform: DVector<f64> = DVector::from_element(120, 1.0 / 120.0);
    let mut info = nalgebra::DMatrix::zeros(42, 42);
    for (i, b) in blocks.iter().enumerate() {
        info.gemm_tr(uniform[i], b, b, 1.0);
    }
    let uni = -info.try_inverse().unwrap().trace() / 10.0;
    assert!(uni <= relax.bound * (1.0 - 1e-6));
}

#[test]
fn relaxation_refuses_problems_beyond_its_size_limit() {
    let p = fau();
    let poses = candidates(&p, 40, 13);
    let free: Vec<usize> = (0..42).collect();
    let blocks =
        scaled_blocks(&ConventionalModel::new(&p), &poses, &free, p.plate_radius()).unwrap();
    let so = SelectOptions {
        count: 10,
        criterion: Criterion::A,
        relax_nonzeros: 6 * 42 * 42 * 5,
        ..SelectOptions::default()
    };
    match relax_a_optimal(&blocks, &so) {
        Err(SelectError::Relaxation(msg)) => assert!(msg.contains("allows 5 candidates"), "{msg}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_inputs_are_refused_with_what_is_needed() {
    let p = fau();
    let poses = candidates(&p, 20, 2);
    let free: Vec<usize> = (0..42).collect();
    let blocks =
        scaled_blocks(&ConventionalModel::new(&p), &poses, &free, p.plate_radius()).unwrap();
    let e = exchange(
        &blocks,
        &SelectOptions {
            count: 21,
            ..SelectOptions::default()
        },
    )
    .unwrap_err();
    assert_eq!(
        e,
        SelectError::CountTooLarge {
            count: 21,
            candidates: 20
        }
    );
    let e = exchange(
        &blocks,
        &SelectOptions {
            count: 6,
            ..SelectOptions::default()
        },
    )
    .unwrap_err();
    assert_eq!(
        e,
        SelectError::CountTooSmall {
            count: 6,
            parameters: 42,
            needed: 7
        }
    );
    assert!(e.to_string().contains("at least 7 poses"));
    // a margin no candidate meets
    let e = sample_candidates(
        &p,
        &CandidateOptions {
            count: 10,
            margin: 0.95,
            max_attempts: 20_000,
            ..CandidateOptions::default()
        },
        &(),
    )
    .unwrap_err();
    match e {
        SelectError::TooFewCandidates {
            found,
            attempts,
            best,
            ..
        } => {
            assert_eq!(found, 0);
            assert_eq!(attempts, 20_000);
            assert!(best < 0.95);
        }
        other => panic!("{other:?}"),
    }
    for bad in [
        CandidateOptions {
            margin: f64::NAN,
            ..CandidateOptions::default()
        },
        CandidateOptions {
            count: 0,
            ..CandidateOptions::default()
        },
        CandidateOptions {
            max_angle: 90f64.to_radians(),
            ..CandidateOptions::default()
        },
    ] {
        assert!(matches!(bad.validate(), Err(SelectError::BadOption(_))));
    }
    let model = ConventionalModel::new(&p);
    assert!(free_parameters(&model, Some("q*")).is_err());
    assert_eq!(
        free_parameters(&model, Some("b1?,off6")).unwrap(),
        vec![0, 1, 2, 41]
    );
}

// ---- the command line ----

#[test]
fn cli_selects_writes_the_csv_and_report_and_never_overwrites() {
    let d = tmpdir("cli");
    let csv = d.join("poses.csv");
    let rep = d.join("report");
    let (code, out, err) = run(&[
        "select-poses",
        "problems/fau.toml",
        "--count",
        "8",
        "--candidates",
        "150",
        "--criterion",
        "A",
        "--method",
        "relax",
        "--seed",
        "4",
        "--json",
        "--quiet",
        "--out",
        csv.to_str().unwrap(),
        "--report",
        rep.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).expect("one JSON object");
    assert_eq!(j["command"], "select-poses");
    assert_eq!(j["criterion"], "A");
    assert_eq!(j["poses"].as_array().unwrap().len(), 8);
    assert_eq!(j["relaxation"]["status"], "Solved");
    let bound = j["relaxation"]["bound"].as_f64().unwrap();
    let value = j["value"].as_f64().unwrap();
    assert!(bound >= value);
    assert!(j["random_sets"]["beaten"].as_u64().unwrap() >= 250);
    for f in [
        "README.md",
        "criterion_vs_random.svg",
        "poses_xy.svg",
        "poses_xz.svg",
        "criterion_vs_k.svg",
        "criterion_vs_k.csv",
    ] {
        assert!(rep.join(f).is_file(), "{f}");
    }
    // the CSV has the columns of `ik --poses` and `ik` reads it
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("x,y,z,roll_deg,pitch_deg,yaw_deg\n"));
    assert_eq!(text.lines().count(), 9);
    let (code, out, err) = run(&[
        "ik",
        "problems/fau.toml",
        "--poses",
        csv.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let ik: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(ik["results"].as_array().unwrap().len(), 8);
    // the selected poses are the JSON's, to the digit
    let first: Vec<f64> = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(first[0], j["poses"][0]["x"].as_f64().unwrap());
    // never overwrite
    let before = std::fs::read(&csv).unwrap();
    let (code, _, err) = run(&[
        "select-poses",
        "problems/fau.toml",
        "--count",
        "8",
        "--candidates",
        "150",
        "--no-report",
        "--quiet",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(2));
    assert!(err.contains("exists"), "{err}");
    assert_eq!(std::fs::read(&csv).unwrap(), before);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn cli_bad_inputs_exit_2_with_the_reason() {
    let cases: [(&[&str], &str); 7] = [
        (
            &["--count", "300", "--candidates", "200"],
            "larger than the 200 candidates",
        ),
        (&["--count", "5"], "at least 7 poses are needed"),
        (&["--count", "2", "--free", "off*"], ""), // 6 parameters: 1 pose is enough, 2 is fine
        (
            &["--count", "10", "--margin", "0.97", "--candidates", "50"],
            "relative margin >= 0.97",
        ),
        (&["--count", "10", "--criterion", "Q"], "not one of"),
        (
            &["--count", "10", "--criterion", "E", "--method", "relax"],
            "PSD cone",
        ),
        (&["--count", "10", "--max-angle", "nan"], "--max-angle"),
    ];
    for (extra, msg) in cases {
        let mut args = vec![
            "select-poses",
            "problems/fau.toml",
            "--no-report",
            "--quiet",
        ];
        args.extend_from_slice(extra);
        let (code, _, err) = run(&args);
        if msg.is_empty() {
            assert_eq!(code, Some(0), "{extra:?}: {err}");
        } else {
            assert_eq!(code, Some(2), "{extra:?}: {err}");
            assert!(err.contains(msg), "{extra:?}: {err}");
        }
    }
}

#[test]
fn cli_says_when_the_free_parameters_are_not_identifiable() {
    // a0, d0, alpha0 and off of every leg: 24 parameters of rank 21 from poses
    let (code, out, err) = run(&[
        "select-poses",
        "problems/fau.toml",
        "--count",
        "10",
        "--candidates",
        "200",
        "--model",
        "accurate",
        "--free",
        "leg*.a0,leg*.d0,leg*.alpha0,leg*.off",
        "--no-report",
        "--quiet",
        "--json",
    ]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("identify only"), "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["status"], "rank_deficient");
    assert!(j["criteria"]["D"].is_null(), "no -inf in JSON");
    assert!(j["criteria"]["rank"].as_u64().unwrap() < 24);
}

#[test]
fn d_optimal_relaxation_bounds_the_exchange_and_passes_its_kkt_check() {
    use stewart_opt::calibration::select::relax_d_optimal;
    let p = fau();
    let poses = candidates(&p, 60, 19);
    let free: Vec<usize> = (0..42).collect();
    let blocks =
        scaled_blocks(&ConventionalModel::new(&p), &poses, &free, p.plate_radius()).unwrap();
    let so = SelectOptions {
        count: 8,
        criterion: Criterion::D,
        ..SelectOptions::default()
    };
    let relax = relax_d_optimal(&blocks, &so).unwrap();
    // clarabel usually ends this exponential-cone program at reduced
    // accuracy (relax_d_optimal docs); the status must say which, and the
    // residuals must be within clarabel's reduced tolerance (1e-4) — the
    // KKT gap below is the independent check of the optimum.
    assert!(
        relax.status == ConeStatus::Solved || relax.status == ConeStatus::AlmostSolved,
        "{}",
        relax.status
    );
    let tol = if relax.status == ConeStatus::Solved {
        1e-7
    } else {
        1e-4
    };
    assert!(
        relax.residuals.iter().all(|r| r.is_finite() && *r < tol),
        "{} with residuals {:?}",
        relax.status,
        relax.residuals
    );
    let sum: f64 = relax.weights.iter().sum();
    assert!((sum - 1.0).abs() < 1e-12);
    // KKT: Σu* equals log det M(w) at the recovered weights (to 1e-5 when
    // Solved; at clarabel's reduced accuracy the measured gap is 1e-4)
    let gap_tol = if relax.status == ConeStatus::Solved {
        1e-5
    } else {
        5e-4
    };
    assert!(relax.bound >= relax.primal, "the weights are feasible");
    assert!(
        relax.gap < gap_tol,
        "gap {} ({} vs {})",
        relax.gap,
        relax.primal,
        relax.bound
    );
    let (rounded, polished) = round_and_polish(&blocks, &relax, &so);
    let ex = exchange(&blocks, &so).unwrap();
    for v in [rounded.value, polished.value, ex.value] {
        assert!(relax.bound >= v, "{v} above the bound {}", relax.bound);
    }
    assert!(polished.value >= rounded.value);
    // not vacuous: the best set is within 10 of the bound in log det
    assert!(relax.bound - polished.value.max(ex.value) < 10.0);
}
