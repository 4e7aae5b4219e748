//! Live rounds: a session's open round driven by events as the team works,
//! re-planned while it runs, and recorded from its events at the end.
//!
//! The paper's algorithm is online: it may "change assignments in real time
//! to adapt to the needs" of the team. A [`LiveRound`] is the value beside a
//! [`Session`] that lets a real cell do so: a serialisable document (the
//! round, whether its clock runs, the event log with each event's client id,
//! the re-plans made) that every front end drives with explicit times (the
//! library reads no clock):
//!
//! - [`LiveRound::start`] starts the round's clock; times are seconds from it.
//! - [`LiveRound::apply`] checks an event (a job started or finished) against
//!   the round as it stands, logs it and, when the team departs from the plan
//!   (a job started out of its order or by another agent), makes the session's
//!   schedule follow ([`Session::run_by`]). It returns what the event calls
//!   for: whether to re-plan and why ([`Decision`]), and whether the round is
//!   complete. A repeated client id is applied once.
//! - A re-plan is two steps, so that a front end runs the search where it may
//!   block: [`LiveRound::condition`] gives the round conditioned on what has
//!   happened ([`Conditioned`]), whose [`Conditioned::search`] runs within the
//!   session's limits, and [`LiveRound::adopt_replan`] stores its result in the
//!   session and the re-plan in the log. Re-plans are stored as results, never
//!   recomputed: a search with a time limit does not repeat itself.
//! - [`LiveRound::record`] records the round from its events (each duration
//!   `finish - start`, each finish kept) through [`Session::record`], exactly as
//!   a round's times are recorded, which plans the next round.
//! - [`LiveRound::state`] is what the team sees ([`LiveState`]): each job's
//!   start and finish as they happened, or as the current plan expects them
//!   given what has happened, the deadlines' miss probabilities and shares,
//!   the expected end.
//!
//! When an event calls for a re-plan (`LiveRound::decide`, cheap): when a
//! job finished far from its expected duration (by more than
//! [`FAR_SDS`] standard deviations and more than [`FAR_SHARE`] of the
//! expectation), when a job was started by another agent than planned, or
//! when a deadline that the state before the event met at its share of the
//! risk is missed at its share after it; and only while some job has not
//! started (otherwise there is nothing to move).

mod state;
#[cfg(test)]
mod tests;

pub use state::{JobState, LiveDeadline, LiveEnd, LiveJob, LiveState};

use serde::{Deserialize, Serialize};

use crate::error::InputError;
use crate::format::{FORMAT_VERSION, ObservationEntry, ObservationsFile};
use crate::ids::{AgentId, JobId};
use crate::online::session::{Conditioned, Conditioning, JobProgress, Session};
use crate::schedule::Schedule;
use crate::timing::Plan;

/// The live round document's version.
pub const LIVE_VERSION: u32 = 1;

/// A job's duration is far from its expectation when it differs by more than
/// this many standard deviations of the job's duration...
pub const FAR_SDS: f64 = 1.0;

/// ...and by more than this share of the expected duration (so that a
/// deterministic job, whose sd is 0, is not re-planned over a second).
pub const FAR_SHARE: f64 = 0.1;

/// The longest client event id, characters.
pub const MAX_EVENT_ID: usize = 200;

/// Two times closer than this (seconds) are the same time: a job may start
/// at its predecessor's finish plus wait as the client computed it.
const TIME_TOLERANCE: f64 = 1e-9;

/// What happened to a job.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EventKind {
    /// The job started.
    Start,
    /// The job finished.
    Finish,
}

impl EventKind {
    /// The name in documents.
    pub fn as_str(self) -> &'static str {
        match self {
            EventKind::Start => "start",
            EventKind::Finish => "finish",
        }
    }
}

/// An event as a front end receives it (`FORMAT.md`, "Live rounds").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EventRequest {
    /// The client's id of the event: the same id again is the same event.
    pub id: String,
    /// The job's id.
    pub job: String,
    /// Start or finish.
    pub event: EventKind,
    /// When, seconds from the round's start (absent: now).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at: Option<f64>,
    /// Who starts it, when not the agent the plan names.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agent: Option<String>,
}

