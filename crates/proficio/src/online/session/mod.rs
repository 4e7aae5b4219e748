//! A session: the paper's rounds loop as one serialisable value.
//!
//! A [`Session`] holds a round template (a problem whose jobs, precedences and
//! deadlines repeat every round), the strategy, the number of rounds, every
//! round so far (schedule, announcement, what was expected, and once recorded
//! the observed times and makespan), and every agent's current skills with
//! their learning state. Each round is the paper's loop: *estimate* (the
//! skills), *search* (the strategy's objective, bounded by generations so the
//! same session gives the same schedules), *execute* (outside: people, or
//! [`super::team::Team`]), *observe* ([`Session::record`]), *update* (every
//! observed skill re-estimated, practice carried forward, and the next round
//! planned).
//!
//! The value is plain data plus the validated problem of the current skills
//! and each round's validated schedule: [`Session::to_json`]
//! writes the versioned document of `FORMAT.md` ("Session file"), and
//! [`Session::from_json`] reads and checks it, so a file, a database row or a
//! server's memory can keep it, and a session read back continues exactly as
//! the one that was written. [`Session::record`] works on a copy and replaces
//! the session only when everything succeeded: a bad round of times leaves it
//! unchanged.
//!
//! The module is split by concern:
//!
//! - `document`: the session document's types ([`SessionFile`], [`RoundEntry`],
//!   [`Settings`], ...), the inputs of a round's changes ([`JobProgress`],
//!   [`RoundChoice`]) and the checks of the settings.
//! - `lifecycle`: starting a session, reading one back, and every change to
//!   it ([`Session::record`], [`Session::choose`], [`Session::replan`]).
//! - `conditioned`: the open round conditioned on what has happened in it
//!   ([`Conditioned`]), which re-plans search and a live round reads its
//!   expectations from, and the changes of a running round's schedule
//!   ([`Session::adopt_replan`], [`Session::run_by`]).
//! - `planning`: planning a round (the exploiting schedule, the strategy's
//!   own, posterior sampling over the rounds that remain) and what it is
//!   expected to achieve.
//! - `across_tasks`: learning across tasks (each person's priors informed by
//!   their other tasks).
//! - `times`: a round's recorded times matched to its jobs ([`match_times`]).
//! - `progress`: each person's learning so far, for plots
//!   ([`Session::skill_progress`], [`Session::people_progress`]).
//! - `rows`: the recorded rounds as study rows ([`study_rows`]).

mod across_tasks;
mod conditioned;
mod document;
mod lifecycle;
mod planning;
mod progress;
mod rows;
mod times;

pub use across_tasks::informed_states;
pub use conditioned::{Conditioned, Conditioning};
pub use document::{
    DEFAULT_GENERATIONS, DEFAULT_POPULATION, Expected, JobProgress, RoundChoice, RoundEntry,
    SESSION_VERSION, SessionConfig, SessionFile, Settings,
};
pub use planning::{MAX_HORIZON_JOBS, moved_jobs};
pub use progress::{ObservedRepetition, SkillProgress};
pub use rows::study_rows;
pub use times::{RecordedTime, match_times};

use crate::error::InputError;
use crate::learning::Estimator;
use crate::model::Problem;
use crate::online::strategy::Strategy;
use crate::schedule::Schedule;

/// A session: its document and the validated values it plans with (the
/// problem of its current skills, each round's schedule).
///
/// The validated values are not serialised: [`Session::from_file`] rebuilds
/// them from the document it checks, and every change keeps them and the
/// document in step, so that nothing re-reads the document while the session
/// runs.
#[derive(Clone, Debug)]
pub struct Session {
    file: SessionFile,
    strategy: Strategy,
    estimator: Estimator,
    /// The template's jobs with the current skills.
    problem: Problem,
    /// Each round's schedule (the one it runs by), in `file.history`'s order.
    schedules: Vec<Schedule>,
}

/// An [`InputError::Invalid`] at `place`: what every check of a session reports.
fn invalid(place: impl Into<String>, message: impl Into<String>) -> InputError {
    InputError::Invalid {
        place: place.into(),
        message: message.into(),
    }
}

/// Prefixes an error's place with the field it was found in.
fn nest(prefix: &str, error: InputError) -> InputError {
    match error {
        InputError::Shape { place, message } => InputError::Shape {
            place: format!("{prefix}.{place}"),
            message,
        },
        InputError::UnknownReference { place, what, name } => InputError::UnknownReference {
            place: format!("{prefix}.{place}"),
            what,
            name,
        },
        InputError::OutOfRange {
            place,
            value,
            expected,
        } => InputError::OutOfRange {
            place: format!("{prefix}.{place}"),
            value,
            expected,
        },
        InputError::Invalid { place, message } => InputError::Invalid {
            place: format!("{prefix}.{place}"),
            message,
        },
        other => invalid(prefix, other.to_string()),
    }
}

