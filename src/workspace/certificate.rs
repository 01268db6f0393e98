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
    /// [`trace_conditioning`](super::conditioning::trace_conditioning) uses.
    /// Its points are evaluated by the certified eigenvalue bracket
    /// ([`bracket`](super::bracket)) where that decides the sign, else by an
    /// eigen-solve.
    Pencil,
    /// The pencil certificate with an eigen-solve at every point (the
    /// search before the bracket; kept for comparison).
    PencilEigen,
}
