//! What a recording means, in one place shared by the producer and every reader.
//!
//! - [`plan`]: the plan a sweep, study or map carries (chains, case ids, per-speed options, shards, the
//!   plan digest);
//! - [`point`]: a finished point as the plan-level results see it ([`point::PointSummary`] and the
//!   `/map` cell), built by one function from typed facts the producer computed or a reader decoded;
//! - [`rules`]: the pure sweep rules (class ranges, chaotic and bistable ranges, jumps, bifurcation
//!   events, maxima);
//! - [`messages`]: the plan-level messages (`/sweep` per twin group, `/map`);
//! - [`class`]: the motion-class decision from a point's evidence;
//! - [`modes`]: critical speeds from a recorded `/modes` message.
//!
//! `results` names `vocab`, `record`, `analysis` and `config` only (tests/architecture.rs): it never
//! integrates, so a reader of a recording needs nothing of the model to reproduce what the producer
//! concluded.

pub mod class;
pub mod messages;
pub mod modes;
pub mod plan;
pub mod point;
pub mod rules;
