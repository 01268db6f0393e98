//! Calibration (chapters 5 and 6): pose selection for identification and
//! accuracy compensation.
//!
// MERGE: the calibration engineer's `mod.rs` adds identification,
// observability and measurements; keep both module lists.

pub mod compensate;
pub mod select;
