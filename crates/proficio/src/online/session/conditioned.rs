//! The open round conditioned on what has happened in it: the problem whose
//! finished jobs take their observed durations and whose running ones last at
//! least as long as they have run, with the round's schedule and the jobs it
//! must keep ([`Conditioned`]). Re-planning searches it ([`Session::replan`],
//! and a live round's re-plans in two steps: [`Conditioned::search`], which
//! may run anywhere and for as long as the time limit allows, then
//! [`Session::adopt_replan`]), and a live round reads its expectations from it.

use super::document::with_skills;
use super::planning::{REPLAN_SEED, round_seed, search_from};
use super::{JobProgress, Session, Settings, invalid};
use crate::error::InputError;
use crate::format::{AgentEntry, AgentKind, JobEntry, PrecedenceEntry, SkillEntry};
use crate::ids::JobId;
use crate::model::Problem;
use crate::schedule::Schedule;

/// What the conditioned problem knows of the round besides durations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Conditioning {
    /// Only durations: every job still starts at the earliest time the timing
    /// semantics allow, so a started job may be timed earlier than it really
    /// started and an unstarted one before `now` (the simulator's re-plans).
    Durations,
    /// Durations and times: every started job starts exactly when it did and
    /// no unstarted job before `now` (a live round, whose starts are known).
    Times,
}

/// The open round as it stands at `now`: a problem of the session's jobs and
/// agents whose known durations are fixed, the round's schedule in it, and the
/// jobs a re-plan keeps (every started job and every job before it in its
/// agent's list).
///
/// With [`Conditioning::Times`] the problem has one more agent, task and job
/// after the session's own: a clock, a robot whose one job takes no time at
/// time 0, with a precedence to every job whose wait is the job's earliest
/// start (its start if it started, `now` otherwise). A release time is thus
/// an ordinary precedence, which every evaluator and the search already
/// honour, rather than a new kind of constraint that each would have to learn.
#[derive(Clone, Debug)]
pub struct Conditioned {
    problem: Problem,
    schedule: Schedule,
    pinned: Vec<JobId>,
    /// The session's own agents; a clock comes after them.
    agents: usize,
    /// The round, the schedule conditioned on and the search's settings, so
    /// that the re-plan is adopted only by the round it was made for.
    round: u32,
    base: Vec<Vec<JobId>>,
    lambda: f64,
    settings: Settings,
    seed: u64,
}

impl Conditioned {
    /// The conditioned problem.
    pub fn problem(&self) -> &Problem {
        &self.problem
    }

    /// The round's schedule in the conditioned problem.
    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    /// The jobs a re-plan keeps in place.
    pub fn pinned(&self) -> &[JobId] {
        &self.pinned
    }

    /// The best schedule the round's search finds from the current one, with
    /// the pinned jobs kept, under the session's settings (its generations
    /// and time limit) and the round's diversity weight. A schedule of the
    /// conditioned problem; [`Session::adopt_replan`] takes it.
    pub fn search(&self) -> Schedule {
        search_from(
            &self.problem,
            self.lambda,
            &self.settings,
            self.seed,
            self.schedule.clone(),
            self.pinned.clone(),
        )
    }

    /// A schedule of the conditioned problem as the session's agents' lists
    /// (a clock's list dropped: its job comes after the session's jobs).
    fn session_lists(&self, schedule: &Schedule) -> Vec<Vec<JobId>> {
        schedule.lists()[..self.agents].to_vec()
    }
}

/// A name not among `taken`: `base`, or `base` followed by as many `'` as needed.
fn fresh_name(base: &str, taken: &[&str]) -> String {
    let mut name = base.to_string();
    while taken.contains(&name.as_str()) {
        name.push('\'');
    }
    name
}

impl Session {
    /// The open round conditioned on `progress` at time `now` (seconds from
    /// the round's start): for each job started so far, when it started and,
    /// if it finished, how long it took. Finished jobs take their observed
    /// durations, running ones at least as long as they have run (their
    /// duration clamped from below at the time elapsed, within their `max`).
    pub fn condition(
        &self,
        now: f64,
        progress: &[JobProgress],
        conditioning: Conditioning,
    ) -> Result<Conditioned, InputError> {
        let Some(open) = self.current() else {
            return Err(invalid(
                "round",
                "the session is finished: no round is running",
            ));
        };
        if !(now.is_finite() && now >= 0.0) {
            return Err(InputError::OutOfRange {
                place: "now".into(),
                value: now,
                expected: "a finite time >= 0".into(),
            });
        }
        let schedule = self.schedules.last().expect("a session has a round");
        let mut file = with_skills(&self.file.template, &self.file.skills);
        let mut pinned = vec![false; file.jobs.len()];
        let mut release: Vec<Option<f64>> = vec![None; file.jobs.len()];
        for (i, p) in progress.iter().enumerate() {
            let place = format!("progress[{i}]");
            let job =
                self.problem
                    .job_by_name(&p.job)
                    .ok_or_else(|| InputError::UnknownReference {
                        place: format!("{place}.job"),
                        what: "job",
                        name: p.job.clone(),
                    })?;
            if !(p.start.is_finite() && p.start >= 0.0 && p.start <= now) {
                return Err(InputError::OutOfRange {
                    place: format!("{place}.start"),
                    value: p.start,
                    expected: format!("a start between 0 and now ({now})"),
                });
            }
            release[job.index()] = Some(p.start);
            let entry = &mut file.jobs[job.index()];
            match p.duration {
                Some(d) if d.is_finite() && d > 0.0 => {
                    (entry.min, entry.max) = (Some(d), Some(d));
                }
                Some(d) => {
                    return Err(InputError::OutOfRange {
                        place: format!("{place}.duration"),
                        value: d,
                        expected: "a duration must be a finite number > 0".into(),
                    });
                }
                None => {
                    let ran = now - p.start;
                    let max = entry.max.unwrap_or(f64::INFINITY);
                    entry.min = Some(entry.min.unwrap_or(0.0).max(ran).min(max));
                }
            }
            let agent = schedule.agent_of(job);
            for &earlier in &schedule.jobs_of(agent)[..=schedule.position_of(job)] {
                pinned[earlier.index()] = true;
            }
        }
        let mut lists = schedule.lists().to_vec();
        let agents = lists.len();
        if conditioning == Conditioning::Times {
            let clock = add_clock(&mut file, &release, now);
            lists.push(vec![clock]);
            pinned.push(true);
        }
        let problem = Problem::from_file(file)?;
        let start = Schedule::new(&problem, lists)?;
        let pinned: Vec<JobId> = (0..pinned.len())
            .filter(|&j| pinned[j])
            .map(JobId::from_index)
            .collect();
        let replans = open.replans + 1;
        Ok(Conditioned {
            problem,
            schedule: start,
            pinned,
            agents,
            round: open.round,
            base: schedule.lists().to_vec(),
            lambda: open.lambda,
            settings: self.file.settings.clone(),
            seed: round_seed(self.file.seed, open.round, REPLAN_SEED + u64::from(replans)),
        })
    }

