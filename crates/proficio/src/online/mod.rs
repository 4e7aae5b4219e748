//! The online coordination loop: sessions of rounds, exploration strategies,
//! a simulated team, and re-planning within a round.
//!
//! - [`strategy`]: `exploit`, `explore-exploit`, `annealed` and `thompson`,
//!   the robot's announcements, and how `lambda` scales with the makespan.
//! - [`session`]: [`Session`], the rounds loop as one serialisable value that
//!   every front end drives (the command line, a server, Python).
//! - [`live`]: a round driven by events as the team works, re-planned while
//!   it runs and recorded from its events ([`live::LiveRound`]).
//! - [`horizon`]: the rounds that remain as one problem, for planning over them.
//! - [`team`]: a simulated team whose true curves are hidden from the session.
//! - [`simulate`](mod@simulate): one session scheduling a simulated team, as a trace;
//!   re-planning within a round.
//! - [`experiment`]: the paper's between-subjects study in simulation.

pub mod experiment;
pub mod horizon;
pub mod limits;
pub mod live;
pub mod session;
pub mod simulate;
pub mod strategy;
pub mod team;

pub use limits::{MAX_GENERATIONS, MAX_ROUNDS, SettingError};
pub use session::{RoundChoice, RoundEntry, Session, SessionConfig, SessionFile, Settings};
pub use simulate::{SimulationConfig, Trace, simulate};
pub use strategy::{PAPER_LAMBDA, Strategy};
pub use team::{Team, TeamConfig};
