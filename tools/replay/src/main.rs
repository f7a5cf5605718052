//! `gearsfd-replay`: replay a gearsfd recording in the Rerun viewer (see README.md).
//!
//! Exit codes: 0 complete; 1 failure; 2 usage; 3 finished on a recovered (interrupted or
//! truncated) input; 130 interrupted by the user. A closed stdout pipe exits 0 silently.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Parser;
use gearsfd::record::{EndStatus, RecordError};
use gearsfd_analyze::validated::Verdict;
use gearsfd_replay::items::rows_per_path;
use gearsfd_replay::mapping::{self, CaseView};
use gearsfd_replay::select::{self, Selection};
use gearsfd_replay::sink;

/// Default gRPC proxy of a running viewer.
const DEFAULT_CONNECT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// Replays of at most one case with fewer JSON bytes than this report no progress (they take
/// well under a second; the reference run replays in 0.02 s).
const SMALL_REPLAY_JSON_BYTES: u64 = 4_000_000;

/// How long a spawned viewer gets to start listening.
const SPAWN_TIMEOUT: Duration = Duration::from_secs(10);

/// How long a connected or spawned viewer gets to take the data before giving up.
const FLUSH_TIMEOUT: Duration = Duration::from_secs(60);

/// JSON bytes of replayed cases after which the replay waits for the SDK to write what it queued (see the
/// case loop): about 20 cases of a study.
const FLUSH_EVERY_JSON_BYTES: usize = 4 << 20;

/// Replay a gearsfd MCAP recording in the Rerun viewer: state histories, orbits, Poincaré
/// sections, Floquet multipliers, SFD pressure fields, summaries and the sweep plots.
#[derive(Debug, Parser)]
#[command(name = "gearsfd-replay", version, about)]
#[command(group = clap::ArgGroup::new("sink").required(true).multiple(false))]
struct Cli {
    /// The recording (.mcap) written by gearsfd.
    file: PathBuf,
    /// Write a Rerun recording (.rrd) to this file.
    #[arg(long, value_name = "OUT.rrd", group = "sink")]
    save: Option<PathBuf>,
    /// Stream to a running viewer's gRPC proxy.
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = DEFAULT_CONNECT_URL, group = "sink")]
    connect: Option<String>,
    /// Start a native viewer (`rerun` on PATH, listening on 127.0.0.1 only) and stream to it.
    #[arg(long, group = "sink")]
    spawn: bool,
    /// Replay only this case.
    #[arg(long, value_name = "ID", conflicts_with_all = ["rpm", "damper", "direction"],
          allow_negative_numbers = true, value_parser = clap::value_parser!(u32).range(0..=i64::from(u32::MAX)))]
    case: Option<u32>,
    /// Replay the cases at this speed (within 0.5 rpm).
    #[arg(long, value_name = "N")]
    rpm: Option<f64>,
    /// Replay the cases of this damper variant (sfd, none, linear).
    #[arg(long, value_name = "D")]
    damper: Option<String>,
    /// Replay the cases of this sweep direction (forward, backward, none).
    #[arg(long, value_name = "R")]
    direction: Option<String>,
    /// Replay the whole file even if it has more than 50 cases or an estimated .rrd over 500 MB.
    #[arg(long)]
    all: bool,
    /// No progress on stderr.
    #[arg(long, short)]
    quiet: bool,
}

/// How the run ended, decided once in `main`.
enum Outcome {
    Complete,
    Recovered,
    /// The input breaks the contract (`verify` says `invalid`): what passed every check was replayed.
    Invalid,
    Interrupted,
}

/// A failure with its exit code (1 failure, 2 usage).
struct Failure {
    code: u8,
    error: anyhow::Error,
}

macro_rules! failure_from {
    ($($t:ty),*) => {$(
        impl From<$t> for Failure {
            fn from(e: $t) -> Self {
                Failure { code: 1, error: e.into() }
            }
        }
    )*};
}
failure_from!(anyhow::Error, RecordError, mapping::MapError, sink::SendError);

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match run(&cli) {
        Ok(Outcome::Complete) => ExitCode::SUCCESS,
        Ok(Outcome::Recovered) => ExitCode::from(3),
        Ok(Outcome::Invalid) => ExitCode::from(1),
        Ok(Outcome::Interrupted) => ExitCode::from(130),
        Err(Failure { code, error }) => {
            eprintln!(
                "gearsfd-replay: {}",
                gearsfd::record::chain_text(error.chain().map(ToString::to_string))
            );
            ExitCode::from(code)
        }
    }
}