    /// Takes a re-plan that [`Conditioned::search`] found for this session's
    /// open round: the round then runs by it (its first plan kept as
    /// `planned`, `replans` counted). Returns whether the schedule changed. A
    /// re-plan of another round, or of a schedule that has changed since it
    /// was conditioned on, is refused; on an error the session is unchanged.
    pub fn adopt_replan(
        &mut self,
        conditioned: &Conditioned,
        best: &Schedule,
    ) -> Result<bool, InputError> {
        let open = self.current().map(|r| r.round);
        let schedule = self.schedules.last().expect("a session has a round");
        if open != Some(conditioned.round) || schedule.lists() != conditioned.base.as_slice() {
            return Err(invalid(
                "round",
                format!(
                    "the re-plan was made for round {} as it stood, which has changed since",
                    conditioned.round
                ),
            ));
        }
        let best = Schedule::new(&self.problem, conditioned.session_lists(best))?;
        self.run_by(best)
    }

    /// Makes the open round run by `schedule` (a schedule of this session's
    /// problem), keeping the round's first plan as `planned` and counting the
    /// change in `replans`. Returns whether the schedule changed (nothing is
    /// counted when it did not). A front end's live round uses it when the
    /// team departs from the plan (a job started out of its order, or by
    /// another agent); on an error the session is unchanged.
    pub fn run_by(&mut self, schedule: Schedule) -> Result<bool, InputError> {
        if self.current().is_none() {
            return Err(invalid(
                "round",
                "the session is finished: no round is running",
            ));
        }
        let held = self.schedules.last_mut().expect("a session has a round");
        if schedule.lists() == held.lists() {
            return Ok(false);
        }
        let file = schedule.to_file(&self.problem);
        let entry = self.file.history.last_mut().expect("an open round");
        if entry.planned.is_none() {
            entry.planned = Some(entry.schedule.clone());
        }
        entry.schedule = file;
        entry.replans += 1;
        *held = schedule;
        Ok(true)
    }
}

/// Adds the clock of [`Conditioning::Times`] to `file`: an agent, a task, a
/// job of no duration, and a precedence from it to every job with the job's
/// release as its wait (`release` for started jobs, `now` for the others).
/// Returns the clock job's id, the last.
fn add_clock(file: &mut crate::format::ProblemFile, release: &[Option<f64>], now: f64) -> JobId {
    let agents: Vec<&str> = file.agents.iter().map(|a| a.id.as_str()).collect();
    let agent = fresh_name("(clock)", &agents);
    let mut tasks: Vec<&str> = file.skills.iter().map(|s| s.task.as_str()).collect();
    tasks.extend(file.jobs.iter().map(|j| j.task.as_str()));
    let task = fresh_name("(clock)", &tasks);
    let jobs: Vec<&str> = file.jobs.iter().map(|j| j.id.as_str()).collect();
    let job = fresh_name("(clock)", &jobs);
    let precedences = file
        .jobs
        .iter()
        .zip(release)
        .map(|(entry, release)| PrecedenceEntry {
            before: job.clone(),
            after: entry.id.clone(),
            wait: release.unwrap_or(now),
        })
        .collect::<Vec<_>>();
    file.agents.push(AgentEntry {
        id: agent.clone(),
        kind: AgentKind::Robot,
    });
    // A flat curve of one second, clamped to no time at all: the clock job is
    // deterministic and finishes at 0.
    file.skills.push(SkillEntry {
        agent,
        task: task.clone(),
        c: 1.0,
        k: 0.0,
        beta: 0.0,
        sd: 0.0,
        practice: 0,
        extra: Default::default(),
    });
    file.jobs.push(JobEntry {
        id: job,
        task,
        min: Some(0.0),
        max: Some(0.0),
    });
    file.precedence.extend(precedences);
    JobId::from_index(file.jobs.len() - 1)
}
