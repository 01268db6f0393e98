//! An identification's work, counted as the driver does it (issue 20,
//! classes 6 and 7): its memory (the Jacobian of every measurement row
//! and unknown, and the copies the solver and the SVD hold) and its time
//! (variance-component / IRLS passes × Levenberg–Marquardt iterations, each
//! a Jacobian of every row and its normal matrix), both capped before any
//! work with a message naming the fields that multiply, and an estimate
//! priced by a pilot of the same work at start-up.
//!
//! Both caps count a Jacobian of 6 rows a measurement and a column an
//! unknown: the free parameters, the 12 frame unknowns with `--frames`,
//! a target point's 3 (the caller's `columns`).

use super::options::IdentifyOptions;
use crate::calibration::measurements::Measurements;
use crate::estimate::{sum_within, thousands, Count, Estimate, OverCap};
use crate::model::KinematicModel;
use nalgebra::{DMatrix, DVector};

/// Copies of the Jacobian an identification holds at its peak, in 8-byte
/// entries: the pass's Jacobian and its copy with the prior rows, the
/// solver's Jacobian, its transpose for the normal matrix and the step's
/// trial, the SVD's input and its U (measured: the peak resident memory of
/// `identify --model accurate` on 2,000 and 16,000 rows is 60–80 bytes an
/// entry above the process's 10 MB).
pub const JACOBIAN_COPIES: u64 = 10;

/// Largest peak memory of an identification (bytes): rows × 6 × columns ×
/// 8 bytes × [`JACOBIAN_COPIES`] ([`crate::estimate::MAX_MEMORY_BYTES`]):
/// 16,000 rows of the 132-parameter model (1.0 GB) are refused, 10,000
/// (0.6 GB) allowed.
pub const MAX_IDENTIFY_BYTES: u64 = crate::estimate::MAX_MEMORY_BYTES;

/// Largest Jacobian entries × iterations of one pass (the iteration limit
/// holds per pass): each iteration evaluates the Jacobian and forms its
/// normal matrix, about 1 ns an entry on the 2-core machine, so a pass at
/// the cap is about half a minute.
pub const MAX_IDENTIFY_ENTRY_ITERATIONS: u64 = 20_000_000_000;

/// Passes of the variance-component / IRLS loop at most (the driver's
/// limit): the time estimate's high end.
pub const MAX_PASSES: usize = 30;

/// Passes an identification typically takes when the noise is estimated
/// or the loss is robust (3 on the shipped Case 2, up to 6 with the GCV
/// prior on the 132-parameter model).
pub const TYPICAL_PASSES: u64 = 3;

/// Iterations (over all passes) an identification typically takes: the
/// shipped Case 2 takes 21, the 132-parameter model on 2,000 rows 26.
pub const TYPICAL_ITERATIONS: u64 = 30;

/// Damping tries a Levenberg–Marquardt iteration typically makes, each a
/// factorisation and a residual at the trial step (measured: an iteration
/// costs 3 Jacobians on 2,000 rows of the 132-parameter model, 6 on the 28
/// of Case 2, where the damping stalls).
pub const TYPICAL_DAMPING_TRIES: u64 = 2;

/// Units of work besides the iterations, in row-iterations: each pass's
/// Jacobian and leverages (2), the answer's SVD and analysis (4).
const PER_PASS: u64 = 2;
const ANALYSIS: u64 = 4;

/// Refuse an identification whose memory or time is over its cap before
/// any work, naming the fields that multiply (`measurements` rows, `free`
/// columns, `max_iterations`; the command line names them by its flags).
/// Returns the peak memory in bytes.
pub fn check_identify_work(
    rows: usize,
    columns: usize,
    max_iterations: u64,
) -> Result<u64, OverCap> {
    let bytes = sum_within(
        "bytes of peak memory",
        &[&[
            ("measurements", rows as u64),
            ("", 6),
            ("free", columns as u64),
            ("", 8 * JACOBIAN_COPIES),
        ]],
        MAX_IDENTIFY_BYTES,
    )?;
    sum_within(
        "Jacobian entries × iterations of a pass",
        &[&[
            ("measurements", rows as u64),
            ("", 6),
            ("free", columns as u64),
            ("max_iterations", max_iterations),
        ]],
        MAX_IDENTIFY_ENTRY_ITERATIONS,
    )?;
    Ok(bytes)
}

/// Columns of the Jacobian the caps and the estimate count: the `free`
/// parameters, the 12 frame unknowns when [`IdentifyOptions::frames`], and
/// a target point's 3 (counted always: the bound holds for either layout).
pub fn identify_columns(free: usize, options: &IdentifyOptions) -> usize {
    free + if options.frames { 12 } else { 0 } + 3
}

