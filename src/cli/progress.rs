//! The command line's progress bar: an indicatif bar on stderr that the
//! library drives through its [`Progress`] trait.

use stewart_opt::progress::Progress;

/// An indicatif bar as a library [`Progress`].
pub struct Bar(pub indicatif::ProgressBar);

impl Progress for Bar {
    fn set_total(&self, total: u64) {
        self.0.set_length(total);
    }
    fn advance(&self, n: u64) {
        self.0.inc(n);
    }
    fn message(&self, text: &str) {
        self.0.set_message(text.to_string());
    }
}

impl Bar {
    /// Remove the bar from the terminal.
    pub fn finish_and_clear(&self) {
        self.0.finish_and_clear();
    }
}

/// A progress bar on stderr, hidden when `quiet` or when stderr is not a terminal.
pub fn bar(quiet: bool, message: &str) -> Bar {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return Bar(indicatif::ProgressBar::hidden());
    }
    let bar = indicatif::ProgressBar::new(0);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(message.to_string());
    Bar(bar)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quiet_bar_is_hidden_and_counts() {
        let b = bar(true, "x");
        assert!(b.0.is_hidden());
        b.set_total(10);
        b.advance(3);
        assert_eq!(b.0.position(), 3);
        b.message("start 1 of 2");
        assert_eq!(b.0.message(), "start 1 of 2");
    }
}