impl EventRequest {
    /// Reads an event from JSON text, with the JSON path of a shape error.
    pub fn from_json(text: &str) -> Result<EventRequest, InputError> {
        let value = crate::parse::parse_value(text)?;
        serde_path_to_error::deserialize(value).map_err(|e| {
            let path = e.path().to_string();
            InputError::Shape {
                place: if path == "." || path.is_empty() {
                    "event".into()
                } else {
                    format!("event.{path}")
                },
                message: e.into_inner().to_string(),
            }
        })
    }
}

/// An applied event, as the log keeps it: its time and agent resolved.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiveEvent {
    /// The client's id.
    pub id: String,
    /// The job's id.
    pub job: String,
    /// Start or finish.
    pub event: EventKind,
    /// When, seconds from the round's start.
    pub at: f64,
    /// The agent doing the job.
    pub agent: String,
}

/// A re-plan made while the round ran.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiveReplan {
    /// When, seconds from the round's start.
    pub at: f64,
    /// Why, in words.
    pub reason: String,
    /// Whether the search changed the schedule.
    pub changed: bool,
}

/// Why an event calls for a re-plan.
#[derive(Clone, Debug, PartialEq)]
pub enum Decision {
    /// Nothing to re-plan.
    Keep,
    /// Re-plan, for this reason (in words).
    Replan(String),
}

/// What applying an event did.
#[derive(Clone, Debug, PartialEq)]
pub enum Applied {
    /// The id was applied before: nothing changed.
    Duplicate,
    /// The event is logged.
    New {
        /// Whether to re-plan, and why.
        decision: Decision,
        /// Whether every job has finished: the round can be recorded.
        complete: bool,
    },
}

/// A bad event: one variant per way an event can be wrong, each naming the
/// job, agent or time. Nothing changes when an event is refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LiveError {
    /// The live round is not the session's open round.
    #[error("round {round} is not open{}", open.map_or_else(|| ": the session is finished".to_string(), |o| format!(": the open round is {o}")))]
    RoundNotOpen {
        /// The live round.
        round: u32,
        /// The session's open round, if any.
        open: Option<u32>,
    },
    /// An event before the round's clock started.
    #[error("round {round} has not started: start it first")]
    NotStarted {
        /// The round.
        round: u32,
    },
    /// An id that is empty, too long or holds control characters.
    #[error("event.id: {0}")]
    BadId(String),
    /// An id already used for another event.
    #[error("event.id: `{id}` is already the {event} of `{job}`")]
    IdReused {
        /// The id.
        id: String,
        /// The job of the event that has it.
        job: String,
        /// That event's kind.
        event: &'static str,
    },
    /// A job that is not in the round.
    #[error("event.job: no job `{job}` in the round")]
    UnknownJob {
        /// The job named.
        job: String,
    },
    /// An agent that is not in the round.
    #[error("event.agent: no agent `{agent}` in the round")]
    UnknownAgent {
        /// The agent named.
        agent: String,
    },
    /// An agent without the skill of the job's task.
    #[error("event.agent: `{agent}` cannot do `{job}` (no skill for its task `{task}`)")]
    Unskilled {
        /// The agent.
        agent: String,
        /// The job.
        job: String,
        /// Its task.
        task: String,
    },
    /// A time that is not a finite number.
    #[error("event.at: the time of `{job}` is {at}, not a finite number of seconds")]
    NotFinite {
        /// The job.
        job: String,
        /// The time given.
        at: f64,
    },
    /// A time before the round's start.
    #[error("event.at: `{job}` at {at} s is before the round started (0 s)")]
    BeforeRoundStart {
        /// The job.
        job: String,
        /// The time given.
        at: f64,
    },
    /// A time before the latest event's.
    #[error(
        "event.at: `{job}` at {at} s is before the latest event ({latest} s): events come in order"
    )]
    OutOfOrder {
        /// The job.
        job: String,
        /// The time given.
        at: f64,
        /// The latest event's time.
        latest: f64,
    },
    /// A time after now.
    #[error("event.at: `{job}` at {at} s is in the future (now is {now} s)")]
    InFuture {
        /// The job.
        job: String,
        /// The time given.
        at: f64,
        /// Now.
        now: f64,
    },
    /// A start of a job that has started.
    #[error("`{job}` has already started (at {start} s)")]
    AlreadyStarted {
        /// The job.
        job: String,
        /// When it started.
        start: f64,
    },
    /// A finish of a job that has not started.
    #[error("`{job}` cannot finish: it has not started")]
    FinishBeforeStart {
        /// The job.
        job: String,
    },
    /// A finish of a job that has finished.
    #[error("`{job}` has already finished (at {finish} s)")]
    AlreadyFinished {
        /// The job.
        job: String,
        /// When it finished.
        finish: f64,
    },
    /// A finish no later than the job's start.
    #[error("event.at: `{job}` cannot finish at {at} s, no later than its start ({start} s)")]
    FinishNotAfterStart {
        /// The job.
        job: String,
        /// The time given.
        at: f64,
        /// Its start.
        start: f64,
    },
    /// A start before a predecessor has finished.
    #[error("`{job}` cannot start: `{predecessor}` must finish first")]
    PredecessorRunning {
        /// The job.
        job: String,
        /// The predecessor that has not finished.
        predecessor: String,
    },
    /// A start before a predecessor's finish plus its wait.
    #[error(
        "event.at: `{job}` cannot start at {at} s, before `{predecessor}`'s finish plus its wait ({release} s)"
    )]
    BeforeRelease {
        /// The job.
        job: String,
        /// The time given.
        at: f64,
        /// The predecessor.
        predecessor: String,
        /// Its finish plus the wait.
        release: f64,
    },
    /// A start by an agent that is doing another job.
    #[error("`{agent}` cannot start `{job}`: they are doing `{running}`")]
    AgentBusy {
        /// The agent.
        agent: String,
        /// The job.
        job: String,
        /// The job they are doing.
        running: String,
    },
    /// A record of a round whose jobs have not all finished.
    #[error("round {round} cannot be recorded: `{job}` has not finished")]
    Incomplete {
        /// The round.
        round: u32,
        /// A job that has not finished.
        job: String,
    },
    /// What the session refused (a re-plan of a round that changed, times
    /// it cannot record).
    #[error("{0}")]
    Session(#[from] InputError),
}

