//! The validated problem: agents, tasks, skills, jobs, precedences, deadlines.
//!
//! A [`Problem`] is built only from a [`ProblemFile`] that passes every check of
//! `FORMAT.md`, so code that holds one may rely on its invariants: ids are dense
//! indices, every job's task has a skilled agent, numbers are finite and in
//! range, and the precedence graph is acyclic.

use std::collections::{BTreeMap, HashMap};

use crate::error::{InputError, check_non_negative};
use crate::format::{
    AgentEntry, AgentKind, DeadlineEntry, FORMAT_VERSION, JobEntry, PrecedenceEntry, ProblemFile,
    SkillEntry,
};
use crate::graph::topological_order;
use crate::ids::{AgentId, JobId, TaskId};

/// A member of the team.
#[derive(Clone, Debug, PartialEq)]
pub struct Agent {
    /// The id used in files.
    pub name: String,
    /// Person or robot.
    pub kind: AgentKind,
}

/// A kind of work; jobs are its repetitions.
#[derive(Clone, Debug, PartialEq)]
pub struct Task {
    /// The name used in files.
    pub name: String,
}

/// The learning curve `c + k * exp(-beta * p)`: the expected duration of the
/// repetition that follows `p` completed ones.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LearningCurve {
    /// Asymptotic duration of an expert, seconds.
    pub c: f64,
    /// How much slower a novice is, seconds.
    pub k: f64,
    /// Learning rate per repetition.
    pub beta: f64,
}

impl LearningCurve {
    /// Expected duration after `repetitions` completed repetitions.
    #[inline]
    pub fn mean_after(&self, repetitions: f64) -> f64 {
        self.c + self.k * (-self.beta * repetitions).exp()
    }
}

/// The practice that counts toward a task under cross-training transfer:
/// `own + transfer * elsewhere`, where `own` is the agent's completed
/// repetitions of the task, `elsewhere` those of all their other tasks, and
/// `transfer` the share of practice elsewhere that counts (0: the paper's
/// curves, one per task, learned only by doing the task).
///
/// This is the transfer-of-learning form of the cross-training literature,
/// which counts experience on other, similar work at a discount (Jaber, Kher
/// and Davis, "Countering forgetting through training and deployment", Int.
/// J. Production Economics 85, 2003), and the mechanism the source paper
/// gives for its H1: exposure to other tasks makes a person better at the
/// work as a whole. The simulated world (`online::team`) and the scheduler's
/// model (every expected duration, `Plan`) use this one function.
#[inline]
pub fn effective_practice(own: f64, elsewhere: f64, transfer: f64) -> f64 {
    // Exactly `own` without transfer, so that transfer 0 changes no bit.
    if transfer == 0.0 {
        own
    } else {
        own + transfer * elsewhere
    }
}

/// What an agent knows of a task: its curve, the noise around it, its practice.
#[derive(Clone, Debug, PartialEq)]
pub struct Skill {
    /// The expected duration as a function of (effective) practice.
    pub curve: LearningCurve,
    /// Standard deviation of a duration around the curve, seconds.
    pub sd: f64,
    /// Repetitions completed before this schedule starts.
    pub practice: u32,
    /// The share of the agent's practice at their other tasks that counts
    /// toward this one ([`effective_practice`]; the skill entry's optional
    /// `transfer`, default 0).
    pub transfer: f64,
    /// Repetitions the agent completed at their other tasks before this
    /// schedule starts (the sum of their other skills' `practice`).
    pub elsewhere: u32,
    /// Fields of the skill entry that belong to learning models, kept verbatim.
    pub extra: BTreeMap<String, serde_json::Value>,
}

impl Skill {
    /// Expected duration of the agent's repetition number `practice + n`, with
    /// no other work done in this schedule before it.
    #[inline]
    pub fn mean_of_repetition(&self, n: u32) -> f64 {
        self.mean_after_jobs(n, 0)
    }

    /// Expected duration of the agent's next job of the task after `same`
    /// earlier jobs of this task and `other` of other tasks in this schedule:
    /// the curve at the [`effective_practice`].
    #[inline]
    pub fn mean_after_jobs(&self, same: u32, other: u32) -> f64 {
        self.curve.mean_after(effective_practice(
            f64::from(self.practice) + f64::from(same),
            f64::from(self.elsewhere) + f64::from(other),
            self.transfer,
        ))
    }
}

