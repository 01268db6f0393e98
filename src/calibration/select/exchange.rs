//! Greedy build-up and DETMAX/Fedorov exchange with rank-6 updates, and the
//! random-restart baseline; see the module doc of `select`.

#[allow(unused_imports)]
use super::*;

/// Options of [`exchange`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SelectOptions {
    /// Number of poses K.
    pub count: usize,
    /// The criterion to maximise.
    pub criterion: Criterion,
    /// Largest number of accepted exchanges.
    pub max_exchanges: usize,
    /// Eigenvalue criteria: candidates evaluated exactly per step.
    pub eigen_screen: usize,
    /// Relaxation: largest number of nonzeros of the cone matrix.
    pub relax_nonzeros: usize,
}

impl Default for SelectOptions {
    fn default() -> Self {
        SelectOptions {
            count: 30,
            criterion: Criterion::D,
            max_exchanges: 1000,
            eigen_screen: 24,
            relax_nonzeros: 3_000_000,
        }
    }
}

impl SelectOptions {
    /// Check `count` against the candidates and the parameters.
    pub fn validate(&self, candidates: usize, parameters: usize) -> Result<(), SelectError> {
        if self.count == 0 || self.count > MAX_COUNT {
            return Err(SelectError::BadOption(format!(
                "`count` must be in 1..={MAX_COUNT} (got {})",
                self.count
            )));
        }
        if parameters == 0 {
            return Err(SelectError::BadOption("no free parameters".into()));
        }
        let needed = parameters.div_ceil(6);
        if self.count < needed {
            return Err(SelectError::CountTooSmall {
                count: self.count,
                parameters,
                needed,
            });
        }
        if self.count > candidates {
            return Err(SelectError::CountTooLarge {
                count: self.count,
                candidates,
            });
        }
        if self.eigen_screen == 0 || self.max_exchanges > 1_000_000 {
            return Err(SelectError::BadOption(
                "eigen_screen must be >= 1 and max_exchanges <= 1000000".into(),
            ));
        }
        Ok(())
    }
}

/// How a selection ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SelectStatus {
    /// No single exchange improves the criterion (a local optimum).
    LocalOptimum,
    /// Stopped at `max_exchanges`.
    MaxExchanges,
    /// The chosen set cannot identify all free parameters.
    RankDeficient,
}

/// A selected pose set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Selection {
    /// Indices into the candidates, ascending.
    pub indices: Vec<usize>,
    /// The chosen criterion's value.
    pub value: f64,
    /// All criteria of the set.
    pub criteria: CriteriaValues,
    /// Accepted exchanges.
    pub exchanges: usize,
    /// How it ended.
    pub status: SelectStatus,
}

/// `M⁻¹` and `log det M` by Cholesky; `None` if `M` is not positive definite.
pub(super) fn inverse_logdet(info: &DMatrix<f64>) -> Option<(DMatrix<f64>, f64)> {
    let ch = info.clone().cholesky()?;
    let ld = 2.0 * ch.l_dirty().diagonal().iter().map(|x| x.ln()).sum::<f64>();
    Some((ch.inverse(), ld))
}

/// The working state of the exchange.
pub(super) struct State<'a> {
    blocks: &'a [DMatrix<f64>],
    /// `H_iᵀ` (m×6, contiguous columns for the dot products).
    ht: &'a [DMatrix<f64>],
    info: DMatrix<f64>,
    inv: DMatrix<f64>,
    logdet: f64,
    /// Smallest eigenpair of `info` (eigenvalue criteria).
    vmin: DVector<f64>,
    criterion: Criterion,
}

impl<'a> State<'a> {
    pub(super) fn new(
        blocks: &'a [DMatrix<f64>],
        ht: &'a [DMatrix<f64>],
        info: DMatrix<f64>,
        criterion: Criterion,
    ) -> Option<Self> {
        let (inv, logdet) = inverse_logdet(&info)?;
        let m = info.nrows();
        let mut s = State {
            blocks,
            ht,
            info,
            inv,
            logdet,
            vmin: DVector::zeros(m),
            criterion,
        };
        s.refresh_eigen();
        Some(s)
    }

