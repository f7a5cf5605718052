//! gearsfd — nonlinear dynamics of a two-stage spur-gear transmission supported by squeeze-film dampers.
pub mod analysis;
pub mod case;
pub mod config;
pub mod integrate;
pub mod model;
pub mod produce;
pub mod record;
pub mod sfd;
pub mod sweep;
