//! gearsfd — nonlinear dynamics of a two-stage spur-gear transmission supported by squeeze-film dampers.
pub mod integrate;
pub mod record;
