//! Bounded work by the product of the sizes (issue 20, class 6): each size
//! of a request may be within its own cap while their product is not
//! (`candidates` × `count`, `poses` × 6 × free parameters). A computation
//! counts its work as it will do it — every factor — and [`check_product`]
//! refuses a total over the cap before any work, with a message naming the
//! fields that multiply (in backticks: a program names them by its own
//! flags or keys).
//!
//! [`pilot`] times a short run of the same work at start-up, so that an
//! estimate is the machine's cost now, loaded or not (class 7), not a
//! per-unit cost measured on a quiet machine.

use crate::error::Error;
use crate::estimate::{thousands, Estimate};

/// Largest identification (or observability) Jacobian, in entries
/// (rows × columns): 2·10⁷ entries are 160 MB of `f64`, and the SVD and
/// the solver hold a few copies; a request beyond it is refused.
pub const MAX_JACOBIAN_ENTRIES: u64 = 20_000_000;

/// Largest pose-selection work, candidates × selected poses (the exchange
/// tries every candidate against every selected pose in each sweep): about
/// 10 minutes at the benchmarked cost.
pub const MAX_SELECTION_PAIRS: u64 = 40_000_000;

/// The product of `factors` (`(field, value)`; a field `""` is a constant
/// such as the 6 equations of a pose), refused when above `cap` with a
/// message naming every field that multiplies. `what` names the unit
/// ("Jacobian entries"). The first named field is the error's field.
pub fn check_product(what: &str, factors: &[(&str, u64)], cap: u64) -> Result<u64, Error> {
    let total = factors.iter().fold(1u64, |a, (_, v)| a.saturating_mul(*v));
    if total <= cap {
        return Ok(total);
    }
    let text: Vec<String> = factors
        .iter()
        .map(|(f, v)| {
            if f.is_empty() {
                thousands(*v)
            } else {
                format!("`{f}` {}", thousands(*v))
            }
        })
        .collect();
    let field = factors
        .iter()
        .find(|(f, _)| !f.is_empty())
        .map_or("", |(f, _)| *f);
    Err(Error::Invalid {
        field: field.to_string(),
        message: format!(
            "{} = {} {what}, more than the cap of {}; lower one of the factors",
            text.join(" × "),
            thousands(total),
            thousands(cap)
        ),
    })
}

/// Time `run` over a pilot of `pilot_units` of a job of `units` (and at
/// most `max_units`) units, and make the estimate of the whole from it:
/// the seconds per unit of this machine now. `run` does the same work as
/// the job, on its first `pilot_units` units.
pub fn pilot<T>(
    what: impl Into<String>,
    unit: &'static str,
    units: u64,
    max_units: u64,
    pilot_units: u64,
    detail: String,
    run: impl FnOnce() -> T,
) -> (Estimate, T) {
    let t = std::time::Instant::now();
    let out = run();
    let per_unit = t.elapsed().as_secs_f64() / pilot_units.max(1) as f64;
    let max_units = max_units.max(units);
    let e = Estimate {
        what: what.into(),
        unit,
        units,
        typical_units: units,
        max_units,
        detail,
        seconds: units as f64 * per_unit,
        typical_seconds: units as f64 * per_unit,
        max_seconds: max_units as f64 * per_unit,
        cost: "per-unit cost timed on a pilot of the same work at start-up",
    };
    (e, out)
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
    }
}
