//! clarabel in one place: the conic programs of the design (the SCP
//! subproblem, the min-norm QP of the stationarity test, the synthesis
//! SOCPs) and of pose selection (the A- and D-optimal relaxations) are set up,
//! solved and judged here.
//!
//! A program is clarabel's standard form
//!
//! ```text
//! minimise ½ xᵀP x + qᵀx   subject to   A x + s = b,   s ∈ K
//! ```
//!
//! with `P` given by its upper triangle ([`Triplets::upper_triangle`]
//! checks it) and `K` a product of clarabel's cones in the order of `A`'s
//! rows. [`solve`] runs clarabel with [`ConeSettings`] (never verbose) and
//! returns a [`ConeSolution`] whatever the outcome; each call site then
//! states which statuses it accepts with a [`StatusPolicy`]
//! ([`ConeSolution::accept`]), so that the policy is explicit and typed
//! rather than a string compared in five places.
//!
//! Written by hand because clarabel has no such layer: it is the ~100 lines
//! of glue every call site had copied (settings, the status match, moving the
//! solution out of the solver).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use serde::Serialize;

pub use clarabel::solver::SupportedConeT as Cone;

/// A sparse matrix as `(row, column, value)` triplets, in the order pushed.
/// Repeated entries are summed by the conversion (clarabel's
/// `new_from_triplets`); the entries of a column end up sorted by row.
#[derive(Debug, Clone, Default)]
pub struct Triplets {
    nrows: usize,
    ncols: usize,
    rows: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
}

impl Triplets {
    /// An empty `nrows × ncols` matrix.
    pub fn new(nrows: usize, ncols: usize) -> Self {
        Triplets {
            nrows,
            ncols,
            ..Default::default()
        }
    }

    /// An empty matrix with room for `nnz` entries.
    pub fn with_capacity(nrows: usize, ncols: usize, nnz: usize) -> Self {
        Triplets {
            nrows,
            ncols,
            rows: Vec::with_capacity(nnz),
            cols: Vec::with_capacity(nnz),
            vals: Vec::with_capacity(nnz),
        }
    }

    /// Add entry `(row, col) = value` (kept even if zero: callers that want
    /// structural zeros left out skip them).
    pub fn push(&mut self, row: usize, col: usize, value: f64) {
        self.rows.push(row);
        self.cols.push(col);
        self.vals.push(value);
    }

    /// Set the number of rows (for a matrix whose rows are counted while
    /// it is built).
    pub fn set_rows(&mut self, nrows: usize) {
        self.nrows = nrows;
    }

    /// Number of rows.
    pub fn nrows(&self) -> usize {
        self.nrows
    }

    /// Number of entries pushed.
    pub fn len(&self) -> usize {
        self.vals.len()
    }

    /// Whether no entry was pushed.
    pub fn is_empty(&self) -> bool {
        self.vals.is_empty()
    }

    /// The compressed-column matrix. Fails on an index outside the shape.
    pub fn to_csc(self) -> Result<CscMatrix<f64>, ConeError> {
        if let Some(k) =
            (0..self.len()).find(|&k| self.rows[k] >= self.nrows || self.cols[k] >= self.ncols)
        {
            return Err(ConeError::Setup(format!(
                "entry ({}, {}) outside the {}×{} matrix",
                self.rows[k], self.cols[k], self.nrows, self.ncols
            )));
        }
        Ok(CscMatrix::new_from_triplets(
            self.nrows, self.ncols, self.rows, self.cols, self.vals,
        ))
    }

    /// The matrix as the `P` of a program: square, and only its upper
    /// triangle given (clarabel reads only that triangle, so an entry below
    /// the diagonal would be silently dropped; it is an error here).
    pub fn upper_triangle(self) -> Result<CscMatrix<f64>, ConeError> {
        if self.nrows != self.ncols {
            return Err(ConeError::Setup(format!(
                "P is {}×{}, not square",
                self.nrows, self.ncols
            )));
        }
        if let Some(k) = (0..self.len()).find(|&k| self.rows[k] > self.cols[k]) {
            return Err(ConeError::Setup(format!(
                "P entry ({}, {}) is below the diagonal: give the upper triangle only",
                self.rows[k], self.cols[k]
            )));
        }
        self.to_csc()
    }
}

/// clarabel's settings as used here: plain data with clarabel's defaults;
/// `verbose` is always off (nothing below the CLI prints).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConeSettings {
    /// Interior-point iteration limit.
    pub max_iter: u32,
    /// Feasibility tolerance (clarabel `tol_feas`).
    pub tol_feas: f64,
    /// Absolute duality-gap tolerance (clarabel `tol_gap_abs`).
    pub tol_gap_abs: f64,
    /// Relative duality-gap tolerance (clarabel `tol_gap_rel`).
    pub tol_gap_rel: f64,
}

