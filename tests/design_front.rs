//! The trade-off front (issue 18 item 5): `[objective] front` validated
//! with file, field and line; at each bound the front's point has at least
//! the volume of the best of a seeded random search of feasible designs at
//! the same bound; a warm-started point equals a cold solve; a point that
//! cannot be solved says so.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use stewart_opt::design::draw::{gap_feasible_platform, uniform_design};
use stewart_opt::design::{
    optimise, solve_front, DesignProblem, FrontAgainst, PointStatus, ScpOptions,
};
use stewart_opt::workspace::{volume, DesignVar};

fn problems() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems")
}

fn parse(text: &str) -> Result<DesignProblem, stewart_opt::input::FileError> {
    DesignProblem::from_toml_str(text, &problems().join("test_front.toml"))
}

const HEAD: &str = "name = \"t\"\nplatform = \"standard.toml\"\n";

/// Stroke and plate joint angle, the front against the stroke budget.
fn stroke_front() -> DesignProblem {
    parse(&format!(
        "{HEAD}[objective]\nfront = {{ against = \"S\", values = [2.5, 1.5, 2.0] }}\n\
         [variables]\nS = {{ min = 1.0, max = 3.0 }}\nalpha_p = {{ min = 5.0, max = 55.0, start = 15.0 }}\n\
         [constraints]\njoint_gap = 0.25\n[solver]\nstarts = 1\nmax_iterations = 40\n"
    ))
    .unwrap()
}

#[test]
fn front_field_is_validated_with_field_and_line() {
    let v = "[variables]\nS = { min = 1.0, max = 3.0 }\n";
    let cases: &[(String, &str, &str)] = &[
        (
            format!("[objective]\nfront = {{ against = \"Rp\", values = [1.0] }}\n{v}"),
            "objective.front.against",
            ":4",
        ),
        (
            format!("[objective]\nfront = {{ against = \"Rb\", values = [2.5] }}\n{v}"),
            "objective.front.against",
            "not one of the [variables]",
        ),
        (
            format!("[objective]\nfront = {{ against = \"S\", values = [] }}\n{v}"),
            "objective.front.values",
            ":4",
        ),
        (
            format!(
                "[objective]\nfront = {{ against = \"S\", values = [{}] }}\n{v}",
                vec!["2.0"; 17].join(", ")
            ),
            "objective.front.values",
            "1 to 16",
        ),
        (
            format!("[objective]\nfront = {{ against = \"S\", values = [2.0, 3.5] }}\n{v}"),
            "objective.front.values",
            "(1, 3]",
        ),
        (
            format!("[objective]\nfront = {{ against = \"S\", values = [2.0, 2.0] }}\n{v}"),
            "objective.front.values",
            "distinct",
        ),
        (
            format!("[objective]\nfront = {{ against = \"S\", values = [nan] }}\n{v}"),
            "objective.front.values",
            ":4",
        ),
        (
            format!(
                "[objective]\nfront = {{ against = \"min_inverse_condition\", values = [0.05, 1.5] }}\n{v}"
            ),
            "objective.front.values",
            "(0, 1)",
        ),
        (
            format!("[objective]\nfront = {{ against = \"S\", values = [2.0], extra = 1 }}\n{v}"),
            "extra",
            ":4",
        ),
    ];
    for (body, field, what) in cases {
        let e = parse(&format!("{HEAD}{body}")).unwrap_err().to_string();
        assert!(e.contains("test_front.toml"), "{e}");
        assert!(e.contains(field), "{body}: {e}");
        assert!(e.contains(what), "{body}: {e}");
    }
    // accepted and sorted
    let p = stroke_front();
    let f = p.front.as_ref().unwrap();
    assert_eq!(f.against, FrontAgainst::Variable(DesignVar::Stroke));
    assert_eq!(f.values, [1.5, 2.0, 2.5]);
}

/// The adaptive volume of the design `x` (file values) when it meets the
/// problem's linear constraints and joint gap, else `None`.
fn feasible_volume(p: &DesignProblem, x: &[f64]) -> Option<(f64, f64)> {
    let pl = gap_feasible_platform(p, x)?;
    let v = volume(&pl, &p.objective, &p.volume_options(1e-3)).ok()?;
    Some((v.volume, v.volume_error))
}

