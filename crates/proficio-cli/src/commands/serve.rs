//! `proficio serve`: the operator console (`proficio_console`).

use crate::args::ServeArgs;
use crate::failure::Failure;

/// Serves until Ctrl-C; the console checks the flags (`ServeError::Setup`).
pub fn run(args: &ServeArgs) -> Result<(), Failure> {
    proficio_console::run(proficio_console::ServeOptions {
        db: args.db.clone(),
        addr: args.addr,
        token: args.token.clone(),
        time_limit: args.time_limit,
    })
    .map_err(|e| match e {
        proficio_console::ServeError::Setup(message) => Failure::Usage(message),
        proficio_console::ServeError::Serve(message) => {
            Failure::Output(std::io::Error::other(message))
        }
    })
}
