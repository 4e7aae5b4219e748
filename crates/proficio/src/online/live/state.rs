//! What a live round's team sees ([`LiveState`]), and the outlook that a
//! re-plan decision compares before and after an event: the round
//! conditioned on its events ([`Conditioning::Times`]), timed with expected
//! durations, and its deadlines judged by the bound with the risk split as
//! the search splits it.

use serde::{Deserialize, Serialize};

use super::{LiveError, LiveReplan, LiveRound, Run};
use crate::constraints::{absolute_deadline_slack, relative_deadline_slack};
use crate::evaluation::{EvaluateOptions, evaluate};
use crate::format::ScheduleFile;
use crate::ids::JobId;
use crate::model::Deadline;
use crate::online::session::{Conditioning, Session};
use crate::search::objective::Objective;
use crate::timing::Plan;
use crate::{Method, risk};

/// Where a job stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JobState {
    /// Not started: its times are the plan's expectation.
    Planned,
    /// Started: its start happened, its finish is expected.
    Started,
    /// Finished: both times happened.
    Finished,
}

/// One job of a live round.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LiveJob {
    /// The job's id.
    pub job: String,
    /// Its task.
    pub task: String,
    /// The agent doing it (or planned to).
    pub agent: String,
    /// Where it stands.
    pub state: JobState,
    /// Its start, seconds from the round's start: as it happened, or expected.
    pub start: f64,
    /// Its finish: as it happened, or expected.
    pub finish: f64,
}

/// One deadline of a live round.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LiveDeadline {
    /// Its place in the problem's list.
    pub index: usize,
    /// The deadline in words (`build-robot#1 by 900`), as the problem
    /// describes it, so that a page can say which deadline is at risk.
    pub constraint: String,
    /// The bound's probability that it is missed, given what has happened
    /// (0 or 1 once the round is recorded: whether it was).
    pub p_miss: f64,
    /// Its share of the risk.
    pub risk: f64,
    /// `p_miss <= risk`.
    pub met: bool,
}

/// When the round is expected to end.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LiveEnd {
    /// The makespan with expected durations, given what has happened.
    pub mean: f64,
    /// The bound's `1 - risk` quantile of the makespan (`null` where the
    /// bound cannot give one).
    pub quantile: Option<f64>,
}

/// A live round as its team sees it (`FORMAT.md`, "Live rounds"): every time
/// in seconds from the round's start.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LiveState {
    /// The round, from 1.
    pub round: u32,
    /// Whether its clock runs.
    pub started: bool,
    /// Whether it has been recorded (every job finished).
    pub recorded: bool,
    /// Now.
    pub now: f64,
    /// Every job, in the plan's order (each agent's list in turn).
    pub jobs: Vec<LiveJob>,
    /// The round's schedule as it now stands, its started jobs `pinned`.
    pub plan: ScheduleFile,
    /// Every deadline, in the problem's order.
    pub deadlines: Vec<LiveDeadline>,
    /// The expected end.
    pub end: LiveEnd,
    /// The re-plans made while it ran.
    pub replans: Vec<LiveReplan>,
}

/// The open round's outlook at a time: every job's times (indexed by job),
/// the deadlines and the end.
pub(super) struct Outlook {
    pub start: Vec<f64>,
    pub finish: Vec<f64>,
    pub deadlines: Vec<LiveDeadline>,
    pub end: LiveEnd,
}

impl Outlook {
    /// The outlook of `live`'s open round at `now`.
    pub(super) fn of(live: &LiveRound, session: &Session, now: f64) -> Result<Outlook, LiveError> {
        let conditioned = session.condition(now, &live.progress(session), Conditioning::Times)?;
        let problem = conditioned.problem();
        let plan = Plan::new(problem, conditioned.schedule());
        let timing = plan.expected_timing();
        // Split as the search splits it, so that a deadline said to be at
        // risk is one the re-plan's search counts as missed.
        let options = EvaluateOptions {
            allocation: Objective::default().allocation,
            ..EvaluateOptions::default()
        };
        let evaluation = evaluate(problem, &plan, Method::Bound, &options);
        let jobs = session.problem().jobs().len();
        Ok(Outlook {
            start: timing.start[..jobs].to_vec(),
            finish: timing.finish[..jobs].to_vec(),
            deadlines: evaluation
                .deadlines
                .iter()
                .map(|d| LiveDeadline {
                    index: d.index,
                    constraint: describe(session, d.index),
                    p_miss: d.p_miss,
                    risk: d.risk,
                    met: d.met,
                })
                .collect(),
            end: LiveEnd {
                mean: timing.makespan,
                quantile: evaluation
                    .makespan
                    .quantile
                    .is_finite()
                    .then_some(evaluation.makespan.quantile),
            },
        })
    }

