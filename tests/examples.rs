//! The two programs of `examples/` that drive the library (issue 15 item
//! 7), run here on their core logic so that CI exercises them, not only
//! builds them: a design run with the program's own settings and an
//! observer, and an identification from an in-memory `Vec` of
//! measurements validated like a CSV file.

#[allow(dead_code)]
#[path = "../examples/design_custom.rs"]
mod design_custom;
#[allow(dead_code)]
#[path = "../examples/identify_in_memory.rs"]
mod identify_in_memory;

use std::path::Path;
use std::sync::atomic::Ordering;
use stewart_opt::calibration::measurements::IN_MEMORY;
use stewart_opt::calibration::{IdentifyStatus, Measurements, Observation};
use stewart_opt::design::{DesignProblem, ScpOptions};
use stewart_opt::{KinematicModel, Pose};

fn problem_path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/max_volume.toml")
}

#[test]
fn the_file_s_iteration_limit_is_the_default_of_a_program() {
    let problem = DesignProblem::from_file(&problem_path()).unwrap();
    let o = ScpOptions::for_problem(&problem);
    assert_eq!(o.max_iterations, problem.solver.max_iterations);
    // only the file's setting differs from the defaults
    assert_eq!(
        ScpOptions {
            max_iterations: ScpOptions::default().max_iterations,
            ..o
        },
        ScpOptions::default()
    );
}

#[test]
fn a_program_runs_the_optimiser_with_its_own_settings_and_an_observer() {
    let watch = design_custom::Watch::default();
    let (problem, options, result) =
        design_custom::run(&problem_path(), 1, 4, &watch).expect("the design runs");
    assert_eq!(problem.solver.starts, 1);
    assert_eq!(options.max_iterations, 4);
    assert_eq!(options.initial_radius, 0.2);
    assert_eq!(result.local_optima.len(), 1);
    let l = &result.local_optima[0];
    // the program's limit is obeyed, and the observer saw every iteration
    assert!(l.iterations >= 1 && l.iterations <= 4, "{}", l.iterations);
    assert_eq!(watch.total.load(Ordering::Relaxed), 4);
    assert_eq!(watch.done.load(Ordering::Relaxed), 4);
    assert_eq!(watch.messages.lock().unwrap().len(), l.iterations);
    // the SCP never loses volume from its start
    assert!(l.volume >= l.start_volume * (1.0 - 1e-9), "{l:?}");
}

#[test]
fn a_program_identifies_from_measurements_in_memory() {
    let (platform, truth, poses) = identify_in_memory::simulated(12, 1).unwrap();
    let id = identify_in_memory::run(&platform, identify_in_memory::rows(&truth, &poses)).unwrap();
    assert_eq!(id.status, IdentifyStatus::Converged);
    assert_eq!(id.rank, 42);
    // noise-free data: the actual parameters are found
    let error = (id.model.parameters() - truth.parameters()).amax();
    assert!(error < 1e-8, "{error:e}");
}

#[test]
fn in_memory_measurements_get_the_checks_of_a_file() {
    let (platform, truth, poses) = identify_in_memory::simulated(8, 2).unwrap();
    let limits = identify_in_memory::limits(&platform);
    let good = identify_in_memory::rows(&truth, &poses);
    let m = Measurements::new(good.clone(), &limits).unwrap();
    assert_eq!(m.rows.len(), 8);
    assert_eq!(m.rows[3].line, 4);
    assert_eq!(m.file, Path::new(IN_MEMORY));
    // the same data through the CSV reader gives the same rows
    let csv = Measurements::from_csv_str(&m.to_csv(), Path::new("m.csv"), &limits).unwrap();
    assert_eq!(csv.rows.len(), m.rows.len());
    for (a, b) in csv.rows.iter().zip(&m.rows) {
        assert!((a.readings - b.readings).amax() < 1e-9);
    }
    let refused = |edit: &dyn Fn(&mut Vec<stewart_opt::calibration::Measurement>), field: &str| {
        let mut rows = good.clone();
        edit(&mut rows);
        let e = Measurements::new(rows, &limits).unwrap_err().to_string();
        assert!(
            e.contains(&format!("`{field}`")) && e.contains(IN_MEMORY),
            "{e}"
        );
    };
    refused(&|r| r[2].readings[3] = f64::NAN, "l4");
    refused(&|r| r[2].readings[0] = 1e9, "l1");
    refused(
        &|r| {
            r[5].observation =
                Observation::Pose(Pose::from_rpy_deg(f64::INFINITY, 0.0, 5.0, 0.0, 0.0, 0.0))
        },
        "x",
    );
    refused(
        &|r| r[5].observation = Observation::Pose(Pose::from_rpy_deg(1e9, 0.0, 5.0, 0.0, 0.0, 0.0)),
        "x",
    );
    refused(
        &|r| {
            let p = poses[1];
            let skewed = nalgebra::Rotation3::from_matrix_unchecked(p.rotation.matrix() * 1.01);
            r[1].observation = Observation::Pose(Pose::new(p.position, skewed));
        },
        "rotation",
    );
    refused(
        &|r| r[4].observation = Observation::Position(poses[4].position),
        "observation",
    );
    let few = stewart_opt::calibration::MeasurementLimits {
        max_rows: 3,
        ..limits
    };
    let e = Measurements::new(good, &few).unwrap_err().to_string();
    assert!(e.contains("more than 3"), "{e}");
}