/// One repetition of a task, with the clamp of its duration.
#[derive(Clone, Debug, PartialEq)]
pub struct Job {
    /// The id used in files.
    pub name: String,
    /// The task repeated.
    pub task: TaskId,
    /// Lower clamp of the duration (0 unless given).
    pub min: f64,
    /// Upper clamp of the duration (infinite unless given).
    pub max: f64,
}

/// `after` may start no earlier than `before` finishes plus `wait`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Precedence {
    /// The job that must finish first.
    pub before: JobId,
    /// The job that waits.
    pub after: JobId,
    /// Minimum time between them, seconds.
    pub wait: f64,
}

/// A deadline, absolute or relative.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Deadline {
    /// `finish(job) <= by`.
    Absolute {
        /// The job that must finish.
        job: JobId,
        /// Time by which it must finish, from the start of the schedule.
        by: f64,
    },
    /// `finish(to) - start(from) <= within`.
    Relative {
        /// The job whose start opens the window.
        from: JobId,
        /// The job whose finish closes it.
        to: JobId,
        /// The length of the window, seconds.
        within: f64,
    },
}

/// The skill entry's optional field with the share of practice elsewhere that
/// counts toward the task ([`effective_practice`]).
pub const TRANSFER_FIELD: &str = "transfer";

/// Repetitions per skill whose expected durations [`Problem`] keeps in a
/// table: enough for any schedule of a task with up to this many jobs, and
/// memory at most `8 * limit` bytes per skill on larger problems.
const REPETITION_TABLE_LIMIT: usize = 1024;

/// A validated problem (see the module documentation for its invariants).
#[derive(Clone, Debug)]
pub struct Problem {
    risk: f64,
    agents: Vec<Agent>,
    tasks: Vec<Task>,
    /// Agent-major matrix: `skills[agent * n_tasks + task]`.
    skills: Vec<Option<Skill>>,
    /// `repetition_means[agent * n_tasks + task][n]`: the skill's
    /// [`Skill::mean_of_repetition`] of `n`, for `n` below the number of jobs
    /// of the task (at most [`REPETITION_TABLE_LIMIT`]). Every schedule the
    /// search builds needs these means, and an `exp` per job and candidate
    /// was a tenth of its cost; the table holds the same numbers, to the bit.
    repetition_means: Vec<Box<[f64]>>,
    /// Whether some skill has a positive transfer (otherwise every job's mean
    /// is its repetition's, from the table).
    any_transfer: bool,
    /// The tasks more than one agent can do, and the agents able to do at
    /// least one of them (the diversity term's normaliser, read for every
    /// candidate the search scores).
    shared_choices: (usize, usize),
    jobs: Vec<Job>,
    precedences: Vec<Precedence>,
    deadlines: Vec<Deadline>,
    /// Incoming precedences of each job, as `(before, wait)`.
    predecessors: Vec<Vec<(JobId, f64)>>,
    /// Outgoing precedences of each job.
    successors: Vec<Vec<JobId>>,
    /// The agents skilled for each task, in agent order.
    skilled: Vec<Vec<AgentId>>,
    agent_index: HashMap<String, AgentId>,
    task_index: HashMap<String, TaskId>,
    job_index: HashMap<String, JobId>,
}

impl Problem {
    /// Parses and validates a problem from JSON text.
    pub fn from_json(text: &str) -> Result<Problem, InputError> {
        Problem::from_file(crate::parse::from_text(text)?)
    }

