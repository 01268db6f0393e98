//! Prescribed-workspace synthesis (issue 9): the optimum against independent
//! answers (a closed form for one pose; a bisection on S with the project's
//! checker; a dense search over the radii), the convex–concave property
//! (every iterate feasible, the objective never rises), the dense
//! verification of the shipped problem, multipliers against the closed form,
//! and the errors (unreachable task, bad start, bound-decided optimum).

use std::path::{Path, PathBuf};
use stewart_opt::constraints::{check, evaluate, ConstraintKind};
use stewart_opt::design::task::TaskPose;
use stewart_opt::design::{
    synthesise, Synthesis, SynthesisError, SynthesisOptions, SynthesisStatus, TaskProblem,
};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems")
}

/// A problem in the shipped problems folder's context (so `standard.toml` resolves).
fn problem(body: &str) -> Result<TaskProblem, stewart_opt::input::FileError> {
    TaskProblem::from_toml_str(body, &root().join("test_task.toml"))
}

/// Every leg and joint constraint holds at every pose (the project's checker).
fn holds(p: &stewart_opt::platform::Platform, poses: &[TaskPose]) -> bool {
    poses.iter().all(|tp| {
        check(p, &tp.pose)
            .margins
            .iter()
            .filter(|m| m.kind != ConstraintKind::Interference)
            .all(|m| m.holds())
    })
}

const ONE_POSE: &str = r#"
name = "one"
platform = "standard.toml"
minimise = "S"
[task]
x = [0.3, 0.3]
y = [-0.2, -0.2]
z = [5.2, 5.2]
[variables]
S = { min = 0.5, max = 3.0 }
"#;

#[test]
fn single_pose_matches_the_closed_form_and_its_multiplier() {
    let p = problem(ONE_POSE).unwrap();
    let r = synthesise(&p).unwrap();
    // lengths do not depend on S (radii fixed): S* = (max L − C)/2
    let s = Synthesis::new(&p, Default::default()).unwrap();
    let lengths = evaluate(&r.start_platform, &s.poses()[0].pose).lengths;
    let lmax = lengths.iter().cloned().fold(0.0, f64::max);
    let lmin = lengths.iter().cloned().fold(f64::INFINITY, f64::min);
    let c = p.start.constant();
    let want = (lmax - c) / 2.0;
    assert!(lmin >= c + want, "Lmin would bind: closed form invalid");
    assert!(
        (r.objective - want).abs() < 1e-6,
        "S = {} vs closed form {want}",
        r.objective
    );
    assert_eq!(r.status, SynthesisStatus::Solved);
    // relaxing Lmax by one unit lowers S by 1/2: the multipliers of leg_max sum to 0.5
    let sum: f64 = r
        .binding
        .iter()
        .filter(|b| b.name.starts_with("leg_max"))
        .map(|b| b.multiplier)
        .sum();
    assert!((sum - 0.5).abs() < 1e-4, "sum of leg_max multipliers {sum}");
}

const BOX_S_ONLY: &str = r#"
name = "box_s"
platform = "standard.toml"
minimise = "S"
[task]
x = [-0.5, 0.5]
y = [-0.4, 0.4]
z = [5.0, 5.5]
points = [3, 3, 2]
roll = [-5.0, 5.0]
pitch = [-5.0, 5.0]
samples = 3
[variables]
S = { min = 0.5, max = 3.0 }
[verify]
points = [7, 7, 5]
samples = 4
"#;

#[test]
fn stroke_only_matches_a_bisection_with_the_checker() {
    let p = problem(BOX_S_ONLY).unwrap();
    let r = synthesise(&p).unwrap();
    let s = Synthesis::new(&p, Default::default()).unwrap();
    let poses = s.poses();
    // feasibility is monotone on [S.min, S_start]: below S*, Lmax fails
    let feasible = |x: f64| holds(&s.platform(&[x]).unwrap(), poses);
    let (mut lo, mut hi) = (0.5, 3.0);
    assert!(!feasible(lo) && feasible(hi));
    while hi - lo > 1e-8 {
        let m = 0.5 * (lo + hi);
        if feasible(m) {
            hi = m
        } else {
            lo = m
        }
    }
    assert!(
        (r.objective - hi).abs() < 1e-6,
        "S = {} vs bisection {hi}",
        r.objective
    );
    assert!(r.objective >= hi - 1e-9, "the optimum must be feasible");
    assert_eq!(r.status, SynthesisStatus::Solved, "{:?}", r.verify_check);
}

