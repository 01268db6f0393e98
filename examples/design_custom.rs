//! A program that drives the design optimiser: load a design problem, run
//! the SCP with its own settings (starting from the file's, here fewer
//! starts and iterations and a wider first trust region), watch it through
//! a [`Progress`] observer, and read the result.
//!
//! ```text
//! cargo run --release --example design_custom [-- problems/max_volume.toml]
//! ```

use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use stewart_opt::design::{optimise, DesignProblem, DesignResult, ScpOptions};
use stewart_opt::progress::Progress;

/// An observer: counts the SCP iterations and keeps the last message.
#[derive(Default)]
pub struct Watch {
    /// Units announced (starts × iteration limit).
    pub total: AtomicU64,
    /// Units done.
    pub done: AtomicU64,
    /// Progress messages received (one per SCP iteration).
    pub messages: Mutex<Vec<String>>,
}

impl Progress for Watch {
    fn set_total(&self, total: u64) {
        self.total.store(total, Ordering::Relaxed);
    }
    fn advance(&self, n: u64) {
        self.done.fetch_add(n, Ordering::Relaxed);
    }
    fn message(&self, text: &str) {
        self.messages.lock().unwrap().push(text.to_string());
    }
}

/// Load `path`, keep `starts` of its starts, and optimise with the file's
/// settings (`ScpOptions::for_problem`: its `max_iterations`) changed to
/// `max_iterations` iterations and a first trust radius of 0.2.
pub fn run(
    path: &Path,
    starts: usize,
    max_iterations: usize,
    watch: &Watch,
) -> Result<(DesignProblem, ScpOptions, DesignResult), Box<dyn std::error::Error>> {
    let mut problem = DesignProblem::from_file(path)?;
    problem.solver.starts = starts;
    let options = ScpOptions {
        max_iterations,
        initial_radius: 0.2,
        ..ScpOptions::for_problem(&problem)
    };
    options.validate()?;
    let result = optimise(&problem, &options, 1e-3, watch)?;
    Ok((problem, options, result))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "problems/max_volume.toml".into());
    let watch = Watch::default();
    let (problem, options, result) = run(Path::new(&path), 2, 15, &watch)?;
    println!(
        "{}: status {}, {} start(s) × at most {} iterations ({} iteration messages)",
        problem.name,
        result.status.as_str(),
        problem.solver.starts,
        options.max_iterations,
        watch.messages.lock().unwrap().len()
    );
    println!(
        "volume {:.4} (start {:.4}), best start {}",
        result.volume.volume, result.start_volume.volume, result.best
    );
    for (k, l) in result.local_optima.iter().enumerate() {
        println!(
            "start {k}: {} iterations, stop {:?}, volume {:.4}",
            l.iterations, l.stop, l.volume
        );
    }
    Ok(())
}
