//! A session's lifecycle: starting one on a round template ([`Session::new`]),
//! reading a document back and checking it whole ([`Session::from_file`]),
//! and the only ways it changes, each all-or-nothing: recording a round's
//! times ([`Session::record`]), a front end's own plan for the open round
//! ([`Session::choose`]) and re-planning within a round ([`Session::replan`]).
//! Each keeps the session's validated values (the problem of the current
//! skills, each round's schedule) in step with its document, so that a
//! round's schedule is validated once: when it is planned, chosen or read.

use super::across_tasks::inform_across_tasks;
use super::conditioned::Conditioning;
use super::document::{agent_kind, check_settings, in_document, with_skills};
use super::planning::{SEARCH_SEED, round_seed, search};
use super::{
    JobProgress, RoundChoice, SESSION_VERSION, Session, SessionConfig, SessionFile, invalid,
    match_times, nest,
};
use crate::error::InputError;
use crate::format::{FORMAT_VERSION, ObservationEntry, ObservationsFile, ProblemFile};
use crate::ids::AgentId;
use crate::learning::{self, SkillState, UpdateConfig};
use crate::model::Problem;
use crate::observations::Observation;
use crate::online::limits::check_rounds;
use crate::online::strategy::{Strategy, lambda_scale};
use crate::schedule::Schedule;
use crate::timing::Plan;

impl Session {
    /// Starts a session on a round template: checks the template, plans round 1
    /// (the fastest schedule under the prior) and sets the scale of `lambda`
    /// from its expected makespan.
    pub fn new(template: ProblemFile, config: SessionConfig) -> Result<Session, InputError> {
        let estimator = config.check().map_err(in_document(""))?;
        let problem = Problem::from_file(template.clone())?;
        // Every skill's learning state must be readable before the first round.
        for (i, entry) in template.skills.iter().enumerate() {
            SkillState::read(&format!("skills[{i}]"), entry, agent_kind(&template, entry))?;
        }
        let mut session = Session {
            file: SessionFile {
                version: SESSION_VERSION,
                name: config.name,
                strategy: config.strategy.as_str().into(),
                rounds: config.rounds,
                seed: config.seed,
                settings: config.settings,
                lambda_scale: 1.0,
                skills: template.skills.clone(),
                template,
                history: Vec::new(),
            },
            strategy: config.strategy,
            estimator,
            problem,
            schedules: Vec::new(),
        };
        let (first, schedule) = session.plan_round(1);
        session.file.lambda_scale = lambda_scale(first.expected.makespan);
        session.file.history.push(first);
        session.schedules.push(schedule);
        Ok(session)
    }

    /// Reads a session document and checks it whole: the template, the skills
    /// (the template's agent-task pairs), each round's schedule and times.
    pub fn from_json(text: &str) -> Result<Session, InputError> {
        // The session document shares the file formats' version number.
        Session::from_file(crate::parse::from_text(text)?)
    }