#[test]
fn front_dominates_a_random_search_and_warm_equals_cold() {
    let p = stroke_front();
    let opts = ScpOptions::for_problem(&p);
    let front = solve_front(&p, &opts, 1e-3, &()).unwrap();
    assert_eq!(front.against, "S");
    assert_eq!(front.points.len(), 3);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for (k, pt) in front.points.iter().enumerate() {
        assert!(pt.status.has_design(), "point {k}: {:?}", pt.status);
        assert_eq!(pt.warm, k > 0);
        assert!(pt.attained <= pt.value + 1e-9, "{pt:?}");
        assert!(pt.volume > 0.0 && pt.volume_error > 0.0);
        // a larger budget never loses volume, so nothing is dominated
        assert!(!pt.dominated, "point {k}");
        if k > 0 {
            let prev = &front.points[k - 1];
            assert!(pt.volume + pt.volume_error >= prev.volume - prev.volume_error);
        }
        // the best of 24 random feasible designs at the same bound
        let sub = p.with_front_bound(FrontAgainst::Variable(DesignVar::Stroke), pt.value, None, 1);
        let draws: Vec<Vec<f64>> = (0..24).map(|_| uniform_design(&sub, &mut rng)).collect();
        let found: Vec<(f64, f64)> = draws
            .par_iter()
            .filter_map(|x| feasible_volume(&sub, x))
            .collect();
        assert!(found.len() >= 12, "{} feasible draws", found.len());
        let best = found
            .iter()
            .copied()
            .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a });
        assert!(
            pt.volume + pt.volume_error + best.1 >= best.0,
            "bound {}: front {} ± {} < random search {} ± {}",
            pt.value,
            pt.volume,
            pt.volume_error,
            best.0,
            best.1
        );
    }
    // the warm-started last point against a cold solve of the same bound
    // from the file's start
    let last = front.points.last().unwrap();
    let cold = p.with_front_bound(
        FrontAgainst::Variable(DesignVar::Stroke),
        last.value,
        None,
        1,
    );
    let r = optimise(&cold, &opts, 1e-3, &()).unwrap();
    let tol = 2e-3 * last.volume + last.volume_error + r.volume.volume_error;
    assert!(
        (r.volume.volume - last.volume).abs() <= tol,
        "warm {} vs cold {} (tolerance {tol})",
        last.volume,
        r.volume.volume
    );
    for (a, b) in last.x.iter().zip(&r.optimum().x) {
        assert!(
            (a - b).abs() <= 0.05 * (1.0 + b.abs()),
            "{:?} vs {:?}",
            last.x,
            r.optimum().x
        );
    }
}

#[test]
fn a_point_that_cannot_be_solved_says_so() {
    // no pose of the Standard Platform has an inverse condition number of
    // 0.95: the second point's workspace is empty, the first is solved
    let p = parse(&format!(
        "{HEAD}[objective]\nfront = {{ against = \"min_inverse_condition\", values = [0.95, 0.02] }}\n\
         [variables]\nalpha_p = {{ min = 5.0, max = 55.0, start = 15.0 }}\n[solver]\nstarts = 1\nmax_iterations = 10\n"
    ))
    .unwrap();
    let front = solve_front(&p, &ScpOptions::for_problem(&p), 1e-3, &()).unwrap();
    assert_eq!(front.points[0].value, 0.02);
    assert!(
        front.points[0].status.has_design(),
        "{:?}",
        front.points[0].status
    );
    assert!(front.points[0].volume > 0.0);
    match &front.points[1].status {
        PointStatus::Failed(m) => assert!(!m.is_empty()),
        s => panic!("expected a failed point, got {s:?}"),
    }
    assert!(!front.points[1].status.has_design() && front.points[1].platform.is_none());
    assert!(!front.points[1].dominated);
}

/// `stewart-opt design` with a front: the points in the JSON, the figure,
/// the table and one design file per point that every command reads.
#[test]
fn design_cli_writes_the_front() {
    let dir = std::env::temp_dir().join(format!("stewart-design-front-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(problems().join("standard.toml"), dir.join("standard.toml")).unwrap();
    let f = dir.join("small_front.toml");
    std::fs::write(
        &f,
        "name = \"small_front\"\nplatform = \"standard.toml\"\n\
         [objective]\nfront = { against = \"S\", values = [2.0, 1.5] }\n\
         [variables]\nS = { min = 1.0, max = 3.0 }\nalpha_p = { min = 5.0, max = 55.0, start = 15.0 }\n\
         [constraints]\njoint_gap = 0.25\n[solver]\nstarts = 1\nmax_iterations = 30\n",
    )
    .unwrap();
    let out = dir.join("report");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_stewart-opt"))
        .args(["design", "--json", "--quiet", "--out"])
        .arg(&out)
        .arg(&f)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("exactly one JSON object");
    let pts = v["front"]["points"].as_array().expect("front points");
    assert_eq!(v["front"]["against"], "S");
    assert_eq!(pts.len(), 2);
    assert_eq!(pts[0]["value"].as_f64(), Some(1.5));
    for (k, p) in pts.iter().enumerate() {
        assert_eq!(
            p["status"].as_str().map(|s| s != "failed"),
            Some(true),
            "{p}"
        );
        let file = PathBuf::from(p["design_file"].as_str().unwrap());
        assert_eq!(
            file.file_name().unwrap().to_str().unwrap(),
            format!("design_front_{}.toml", k + 1)
        );
        let pl = stewart_opt::platform::Platform::from_file(&file).unwrap();
        // the design file is the point's optimum: its stroke within the bound
        let s = pl.limits().l_max - pl.limits().l_min;
        assert!(s <= p["value"].as_f64().unwrap() + 1e-9, "{s} vs {p}");
        // and its volume is the reported one (to the stated errors)
        let w = volume(
            &pl,
            &stewart_opt::workspace::OrientationSet::identity(),
            &stewart_opt::workspace::VolumeOptions {
                tolerance: 1e-3,
                ..Default::default()
            },
        )
        .unwrap();
        let (vol, err) = (
            p["volume"].as_f64().unwrap(),
            p["volume_error"].as_f64().unwrap(),
        );
        assert!(
            (w.volume - vol).abs() <= err + w.volume_error + 1e-9,
            "{} vs {vol}",
            w.volume
        );
    }
    for name in ["front.svg", "front.csv", "front.json", "README.md"] {
        assert!(out.join(name).is_file(), "{name}");
    }
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(readme.contains("Trade-off front") && readme.contains("design_front_2.toml"));
    let csv = std::fs::read_to_string(out.join("front.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    let _ = std::fs::remove_dir_all(&dir);
}