    /// Validates a problem file (every check of `FORMAT.md`).
    pub fn from_file(file: ProblemFile) -> Result<Problem, InputError> {
        check_risk("risk", file.risk)?;
        let (agents, agent_index) = validate_agents(&file.agents)?;
        let mut tasks: Vec<Task> = Vec::new();
        let mut task_index: HashMap<String, TaskId> = HashMap::new();
        let mut skill_entries: Vec<(AgentId, TaskId, Skill)> = Vec::new();
        let mut skill_place: HashMap<(AgentId, TaskId), usize> = HashMap::new();
        for (i, entry) in file.skills.iter().enumerate() {
            let place = format!("skills[{i}]");
            let agent = *agent_index.get(&entry.agent).ok_or_else(|| {
                InputError::unknown_reference(
                    format!("{place}.agent"),
                    "agent",
                    entry.agent.clone(),
                )
            })?;
            check_id(&format!("{place}.task"), &entry.task)?;
            let task = *task_index.entry(entry.task.clone()).or_insert_with(|| {
                tasks.push(Task {
                    name: entry.task.clone(),
                });
                TaskId::from_index(tasks.len() - 1)
            });
            if let Some(first) = skill_place.insert((agent, task), i) {
                return Err(InputError::DuplicateId {
                    place,
                    what: "skill",
                    id: format!("{} at {}", entry.agent, entry.task),
                    first: format!("skills[{first}]"),
                });
            }
            skill_entries.push((agent, task, validate_skill(&place, entry)?));
        }
        let n_tasks = tasks.len();
        let mut skills: Vec<Option<Skill>> = vec![None; agents.len() * n_tasks];
        let mut skilled: Vec<Vec<AgentId>> = vec![Vec::new(); n_tasks];
        // Each agent's practice at all their tasks, for each skill's practice elsewhere.
        let mut total_practice = vec![0u64; agents.len()];
        for (agent, _, skill) in &skill_entries {
            total_practice[agent.index()] += u64::from(skill.practice);
        }
        let mut any_transfer = false;
        for (agent, task, mut skill) in skill_entries {
            let elsewhere = total_practice[agent.index()] - u64::from(skill.practice);
            skill.elsewhere = u32::try_from(elsewhere).unwrap_or(u32::MAX);
            any_transfer |= skill.transfer > 0.0;
            skills[agent.index() * n_tasks + task.index()] = Some(skill);
            skilled[task.index()].push(agent);
        }
        for list in &mut skilled {
            list.sort();
        }

        let (jobs, job_index) = validate_jobs(&file.jobs, &task_index)?;
        let precedences = validate_precedences(&file.precedence, &job_index)?;
        let mut predecessors: Vec<Vec<(JobId, f64)>> = vec![Vec::new(); jobs.len()];
        let mut successors: Vec<Vec<u32>> = vec![Vec::new(); jobs.len()];
        for p in &precedences {
            predecessors[p.after.index()].push((p.before, p.wait));
            successors[p.before.index()].push(p.after.0);
        }
        if let Err(cycle) = topological_order(&successors) {
            return Err(InputError::PrecedenceCycle {
                jobs: cycle
                    .iter()
                    .map(|&j| jobs[j as usize].name.clone())
                    .collect(),
            });
        }
        let deadlines = file
            .deadlines
            .iter()
            .enumerate()
            .map(|(i, d)| validate_deadline(&format!("deadlines[{i}]"), d, &job_index))
            .collect::<Result<Vec<_>, _>>()?;

        let shared_choices = {
            let mut able = vec![false; agents.len()];
            let mut tasks = 0;
            for list in skilled.iter().filter(|list| list.len() > 1) {
                tasks += 1;
                for a in list {
                    able[a.index()] = true;
                }
            }
            (tasks, able.iter().filter(|&&a| a).count())
        };
        let mut jobs_of_task = vec![0usize; n_tasks];
        for job in &jobs {
            jobs_of_task[job.task.index()] += 1;
        }
        let repetition_means = skills
            .iter()
            .enumerate()
            .map(|(i, skill)| match skill {
                Some(skill) => (0..jobs_of_task[i % n_tasks].min(REPETITION_TABLE_LIMIT) as u32)
                    .map(|n| skill.mean_of_repetition(n))
                    .collect(),
                None => Box::default(),
            })
            .collect();
        Ok(Problem {
            risk: file.risk,
            agents,
            tasks,
            skills,
            repetition_means,
            any_transfer,
            shared_choices,
            jobs,
            precedences,
            deadlines,
            predecessors,
            successors: successors
                .into_iter()
                .map(|s| s.into_iter().map(JobId).collect())
                .collect(),
            skilled,
            agent_index,
            task_index,
            job_index,
        })
    }

    /// A deadline in words, with job names: `job by 400` or `to within 300 of from's start`.
    pub fn describe_deadline(&self, deadline: &Deadline) -> String {
        match *deadline {
            Deadline::Absolute { job, by } => format!("{} by {by}", self.job(job).name),
            Deadline::Relative { from, to, within } => format!(
                "{} within {within} of {}'s start",
                self.job(to).name,
                self.job(from).name
            ),
        }
    }

