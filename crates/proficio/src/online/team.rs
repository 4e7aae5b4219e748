//! A simulated team: people whose true learning curves are hidden from the
//! session that schedules them, and robots that are nearly deterministic.
//!
//! Each person's true curve at a task is drawn around that skill's population
//! prior (its learning state, or the default state built from the skill):
//!
//! `ln (c, k, beta) = log_mean + spread * L (sqrt(shared) w + sqrt(1 - shared) e)`
//!
//! with `L L' = log_covariance`, `w ~ N(0, I)` one draw per person (what makes
//! a person fast or slow at every task) and `e ~ N(0, I)` one per person and
//! task. `spread` scales how different people are (1: as the prior says),
//! `shared` is the share of a person's deviation common to all their tasks.
//! Durations are the true curve at the person's repetition plus Normal noise
//! of the prior's `noise_sd`. A robot's (flat) true `c` is its skill's `c`
//! times `exp(0.02 z)`, its noise the skill's `sd`.
//!
//! Executing a schedule ([`Team::perform`]) draws each job's duration in each
//! agent's order, clamps it to the job's `[min, max]` (and above 1% of its
//! mean, since a recorded time is positive), and times the round by the
//! timing semantics of `FORMAT.md`. Each person's practice grows with every
//! job performed, so rounds carry learning forward.
//!
//! **Cross-training.** With a `transfer` share `tau > 0`, practice at a
//! person's other tasks counts toward each task: the curve is taken at the
//! effective practice `own + tau * elsewhere` ([`crate::model::effective_practice`],
//! the same form as the scheduler's model), where `elsewhere` is every job the
//! person did at their other tasks. A first try at a task after a round of
//! other work is then faster than a novice's. With `tau = 0` the team is the
//! paper's, each task learned only by doing it.

use std::collections::HashMap;

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::error::InputError;
use crate::format::{AgentKind, FORMAT_VERSION, ObservationEntry, ObservationsFile, ProblemFile};
use crate::ids::{AgentId, JobId};
use crate::learning::SkillState;
use crate::model::Problem;
use crate::schedule::Schedule;
use crate::timing::{Plan, Timing};

/// Relative sd of a robot's true `c` around its skill's `c`.
const ROBOT_RELATIVE_SD: f64 = 0.02;

/// Smallest simulated duration, as a share of its mean.
const MIN_RELATIVE_DURATION: f64 = 0.01;

/// How the simulated people differ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeamConfig {
    /// Multiplier of the prior's between-person spread (1: as the prior says;
    /// 0: everyone is the prior's average person).
    pub spread: f64,
    /// Share of a person's deviation that is common to all their tasks, in [0, 1].
    pub shared: f64,
    /// Share of a person's practice at their other tasks that counts toward a
    /// task (cross-training transfer, module documentation), in [0, 1].
    pub transfer: f64,
}

impl Default for TeamConfig {
    /// The generator's shape: about 70% of a person's deviation is shared
    /// (its agent component of `c`, `0.15^2`, over agent and pair, `0.15^2 + 0.10^2`).
    fn default() -> Self {
        TeamConfig {
            spread: 1.0,
            shared: 0.7,
            transfer: 0.0,
        }
    }
}

/// One true skill.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrueSkill {
    /// `(c, k, beta)`.
    pub curve: Vector3<f64>,
    /// Noise sd of a duration, seconds.
    pub sd: f64,
    /// Repetitions done so far.
    pub practice: u32,
}

impl TrueSkill {
    /// The true mean duration after `p` completed repetitions.
    pub fn mean_after(&self, p: f64) -> f64 {
        self.curve[0] + self.curve[1] * (-self.curve[2] * p).exp()
    }
}

/// A round as the team performed it.
#[derive(Clone, Debug, PartialEq)]
pub struct Performance {
    /// Each job's duration, indexed by job.
    pub durations: Vec<f64>,
    /// Each job's true mean duration at the repetition it was (indexed by job).
    pub true_means: Vec<f64>,
    /// Start and finish times by the timing semantics.
    pub timing: Timing,
    /// The times as an operator would record them (with job names).
    pub observations: ObservationsFile,
}

/// A simulated team: hidden true skills, keyed by agent and task name.
#[derive(Clone, Debug, PartialEq)]
pub struct Team {
    skills: HashMap<(String, String), TrueSkill>,
    /// Each agent's repetitions of all their tasks so far.
    done: HashMap<String, u32>,
    transfer: f64,
}

