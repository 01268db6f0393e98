//! The convex subproblem of one SCP iteration, a pure function of the
//! linearisation ([`Linearisation`]): a second-order-cone program solved by
//! clarabel (the smooth step's `gᵀd`, or the bundle step's cutting-plane
//! model `τ`, plus the BFGS term, elastic linearised constraints, bounds,
//! linear constraints and the SOC trust region; see [`super::scp`]), and the
//! reading of its duals as the KKT multipliers of the result ([`Active`],
//! [`Kkt`]).

use super::error::SubproblemStatus;
use super::outcome::{Active, Binding, Kkt};
use super::problem::DesignProblem;
use super::rows::{record_active, Row};
use super::scaling::Scaling;
use crate::solve::cone::{self, Accuracy, Cone, ConeSettings, StatusPolicy, Triplets};
use nalgebra::DMatrix;

/// The problem linearised at an iterate: the objective `f = −V/V₀`'s
/// gradient (from `∂V/∂s` and `V₀`), the nonlinear rows (elastic) and the
/// box and linear rows (hard).
pub(super) struct Linearisation<'a> {
    /// `∂V/∂s` at the iterate.
    pub(super) grad: &'a [f64],
    /// The objective's scale `V₀`.
    pub(super) v0: f64,
    /// The linearised nonlinear constraints (`−∇c_jᵀd ≤ c_j`).
    pub(super) nonlinear: &'a [Row],
    /// The bound and linear rows.
    pub(super) hard: &'a [Row],
}

/// The model of the objective's change.
#[derive(Debug, Clone, Copy)]
pub(super) enum Model<'a> {
    /// `gᵀd + ½dᵀBd`.
    Smooth,
    /// `τ + ½dᵀBd` with `τ ≥ g_jᵀd − α_j` for the bundle's pieces
    /// `(g_j, α_j)`.
    Bundle(&'a [(Vec<f64>, f64)]),
}

/// The subproblem's settings.
#[derive(Debug, Clone, Copy)]
pub(super) struct Settings {
    /// `ρ` on the elastic slacks.
    pub(super) penalty: f64,
    /// clarabel's iteration limit.
    pub(super) max_iter: u32,
}

/// A row of the cone program.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ConeRow {
    /// A piece `g_j·d ≤ τ` of the bundle model.
    Piece,
    /// A row of the linearisation (nonlinear ones with their slack).
    Row,
    /// `σ_j ≥ 0`.
    Slack,
}

/// The solved subproblem.
#[derive(Debug, Clone)]
pub(super) struct Sub {
    pub(super) d: Vec<f64>,
    /// Duals of the nonlinear rows, then the hard rows (same order as the
    /// linearisation's).
    pub(super) z_rows: Vec<f64>,
    /// The largest dual of any nonnegative row (pieces and slacks too).
    pub(super) z_max: f64,
    pub(super) tr_dual: f64,
    /// `τ`: the bundle model's linear part (0 for the smooth step).
    pub(super) tau: f64,
    /// clarabel stopped `AlmostSolved`.
    pub(super) almost: bool,
}

