//! Progress on stderr (house style §9): an indicatif bar when stderr is a terminal, otherwise one plain
//! line per finished tenth of the work; nothing with `--quiet`.
use std::io::IsTerminal;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Counts finished points.
pub struct Progress {
    total: usize,
    done: AtomicUsize,
    bar: Option<indicatif::ProgressBar>,
    quiet: bool,
    what: &'static str,
}

impl Progress {
    /// Progress over `total` units of `what` (`already` of them done, e.g. reused by a resume).
    pub fn new(total: usize, already: usize, what: &'static str, quiet: bool) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = indicatif::ProgressBar::new(total as u64);
            if let Ok(style) =
                indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {msg} ({elapsed}, eta {eta})")
            {
                b.set_style(style);
            }
            b.set_message(what);
            b.set_position(already as u64);
            b
        });
        Self { total, done: AtomicUsize::new(already), bar, quiet, what }
    }

    /// One more unit finished.
    pub fn tick(&self) {
        let done = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        if let Some(b) = &self.bar {
            b.set_position(done as u64);
        } else if !self.quiet && self.total > 0 {
            let tenth = |k: usize| k * 10 / self.total;
            if tenth(done) > tenth(done - 1) {
                eprintln!("gearsfd: {done}/{} {} done ({}%)", self.total, self.what, done * 100 / self.total);
            }
        }
    }

    /// Remove the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
