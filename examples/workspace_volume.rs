//! Workspace volume of the seed's standard platform (section 2.3.1) by the
//! three methods of `stewart_opt::workspace`, with their error estimates and
//! run times.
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
    println!(
        "             z in [{:.4}, {:.4}], boundary shares {:?}",
        r.z_min, r.z_max, r.boundary_share
    );

    for (dz, dr, dg) in [(0.04, 0.01, 2.0), (0.02, 0.005, 1.0)] {
        let t = Instant::now();
        let s = seed_volume(
            &p,
            &set,
            &SeedOptions {
                dz,
                dr,
                dgamma_deg: dg,
                search: SeedSearch::Fast,
                r_max: Some(3.5),
                z0: Some(3.9),
                z1: Some(7.6),
            },
        )?;
        println!(
            "seed (ΔZ={dz}, ΔR={dr}, Δγ={dg}°): V = {:.6} ± {:.1e}  ({} tests, {:.1} ms)",
            s.volume,
            s.volume_error,
            s.evaluations,
            t.elapsed().as_secs_f64() * 1e3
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
