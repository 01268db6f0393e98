//! Robust losses for identification, applied by iteratively reweighted
//! least squares per measurement row: each row's standardised residual
//! `q_j` (the RMS over its components of `residual/σ`) gives the weight
//! `ω(q_j/k)` of all its residuals (`k` the loss scale, in σ), so one bad
//! pose is down-weighted as a whole. `ω = ρ'(u²)` of scipy's
//! `least_squares` losses with `ρ(s)` on the squared residual `s = u²`:
//! - `huber`: `ρ(s) = s` for `s ≤ 1`, `2√s − 1` beyond: `ω = min(1, 1/u)`;
//! - `cauchy`: `ρ(s) = ln(1 + s)`: `ω = 1/(1 + u²)`;
//! - `soft-l1`: `ρ(s) = 2(√(1 + s) − 1)`: `ω = 1/√(1 + u²)`.

use serde::Serialize;

/// The loss of the least-squares fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Loss {
    /// Plain least squares.
    #[default]
    Linear,
    /// Huber.
    Huber,
    /// Cauchy (Lorentzian).
    Cauchy,
    /// Smooth L1.
    SoftL1,
}

impl Loss {
    /// The IRLS weight of a row at scaled residual `u = q/k` (`1` at `u = 0`).
    pub fn weight(self, u: f64) -> f64 {
        let u = u.abs();
        match self {
            Loss::Linear => 1.0,
            Loss::Huber => {
                if u <= 1.0 {
                    1.0
                } else {
                    1.0 / u
                }
            }
            Loss::Cauchy => 1.0 / (1.0 + u * u),
            Loss::SoftL1 => 1.0 / (1.0 + u * u).sqrt(),
        }
    }

    /// Name (`linear`, `huber`, `cauchy`, `soft-l1`).
    pub fn name(self) -> &'static str {
        match self {
            Loss::Linear => "linear",
            Loss::Huber => "huber",
            Loss::Cauchy => "cauchy",
            Loss::SoftL1 => "soft-l1",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ω(u) = ρ'(s) at s = u², checked against a central difference of ρ.
    #[test]
    fn weights_are_the_derivatives_of_the_losses() {
        let rho = |l: Loss, s: f64| match l {
            Loss::Linear => s,
            Loss::Huber => {
                if s <= 1.0 {
                    s
                } else {
                    2.0 * s.sqrt() - 1.0
                }
            }
            Loss::Cauchy => (1.0 + s).ln(),
            Loss::SoftL1 => 2.0 * ((1.0 + s).sqrt() - 1.0),
        };
        for l in [Loss::Linear, Loss::Huber, Loss::Cauchy, Loss::SoftL1] {
            for u in [0.3, 0.9, 1.7, 4.0, 25.0] {
                let s = u * u;
                let h = 1e-6 * s;
                let d = (rho(l, s + h) - rho(l, s - h)) / (2.0 * h);
                assert!((d - l.weight(u)).abs() < 1e-6, "{l:?} {u}");
            }
        }
    }
}