impl Default for ConeSettings {
    fn default() -> Self {
        let d = DefaultSettings::<f64>::default();
        ConeSettings {
            max_iter: d.max_iter,
            tol_feas: d.tol_feas,
            tol_gap_abs: d.tol_gap_abs,
            tol_gap_rel: d.tol_gap_rel,
        }
    }
}

impl ConeSettings {
    /// The defaults with iteration limit `max_iter`.
    pub fn with_max_iter(max_iter: u32) -> Self {
        ConeSettings {
            max_iter,
            ..Default::default()
        }
    }

    /// Check the settings: a positive iteration limit, finite positive
    /// tolerances.
    pub fn validate(&self) -> Result<(), ConeError> {
        if self.max_iter == 0 {
            return Err(ConeError::Setup("max_iter must be at least 1".into()));
        }
        for (name, t) in [
            ("tol_feas", self.tol_feas),
            ("tol_gap_abs", self.tol_gap_abs),
            ("tol_gap_rel", self.tol_gap_rel),
        ] {
            if !(t.is_finite() && t > 0.0) {
                return Err(ConeError::Setup(format!("{name} = {t} is not positive")));
            }
        }
        Ok(())
    }

    fn clarabel(&self) -> DefaultSettings<f64> {
        DefaultSettings {
            verbose: false,
            max_iter: self.max_iter,
            tol_feas: self.tol_feas,
            tol_gap_abs: self.tol_gap_abs,
            tol_gap_rel: self.tol_gap_rel,
            ..DefaultSettings::default()
        }
    }
}

/// clarabel's termination status, as a type of this crate (serialised and
/// displayed as clarabel's variant name, e.g. `AlmostSolved`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[non_exhaustive]
pub enum ConeStatus {
    /// The solver did not run.
    Unsolved,
    /// Solved to the requested tolerances.
    Solved,
    /// A certificate of primal infeasibility.
    PrimalInfeasible,
    /// A certificate of dual infeasibility (the program is unbounded).
    DualInfeasible,
    /// Solved to clarabel's reduced tolerances only.
    AlmostSolved,
    /// Primal infeasibility to reduced accuracy.
    AlmostPrimalInfeasible,
    /// Dual infeasibility to reduced accuracy.
    AlmostDualInfeasible,
    /// The iteration limit was reached.
    MaxIterations,
    /// The time limit was reached.
    MaxTime,
    /// A numerical error stopped the solver.
    NumericalError,
    /// The solver made no progress.
    InsufficientProgress,
    /// A callback stopped the solver.
    CallbackTerminated,
}

impl ConeStatus {
    fn from_clarabel(s: SolverStatus) -> Self {
        match s {
            SolverStatus::Unsolved => ConeStatus::Unsolved,
            SolverStatus::Solved => ConeStatus::Solved,
            SolverStatus::PrimalInfeasible => ConeStatus::PrimalInfeasible,
            SolverStatus::DualInfeasible => ConeStatus::DualInfeasible,
            SolverStatus::AlmostSolved => ConeStatus::AlmostSolved,
            SolverStatus::AlmostPrimalInfeasible => ConeStatus::AlmostPrimalInfeasible,
            SolverStatus::AlmostDualInfeasible => ConeStatus::AlmostDualInfeasible,
            SolverStatus::MaxIterations => ConeStatus::MaxIterations,
            SolverStatus::MaxTime => ConeStatus::MaxTime,
            SolverStatus::NumericalError => ConeStatus::NumericalError,
            SolverStatus::InsufficientProgress => ConeStatus::InsufficientProgress,
            SolverStatus::CallbackTerminated => ConeStatus::CallbackTerminated,
        }
    }

    /// clarabel's name of the status.
    pub fn as_str(self) -> &'static str {
        match self {
            ConeStatus::Unsolved => "Unsolved",
            ConeStatus::Solved => "Solved",
            ConeStatus::PrimalInfeasible => "PrimalInfeasible",
            ConeStatus::DualInfeasible => "DualInfeasible",
            ConeStatus::AlmostSolved => "AlmostSolved",
            ConeStatus::AlmostPrimalInfeasible => "AlmostPrimalInfeasible",
            ConeStatus::AlmostDualInfeasible => "AlmostDualInfeasible",
            ConeStatus::MaxIterations => "MaxIterations",
            ConeStatus::MaxTime => "MaxTime",
            ConeStatus::NumericalError => "NumericalError",
            ConeStatus::InsufficientProgress => "InsufficientProgress",
            ConeStatus::CallbackTerminated => "CallbackTerminated",
        }
    }

    /// A certificate that the primal program is infeasible (full or
    /// reduced accuracy).
    pub fn is_primal_infeasible(self) -> bool {
        matches!(
            self,
            ConeStatus::PrimalInfeasible | ConeStatus::AlmostPrimalInfeasible
        )
    }
}