/// Progress on stderr (house style: a bar on a terminal, else one line per finished tenth).
enum Progress {
    Quiet,
    Bar(indicatif::ProgressBar),
    Lines { total: u64, done: u64, tenth: u64, cases: usize, cases_done: usize },
}

impl Progress {
    fn new(quiet: bool, total: u64, cases: usize) -> Self {
        if quiet {
            Progress::Quiet
        } else if std::io::stderr().is_terminal() {
            let bar = indicatif::ProgressBar::new(total.max(1));
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "replay {bar:40} {percent:>3}% {msg} [{elapsed_precise}, eta {eta}]",
            ) {
                bar.set_style(style);
            }
            Progress::Bar(bar)
        } else {
            Progress::Lines { total: total.max(1), done: 0, tenth: 0, cases, cases_done: 0 }
        }
    }

    fn advance(&mut self, units: u64, case_done: bool) {
        match self {
            Progress::Quiet => {}
            Progress::Bar(bar) => bar.inc(units),
            Progress::Lines { total, done, tenth, cases, cases_done } => {
                *done = (*done + units).min(*total);
                *cases_done += usize::from(case_done);
                let now = *done * 10 / *total;
                while *tenth < now {
                    *tenth += 1;
                    eprintln!("gearsfd-replay: {}% ({cases_done} of {cases} cases)", *tenth * 10);
                }
            }
        }
    }

    fn finish(&self) {
        if let Progress::Bar(bar) = self {
            bar.finish_and_clear();
        }
    }
}

/// Is a viewer listening at the gRPC URL (`rerun+http://HOST:PORT/proxy`)? A URL this cannot
/// parse is left to the SDK.
fn reachable(url: &str) -> Result<(), Failure> {
    use std::net::ToSocketAddrs;
    let Some(authority) = url.split_once("://").map(|(_, rest)| rest.split('/').next().unwrap_or(rest))
    else {
        return Ok(());
    };
    let Ok(addrs) = authority.to_socket_addrs() else { return Ok(()) };
    let mut last = None;
    for addr in addrs {
        match std::net::TcpStream::connect_timeout(&addr, Duration::from_secs(5)) {
            Ok(_) => return Ok(()),
            Err(e) => last = Some(e),
        }
    }
    match last {
        Some(e) => Err(anyhow::anyhow!(
            "no Rerun viewer at {url}: {e} (start one with `rerun`, or use --spawn or --save)"
        )
        .into()),
        None => Ok(()),
    }
}