impl Session {
    /// The session document as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&self.file).expect("a session serialises")
    }

    /// The session document.
    pub fn file(&self) -> &SessionFile {
        &self.file
    }

    /// The strategy.
    pub fn strategy(&self) -> Strategy {
        self.strategy
    }

    /// The number of rounds.
    pub fn rounds(&self) -> u32 {
        self.file.rounds
    }

    /// The current round, from 1: the open one, or the last when finished.
    pub fn round(&self) -> u32 {
        self.file.history.last().map_or(1, |r| r.round)
    }

    /// Whether every round has its times.
    pub fn is_finished(&self) -> bool {
        self.file.history.len() == self.file.rounds as usize
            && self.file.history.iter().all(|r| r.times.is_some())
    }

    /// The open round, if any.
    pub fn current(&self) -> Option<&RoundEntry> {
        self.file.history.last().filter(|r| r.times.is_none())
    }

    /// Every round so far, the open one last.
    pub fn history(&self) -> &[RoundEntry] {
        &self.file.history
    }

    /// The problem of the current round: the template's jobs with the current skills.
    pub fn problem(&self) -> &Problem {
        &self.problem
    }

    /// The schedule of round `round` (from 1), validated against the template.
    pub fn schedule_of(&self, round: u32) -> Option<Schedule> {
        self.schedules
            .get((round as usize).checked_sub(1)?)
            .cloned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::{FORMAT_VERSION, ObservationEntry, ObservationsFile};
    use crate::online::strategy::PAPER_LAMBDA;
    use crate::search::greedy::earliest_deadline_first;

    fn session() -> Session {
        let template = crate::parse::from_text(crate::bundled::LEGO_CELL).unwrap();
        let config = SessionConfig {
            strategy: Strategy::Custom,
            rounds: 3,
            seed: 4,
            name: None,
            settings: Settings {
                generations: 30,
                ..Settings::default()
            },
        };
        Session::new(template, config).unwrap()
    }

    /// The held schedules are those of the document, here and once read back.
    fn assert_in_step(session: &Session, what: &str) {
        let read = Session::from_json(&session.to_json()).unwrap();
        assert_eq!(session.schedules.len(), session.history().len(), "{what}");
        for (i, entry) in session.history().iter().enumerate() {
            let parsed = Schedule::from_file(session.problem(), &entry.schedule).unwrap();
            assert_eq!(session.schedules[i], parsed, "{what}, round {}", i + 1);
            assert_eq!(
                read.schedules[i],
                parsed,
                "{what}, read back, round {}",
                i + 1
            );
        }
    }

    /// Every job of the open round taking `duration`, in the schedule's order.
    fn times(session: &Session, duration: f64) -> ObservationsFile {
        let problem = session.problem();
        let schedule = session.schedule_of(session.round()).unwrap();
        let observations = schedule
            .lists()
            .iter()
            .enumerate()
            .flat_map(|(a, list)| list.iter().map(move |&job| (a, job)))
            .map(|(a, job)| ObservationEntry {
                agent: problem.agents()[a].name.clone(),
                task: problem.task(problem.job(job).task).name.clone(),
                duration,
                job: Some(problem.job(job).name.clone()),
                finish: None,
            })
            .collect();
        ObservationsFile {
            version: FORMAT_VERSION,
            round: None,
            observations,
        }
    }

    #[test]
    fn the_held_schedules_follow_every_change_of_the_document() {
        let mut session = session();
        assert_in_step(&session, "new");
        let start = earliest_deadline_first(session.problem());
        let file = start.to_file(session.problem());
        session.choose(RoundChoice::Schedule(file)).unwrap();
        assert_in_step(&session, "a chosen schedule");
        // The first job of the longest list overran by far: the rest may move.
        let schedule = session.schedule_of(1).unwrap();
        let list = schedule.lists().iter().max_by_key(|l| l.len()).unwrap();
        let progress = [JobProgress {
            job: session.problem().job(list[0]).name.clone(),
            start: 0.0,
            duration: Some(5000.0),
        }];
        assert!(
            session.replan(5000.0, &progress).unwrap(),
            "the overrun moves work"
        );
        assert_in_step(&session, "re-planned");
        session.record(1, &times(&session, 60.0)).unwrap();
        assert_in_step(&session, "round 1 recorded");
        session.choose(RoundChoice::Lambda(PAPER_LAMBDA)).unwrap();
        assert_in_step(&session, "a chosen weight");
        // A refused record changes neither the document nor what it holds.
        assert!(session.record(2, &times(&session, -1.0)).is_err());
        assert_in_step(&session, "refused times");
        session.record(2, &times(&session, 50.0)).unwrap();
        session.record(3, &times(&session, 40.0)).unwrap();
        assert_in_step(&session, "finished");
    }
}