impl std::fmt::Display for ConeStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Which statuses a call site takes as a solution: stated at every call.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StatusPolicy {
    /// Only `Solved`.
    SolvedOnly,
    /// `Solved`, and `AlmostSolved` (clarabel's reduced-accuracy optimum:
    /// feasibility 1e-4, gap 5e-5) reported as [`Accuracy::Reduced`].
    AcceptAlmostSolved,
}

/// How accurate an accepted solution is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Accuracy {
    /// `Solved`: clarabel's full tolerances.
    Full,
    /// `AlmostSolved`: clarabel's reduced tolerances.
    Reduced,
}

/// What went wrong with a conic program.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConeError {
    /// The program or the settings were malformed (clarabel's setup check,
    /// a triplet out of range, `P` not upper triangular).
    #[error("setup failed: {0}")]
    Setup(String),
    /// clarabel ended with a status the call site does not accept.
    #[error("{status}")]
    Rejected {
        /// The status.
        status: ConeStatus,
        /// Interior-point iterations.
        iterations: u32,
        /// Primal and dual residuals.
        residuals: [f64; 2],
    },
    /// An accepted status with a non-finite primal solution.
    #[error("non-finite solution")]
    NonFinite,
}

/// clarabel's result, moved out of the solver.
#[derive(Debug, Clone, PartialEq)]
pub struct ConeSolution {
    /// Termination status.
    pub status: ConeStatus,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Primal solution `x`.
    pub x: Vec<f64>,
    /// Dual solution `z` (one entry per row of `A`).
    pub z: Vec<f64>,
    /// Slacks `s = b − A x`.
    pub s: Vec<f64>,
    /// Primal residual (clarabel `r_prim`).
    pub r_prim: f64,
    /// Dual residual (clarabel `r_dual`).
    pub r_dual: f64,
    /// Absolute duality gap.
    pub gap_abs: f64,
    /// Relative duality gap.
    pub gap_rel: f64,
    /// Primal objective.
    pub objective: f64,
}

impl ConeSolution {
    /// Primal and dual residuals.
    pub fn residuals(&self) -> [f64; 2] {
        [self.r_prim, self.r_dual]
    }

    /// Apply `policy`: the accuracy of an accepted solution, or
    /// [`ConeError::Rejected`] with the status, iterations and residuals.
    /// An accepted solution must have a finite `x` ([`ConeError::NonFinite`]).
    pub fn accept(&self, policy: StatusPolicy) -> Result<Accuracy, ConeError> {
        let accuracy = match (self.status, policy) {
            (ConeStatus::Solved, _) => Accuracy::Full,
            (ConeStatus::AlmostSolved, StatusPolicy::AcceptAlmostSolved) => Accuracy::Reduced,
            (status, _) => {
                return Err(ConeError::Rejected {
                    status,
                    iterations: self.iterations,
                    residuals: self.residuals(),
                })
            }
        };
        if !self.x.iter().all(|v| v.is_finite()) {
            return Err(ConeError::NonFinite);
        }
        Ok(accuracy)
    }
}