    /// The problem in the version-1 file format (the inverse of [`Problem::from_file`]).
    pub fn to_file(&self) -> ProblemFile {
        let agents = self
            .agents
            .iter()
            .map(|a| AgentEntry {
                id: a.name.clone(),
                kind: a.kind,
            })
            .collect();
        let mut skills = Vec::new();
        for (a, agent) in self.agents.iter().enumerate() {
            for (t, task) in self.tasks.iter().enumerate() {
                if let Some(skill) = &self.skills[a * self.tasks.len() + t] {
                    skills.push(SkillEntry {
                        agent: agent.name.clone(),
                        task: task.name.clone(),
                        c: skill.curve.c,
                        k: skill.curve.k,
                        beta: skill.curve.beta,
                        sd: skill.sd,
                        practice: skill.practice,
                        extra: skill.extra.clone(),
                    });
                }
            }
        }
        let jobs = self
            .jobs
            .iter()
            .map(|j| JobEntry {
                id: j.name.clone(),
                task: self.tasks[j.task.index()].name.clone(),
                min: (j.min != 0.0).then_some(j.min),
                max: j.max.is_finite().then_some(j.max),
            })
            .collect();
        let precedence = self
            .precedences
            .iter()
            .map(|p| PrecedenceEntry {
                before: self.jobs[p.before.index()].name.clone(),
                after: self.jobs[p.after.index()].name.clone(),
                wait: p.wait,
            })
            .collect();
        let deadlines = self
            .deadlines
            .iter()
            .map(|d| match *d {
                Deadline::Absolute { job, by } => DeadlineEntry {
                    job: Some(self.jobs[job.index()].name.clone()),
                    by: Some(by),
                    ..DeadlineEntry::default()
                },
                Deadline::Relative { from, to, within } => DeadlineEntry {
                    from: Some(self.jobs[from.index()].name.clone()),
                    to: Some(self.jobs[to.index()].name.clone()),
                    within: Some(within),
                    ..DeadlineEntry::default()
                },
            })
            .collect();
        ProblemFile {
            version: FORMAT_VERSION,
            risk: self.risk,
            agents,
            skills,
            jobs,
            precedence,
            deadlines,
        }
    }

    /// The largest acceptable probability that any deadline is missed.
    pub fn risk(&self) -> f64 {
        self.risk
    }
    /// The agents, indexed by [`AgentId`].
    pub fn agents(&self) -> &[Agent] {
        &self.agents
    }
    /// One agent.
    pub fn agent(&self, id: AgentId) -> &Agent {
        &self.agents[id.index()]
    }
    /// The tasks, indexed by [`TaskId`].
    pub fn tasks(&self) -> &[Task] {
        &self.tasks
    }
    /// One task.
    pub fn task(&self, id: TaskId) -> &Task {
        &self.tasks[id.index()]
    }
    /// The jobs, indexed by [`JobId`].
    pub fn jobs(&self) -> &[Job] {
        &self.jobs
    }
    /// One job.
    pub fn job(&self, id: JobId) -> &Job {
        &self.jobs[id.index()]
    }
    /// The expected duration of `agent`'s repetition number `practice + n` of
    /// `task`, [`Skill::mean_of_repetition`] from a table; `None` without the skill.
    #[inline]
    pub fn repetition_mean(&self, agent: AgentId, task: TaskId, n: u32) -> Option<f64> {
        let i = agent.index() * self.tasks.len() + task.index();
        let skill = self.skills[i].as_ref()?;
        Some(
            self.repetition_means[i]
                .get(n as usize)
                .copied()
                .unwrap_or_else(|| skill.mean_of_repetition(n)),
        )
    }

    /// The expected duration of `agent`'s next job of `task` after `same`
    /// earlier jobs of the task and `other` of other tasks in this schedule
    /// ([`Skill::mean_after_jobs`]); the table of [`Problem::repetition_mean`]
    /// whenever practice elsewhere cannot matter. `None` without the skill.
    #[inline]
    pub fn job_mean(&self, agent: AgentId, task: TaskId, same: u32, other: u32) -> Option<f64> {
        if !self.any_transfer || other == 0 {
            return self.repetition_mean(agent, task, same);
        }
        let skill = self.skill(agent, task)?;
        if skill.transfer == 0.0 {
            self.repetition_mean(agent, task, same)
        } else {
            Some(skill.mean_after_jobs(same, other))
        }
    }

    /// Whether some skill counts practice at other tasks (a positive `transfer`).
    pub fn has_transfer(&self) -> bool {
        self.any_transfer
    }

