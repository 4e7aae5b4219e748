//! `proficio experiment ...`: reproducible experiments with reports.

pub mod bound;
pub mod learning;
pub mod peer;
pub mod search;
pub mod study;

use crate::args::ExperimentCommand;
use crate::failure::Failure;

/// Runs one experiment.
pub fn run(command: &ExperimentCommand) -> Result<(), Failure> {
    match command {
        ExperimentCommand::Bound(args) => bound::run(args),
        ExperimentCommand::Learning(args) => learning::run(args),
        ExperimentCommand::Search(args) => search::run(args),
        ExperimentCommand::Study(args) => study::run(args),
    }
}