/// Solve `min ½xᵀPx + qᵀx, Ax + s = b, s ∈ cones` with clarabel. `p` must
/// be the upper triangle (build it with [`Triplets::upper_triangle`]).
/// Returns the solution whatever its status; errors only on a malformed
/// program or settings.
pub fn solve(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
    settings: &ConeSettings,
) -> Result<ConeSolution, ConeError> {
    settings.validate()?;
    let mut solver = DefaultSolver::new(p, q, a, b, cones, settings.clarabel())
        .map_err(|e| ConeError::Setup(e.to_string()))?;
    solver.solve();
    let info = &solver.info;
    let (gap_abs, gap_rel) = (info.gap_abs, info.gap_rel);
    let sol = &mut solver.solution;
    Ok(ConeSolution {
        status: ConeStatus::from_clarabel(sol.status),
        iterations: sol.iterations,
        x: std::mem::take(&mut sol.x),
        z: std::mem::take(&mut sol.z),
        s: std::mem::take(&mut sol.s),
        r_prim: sol.r_prim,
        r_dual: sol.r_dual,
        gap_abs,
        gap_rel,
        objective: sol.obj_val,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// min ½(x² + y²) − x − y  s.t.  x + y ≤ 1: optimum (½, ½), multiplier ½.
    #[test]
    fn a_small_qp_has_its_closed_form() {
        let mut p = Triplets::new(2, 2);
        p.push(0, 0, 1.0);
        p.push(1, 1, 1.0);
        let p = p.upper_triangle().unwrap();
        let mut a = Triplets::new(1, 2);
        a.push(0, 0, 1.0);
        a.push(0, 1, 1.0);
        let a = a.to_csc().unwrap();
        let s = solve(
            &p,
            &[-1.0, -1.0],
            &a,
            &[1.0],
            &[Cone::NonnegativeConeT(1)],
            &ConeSettings::default(),
        )
        .unwrap();
        assert_eq!(s.accept(StatusPolicy::SolvedOnly), Ok(Accuracy::Full));
        assert!((s.x[0] - 0.5).abs() < 1e-7 && (s.x[1] - 0.5).abs() < 1e-7);
        assert!((s.z[0] - 0.5).abs() < 1e-7, "{:?}", s.z);
        assert!((s.objective + 0.75).abs() < 1e-7);
        assert!(s.gap_abs < 1e-7 && s.r_prim < 1e-7);
    }

    #[test]
    fn an_infeasible_program_is_rejected_with_its_status() {
        // x ≤ −1 and −x ≤ −1 (x ≥ 1)
        let mut a = Triplets::new(2, 1);
        a.push(0, 0, 1.0);
        a.push(1, 0, -1.0);
        let s = solve(
            &Triplets::new(1, 1).upper_triangle().unwrap(),
            &[0.0],
            &a.to_csc().unwrap(),
            &[-1.0, -1.0],
            &[Cone::NonnegativeConeT(2)],
            &ConeSettings::default(),
        )
        .unwrap();
        assert!(s.status.is_primal_infeasible(), "{}", s.status);
        for policy in [StatusPolicy::SolvedOnly, StatusPolicy::AcceptAlmostSolved] {
            match s.accept(policy) {
                Err(ConeError::Rejected { status, .. }) => assert_eq!(status, s.status),
                other => panic!("{other:?}"),
            }
        }
    }

    #[test]
    fn the_policy_decides_on_almost_solved() {
        let s = ConeSolution {
            status: ConeStatus::AlmostSolved,
            iterations: 3,
            x: vec![1.0],
            z: vec![],
            s: vec![],
            r_prim: 1e-5,
            r_dual: 1e-6,
            gap_abs: 0.0,
            gap_rel: 0.0,
            objective: 0.0,
        };
        assert_eq!(
            s.accept(StatusPolicy::AcceptAlmostSolved),
            Ok(Accuracy::Reduced)
        );
        assert_eq!(
            s.accept(StatusPolicy::SolvedOnly),
            Err(ConeError::Rejected {
                status: ConeStatus::AlmostSolved,
                iterations: 3,
                residuals: [1e-5, 1e-6]
            })
        );
        let nan = ConeSolution {
            status: ConeStatus::Solved,
            x: vec![f64::NAN],
            ..s
        };
        assert_eq!(
            nan.accept(StatusPolicy::SolvedOnly),
            Err(ConeError::NonFinite)
        );
    }

    #[test]
    fn malformed_programs_are_setup_errors() {
        let mut p = Triplets::new(2, 2);
        p.push(1, 0, 1.0);
        assert!(matches!(p.upper_triangle(), Err(ConeError::Setup(_))));
        assert!(matches!(
            Triplets::new(2, 3).upper_triangle(),
            Err(ConeError::Setup(_))
        ));
        let mut a = Triplets::new(1, 1);
        a.push(1, 0, 1.0);
        assert!(matches!(a.to_csc(), Err(ConeError::Setup(_))));
        // dimensions that do not match: clarabel's own check
        let p = Triplets::new(1, 1).upper_triangle().unwrap();
        let a = Triplets::new(2, 1).to_csc().unwrap();
        let r = solve(
            &p,
            &[0.0],
            &a,
            &[0.0],
            &[Cone::NonnegativeConeT(1)],
            &ConeSettings::default(),
        );
        assert!(matches!(r, Err(ConeError::Setup(_))), "{r:?}");
        assert!(ConeSettings::with_max_iter(0).validate().is_err());
    }
}
