//! Noise-aware observability (issue 17): what a pose set will determine at
//! a given measurement noise, per parameter, per direction and per pose.
//!
//! [`super::observability`] answers "which parameter combinations can the
//! data tell apart at all" (numerical rank); this module answers "how well,
//! at this noise" — the question an engineer planning a measurement
//! campaign asks.
//!
//! **Whitening.** The rows of the scaled identification Jacobian `J·S`
//! (eq. 5.12, columns times the parameter scales `s`, unknowns `z = u/s`)
//! come six a pose, `(δp, L·δr)` ([`super::identify`]). With per-channel
//! 1σ noise ([`NoiseModel`](super::noise::NoiseModel)) the covariance of one pose's rows is
//!
//! `Σ_j = diag(σ_p², σ_p², σ_p², (Lσ_r)², (Lσ_r)², (Lσ_r)²) + σ_d²·G_j·G_jᵀ`
//!
//! where `G_j = ∂F_j/∂d` is the sensitivity of the pose residual to the six
//! leg readings (exactly the offset columns of the Jacobian, since actual
//! length = reading + offset, Table C.1). With `Σ_j = C_jC_jᵀ` (Cholesky)
//! the whitened Jacobian is `J̃ = diag(C_j⁻¹)·J·S`, so `J̃ᵀJ̃ = SᵀJᵀWJS`
//! with `W = Σ⁻¹` and the weighted least-squares estimate of `z` has
//! covariance `(J̃ᵀJ̃)⁺` (the Gauss–Markov bound; the fit of
//! [`super::identify`] attains it when its rows are weighted by `1/σ`).
//!
//! **Expected standard error** of parameter `c`:
//! `σ(u_c) = s_c·√((J̃ᵀJ̃)⁺_cc)` — the issue's `σ·√diag((JᵀWJ)⁺)` — with the
//! pseudo-inverse truncated at the numerical rank. A parameter with a
//! component in the numerical null space has no standard error (`None`):
//! the data do not determine it at any noise. Its *ratio* `σ(u_c)/s_c` is
//! the error in units of its scale (tolerance or default scale).
//!
//! **Effective rank.** Along the right singular vector `v_i` of `J̃`
//! (a unit direction in scaled units) the estimate has standard error
//! `1/σ̃_i`. The direction is *resolvable* when that is below
//! [`PrecisionOptions::resolvable_error`] scale units (default 1: the
//! fit knows it better than the tolerance does), i.e. `σ̃_i > 1/that`, the
//! *noise floor* of the whitened spectrum. The effective rank is the
//! number of resolvable directions; the numerical rank counts
//! `σ̃_i > rank_tolerance·σ̃_1`.
//!
//! **Recommended base set.** The first `effective_rank` columns of the
//! column-pivoted QR of `J̃` (faer): the parameters best determined at this
//! noise, independent of each other. Identifying these and holding the
//! rest at their nominal values avoids fitting noise into the weak
//! directions (tested on simulated noisy data in `tests/precision.rs`).
//!
//! **Per pose** (on the base set's columns `B`, `M_B = J̃_BᵀJ̃_B`): the
//! leverage `h_j = tr(A_j M_B⁻¹ A_jᵀ)` of pose `j`'s rows `A_j`
//! (`0 ≤ h_j ≤ 6`, `Σ h_j = |B|`), and the loss of the D criterion
//! (`log det M_B`, the select-poses default) if the pose is dropped,
//! `−ln det(I₆ − A_j M_B⁻¹ A_jᵀ)` (matrix determinant lemma); infinite when
//! the set without it no longer determines the base set (the pose is
//! essential). A pose whose loss is below
//! [`PrecisionOptions::redundant_fraction`] of the mean loss is named
//! redundant.

use super::observability::{canonical_basis, pivot_order, svd};
pub use super::whitening::{pose_covariance, whiten};
use super::CalibrationError;
use nalgebra::{DMatrix, Matrix6};
use serde::Serialize;

/// Settings of [`precision`] (plain data with [`Default`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrecisionOptions {
    /// Relative numerical rank threshold on the whitened spectrum.
    pub rank_tolerance: f64,
    /// A direction is resolvable when its expected standard error is below
    /// this many scale units (the noise floor is `1/resolvable_error`).
    pub resolvable_error: f64,
    /// Coefficients listed by name per weak combination.
    pub top: usize,
    /// A pose is redundant when its criterion loss is below this fraction
    /// of the mean loss.
    pub redundant_fraction: f64,
}