impl LiveError {
    /// Whether the event conflicts with the round as it stands (an event of
    /// the wrong moment, which front ends answer as a conflict), rather than
    /// being malformed.
    pub fn conflicts(&self) -> bool {
        matches!(
            self,
            LiveError::RoundNotOpen { .. }
                | LiveError::NotStarted { .. }
                | LiveError::IdReused { .. }
                | LiveError::AlreadyStarted { .. }
                | LiveError::FinishBeforeStart { .. }
                | LiveError::AlreadyFinished { .. }
                | LiveError::PredecessorRunning { .. }
                | LiveError::AgentBusy { .. }
                | LiveError::Incomplete { .. }
        )
    }
}

/// What is known of one job in a live round.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Run {
    pub agent: AgentId,
    pub start: f64,
    pub finish: Option<f64>,
}

/// A session's round as it runs: its clock, its event log and its re-plans
/// (`FORMAT.md`, "Live rounds"). Serialisable, so that a front end stores it
/// beside the session, each event with the state it produces.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiveRound {
    version: u32,
    round: u32,
    started: bool,
    /// The front end's clock when the round started, in its own seconds
    /// (the library never reads a clock; see [`LiveRound::elapsed`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    origin: Option<f64>,
    events: Vec<LiveEvent>,
    replans: Vec<LiveReplan>,
}

impl LiveRound {
    /// A live round of round `round` (from 1), its clock not started.
    pub fn new(round: u32) -> LiveRound {
        LiveRound {
            version: LIVE_VERSION,
            round,
            started: false,
            origin: None,
            events: Vec::new(),
            replans: Vec::new(),
        }
    }

    /// Reads a live round document back (its shape checked; its events were
    /// checked when they were applied).
    pub fn from_json(text: &str) -> Result<LiveRound, InputError> {
        crate::parse::from_text(text)
    }