/// An identification's work before it starts: the memory and time caps
/// checked ([`check_identify_work`], over [`identify_columns`]), then the
/// estimate priced by its pilot ([`identify_estimate`]). What a caller
/// runs between reading the data and [`super::identify`].
pub fn plan_identify<M: KinematicModel + Clone>(
    model: &M,
    data: &Measurements,
    free: &[usize],
    scales: &DVector<f64>,
    options: &IdentifyOptions,
) -> Result<Estimate, OverCap> {
    let columns = identify_columns(free.len(), options);
    check_identify_work(data.rows.len(), columns, options.max_iterations)?;
    Ok(identify_estimate(
        model, data, free, scales, options, columns,
    ))
}

/// Measurement rows of the pilot's Jacobian.
const PILOT_ROWS: usize = 32;
/// Rows of the pilot's normal matrix.
const PILOT_NORMAL_ROWS: usize = 4096;

/// The estimate of `identify(model, data, free, options)` with `columns`
/// unknowns, in row-iterations (one row through one iteration: its
/// Jacobian rows and their share of the normal matrix), priced by a pilot
/// of the same work at start-up: the Jacobian of the first rows and its
/// normal matrix `JᵀJ` with every column, as each iteration forms them.
/// At least one iteration and the analysis; typically
/// [`TYPICAL_ITERATIONS`] over [`TYPICAL_PASSES`] passes; at most
/// `max_iterations` in each of [`MAX_PASSES`] passes.
pub fn identify_estimate<M: KinematicModel + Clone>(
    model: &M,
    data: &Measurements,
    free: &[usize],
    scales: &DVector<f64>,
    options: &IdentifyOptions,
    columns: usize,
) -> Estimate {
    let rows = data.rows.len() as u64;
    let it = options.max_iterations.max(1);
    let passes = MAX_PASSES as u64;
    let typical = TYPICAL_ITERATIONS.min(it * passes) + TYPICAL_PASSES * PER_PASS + ANALYSIS;
    let most = passes * (it + PER_PASS) + ANALYSIS;
    let count = Count {
        what: "identify".into(),
        unit: "row-iterations",
        units: rows.saturating_mul(1 + PER_PASS + ANALYSIS),
        typical_units: rows.saturating_mul(typical),
        max_units: rows.saturating_mul(most),
        detail: format!(
            "({} rows × {columns} columns; typically {TYPICAL_ITERATIONS} iterations over {TYPICAL_PASSES} passes, at most {it} iterations in each of {MAX_PASSES} passes)",
            thousands(rows)
        ),
        growth: crate::estimate::Growth::Iterations,
    };
    // The Jacobian of the first rows, timed per row.
    let k = data.rows.len().min(PILOT_ROWS);
    let pilot = Measurements {
        file: data.file.clone(),
        rows: data.rows[..k].to_vec(),
    };
    let t = std::time::Instant::now();
    let j = super::identification_jacobian(
        model,
        &pilot,
        free,
        scales,
        options.residual,
        model.characteristic_length(),
        &options.fk,
    );
    let jacobian = t.elapsed().as_secs_f64() / k.max(1) as f64;
    std::hint::black_box(&j);
    // The normal matrix as each iteration forms it (`Jᵀ·J` with every
    // column), on up to PILOT_NORMAL_ROWS rows: large enough that the
    // matrix leaves the cache as the run's does (a small pilot's would
    // price it 3× too low), timed per measurement row.
    let m = (6 * data.rows.len()).clamp(1, PILOT_NORMAL_ROWS);
    let a = DMatrix::<f64>::from_element(m, columns.max(1), 1.0);
    let t = std::time::Instant::now();
    let n = a.transpose() * &a;
    let normal = t.elapsed().as_secs_f64() * 6.0 / m as f64;
    // The step's factorisation, once an iteration whatever the rows (the
    // cost that dominates few rows of many columns), as a share of a row.
    let t = std::time::Instant::now();
    let chol = (n + DMatrix::<f64>::identity(columns.max(1), columns.max(1))).cholesky();
    let step = t.elapsed().as_secs_f64() / data.rows.len().max(1) as f64;
    std::hint::black_box(&chol);
    // An iteration: the Jacobian, the normal matrix, and for each damping
    // try the step's factorisation and the residual at the trial (a
    // residual costs about a Jacobian: the forward kinematics of every row
    // dominates both).
    let tries = TYPICAL_DAMPING_TRIES as f64;
    count.at_on(
        jacobian * (1.0 + tries) + normal + step * tries,
        identify_threads(data.rows.len(), options),
    )
}

