//! Progress reporting for long computations, without tying the library to a
//! terminal: long-running functions take a `&dyn Progress` and call
//! [`Progress::advance`] as units of work finish (from any rayon thread).
//! The command line passes its progress bar (`src/cli/progress.rs`); tests
//! and library users pass `&()`.

/// Receives progress from a long computation.
pub trait Progress: Sync {
    /// Announce the total number of units (may be called again to grow it).
    fn set_total(&self, _total: u64) {}
    /// `n` more units are done.
    fn advance(&self, _n: u64) {}
    /// A short line saying what is being done now (e.g. "start 2 of 4,
    /// iteration 7, volume 168.2"); the command line shows it beside the bar.
    fn message(&self, _text: &str) {}
}

/// No progress reporting.
impl Progress for () {}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicU64, Ordering};

    struct Count(AtomicU64);
    impl Progress for Count {
        fn advance(&self, n: u64) {
            self.0.fetch_add(n, Ordering::Relaxed);
        }
    }

    #[test]
    fn advances_from_many_threads() {
        use rayon::prelude::*;
        let c = Count(AtomicU64::new(0));
        let p: &dyn Progress = &c;
        (0..1000).into_par_iter().for_each(|_| p.advance(1));
        assert_eq!(c.0.load(Ordering::Relaxed), 1000);
    }
}