    fn refresh_eigen(&mut self) {
        if self.criterion.is_eigen() {
            let e = self.info.clone().symmetric_eigen();
            let k = e.eigenvalues.imin();
            self.vmin = e.eigenvectors.column(k).into_owned();
        }
    }

    /// The merit (the criterion at fixed K, O1 replaced by D) after adding
    /// (`sign = 1`) or removing (`sign = −1`) candidate `i`.
    pub(super) fn merit_after(&self, i: usize, sign: f64) -> f64 {
        let h = &self.blocks[i];
        match self.criterion {
            Criterion::D | Criterion::O1 | Criterion::A => {
                let b = &self.inv * h.transpose(); // m×6
                let c: Matrix6<f64> = Matrix6::from_fn(|r, k| {
                    let v: f64 = h
                        .row(r)
                        .iter()
                        .zip(b.column(k).iter())
                        .map(|(x, y)| x * y)
                        .sum();
                    (if r == k { 1.0 } else { 0.0 }) + sign * v
                });
                let Some(ch) = c.cholesky() else {
                    return f64::NEG_INFINITY;
                };
                if self.criterion == Criterion::A {
                    // tr((M ± HᵀH)⁻¹) = tr M⁻¹ ∓ tr((I ± C)⁻¹ BᵀB)
                    let btb = Matrix6::from_fn(|r, k| b.column(r).dot(&b.column(k)));
                    let x = ch.solve(&btb);
                    -(self.inv.trace() - sign * x.trace())
                } else {
                    let ld = 2.0 * ch.l().diagonal().iter().map(|x| x.ln()).sum::<f64>();
                    self.logdet + ld
                }
            }
            _ => {
                let mut m = self.info.clone();
                m.gemm_tr(sign, h, h, 1.0);
                let c = criteria(&m, 1);
                c.get(self.criterion)
            }
        }
    }

    /// First-order gain of an eigenvalue criterion: `‖H v_min‖²`.
    fn screen(&self, i: usize) -> f64 {
        (&self.blocks[i] * &self.vmin).norm_squared()
    }

