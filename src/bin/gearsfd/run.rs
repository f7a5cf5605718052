//! `gearsfd run`.
use crate::case_args::{CaseArgs, command_line};
use crate::output::print_json;
use crate::{Outcome, Usage};
use gearsfd::case::stability::{StabilityOptions, StabilityReport};
use gearsfd::case::{CaseSpec, CaseSummary, Completion, Interrupt, NoSink, Setup, run_case};
use gearsfd::config::{InitialState, MAX_PERIODS, MAX_RECORDED_SAMPLES};
use gearsfd::produce::{
    CaseOutcome, CasePlace, Grouping, RecordedCase, Recording, RecordingReport, run_recorded_case,
};
use gearsfd::record::install_ctrl_c;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Arguments of `gearsfd run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub case: CaseArgs,
    /// System periods analysed and recorded after the transient, 1 … 100000 (sets output.window_periods
    /// and output.recorded_periods).
    #[arg(long, allow_negative_numbers = true)]
    pub periods: Option<i64>,
    /// Start from the seed's initial state (0.1 in every dimensionless component) instead of the static one.
    #[arg(long)]
    pub seed_initial: bool,
    /// Record the run into an MCAP file; without a value: recordings/run-<rpm>rpm.mcap (a numeric suffix
    /// is added when that name is taken).
    #[arg(long, num_args = 0..=1)]
    pub out: Option<Option<PathBuf>>,
    /// Replace an existing output file (or an unfinished FILE.partial).
    #[arg(long)]
    pub force: bool,
    /// Also analyse stability (motion class, Lyapunov spectrum, Floquet multipliers); recorded with --out.
    #[arg(long)]
    pub stability: bool,
    /// Run although `mesh.damping_in_backlash = false` makes the vector field discontinuous (shooting,
    /// Floquet multipliers and Lyapunov exponents may then be wrong).
    #[arg(long)]
    pub allow_discontinuous: bool,
}

#[derive(Serialize)]
struct Output<'a> {
    #[serde(flatten)]
    summary: &'a CaseSummary,
    #[serde(skip_serializing_if = "Option::is_none")]
    stability: Option<&'a StabilityReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    recording: Option<RecordingReport>,
}

/// The Lyapunov periods and shooting bound of `run --stability` (as `gearsfd stability`'s defaults).
const STABILITY_PERIODS: u32 = 1000;
const MAX_PERIOD: u32 = 8;

pub fn main(a: Args) -> anyhow::Result<Outcome> {
    let (speed, cfg, preset) = a.case.resolve(|t| {
        if let Some(p) = a.periods {
            let Some(p) = u32::try_from(p).ok().filter(|&p| p >= 1 && u64::from(p) <= MAX_PERIODS) else {
                return Err(
                    Usage(format!("--periods = {p}: must be an integer in [1, {MAX_PERIODS}]")).into()
                );
            };
            let samples = u64::from(p) * u64::from(t.output.samples_per_period);
            if samples > MAX_RECORDED_SAMPLES {
                return Err(Usage(format!(
                    "--periods = {p}: with output.samples_per_period = {} that records {samples} samples; at \
                     most {MAX_RECORDED_SAMPLES}",
                    t.output.samples_per_period
                ))
                .into());
            }
            t.output.periods = None;
            t.output.window_periods = Some(p);
            t.output.recorded_periods = Some(p);
        }
        if a.stability {
            crate::case_args::refuse_discontinuous(
                t.mesh.damping_in_backlash,
                a.allow_discontinuous,
                "run --stability",
            )?;
        }
        if a.seed_initial {
            t.integrator.initial_state = InitialState::Seed;
        }
        Ok(())
    })?;
    // a speed the automatic step cannot resolve is a bad --rpm (exit 2), before any file or table exists
    Setup::check_speed_of(&cfg, speed).map_err(|e| Usage(e.to_string()))?;
    let opts = StabilityOptions::single(STABILITY_PERIODS, None, MAX_PERIOD);
    let work = a.stability.then_some(gearsfd::case::cost::StabilityWork {
        settle_periods: STABILITY_PERIODS,
        periods: STABILITY_PERIODS,
        exponents: 16,
        max_period: MAX_PERIOD,
    });
    let _heartbeat = crate::case_args::announce_case(&cfg, speed, work);
    let spec_of = |setup: &Setup| {
        let mut spec = CaseSpec::single(&cfg, setup, speed);
        if a.stability {
            // the motion classification uses 200 stroboscopic points
            spec.window.poincare_points = spec.window.poincare_points.max(200);
        }
        spec
    };
    let Some(out) = a.out.as_ref() else {
        let setup = Setup::new(&cfg)?;
        let spec = spec_of(&setup);
        let interrupt = Interrupt::from_flag(install_ctrl_c()?);
        let r = match run_case(&cfg, &setup, &spec, &mut NoSink, &interrupt)? {
            Completion::Done(r) => r,
            Completion::Interrupted => return Ok(Outcome::Interrupted),
        };
        let st = if a.stability {
            match gearsfd::case::stability::analyse_case(
                &cfg,
                &setup,
                spec.damper,
                &r,
                None,
                &opts,
                &interrupt,
            )? {
                Completion::Done(p) => Some(StabilityReport::of(&cfg, &r, &p, MAX_PERIOD)),
                Completion::Interrupted => return Ok(Outcome::Interrupted),
            }
        } else {
            None
        };
        print_json(&Output { summary: &r.summary, stability: st.as_ref(), recording: None })?;
        return Ok(Outcome::Complete);
    };
    let explicit = out.as_deref();
    let default = PathBuf::from(format!("recordings/run-{speed}rpm.mcap"));
    let path = gearsfd::produce::Recording::choose_path(explicit, &default);
    if let Some(config) = &a.case.config.config {
        refuse_input_as_output(&path, config)?;
    }
    let interrupt = Interrupt::from_flag(install_ctrl_c()?);
    // the file, its header, metadata and modes exist before anything is computed (the SFD tables included)
    let rec = Recording::start_run(&path, &cfg, preset, command_line(), speed, a.force, &interrupt)?;
    let setup = match Setup::new(&cfg) {
        Ok(s) => s,
        Err(e) => {
            drop(rec.finish());
            return Err(e.into());
        }
    };
    let spec = spec_of(&setup);
    let req = RecordedCase {
        cfg: &cfg,
        setup: &setup,
        place: CasePlace { case_id: 0, chain: None, point_index: None, direction: None, handover: false },
        spec,
        stability: a.stability.then_some(&opts),
        family_seed: None,
        pressure_fields: true,
    };
    // A failing recording (e.g. a full disk) does not stop the computation: the results are printed, and
    // the error, with what the file kept, is reported at the end.
    let mut recording_ok = true;
    let outcome = run_recorded_case(
        &req,
        Grouping::PerAnalysis,
        &mut |g| {
            if recording_ok && rec.emit(g).is_err() {
                recording_ok = false;
            }
            Ok(())
        },
        &interrupt,
    );
    // Whatever happened, finish the file (complete, or interrupted with what was written).
    let partial = gearsfd::record::partial_path(&path);
    let written = rec.finish().map_err(|e| {
        anyhow::anyhow!(
            "recording {} failed: {}; {} complete groups of messages are kept in {}, readable by the recovering reader",
            path.display(),
            e.error,
            e.groups,
            partial.display()
        )
    });
    let outcome = match outcome {
        Ok(o) => o,
        Err(e) => {
            let note = match &written {
                Ok(w) => format!("{} messages kept in {}", w.messages, w.path),
                Err(w) => format!("{w:#}"),
            };
            return Err(anyhow::Error::new(e).context(note));
        }
    };
    let (result, stability) = match outcome {
        Completion::Interrupted => {
            let w = written?;
            eprintln!(
                "gearsfd: interrupted; {} messages kept in {} (status interrupted)",
                w.messages, w.path
            );
            return Ok(Outcome::Interrupted);
        }
        Completion::Done(CaseOutcome::Failed(e)) => {
            let kept = written.as_ref().map(|w| w.path.clone()).unwrap_or_default();
            return Err(anyhow::Error::new(e).context(format!("the case failed (recorded in {kept})")));
        }
        Completion::Done(CaseOutcome::Done { result, stability, .. }) => (result, stability),
    };
    let report = stability.as_ref().map(|p| StabilityReport::of(&cfg, &result, p, MAX_PERIOD));
    match written {
        Ok(w) => {
            print_json(&Output { summary: &result.summary, stability: report.as_ref(), recording: Some(w) })?;
            Ok(Outcome::Complete)
        }
        Err(e) => {
            // the results are printed even when the recording failed
            print_json(&Output { summary: &result.summary, stability: report.as_ref(), recording: None })?;
            Err(e)
        }
    }
}

/// `--out` must not be the configuration file it reads.
fn refuse_input_as_output(out: &Path, input: &Path) -> anyhow::Result<()> {
    let same = match (out.canonicalize(), input.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => out == input,
    };
    if same {
        return Err(Usage(format!(
            "--out {} is the configuration file given with --config: choose another output file",
            out.display()
        ))
        .into());
    }
    Ok(())
}
