//! The convex subproblem of one SCP iteration, a second-order-cone program
//! solved by clarabel (the smooth step's `gᵀd`, or the bundle step's
//! cutting-plane model `τ`, plus the BFGS term, elastic linearised
//! constraints, bounds, linear constraints and the SOC trust region; see
//! [`super::scp`]), and the reading of its duals as the KKT multipliers of
//! the result ([`Active`], [`Kkt`]).

use super::error::DesignError;
use super::evaluation::{constraint_names, Eval};
use super::outcome::{Active, Kkt};
use super::scp::Scp;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::DMatrix;

#[derive(Debug, Clone, Copy)]
pub(super) enum RowKind {
    Nonlinear(usize),
    Slack,
    Upper(usize),
    Lower(usize),
    Linear(usize),
    /// A piece `g_j·d ≤ τ` of the bundle model.
    Piece,
}

pub(super) struct Sub {
    pub(super) d: Vec<f64>,
    pub(super) sigma: Vec<f64>,
    pub(super) z: Vec<f64>,
    pub(super) rows: Vec<(Vec<f64>, f64, RowKind)>,
    pub(super) tr_dual: f64,
    /// `τ`: the bundle model's linear part (0 for the smooth step).
    pub(super) tau: f64,
}

impl Scp<'_> {
    /// Solve the subproblem; returns `(d, σ, z, rows)` with the duals `z`
    /// of the nonnegative rows (`h_i(d) ≤ 0` with `h = A d − b`).
    #[allow(clippy::type_complexity, clippy::too_many_arguments)]
    pub(super) fn subproblem(
        &self,
        s: &[f64],
        e: &Eval,
        v0: f64,
        b: &DMatrix<f64>,
        radius: f64,
        pieces: Option<&[(Vec<f64>, f64)]>,
        start: usize,
        iteration: usize,
        almost: &mut usize,
    ) -> Result<Sub, DesignError> {
        let n = self.n();
        let m = e.cons.len();
        // the bundle step has one more variable, τ (the model's linear part)
        let nv = n + m + usize::from(pieces.is_some());
        // objective: g_f = −∇V/V0 (scaled), P = B (upper triangle), ρ on σ
        let mut pi = Vec::new();
        let mut pj = Vec::new();
        let mut pv = Vec::new();
        for j in 0..n {
            for i in 0..=j {
                let x = b[(i, j)];
                if x != 0.0 {
                    pi.push(i);
                    pj.push(j);
                    pv.push(x);
                }
            }
        }
        let pm = CscMatrix::new_from_triplets(nv, nv, pi, pj, pv);
        let mut q = vec![0.0; nv];
        if pieces.is_some() {
            q[n + m] = 1.0;
        } else {
            for (qi, g) in q.iter_mut().zip(&e.grad) {
                *qi = -g / v0;
            }
        }
        for j in 0..m {
            q[n + j] = self.opts.penalty;
        }
        // rows: (A d ≤ b), then the SOC
        let mut rows: Vec<(Vec<f64>, f64, RowKind)> = Vec::new();
        // bundle pieces: g_j·d − τ ≤ α_j (τ ≥ every cutting plane, α_j
        // the linearisation error of piece j at the iterate)
        for (g, alpha) in pieces.unwrap_or(&[]) {
            let mut a = vec![0.0; nv];
            a[..n].copy_from_slice(&g[..n]);
            a[n + m] = -1.0;
            rows.push((a, *alpha, RowKind::Piece));
        }
        for j in 0..m {
            let mut a = vec![0.0; nv];
            for (ai, g) in a.iter_mut().zip(&e.cons_grad[j][..n]) {
                *ai = -g;
            }
            a[n + j] = -1.0;
            rows.push((a, e.cons[j], RowKind::Nonlinear(j)));
        }
        for j in 0..m {
            let mut a = vec![0.0; nv];
            a[n + j] = -1.0;
            rows.push((a, 0.0, RowKind::Slack));
        }
        for i in 0..n {
            let mut a = vec![0.0; nv];
            a[i] = 1.0;
            rows.push((a.clone(), 1.0 - s[i], RowKind::Upper(i)));
            a[i] = -1.0;
            rows.push((a, s[i], RowKind::Lower(i)));
        }
        let x = self.unscale(s);
        for (k, l) in self.problem.linear.iter().enumerate() {
            let mut a = vec![0.0; nv];
            let mut ax = 0.0;
            for i in 0..n {
                a[i] = l.coefficients[i] * self.w[i];
                ax += l.coefficients[i] * x[i];
            }
            rows.push((a, l.max - ax, RowKind::Linear(k)));
        }
        let nn = rows.len();
        let (mut ai, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
        let mut bvec = Vec::with_capacity(nn + n + 1);
        for (r, (a, bb, _)) in rows.iter().enumerate() {
            for (c, &x) in a.iter().enumerate() {
                if x != 0.0 {
                    ai.push(r);
                    aj.push(c);
                    av.push(x);
                }
            }
            bvec.push(*bb);
        }
        // SOC: s0 = Δ ≥ ‖d‖: rows (0; −I) d + s = (Δ; 0)
        bvec.push(radius);
        for i in 0..n {
            ai.push(nn + 1 + i);
            aj.push(i);
            av.push(-1.0);
            bvec.push(0.0);
        }
        let am = CscMatrix::new_from_triplets(nn + 1 + n, nv, ai, aj, av);
        let cones = [
            SupportedConeT::NonnegativeConeT(nn),
            SupportedConeT::SecondOrderConeT(n + 1),
        ];
        let settings = DefaultSettings {
            verbose: false,
            max_iter: self.opts.subproblem_max_iter,
            ..DefaultSettings::default()
        };
        let fail = |status: String| DesignError::Subproblem {
            start,
            iteration,
            status,
        };
        let mut solver = DefaultSolver::new(&pm, &q, &am, &bvec, &cones, settings)
            .map_err(|e| fail(format!("setup failed: {e}")))?;
        solver.solve();
        let sol = &solver.solution;
        match sol.status {
            SolverStatus::Solved => {}
            SolverStatus::AlmostSolved => *almost += 1,
            other => return Err(fail(format!("{other:?}"))),
        }
        if !sol.x.iter().all(|v| v.is_finite()) {
            return Err(fail("non-finite solution".into()));
        }
        let d = sol.x[..n].to_vec();
        let sigma = sol.x[n..n + m].to_vec();
        let tau = if pieces.is_some() { sol.x[n + m] } else { 0.0 };
        let z = sol.z[..nn].to_vec();
        Ok(Sub {
            d,
            sigma,
            z,
            rows,
            tr_dual: sol.z[nn],
            tau,
        })
    }

    pub(super) fn multipliers(&self, e: &Eval, sub: &Sub, v0: f64) -> (Vec<Active>, Kkt) {
        let n = self.n();
        let names = constraint_names(self.problem);
        let mut active = Vec::new();
        // stationarity of the linearised problem at d = 0:
        // g_f + Σ z_i a_i (over the design part of each row)
        let mut r: Vec<f64> = (0..n).map(|i| -e.grad[i] / v0).collect();
        let mut comp: f64 = 0.0;
        let mut minz = f64::INFINITY;
        let zscale = sub.z.iter().fold(0.0f64, |m, z| m.max(z.abs())).max(1e-12);
        for ((a, b, kind), &z) in sub.rows.iter().zip(&sub.z) {
            if matches!(kind, RowKind::Slack | RowKind::Piece) {
                continue;
            }
            minz = minz.min(z);
            // the constraint value at d = 0: h = −b_row (A·0 − b)
            let h0 = -b;
            comp = comp.max((z * h0).abs());
            for i in 0..n {
                r[i] += z * a[i];
            }
            if z > 1e-6 * zscale.max(1.0) && z > 1e-7 {
                self.push_active(&mut active, *kind, z, v0, &names);
            }
        }
        let _ = sub.sigma.len();
        let kkt = Kkt {
            stationarity: r.iter().fold(0.0, |m, x| m.max(x.abs())),
            complementarity: comp,
            min_multiplier: if minz.is_finite() { minz } else { 0.0 },
        };
        if sub.tr_dual > 1e-6 {
            active.push(Active {
                name: "trust region (the result is not first-order optimal)".into(),
                multiplier: sub.tr_dual * v0,
            });
        }
        (active, kkt)
    }

    /// Add the multiplier `z` of the row `kind` (relative volume per unit of
    /// the scaled row) to `active`, in volume per unit relaxation of the
    /// bound or budget; every pose / pair of one nonlinear budget is relaxed
    /// together, so the family's multipliers add up.
    pub(super) fn push_active(
        &self,
        active: &mut Vec<Active>,
        kind: RowKind,
        z: f64,
        v0: f64,
        names: &[String],
    ) {
        let vars = &self.problem.variables;
        let (name, mult) = match kind {
            RowKind::Upper(i) => (
                format!("{} <= {}", vars[i].var.name(), vars[i].max),
                z * v0 / self.w[i],
            ),
            RowKind::Lower(i) => (
                format!("{} >= {}", vars[i].var.name(), vars[i].min),
                z * v0 / self.w[i],
            ),
            RowKind::Linear(j) => (self.problem.linear[j].label.clone(), z * v0),
            RowKind::Nonlinear(j) => {
                let (family, min) = if names[j].starts_with("joint_gap") {
                    ("joint_gap", self.problem.joint_gap.unwrap_or(1.0))
                } else {
                    (
                        "min_inverse_condition",
                        self.problem.min_inverse_condition.unwrap_or(1.0),
                    )
                };
                let m = z * v0 / min;
                if let Some(a) = active.iter_mut().find(|a| a.name == family) {
                    a.multiplier += m;
                    return;
                }
                (family.to_string(), m)
            }
            RowKind::Slack | RowKind::Piece => return,
        };
        active.push(Active {
            name,
            multiplier: mult,
        });
    }
}
