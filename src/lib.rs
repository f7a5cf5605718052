//! gearsfd — nonlinear dynamics of a two-stage spur-gear transmission supported by squeeze-film dampers.
//!
//! # A tour of the layers
//!
//! Each layer names only the layers above it in this list (checked by `tests/architecture.rs`):
//!
//! | layer | what it is |
//! |---|---|
//! | [`vocab`] | the shared words: one enum per concept (motion class, sweep direction, damper kind) |
//! | [`integrate`], [`sfd`] | ODE problems and steppers (RK4, Dormand–Prince) with one driver loop; the squeeze-film Reynolds FEM |
//! | [`analysis`] | generic dynamics: tangent systems, Lyapunov spectra (QR), Floquet multipliers, shooting, bifurcation branches (arclength continuation), Poincaré sections, spectra, reference systems |
//! | [`model`] | the 8-DOF gear model (seed §2.2 with its corrections) on top of `integrate` and `sfd` |
//! | [`record`] | the MCAP recording: message types mirroring `schemas/`, writer, streaming and recovering readers |
//! | [`config`] | the only TOML-aware code: presets and validated run configurations |
//! | [`results`] | what a recording means: plans, point summaries, the sweep rules, the plan-level messages, the class decision — shared by the producer and the readers |
//! | [`case`] | one case: transient and analysis window (a core generic over the system), stability of a finished case |
//! | [`produce`] | results → messages; the recording lifecycle; the one function that runs a recorded case |
//! | [`sweep`] | continuation chains, threads, refinement, studies, maps and their merge |
//!
//! The producer `gearsfd` (`src/bin`) and the readers (`gearsfd-analyze`, `gearsfd-replay`) are thin: a
//! reader names only `record`, `results`, `analysis`, `config` and `vocab`, so whatever it concludes
//! from a file it concludes with the producer's own rules.
//!
//! # A run
//!
//! One case of the gear model at 8000 rpm with the embedded default set, its transient and window, no
//! output sink:
//!
//! ```
//! use gearsfd::case::{CaseSpec, Completion, Interrupt, NoSink, Setup, run_case};
//! use gearsfd::config::presets;
//!
//! let mut cfg = presets::get("default")?;
//! cfg.output.window_periods = 4;
//! cfg.output.recorded_periods = 0;
//! let setup = Setup::new(&cfg)?;
//! let spec = CaseSpec::single(&cfg, &setup, 8000.0);
//! let Completion::Done(r) = run_case(&cfg, &setup, &spec, &mut NoSink, &Interrupt::never())? else {
//!     unreachable!("never interrupted")
//! };
//! assert!(r.summary.ppv_um["x1_m"] > 0.0);
//! assert_eq!(r.poincare.len(), 4);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # A Lyapunov spectrum
//!
//! The Lorenz system's exponents by QR re-orthonormalisation (Benettin et al. 1980); λ1 ≈ 0.9056 and
//! Σλ = −(σ + 1 + β) (Sprott 2003):
//!
//! ```
//! use gearsfd::analysis::reference::Lorenz;
//! use gearsfd::analysis::{LyapunovSettings, lyapunov_spectrum};
//!
//! let mut settings = LyapunovSettings::new(0.5, 400);
//! settings.settle_intervals = 40;
//! let s = lyapunov_spectrum(&mut Lorenz::default(), 0.0, &[1.0, 1.0, 1.0], &settings)?;
//! assert!((s.max() - 0.9056).abs() < 0.1, "λ1 = {}", s.max());
//! assert!((s.sum + 10.0 + 1.0 + 8.0 / 3.0).abs() < 1e-6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Reading a recording
//!
//! The reference run's case, and its point as the plan-level results see it (the function every reader
//! and the producer share):
//!
//! ```
//! use gearsfd::record::{AnyMessage, Reader};
//! use gearsfd::results::point::PointMessages;
//! use gearsfd::vocab::MotionClass;
//!
//! let r = Reader::open("recordings/reference/run-8000rpm.mcap")?;
//! let case = r.case(0)?.expect("the run's case");
//! assert_eq!(case.speed_rpm, 8000.0);
//! let group = vec![
//!     AnyMessage::Case(case),
//!     AnyMessage::Poincare(r.poincare(0)?.expect("its section")),
//!     AnyMessage::Summary(r.summary(0)?.expect("its summary")),
//! ];
//! let point = PointMessages::of(&group).point().expect("a finished point");
//! assert_eq!(point.summary.class, MotionClass::Periodic);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
pub mod analysis;
pub mod case;
pub mod config;
pub mod integrate;
pub mod model;
pub mod produce;
pub mod record;
pub mod results;
pub mod sfd;
pub mod sweep;
pub mod vocab;
