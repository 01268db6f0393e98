//! A program that identifies from measurements it holds in memory (a
//! `Vec<Measurement>` from its own tracker, here simulated), validated by
//! the same checks the CSV reader applies to a file
//! ([`Measurements::new`] with [`MeasurementLimits`]), then reads the result.
//!
//! ```text
//! cargo run --release --example identify_in_memory
//! ```

use std::path::Path;
use stewart_opt::calibration::measurements::{Measurement, Observation};
use stewart_opt::calibration::simulate::{perturbed_parameters, spread_poses};
use stewart_opt::calibration::{
    identify, scales, Identification, IdentifyOptions, MeasurementLimits, Measurements,
};
use stewart_opt::tolerance::Tolerances;
use stewart_opt::units::Unit;
use stewart_opt::{ConventionalModel, KinematicModel, Platform, Pose};

/// The measurements of `truth` at `poses` as a program would hold them:
/// the measured pose and the six readings of each row.
pub fn rows(truth: &ConventionalModel, poses: &[Pose]) -> Vec<Measurement> {
    poses
        .iter()
        .map(|p| Measurement {
            line: 0,
            observation: Observation::Pose(*p),
            readings: truth.readings(p).expect("a reachable pose"),
        })
        .collect()
}

/// Limits of plausible data for `platform`: readings within half a stroke
/// beyond the leg limits, coordinates within 100 platform sizes.
pub fn limits(platform: &Platform) -> MeasurementLimits {
    let l = platform.limits();
    let span = l.l_max - l.l_min;
    MeasurementLimits {
        readings: Some((l.l_min - 0.5 * span, l.l_max + 0.5 * span)),
        max_coordinate: 100.0 * (l.l_max + platform.plate_radius()),
        ..Default::default()
    }
}

/// Validate `data` and identify every conventional parameter from the
/// nominal model of `platform`.
pub fn run(
    platform: &Platform,
    data: Vec<Measurement>,
) -> Result<Identification<ConventionalModel>, Box<dyn std::error::Error>> {
    let data = Measurements::new(data, &limits(platform))?;
    let nominal = ConventionalModel::new(platform);
    let free: Vec<usize> = (0..nominal.parameter_count()).collect();
    Ok(identify(
        &nominal,
        &data,
        &free,
        &IdentifyOptions::default(),
    )?)
}

/// The FAU platform with its "actual" parameters drawn within the seed's
/// tolerances (seed `seed`), and `n` measurement poses.
pub fn simulated(
    n: usize,
    seed: u64,
) -> Result<(Platform, ConventionalModel, Vec<Pose>), Box<dyn std::error::Error>> {
    let platform =
        Platform::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/fau.toml"))?;
    let nominal = ConventionalModel::new(&platform);
    let s = scales::from_tolerances(&nominal, &Tolerances::dissertation(Unit::Ft));
    let truth = nominal.with_parameters(&perturbed_parameters(&nominal.parameters(), &s, seed))?;
    Ok((
        platform,
        truth,
        spread_poses(n, 5.8, 1.2, 0.7, 12.0, seed + 1),
    ))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (platform, truth, poses) = simulated(12, 1)?;
    let id = run(&platform, rows(&truth, &poses))?;
    let error = (id.model.parameters() - truth.parameters()).amax();
    println!(
        "{}: {} iterations, rank {} of {}, residual rms {:.3e} → {:.3e}, largest parameter error {error:.3e}",
        id.status.name(),
        id.iterations,
        id.rank,
        id.names.len(),
        id.residual_rms_before,
        id.residual_rms_after
    );
    // a bad row is refused with its field and row, as in a file
    let mut bad = rows(&truth, &poses);
    bad[3].readings[4] = f64::NAN;
    match run(&platform, bad) {
        Err(e) => println!("refused: {e}"),
        Ok(_) => return Err("a NaN reading was accepted".into()),
    }
    Ok(())
}
