//! Bounded work by the product of the sizes (issue 20, class 6): each size
//! of a request may be within its own cap while their product is not
//! (`candidates` × `count`, `poses` × 6 × free parameters). A computation
//! counts its work as it will do it — every factor — and [`check_product`]
//! refuses a total over the cap before any work, with a message naming the
//! fields that multiply (in backticks: a program names them by its own
//! flags or keys).
//!
//! Work done in stages is a sum of products ([`check_sum`]: a study's
//! identifications at each count and seed); a cap on a file's fields is
//! reported with the file's line ([`located`]).
//!
//! [`timed`] (and [`pilot`]) time a short run of the same work at
//! start-up, so that an estimate is the machine's cost now, loaded or not
//! (class 7), not a per-unit cost measured on a quiet machine; a [`Count`]
//! of the units (at least, typically, at most) prices it and states the
//! bracket of the wall time ([`PILOT_SPREAD`]), which `tests/estimates.rs`
//! checks on the shipped problems.

pub use crate::calibration::select::MAX_SELECTION_PAIRS;
use crate::error::Error;
use crate::estimate::Estimate;
pub use crate::estimate::{timed, timed_affine, Count, Growth, OverCap, PILOT_SPREAD};

/// Copies of the observability Jacobian `observe` holds at its peak, in
/// 8-byte entries: the Jacobian, its whitened copy, the SVD's input and U
/// and the pivoted QR's copy (measured: 40 bytes an entry above the
/// process's 10 MB on 8,000 poses of the 132-parameter model), so its
/// memory is capped at poses × 6 × columns × 8 bytes × this
/// ([`crate::estimate::MAX_MEMORY_BYTES`]).
pub const OBSERVE_JACOBIAN_COPIES: u64 = 6;
pub use crate::estimate::MAX_MEMORY_BYTES;

/// The product of `factors` (`(field, value)`; a field `""` is a constant
/// such as the 6 equations of a pose), refused when above `cap` with a
/// message naming every field that multiplies. `what` names the unit
/// ("Jacobian entries"). The first named field is the error's field.
pub fn check_product(what: &str, factors: &[(&str, u64)], cap: u64) -> Result<u64, Error> {
    check_sum(what, &[factors], cap)
}

/// The sum of products `terms` (each a list of `(field, value)` factors as
/// in [`check_product`]): work that several stages do, each by the product
/// of its sizes (a study's identifications: poses × identifications, plus
/// counts × seeds × 2). Refused when above `cap` with a message naming
/// every term and every field that multiplies; the error's field is the
/// first named field of the largest term (the one to lower first).
pub fn check_sum(what: &str, terms: &[&[(&str, u64)]], cap: u64) -> Result<u64, Error> {
    crate::estimate::sum_within(what, terms, cap).map_err(Error::from)
}

impl From<OverCap> for Error {
    /// A cap's refusal is a bad value of its largest term's first field.
    fn from(c: OverCap) -> Self {
        Error::Invalid {
            field: c.field,
            message: c.message,
        }
    }
}

/// A cap's error ([`check_product`], [`check_sum`]) about the fields of a
/// file: the file, the field and the line where `text` sets it (or its
/// table's line), so a product over its cap is reported like any other bad
/// value of the file. Other errors are returned as they are.
pub fn located(e: Error, file: &std::path::Path, text: &str) -> Error {
    match e {
        Error::Invalid { field, message } => {
            let table = field.split('.').next().unwrap_or(&field);
            let line = crate::input::key_line(text, &field)
                .or_else(|| crate::input::key_line(text, table));
            Error::File(crate::input::FileError::Invalid {
                file: file.to_path_buf(),
                field,
                line,
                message,
            })
        }
        e => e,
    }
}

/// Time `run` over a pilot of `pilot_units` of a job of `units` (and at
/// most `max_units`) units, and make the estimate of the whole from it:
/// the seconds per unit of this machine now. `run` does the same work as
/// the job, on its first `pilot_units` units. (A [`Count`] whose typical
/// work is its `units`: see [`timed`].)
pub fn pilot<T>(
    what: impl Into<String>,
    unit: &'static str,
    units: u64,
    max_units: u64,
    pilot_units: u64,
    detail: String,
    run: impl FnOnce() -> T,
) -> (Estimate, T) {
    let count = Count {
        what: what.into(),
        unit,
        units,
        typical_units: units,
        max_units,
        detail,
        growth: crate::estimate::Growth::Refinement,
    };
    timed(count, pilot_units, run)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_over_the_cap_name_every_factor() {
        assert_eq!(
            check_product("pairs", &[("a", 10), ("b", 20)], 200).unwrap(),
            200
        );
        let e = check_product("pairs", &[("candidates", 5000), ("count", 2000)], 1_000_000)
            .unwrap_err();
        let m = e.to_string();
        assert!(
            m.contains("`candidates` 5,000 × `count` 2,000 = 10,000,000 pairs"),
            "{m}"
        );
        assert_eq!(e.field(), Some("candidates"));
        assert_eq!(e.exit_code(), 2);
        // A sum of products names every term; the field is the largest term's.
        let e = check_sum(
            "rows",
            &[
                &[("poses", 10), ("", 7)],
                &[("counts", 50), ("", 2), ("seeds", 100)],
            ],
            1000,
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("`poses` 10 × 7 + `counts` 50 × 2 × `seeds` 100 = 10,070 rows"),
            "{e}"
        );
        assert_eq!(e.field(), Some("counts"));
        assert_eq!(
            check_sum("rows", &[&[("a", 3)], &[("b", 4)]], 7).unwrap(),
            7
        );
        // Saturating: no overflow past u64.
        assert!(check_product("x", &[("a", u64::MAX), ("b", 3)], u64::MAX - 1).is_err());
    }

    #[test]
    fn a_pilot_scales_its_time_to_the_job() {
        let (e, v) = pilot("job", "units", 1000, 2000, 10, String::new(), || {
            std::thread::sleep(std::time::Duration::from_millis(20));
            7
        });
        assert_eq!(v, 7);
        // 20 ms for 10 units: 2 s for 1000 and 4 s for 2000.
        assert!(e.seconds >= 2.0 && e.seconds < 20.0, "{e:?}");
        assert!((e.max_seconds / e.seconds - 2.0).abs() < 1e-9);
        // The bracket: a third of the units' time to three times it, plus the overhead.
        assert!(
            (e.low_seconds - e.seconds / 3.0 / crate::estimate::parallelism()).abs() < 1e-9,
            "{e:?}"
        );
        assert!(
            (e.high_seconds - 3.0 * e.seconds - crate::estimate::OVERHEAD_SECONDS).abs() < 1e-9
        );
    }
}
