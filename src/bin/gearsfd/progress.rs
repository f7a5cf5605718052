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

/// Above this estimate (s on one core) a run says at start-up what it will cost and shows that it works.
pub const NOTICE_S: f64 = 5.0;

/// Progress of one case by time against its estimate: a case has no finer unit of work to count. A line
/// every [`HEARTBEAT_S`] on stderr (a spinner on a terminal), until dropped.
pub struct Heartbeat {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    handle: Option<std::thread::JoinHandle<()>>,
}

/// Seconds between two heartbeat lines.
pub const HEARTBEAT_S: u64 = 10;

impl Heartbeat {
    /// Print the start-up estimate of `what` and start the heartbeat, if the estimate is above
    /// [`NOTICE_S`].
    pub fn announce(what: &str, estimate_s: f64, detail: &str) -> Option<Self> {
        if estimate_s <= NOTICE_S {
            return None;
        }
        eprintln!("gearsfd: {what}: estimated ≈ {} on one core ({detail})", duration(estimate_s));
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let flag = std::sync::Arc::clone(&stop);
        let what = what.to_owned();
        let handle = std::thread::Builder::new()
            .name("gearsfd-heartbeat".into())
            .spawn(move || {
                let start = std::time::Instant::now();
                let bar = std::io::stderr().is_terminal().then(|| {
                    let b = indicatif::ProgressBar::new_spinner();
                    b.set_message(what.clone());
                    b
                });
                let mut next = HEARTBEAT_S;
                while !flag.load(Ordering::SeqCst) {
                    std::thread::sleep(std::time::Duration::from_millis(100));
                    let elapsed = start.elapsed().as_secs();
                    if let Some(b) = &bar {
                        b.set_message(format!("{what}: {elapsed} s of ≈ {}", duration(estimate_s)));
                        b.tick();
                    } else if elapsed >= next {
                        eprintln!(
                            "gearsfd: {what}: {elapsed} s elapsed of ≈ {} estimated",
                            duration(estimate_s)
                        );
                        next += HEARTBEAT_S;
                    }
                }
                if let Some(b) = bar {
                    b.finish_and_clear();
                }
            })
            .ok()?;
        Some(Self { stop, handle: Some(handle) })
    }
}

impl Drop for Heartbeat {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

/// A duration as a person reads it: 42 s, 3.5 min, 2.1 h.
pub fn duration(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}
