//! Random problems by the simulation recipe of Liu, Natarajan and Gombolay.
//!
//! Each learning-curve parameter of an agent at a task is the sum of three
//! components: one of the task, one of the agent, and one of the pair. The task
//! component sets the scale; the agent and pair components are proportional
//! to it (a person is, say, 15% slower than average at everything and a further
//! 5% slower at this task). The distributions (all documented on
//! [`GeneratorConfig`] and in `proficio generate --help`):
//!
//! | quantity | distribution |
//! | --- | --- |
//! | task component of `c`, `k`, `beta` | `U(30, 90)` s, `U(20, 80)` s, `U(0.2, 0.8)` |
//! | agent component (humans) | task component times `N(0, 0.15^2)`, `N(0, 0.20^2)`, `N(0, 0.20^2)` |
//! | pair component (humans) | task component times `N(0, 0.10^2)` for each parameter |
//! | floor | each parameter at least 0.2 times its task component |
//! | hidden noise `sd` (humans) | `(c + k)` times `U(0.05, 0.15)` per agent and task |
//! | robots | skilled for each task with probability 1/2 (at least one task); `c` = task `c` times `U(0.6, 1.2)`, `k = beta = 0`, `sd = 0.02 c` |
//! | preconditions per job | 0, 1, 2 or 3 with weights 0.4, 0.3, 0.2, 0.1, on distinct earlier jobs |
//! | wait of a precondition | 0 with probability 1/2, else `U(0.05, 0.30)` times the mean first-repetition duration |
//! | deadline | each job with probability 1/5: `by = max(U(0.6, 1.0) H, 1.5 L)` |
//! | duration clamp | `min` = 0.25 times the fastest skilled `c`, `max` = 5 times the slowest skilled `c + k` |
//!
//! `H`, the time allowed, is `(mu + 3 sigma) / n_agents`, where `mu` is the total
//! expected work (each job's first-repetition mean averaged over its skilled
//! agents) and `sigma` the square root of the summed variances; `L` is the job's
//! critical path (fastest agent, waits included). Jobs of task `t` are named
//! `t#1, t#2, ...`; tasks are dealt to jobs in turn, so `--jobs 100
//! --repetitions 5` gives 20 tasks of 5 jobs each.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::format::{
    AgentEntry, AgentKind, DeadlineEntry, FORMAT_VERSION, JobEntry, PrecedenceEntry, ProblemFile,
    SkillEntry,
};

/// The size and shape of a generated problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeneratorConfig {
    /// Number of jobs (at least 1).
    pub jobs: usize,
    /// Number of agents, humans and robots (at least 1).
    pub agents: usize,
    /// Number of humans among the agents; `None` leaves one robot in three.
    pub humans: Option<usize>,
    /// Jobs per task (at least 1).
    pub repetitions: usize,
    /// The overall risk written into the problem.
    pub risk: f64,
    /// Share of jobs that carry a deadline.
    pub deadline_share: f64,
}

impl Default for GeneratorConfig {
    fn default() -> Self {
        GeneratorConfig {
            jobs: 20,
            agents: 3,
            humans: None,
            repetitions: 4,
            risk: 0.05,
            deadline_share: 0.2,
        }
    }
}

/// Why a configuration cannot be generated.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GeneratorError {
    /// A count or share outside its range.
    #[error("{0}")]
    Config(String),
}

impl GeneratorConfig {
    /// The number of humans this configuration yields.
    pub fn human_count(&self) -> usize {
        self.humans.unwrap_or(if self.agents <= 1 {
            self.agents
        } else {
            self.agents - (self.agents / 3).max(1)
        })
    }

    fn check(&self) -> Result<(), GeneratorError> {
        let fail = |m: &str| Err(GeneratorError::Config(m.to_string()));
        if self.jobs == 0 {
            return fail("--jobs must be at least 1");
        }
        if self.jobs > 1_000_000 {
            return fail("--jobs must be at most 1000000");
        }
        if self.agents == 0 {
            return fail("--agents must be at least 1");
        }
        if self.agents > 10_000 {
            return fail("--agents must be at most 10000");
        }
        if self.repetitions == 0 {
            return fail("--repetitions must be at least 1");
        }
        if self.human_count() > self.agents {
            return fail("--humans cannot exceed --agents");
        }
        if !(self.risk > 0.0 && self.risk < 1.0) {
            return fail("--risk must lie strictly between 0 and 1");
        }
        if !(0.0..=1.0).contains(&self.deadline_share) {
            return fail("the deadline share must lie in [0, 1]");
        }
        Ok(())
    }
}

