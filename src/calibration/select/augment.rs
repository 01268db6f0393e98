//! Augmenting a pose set that is already measured (issue 17, item 4:
//! `select-poses --add K --poses EXISTING.csv`): choose K candidates to
//! join fixed poses, maximising the criterion of the union.
//!
//! The same machinery as [`exchange`]: a greedy build-up by the
//! regularised D criterion starting from the fixed poses' information
//! matrix, then Fedorov exchanges ([`State::best_swap`]) in which only the
//! added poses may leave. The fixed poses are appended to the candidates'
//! blocks and marked as members that are never offered for removal, so
//! every update formula is the one of the exchange.

#[allow(unused_imports)]
use super::*;

/// The result of [`augment`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Augmentation {
    /// The added candidates (indices into the candidates, ascending),
    /// with the criterion and all criteria of the union.
    pub selection: Selection,
    /// All criteria of the fixed poses alone.
    pub before: CriteriaValues,
}

/// Choose `add` of `candidates` to join the poses whose blocks are `fixed`
/// (the same scaling as the candidates' [`scaled_blocks`]), maximising
/// `options.criterion` of the union (`options.count` is ignored).
pub fn augment(
    candidates: &[DMatrix<f64>],
    fixed: &[DMatrix<f64>],
    add: usize,
    options: &SelectOptions,
) -> Result<Augmentation, SelectError> {
    let n = candidates.len();
    let m = candidates
        .first()
        .or(fixed.first())
        .map(|b| b.ncols())
        .unwrap_or(0);
    if fixed
        .iter()
        .chain(candidates)
        .any(|b| b.ncols() != m || b.nrows() != 6)
    {
        return Err(SelectError::BadOption(
            "every block must be 6 × (free parameters)".into(),
        ));
    }
    // K against the union and the candidates before any work.
    SelectOptions {
        count: add + fixed.len(),
        ..*options
    }
    .validate(n + fixed.len(), m)?;
    if add == 0 || add > n {
        return Err(SelectError::BadOption(format!(
            "the number of poses to add must be in 1..={n} (the candidates), got {add}"
        )));
    }
    let all: Vec<DMatrix<f64>> = candidates.iter().chain(fixed).cloned().collect();
    let ht: Vec<DMatrix<f64>> = all.iter().map(|b| b.transpose()).collect();
    let fixed_idx: Vec<usize> = (n..n + fixed.len()).collect();
    let base = information(&all, &fixed_idx);
    let before = criteria(&base, fixed.len());
    // Greedy build-up (regularised D, as `greedy`).
    let mut in_set = vec![false; all.len()];
    for &i in &fixed_idx {
        in_set[i] = true;
    }
    let pool: Vec<usize> = (0..n).collect();
    let info = &base + DMatrix::identity(m, m) * ridge(&all);
    let mut chosen = build_up(&all, &ht, &pool, &mut in_set, info, add);
    // Exchange: only the added poses may leave.
    let crit = options.criterion;
    let union_info = |set: &[usize]| {
        let mut s = base.clone();
        for &i in set {
            s.gemm_tr(1.0, &all[i], &all[i], 1.0);
        }
        s
    };
    let mut exchanges = 0;
    let mut status = SelectStatus::LocalOptimum;
    while let Some(st) = State::new(&all, &ht, union_info(&chosen), crit) {
        if exchanges >= options.max_exchanges {
            status = SelectStatus::MaxExchanges;
            break;
        }
        let current = st.merit();
        // outsiders are candidates only (the fixed poses are in the set)
        let Some((j, i, _)) = st.best_swap(&chosen, &in_set, current, options.eigen_screen) else {
            break;
        };
        if i >= n || j >= n {
            break;
        }
        in_set[j] = false;
        in_set[i] = true;
        chosen.retain(|&x| x != j);
        chosen.push(i);
        exchanges += 1;
    }
    chosen.sort_unstable();
    let c = criteria(&union_info(&chosen), chosen.len() + fixed.len());
    if c.rank < m {
        status = SelectStatus::RankDeficient;
    }
    Ok(Augmentation {
        selection: Selection {
            indices: chosen,
            value: c.get(crit),
            criteria: c,
            exchanges,
            status,
        },
        before,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blocks(n: usize, m: usize, seed: u64) -> Vec<DMatrix<f64>> {
        let mut rng = draw_rng(seed, 0);
        (0..n)
            .map(|_| DMatrix::from_fn(6, m, |_, _| rng.random_range(-1.0..1.0)))
            .collect()
    }

    #[test]
    fn augmenting_raises_the_criterion_and_beats_random_additions() {
        let m = 12;
        let cands = blocks(80, m, 1);
        // fixed: three poses that see only half the parameters well
        let mut fixed = blocks(3, m, 2);
        for b in fixed.iter_mut() {
            for c in m / 2..m {
                for r in 0..6 {
                    b[(r, c)] *= 1e-2;
                }
            }
        }
        for crit in [Criterion::D, Criterion::A, Criterion::E] {
            let opts = SelectOptions {
                criterion: crit,
                ..Default::default()
            };
            let a = augment(&cands, &fixed, 4, &opts).unwrap();
            let s = &a.selection;
            assert_eq!(s.indices.len(), 4);
            assert_eq!(s.criteria.poses, 7);
            assert!(s.value >= a.before.get(crit), "{crit:?}");
            // direct evaluation of the union
            let mut all = cands.clone();
            all.extend(fixed.iter().cloned());
            let mut union: Vec<usize> = s.indices.clone();
            union.extend(80..83);
            let direct = criteria(&information(&all, &union), 7).get(crit);
            assert!((direct - s.value).abs() <= 1e-9 * direct.abs(), "{crit:?}");
            // no random addition of 4 is better
            for t in 0..200 {
                let mut r = random_set(80, 4, 9, t);
                r.extend(80..83);
                let v = criteria(&information(&all, &r), 7).get(crit);
                assert!(
                    v <= s.value + 1e-9 * s.value.abs(),
                    "{crit:?}: {v} > {}",
                    s.value
                );
            }
        }
        // bad sizes
        let opts = SelectOptions::default();
        assert!(augment(&cands, &fixed, 0, &opts).is_err());
        assert!(augment(&cands, &fixed, 81, &opts).is_err());
    }
}
