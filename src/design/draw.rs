//! A design problem's designs as a black box sees them: drawn uniformly
//! inside the variables' bounds, and screened by the joint gap (the random
//! searches and the differential evolution that the SCP is benchmarked
//! and tested against, `benches/design.rs`, `benches/objective`,
//! `tests/design_front.rs`). The optimiser itself starts from
//! [`super::starts`].

use super::problem::DesignProblem;
use crate::platform::Platform;
use crate::workspace::DesignVar;
use rand::Rng;

/// A design drawn uniformly inside the box of `problem`'s variables (file
/// values): one draw `min..=max` a variable, in the variables' order.
pub fn uniform_design(problem: &DesignProblem, rng: &mut impl Rng) -> Vec<f64> {
    problem
        .variables
        .iter()
        .map(|v| rng.random_range(v.min..=v.max))
        .collect()
}

/// The platform of the design `x` (file values of `problem`'s variables
/// applied to its start) when it meets the problem's joint gap (base and
/// plate, [`crate::workspace::Design::joint_gaps`]) and is a valid
/// platform; else `None`.
pub fn gap_feasible_platform(problem: &DesignProblem, x: &[f64]) -> Option<Platform> {
    let vars: Vec<DesignVar> = problem.variables.iter().map(|v| v.var).collect();
    let d = problem.start.with_values(&vars, x);
    if let Some(g) = problem.joint_gap {
        let (a, b) = d.joint_gaps();
        if a < g || b < g {
            return None;
        }
    }
    d.platform().ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn draws_stay_in_the_box_and_the_gap_screens_as_the_design_says() {
        let p = DesignProblem::from_file(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/problems/max_volume.toml"
        )))
        .unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let vars: Vec<DesignVar> = p.variables.iter().map(|v| v.var).collect();
        let mut kept = 0;
        for _ in 0..200 {
            let x = uniform_design(&p, &mut rng);
            assert_eq!(x.len(), p.variables.len());
            for (v, x) in p.variables.iter().zip(&x) {
                assert!(
                    v.min <= *x && *x <= v.max,
                    "{x} outside [{}, {}]",
                    v.min,
                    v.max
                );
            }
            let (a, b) = p.start.with_values(&vars, &x).joint_gaps();
            let meets = p.joint_gap.is_none_or(|g| a >= g && b >= g);
            let screened = gap_feasible_platform(&p, &x);
            // a design below the gap is never kept; one that meets it is
            // kept exactly when it is a valid platform
            assert!(meets || screened.is_none());
            if meets {
                let valid = p.start.with_values(&vars, &x).platform().is_ok();
                assert_eq!(screened.is_some(), valid);
            }
            kept += screened.is_some() as usize;
        }
        // the same seed draws the same designs
        let mut again = ChaCha8Rng::seed_from_u64(7);
        let mut first = ChaCha8Rng::seed_from_u64(7);
        assert_eq!(
            uniform_design(&p, &mut again),
            uniform_design(&p, &mut first)
        );
        assert!(kept > 0, "no draw met the joint gap");
    }
}
