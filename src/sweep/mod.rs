//! Speed sweeps: the plan (chains of speed × direction × damper, case ids fixed up front), one chain at a
//! time ([`continuation`], generic over the system), the schedule over threads ([`schedule`], the only
//! module that knows about threads), and the sweep-level events ([`events`]).

pub mod continuation;
pub mod events;
pub mod gear;
pub mod plan;
pub mod schedule;
pub mod study;