    /// The best single swap (member `j` out, outsider `i` in) by the merit,
    /// if it improves on `current`: Fedorov's exchange, used when a DETMAX
    /// excursion stalls. D/O1/A by a rank-12 update: with `G = [H_i; H_j]`,
    /// `Δ = diag(I, −I)`, `K = G M⁻¹ Gᵀ`, `Q = G M⁻² Gᵀ`:
    /// `det M' = det M · det(Δ + K)` and `tr M'⁻¹ = tr M⁻¹ − tr((Δ + K)⁻¹ Q)`.
    /// Eigenvalue criteria: per member, the screened outsiders exactly.
    pub(super) fn best_swap(
        &self,
        set: &[usize],
        in_set: &[bool],
        current: f64,
        screen: usize,
    ) -> Option<(usize, usize, f64)> {
        let n = self.blocks.len();
        let crit = self.criterion;
        let tol = 1e-12 * current.abs().max(1e-300);
        let best = if crit.is_eigen() {
            set.par_iter()
                .filter_map(|&j| {
                    let mut mj = self.info.clone();
                    mj.gemm_tr(-1.0, &self.blocks[j], &self.blocks[j], 1.0);
                    let e = mj.clone().symmetric_eigen();
                    let v = e.eigenvectors.column(e.eigenvalues.imin()).into_owned();
                    let mut scored: Vec<(usize, f64)> = (0..n)
                        .filter(|&i| !in_set[i])
                        .map(|i| (i, (&self.blocks[i] * &v).norm_squared()))
                        .collect();
                    scored.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
                    scored
                        .into_iter()
                        .take(screen)
                        .map(|(i, _)| {
                            let mut m = mj.clone();
                            m.gemm_tr(1.0, &self.blocks[i], &self.blocks[i], 1.0);
                            (j, i, criteria(&m, 1).get(crit))
                        })
                        .max_by(|a, b| a.2.total_cmp(&b.2).then(b.1.cmp(&a.1)))
                })
                .max_by(|a, b| a.2.total_cmp(&b.2).then(b.1.cmp(&a.1)).then(b.0.cmp(&a.0)))
        } else {
            type M12 = nalgebra::SMatrix<f64, 12, 12>;
            let c6 = |a: &DMatrix<f64>, b: &DMatrix<f64>| -> Matrix6<f64> {
                Matrix6::from_fn(|r, k| a.column(r).dot(&b.column(k)))
            };
            let bs: Vec<DMatrix<f64>> = self.ht.par_iter().map(|h| &self.inv * h).collect();
            let want_q = crit == Criterion::A;
            let diag: Vec<(Matrix6<f64>, Matrix6<f64>)> = (0..n)
                .into_par_iter()
                .map(|i| {
                    let q = if want_q {
                        c6(&bs[i], &bs[i])
                    } else {
                        Matrix6::zeros()
                    };
                    (c6(&self.ht[i], &bs[i]), q)
                })
                .collect();
            let trinv = self.inv.trace();
            let (bs, diag) = (&bs, &diag);
            set.par_iter()
                .flat_map_iter(|&j| {
                    let (cjj, qjj) = diag[j];
                    (0..n).filter(move |&i| !in_set[i]).map(move |i| {
                        let (cii, qii) = diag[i];
                        let mut k = M12::zeros();
                        k.fixed_view_mut::<6, 6>(0, 0)
                            .copy_from(&(cii + Matrix6::identity()));
                        let cij = c6(&self.ht[i], &bs[j]);
                        k.fixed_view_mut::<6, 6>(0, 6).copy_from(&cij);
                        k.fixed_view_mut::<6, 6>(6, 0).copy_from(&cij.transpose());
                        k.fixed_view_mut::<6, 6>(6, 6)
                            .copy_from(&(cjj - Matrix6::identity()));
                        let lu = k.lu();
                        let v = if want_q {
                            let mut q = M12::zeros();
                            q.fixed_view_mut::<6, 6>(0, 0).copy_from(&qii);
                            let qij = c6(&bs[i], &bs[j]);
                            q.fixed_view_mut::<6, 6>(0, 6).copy_from(&qij);
                            q.fixed_view_mut::<6, 6>(6, 0).copy_from(&qij.transpose());
                            q.fixed_view_mut::<6, 6>(6, 6).copy_from(&qjj);
                            match lu.solve(&q) {
                                Some(x) if lu.determinant() > 0.0 => -(trinv - x.trace()),
                                _ => f64::NEG_INFINITY,
                            }
                        } else {
                            let d = lu.determinant();
                            if d > 0.0 {
                                self.logdet + d.ln()
                            } else {
                                f64::NEG_INFINITY
                            }
                        };
                        (j, i, v)
                    })
                })
                .filter(|t| !t.2.is_nan())
                .max_by(|a, b| a.2.total_cmp(&b.2).then(b.1.cmp(&a.1)).then(b.0.cmp(&a.0)))
        };
        best.filter(|b| b.2 > current + tol)
    }

    pub(super) fn merit(&self) -> f64 {
        match self.criterion {
            Criterion::D | Criterion::O1 => self.logdet,
            Criterion::A => -self.inv.trace(),
            c => criteria(&self.info, 1).get(c),
        }
    }

    fn apply(&mut self, i: usize, sign: f64) -> bool {
        let h = &self.blocks[i];
        self.info.gemm_tr(sign, h, h, 1.0);
        match inverse_logdet(&self.info) {
            Some((inv, ld)) => {
                self.inv = inv;
                self.logdet = ld;
                self.refresh_eigen();
                true
            }
            None => false,
        }
    }
}

/// The best of `pool` by `f` (largest; ties to the smallest index), in parallel.
pub(super) fn best_of(pool: &[usize], f: impl Fn(usize) -> f64 + Sync) -> Option<(usize, f64)> {
    pool.par_iter()
        .map(|&i| (i, f(i)))
        .filter(|(_, v)| !v.is_nan())
        .reduce_with(|a, b| {
            if b.1 > a.1 || (b.1 == a.1 && b.0 < a.0) {
                b
            } else {
                a
            }
        })
}

