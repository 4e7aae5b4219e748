//! Typed errors for everything that can be wrong with an input.
//!
//! Every variant names the place in the file (a JSON path such as
//! `jobs[3].task`, or `agents` for a whole list) and what is wrong; the binary
//! prefixes the file name. The library never sees file names: it parses text.

use thiserror::Error;

/// Why an input (problem, schedule or observations) was rejected.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum InputError {
    /// The text is empty or only white space.
    #[error("the file is empty (expected a JSON object)")]
    Empty,
    /// The text is not valid JSON (malformed or truncated).
    #[error("line {line}, column {column}: invalid JSON: {message}")]
    Syntax {
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// What the JSON parser expected.
        message: String,
    },
    /// Valid JSON of the wrong shape: a missing or unknown field, a wrong type,
    /// a number out of range for its type.
    #[error("{place}: {message}")]
    Shape {
        /// JSON path of the offending value.
        place: String,
        /// The reason.
        message: String,
    },
    /// A `version` other than the one this build reads.
    #[error("version: unsupported format version {found} (this proficio reads version 1)")]
    Version {
        /// The version found, as written.
        found: String,
    },
    /// Two entries of one list share an id.
    #[error("{place}: duplicate {what} `{id}` (already at {first})")]
    DuplicateId {
        /// Where the second occurrence is.
        place: String,
        /// Agent, job, skill, ...
        what: &'static str,
        /// The repeated id.
        id: String,
        /// Where the first occurrence is.
        first: String,
    },
    /// A reference to an agent, task or job that the problem does not define.
    #[error("{place}: unknown {what} `{name}`")]
    UnknownReference {
        /// Where the reference is.
        place: String,
        /// Agent, task or job.
        what: &'static str,
        /// The name referred to.
        name: String,
    },
    /// A job whose task no agent has a skill for.
    #[error("{place}: no agent is skilled for task `{task}` of job `{job}`")]
    NoSkilledAgent {
        /// Where the job is.
        place: String,
        /// The job's id.
        job: String,
        /// The task's name.
        task: String,
    },
    /// A number outside its allowed range.
    #[error("{place}: {value} is out of range: {expected}")]
    OutOfRange {
        /// Where the number is.
        place: String,
        /// The value found.
        value: f64,
        /// The allowed range, in words.
        expected: String,
    },
    /// Any other inconsistency within one entry.
    #[error("{place}: {message}")]
    Invalid {
        /// Where the entry is.
        place: String,
        /// The reason.
        message: String,
    },
    /// The precedence graph has a cycle.
    #[error("precedence: the precedences form a cycle: {}", cycle_text(.jobs))]
    PrecedenceCycle {
        /// The jobs on the cycle, in order (the first is not repeated).
        jobs: Vec<String>,
    },
    /// A job that is in no agent's list.
    #[error("agents: job `{job}` is in no agent's list")]
    JobMissing {
        /// The job's id.
        job: String,
    },
    /// A job listed twice in a schedule.
    #[error("{place}: job `{job}` is listed twice (also at {first})")]
    JobListedTwice {
        /// Where the second occurrence is.
        place: String,
        /// The job's id.
        job: String,
        /// Where the first occurrence is.
        first: String,
    },
    /// A job on an agent without the skill for its task.
    #[error("{place}: agent `{agent}` has no skill for task `{task}` of job `{job}`")]
    NotSkilled {
        /// Where the job is listed.
        place: String,
        /// The agent's id.
        agent: String,
        /// The job's id.
        job: String,
        /// The task's name.
        task: String,
    },
    /// Agent orders that contradict the precedences.
    #[error(
        "agents: the agent orders contradict the precedences, a cycle through order and precedence: {}",
        cycle_text(.jobs)
    )]
    OrderCycle {
        /// The jobs on the cycle, in order (the first is not repeated).
        jobs: Vec<String>,
    },
}

impl InputError {
    /// A reference at `place` to the `what` (agent, task or job) `name`,
    /// which the problem does not define.
    pub(crate) fn unknown_reference(place: String, what: &'static str, name: String) -> Self {
        InputError::UnknownReference { place, what, name }
    }
}

fn cycle_text(jobs: &[String]) -> String {
    let mut text: Vec<String> = jobs.iter().map(|j| format!("`{j}`")).collect();
    if let Some(first) = text.first().cloned() {
        text.push(first);
    }
    text.join(" -> ")
}

/// Rejects a number that is not finite or below zero.
pub(crate) fn check_non_negative(place: impl Into<String>, value: f64) -> Result<f64, InputError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(InputError::OutOfRange {
            place: place.into(),
            value,
            expected: "must be a finite number >= 0".into(),
        })
    }
}
