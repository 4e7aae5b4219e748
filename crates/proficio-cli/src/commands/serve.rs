//! `proficio serve`: the operator console (`proficio_console`).

use crate::args::ServeArgs;
use crate::failure::Failure;

/// Checks the flags, then serves until Ctrl-C.
pub fn run(args: &ServeArgs) -> Result<(), Failure> {
    proficio_console::check_bind(args.addr, args.token.as_deref()).map_err(Failure::Usage)?;
    if !(args.time_limit.is_finite() && args.time_limit > 0.0) {
        return Err(Failure::Usage(format!(
            "--time-limit must be a positive number of seconds, found {}",
            args.time_limit
        )));
    }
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
