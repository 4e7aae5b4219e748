//! Errors of the command and their exit statuses (`FORMAT.md`: 2 for invalid
//! input, 1 for anything else).

use std::fmt;

use proficio::InputError;

/// Why a command failed.
#[derive(Debug)]
pub enum Failure {
    /// A file that is not valid input: names the file, the place and the reason.
    Input {
        /// The file as the user named it (`-` is standard input).
        file: String,
        /// What is wrong, and where.
        error: InputError,
    },
    /// A file that cannot be read.
    Unreadable {
        /// The file as named.
        file: String,
        /// The reason.
        error: std::io::Error,
    },
    /// A flag value that makes no sense.
    Usage(String),
    /// Writing the output failed.
    Output(std::io::Error),
    /// The work itself failed after it started (a server that stopped
    /// serving): the message says why.
    Failed(String),
    /// An outside program the command needs could not run or failed.
    External {
        /// The command line, as a user would type it.
        command: String,
        /// What went wrong: the program's standard error, or why it did not start.
        detail: String,
    },
    /// Several inputs were invalid (already reported one by one).
    Reported {
        /// How many.
        count: usize,
    },
}

impl Failure {
    /// The exit status for this failure.
    pub fn exit_status(&self) -> u8 {
        match self {
            Failure::Input { .. }
            | Failure::Unreadable { .. }
            | Failure::Usage(_)
            | Failure::External { .. }
            | Failure::Reported { .. } => 2,
            Failure::Output(_) | Failure::Failed(_) => 1,
        }
    }

    /// A closed pipe on standard output (`proficio ... | head`) is not an error.
    pub fn is_broken_pipe(&self) -> bool {
        matches!(self, Failure::Output(e) if e.kind() == std::io::ErrorKind::BrokenPipe)
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::Input { file, error } => write!(f, "{}: {error}", display_name(file)),
            Failure::Unreadable { file, error } => {
                write!(f, "{}: cannot read: {error}", display_name(file))
            }
            Failure::Usage(message) | Failure::Failed(message) => f.write_str(message),
            Failure::Output(error) => write!(f, "cannot write output: {error}"),
            Failure::External { command, detail } => {
                write!(f, "`{command}` failed: {}", detail.trim_end())
            }
            Failure::Reported { count } => {
                write!(
                    f,
                    "{count} invalid file{}",
                    if *count == 1 { "" } else { "s" }
                )
            }
        }
    }
}

impl From<std::io::Error> for Failure {
    fn from(error: std::io::Error) -> Self {
        Failure::Output(error)
    }
}

/// How a file argument is named in messages.
pub fn display_name(file: &str) -> &str {
    if file == "-" { "<stdin>" } else { file }
}