#[test]
fn shipped_problem_every_iterate_feasible_dense_verification_and_dense_search() {
    let p = TaskProblem::from_file(&root().join("task_box.toml")).unwrap();
    let r = synthesise(&p).unwrap();
    assert_eq!(r.status, SynthesisStatus::Solved);
    assert!(r.converged);
    // convex–concave: every iterate feasible at every sample, objective never rises
    assert!(r.all_iterates_feasible);
    let s = Synthesis::new(&p, Default::default()).unwrap();
    let mut prev = r.start_objective;
    for h in &r.history {
        assert!(h.feasible && h.min_relative_margin >= 0.0, "{h:?}");
        assert!(
            holds(&s.platform(&h.values).unwrap(), s.poses()),
            "iterate {} fails the checker",
            h.iteration
        );
        assert!(
            h.objective <= prev + 1e-9,
            "objective rose at {}",
            h.iteration
        );
        prev = h.objective;
    }
    // dense verification: the task samples and the finer grid
    assert_eq!(r.task_check.poses, s.poses().len());
    assert_eq!(r.verify_check.poses, 11 * 11 * 11 * 25);
    assert_eq!(r.verify_check.failing, 0);
    assert!(r.verify_check.min_relative_margin >= 0.0);
    assert_eq!(r.task_check.interference_failing, 0);
    // dense search over the radii: for fixed radii the smallest feasible S
    // is (max L − C)/2 when Lmin, the joint angles, the gap and Rp <= 0.8 Rb hold
    let names: Vec<&str> = r.names.clone();
    let (irb, irp, is) = (
        names.iter().position(|n| *n == "Rb").unwrap(),
        names.iter().position(|n| *n == "Rp").unwrap(),
        names.iter().position(|n| *n == "S").unwrap(),
    );
    let c = p.start.constant();
    let mut best = f64::INFINITY;
    for a in 0..=30 {
        for b in 0..=30 {
            let rb = 2.0 + 1.5 * a as f64 / 30.0;
            let rp = 0.5 + 1.5 * b as f64 / 30.0;
            if rp > 0.8 * rb {
                continue;
            }
            let mut z = vec![0.0; 3];
            z[irb] = rb;
            z[irp] = rp;
            z[is] = 3.0;
            let plat = s.platform(&z).unwrap();
            let lmax = s
                .poses()
                .iter()
                .flat_map(|tp| evaluate(&plat, &tp.pose).lengths)
                .fold(0.0, f64::max);
            z[is] = ((lmax - c) / 2.0).max(0.5);
            let plat = s.platform(&z).unwrap();
            // eq. (2.1) neighbours: 2R·min(sin α, sin(60° − α)), αb = 30°, αp = 15°
            let g = 2.0 * rb * 30f64.to_radians().sin();
            let gp = 2.0 * rp * 15f64.to_radians().sin().min(45f64.to_radians().sin());
            if g >= 0.25 && gp >= 0.25 && holds(&plat, s.poses()) {
                best = best.min(z[is]);
            }
        }
    }
    assert!(best.is_finite());
    assert!(
        r.objective <= best + 1e-6,
        "synthesis S = {} but the dense search found {best}",
        r.objective
    );
    // the result platform is the one the design file describes
    let text = stewart_opt::design::platform_file_text(&r.platform, "t", "").unwrap();
    let back = stewart_opt::platform::Platform::from_toml_str(&text, Path::new("d.toml")).unwrap();
    assert_eq!(back.limits(), r.platform.limits());
}

#[test]
fn a_task_no_design_reaches_is_a_clear_finding() {
    let body = BOX_S_ONLY.replace("x = [-0.5, 0.5]", "x = [-4.0, 4.0]");
    let p = problem(&body).unwrap();
    match synthesise(&p) {
        Err(SynthesisError::Unreachable { message }) => {
            assert!(message.contains("PrimalInfeasible"), "{message}")
        }
        other => panic!("expected Unreachable, got {other:?}"),
    }
}

#[test]
fn an_infeasible_start_names_the_pose_and_constraint() {
    let body = BOX_S_ONLY.replace(
        "S = { min = 0.5, max = 3.0 }",
        "S = { min = 0.5, max = 3.0, start = 1.0 }",
    );
    let p = problem(&body).unwrap();
    match synthesise(&p) {
        Err(SynthesisError::BadStart(e)) => {
            let m = e.to_string();
            assert_eq!(e.field(), Some("task"));
            assert!(m.contains("leg_max") && m.contains("(x, y, z)"), "{m}");
        }
        other => panic!("expected BadStart, got {other:?}"),
    }
}

#[test]
fn an_optimum_on_the_lower_bound_is_reported_not_returned() {
    let body = ONE_POSE.replace("min = 0.5", "min = 2.9");
    let p = problem(&body).unwrap();
    match synthesise(&p) {
        Err(SynthesisError::Unbounded(e)) => {
            assert_eq!(e.field(), Some("variables.S.min"), "{e}")
        }
        other => panic!("expected Unbounded, got {other:?}"),
    }
}