impl Default for PrecisionOptions {
    fn default() -> Self {
        PrecisionOptions {
            rank_tolerance: 1e-9,
            resolvable_error: 1.0,
            top: 5,
            redundant_fraction: 0.1,
        }
    }
}

impl PrecisionOptions {
    /// Check the settings.
    pub fn validate(&self) -> Result<(), CalibrationError> {
        let bad = |m: String| Err(CalibrationError::BadInput(m));
        if !(self.rank_tolerance > 0.0 && self.rank_tolerance < 1.0) {
            return bad(format!(
                "rank tolerance must be in (0, 1), got {}",
                self.rank_tolerance
            ));
        }
        if !(self.resolvable_error.is_finite() && self.resolvable_error > 0.0) {
            return bad(format!(
                "resolvable error must be positive, got {}",
                self.resolvable_error
            ));
        }
        if self.top == 0 || self.top > 100 {
            return bad(format!("top must be in 1..=100, got {}", self.top));
        }
        if !(0.0..1.0).contains(&self.redundant_fraction) {
            return bad(format!(
                "redundant fraction must be in [0, 1), got {}",
                self.redundant_fraction
            ));
        }
        Ok(())
    }
}

/// How well one parameter is determined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ParameterStatus {
    /// Expected standard error below `resolvable_error` scale units.
    Determined,
    /// Determined in principle, but its standard error exceeds its scale.
    Poor,
    /// In the numerical null space: not determined at any noise.
    Undetermined,
}

impl ParameterStatus {
    /// `determined`, `poor`, `undetermined`.
    pub fn name(self) -> &'static str {
        match self {
            ParameterStatus::Determined => "determined",
            ParameterStatus::Poor => "poor",
            ParameterStatus::Undetermined => "undetermined",
        }
    }
}

/// One weak combination of parameters (scaled units), summarised: its
/// largest coefficients by name, the rest counted.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WeakCombination {
    /// Expected standard error along it (scale units); `None` when it is in
    /// the null space (unidentifiable).
    pub std_error: Option<f64>,
    /// The largest coefficients, largest first (at most
    /// [`PrecisionOptions::top`]).
    pub top: Vec<(String, f64)>,
    /// How many more nonzero coefficients it has.
    pub rest_count: usize,
    /// The largest magnitude among those.
    pub rest_max: f64,
    /// The Euclidean norm of those (relative to the whole vector's norm).
    pub rest_share: f64,
}

impl WeakCombination {
    /// `0.71·b3z − 0.52·p2z + … (+ 7 more, each ≤ 0.031)`.
    pub fn text(&self) -> String {
        let mut s = String::new();
        for (k, (n, v)) in self.top.iter().enumerate() {
            if k == 0 {
                if *v < 0.0 {
                    s.push('−');
                }
            } else {
                s.push_str(if *v < 0.0 { " − " } else { " + " });
            }
            s.push_str(&format!("{:.3}·{n}", v.abs()));
        }
        if self.rest_count > 0 {
            s.push_str(&format!(
                " (+ {} more, each ≤ {:.3})",
                self.rest_count, self.rest_max
            ));
        }
        s
    }
}

/// One pose's contribution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PoseContribution {
    /// Pose number, 1-based, in file order.
    pub row: usize,
    /// Leverage `tr(A_j M_B⁻¹ A_jᵀ)` (0 to 6).
    pub leverage: f64,
    /// Loss of `log det M_B` if the pose is dropped; `None`: infinite (the
    /// pose is essential).
    pub criterion_loss: Option<f64>,
    /// Rank by loss (1 = the most informative pose).
    pub rank: usize,
    /// Named redundant (loss below the fraction of the mean).
    pub redundant: bool,
}

