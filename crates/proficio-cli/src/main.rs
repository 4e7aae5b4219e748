//! The `proficio` command: argument parsing, files, tables and charts around
//! the `proficio` library. See `proficio --help`.

mod args;
mod commands;
mod failure;
mod input;
mod render;

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;

use crate::args::{Cli, Command};

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Generate(a) => commands::generate::run(a),
        Command::Validate(a) => commands::validate::run(a),
        Command::Evaluate(a) => commands::evaluate::run(a),
        Command::Show(a) => commands::show::run(a),
        Command::Prior(a) => commands::prior::run(a),
        Command::Update(a) => commands::update::run(a),
        Command::Solve(a) => commands::solve::run(a),
        Command::Simulate(a) => commands::simulate::run(a),
        Command::Session(c) => commands::session::run(c),
        Command::Experiment(e) => commands::experiment::run(e),
        Command::Study(s) => commands::study::run(s),
        Command::Serve(a) => commands::serve::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) if failure.is_broken_pipe() => ExitCode::SUCCESS,
        Err(failure) => {
            let mut stderr = std::io::stderr().lock();
            let _ = writeln!(stderr, "proficio: error: {failure}");
            ExitCode::from(failure.exit_status())
        }
    }
}
