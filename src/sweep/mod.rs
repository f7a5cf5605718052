//! Speed sweeps: plans of continuation chains, one chain at a time, scheduled over threads, and the
//! sweep-level events.