    /// The agent's skill at the task, if it has one.
    #[inline]
    pub fn skill(&self, agent: AgentId, task: TaskId) -> Option<&Skill> {
        self.skills[agent.index() * self.tasks.len() + task.index()].as_ref()
    }
    /// The tasks that more than one agent can do, and the agents able to do at
    /// least one of them (0 and 0 when no task is shared).
    pub fn shared_choices(&self) -> (usize, usize) {
        self.shared_choices
    }
    /// The agents skilled for a task, in agent order (never empty for a job's task).
    pub fn skilled_agents(&self, task: TaskId) -> &[AgentId] {
        &self.skilled[task.index()]
    }
    /// All precedences, in file order.
    pub fn precedences(&self) -> &[Precedence] {
        &self.precedences
    }
    /// The precedences into `job`, as `(before, wait)`.
    pub fn predecessors(&self, job: JobId) -> &[(JobId, f64)] {
        &self.predecessors[job.index()]
    }
    /// The jobs that wait for `job` by a precedence.
    pub fn successors(&self, job: JobId) -> &[JobId] {
        &self.successors[job.index()]
    }
    /// All deadlines, in file order.
    pub fn deadlines(&self) -> &[Deadline] {
        &self.deadlines
    }
    /// Looks an agent up by its id (for the edges of the program only).
    pub fn agent_by_name(&self, name: &str) -> Option<AgentId> {
        self.agent_index.get(name).copied()
    }
    /// Looks a task up by its name (for the edges of the program only).
    pub fn task_by_name(&self, name: &str) -> Option<TaskId> {
        self.task_index.get(name).copied()
    }
    /// Looks a job up by its id (for the edges of the program only).
    pub fn job_by_name(&self, name: &str) -> Option<JobId> {
        self.job_index.get(name).copied()
    }
}

fn check_id(place: &str, id: &str) -> Result<(), InputError> {
    if id.is_empty() {
        Err(InputError::Invalid {
            place: place.to_string(),
            message: "ids must be non-empty strings".into(),
        })
    } else {
        Ok(())
    }
}

fn check_risk(place: &str, risk: f64) -> Result<(), InputError> {
    if risk.is_finite() && risk > 0.0 && risk < 1.0 {
        Ok(())
    } else {
        Err(InputError::OutOfRange {
            place: place.to_string(),
            value: risk,
            expected: "risk must lie strictly between 0 and 1".into(),
        })
    }
}

fn validate_agents(
    entries: &[AgentEntry],
) -> Result<(Vec<Agent>, HashMap<String, AgentId>), InputError> {
    let mut index = HashMap::new();
    let mut agents = Vec::with_capacity(entries.len());
    for (i, entry) in entries.iter().enumerate() {
        let place = format!("agents[{i}]");
        check_id(&format!("{place}.id"), &entry.id)?;
        if let Some(first) = index.insert(entry.id.clone(), AgentId::from_index(i)) {
            return Err(InputError::DuplicateId {
                place: format!("{place}.id"),
                what: "agent id",
                id: entry.id.clone(),
                first: format!("agents[{}]", first.0),
            });
        }
        agents.push(Agent {
            name: entry.id.clone(),
            kind: entry.kind,
        });
    }
    Ok((agents, index))
}

fn validate_skill(place: &str, entry: &SkillEntry) -> Result<Skill, InputError> {
    let c = check_non_negative(format!("{place}.c"), entry.c)?;
    let k = check_non_negative(format!("{place}.k"), entry.k)?;
    let beta = check_non_negative(format!("{place}.beta"), entry.beta)?;
    let sd = check_non_negative(format!("{place}.sd"), entry.sd)?;
    if c + k <= 0.0 {
        return Err(InputError::Invalid {
            place: place.to_string(),
            message: format!(
                "c + k must be positive (a first repetition takes time), found c = {c}, k = {k}"
            ),
        });
    }
    let transfer = match entry.extra.get(TRANSFER_FIELD) {
        None => 0.0,
        Some(value) => match value.as_f64() {
            Some(t) if (0.0..=1.0).contains(&t) => t,
            Some(t) => {
                return Err(InputError::OutOfRange {
                    place: format!("{place}.{TRANSFER_FIELD}"),
                    value: t,
                    expected: "a share of practice elsewhere in [0, 1]".into(),
                });
            }
            None => {
                return Err(InputError::Shape {
                    place: format!("{place}.{TRANSFER_FIELD}"),
                    message: format!("expected a number in [0, 1], found {value}"),
                });
            }
        },
    };
    Ok(Skill {
        curve: LearningCurve { c, k, beta },
        sd,
        practice: entry.practice,
        transfer,
        elsewhere: 0,
        extra: entry.extra.clone(),
    })
}

