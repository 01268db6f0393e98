//! Which certificate the conditioning search (`super::conditioning`) uses
//! between evaluated points: a leaf, so the line options (`super::line`)
//! can name it without importing the search that uses them.

/// Which certificate excludes crossings between evaluated points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Certificate {
    /// The Lipschitz radius alone ([`conditioning`](super::conditioning)
    /// docs, "the certified search"): the search of issue 18's first
    /// version, kept for comparison.
    Lipschitz,
    /// The pencil certificate beside the Lipschitz radius
    /// ([`conditioning`](super::conditioning) docs, "the pencil
    /// certificate"): the default, what
    /// [`trace_conditioning`](super::condition_search::trace_conditioning) uses.
    /// Its points are evaluated by the certified eigenvalue bracket
    /// ([`bracket`](super::bracket)) where that decides the sign, else by an
    /// eigen-solve.
    Pencil,
    /// The pencil certificate with an eigen-solve at every point (the
    /// search before the bracket; kept for comparison).
    PencilEigen,
    /// No certificate: the sign of the margin on nodes at most
    /// [`SAMPLED_STEP`]`·Lmin` apart along each interval, each sign change
    /// closed in to the root tolerance. Two crossings closer together than
    /// the step can be missed (a thin excluded sliver counted): the design
    /// optimiser's iterations use it, and the final design's volume and
    /// status are computed with [`Certificate::Pencil`] (issue 18 item 1:
    /// "any sampled proxy that remains is evaluated at the final design
    /// itself before a status is given").
    Sampled,
}

/// Node spacing of [`Certificate::Sampled`], relative to `Lmin` (the scale
/// on which `κ⁻¹` varies in the workspace).
pub const SAMPLED_STEP: f64 = 1.0 / 16.0;
