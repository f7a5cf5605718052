//! Speed sweeps: the plan (chains of speed × direction × damper, case ids fixed up front; shards), one
//! chain at a time ([`continuation`], generic over the system), the schedule over threads ([`schedule`],
//! the only module that knows about threads), the sweep-level events ([`events`]), the recorded study
//! ([`study`]), stability maps over one configuration key ([`map`]) and the merge of a map's shards
//! ([`merge`]).

pub mod continuation;
pub mod events;
pub mod gear;
pub mod map;
pub mod merge;
pub mod plan;
pub mod schedule;
pub mod study;
