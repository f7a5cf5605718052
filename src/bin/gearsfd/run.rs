//! `gearsfd run`.
use crate::case_args::CaseArgs;
use anyhow::Context;
use gearsfd::config::{DamperKind, InitialState, RunConfig};
use gearsfd::record::{
    Bifurcation, FloquetMethod, FloquetResult, LyapunovHistory, LyapunovResult, RunInfo, SweepDirection,
    install_ctrl_c,
};
use gearsfd::sweep::recording::{Outgoing, Recorder, RecordingSink, case_info, summary_message};
use gearsfd::sweep::stability::FloquetSummary;
use gearsfd::sweep::{CaseSummary, NoSink, Setup, StabilityOptions, StabilityReport, analyse, run_case};
use serde::Serialize;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// Arguments of `gearsfd run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub case: CaseArgs,
    /// System periods analysed and recorded after the transient (overrides output.periods).
    #[arg(long)]
    pub periods: Option<u32>,
    /// Start from the seed's initial state (0.1 in every dimensionless component) instead of the static one.
    #[arg(long)]
    pub seed_initial: bool,
    /// Record the run into an MCAP file; without a value: recordings/run-<rpm>rpm.mcap.
    #[arg(long, num_args = 0..=1, default_missing_value = "")]
    pub out: Option<PathBuf>,
    /// Also analyse stability (motion class, Lyapunov spectrum, Floquet multipliers); recorded with --out.
    #[arg(long)]
    pub stability: bool,
}

#[derive(Serialize)]
struct Output<'a> {
    #[serde(flatten)]
    summary: &'a CaseSummary,
    #[serde(skip_serializing_if = "Option::is_none")]
    stability: Option<&'a StabilityReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    recording: Option<RecordingInfo>,
}

#[derive(Serialize)]
struct RecordingInfo {
    path: String,
    messages: u64,
    messages_per_topic: std::collections::BTreeMap<String, u64>,
    bytes: u64,
    status: &'static str,
}

fn floquet_message(case_id: u32, f: &FloquetSummary) -> FloquetResult {
    FloquetResult {
        case_id,
        method: if f.method == "shooting" { FloquetMethod::Shooting } else { FloquetMethod::SteadyState },
        period_n: f.period_n,
        multipliers_re: f.multipliers.iter().map(|z| z[0]).collect(),
        multipliers_im: f.multipliers.iter().map(|z| z[1]).collect(),
        max_modulus: f.max_modulus,
        bifurcation: match f.bifurcation {
            "saddle_node" => Bifurcation::SaddleNode,
            "period_doubling" => Bifurcation::PeriodDoubling,
            "neimark_sacker" => Bifurcation::NeimarkSacker,
            _ => Bifurcation::None,
        },
        seed_wording: f.bifurcation_label.to_string(),
        orbit_residual: f.residual,
        newton_iterations: f.newton_iterations,
        precision: f.liouville_error,
    }
}

fn lyapunov_message(case_id: u32, r: &StabilityReport) -> LyapunovResult {
    let l = &r.lyapunov;
    LyapunovResult {
        case_id,
        exponents_1_s: l.exponents_1_s.clone(),
        exponents_per_period: l.exponents_per_period.clone(),
        sum_1_s: l.sum_1_s,
        mean_trace_1_s: l.mean_trace_1_s,
        settle_periods: l.settle_periods,
        accumulated_periods: l.periods,
        convergence_1_s: l.spread_1_s.first().copied().unwrap_or(0.0),
        history: LyapunovHistory {
            time_s: l.history.iter().map(|h| h.0).collect(),
            exponents_1_s: l.history.iter().map(|h| h.1.clone()).collect(),
        },
    }
}

