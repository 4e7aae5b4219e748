//! The library's integration tests, in one binary: each file a module, so that
//! they link once and their tests share the cores (as separate binaries they ran
//! one after another, each waiting for its slowest test).

#[path = "bound.rs"]
mod bound;
#[path = "clark_paper.rs"]
mod clark_paper;
mod common;
#[path = "exact.rs"]
mod exact;
#[path = "exploration.rs"]
mod exploration;
#[path = "grid.rs"]
mod grid;
#[path = "learning.rs"]
mod learning;
#[path = "montecarlo.rs"]
mod montecarlo;
#[path = "online.rs"]
mod online;
#[path = "robustness.rs"]
mod robustness;
#[path = "search.rs"]
mod search;
#[path = "timing.rs"]
mod timing;
