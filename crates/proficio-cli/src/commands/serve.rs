//! `proficio serve`: the operator console (`proficio_console`).

use crate::args::ServeArgs;
use crate::failure::Failure;

/// Serves until SIGTERM or Ctrl-C; the console checks the flags and the
/// address (`ServeError::Setup`, exit 2).
pub fn run(args: &ServeArgs) -> Result<(), Failure> {
    proficio_console::run(proficio_console::ServeOptions {
        db: args.db.clone(),
        addr: args.addr,
        token: args.token.clone(),
        time_limit: args.time_limit,
        quiet: args.quiet,
    })
    .map_err(|e| match e {
        proficio_console::ServeError::Setup(message) => Failure::Usage(message),
        proficio_console::ServeError::Serve(message) => Failure::Failed(message),
    })
}