/// Greedy build-up of `count` poses by the regularised D criterion.
pub fn greedy(blocks: &[DMatrix<f64>], count: usize) -> Vec<usize> {
    let m = blocks.first().map(|b| b.ncols()).unwrap_or(0);
    let n = blocks.len();
    let info = DMatrix::identity(m, m) * ridge(blocks);
    let ht: Vec<DMatrix<f64>> = blocks.iter().map(|b| b.transpose()).collect();
    let mut in_set = vec![false; n];
    let all: Vec<usize> = (0..n).collect();
    build_up(blocks, &ht, &all, &mut in_set, info, count.min(n))
}

/// The ridge `ε` of the greedy build-up's information `εI + Σ HᵢᵀHᵢ`:
/// 1e-8 of the blocks' mean squared entry, so that the information of
/// fewer poses than parameters can be factored.
pub(super) fn ridge(blocks: &[DMatrix<f64>]) -> f64 {
    let m = blocks.first().map(|b| b.ncols()).unwrap_or(0);
    let tau = blocks.iter().map(|b| b.norm_squared()).sum::<f64>()
        / (blocks.len().max(1) * m.max(1)) as f64;
    1e-8 * tau.max(f64::MIN_POSITIVE)
}

/// Greedy build-up by the regularised D criterion, the one of
/// [`greedy`] and of [`super::augment()`]: from the information `info`
/// (with its [`ridge`], and the poses already in the set), add poses of
/// `pool` not yet `in_set`, each the one that most increases D, until
/// `count` are chosen; when the information cannot be factored or no pose
/// is left that improves it, the first poses of `pool` not in the set fill
/// up. The chosen indices in order (marked in `in_set`).
pub(super) fn build_up(
    blocks: &[DMatrix<f64>],
    ht: &[DMatrix<f64>],
    pool: &[usize],
    in_set: &mut [bool],
    mut info: DMatrix<f64>,
    count: usize,
) -> Vec<usize> {
    let mut chosen = Vec::with_capacity(count);
    while chosen.len() < count {
        let Some(st) = State::new(blocks, ht, info.clone(), Criterion::D) else {
            break;
        };
        let Some((i, _)) = best_of(pool, |i| {
            if in_set[i] {
                f64::NEG_INFINITY
            } else {
                st.merit_after(i, 1.0)
            }
        }) else {
            break;
        };
        if in_set[i] {
            break;
        }
        in_set[i] = true;
        chosen.push(i);
        info.gemm_tr(1.0, &blocks[i], &blocks[i], 1.0);
    }
    // fill up (only if the candidates ran out of distinct improvements)
    for &i in pool {
        if chosen.len() >= count {
            break;
        }
        if !in_set[i] {
            in_set[i] = true;
            chosen.push(i);
        }
    }
    chosen
}

