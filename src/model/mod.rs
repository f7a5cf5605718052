//! The two-stage spur-gear transmission on squirrel-cage supports with dampers (seed §2.2).
//!
//! - [`params`]: SI parameters, derived quantities (base radii, ωn, mesh frequencies, system period);
//! - [`reduced`]: the 16-state dimensionless model of seed Eqs. (16)–(23), corrected (docs/model.md), with its
//!   analytic Jacobian — the model every analysis runs on;
//! - [`physical`]: an independent 9-DOF physical-coordinate form (seed Eqs. (3)–(11)) kept as a test oracle;
//! - [`support`]: the film-force trait through which dampers plug in;
//! - [`modes`]: linearised natural frequencies and decay rates.

pub mod modes;
pub mod params;
pub mod physical;
pub mod reduced;
pub mod support;
mod trig;

pub use params::{Equations, GearParams, Harmonics};
pub use reduced::{DIM, GearRotor, MeshState, STATE_NAMES};
pub use support::{Journal, LinearDamper, SupportError, SupportForce, SupportForceValue};