/// Parameters of one task's curve before the agent and pair components.
struct TaskBase {
    c: f64,
    k: f64,
    beta: f64,
}

fn round_to(x: f64, step: f64) -> f64 {
    (x / step).round() * step
}

/// Generates a problem; the same configuration and seed give the same problem.
pub fn generate(config: &GeneratorConfig, seed: u64) -> Result<ProblemFile, GeneratorError> {
    config.check()?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n_tasks = config.jobs.div_ceil(config.repetitions);
    let n_humans = config.human_count();
    let n_robots = config.agents - n_humans;
    let width = n_tasks.to_string().len();
    let task_names: Vec<String> = (1..=n_tasks).map(|t| format!("task-{t:0width$}")).collect();

    let bases: Vec<TaskBase> = (0..n_tasks)
        .map(|_| TaskBase {
            c: rng.random_range(30.0..90.0),
            k: rng.random_range(20.0..80.0),
            beta: rng.random_range(0.2..0.8),
        })
        .collect();

    let normal = |sd: f64| Normal::new(0.0, sd).expect("positive standard deviation");
    let mut agents = Vec::with_capacity(config.agents);
    // skills[a][t] = Some((c, k, beta, sd))
    let mut skills: Vec<Vec<Option<[f64; 4]>>> = Vec::with_capacity(config.agents);
    for h in 1..=n_humans {
        agents.push(AgentEntry {
            id: format!("human-{h}"),
            kind: AgentKind::Human,
        });
        let agent_c = normal(0.15).sample(&mut rng);
        let agent_k = normal(0.20).sample(&mut rng);
        let agent_beta = normal(0.20).sample(&mut rng);
        let row = bases
            .iter()
            .map(|b| {
                let pair = normal(0.10);
                let c = (b.c * (1.0 + agent_c + pair.sample(&mut rng))).max(0.2 * b.c);
                let k = (b.k * (1.0 + agent_k + pair.sample(&mut rng))).max(0.2 * b.k);
                let beta = (b.beta * (1.0 + agent_beta + pair.sample(&mut rng))).max(0.2 * b.beta);
                let sd = (c + k) * rng.random_range(0.05..0.15);
                Some([c, k, beta, sd])
            })
            .collect();
        skills.push(row);
    }
    for r in 1..=n_robots {
        agents.push(AgentEntry {
            id: format!("robot-{r}"),
            kind: AgentKind::Robot,
        });
        let mut row: Vec<Option<[f64; 4]>> = bases
            .iter()
            .map(|b| {
                rng.random_bool(0.5).then(|| {
                    let c = b.c * rng.random_range(0.6..1.2);
                    [c, 0.0, 0.0, 0.02 * c]
                })
            })
            .collect();
        if row.iter().all(Option::is_none) {
            let t = rng.random_range(0..n_tasks);
            let c = bases[t].c * rng.random_range(0.6..1.2);
            row[t] = Some([c, 0.0, 0.0, 0.02 * c]);
        }
        skills.push(row);
    }
    // Without humans, every task still needs a skilled robot.
    for (t, base) in bases.iter().enumerate() {
        if skills.iter().all(|row| row[t].is_none()) {
            let a = rng.random_range(0..config.agents);
            let c = base.c * rng.random_range(0.6..1.2);
            skills[a][t] = Some([c, 0.0, 0.0, 0.02 * c]);
        }
    }
    // Round for readable files; rounding keeps every parameter positive.
    for row in &mut skills {
        for [c, k, beta, sd] in row.iter_mut().flatten() {
            *c = round_to(*c, 0.01);
            *k = round_to(*k, 0.01);
            *beta = round_to(*beta, 0.001);
            *sd = round_to(*sd, 0.01);
        }
    }

    // Per task: mean first-repetition duration over skilled agents, its variance,
    // the fastest mean, and the clamp.
    struct TaskStats {
        mean: f64,
        variance: f64,
        fastest: f64,
        min: f64,
        max: f64,
    }
    let stats: Vec<TaskStats> = (0..n_tasks)
        .map(|t| {
            let skilled: Vec<[f64; 4]> = skills.iter().filter_map(|row| row[t]).collect();
            let count = skilled.len() as f64;
            TaskStats {
                mean: skilled.iter().map(|s| s[0] + s[1]).sum::<f64>() / count,
                variance: skilled.iter().map(|s| s[3] * s[3]).sum::<f64>() / count,
                fastest: skilled
                    .iter()
                    .map(|s| s[0] + s[1])
                    .fold(f64::INFINITY, f64::min),
                min: round_to(
                    0.25 * skilled.iter().map(|s| s[0]).fold(f64::INFINITY, f64::min),
                    0.1,
                ),
                max: round_to(
                    5.0 * skilled.iter().map(|s| s[0] + s[1]).fold(0.0, f64::max),
                    1.0,
                ),
            }
        })
        .collect();
    let job_task: Vec<usize> = (0..config.jobs).map(|j| j % n_tasks).collect();
    let jobs: Vec<JobEntry> = (0..config.jobs)
        .map(|j| JobEntry {
            id: format!("{}#{}", task_names[job_task[j]], j / n_tasks + 1),
            task: task_names[job_task[j]].clone(),
            min: Some(stats[job_task[j]].min),
            max: Some(stats[job_task[j]].max),
        })
        .collect();

    let mean_first_duration = stats.iter().map(|s| s.mean).sum::<f64>() / n_tasks as f64;
    let mut precedence = Vec::new();
    // Earliest finish of each job with the fastest agent, waits included (jobs
    // only depend on earlier jobs, so index order is topological).
    let mut critical_path = vec![0.0f64; config.jobs];
    for j in 0..config.jobs {
        let weights = [0.4, 0.3, 0.2, 0.1];
        let u: f64 = rng.random();
        let mut wanted = 0;
        let mut acc = 0.0;
        for (m, w) in weights.iter().enumerate() {
            acc += w;
            if u < acc {
                wanted = m;
                break;
            }
            wanted = m;
        }
        let count = wanted.min(j);
        let mut chosen: Vec<usize> = Vec::with_capacity(count);
        while chosen.len() < count {
            let before = rng.random_range(0..j);
            if !chosen.contains(&before) {
                chosen.push(before);
            }
        }
        chosen.sort_unstable();
        let mut release = 0.0f64;
        for before in chosen {
            let wait = if rng.random_bool(0.5) {
                round_to(rng.random_range(0.05..0.30) * mean_first_duration, 0.1)
            } else {
                0.0
            };
            release = release.max(critical_path[before] + wait);
            precedence.push(PrecedenceEntry {
                before: jobs[before].id.clone(),
                after: jobs[j].id.clone(),
                wait,
            });
        }
        critical_path[j] = release + stats[job_task[j]].fastest;
    }

    let total_mean: f64 = job_task.iter().map(|&t| stats[t].mean).sum();
    let total_sd: f64 = job_task
        .iter()
        .map(|&t| stats[t].variance)
        .sum::<f64>()
        .sqrt();
    let allowed = (total_mean + 3.0 * total_sd) / config.agents as f64;
    let mut deadlines = Vec::new();
    for (j, job) in jobs.iter().enumerate() {
        if rng.random_bool(config.deadline_share) {
            let by = (rng.random_range(0.6..1.0) * allowed).max(1.5 * critical_path[j]);
            deadlines.push(DeadlineEntry {
                job: Some(job.id.clone()),
                by: Some(round_to(by, 1.0)),
                ..DeadlineEntry::default()
            });
        }
    }

    let mut skill_entries = Vec::new();
    for (a, row) in skills.iter().enumerate() {
        for (t, s) in row.iter().enumerate() {
            if let Some([c, k, beta, sd]) = *s {
                skill_entries.push(SkillEntry {
                    agent: agents[a].id.clone(),
                    task: task_names[t].clone(),
                    c,
                    k,
                    beta,
                    sd,
                    practice: 0,
                    extra: Default::default(),
                });
            }
        }
    }
    Ok(ProblemFile {
        version: FORMAT_VERSION,
        risk: config.risk,
        agents,
        skills: skill_entries,
        jobs,
        precedence,
        deadlines,
    })
}