/// DETMAX-style exchange from `start` (K distinct indices), maximising
/// `options.criterion` (module docs).
pub fn exchange_from(
    blocks: &[DMatrix<f64>],
    start: &[usize],
    options: &SelectOptions,
) -> Selection {
    let n = blocks.len();
    let k = start.len();
    let mut set: Vec<usize> = start.to_vec();
    let mut in_set = vec![false; n];
    for &i in &set {
        in_set[i] = true;
    }
    let crit = options.criterion;
    let ht: Vec<DMatrix<f64>> = blocks.iter().map(|b| b.transpose()).collect();
    let finish = |set: &mut Vec<usize>, exchanges, status| {
        set.sort_unstable();
        let c = criteria(&information(blocks, set), set.len());
        let status = if c.rank < blocks.first().map(|b| b.ncols()).unwrap_or(0) {
            SelectStatus::RankDeficient
        } else {
            status
        };
        Selection {
            indices: set.clone(),
            value: c.get(crit),
            criteria: c,
            exchanges,
            status,
        }
    };
    let Some(mut st) = State::new(blocks, &ht, information(blocks, &set), crit) else {
        return finish(&mut set, 0, SelectStatus::RankDeficient);
    };
    let all: Vec<usize> = (0..n).collect();
    let mut exchanges = 0;
    while exchanges < options.max_exchanges {
        let current = st.merit();
        // add the best outsider
        let add = if crit.is_eigen() {
            let mut scored: Vec<(usize, f64)> = all
                .par_iter()
                .filter(|&&i| !in_set[i])
                .map(|&i| (i, st.screen(i)))
                .collect();
            scored.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
            scored.truncate(options.eigen_screen);
            let pool: Vec<usize> = scored.into_iter().map(|(i, _)| i).collect();
            best_of(&pool, |i| st.merit_after(i, 1.0))
        } else {
            best_of(&all, |i| {
                if in_set[i] {
                    f64::NEG_INFINITY
                } else {
                    st.merit_after(i, 1.0)
                }
            })
        };
        let Some((a, _)) = add else { break };
        if in_set[a] {
            break;
        }
        let mut bigger = match State::new(blocks, &ht, st.info.clone(), crit) {
            Some(s) => s,
            None => break,
        };
        if !bigger.apply(a, 1.0) {
            break;
        }
        let mut members = set.clone();
        members.push(a);
        let Some((r, after)) = best_of(&members, |j| bigger.merit_after(j, -1.0)) else {
            break;
        };
        let tol = 1e-12 * current.abs().max(1e-300);
        // not improved: no larger, or not a number
        let improved = after > current + tol;
        let (a, r) = if r == a || !improved {
            // the excursion stalled: try every single swap (Fedorov)
            match st.best_swap(&set, &in_set, current, options.eigen_screen) {
                Some((j, i, _)) => {
                    bigger = match State::new(blocks, &ht, st.info.clone(), crit) {
                        Some(s) => s,
                        None => break,
                    };
                    if !bigger.apply(i, 1.0) {
                        break;
                    }
                    (i, j)
                }
                None => return finish(&mut set, exchanges, SelectStatus::LocalOptimum),
            }
        } else {
            (a, r)
        };
        if !bigger.apply(r, -1.0) {
            break;
        }
        st = bigger;
        in_set[a] = true;
        in_set[r] = false;
        set.push(a);
        set.retain(|&x| x != r);
        exchanges += 1;
    }
    let status = if exchanges >= options.max_exchanges {
        SelectStatus::MaxExchanges
    } else {
        SelectStatus::LocalOptimum
    };
    debug_assert_eq!(set.len(), k);
    finish(&mut set, exchanges, status)
}

/// Greedy build-up then DETMAX exchange (module docs).
pub fn exchange(
    blocks: &[DMatrix<f64>],
    options: &SelectOptions,
) -> Result<Selection, SelectError> {
    let m = blocks.first().map(|b| b.ncols()).unwrap_or(0);
    options.validate(blocks.len(), m)?;
    let start = greedy(blocks, options.count);
    Ok(exchange_from(blocks, &start, options))
}

/// The baseline: exchange from `restarts` random K-sets (seeded), the best kept.
pub fn random_restart_exchange(
    blocks: &[DMatrix<f64>],
    options: &SelectOptions,
    restarts: usize,
    seed: u64,
) -> Result<Selection, SelectError> {
    let m = blocks.first().map(|b| b.ncols()).unwrap_or(0);
    options.validate(blocks.len(), m)?;
    let mut best: Option<Selection> = None;
    for r in 0..restarts.max(1) {
        let start = random_set(blocks.len(), options.count, seed, r as u64);
        let s = exchange_from(blocks, &start, options);
        if best.as_ref().is_none_or(|b| s.value > b.value) {
            best = Some(s);
        }
    }
    Ok(best.expect("at least one restart"))
}

/// A random K-subset of `0..n` (seeded draw `draw`).
pub fn random_set(n: usize, k: usize, seed: u64, draw: u64) -> Vec<usize> {
    let mut rng = draw_rng(seed ^ 0x7a4d_0e5e_7000_0001, draw);
    let mut v = sample(&mut rng, n, k.min(n)).into_vec();
    v.sort_unstable();
    v
}

/// The chosen criterion over `sets` random K-subsets of the candidates
/// (seeded, in parallel): the distribution a selection is compared with.
pub fn random_set_values(
    blocks: &[DMatrix<f64>],
    count: usize,
    criterion: Criterion,
    sets: usize,
    seed: u64,
) -> Vec<f64> {
    (0..sets as u64)
        .into_par_iter()
        .map(|r| {
            let s = random_set(blocks.len(), count, seed, r);
            criteria(&information(blocks, &s), s.len()).get(criterion)
        })
        .collect()
}
