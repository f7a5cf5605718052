//! gearsfd — nonlinear dynamics of a two-stage spur-gear transmission supported by squeeze-film dampers.
pub mod integrate;
/// `sfd`: squeeze-film damper film forces (Reynolds FEM, cavitation models, fast evaluator); pure SI physics.
pub mod sfd;