/// A generated problem of `jobs` jobs and `agents` agents with the default
/// settings otherwise, validated: the fixture of the experiments, the
/// benchmarks and the tests.
///
/// # Panics
///
/// If `jobs` or `agents` is 0 (out of the generator's range).
pub fn generated_problem(jobs: usize, agents: usize, seed: u64) -> crate::model::Problem {
    let config = GeneratorConfig {
        jobs,
        agents,
        ..GeneratorConfig::default()
    };
    crate::model::Problem::from_file(generate(&config, seed).expect("a valid configuration"))
        .expect("generated problems are valid")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Problem;

    /// The problem of `jobs` jobs from `seed`, the defaults otherwise.
    fn with_jobs(jobs: usize, seed: u64) -> ProblemFile {
        let config = GeneratorConfig {
            jobs,
            ..GeneratorConfig::default()
        };
        generate(&config, seed).unwrap()
    }

    #[test]
    fn the_same_seed_gives_the_same_problem() {
        let config = GeneratorConfig::default();
        assert_eq!(generate(&config, 7).unwrap(), generate(&config, 7).unwrap());
        assert_ne!(generate(&config, 7).unwrap(), generate(&config, 8).unwrap());
    }

    #[test]
    fn generated_problems_are_valid_for_many_shapes() {
        for (jobs, agents, humans, repetitions) in [
            (1, 1, None, 1),
            (10, 2, None, 3),
            (50, 5, Some(0), 2),
            (100, 3, Some(3), 5),
        ] {
            let config = GeneratorConfig {
                jobs,
                agents,
                humans,
                repetitions,
                ..GeneratorConfig::default()
            };
            for seed in 0..5 {
                let file = generate(&config, seed).unwrap();
                assert_eq!(file.jobs.len(), jobs);
                assert_eq!(file.agents.len(), agents);
                Problem::from_file(file).unwrap();
            }
        }
    }

    #[test]
    fn the_default_team_has_humans_and_robots() {
        let file = generate(&GeneratorConfig::default(), 1).unwrap();
        let humans = file
            .agents
            .iter()
            .filter(|a| a.kind == AgentKind::Human)
            .count();
        assert_eq!(humans, 2);
        assert_eq!(file.agents.len() - humans, 1);
        for s in file.skills.iter().filter(|s| s.agent.starts_with("robot")) {
            assert_eq!(s.k, 0.0);
        }
    }

    #[test]
    fn about_one_job_in_five_has_a_deadline() {
        // 5000 jobs: the count is Binomial(5000, 0.2), sd = sqrt(5000 * 0.16) ~ 28.3.
        let file = with_jobs(5000, 3);
        let n = file.deadlines.len() as f64;
        assert!((n - 1000.0).abs() < 3.0 * 28.3, "{n} deadlines");
    }

    #[test]
    fn precondition_counts_follow_the_weights() {
        let file = with_jobs(4000, 5);
        // Mean preconditions per job: 0.3 + 0.4 + 0.3 = 1.0; the count has variance 1.0
        // per job, so the total over 4000 jobs has sd ~ 63.
        let total = file.precedence.len() as f64;
        assert!((total - 4000.0).abs() < 3.0 * 63.3, "{total} precedences");
        let with_wait = file.precedence.iter().filter(|p| p.wait > 0.0).count() as f64;
        let half = total / 2.0;
        assert!(
            (with_wait - half).abs() < 3.0 * (total * 0.25).sqrt(),
            "{with_wait} waits"
        );
    }

    #[test]
    fn bad_configurations_are_rejected() {
        for config in [
            GeneratorConfig {
                jobs: 0,
                ..GeneratorConfig::default()
            },
            GeneratorConfig {
                agents: 0,
                ..GeneratorConfig::default()
            },
            GeneratorConfig {
                humans: Some(4),
                ..GeneratorConfig::default()
            },
            GeneratorConfig {
                repetitions: 0,
                ..GeneratorConfig::default()
            },
            GeneratorConfig {
                risk: 1.0,
                ..GeneratorConfig::default()
            },
        ] {
            assert!(generate(&config, 0).is_err(), "{config:?}");
        }
    }
}
