//! Workspace evaluation (chapter 2): volume, boundary and the share of the
//! boundary bound by each constraint, for one orientation or an orientation
//! set.
//!
//! # Default method: exact along lines, quadrature over directions
//!
//! The workspace `W` is the set of plate-centre positions at which every
//! constraint of section 2.1.2 holds (section 2.2). Along any line the
//! feasible set is a union of intervals found in closed form ([`line`](mod@line)).
//! Taking the lines as rays `o + t u` from a centre `o`,
//!
//! ```text
//! V = ∫_{S²} dΩ(u) Σ_k (t_hi,k³ − t_lo,k³) / 3
//! ```
//!
//! is exact for any `o` (the rays cover space), including slices that are
//! not simply connected and holes (Fig. 2.7, conclusion 2 of section 2.4):
//! every interval of every ray is counted. Only the 2-D quadrature over
//! directions is approximate. With `o` inside `W` the integrand has no edge
//! where lines stop meeting `W` (a family of parallel lines has one, with a
//! square-root behaviour at the silhouette); it is continuous with kinks
//! along the edges of `W` (where the `L_max` dome meets the joint-angle
//! cones, Fig. 2.8a–b).
//!
//! The quadrature over directions is nested. The polar variable
//! `μ = cos(polar angle)` is integrated by adaptive Gauss–Kronrod 7–15
//! panels (the panel with the largest error estimate is halved until the
//! total is below `tolerance·V`). Each row of constant `μ` is integrated in
//! azimuth by the periodic trapezoidal rule on `azimuth` nodes, corrected at
//! every kink: where the constraints that bound neighbouring rays differ, the
//! kink is located by bisection and the leading Euler–Maclaurin error term
//! `−h²B₂(θ)[F']/2` of a slope jump `[F']` is added back. Orders: the
//! corrected trapezoidal rule is exact for a constant row, spectrally
//! accurate for smooth periodic rows and at least second order across kinks
//! (observed third; tested in `tests/workspace_volume.rs`); the Kronrod rule
//! is exact to degree 22 on smooth panels and the adaptive halving isolates
//! polar kinks.
//!
//! The error estimate is `polar + azimuthal`: per panel `|K15 − G7|` plus a
//! bound `|[G']|d²/8` for every pair of neighbouring rows whose runs of
//! binding constraints differ (a kink of the row integral `G(μ)` that the
//! panel does not resolve), and per row `|T_n − T_{n/2}|` (the same rule on
//! every other azimuth). It is checked against closed forms (it covered the
//! true error in every case of the tests, typically by a factor 3–10) and
//! against the seed's method and Monte Carlo.
//!
//! When the base azimuth count cannot meet the tolerance, every row is
//! refined in azimuth by doubling (up to [`MAX_AZIMUTH`]), its estimate
//! becoming `|T_2n − T_n|/3` ([`volume`](mod@volume), issue 18); tested to
//! 1e-6 in `tests/workspace_tolerance.rs`.
//!
//! # Conditioning
//!
//! [`LineOptions::min_inverse_condition`] adds the bound `κ⁻¹ ≥ c` on the
//! inverse condition number (as `ik` reports it) to every pose counted; it
//! is found along each line by the certified search of [`conditioning`] and
//! enters the volume, the boundary shares and the shape-derivative
//! gradient. [`VolumeOptions::gci`] adds the global conditioning index.
//!
//! # Reference methods
//!
//! [`slice`](mod@slice) is the seed's program (slices in `z`, polar search, eqs.
//! 2.14–2.15, Appendix B) and [`montecarlo`] is a Monte Carlo estimate; both
//! are used to test the default method.
//!
//! # Where each concept lives
//!
//! - [`set`]: the per-orientation leg frames and the feasible set of an
//!   orientation set along one line (intersection or union);
//! - [`conditioning`]: the inverse condition number, its certified search
//!   along a line, its derivatives and the GCI integrand;
//! - [`rays`]: ray directions and lengths (a leaf);
//! - [`centre`]: the search for a central feasible point;
//! - [`quadrature`]: the Gauss–Kronrod panels in `μ` and the kink-corrected
//!   azimuthal rows;
//! - [`extent`]: the lowest and highest feasible heights;
//! - [`boundary`]: boundary points and boundary shares;
//! - [`convergence`]: the orientation-sampling convergence study;
//! - [`volume`](mod@volume): the volume driver, its options, status and result.

pub mod boundary;
pub mod bracket;
pub mod centre;
pub mod certificate;
pub mod condition_search;
pub mod conditioning;
pub mod convergence;
pub mod design;
pub mod extent;
pub mod gradient;
pub mod interval;
pub mod line;
pub mod montecarlo;
pub mod orientation;
pub mod problem;
pub mod quadrature;
pub mod rays;
pub mod sections;
pub mod set;
pub mod slice;
pub mod sweep;
pub mod volume;
pub mod work;

pub use boundary::{boundary_points, BoundaryPoint, BoundaryShare};
pub use centre::find_centre;
pub use conditioning::inverse_condition;
pub use convergence::{
    orientation_convergence, orientation_convergence_with_progress, ConvergencePoint,
};
pub use design::{Design, DesignVar};
pub use gradient::{
    fixed_node_gci, fixed_node_volume, gci_gradient, volume_gradient, FrozenRule, GciGradient,
    VolumeGradient,
};
pub use line::{feasible_on_line, Bound, End, IntervalSet, LegFrame, LineOptions};
pub use orientation::{OrientationSet, RpyBox, SetMode};
pub use quadrature::MAX_AZIMUTH;
pub use rays::direction;
pub use set::{frames, set_bounding_box, set_on_line};
pub use volume::{volume, volume_with_progress, VolumeOptions, VolumeResult, VolumeStatus};
pub use work::{convergence_line_solves, MAX_LINE_SOLVES};

/// Errors of the workspace computations (bad options; a computation whose
/// workspace is empty is not an error but a [`VolumeStatus`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WorkspaceError {
    /// An option is out of range.
    #[error("workspace option `{field}`: {message}")]
    InvalidOption {
        field: &'static str,
        message: String,
    },
    /// The orientation set is empty.
    #[error("the orientation set has no orientation")]
    NoOrientation,
    /// A varied platform (in a sweep) is invalid.
    #[error(transparent)]
    Platform(#[from] crate::platform::PlatformError),
}