    /// Checks a session document (see [`Session::from_json`]).
    pub fn from_file(file: SessionFile) -> Result<Session, InputError> {
        if file.version != SESSION_VERSION {
            return Err(InputError::Version {
                found: file.version.to_string(),
            });
        }
        let strategy = Strategy::from_document_name(&file.strategy).ok_or_else(|| {
            invalid(
                "strategy",
                format!(
                    "unknown strategy `{}` (expected one of {}, custom)",
                    file.strategy,
                    Strategy::ALL.map(Strategy::as_str).join(", ")
                ),
            )
        })?;
        check_rounds(file.rounds).map_err(in_document(""))?;
        if !(file.lambda_scale.is_finite() && file.lambda_scale > 0.0) {
            return Err(InputError::OutOfRange {
                place: "lambda_scale".into(),
                value: file.lambda_scale,
                expected: "a finite number > 0".into(),
            });
        }
        let estimator = check_settings(&file.settings)?;
        let template =
            Problem::from_file(file.template.clone()).map_err(|e| nest("template", e))?;
        let mut pairs: Vec<(&str, &str)> = file
            .template
            .skills
            .iter()
            .map(|s| (s.agent.as_str(), s.task.as_str()))
            .collect();
        let mut current: Vec<(&str, &str)> = file
            .skills
            .iter()
            .map(|s| (s.agent.as_str(), s.task.as_str()))
            .collect();
        pairs.sort_unstable();
        current.sort_unstable();
        if pairs != current {
            return Err(invalid(
                "skills",
                "the skills must be those of the template (the same agent-task pairs)",
            ));
        }
        let problem = Problem::from_file(with_skills(&file.template, &file.skills))
            .map_err(|e| nest("skills", e))?;
        for (i, entry) in file.skills.iter().enumerate() {
            SkillState::read(
                &format!("skills[{i}]"),
                entry,
                agent_kind(&file.template, entry),
            )?;
        }
        if file.history.is_empty() {
            return Err(invalid("history", "a session has at least its first round"));
        }
        if file.history.len() > file.rounds as usize {
            return Err(invalid(
                "history",
                format!(
                    "{} rounds recorded in a session of {}",
                    file.history.len(),
                    file.rounds
                ),
            ));
        }
        let last = file.history.len() - 1;
        // A schedule valid for the template is valid for the current skills,
        // and the same value: both problems have the same agents, jobs,
        // precedences and agent-task pairs, which is all a schedule depends on.
        let mut schedules = Vec::with_capacity(file.history.len());
        for (i, round) in file.history.iter().enumerate() {
            let place = format!("history[{i}]");
            if round.round as usize != i + 1 {
                return Err(invalid(
                    format!("{place}.round"),
                    format!("expected round {}, found {}", i + 1, round.round),
                ));
            }
            let schedule = Schedule::from_file(&template, &round.schedule)
                .map_err(|e| nest(&format!("{place}.schedule"), e))?;
            for (j, name) in round.explored.iter().enumerate() {
                if template.job_by_name(name).is_none() {
                    return Err(InputError::UnknownReference {
                        place: format!("{place}.explored[{j}]"),
                        what: "job",
                        name: name.clone(),
                    });
                }
            }
            match (&round.times, round.makespan) {
                (Some(times), Some(makespan)) => {
                    let file = ObservationsFile {
                        version: FORMAT_VERSION,
                        round: Some(round.round),
                        observations: times.clone(),
                    };
                    match_times(&template, &schedule, &file)
                        .map_err(|e| nest(&format!("{place}.times"), e))?;
                    if !(makespan.is_finite() && makespan >= 0.0) {
                        return Err(InputError::OutOfRange {
                            place: format!("{place}.makespan"),
                            value: makespan,
                            expected: "a finite number >= 0".into(),
                        });
                    }
                }
                (None, None) if i == last => {}
                (None, None) => {
                    return Err(invalid(
                        format!("{place}.times"),
                        "only the last round may be without times",
                    ));
                }
                _ => {
                    return Err(invalid(
                        place,
                        "`times` and `makespan` go together: both or neither",
                    ));
                }
            }
            schedules.push(schedule);
        }
        let finished_rounds = file.history.iter().filter(|r| r.times.is_some()).count();
        if finished_rounds == file.history.len() && file.history.len() < file.rounds as usize {
            return Err(invalid(
                "history",
                "the next round is missing: every recorded round but the last is followed by one",
            ));
        }
        Ok(Session {
            file,
            strategy,
            estimator,
            problem,
            schedules,
        })
    }

    /// Records the times of round `round` (it must be the open one) and plans
    /// the next round; on any error the session is unchanged.
    ///
    /// Every job of the round's schedule must have exactly one time, finite and
    /// positive, from the agent the schedule gave it to: an entry with a `job`
    /// goes to that job, the others in order to the jobs of their agent and
    /// task. A `round` in the file must be `round`.
    pub fn record(&mut self, round: u32, times: &ObservationsFile) -> Result<(), InputError> {
        let mut next = self.clone();
        next.record_in_place(round, times)?;
        *self = next;
        Ok(())
    }