/// The result of [`precision`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Precision {
    /// Parameter names, in column order.
    pub names: Vec<String>,
    /// Number of poses.
    pub poses: usize,
    /// Singular values of the whitened Jacobian `J̃`, descending (`m` of
    /// them; 0 at or below the numerical threshold).
    pub whitened_singular_values: Vec<f64>,
    /// The noise floor `1/resolvable_error` of the whitened spectrum.
    pub noise_floor: f64,
    /// The numerical threshold `rank_tolerance·σ̃_1`.
    pub threshold: f64,
    /// Numerical rank of `J̃`.
    pub rank: usize,
    /// Number of directions resolvable above the noise floor.
    pub effective_rank: usize,
    /// Expected standard error of each parameter (model units: length
    /// unit, radians); `None` when undetermined.
    pub expected_std_errors: Vec<Option<f64>>,
    /// The same in scale units (`σ(u_c)/s_c`).
    pub ratios: Vec<Option<f64>>,
    /// Status of each parameter.
    pub status: Vec<ParameterStatus>,
    /// Poorly identifiable combinations (resolvable numerically, not above
    /// the noise floor), worst first.
    pub poor_combinations: Vec<WeakCombination>,
    /// Unidentifiable combinations (canonical null-space basis).
    pub null_combinations: Vec<WeakCombination>,
    /// The recommended base set (columns, ascending): `effective_rank`
    /// columns by column-pivoted QR of `J̃`.
    pub base_columns: Vec<usize>,
    /// Expected standard errors (model units) when only the base set is
    /// identified and the rest held; `None` outside it.
    pub base_std_errors: Vec<Option<f64>>,
    /// `log det M_B` of the base set (`None` if the base set is empty).
    pub criterion: Option<f64>,
    /// One entry per pose, in file order.
    pub pose_contributions: Vec<PoseContribution>,
    /// Poses (1-based) where the poorly identifiable directions show most
    /// (largest `Σ_i ‖A_j v_i‖²` over them), best first: where more
    /// measurements would help those directions.
    pub weak_direction_poses: Vec<usize>,
    /// [`PrecisionOptions::redundant_fraction`] used.
    pub redundant_fraction: f64,
    /// [`PrecisionOptions::resolvable_error`] used.
    pub resolvable_error: f64,
}

impl Precision {
    /// Names of the base set.
    pub fn base_set(&self) -> Vec<String> {
        self.base_columns
            .iter()
            .map(|&c| self.names[c].clone())
            .collect()
    }

    /// Names of the parameters outside the base set (to hold).
    pub fn held(&self) -> Vec<String> {
        (0..self.names.len())
            .filter(|c| !self.base_columns.contains(c))
            .map(|c| self.names[c].clone())
            .collect()
    }

    /// Number of parameters with each status: (determined, poor, undetermined).
    pub fn counts(&self) -> (usize, usize, usize) {
        let n = |s| self.status.iter().filter(|&&x| x == s).count();
        (
            n(ParameterStatus::Determined),
            n(ParameterStatus::Poor),
            n(ParameterStatus::Undetermined),
        )
    }

    /// Poses named redundant (1-based).
    pub fn redundant(&self) -> Vec<usize> {
        self.pose_contributions
            .iter()
            .filter(|p| p.redundant)
            .map(|p| p.row)
            .collect()
    }

    /// The recommendation in words when `gauge` of the unknowns'
    /// directions are a gauge freedom (the measurement frames of `observe
    /// --frames`: rigid motions of the joints that the tracker and target
    /// frames compensate, which no measurement sees, issue 16). Counting
    /// parameters "determined" is then misleading (every joint and frame
    /// parameter is in the null space, so "6 of 54" were determined): it
    /// counts the identifiable directions (`rank` of `m − gauge`, and those
    /// above the noise floor) and, with the gauge held by the recommended
    /// set, the parameters determined to better than their scale
    /// (`base_std_errors[c] < scales[c]`). `scales` are the unknowns' scales.
    pub fn gauge_recommendation(
        &self,
        gauge: usize,
        scales: &[f64],
        noise: &str,
        add_hint: &str,
    ) -> String {
        let m = self.names.len();
        let identifiable = m.saturating_sub(gauge);
        let base = self.base_columns.len();
        let good = self
            .base_columns
            .iter()
            .filter(|&&c| matches!((self.base_std_errors[c], scales.get(c)), (Some(b), Some(&s)) if b < s))
            .count();
        let mut s = format!(
            "With these {} poses and this noise ({noise}), {} of the {identifiable} identifiable directions are determined ({} above the noise floor); the other {gauge} of the {m} unknowns' directions are the gauge of the frames (rigid motions of the base joints against the tracker frame and of the plate joints against the target frame), which no measurement can see: identification with the frames holds {gauge} joint parameters for them itself (leave the free set at its default). ",
            self.poses,
            self.rank.min(identifiable),
            self.effective_rank.min(identifiable),
        );
        let held = self.held();
        if base == identifiable && self.effective_rank >= identifiable {
            s.push_str(&format!(
                "With the gauge held ({}), {good} of the {base} identified parameters are determined to better than their scale.",
                held.join(", ")
            ));
        } else {
            s.push_str(&format!(
                "Identify the {base} parameters of the recommended set ({good} of them then to better than their scale), holding {} at their nominal values, or add poses: {add_hint}.",
                held.join(", ")
            ));
        }
        s
    }

