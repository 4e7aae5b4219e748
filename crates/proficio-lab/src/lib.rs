//! proficio's experiments and reports.
//!
//! The library crate `proficio` computes; this crate runs the paper's experiments
//! on it and writes what they found as a report folder (`report.md`,
//! `results.csv`, SVG charts). It is the one house of the experiments that more
//! than one front end runs: the command line's `proficio experiment ...` and
//! `proficio study analyze --out`, and the Python package. A front end parses its
//! arguments into an experiment's settings ([`bound::BoundExperiment`],
//! [`learning::LearningExperiment`], [`search::SearchExperiment`],
//! [`study::StudyExperiment`]), passes a [`Progress`] to show how far it has
//! come, and maps a [`LabError`] to its own way of failing.
//!
//! Unlike `proficio`, this crate does file I/O (a report is a folder of files)
//! and may start an outside program (the CP-SAT peer, [`peer`]); it holds no
//! algorithm of scheduling, learning or statistics itself: those are the
//! library's.

pub mod bound;
pub mod chart;
pub mod learning;
pub mod peer;
pub mod power;
pub mod report;
pub mod search;
pub mod study;
pub mod study_report;

use std::fmt;

use proficio::InputError;

/// Why an experiment or a report failed.
#[derive(Debug)]
pub enum LabError {
    /// An input file that is not valid: names the file, the place and the reason.
    Input {
        /// The file as the user named it (`-` is standard input).
        file: String,
        /// What is wrong, and where.
        error: InputError,
    },
    /// A file or folder that cannot be read or created.
    Unreadable {
        /// The file as named.
        file: String,
        /// The reason.
        error: std::io::Error,
    },
    /// A setting that makes no sense; the message names the setting as the
    /// command line spells it (`--problems`), which is how users meet it.
    Usage(String),
    /// Writing the report failed.
    Output(std::io::Error),
    /// An outside program the experiment needs could not run or failed.
    External {
        /// The command line, as a user would type it.
        command: String,
        /// What went wrong: the program's standard error, or why it did not start.
        detail: String,
    },
}

impl LabError {
    /// Whether the error is the user's (bad settings or input, a missing outside
    /// program) rather than the machine's (a report that could not be written).
    pub fn is_usage(&self) -> bool {
        !matches!(self, LabError::Output(_))
    }
}

impl fmt::Display for LabError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = |file: &str| {
            if file == "-" {
                "<stdin>".to_string()
            } else {
                file.to_string()
            }
        };
        match self {
            LabError::Input { file, error } => write!(f, "{}: {error}", name(file)),
            LabError::Unreadable { file, error } => {
                write!(f, "{}: cannot read: {error}", name(file))
            }
            LabError::Usage(message) => f.write_str(message),
            LabError::Output(error) => write!(f, "cannot write output: {error}"),
            LabError::External { command, detail } => {
                write!(f, "`{command}` failed: {}", detail.trim_end())
            }
        }
    }
}

impl std::error::Error for LabError {}

impl From<std::io::Error> for LabError {
    fn from(error: std::io::Error) -> Self {
        LabError::Output(error)
    }
}

/// Attaches a file name to a library error.
pub fn in_file(file: &str) -> impl Fn(InputError) -> LabError + '_ {
    move |error| LabError::Input {
        file: file.to_string(),
        error,
    }
}

/// How an experiment tells its caller how far it has come: a front end shows
/// it (the command line as a progress bar), or ignores it ([`Silent`]).
///
/// Experiments advance from worker threads, hence `Sync`.
pub trait Progress: Sync {
    /// The work begins: `total` steps, each one of `unit` (`"problems"`,
    /// `"sessions"`...).
    fn begin(&self, total: u64, unit: &'static str);
    /// What is being done now, in a few words.
    fn message(&self, text: &str);
    /// One step is done.
    fn advance(&self);
    /// The work is over.
    fn finish(&self);
    /// A line for the user: what was written, or a slow step that begins
    /// (creating the CP-SAT peer's environment).
    fn note(&self, text: &str);
}

/// Progress that nobody watches.
#[derive(Clone, Copy, Debug, Default)]
pub struct Silent;

impl Progress for Silent {
    fn begin(&self, _: u64, _: &'static str) {}
    fn message(&self, _: &str) {}
    fn advance(&self) {}
    fn finish(&self) {}
    fn note(&self, _: &str) {}
}