fn run(cli: &Cli) -> Result<Outcome, Failure> {
    let started = Instant::now();
    let interrupted = Arc::new(AtomicBool::new(false));
    {
        // First Ctrl-C: stop after the current case, keep what was sent. A second one (e.g. while
        // a viewer stalls the stream) exits at once.
        let flag = Arc::clone(&interrupted);
        ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::SeqCst) {
                eprintln!("gearsfd-replay: interrupted");
                std::process::exit(130);
            }
        })
        .context("cannot install the Ctrl-C handler")?;
    }

    // an existing .rrd is replaced only if it is a regular file (or a symbolic link, replaced itself):
    // checked before any work; the stream is saved beside it and renamed over it once complete
    let saved = match &cli.save {
        Some(out) => {
            gearsfd::record::target::check_replaceable(out, true, false).map_err(anyhow::Error::new)?;
            Some(Beside::new(out))
        }
        None => None,
    };
    let input = gearsfd_replay::input::open(&cli.file)?;
    let (reader, verdict) = (&input.reader, input.verdict);
    let shown = cli.file.display().to_string();
    for w in reader.warnings() {
        eprintln!("gearsfd-replay: warning: {w}");
    }
    if let Some(notice) = mapping::unknown_topics_notice(reader) {
        eprintln!("gearsfd-replay: notice: {notice}");
    }
    let recovered = matches!(verdict, Verdict::Interrupted | Verdict::Truncated { .. });

    let views = mapping::case_views_sized(reader, &input.state_bytes)
        .with_context(|| format!("{shown}: cannot read the cases"))?;
    let selection = Selection {
        case: cli.case,
        rpm: cli.rpm,
        damper: cli.damper.clone(),
        direction: cli.direction.clone(),
        all: cli.all,
    };
    let selected = select::select(&views, &selection)
        .map_err(|e| Failure { code: 2, error: anyhow::anyhow!("{shown}: {e}") })?;
    let chosen: Vec<&CaseView> =
        selected.iter().filter_map(|id| views.iter().find(|v| v.info.case_id == *id)).collect();

    // The stream and its sink.
    let stem = cli.file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let builder = rerun::RecordingStreamBuilder::new("gearsfd").recording_name(stem);
    let (rec, sink_name) = if let Some(beside) = &saved {
        let rec = builder
            .save(&beside.tmp)
            .with_context(|| format!("{}: cannot write the .rrd", beside.tmp.display()))?;
        (rec, beside.target.display().to_string())
    } else if let Some(url) = &cli.connect {
        // The SDK's gRPC client waits forever for an absent viewer: look first.
        reachable(url)?;
        let rec =
            builder.connect_grpc_opts(url.clone()).with_context(|| format!("cannot connect to {url}"))?;
        (rec, url.clone())
    } else {
        let opts = rerun::SpawnOptions {
            extra_args: vec!["--bind".to_owned(), "127.0.0.1".to_owned()],
            ..Default::default()
        };
        rerun::spawn(&opts).context("cannot spawn the Rerun viewer (is `rerun` on PATH?)")?;
        let url = format!("rerun+http://{}/proxy", opts.connect_addr());
        // Give the viewer time to bind; one that cannot start (e.g. no display) never does.
        let started = Instant::now();
        while reachable(&url).is_err() && started.elapsed() < SPAWN_TIMEOUT {
            std::thread::sleep(Duration::from_millis(200));
        }
        reachable(&url).map_err(|_| {
            anyhow::anyhow!("the spawned Rerun viewer did not listen on {url} within {SPAWN_TIMEOUT:?}")
        })?;
        let rec =
            builder.connect_grpc_opts(url.clone()).with_context(|| format!("cannot connect to {url}"))?;
        (rec, format!("spawned viewer at {url}"))
    };

    let info_items = mapping::map_recording_info(reader, &views)?;
    let sweep_documents: Vec<String> =
        info_items.iter().filter(|i| i.path.starts_with("sweep_results/")).map(|i| i.path.clone()).collect();
    let first = chosen.iter().min_by_key(|v| v.info.case_id).copied();
    sink::send_blueprint(&rec, &sink::blueprint(&sink::Layout::new(first, &views, sweep_documents)))
        .context("cannot send the blueprint")?;

    // Work units for the progress: JSON bytes of the chosen cases, plus the sweep level.
    let sweep_units: u64 = views.iter().map(|v| v.json_bytes as u64 / 8).sum::<u64>().max(1);
    let total: u64 = chosen.iter().map(|v| v.json_bytes as u64).sum::<u64>() + sweep_units;
    // A small replay (one case of a few MB) takes well under a second: no progress for it.
    let quiet = cli.quiet || (chosen.len() <= 1 && total < SMALL_REPLAY_JSON_BYTES);
    let mut progress = Progress::new(quiet, total, chosen.len());

    let mut rows = std::collections::BTreeMap::new();
    let mut send_all = |items: Vec<gearsfd_replay::items::Item>| -> Result<(), Failure> {
        for (path, n) in rows_per_path(&items) {
            *rows.entry(path).or_insert(0usize) += n;
        }
        for item in &items {
            sink::send(&rec, item)?;
        }
        Ok(())
    };
    send_all(info_items)?;
    let mut cases_done = 0;
    let mut flushed_bytes = 0usize;
    // each case with its state history, streamed from the file one case at a time (gearsfd_replay::input)
    let wanted: std::collections::BTreeSet<u32> = chosen.iter().map(|v| v.info.case_id).collect();
    input.cases(&wanted, |id, case_reader| {
        if interrupted.load(Ordering::SeqCst) {
            return Ok(false);
        }
        let Some(view) = chosen.iter().find(|v| v.info.case_id == id) else { return Ok(true) };
        let items = mapping::map_case(case_reader, view).with_context(|| format!("{shown}: case {id}"))?;
        send_all(items).map_err(|f| f.error)?;
        cases_done += 1;
        progress.advance(view.json_bytes as u64, true);
        // The SDK queues what is logged for its encoder and sink threads without a bound: waiting for them
        // now and then keeps the replay's memory flat (a study's cases would otherwise pile up in the queue).
        flushed_bytes += view.json_bytes;
        if flushed_bytes >= FLUSH_EVERY_JSON_BYTES {
            flushed_bytes = 0;
            if cli.save.is_some() {
                rec.flush_blocking().with_context(|| format!("{sink_name}: cannot write the .rrd"))?;
            } else {
                rec.flush_with_timeout(FLUSH_TIMEOUT).map_err(|e| {
                    anyhow::anyhow!(
                        "{sink_name}: the viewer did not take the data within {FLUSH_TIMEOUT:?}: {e}"
                    )
                })?;
            }
        }
        Ok(true)
    })?;
    if !interrupted.load(Ordering::SeqCst) {
        send_all(mapping::map_sweep_level(reader, &views).with_context(|| format!("{shown}: sweep level"))?)?;
        progress.advance(sweep_units, false);
    }
    progress.finish();

    if cli.save.is_some() {
        rec.flush_blocking().with_context(|| format!("{sink_name}: cannot finish the .rrd"))?;
    } else if let Err(e) = rec.flush_with_timeout(FLUSH_TIMEOUT) {
        // Dropping the stream would wait forever for the viewer; the process ends instead.
        std::mem::forget(rec);
        return Err(anyhow::anyhow!(
            "{sink_name}: the viewer did not take the data within {FLUSH_TIMEOUT:?}: {e}"
        )
        .into());
    }
    drop(rec);
    if let Some(beside) = saved {
        beside.commit().with_context(|| format!("{sink_name}: cannot rename the .rrd into place"))?;
    }

    let n_rows: usize = rows.values().sum();
    let line = format!(
        "{shown}: replayed {cases_done} of {} cases ({} entities, {n_rows} rows) to {sink_name} in {:.2} s",
        views.len(),
        rows.len(),
        started.elapsed().as_secs_f64()
    );
    // A closed stdout (e.g. `| head -0`) is not an error.
    let _ = writeln!(std::io::stdout().lock(), "{line}");

    if interrupted.load(Ordering::SeqCst) {
        eprintln!(
            "gearsfd-replay: interrupted after {cases_done} of {} selected cases; what was sent is kept",
            chosen.len()
        );
        return Ok(Outcome::Interrupted);
    }
    if recovered {
        let why = match reader.end_status() {
            Some(EndStatus::Interrupted) => "the producer was interrupted".to_owned(),
            _ => format!("only the complete chunks were read ({} messages)", input.message_count()),
        };
        eprintln!("gearsfd-replay: {shown}: recovered input: {why}; replayed what is complete");
        return Ok(Outcome::Recovered);
    }
    if !matches!(verdict, Verdict::Complete) {
        eprintln!(
            "gearsfd-replay: {shown}: invalid input ({} problems, listed above as warnings); replayed the {} \
             messages that passed every check",
            reader.warnings().len(),
            input.message_count()
        );
        return Ok(Outcome::Invalid);
    }
    Ok(Outcome::Complete)
}

/// A file written beside its target (`NAME.partial.rrd`) and renamed over it by [`Beside::commit`];
/// dropped uncommitted (an error), the temporary file is deleted.
struct Beside {
    target: PathBuf,
    tmp: PathBuf,
    done: bool,
}

impl Beside {
    fn new(target: &Path) -> Self {
        Self { target: target.to_path_buf(), tmp: gearsfd::record::target::beside(target), done: false }
    }

    fn commit(mut self) -> std::io::Result<()> {
        gearsfd::record::target::check_replaceable(&self.target, true, false)
            .map_err(std::io::Error::other)?;
        std::fs::rename(&self.tmp, &self.target)?;
        self.done = true;
        Ok(())
    }
}

impl Drop for Beside {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}
