use super::args::Global;

/// `doc` without its `estimate` key: a pilot-timed estimate differs from run
/// to run, so report files (which `reports/regenerate.sh` rebuilds byte for
/// byte) leave it out; the `--json` output keeps it.
pub fn without_timing(doc: &serde_json::Value) -> serde_json::Value {
    let mut d = doc.clone();
    if let Some(m) = d.as_object_mut() {
        m.remove("estimate");
    }
    d
}

/// Print a work estimate on stderr before long work, unless `--quiet`
/// (with `--json` too: stdout stays one object, which carries the estimate).
pub fn announce(estimate: &stewart_opt::estimate::Estimate, global: Global) {
    if !global.quiet {
        eprintln!("{}", estimate.line());
    }
}

/// Print a warning on stderr (also with `--json`: stdout keeps its one object).
pub fn warn(message: &str) {
    eprintln!("warning: {}", stewart_opt::input::short_numbers(message));
}

/// A number for text output: `v` formatted by `f`, or `n/a` when it is not finite.
pub fn finite_or(v: f64, f: impl Fn(f64) -> String, otherwise: &str) -> String {
    if v.is_finite() {
        f(v)
    } else {
        otherwise.to_string()
    }
}