/// Threads an identification of `rows` measurement rows may run on: one
/// below [`super::problem::PARALLEL_ROWS`] rows without frames (the rows'
/// blocks are then evaluated in order, and nothing else of the fit is
/// split), else the machine's ([`crate::estimate::parallelism`]; the
/// frames' registration runs its rows in parallel at any size).
pub fn identify_threads(rows: usize, options: &IdentifyOptions) -> f64 {
    if rows < super::problem::PARALLEL_ROWS && !options.frames {
        1.0
    } else {
        crate::estimate::parallelism()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plan_counts_the_frame_and_target_columns_and_refuses_before_the_pilot() {
        let platform =
            crate::Platform::from_file(std::path::Path::new("problems/fau.toml")).unwrap();
        let model = crate::ConventionalModel::new(&platform);
        let plain = IdentifyOptions::default();
        let frames = IdentifyOptions {
            frames: true,
            ..Default::default()
        };
        assert_eq!(identify_columns(42, &plain), 45);
        assert_eq!(identify_columns(42, &frames), 57);
        let row = crate::calibration::measurements::Measurement {
            line: 0,
            observation: crate::calibration::Observation::Pose(crate::Pose::identity()),
            readings: nalgebra::Vector6::repeat(1.0),
        };
        let free: Vec<usize> = (0..42).collect();
        let scales = DVector::from_element(42, 1e-3);
        // 28 rows: within the caps, and the estimate is the identify count
        let small = Measurements {
            file: Default::default(),
            rows: vec![row; 28],
        };
        let e = plan_identify(&model, &small, &free, &scales, &plain).unwrap();
        assert!(e.line().contains("28 rows × 45 columns"), "{}", e.line());
        // Over the time cap with this iteration limit: refused, naming it,
        // the same answer as the cap itself on the counted columns.
        let many = Measurements {
            file: Default::default(),
            rows: vec![row; 10_000],
        };
        let slow = IdentifyOptions {
            max_iterations: 10_000,
            frames: true,
            ..Default::default()
        };
        let e = plan_identify(&model, &many, &free, &scales, &slow).unwrap_err();
        let direct = check_identify_work(10_000, 57, 10_000).unwrap_err();
        assert_eq!(e.message, direct.message);
        assert!(e.message.contains("`free` 57"), "{}", e.message);
    }

    #[test]
    fn a_small_fit_without_frames_is_priced_on_one_thread_and_its_bracket_holds() {
        use crate::calibration::measurements::MeasurementLimits;
        let platform =
            crate::Platform::from_file(std::path::Path::new("problems/fau.toml")).unwrap();
        let model = crate::ConventionalModel::new(&platform);
        let data = Measurements::from_file(
            std::path::Path::new("problems/calibration_case2/measurements.csv"),
            &MeasurementLimits::default(),
        )
        .unwrap();
        assert_eq!(data.rows.len(), 28);
        let plain = IdentifyOptions::default();
        let frames = IdentifyOptions {
            frames: true,
            ..Default::default()
        };
        let machine = crate::estimate::parallelism();
        // Rows in order below the parallel threshold; the frames'
        // registration and larger campaigns may use every thread.
        assert_eq!(identify_threads(28, &plain), 1.0);
        assert_eq!(
            identify_threads(super::super::problem::PARALLEL_ROWS - 1, &plain),
            1.0
        );
        assert_eq!(
            identify_threads(super::super::problem::PARALLEL_ROWS, &plain),
            machine
        );
        assert_eq!(identify_threads(28, &frames), machine);
        let free: Vec<usize> = (0..42).collect();
        let scales = DVector::from_element(42, 1e-3);
        // The bracket's low end is the pilot's third, not divided by the
        // machine's threads, and the fit's wall time lies in the bracket
        // (a second try against a load spike, as `tests/estimates.rs`).
        let mut outside = Vec::new();
        for _ in 0..2 {
            let e = plan_identify(&model, &data, &free, &scales, &plain).unwrap();
            assert!(e.seconds > 0.0, "{e:?}");
            assert!(
                (e.low_seconds - e.seconds / 3.0).abs() <= 1e-12 * e.seconds,
                "{e:?}"
            );
            let t = std::time::Instant::now();
            let r = super::super::identify(&model, &data, &free, &plain).unwrap();
            let wall = t.elapsed().as_secs_f64();
            assert!(r.status.is_success(), "{:?}", r.status);
            if e.low_seconds <= wall && wall <= e.high_seconds {
                outside.clear();
                break;
            }
            outside.push(format!(
                "{wall} s outside [{}, {}]",
                e.low_seconds, e.high_seconds
            ));
        }
        assert!(outside.is_empty(), "{outside:?}");
    }

    #[test]
    fn memory_and_time_caps_name_the_fields_that_multiply() {
        // Case 2 and 10,000 rows of the 132-parameter model pass.
        assert!(check_identify_work(28, 45, 50).is_ok());
        let b = check_identify_work(10_000, 135, 50).unwrap();
        assert_eq!(b, 10_000 * 6 * 135 * 8 * JACOBIAN_COPIES);
        // 16,000 rows of it: over the memory cap, every factor named.
        let e = check_identify_work(16_000, 135, 50).unwrap_err();
        assert_eq!(e.field, "measurements");
        assert!(
            e.message.contains(
                "`measurements` 16,000 × 6 × `free` 135 × 80 = 1,036,800,000 bytes of peak memory"
            ),
            "{}",
            e.message
        );
        // Within memory, over time by the iteration limit.
        let e = check_identify_work(5_000, 135, 10_000).unwrap_err();
        assert!(
            e.message.contains("× `max_iterations` 10,000"),
            "{}",
            e.message
        );
    }
}