    /// The recommendation in words (issue 17, item 4). `noise` describes
    /// the noise model, `add_hint` the command that adds poses.
    pub fn recommendation(&self, noise: &str, add_hint: &str) -> String {
        let m = self.names.len();
        let (d, p, u) = self.counts();
        let list = |v: &[String]| -> String {
            if v.len() <= 10 {
                v.join(", ")
            } else {
                format!("{} and {} more", v[..10].join(", "), v.len() - 10)
            }
        };
        let mut s = format!(
            "With these {} poses and this noise ({noise}), {d} of {m} parameters are determined to better than their scale (tolerance)",
            self.poses
        );
        if p + u == 0 {
            let worst = self
                .ratios
                .iter()
                .enumerate()
                .filter_map(|(c, r)| r.map(|r| (c, r)))
                .max_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((c, r)) = worst {
                s.push_str(&format!(
                    " (the worst, {}, to {:.2} of its scale): identify all of them.",
                    self.names[c], r
                ));
            } else {
                s.push('.');
            }
        } else {
            s.push_str(&format!(
                "; {p} poorly (standard error above the scale) and {u} not at all. "
            ));
            let held = self.held();
            let good = self
                .base_columns
                .iter()
                .filter(|&&c| {
                    matches!((self.base_std_errors[c], self.expected_std_errors[c], self.ratios[c]),
                        (Some(b), Some(e), Some(r)) if e > 0.0 && b / e * r < self.resolvable_error)
                })
                .count();
            s.push_str(&format!(
                "Identify the {} parameters of the recommended set ({good} of them then to better than their scale) and hold {} at their nominal values",
                self.base_columns.len(),
                list(&held)
            ));
            if !self.weak_direction_poses.is_empty() && p > 0 {
                let near: Vec<String> = self
                    .weak_direction_poses
                    .iter()
                    .map(|r| format!("#{r}"))
                    .collect();
                s.push_str(&format!(
                    ", or add poses (near poses {}, where the weak directions show most): {add_hint}.",
                    near.join(", ")
                ));
            } else {
                s.push_str(&format!(", or add poses: {add_hint}."));
            }
        }
        let red = self.redundant();
        if !red.is_empty() {
            let r: Vec<String> = red.iter().map(|r| format!("#{r}")).collect();
            s.push_str(&format!(
                " Redundant poses (each adds less than {:.0} % of the mean information): {}.",
                100.0 * self.redundant_fraction,
                list(&r)
            ));
        }
        s
    }
}

/// Summarise a coefficient vector: the `top` largest by magnitude (ties to
/// the lower column), the rest counted; entries below 1e-9 of the largest
/// are zero.
fn summarise(v: &[f64], names: &[String], top: usize, std_error: Option<f64>) -> WeakCombination {
    let vmax = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let norm = v
        .iter()
        .map(|x| x * x)
        .sum::<f64>()
        .sqrt()
        .max(f64::MIN_POSITIVE);
    let mut idx: Vec<usize> = (0..v.len()).filter(|&i| v[i].abs() > 1e-9 * vmax).collect();
    // magnitude quantised to 1e-9 so round-off cannot swap near-equal entries
    idx.sort_by_key(|&i| {
        (
            std::cmp::Reverse((v[i].abs() / vmax * 1e9).round() as u64),
            i,
        )
    });
    let rest: Vec<usize> = idx.iter().skip(top).copied().collect();
    WeakCombination {
        std_error,
        top: idx
            .iter()
            .take(top)
            .map(|&i| (names[i].clone(), v[i]))
            .collect(),
        rest_count: rest.len(),
        rest_max: rest.iter().fold(0.0f64, |a, &i| a.max(v[i].abs())),
        rest_share: rest.iter().map(|&i| v[i] * v[i]).sum::<f64>().sqrt() / norm,
    }
}