    /// The document as JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a live round serialises")
    }

    /// The round, from 1.
    pub fn round(&self) -> u32 {
        self.round
    }

    /// Whether the round's clock runs.
    pub fn is_started(&self) -> bool {
        self.started
    }

    /// The front end's clock reading at the start, if started.
    pub fn origin(&self) -> Option<f64> {
        self.origin
    }

    /// Seconds since the round started for the front end's clock reading
    /// `clock` (0 before the start, never before the latest event).
    pub fn elapsed(&self, clock: f64) -> f64 {
        let since = self.origin.map_or(0.0, |o| clock - o);
        since.max(self.latest()).max(0.0)
    }

    /// The event log, in the order applied.
    pub fn events(&self) -> &[LiveEvent] {
        &self.events
    }

    /// The re-plans made, in order.
    pub fn replans(&self) -> &[LiveReplan] {
        &self.replans
    }

    /// The latest event's time (0 without events).
    fn latest(&self) -> f64 {
        self.events.last().map_or(0.0, |e| e.at)
    }

    /// Starts the round's clock at the front end's clock reading `origin`.
    /// Returns whether it started now (a second start changes nothing: a
    /// retried request is not an error).
    pub fn start(&mut self, session: &Session, origin: f64) -> Result<bool, LiveError> {
        self.check_open(session)?;
        if self.started {
            return Ok(false);
        }
        if !origin.is_finite() {
            return Err(LiveError::Session(InputError::OutOfRange {
                place: "origin".into(),
                value: origin,
                expected: "a finite clock reading".into(),
            }));
        }
        self.started = true;
        self.origin = Some(origin);
        Ok(true)
    }

    /// Refuses a session whose open round is not this one.
    fn check_open(&self, session: &Session) -> Result<(), LiveError> {
        let open = session.current().map(|r| r.round);
        if open == Some(self.round) {
            Ok(())
        } else {
            Err(LiveError::RoundNotOpen {
                round: self.round,
                open,
            })
        }
    }

    /// What is known of each job (indexed by job), from the event log.
    pub(crate) fn runs(&self, session: &Session) -> Vec<Option<Run>> {
        let problem = session.problem();
        let mut runs: Vec<Option<Run>> = vec![None; problem.jobs().len()];
        for event in &self.events {
            let (Some(job), Some(agent)) = (
                problem.job_by_name(&event.job),
                problem.agent_by_name(&event.agent),
            ) else {
                continue;
            };
            match event.event {
                EventKind::Start => {
                    runs[job.index()] = Some(Run {
                        agent,
                        start: event.at,
                        finish: None,
                    });
                }
                EventKind::Finish => {
                    if let Some(run) = &mut runs[job.index()] {
                        run.finish = Some(event.at);
                    }
                }
            }
        }
        runs
    }

    /// The events as the session's re-planning reads them.
    fn progress(&self, session: &Session) -> Vec<JobProgress> {
        let problem = session.problem();
        self.runs(session)
            .iter()
            .enumerate()
            .filter_map(|(j, run)| {
                run.map(|r| JobProgress {
                    job: problem.job(JobId::from_index(j)).name.clone(),
                    start: r.start,
                    duration: r.finish.map(|f| f - r.start),
                })
            })
            .collect()
    }

    /// Checks `request` against the round as it stands at `now` (seconds from
    /// the round's start), logs it, and makes the session's schedule follow
    /// when the job was started out of its planned order or by another agent
    /// (the job moves to the end of that agent's started jobs). Returns what
    /// the event calls for. An id applied before is [`Applied::Duplicate`] and
    /// changes nothing; a bad event is an error and changes nothing.
    pub fn apply(
        &mut self,
        session: &mut Session,
        request: &EventRequest,
        now: f64,
    ) -> Result<Applied, LiveError> {
        // A retry is answered before anything else: the event that completed
        // the round may be retried after the round was recorded.
        if let Some(seen) = self.events.iter().find(|e| e.id == request.id) {
            let same = seen.job == request.job
                && seen.event == request.event
                && request.agent.as_ref().is_none_or(|a| *a == seen.agent);
            return if same {
                Ok(Applied::Duplicate)
            } else {
                Err(LiveError::IdReused {
                    id: request.id.clone(),
                    job: seen.job.clone(),
                    event: seen.event.as_str(),
                })
            };
        }
        self.check_open(session)?;
        if !self.started {
            return Err(LiveError::NotStarted { round: self.round });
        }
        check_id(&request.id)?;
        let problem = session.problem();
        let name = &request.job;
        let job = problem
            .job_by_name(name)
            .ok_or_else(|| LiveError::UnknownJob { job: name.clone() })?;
        let now = now.max(self.latest());
        let at = request.at.unwrap_or(now);
        let job_name = || name.clone();
        if !at.is_finite() {
            return Err(LiveError::NotFinite {
                job: job_name(),
                at,
            });
        }
        if at < 0.0 {
            return Err(LiveError::BeforeRoundStart {
                job: job_name(),
                at,
            });
        }
        if at < self.latest() {
            return Err(LiveError::OutOfOrder {
                job: job_name(),
                at,
                latest: self.latest(),
            });
        }
        if at > now {
            return Err(LiveError::InFuture {
                job: job_name(),
                at,
                now,
            });
        }
        let runs = self.runs(session);
        let schedule = session
            .schedule_of(self.round)
            .expect("the open round has a schedule");
        let (agent, follow) = match request.event {
            EventKind::Start => {
                let agent = self.check_start(session, &runs, &schedule, job, request, at)?;
                (agent, followed(&schedule, &runs, job, agent))
            }
            EventKind::Finish => {
                let run = runs[job.index()]
                    .ok_or_else(|| LiveError::FinishBeforeStart { job: job_name() })?;
                if let Some(finish) = run.finish {
                    return Err(LiveError::AlreadyFinished {
                        job: job_name(),
                        finish,
                    });
                }
                if at <= run.start {
                    return Err(LiveError::FinishNotAfterStart {
                        job: job_name(),
                        at,
                        start: run.start,
                    });
                }
                (run.agent, None)
            }
        };
        // Every check is done. The rest (the schedule the team's departure
        // makes, the outlooks) is computed on copies, so that nothing changes
        // unless all of it succeeds.
        let before = state::Outlook::of(self, session, self.latest())?;
        let planned_agent = schedule.agent_of(job);
        let mut live = self.clone();
        let mut next = session.clone();
        live.events.push(LiveEvent {
            id: request.id.clone(),
            job: name.clone(),
            event: request.event,
            at,
            agent: problem.agent(agent).name.clone(),
        });
        if let Some(lists) = follow {
            next.run_by(Schedule::new(next.problem(), lists)?)?;
        }
        let complete = live
            .runs(&next)
            .iter()
            .all(|r| r.is_some_and(|r| r.finish.is_some()));
        let decision = if complete {
            Decision::Keep
        } else {
            let after = state::Outlook::of(&live, &next, at)?;
            live.decide(&next, request.event, job, planned_agent, &before, &after)
        };
        *self = live;
        *session = next;
        Ok(Applied::New { decision, complete })
    }

    /// The checks of a start: the job has not started, the agent (given, or
    /// the one the plan names) can do it, every predecessor has finished,
    /// with its wait, by `at`, and the agent is free. Returns the agent.
    fn check_start(
        &self,
        session: &Session,
        runs: &[Option<Run>],
        schedule: &Schedule,
        job: JobId,
        request: &EventRequest,
        at: f64,
    ) -> Result<AgentId, LiveError> {
        let problem = session.problem();
        let name = || request.job.clone();
        if let Some(run) = runs[job.index()] {
            return Err(LiveError::AlreadyStarted {
                job: name(),
                start: run.start,
            });
        }
        let agent = match &request.agent {
            Some(agent) => problem
                .agent_by_name(agent)
                .ok_or_else(|| LiveError::UnknownAgent {
                    agent: agent.clone(),
                })?,
            None => schedule.agent_of(job),
        };
        let agent_name = || problem.agent(agent).name.clone();
        let task = problem.job(job).task;
        if problem.skill(agent, task).is_none() {
            return Err(LiveError::Unskilled {
                agent: agent_name(),
                job: name(),
                task: problem.task(task).name.clone(),
            });
        }
        for &(before, wait) in problem.predecessors(job) {
            let predecessor = || problem.job(before).name.clone();
            let finish = runs[before.index()].and_then(|r| r.finish).ok_or_else(|| {
                LiveError::PredecessorRunning {
                    job: name(),
                    predecessor: predecessor(),
                }
            })?;
            let release = crate::constraints::precedence_release(finish, wait);
            if at < release - TIME_TOLERANCE {
                return Err(LiveError::BeforeRelease {
                    job: name(),
                    at,
                    predecessor: predecessor(),
                    release,
                });
            }
        }
        if let Some(running) = runs
            .iter()
            .position(|r| r.is_some_and(|r| r.agent == agent && r.finish.is_none()))
        {
            return Err(LiveError::AgentBusy {
                agent: agent_name(),
                job: name(),
                running: problem.job(JobId::from_index(running)).name.clone(),
            });
        }
        Ok(agent)
    }

    /// Whether an event calls for a re-plan (see the module's documentation):
    /// `before` and `after` are the round's outlook before and after it,
    /// `planned` the agent the plan named for the event's job.
    fn decide(
        &self,
        session: &Session,
        kind: EventKind,
        job: JobId,
        planned: AgentId,
        before: &state::Outlook,
        after: &state::Outlook,
    ) -> Decision {
        let problem = session.problem();
        let runs = self.runs(session);
        if runs.iter().all(Option::is_some) {
            return Decision::Keep;
        }
        let run = runs[job.index()].expect("the event's job has run");
        let name = &problem.job(job).name;
        match kind {
            EventKind::Finish => {
                let schedule = session.schedule_of(self.round).expect("an open round");
                let plan = Plan::new(problem, &schedule);
                let slot = plan.slot(job);
                let expected = plan.expected_durations()[slot];
                let sd = plan.sds()[slot];
                let took = run.finish.expect("a finish") - run.start;
                if is_far(took, expected, sd) {
                    return Decision::Replan(format!(
                        "`{name}` took {took:.0} s, expected {expected:.0} s (sd {sd:.0} s)"
                    ));
                }
            }
            EventKind::Start if run.agent != planned => {
                return Decision::Replan(format!(
                    "`{}` started `{name}`, planned for `{}`",
                    problem.agent(run.agent).name,
                    problem.agent(planned).name
                ));
            }
            EventKind::Start => {}
        }
        for (b, a) in before.deadlines.iter().zip(&after.deadlines) {
            if b.p_miss <= b.risk && a.p_miss > a.risk {
                let deadline = &problem.deadlines()[a.index];
                return Decision::Replan(format!(
                    "deadline {} ({}) now misses its share: p_miss {:.3} > {:.3}",
                    a.index,
                    problem.describe_deadline(deadline),
                    a.p_miss,
                    a.risk
                ));
            }
        }
        Decision::Keep
    }

    /// The round conditioned on its events at `now`: every started job at its
    /// start, finished ones at their durations, running ones at least as long
    /// as they have run, no unstarted job before `now`. Its
    /// [`Conditioned::search`] is the re-plan; it may run anywhere, within the
    /// session's limits, and [`LiveRound::adopt_replan`] takes its result.
    pub fn condition(&self, session: &Session, now: f64) -> Result<Conditioned, LiveError> {
        self.check_open(session)?;
        let now = now.max(self.latest());
        Ok(session.condition(now, &self.progress(session), Conditioning::Times)?)
    }

    /// Takes the re-plan `best` that the search of `conditioned` found, made
    /// at `at` for `reason`: the session runs by it (when it changed) and the
    /// log keeps it. Returns whether the schedule changed. A re-plan of a
    /// round that has changed since it was conditioned is refused, and
    /// nothing changes.
    pub fn adopt_replan(
        &mut self,
        session: &mut Session,
        conditioned: &Conditioned,
        best: &Schedule,
        at: f64,
        reason: String,
    ) -> Result<bool, LiveError> {
        self.check_open(session)?;
        let changed = session.adopt_replan(conditioned, best)?;
        self.replans.push(LiveReplan {
            at,
            reason,
            changed,
        });
        Ok(changed)
    }

    /// Re-plans now, in one step: [`LiveRound::condition`], the search, and
    /// [`LiveRound::adopt_replan`] (for front ends that may block here).
    pub fn replan(
        &mut self,
        session: &mut Session,
        now: f64,
        reason: String,
    ) -> Result<bool, LiveError> {
        let conditioned = self.condition(session, now)?;
        let best = conditioned.search();
        let at = now.max(self.latest());
        self.adopt_replan(session, &conditioned, &best, at, reason)
    }

    /// The round's times from its events, as an observations file of the
    /// round: one entry per job, in each agent's order, its duration `finish -
    /// start` and its finish. Every job must have finished.
    pub fn observations(&self, session: &Session) -> Result<ObservationsFile, LiveError> {
        self.check_open(session)?;
        let problem = session.problem();
        let runs = self.runs(session);
        let schedule = session.schedule_of(self.round).expect("an open round");
        let mut observations = Vec::with_capacity(runs.len());
        for (a, list) in schedule.lists().iter().enumerate() {
            for &job in list {
                let name = &problem.job(job).name;
                let (start, finish) = runs[job.index()]
                    .and_then(|r| Some((r.start, r.finish?)))
                    .ok_or_else(|| LiveError::Incomplete {
                        round: self.round,
                        job: name.clone(),
                    })?;
                observations.push(ObservationEntry {
                    agent: problem.agents()[a].name.clone(),
                    task: problem.task(problem.job(job).task).name.clone(),
                    duration: finish - start,
                    job: Some(name.clone()),
                    finish: Some(finish),
                });
            }
        }
        Ok(ObservationsFile {
            version: FORMAT_VERSION,
            round: Some(self.round),
            observations,
        })
    }

    /// Records the round from its events through [`Session::record`] (the
    /// same checks and update as a round's times, and the next round
    /// planned). Every job must have finished; on an error nothing changes.
    pub fn record(&self, session: &mut Session) -> Result<(), LiveError> {
        let times = self.observations(session)?;
        session.record(self.round, &times)?;
        Ok(())
    }
}