impl Team {
    /// Draws a team around a template's skills (module documentation).
    pub fn draw(
        template: &ProblemFile,
        config: &TeamConfig,
        seed: u64,
    ) -> Result<Team, InputError> {
        if !(config.spread.is_finite() && config.spread >= 0.0) {
            return Err(InputError::OutOfRange {
                place: "spread".into(),
                value: config.spread,
                expected: "a finite number >= 0".into(),
            });
        }
        if !(0.0..=1.0).contains(&config.transfer) {
            return Err(InputError::OutOfRange {
                place: "transfer".into(),
                value: config.transfer,
                expected: "a share of practice elsewhere in [0, 1]".into(),
            });
        }
        if !(0.0..=1.0).contains(&config.shared) {
            return Err(InputError::OutOfRange {
                place: "shared".into(),
                value: config.shared,
                expected: "a share in [0, 1]".into(),
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let normal3 =
            |rng: &mut ChaCha8Rng| Vector3::from_fn(|_, _| StandardNormal.sample(&mut *rng));
        // One person factor per agent, drawn in the template's agent order.
        let factors: HashMap<&str, Vector3<f64>> = template
            .agents
            .iter()
            .map(|a| (a.id.as_str(), normal3(&mut rng)))
            .collect();
        let (a, b) = (config.shared.sqrt(), (1.0 - config.shared).sqrt());
        let mut skills = HashMap::new();
        for (i, entry) in template.skills.iter().enumerate() {
            let kind = template
                .agents
                .iter()
                .find(|a| a.id == entry.agent)
                .map_or(AgentKind::Human, |a| a.kind);
            let state = SkillState::read(&format!("skills[{i}]"), entry, kind)?;
            let own = normal3(&mut rng);
            let skill = if state.is_flat() {
                let c = entry.c * (ROBOT_RELATIVE_SD * own[0]).exp();
                TrueSkill {
                    curve: Vector3::new(c, entry.k, entry.beta),
                    sd: entry.sd,
                    practice: entry.practice,
                }
            } else {
                let population = &state.population;
                let l = population
                    .log_covariance
                    .cholesky()
                    .map_or_else(|| population.log_covariance.map(f64::sqrt), |c| c.l());
                let w = factors
                    .get(entry.agent.as_str())
                    .copied()
                    .unwrap_or_default();
                let z = (w * a + own * b) * config.spread;
                let curve = (population.log_mean + l * z).map(f64::exp);
                TrueSkill {
                    curve,
                    sd: population.noise_sd,
                    practice: entry.practice,
                }
            };
            skills.insert((entry.agent.clone(), entry.task.clone()), skill);
        }
        let mut done: HashMap<String, u32> = HashMap::new();
        for entry in &template.skills {
            let total = done.entry(entry.agent.clone()).or_insert(0);
            *total = total.saturating_add(entry.practice);
        }
        Ok(Team {
            skills,
            done,
            transfer: config.transfer,
        })
    }

    /// The share of practice elsewhere that counts toward a task.
    pub fn transfer(&self) -> f64 {
        self.transfer
    }

    /// The practice that counts toward `skill` of `agent` after `same` more
    /// jobs of its task and `other` of other tasks.
    fn effective(&self, agent: &str, skill: &TrueSkill, same: u32, other: u32) -> f64 {
        let total = self.done.get(agent).copied().unwrap_or(0);
        let own = f64::from(skill.practice) + f64::from(same);
        let elsewhere = f64::from(total.saturating_sub(skill.practice)) + f64::from(other);
        crate::model::effective_practice(own, elsewhere, self.transfer)
    }

    /// The true mean duration of `agent`'s next job of `task`, with the
    /// practice they have now (at the task and, with transfer, elsewhere).
    pub fn next_mean(&self, agent: &str, task: &str) -> Option<f64> {
        self.mean_after_jobs(agent, task, 0, 0)
    }

    /// The true mean duration of `agent`'s job of `task` after `same` more
    /// jobs of the task and `other` of other tasks than they have done now.
    pub fn mean_after_jobs(&self, agent: &str, task: &str, same: u32, other: u32) -> Option<f64> {
        let skill = self.skill(agent, task)?;
        Some(skill.mean_after(self.effective(agent, skill, same, other)))
    }

    /// The true skill of an agent at a task.
    pub fn skill(&self, agent: &str, task: &str) -> Option<&TrueSkill> {
        self.skills.get(&(agent.to_string(), task.to_string()))
    }

    /// Performs a round's schedule of `problem` (whose agents and tasks are the
    /// team's): draws every duration, advances every practice, times the round.
    pub fn perform(
        &mut self,
        problem: &Problem,
        schedule: &Schedule,
        rng: &mut ChaCha8Rng,
    ) -> Performance {
        let n = problem.jobs().len();
        let mut durations = vec![0.0; n];
        let mut true_means = vec![0.0; n];
        for (a, list) in schedule.lists().iter().enumerate() {
            for &job in list {
                let (duration, mean) = self.work(problem, AgentId::from_index(a), job, rng);
                durations[job.index()] = duration;
                true_means[job.index()] = mean;
            }
        }
        let plan = Plan::new(problem, schedule);
        let slot_durations: Vec<f64> = (0..plan.len())
            .map(|s| durations[plan.job(s).index()])
            .collect();
        let timing = plan.timing_for(&slot_durations);
        let observations = observations_of(problem, schedule, &durations, &timing.finish);
        Performance {
            timing,
            durations,
            true_means,
            observations,
        }
    }

    /// `agent` does `job` now: its duration (clamped to the job's `[min, max]`
    /// and above 1% of its mean) and its true mean; the agent's practice grows.
    pub fn work(
        &mut self,
        problem: &Problem,
        agent: AgentId,
        job: JobId,
        rng: &mut ChaCha8Rng,
    ) -> (f64, f64) {
        let spec = problem.job(job);
        let key = (
            problem.agent(agent).name.clone(),
            problem.task(spec.task).name.clone(),
        );
        let skill = self
            .skills
            .get(&key)
            .expect("the schedule's agents and tasks are the team's");
        let mean = skill.mean_after(self.effective(&key.0, skill, 0, 0));
        let z: f64 = StandardNormal.sample(&mut *rng);
        let duration = (mean + skill.sd * z)
            .clamp(spec.min, spec.max)
            .max(MIN_RELATIVE_DURATION * mean);
        let skill = self.skills.get_mut(&key).expect("looked up above");
        skill.practice = skill.practice.saturating_add(1);
        let total = self.done.entry(key.0).or_insert(0);
        *total = total.saturating_add(1);
        (duration, mean)
    }

    /// The makespan of a schedule with every duration at its true mean (the
    /// curve at the repetition each job would be, clamped): what the schedule
    /// is worth, without the noise of one execution.
    pub fn true_makespan(&self, problem: &Problem, schedule: &Schedule) -> f64 {
        let plan = Plan::new(problem, schedule);
        let mut done: HashMap<(usize, usize), u32> = HashMap::new();
        let mut means = vec![0.0; problem.jobs().len()];
        for (a, list) in schedule.lists().iter().enumerate() {
            for (i, &job) in list.iter().enumerate() {
                let spec = problem.job(job);
                let key = (
                    problem.agent(AgentId::from_index(a)).name.clone(),
                    problem.task(spec.task).name.clone(),
                );
                let n = done.entry((a, spec.task.index())).or_insert(0);
                let skill = &self.skills[&key];
                let p = self.effective(&key.0, skill, *n, i as u32 - *n);
                means[job.index()] = skill.mean_after(p).clamp(spec.min, spec.max);
                *n += 1;
            }
        }
        let slot_means: Vec<f64> = (0..plan.len())
            .map(|s| means[plan.job(s).index()])
            .collect();
        plan.timing_for(&slot_means).makespan
    }

    /// The true mean duration of `job` if `agent` did it next.
    pub fn true_mean(&self, problem: &Problem, agent: AgentId, job: JobId) -> Option<f64> {
        let task = &problem.task(problem.job(job).task).name;
        self.next_mean(&problem.agent(agent).name, task)
    }
}

/// A round's times as an operator records them: each agent's jobs in order,
/// with job names and finish times (durations and finishes indexed by job).
pub fn observations_of(
    problem: &Problem,
    schedule: &Schedule,
    durations: &[f64],
    finish: &[f64],
) -> ObservationsFile {
    let mut observations = Vec::with_capacity(durations.len());
    for (a, list) in schedule.lists().iter().enumerate() {
        let agent = &problem.agent(AgentId::from_index(a)).name;
        for &job in list {
            let spec = problem.job(job);
            observations.push(ObservationEntry {
                agent: agent.clone(),
                task: problem.task(spec.task).name.clone(),
                duration: durations[job.index()],
                job: Some(spec.name.clone()),
                finish: Some(finish[job.index()]),
            });
        }
    }
    ObservationsFile {
        version: FORMAT_VERSION,
        round: None,
        observations,
    }
}
