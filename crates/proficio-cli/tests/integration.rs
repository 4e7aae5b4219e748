//! The command's integration tests, in one binary: each file a module, so that
//! they link once and their tests share the cores.

#[path = "cli.rs"]
mod cli;
mod common;
#[path = "learning_cli.rs"]
mod learning_cli;
#[path = "peer_cli.rs"]
mod peer_cli;
#[path = "serve_cli.rs"]
mod serve_cli;
#[path = "session_cli.rs"]
mod session_cli;
#[path = "solve.rs"]
mod solve;
#[path = "study_cli.rs"]
mod study_cli;
