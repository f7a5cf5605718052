//! Progress on stderr (house style: an indicatif bar when stderr is a terminal, otherwise one plain line per
//! finished tenth of the work; `--quiet` silences it).

use std::io::IsTerminal;

/// A progress reporter over a known amount of work (bytes of the file).
#[derive(Debug)]
pub struct Progress {
    label: String,
    total: u64,
    bar: Option<indicatif::ProgressBar>,
    plain: bool,
    tenths_done: u64,
    start: std::time::Instant,
}

impl Progress {
    /// Start reporting `label` over `total` units; nothing is printed when `quiet`, or for work that ends
    /// within a second (the bar appears after one second, plain lines only from the second tenth).
    pub fn new(label: &str, total: u64, quiet: bool) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = (!quiet && terminal).then(|| {
            let bar = indicatif::ProgressBar::with_draw_target(
                Some(total),
                indicatif::ProgressDrawTarget::hidden(),
            );
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{msg} [{bar:30}] {percent:>3}% {bytes}/{total_bytes} eta {eta}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar.set_message(label.to_owned());
            bar
        });
        Self {
            label: label.to_owned(),
            total: total.max(1),
            bar,
            plain: !quiet && !terminal,
            tenths_done: 0,
            start: std::time::Instant::now(),
        }
    }

    /// `done` units are finished.
    pub fn set(&mut self, done: u64) {
        let elapsed = self.start.elapsed().as_secs_f64();
        if let Some(bar) = &self.bar {
            if elapsed > 1.0 && bar.is_hidden() {
                bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            }
            bar.set_position(done);
        } else if self.plain {
            let tenths = (done.min(self.total) * 10) / self.total;
            while self.tenths_done < tenths {
                self.tenths_done += 1;
                if elapsed > 1.0 {
                    eprintln!("{}: {}0 % ({elapsed:.1} s)", self.label, self.tenths_done);
                }
            }
        }
    }

    /// The work is finished.
    pub fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
        if self.plain && self.start.elapsed().as_secs_f64() > 1.0 && self.tenths_done < 10 {
            eprintln!("{}: 100 % ({:.1} s)", self.label, self.start.elapsed().as_secs_f64());
        }
        self.tenths_done = 10;
    }
}