    /// The outlook of a recorded round: the times as they happened, each
    /// deadline missed or not, and the observed end.
    fn recorded(session: &Session, runs: &[Option<Run>], makespan: f64) -> Outlook {
        let problem = session.problem();
        let start: Vec<f64> = runs.iter().map(|r| r.map_or(0.0, |r| r.start)).collect();
        let finish: Vec<f64> = runs
            .iter()
            .map(|r| r.and_then(|r| r.finish).unwrap_or(0.0))
            .collect();
        let p_miss: Vec<f64> = problem
            .deadlines()
            .iter()
            .map(|d| {
                let slack = match *d {
                    Deadline::Absolute { job, by } => {
                        absolute_deadline_slack(by, finish[job.index()])
                    }
                    Deadline::Relative { from, to, within } => {
                        relative_deadline_slack(within, start[from.index()], finish[to.index()])
                    }
                };
                if slack < 0.0 { 1.0 } else { 0.0 }
            })
            .collect();
        let shares = risk::shares(Objective::default().allocation, problem.risk(), &p_miss);
        Outlook {
            deadlines: p_miss
                .iter()
                .zip(&shares)
                .enumerate()
                .map(|(index, (&p_miss, &risk))| LiveDeadline {
                    index,
                    constraint: describe(session, index),
                    p_miss,
                    risk,
                    met: p_miss <= risk,
                })
                .collect(),
            start,
            finish,
            end: LiveEnd {
                mean: makespan,
                quantile: Some(makespan),
            },
        }
    }
}

/// Deadline `index` of the session's problem in words.
fn describe(session: &Session, index: usize) -> String {
    let problem = session.problem();
    problem.describe_deadline(&problem.deadlines()[index])
}

impl LiveRound {
    /// The round as its team sees it at `now` (seconds from the round's
    /// start; never before the latest event, 0 before the start): each job as
    /// it happened or as the current plan expects it given what has happened,
    /// the deadlines and the expected end. A round the session has recorded
    /// is shown as it happened.
    pub fn state(&self, session: &Session, now: f64) -> Result<LiveState, LiveError> {
        let round = session
            .history()
            .get((self.round as usize).wrapping_sub(1))
            .ok_or(LiveError::RoundNotOpen {
                round: self.round,
                open: session.current().map(|r| r.round),
            })?;
        let recorded = round.makespan;
        let now = if self.started {
            now.max(self.latest())
        } else {
            0.0
        };
        let schedule = session
            .schedule_of(self.round)
            .expect("every round of the history has a schedule");
        let runs = self.runs(session);
        let outlook = match recorded {
            Some(makespan) => Outlook::recorded(session, &runs, makespan),
            None => Outlook::of(self, session, now)?,
        };
        let problem = session.problem();
        let mut jobs = Vec::with_capacity(runs.len());
        for (a, list) in schedule.lists().iter().enumerate() {
            for &job in list {
                let run = runs[job.index()];
                let state = match run {
                    None => JobState::Planned,
                    Some(Run { finish: None, .. }) => JobState::Started,
                    Some(_) => JobState::Finished,
                };
                jobs.push(LiveJob {
                    job: problem.job(job).name.clone(),
                    task: problem.task(problem.job(job).task).name.clone(),
                    agent: problem.agents()[a].name.clone(),
                    state,
                    start: outlook.start[job.index()],
                    // A job running past its `max` is still running: its
                    // finish is expected no earlier than now.
                    finish: if state == JobState::Started {
                        outlook.finish[job.index()].max(now)
                    } else {
                        outlook.finish[job.index()]
                    },
                });
            }
        }
        let mut plan = round.schedule.clone();
        plan.pinned = (0..runs.len())
            .filter(|&j| runs[j].is_some())
            .map(|j| problem.job(JobId::from_index(j)).name.clone())
            .collect();
        Ok(LiveState {
            round: self.round,
            started: self.started,
            recorded: recorded.is_some(),
            now,
            jobs,
            plan,
            deadlines: outlook.deadlines,
            end: outlook.end,
            replans: self.replans.clone(),
        })
    }
}