    fn record_in_place(&mut self, round: u32, times: &ObservationsFile) -> Result<(), InputError> {
        if times.version != FORMAT_VERSION {
            return Err(InputError::Version {
                found: times.version.to_string(),
            });
        }
        if self.is_finished() {
            return Err(invalid(
                "round",
                format!(
                    "the session is finished: all {} rounds are recorded",
                    self.file.rounds
                ),
            ));
        }
        let open = self.round();
        if round != open {
            return Err(invalid(
                "round",
                format!("these are times for round {round}, but the open round is {open}"),
            ));
        }
        if let Some(stated) = times.round
            && stated != open
        {
            return Err(invalid(
                "round",
                format!("the file's times are for round {stated}, but the open round is {open}"),
            ));
        }
        let schedule = self.schedules.last().expect("a session has a round");
        let recorded_times = match_times(&self.problem, schedule, times)?;
        let durations: Vec<f64> = recorded_times.iter().map(|t| t.duration).collect();
        let makespan = if recorded_times.iter().all(|t| t.finish.is_some()) {
            recorded_times
                .iter()
                .filter_map(|t| t.finish)
                .fold(0.0, f64::max)
        } else {
            let plan = Plan::new(&self.problem, schedule);
            let slot_durations: Vec<f64> = (0..plan.len())
                .map(|s| durations[plan.job(s).index()])
                .collect();
            plan.timing_for(&slot_durations).makespan
        };

        // The times in each agent's order, which is the order each agent performed them.
        let mut recorded = Vec::with_capacity(durations.len());
        let mut observed = Vec::with_capacity(durations.len());
        for (a, list) in schedule.lists().iter().enumerate() {
            let agent = AgentId::from_index(a);
            for &job in list {
                let task = self.problem.job(job).task;
                recorded.push(ObservationEntry {
                    agent: self.problem.agent(agent).name.clone(),
                    task: self.problem.task(task).name.clone(),
                    duration: durations[job.index()],
                    job: Some(self.problem.job(job).name.clone()),
                    finish: recorded_times[job.index()].finish,
                });
                observed.push(Observation {
                    agent,
                    task,
                    duration: durations[job.index()],
                });
            }
        }
        let current = with_skills(&self.file.template, &self.file.skills);
        let config = UpdateConfig {
            estimator: self.estimator,
            ..UpdateConfig::default()
        };
        let mut updated = learning::update(&current, &self.problem, &observed, &config)?;
        inform_across_tasks(
            &self.file.template,
            &mut updated.skills,
            &self.file.settings.person_effect,
            self.estimator,
        )?;
        let skills = updated.skills.clone();
        let problem = Problem::from_file(updated)?;
        let entry = self.file.history.last_mut().expect("a session has a round");
        entry.times = Some(recorded);
        entry.makespan = Some(makespan);
        self.file.skills = skills;
        self.problem = problem;
        if open < self.file.rounds {
            let (planned, schedule) = self.plan_round(open + 1);
            self.file.history.push(planned);
            self.schedules.push(schedule);
        }
        Ok(())
    }

    /// Replaces the open round's plan by a front end's choice, before any of
    /// its times are recorded: a diversity weight in the paper's units (the
    /// session scales it as it scales the paper strategies' 50, and searches
    /// with it), or a whole schedule, which is checked against the round like
    /// a schedule file. The round is then announced as exploring when the
    /// weight is positive, or when the schedule gives some job to another
    /// agent than the plan it replaces, which for a [`Strategy::Custom`]
    /// session is the exploiting one. A round that was re-planned while it
    /// ran cannot be replaced. On an error the session is unchanged.
    pub fn choose(&mut self, choice: RoundChoice) -> Result<(), InputError> {
        let Some(open) = self.current() else {
            return Err(invalid(
                "round",
                "the session is finished: no round to choose",
            ));
        };
        if open.replans > 0 {
            return Err(invalid(
                "round",
                format!(
                    "round {} was re-planned while it ran: its schedule cannot be replaced",
                    open.round
                ),
            ));
        }
        let round = open.round;
        let (schedule, lambda) = match choice {
            RoundChoice::Lambda(paper_lambda) => {
                if !(paper_lambda.is_finite() && paper_lambda >= 0.0) {
                    return Err(InputError::OutOfRange {
                        place: "lambda".into(),
                        value: paper_lambda,
                        expected: "a finite number >= 0".into(),
                    });
                }
                let lambda = paper_lambda * self.file.lambda_scale;
                let seed = round_seed(self.file.seed, round, SEARCH_SEED);
                (
                    search(&self.problem, lambda, &self.file.settings, seed),
                    lambda,
                )
            }
            RoundChoice::Schedule(file) => {
                let schedule =
                    Schedule::from_file(&self.problem, &file).map_err(|e| nest("schedule", e))?;
                (schedule, 0.0)
            }
        };
        let exploit = self.exploiting_schedule(round);
        let entry = self.round_entry(round, &schedule, &exploit, lambda);
        *self.file.history.last_mut().expect("a session has a round") = entry;
        *self.schedules.last_mut().expect("a session has a round") = schedule;
        Ok(())
    }

    /// Re-plans the open round at time `now` (seconds from the round's start):
    /// `progress` says, for each job started so far, when it started and, if
    /// it finished, how long it took. Started jobs keep their agent and place
    /// (they and every job before them in their agent's list are pinned);
    /// finished ones count with their observed durations and running ones at
    /// least as long as they have run. The rest are searched again, from the
    /// current schedule, with the round's `lambda`. Returns whether the
    /// schedule changed; on an error the session is unchanged.
    ///
    /// The search's model starts every job at the earliest time the timing
    /// semantics allow, which for a job moved to an agent that has been idle
    /// since before `now` is earlier than it can really start: a re-planned
    /// schedule is judged slightly optimistically.
    pub fn replan(&mut self, now: f64, progress: &[JobProgress]) -> Result<bool, InputError> {
        let conditioned = self.condition(now, progress, Conditioning::Durations)?;
        let best = conditioned.search();
        self.adopt_replan(&conditioned, &best)
    }
}
