//! What runs a sweep: one chain at a time ([`continuation`], generic over the system), the gear model's
//! points ([`gear`]), the schedule over threads ([`schedule`], the only module that knows about threads),
//! the refinement of events by bisection along a family ([`refine`]), the recorded study ([`study`]),
//! stability maps over one configuration key ([`map`]), the merge of a map's shards ([`merge`]) and the
//! basins of attraction along a parameter by global continuation ([`basins`], whose samples run on the
//! schedule's workers). What the results mean — the plan, the point summaries, the sweep rules, the
//! `/sweep` and `/map` messages — is `crate::results`.

pub mod basins;
pub mod continuation;
pub mod gear;
pub mod map;
pub mod merge;
pub mod refine;
pub mod schedule;
pub mod study;