/// Analyse the whitened, scaled Jacobian `jw` ([`whiten`] of `J·S`; 6 rows
/// a pose, columns named by `names`, parameter scales `scales` in model
/// units) (module docs).
pub fn precision(
    jw: &DMatrix<f64>,
    names: &[String],
    scales: &[f64],
    options: &PrecisionOptions,
) -> Result<Precision, CalibrationError> {
    options.validate()?;
    let (n, m) = (jw.nrows(), jw.ncols());
    if names.len() != m || scales.len() != m {
        return Err(CalibrationError::BadInput(format!(
            "{} names and {} scales for {m} columns",
            names.len(),
            scales.len()
        )));
    }
    if n % 6 != 0 {
        return Err(CalibrationError::BadInput(format!(
            "the Jacobian has {n} rows, not six a pose"
        )));
    }
    let poses = n / 6;
    let (mut sv, v) = svd(jw)?;
    sv.resize(m, 0.0);
    let threshold = options.rank_tolerance * sv[0];
    let rank = sv.iter().filter(|&&s| s > threshold).count();
    for s in sv.iter_mut().skip(rank) {
        *s = 0.0;
    }
    let floor = 1.0 / options.resolvable_error;
    let effective_rank = sv.iter().filter(|&&s| s > floor.max(threshold)).count();
    // Parameter variances (scaled) from the truncated pseudo-inverse; the
    // null-space leverage decides "undetermined".
    let mut ratios = Vec::with_capacity(m);
    let mut status = Vec::with_capacity(m);
    for c in 0..m {
        let null: f64 = (rank..m).map(|i| v[(c, i)] * v[(c, i)]).sum();
        if null > 1e-8 {
            ratios.push(None);
            status.push(ParameterStatus::Undetermined);
        } else {
            let var: f64 = (0..rank).map(|i| (v[(c, i)] / sv[i]).powi(2)).sum();
            let r = var.sqrt();
            ratios.push(Some(r));
            status.push(if r < options.resolvable_error {
                ParameterStatus::Determined
            } else {
                ParameterStatus::Poor
            });
        }
    }
    let expected_std_errors: Vec<Option<f64>> = ratios
        .iter()
        .zip(scales)
        .map(|(r, s)| r.map(|r| r * s))
        .collect();
    // Weak combinations: poorly identifiable (worst first), then the null
    // space in canonical form.
    let poor_combinations: Vec<WeakCombination> = (effective_rank..rank)
        .rev()
        .map(|i| {
            let mut col: Vec<f64> = (0..m).map(|r| v[(r, i)]).collect();
            // sign: the largest entry (lowest column on a tie) positive
            let k = (0..m).fold(0, |b, r| {
                if col[r].abs() > col[b].abs() * (1.0 + 1e-9) {
                    r
                } else {
                    b
                }
            });
            if col[k] < 0.0 {
                col.iter_mut().for_each(|x| *x = -*x);
            }
            summarise(&col, names, options.top, Some(1.0 / sv[i]))
        })
        .collect();
    let k = m - rank;
    let basis = DMatrix::from_fn(k, m, |i, r| v[(r, rank + i)]);
    let null_combinations: Vec<WeakCombination> = canonical_basis(&basis)
        .iter()
        .map(|vec| summarise(vec, names, options.top, None))
        .collect();
    // Base set at the effective rank.
    let mut base_columns: Vec<usize> = pivot_order(jw).into_iter().take(effective_rank).collect();
    base_columns.sort_unstable();
    let r = base_columns.len();
    let jb = DMatrix::from_fn(n, r, |row, c| jw[(row, base_columns[c])]);
    let mut base_std_errors = vec![None; m];
    let mut pose_contributions: Vec<PoseContribution> = (0..poses)
        .map(|p| PoseContribution {
            row: p + 1,
            leverage: 0.0,
            criterion_loss: Some(0.0),
            rank: 0,
            redundant: false,
        })
        .collect();
    let mut criterion = None;
    if r > 0 {
        let mb = jb.transpose() * &jb;
        if let Some(ch) = mb.clone().cholesky() {
            let inv = ch.inverse();
            criterion = Some(2.0 * ch.l_dirty().diagonal().iter().map(|x| x.ln()).sum::<f64>());
            for (c, &col) in base_columns.iter().enumerate() {
                base_std_errors[col] = Some(inv[(c, c)].max(0.0).sqrt() * scales[col]);
            }
            for (p, pc) in pose_contributions.iter_mut().enumerate() {
                let a = jb.rows(6 * p, 6);
                let h: Matrix6<f64> =
                    Matrix6::from_iterator((a * &inv * a.transpose()).iter().copied());
                pc.leverage = h.trace().clamp(0.0, 6.0);
                let rest = Matrix6::identity() - h;
                // det(I − H) by Cholesky; not positive definite: essential
                pc.criterion_loss = rest.cholesky().and_then(|c| {
                    let ld = 2.0 * c.l_dirty().diagonal().iter().map(|x| x.ln()).sum::<f64>();
                    let loss = -ld;
                    (loss.is_finite() && loss < 700.0).then_some(loss.max(0.0))
                });
            }
        }
    }
    // Ranking by loss (infinite first), ties by row.
    let key = |p: &PoseContribution| p.criterion_loss.unwrap_or(f64::INFINITY);
    let mut order: Vec<usize> = (0..poses).collect();
    order.sort_by(|&a, &b| {
        key(&pose_contributions[b])
            .total_cmp(&key(&pose_contributions[a]))
            .then(a.cmp(&b))
    });
    for (k, &p) in order.iter().enumerate() {
        pose_contributions[p].rank = k + 1;
    }
    let finite: Vec<f64> = pose_contributions
        .iter()
        .filter_map(|p| p.criterion_loss)
        .collect();
    if r > 0 && !finite.is_empty() {
        let mean = finite.iter().sum::<f64>() / finite.len() as f64;
        for p in pose_contributions.iter_mut() {
            p.redundant = p
                .criterion_loss
                .is_some_and(|l| l < options.redundant_fraction * mean);
        }
    }
    // Where the poorly identifiable directions show most.
    let mut weak_direction_poses = Vec::new();
    if effective_rank < rank {
        let mut score: Vec<(usize, f64)> = (0..poses)
            .map(|p| {
                let a = jw.rows(6 * p, 6);
                let s: f64 = (effective_rank..rank)
                    .map(|i| (a * v.column(i)).norm_squared())
                    .sum();
                (p + 1, s)
            })
            .collect();
        score.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        weak_direction_poses = score.into_iter().take(3).map(|(p, _)| p).collect();
    }
    Ok(Precision {
        names: names.to_vec(),
        poses,
        whitened_singular_values: sv,
        noise_floor: floor,
        threshold,
        rank,
        effective_rank,
        expected_std_errors,
        ratios,
        status,
        poor_combinations,
        null_combinations,
        base_columns,
        base_std_errors,
        criterion,
        pose_contributions,
        weak_direction_poses,
        redundant_fraction: options.redundant_fraction,
        resolvable_error: options.resolvable_error,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::noise::NoiseModel;
    use rand::{Rng, SeedableRng};

    fn names(m: usize) -> Vec<String> {
        (0..m).map(|i| format!("p{i}")).collect()
    }

    #[test]
    fn standard_errors_are_the_diagonal_of_the_inverse_information() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let (poses, m) = (5, 7);
        let j = DMatrix::from_fn(6 * poses, m, |_, _| rng.random_range(-1.0..1.0));
        let scales: Vec<f64> = (0..m).map(|c| 0.1 * (c + 1) as f64).collect();
        let noise = NoiseModel {
            position: Some(0.01),
            rotation: Some(0.002),
            reading: None,
        };
        let jw = whiten(&j, None, &noise, 3.0).unwrap();
        let p = precision(&jw, &names(m), &scales, &Default::default()).unwrap();
        // closed form: W = diag(1/σp², …, 1/(Lσr)², …)
        let w = DMatrix::from_fn(6 * poses, 6 * poses, |r, c| {
            if r != c {
                0.0
            } else if r % 6 < 3 {
                1e4
            } else {
                1.0 / (3.0f64 * 0.002).powi(2)
            }
        });
        let cov = (j.transpose() * w * &j).try_inverse().unwrap();
        for c in 0..m {
            let want = scales[c] * cov[(c, c)].sqrt();
            let got = p.expected_std_errors[c].unwrap();
            assert!((got - want).abs() < 1e-10 * want, "{c}: {got} vs {want}");
        }
        assert_eq!(p.rank, m);
        // leverages add up to the base set's size; the D loss is the
        // difference of log-determinants without the pose
        let sum: f64 = p.pose_contributions.iter().map(|c| c.leverage).sum();
        assert!((sum - p.base_columns.len() as f64).abs() < 1e-9, "{sum}");
        let b = &p.base_columns;
        let ld = |skip: Option<usize>| {
            let rows: Vec<usize> = (0..6 * poses).filter(|r| Some(r / 6) != skip).collect();
            let a = DMatrix::from_fn(rows.len(), b.len(), |r, c| jw[(rows[r], b[c])]);
            (a.transpose() * a).determinant().ln()
        };
        for pc in &p.pose_contributions {
            let want = ld(None) - ld(Some(pc.row - 1));
            let got = pc.criterion_loss.unwrap();
            assert!(
                (got - want).abs() < 1e-8 * want.abs().max(1.0),
                "{got} vs {want}"
            );
        }
    }

    #[test]
    fn reading_noise_enters_through_the_offset_sensitivities() {
        // One pose, G = identity on the position rows: the position rows'
        // variance grows by σd².
        let j = DMatrix::identity(6, 6);
        let mut g = DMatrix::zeros(6, 6);
        for i in 0..3 {
            g[(i, i)] = 1.0;
        }
        let noise = NoiseModel {
            position: Some(0.03),
            rotation: Some(0.01),
            reading: Some(0.04),
        };
        let jw = whiten(&j, Some(&g), &noise, 2.0).unwrap();
        let p = precision(&jw, &names(6), &[1.0; 6], &Default::default()).unwrap();
        assert!((p.expected_std_errors[0].unwrap() - 0.05).abs() < 1e-12);
        assert!((p.expected_std_errors[4].unwrap() - 0.02).abs() < 1e-12);
        assert!(p.pose_contributions[0].criterion_loss.is_none()); // essential
    }

    #[test]
    fn weak_and_null_directions_are_named_and_the_base_set_avoids_them() {
        // Column 3 = column 0 (null), column 4 small (poor at this noise).
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        let poses = 4;
        let mut j = DMatrix::from_fn(6 * poses, 5, |_, _| rng.random_range(-1.0..1.0));
        for r in 0..6 * poses {
            j[(r, 3)] = j[(r, 0)];
            j[(r, 4)] *= 1e-4;
        }
        let noise = NoiseModel {
            position: Some(0.01),
            rotation: Some(0.01),
            reading: None,
        };
        let jw = whiten(&j, None, &noise, 1.0).unwrap();
        let p = precision(&jw, &names(5), &[1.0; 5], &Default::default()).unwrap();
        assert_eq!((p.rank, p.effective_rank), (4, 3));
        assert_eq!(p.whitened_singular_values[4], 0.0);
        assert_eq!(p.status[0], ParameterStatus::Undetermined);
        assert_eq!(p.status[3], ParameterStatus::Undetermined);
        assert_eq!(p.status[4], ParameterStatus::Poor);
        assert_eq!(p.status[1], ParameterStatus::Determined);
        assert_eq!(p.null_combinations.len(), 1);
        assert_eq!(p.null_combinations[0].top.len(), 2);
        assert_eq!(p.poor_combinations.len(), 1);
        assert_eq!(p.poor_combinations[0].top[0].0, "p4");
        assert!(!p.base_columns.contains(&4));
        assert!(!(p.base_columns.contains(&0) && p.base_columns.contains(&3)));
        let text = p.recommendation("σ 0.01", "select-poses --add");
        assert!(text.contains("2 of 5 parameters"), "{text}");
        assert!(text.contains("hold"), "{text}");
    }
}