/// Solve the subproblem at trust radius `radius`; the error is how it
/// failed.
pub(super) fn solve(
    lin: &Linearisation,
    b: &DMatrix<f64>,
    model: Model,
    radius: f64,
    settings: Settings,
) -> Result<Sub, SubproblemStatus> {
    let n = b.nrows();
    let m = lin.nonlinear.len();
    let pieces = match model {
        Model::Smooth => None,
        Model::Bundle(p) => Some(p),
    };
    // the bundle step has one more variable, τ (the model's linear part)
    let nv = n + m + usize::from(pieces.is_some());
    // objective: g_f = −∇V/V0 (scaled), P = B (upper triangle), ρ on σ
    let mut pt = Triplets::new(nv, nv);
    for j in 0..n {
        for i in 0..=j {
            let x = b[(i, j)];
            if x != 0.0 {
                pt.push(i, j, x);
            }
        }
    }
    let pm = pt.upper_triangle().map_err(SubproblemStatus::Cone)?;
    let mut q = vec![0.0; nv];
    if pieces.is_some() {
        q[n + m] = 1.0;
    } else {
        for (qi, g) in q.iter_mut().zip(lin.grad) {
            *qi = -g / lin.v0;
        }
    }
    for j in 0..m {
        q[n + j] = settings.penalty;
    }
    // rows: (A d ≤ b), then the SOC
    let mut rows: Vec<(Vec<f64>, f64, ConeRow)> = Vec::new();
    // bundle pieces: g_j·d − τ ≤ α_j (τ ≥ every cutting plane, α_j
    // the linearisation error of piece j at the iterate)
    for (g, alpha) in pieces.unwrap_or(&[]) {
        let mut a = vec![0.0; nv];
        a[..n].copy_from_slice(&g[..n]);
        a[n + m] = -1.0;
        rows.push((a, *alpha, ConeRow::Piece));
    }
    for (j, r) in lin.nonlinear.iter().enumerate() {
        let mut a = vec![0.0; nv];
        a[..n].copy_from_slice(&r.a);
        a[n + j] = -1.0;
        rows.push((a, r.b, ConeRow::Row));
    }
    for j in 0..m {
        let mut a = vec![0.0; nv];
        a[n + j] = -1.0;
        rows.push((a, 0.0, ConeRow::Slack));
    }
    for r in lin.hard {
        let mut a = vec![0.0; nv];
        a[..n].copy_from_slice(&r.a);
        rows.push((a, r.b, ConeRow::Row));
    }
    let nn = rows.len();
    let mut at = Triplets::new(nn + 1 + n, nv);
    let mut bvec = Vec::with_capacity(nn + n + 1);
    for (r, (a, bb, _)) in rows.iter().enumerate() {
        for (c, &x) in a.iter().enumerate() {
            if x != 0.0 {
                at.push(r, c, x);
            }
        }
        bvec.push(*bb);
    }
    // SOC: s0 = Δ ≥ ‖d‖: rows (0; −I) d + s = (Δ; 0)
    bvec.push(radius);
    for i in 0..n {
        at.push(nn + 1 + i, i, -1.0);
        bvec.push(0.0);
    }
    let am = at.to_csc().map_err(SubproblemStatus::Cone)?;
    let cones = [Cone::NonnegativeConeT(nn), Cone::SecondOrderConeT(n + 1)];
    let sol = cone::solve(
        &pm,
        &q,
        &am,
        &bvec,
        &cones,
        &ConeSettings::with_max_iter(settings.max_iter),
    )
    .map_err(SubproblemStatus::Cone)?;
    // clarabel's reduced-accuracy optimum is a usable step (counted and
    // reported as `almost_solved`)
    let almost = match sol
        .accept(StatusPolicy::AcceptAlmostSolved)
        .map_err(SubproblemStatus::Cone)?
    {
        Accuracy::Full => false,
        Accuracy::Reduced => true,
    };
    let d = sol.x[..n].to_vec();
    let tau = if pieces.is_some() { sol.x[n + m] } else { 0.0 };
    let z = &sol.z[..nn];
    let z_max = z.iter().fold(0.0f64, |m, z| m.max(z.abs()));
    let z_rows = rows
        .iter()
        .zip(z)
        .filter(|(r, _)| r.2 == ConeRow::Row)
        .map(|(_, z)| *z)
        .collect();
    Ok(Sub {
        d,
        z_rows,
        z_max,
        tr_dual: sol.z[nn],
        tau,
        almost,
    })
}

/// The KKT multipliers of the linearised problem at `d = 0` read from the
/// subproblem's duals: the active rows (in volume per unit relaxation) and
/// the residuals.
pub(super) fn multipliers(
    lin: &Linearisation,
    sub: &Sub,
    problem: &DesignProblem,
    sc: &Scaling,
) -> (Vec<Active>, Kkt) {
    let n = sc.len();
    let v0 = lin.v0;
    let mut active = Vec::new();
    // stationarity of the linearised problem at d = 0:
    // g_f + Σ z_i a_i (over the design part of each row)
    let mut r: Vec<f64> = (0..n).map(|i| -lin.grad[i] / v0).collect();
    let mut comp: f64 = 0.0;
    let mut minz = f64::INFINITY;
    let zscale = sub.z_max.max(1e-12);
    for (row, &z) in lin.nonlinear.iter().chain(lin.hard).zip(&sub.z_rows) {
        minz = minz.min(z);
        // the constraint value at d = 0: h = −b_row (A·0 − b)
        let h0 = -row.b;
        comp = comp.max((z * h0).abs());
        for (ri, a) in r.iter_mut().zip(&row.a) {
            *ri += z * a;
        }
        if z > 1e-6 * zscale.max(1.0) && z > 1e-7 {
            record_active(&mut active, problem, sc, row.kind, z, v0);
        }
    }
    let kkt = Kkt {
        stationarity: r.iter().fold(0.0, |m, x| m.max(x.abs())),
        complementarity: comp,
        min_multiplier: if minz.is_finite() { minz } else { 0.0 },
    };
    if sub.tr_dual > 1e-6 {
        active.push(Active {
            name: "trust region (the result is not first-order optimal)".into(),
            binding: Binding::TrustRegion,
            multiplier: sub.tr_dual * v0,
        });
    }
    (active, kkt)
}
