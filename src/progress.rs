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

/// One stage of a longer computation that reports into a shared sink: the
/// stage's own `set_total(t)` becomes `set_total(before + t + after)` on the
/// parent, where `before` is the work of the finished stages and `after` the
/// estimated work of the stages still to come, so that a stage whose total
/// grows (adaptive refinement) grows the whole bar. `advance` and `message`
/// pass through.
pub struct Stage<'a> {
    parent: &'a dyn Progress,
    before: u64,
    after: u64,
    total: std::sync::atomic::AtomicU64,
}

impl<'a> Stage<'a> {
    /// A stage after `before` finished units and before `after` estimated ones.
    pub fn new(parent: &'a dyn Progress, before: u64, after: u64) -> Self {
        Stage {
            parent,
            before,
            after,
            total: std::sync::atomic::AtomicU64::new(0),
        }
    }

    /// The last total the stage announced (its own units, not the parent's).
    pub fn total(&self) -> u64 {
        self.total.load(std::sync::atomic::Ordering::Relaxed)
    }
}

impl Progress for Stage<'_> {
    fn set_total(&self, total: u64) {
        self.total
            .store(total, std::sync::atomic::Ordering::Relaxed);
        self.parent
            .set_total(self.before.saturating_add(total).saturating_add(self.after));
    }
    fn advance(&self, n: u64) {
        self.parent.advance(n);
    }
    fn message(&self, text: &str) {
        self.parent.message(text);
    }
}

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

    struct Total(AtomicU64);
    impl Progress for Total {
        fn set_total(&self, t: u64) {
            self.0.store(t, Ordering::Relaxed);
        }
    }

    #[test]
    fn stage_offsets_the_total() {
        let parent = Total(AtomicU64::new(0));
        let s = Stage::new(&parent, 30, 45);
        s.set_total(15);
        assert_eq!(parent.0.load(Ordering::Relaxed), 90);
        s.set_total(45);
        assert_eq!(parent.0.load(Ordering::Relaxed), 120);
        assert_eq!(s.total(), 45);
        let huge = Stage::new(&parent, u64::MAX, 1);
        huge.set_total(5);
        assert_eq!(parent.0.load(Ordering::Relaxed), u64::MAX);
    }
}
