//! Workspace volume of the seed's standard platform (section 2.3.1) by the
//! three methods of `stewart_opt::workspace`, with their error estimates and
//! run times.
//!
//! **Why the seed's method lies several of its own error estimates away.**
//! With the seed's fast boundary search (Fig. 2.6, [`SeedSearch::Fast`]) the
//! volume is about 0.07 in³ (0.14 %) above the exact-line value, some 7
//! times the stated estimate, and the gap does not shrink as `ΔZ`, `ΔR` or
//! `Δγ` are refined (measured: 52.508 at the steps below, 52.502 with `ΔZ`
//! quartered, 52.512 with `ΔR` quartered, 52.507 with `Δγ` quartered). The
//! fast search assumes every slice is star-shaped about the Z axis (one
//! boundary crossing per ray); where a ray crosses the boundary more than
//! once it counts the gap as inside. That bias is independent of the steps,
//! so the step-doubling estimate `|V − V_coarse|/3` cannot see it. The full
//! scan ([`SeedSearch::Full`], every crossing, eq. 2.15) agrees with the
//! exact-line method within its estimate (52.4332 ± 0.0033 at the fine steps,
//! against 52.4255 ± 0.0008 at tolerance 1e-6); the example prints both and
//! each one's distance from a tight exact-line reference in units of its own
//! stated error.
//!
//! ```text
//! cargo run --release --example workspace_volume
//! ```

use std::time::Instant;
use stewart_opt::workspace::montecarlo::{monte_carlo_volume, MonteCarloOptions};
use stewart_opt::workspace::slice::{seed_volume, SeedOptions, SeedSearch};
use stewart_opt::workspace::{volume, OrientationSet, VolumeOptions};
use stewart_opt::Platform;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let p = Platform::standard();
    let set = OrientationSet::identity();

    let t = Instant::now();
    let r = volume(&p, &set, &VolumeOptions::default())?;
    println!(
        "exact-line:  V = {:.6} ± {:.1e}  ({} rays, {} panels, {:.1} ms)",
        r.volume,
        r.volume_error,
        r.rays,
        r.panels,
        t.elapsed().as_secs_f64() * 1e3
    );
    let b = r.boundary_share;
    println!(
        "             z in [{:.4}, {:.4}], boundary bound by: Lmax {:.1}%, base joints {:.1}%, plate joints {:.1}%, Lmin {:.1}%, interference {:.1}%",
        r.z_min,
        r.z_max,
        100.0 * b.leg_max,
        100.0 * b.base_joint,
        100.0 * b.plate_joint,
        100.0 * b.leg_min,
        100.0 * b.interference
    );

    // A tight exact-line reference for the comparisons below.
    let reference = volume(
        &p,
        &set,
        &VolumeOptions {
            tolerance: 1e-6,
            ..Default::default()
        },
    )?;
    println!(
        "reference:   V = {:.6} ± {:.1e}  (exact-line at tolerance 1e-6)",
        reference.volume, reference.volume_error
    );

    for (dz, dr, dg, search) in [
        (0.04, 0.01, 2.0, SeedSearch::Fast),
        (0.02, 0.005, 1.0, SeedSearch::Fast),
        (0.04, 0.01, 2.0, SeedSearch::Full),
    ] {
        let t = Instant::now();
        let s = seed_volume(
            &p,
            &set,
            &SeedOptions {
                dz,
                dr,
                dgamma_deg: dg,
                search,
                r_max: Some(3.5),
                z0: Some(3.9),
                z1: Some(7.6),
            },
        )?;
        let gap = (s.volume - reference.volume).abs() / s.volume_error;
        println!(
            "seed {} (ΔZ={dz}, ΔR={dr}, Δγ={dg}°): V = {:.6} ± {:.1e}  ({} tests, {:.1} ms); {gap:.1} stated errors from the reference{}",
            match search {
                SeedSearch::Fast => "fast",
                SeedSearch::Full => "full",
            },
            s.volume,
            s.volume_error,
            s.evaluations,
            t.elapsed().as_secs_f64() * 1e3,
            match search {
                SeedSearch::Fast => " (the fast search assumes star-shaped slices: a bias the step-doubling estimate cannot see)",
                SeedSearch::Full => "",
            }
        );
    }

    let t = Instant::now();
    let m = monte_carlo_volume(
        &p,
        &set,
        &MonteCarloOptions {
            samples: 2_000_000,
            seed: 1,
        },
    )?;
    println!(
        "Monte Carlo: V = {:.6} ± {:.1e}  ({} samples, {:.1} ms)",
        m.volume,
        m.volume_error,
        m.samples,
        t.elapsed().as_secs_f64() * 1e3
    );
    Ok(())
}