#[test]
fn minimise_rb_with_stroke_fixed() {
    let body = r#"
name = "rb"
platform = "standard.toml"
minimise = "Rb"
[task]
x = [-0.3, 0.3]
y = [-0.3, 0.3]
z = [4.2, 4.6]
points = [3, 3, 2]
[variables]
Rb = { min = 1.5, max = 3.0 }
"#;
    let p = problem(body).unwrap();
    let r = synthesise(&p).unwrap();
    let s = Synthesis::new(&p, Default::default()).unwrap();
    assert!(r.objective < 3.0 && r.all_iterates_feasible);
    // a bisection on Rb from the start downwards with the checker: Rb* is the
    // smallest base radius still holding every sample
    let feasible = |x: f64| holds(&s.platform(&[x]).unwrap(), s.poses());
    // here Lmin (the non-convex constraint, linearised) decides Rb
    assert!(r.binding.iter().any(|b| b.name.starts_with("leg_min")));
    let (mut lo, mut hi) = (1.5, 3.0);
    assert!(feasible(hi) && !feasible(lo));
    while hi - lo > 1e-8 {
        let m = 0.5 * (lo + hi);
        if feasible(m) {
            hi = m
        } else {
            lo = m
        }
    }
    // the default back-off (1e-7 Lmax on every cone) keeps the result on the
    // feasible side, by δ/|∂L/∂Rb| (a few 1e-6 here) ...
    assert!(
        r.objective >= hi - 1e-9 && r.objective - hi < 1e-5,
        "Rb = {} vs bisection {hi}",
        r.objective
    );
    // ... and without it the optimum is the bisection's to 1e-6
    let exact = Synthesis::new(
        &p,
        SynthesisOptions {
            back_off: 0.0,
            ..Default::default()
        },
    )
    .unwrap()
    .run()
    .unwrap();
    assert!(
        (exact.objective - hi).abs() < 1e-6,
        "Rb = {} (no back-off) vs bisection {hi}",
        exact.objective
    );
}

#[test]
fn file_errors_name_the_field() {
    for (from, to, field) in [
        ("minimise = \"S\"", "minimise = \"Rp\"", "minimise"),
        (
            "S = { min = 0.5, max = 3.0 }",
            "S = { min = 3.0, max = 0.5 }",
            "variables.S.min",
        ),
        (
            "S = { min = 0.5, max = 3.0 }",
            "alpha_b = { min = 5.0, max = 50.0 }\nS = { min = 0.5, max = 3.0 }",
            "variables.alpha_b",
        ),
        ("points = [3, 3, 2]", "points = [0, 3, 2]", "task.points"),
        ("points = [3, 3, 2]", "points = [21, 21, 21]", "task.points"),
        ("samples = 3", "samples = 0", "task.samples"),
        ("z = [5.0, 5.5]", "z = [5.5, 5.0]", "task.z"),
        (
            "points = [7, 7, 5]",
            "points = [41, 41, 41]",
            "verify.points",
        ),
    ] {
        let body = BOX_S_ONLY.replace(from, to);
        assert_ne!(body, BOX_S_ONLY, "{from}");
        match problem(&body) {
            Err(e) => assert_eq!(e.field(), Some(field), "{to}: {e}"),
            Ok(_) => panic!("{to} accepted"),
        }
    }
}

#[test]
fn verification_counts_failing_poses_with_their_margin() {
    let p = problem(BOX_S_ONLY).unwrap();
    let s = Synthesis::new(&p, Default::default()).unwrap();
    let plat = s.platform(&[3.0]).unwrap();
    let mut poses = s.poses().to_vec();
    let ok = Synthesis::verify(&plat, &poses);
    assert_eq!((ok.poses, ok.failing), (poses.len(), 0));
    // one pose out of reach (z = 9 > Lmax = 7.5): counted, with a negative margin
    let mut far = poses[0];
    far.pose.position.z = 9.0;
    poses.push(far);
    let bad = Synthesis::verify(&plat, &poses);
    assert_eq!(bad.failing, 1);
    assert!(
        bad.min_relative_margin < 0.0 && bad.worst.contains("leg_max"),
        "{bad:?}"
    );
    assert!(!bad.passed());
}

#[test]
fn cli_json_design_file_and_report() {
    let out = std::env::temp_dir().join(format!("stewart-task-box-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_stewart-opt"))
        .args(["design", "--json", "--quiet", "--out"])
        .arg(&out)
        .arg(root().join("task_box.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    for k in [
        "status",
        "objective",
        "variables",
        "iterations",
        "binding",
        "verification",
        "design_file",
    ] {
        assert!(v.get(k).is_some(), "missing {k}: {v}");
    }
    assert_eq!(v["status"], "solved");
    let d = stewart_opt::platform::Platform::from_file(&out.join("design.toml")).unwrap();
    let s = v["variables"]["S"].as_f64().unwrap();
    assert!((d.limits().l_max - d.limits().l_min - s).abs() < 1e-12);
    for f in [
        "README.md",
        "objective.svg",
        "section_xz.svg",
        "binding.csv",
        "result.json",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
