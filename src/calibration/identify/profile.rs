//! Timing of the identification's phases (`STEWART_OPT_PROFILE`).

/// Timing of the driver's phases on stderr when the environment variable
/// `STEWART_OPT_PROFILE` is set (profiling without a profiler; off, it
/// costs one environment look-up a run).
#[doc(hidden)]
pub struct Profile(Option<std::cell::Cell<std::time::Instant>>);

impl Profile {
    pub fn start() -> Profile {
        Profile(
            std::env::var_os("STEWART_OPT_PROFILE")
                .map(|_| std::cell::Cell::new(std::time::Instant::now())),
        )
    }

    /// Print the time since the last mark under `what`.
    pub fn mark(&self, what: &str) {
        if let Some(t) = &self.0 {
            let now = std::time::Instant::now();
            eprintln!(
                "profile: identify {what}: {:.3} ms",
                (now - t.get()).as_secs_f64() * 1e3
            );
            t.set(now);
        }
    }
}
