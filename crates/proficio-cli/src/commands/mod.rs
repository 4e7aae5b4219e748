//! One module per subcommand.

pub mod evaluate;
pub mod experiment;
pub mod generate;
pub mod prior;
pub mod serve;
pub mod session;
pub mod show;
pub mod simulate;
pub mod solve;
pub mod study;
pub mod update;
pub mod validate;

use std::io::Write;

use crate::failure::Failure;

/// Writes a value as pretty JSON and a newline to standard output.
pub fn print_json<T: serde::Serialize>(value: &T) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    serde_json::to_writer_pretty(&mut out, value).map_err(|e| Failure::Output(e.into()))?;
    writeln!(out)?;
    out.flush()?;
    Ok(())
}

/// Rejects a sample count out of the library's limits, named as its flag.
pub fn check_samples(samples: usize, allow_zero: bool) -> Result<(), Failure> {
    proficio::online::limits::check_samples(samples, allow_zero).map_err(session::usage)
}