fn validate_jobs(
    entries: &[JobEntry],
    task_index: &HashMap<String, TaskId>,
) -> Result<(Vec<Job>, HashMap<String, JobId>), InputError> {
    if u32::try_from(entries.len()).is_err() {
        return Err(InputError::Invalid {
            place: "jobs".into(),
            message: "too many jobs".into(),
        });
    }
    let mut index = HashMap::new();
    let mut jobs = Vec::with_capacity(entries.len());
    for (i, entry) in entries.iter().enumerate() {
        let place = format!("jobs[{i}]");
        check_id(&format!("{place}.id"), &entry.id)?;
        if let Some(first) = index.insert(entry.id.clone(), JobId::from_index(i)) {
            return Err(InputError::DuplicateId {
                place: format!("{place}.id"),
                what: "job id",
                id: entry.id.clone(),
                first: format!("jobs[{}]", first.0),
            });
        }
        let task = *task_index
            .get(&entry.task)
            .ok_or_else(|| InputError::NoSkilledAgent {
                place: format!("{place}.task"),
                job: entry.id.clone(),
                task: entry.task.clone(),
            })?;
        let min = match entry.min {
            Some(v) => check_non_negative(format!("{place}.min"), v)?,
            None => 0.0,
        };
        let max = match entry.max {
            Some(v) => check_non_negative(format!("{place}.max"), v)?,
            None => f64::INFINITY,
        };
        if min > max {
            return Err(InputError::Invalid {
                place: place.clone(),
                message: format!("min ({min}) exceeds max ({max}) for job `{}`", entry.id),
            });
        }
        jobs.push(Job {
            name: entry.id.clone(),
            task,
            min,
            max,
        });
    }
    Ok((jobs, index))
}

fn lookup_job(
    place: String,
    name: &str,
    job_index: &HashMap<String, JobId>,
) -> Result<JobId, InputError> {
    job_index
        .get(name)
        .copied()
        .ok_or_else(|| InputError::unknown_reference(place, "job", name.to_string()))
}

fn validate_precedences(
    entries: &[PrecedenceEntry],
    job_index: &HashMap<String, JobId>,
) -> Result<Vec<Precedence>, InputError> {
    entries
        .iter()
        .enumerate()
        .map(|(i, entry)| {
            let place = format!("precedence[{i}]");
            let before = lookup_job(format!("{place}.before"), &entry.before, job_index)?;
            let after = lookup_job(format!("{place}.after"), &entry.after, job_index)?;
            let wait = check_non_negative(format!("{place}.wait"), entry.wait)?;
            if before == after {
                return Err(InputError::Invalid {
                    place,
                    message: format!(
                        "job `{}` cannot precede itself (a cycle of one job)",
                        entry.before
                    ),
                });
            }
            Ok(Precedence {
                before,
                after,
                wait,
            })
        })
        .collect()
}

fn validate_deadline(
    place: &str,
    entry: &DeadlineEntry,
    job_index: &HashMap<String, JobId>,
) -> Result<Deadline, InputError> {
    match entry {
        DeadlineEntry {
            job: Some(job),
            by: Some(by),
            from: None,
            to: None,
            within: None,
        } => Ok(Deadline::Absolute {
            job: lookup_job(format!("{place}.job"), job, job_index)?,
            by: check_non_negative(format!("{place}.by"), *by)?,
        }),
        DeadlineEntry {
            job: None,
            by: None,
            from: Some(from),
            to: Some(to),
            within: Some(within),
        } => Ok(Deadline::Relative {
            from: lookup_job(format!("{place}.from"), from, job_index)?,
            to: lookup_job(format!("{place}.to"), to, job_index)?,
            within: check_non_negative(format!("{place}.within"), *within)?,
        }),
        _ => Err(InputError::Invalid {
            place: place.to_string(),
            message: "a deadline is either absolute, {\"job\", \"by\"}, or relative, \
                      {\"from\", \"to\", \"within\"}, with exactly those fields"
                .into(),
        }),
    }
}