pub fn main(a: Args) -> anyhow::Result<()> {
    let (speed, cfg) = a.case.resolve(|t| {
        if let Some(p) = a.periods {
            anyhow::ensure!(p >= 1, "--periods = {p}: must be ≥ 1");
            t.output.periods = p;
        }
        if a.seed_initial {
            t.integrator.initial_state = InitialState::Seed;
        }
        Ok(())
    })?;
    let setup = Setup::new(&cfg)?;
    let stability = |cfg: &RunConfig| -> anyhow::Result<StabilityReport> {
        Ok(analyse(cfg, &setup, speed, true, &StabilityOptions::default())?)
    };
    let Some(out) = a.out.as_ref() else {
        let r = run_case(&cfg, &setup, speed, true, None, &mut NoSink)?;
        let st = if a.stability { Some(stability(&cfg)?) } else { None };
        let o = Output { summary: &r.summary, stability: st.as_ref(), recording: None };
        println!("{}", serde_json::to_string_pretty(&o)?);
        return Ok(());
    };
    let path = if out.as_os_str().is_empty() {
        std::fs::create_dir_all("recordings").context("creating recordings/")?;
        PathBuf::from(format!("recordings/run-{speed}rpm.mcap"))
    } else {
        out.clone()
    };
    let interrupt: Arc<AtomicBool> = install_ctrl_c()?;
    // The program by its name, not its install path: recordings travel between machines.
    let args: Vec<String> = std::iter::once("gearsfd".to_string()).chain(std::env::args().skip(1)).collect();
    let run = RunInfo { command_line: args.join(" "), config_toml: cfg.to_toml() };
    let film = (cfg.damper == DamperKind::Sfd).then(|| cfg.sfd.clone());
    let rec = Recorder::create(&path, &run, Arc::clone(&interrupt), film.clone())?;
    let case_id = 0;
    let period_s = cfg.gears.system_period_s(speed);
    // Whatever happens below, the recorder finishes the file (complete, or interrupted with what was written).
    let result = (|| -> anyhow::Result<(CaseSummary, Option<StabilityReport>)> {
        rec.send(Outgoing::Case(case_info(&cfg, &setup, case_id, speed, true, SweepDirection::None)))
            .map_err(anyhow::Error::msg)?;
        let mut sink =
            RecordingSink::new(&rec, Arc::clone(&interrupt), &cfg, case_id, period_s, film.is_some());
        let r = run_case(&cfg, &setup, speed, true, None, &mut sink)?;
        let points = sink.finish().map_err(anyhow::Error::msg)?;
        let st = if a.stability { Some(stability(&cfg)?) } else { None };
        let class = st.as_ref().map(|s| (s.motion.class, s.motion.period_n, s.lyapunov.lambda_max_1_s));
        if let Some(s) = &st {
            if let Some(f) = &s.floquet {
                rec.send(Outgoing::Floquet(floquet_message(case_id, f))).map_err(anyhow::Error::msg)?;
            }
            rec.send(Outgoing::Floquet(floquet_message(case_id, &s.steady_state_floquet)))
                .map_err(anyhow::Error::msg)?;
            rec.send(Outgoing::Lyapunov(lyapunov_message(case_id, s))).map_err(anyhow::Error::msg)?;
        }
        rec.send(Outgoing::Summary(summary_message(case_id, &r.summary, &points, class)))
            .map_err(anyhow::Error::msg)?;
        Ok((r.summary, st))
    })();
    let written = rec.finish().with_context(|| format!("writing {}", path.display()));
    let interrupted = interrupt.load(std::sync::atomic::Ordering::SeqCst);
    let (summary, st) = match result {
        Ok(x) => x,
        Err(e) => {
            let note = match &written {
                Ok(w) => format!("{} messages kept in {}", w.message_count, path.display()),
                Err(w) => format!("and the recording failed too: {w:#}"),
            };
            return Err(e.context(note));
        }
    };
    let w = written?;
    let o = Output {
        summary: &summary,
        stability: st.as_ref(),
        recording: Some(RecordingInfo {
            path: path.display().to_string(),
            messages: w.message_count,
            messages_per_topic: w.messages_per_topic,
            bytes: std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0),
            status: if interrupted { "interrupted" } else { "complete" },
        }),
    };
    println!("{}", serde_json::to_string_pretty(&o)?);
    Ok(())
}
