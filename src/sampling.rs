//! Seeded random draws shared by every study that perturbs a model: the
//! accuracy analysis under tolerances (section 4.2) and the simulated
//! calibration campaigns. Every draw has its own reproducible stream, so a
//! result depends on the RNG seed only, not on the order of the draws or on
//! the number of threads.

use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The random number generator of draw `draw`: ChaCha8 seeded with the RNG
/// seed `rng_seed`, stream `draw`.
pub fn draw_rng(rng_seed: u64, draw: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(rng_seed);
    rng.set_stream(draw);
    rng
}

/// Deviations uniform in `[−h_i, h_i]` (exactly zero where `h_i = 0`, and no
/// number drawn for it, so adding a zero tolerance does not shift the
/// stream of the others).
pub fn uniform_deviations(half_widths: &DVector<f64>, rng: &mut impl Rng) -> DVector<f64> {
    half_widths.map(|h| {
        if h > 0.0 {
            rng.random_range(-h..h)
        } else {
            0.0
        }
    })
}

/// A standard normal draw by Box–Muller (`rand_distr` is not a dependency
/// of the crate): two uniform numbers, `u1` in `[MIN_POSITIVE, 1)` (so
/// `ln u1` is finite) and `u2` in `[0, 1)`, one normal
/// `√(−2 ln u1)·cos(2π u2)`. The crate's one Box–Muller: the design's
/// stationarity samples and the study's Gaussian noise both draw here.
pub fn standard_normal(rng: &mut impl Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::MIN_POSITIVE..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_reproducible_and_within_their_half_widths() {
        let h = DVector::from_vec(vec![0.1, 0.0, 2.0, 1e-6]);
        let a = uniform_deviations(&h, &mut draw_rng(7, 3));
        let b = uniform_deviations(&h, &mut draw_rng(7, 3));
        let c = uniform_deviations(&h, &mut draw_rng(7, 4));
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_eq!(a[1], 0.0);
        assert!(a.iter().zip(h.iter()).all(|(x, h)| x.abs() <= *h));
    }

    #[test]
    fn standard_normal_draws_have_mean_zero_and_variance_one() {
        let mut r = draw_rng(3, 0);
        let x: Vec<f64> = (0..20_000).map(|_| standard_normal(&mut r)).collect();
        let n = x.len() as f64;
        let mean = x.iter().sum::<f64>() / n;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
        // 5 standard errors: 5/√n for the mean, 5·√(2/n) for the variance
        assert!(mean.abs() < 5.0 / n.sqrt(), "{mean}");
        assert!((var - 1.0).abs() < 5.0 * (2.0 / n).sqrt(), "{var}");
        assert!(x.iter().all(|v| v.is_finite()));
        let within = x.iter().filter(|v| v.abs() < 1.0).count() as f64 / n;
        assert!((within - 0.6827).abs() < 0.015, "{within}");
    }
}