/// Whether a duration `took` is far from its expectation (see [`FAR_SDS`]).
pub fn is_far(took: f64, expected: f64, sd: f64) -> bool {
    let off = (took - expected).abs();
    off > FAR_SDS * sd && off > FAR_SHARE * expected
}

/// An event id must be a short printable name.
fn check_id(id: &str) -> Result<(), LiveError> {
    if id.trim().is_empty() {
        return Err(LiveError::BadId("an event id must not be empty".into()));
    }
    if id.chars().count() > MAX_EVENT_ID {
        return Err(LiveError::BadId(format!(
            "an event id has at most {MAX_EVENT_ID} characters"
        )));
    }
    if id.chars().any(char::is_control) {
        return Err(LiveError::BadId(
            "an event id must not hold control characters".into(),
        ));
    }
    Ok(())
}

/// The lists of `schedule` with `job`, started by `agent`, moved to the end
/// of that agent's started jobs; `None` when it is there already.
///
/// Every agent's list holds its started jobs first, in the order they
/// started, and this keeps it so. The result is always a valid schedule:
/// started jobs start in order of their (strictly increasing along every
/// precedence and agent list) start times, and a started job's predecessors
/// have all finished, so no cycle can pass through a started job; the
/// unstarted jobs keep their relative orders of a valid schedule.
fn followed(
    schedule: &Schedule,
    runs: &[Option<Run>],
    job: JobId,
    agent: AgentId,
) -> Option<Vec<Vec<JobId>>> {
    let list = schedule.jobs_of(agent);
    let started = list.iter().filter(|j| runs[j.index()].is_some()).count();
    if schedule.agent_of(job) == agent && list.get(started) == Some(&job) {
        return None;
    }
    let mut lists = schedule.lists().to_vec();
    for list in &mut lists {
        list.retain(|&j| j != job);
    }
    lists[agent.index()].insert(started, job);
    Some(lists)
}
