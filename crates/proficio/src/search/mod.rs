//! Building schedules.
//!
//! - [`objective`]: `z = z1 + lambda * z2` and robustness, one function per term.
//! - [`greedy`]: the earliest-deadline-first list heuristic, a good start for
//!   any search and the schedule used by the evaluation experiments.
//! - [`evolution`]: the evolutionary search, with the method/state/executor
//!   split that lets another method sit beside it.
//! - [`solve`]: the search as the front ends run it (start, pins, options,
//!   the schedule file out).
//! - [`exact`]: exact optima of deterministic problems (exhaustive enumeration
//!   for tiny instances, a MILP through good_lp and microlp), the baseline.
//! - [`cp`]: a constraint-programming engine (pumpkin) on a
//!   deterministic surrogate: exact optima, warm starts and LNS repair.

pub mod cp;
pub mod evolution;
pub mod exact;
pub mod greedy;
pub mod objective;
pub mod screen;
pub mod solve;
