//! `solve` as every front end runs it: the start schedule and its pinned
//! jobs, the options checked, the evolutionary search, and the schedule file
//! that comes out. The command line and the Python package both call
//! [`solve`], so the same problem, options and seed give the same schedule
//! from either.

use std::time::{Duration, Instant};

use crate::format::ScheduleFile;
use crate::ids::JobId;
use crate::model::Problem;
use crate::schedule::Schedule;
use crate::search::cp::{self, CpConfig, Surrogate};
use crate::search::evolution::{
    Evolution, Limits, Progress, Repair, SearchProblem, SearchResult, run,
};
use crate::search::greedy::earliest_deadline_first;
use crate::search::objective::{Objective, Scorer};

/// What [`solve`] is asked to do.
#[derive(Clone, Debug)]
pub struct SolveConfig {
    /// The objective (lambda, the makespan term, the risk allocation).
    pub objective: Objective,
    /// Candidates kept per generation (offspring: twice as many).
    pub population: usize,
    /// Stop after this many generations (with a seed, the result is then
    /// the same on every machine).
    pub generations: Option<usize>,
    /// Stop after this many seconds.
    pub time_limit: f64,
    /// Seed of the search.
    pub seed: u64,
    /// Problems with at most this many jobs get a CP start (0: never);
    /// [`CP_START_JOBS`] by default.
    pub cp_start_jobs: usize,
    /// Deterministic problems with at most this many jobs get the CP
    /// engine's large-neighbourhood repair inside the search (0: never),
    /// unless the CP start proved its schedule optimal; [`CP_REPAIR_JOBS`]
    /// by default.
    pub cp_repair_jobs: usize,
}

impl Default for SolveConfig {
    fn default() -> Self {
        SolveConfig {
            objective: Objective::default(),
            population: 24,
            generations: None,
            time_limit: 10.0,
            seed: 0,
            cp_start_jobs: CP_START_JOBS,
            cp_repair_jobs: CP_REPAIR_JOBS,
        }
    }
}

/// Why [`solve`] cannot run: an option out of range or a pinned job the
/// problem does not have. The messages name the option as the command line
/// spells it; front ends with other spellings map [`SolveError::option`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SolveError {
    /// An option is out of range.
    #[error("--{option} {message}")]
    Option {
        /// The option's name (`lambda`, `time-limit`, `population`, `pin`).
        option: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// A pinned job is not in the problem.
    #[error("{origin}: unknown job `{name}` (not in the problem)")]
    UnknownPin {
        /// Where the pin came from: `--pin` or `pinned in the schedule`.
        origin: &'static str,
        /// The job's name as given.
        name: String,
    },
}

impl SolveError {
    /// The option an [`SolveError::Option`] is about.
    pub fn option(&self) -> Option<&'static str> {
        match self {
            SolveError::Option { option, .. } => Some(option),
            SolveError::UnknownPin { .. } => None,
        }
    }
}

impl SolveConfig {
    /// Checks the options' ranges.
    pub fn check(&self) -> Result<(), SolveError> {
        let lambda = self.objective.lambda;
        if !(lambda.is_finite() && lambda >= 0.0) {
            return Err(SolveError::Option {
                option: "lambda",
                message: format!("must be a finite number >= 0, found {lambda}"),
            });
        }
        if !(self.time_limit.is_finite() && self.time_limit > 0.0) {
            return Err(SolveError::Option {
                option: "time-limit",
                message: format!(
                    "must be a positive number of seconds, found {}",
                    self.time_limit
                ),
            });
        }
        if self.population == 0 {
            return Err(SolveError::Option {
                option: "population",
                message: "must be at least 1".into(),
            });
        }
        Ok(())
    }
}

/// Where the search starts: a schedule and the jobs it must keep in place.
#[derive(Clone, Debug)]
pub struct Start {
    /// The start schedule.
    pub schedule: Schedule,
    /// Jobs that keep their agent and their place at the head of its list.
    pub pinned: Vec<JobId>,
}

/// The start of a search: the earliest-deadline-first schedule, or `start`
/// (already checked against the problem) with its own `pinned` jobs and those
/// of `pin`. Pinning a job pins every job before it in its agent's list too,
/// because what is done comes before what is started.
pub fn start_from(
    problem: &Problem,
    start: Option<(&ScheduleFile, Schedule)>,
    pin: &[String],
) -> Result<Start, SolveError> {
    let Some((file, schedule)) = start else {
        if !pin.is_empty() {
            return Err(SolveError::Option {
                option: "pin",
                message: "needs --start: pinned jobs keep their place in the start schedule".into(),
            });
        }
        return Ok(Start {
            schedule: earliest_deadline_first(problem),
            pinned: Vec::new(),
        });
    };
    let mut pinned = vec![false; problem.jobs().len()];
    let names = file
        .pinned
        .iter()
        .map(|n| (n, "pinned in the schedule"))
        .chain(pin.iter().map(|n| (n, "--pin")));
    for (name, origin) in names {
        let job = problem
            .job_by_name(name)
            .ok_or_else(|| SolveError::UnknownPin {
                origin,
                name: name.clone(),
            })?;
        let agent = schedule.agent_of(job);
        for &earlier in &schedule.jobs_of(agent)[..=schedule.position_of(job)] {
            pinned[earlier.index()] = true;
        }
    }
    let pinned = (0..pinned.len())
        .filter(|&j| pinned[j])
        .map(JobId::from_index)
        .collect();
    Ok(Start { schedule, pinned })
}

/// What [`solve`] found.
#[derive(Clone, Debug)]
pub struct Solution {
    /// The search's result (the best candidate, its score, counts, time).
    pub result: SearchResult,
    /// The best schedule as a file, its pinned jobs listed.
    pub file: ScheduleFile,
    /// What the CP engine's start contributed, when it ran.
    pub cp_start: Option<CpStart>,
}

/// The CP engine's start ([`cp::solve`] on a deterministic surrogate of the
/// problem, before the evolutionary search): what it found and whether the
/// search started from it.
#[derive(Clone, Debug, PartialEq)]
pub struct CpStart {
    /// The surrogate solved.
    pub surrogate: Surrogate,
    /// The surrogate's makespan of the CP's schedule, re-timed (`None`: it
    /// found no schedule that meets the deadlines in its budget).
    pub makespan: Option<f64>,
    /// Whether the CP proved it optimal for the surrogate.
    pub proven: bool,
    /// Whether its schedule ranked better than the given start, and so
    /// became the search's start.
    pub taken: bool,
    /// Time spent.
    pub seconds: f64,
}

/// Problems up to this many jobs get a CP start by default. The CP engine
/// proves benchmark-shaped problems of 16 jobs optimal in about 0.1 s and
/// 20 jobs in about 0.5 s (BENCHMARKS.md, "The CP engine"), where the
/// evolutionary search alone stalls a few percent above the optimum; beyond
/// about 20 jobs its proofs time out and a full solve from the greedy start
/// improves late or not at all, so larger problems are left to the search.
pub const CP_START_JOBS: usize = 20;

/// Share of the time limit the CP start may take; the search gets the rest.
const CP_START_SHARE: f64 = 0.5;

/// The CP start's step budget when the search is bounded by generations, so
/// that the result does not depend on the machine's speed (about a second of
/// solving on benchmark-shaped problems of 20 jobs).
const CP_START_STEPS: u64 = 20_000;

/// Whether no duration of the problem has spread: the CP's surrogate is then
/// the problem itself.
fn is_deterministic(problem: &Problem) -> bool {
    (0..problem.tasks().len()).all(|t| {
        let task = crate::ids::TaskId::from_index(t);
        problem
            .skilled_agents(task)
            .iter()
            .all(|&a| problem.skill(a, task).is_some_and(|s| s.sd == 0.0))
    })
}

/// Deterministic problems up to this many jobs get the CP engine's
/// large-neighbourhood repair inside the search ([`Repair`]) by default.
/// Measured on benchmark-shaped problems (2 s of search, one core): 2% to
/// 4% shorter makespans at 30 jobs and up to 1% at 40, where the
/// mutations alone stall in the same local optimum at any time limit. On
/// noisy problems and on problems with learning its surrogate (fixed
/// practice, no spread) misleads it, and it made the results no better or
/// worse, so it is left to deterministic ones.
pub const CP_REPAIR_JOBS: usize = 60;

/// The repair's settings (BENCHMARKS.md, "Large-neighbourhood repair").
const REPAIR: Repair = Repair {
    every: 20,
    size: 12,
    steps: 3_000,
    seconds: 0.5,
    surrogate: Surrogate::Mean,
};

/// Problems up to this many jobs get, while the search's best schedule
/// misses a deadline, the CP engine's repair aimed at that deadline
/// ([`crate::search::evolution::rescue_neighbourhood`] and
/// [`crate::search::evolution::rescue_window`] in turn): on durations at
/// their means for a deterministic problem, padded to `mean + z sd` at the
/// risk for a noisy one. Beyond it one CP model of the whole problem costs
/// more than the few generations it would replace.
pub const CP_RESCUE_JOBS: usize = 1_000;

/// The rescue's settings: often (every 5 generations while a deadline is
/// missed, none once the best meets them all), a chain and its agents' or
/// every agent's nearby jobs (up to 16), and the repair's solver limits.
const RESCUE_EVERY: usize = 5;
const RESCUE_SIZE: usize = 16;

/// Runs the CP engine on the problem's deterministic surrogate: durations
/// at their means for a deterministic problem; for a noisy one padded to
/// `mean + z sd` with `z` at the problem's risk (the practitioner's
/// robust schedule), or at their means when nothing padded meets the
/// deadlines. The result is judged by the objective like any candidate.
fn cp_start(
    problem: &Problem,
    deterministic: bool,
    config: &SolveConfig,
    start: &Start,
) -> (Option<Schedule>, Option<CpStart>) {
    let clock = Instant::now();
    let surrogates: &[Surrogate] = if deterministic {
        &[Surrogate::Mean]
    } else {
        &[
            Surrogate::Padded {
                z: crate::normal::inverse_sf(problem.risk()),
            },
            Surrogate::Mean,
        ]
    };
    let budget = Duration::from_secs_f64(config.time_limit * CP_START_SHARE);
    let mut found = None;
    let mut report = None;
    for &surrogate in surrogates {
        let cp_config = CpConfig {
            durations: surrogate,
            time_limit: budget.saturating_sub(clock.elapsed()),
            warm_start: Some(start.schedule.clone()),
            pinned: start.pinned.clone(),
            step_limit: config.generations.map(|_| CP_START_STEPS),
        };
        let outcome = cp::solve(problem, &cp_config).ok();
        let solution = outcome.as_ref().and_then(|o| o.solution());
        report = Some(CpStart {
            surrogate,
            makespan: solution.map(|s| s.makespan),
            proven: outcome.as_ref().is_some_and(|o| o.is_optimal()),
            taken: false,
            seconds: clock.elapsed().as_secs_f64(),
        });
        if let Some(solution) = solution {
            found = Some(solution.schedule.clone());
            break;
        }
    }
    let Some(schedule) = found else {
        return (None, report);
    };
    let mut scorer = Scorer::default();
    let ours = scorer.score(problem, &schedule, &config.objective);
    let given = scorer.score(problem, &start.schedule, &config.objective);
    let taken = ours.rank(&given).is_lt();
    if let Some(r) = report.as_mut() {
        r.taken = taken;
        r.seconds = clock.elapsed().as_secs_f64();
    }
    (taken.then_some(schedule), report)
}

/// Runs the evolutionary search from `start` within the limits of `config`,
/// reporting each generation to `observe`. Problems of up to
/// `config.cp_start_jobs` jobs first get a CP start ([`CpStart`]), which
/// becomes the search's start when it ranks better than `start`.
pub fn solve(
    problem: &Problem,
    config: &SolveConfig,
    mut start: Start,
    observe: &mut dyn FnMut(&Progress),
) -> Result<Solution, SolveError> {
    config.check()?;
    let clock = Instant::now();
    let deterministic = is_deterministic(problem);
    let mut cp_report = None;
    if problem.jobs().len() <= config.cp_start_jobs {
        let (schedule, report) = cp_start(problem, deterministic, config, &start);
        if let Some(schedule) = schedule {
            start.schedule = schedule;
        }
        cp_report = report;
    }
    let search_problem = SearchProblem {
        problem,
        objective: config.objective,
        pinned: start.pinned.clone(),
    };
    let limits = Limits {
        generations: config.generations,
        time: Some(Duration::from_secs_f64(config.time_limit).saturating_sub(clock.elapsed())),
    };
    let proven = cp_report.as_ref().is_some_and(|r| r.proven && r.taken);
    let repair = (problem.jobs().len() <= config.cp_repair_jobs && deterministic && !proven)
        .then_some(REPAIR);
    // `--cp-repair-jobs 0` turns every repair off, the rescue included.
    let rescue = (config.cp_repair_jobs > 0
        && problem.jobs().len() <= CP_RESCUE_JOBS
        && !problem.deadlines().is_empty())
    .then_some(Repair {
        every: RESCUE_EVERY,
        size: RESCUE_SIZE,
        surrogate: if deterministic {
            Surrogate::Mean
        } else {
            Surrogate::Padded {
                z: crate::normal::inverse_sf(problem.risk()),
            }
        },
        ..REPAIR
    });
    let mut method = Evolution {
        population: config.population,
        offspring: 2 * config.population,
        repair,
        rescue,
        ..Evolution::default()
    };
    let result = run(
        &mut method,
        &search_problem,
        start.schedule,
        config.seed,
        limits,
        observe,
    );
    let mut file = result.best.schedule.to_file(problem);
    file.pinned = start
        .pinned
        .iter()
        .map(|&j| problem.job(j).name.clone())
        .collect();
    Ok(Solution {
        result,
        file,
        cp_start: cp_report,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::generated_problem;

    fn problem() -> Problem {
        generated_problem(12, 3, 3)
    }

    /// Solves `problem` from the greedy start, pinning nothing, unobserved.
    fn solve_from_greedy(problem: &Problem, config: &SolveConfig) -> Solution {
        let start = start_from(problem, None, &[]).unwrap();
        solve(problem, config, start, &mut |_| {}).unwrap()
    }

    #[test]
    fn options_out_of_range_are_named() {
        let mut config = SolveConfig::default();
        config.objective.lambda = -1.0;
        let error = config.check().unwrap_err();
        assert_eq!(error.option(), Some("lambda"));
        assert!(error.to_string().starts_with("--lambda must be"));
        let config = SolveConfig {
            time_limit: 0.0,
            ..SolveConfig::default()
        };
        assert_eq!(config.check().unwrap_err().option(), Some("time-limit"));
        let config = SolveConfig {
            population: 0,
            ..SolveConfig::default()
        };
        assert_eq!(config.check().unwrap_err().option(), Some("population"));
    }

    #[test]
    fn pins_need_a_start_and_known_jobs_and_pin_what_comes_before() {
        let problem = problem();
        let error = start_from(&problem, None, &["x".into()]).unwrap_err();
        assert_eq!(error.option(), Some("pin"));
        let schedule = earliest_deadline_first(&problem);
        let file = schedule.to_file(&problem);
        let error =
            start_from(&problem, Some((&file, schedule.clone())), &["nope".into()]).unwrap_err();
        assert_eq!(
            error.to_string(),
            "--pin: unknown job `nope` (not in the problem)"
        );
        // Pinning the second job of an agent pins the first too.
        let agent = (0..problem.agents().len())
            .map(crate::ids::AgentId::from_index)
            .find(|&a| schedule.jobs_of(a).len() >= 2)
            .expect("an agent with two jobs");
        let second = schedule.jobs_of(agent)[1];
        let name = problem.job(second).name.clone();
        let start = start_from(&problem, Some((&file, schedule.clone())), &[name]).unwrap();
        assert_eq!(start.pinned.len(), 2);
        assert!(start.pinned.contains(&schedule.jobs_of(agent)[0]));
    }

    #[test]
    fn the_same_seed_and_generations_give_the_same_schedule_with_its_pins() {
        let problem = problem();
        let config = SolveConfig {
            generations: Some(5),
            seed: 9,
            ..SolveConfig::default()
        };
        let schedule = earliest_deadline_first(&problem);
        let file = schedule.to_file(&problem);
        let first = problem.job(schedule.jobs_of(crate::ids::AgentId::from_index(0))[0]);
        let start = || {
            start_from(
                &problem,
                Some((&file, schedule.clone())),
                std::slice::from_ref(&first.name),
            )
            .unwrap()
        };
        let a = solve(&problem, &config, start(), &mut |_| {}).unwrap();
        let b = solve(&problem, &config, start(), &mut |_| {}).unwrap();
        assert_eq!(a.file, b.file);
        assert_eq!(a.result.generations, 5);
        assert_eq!(a.file.pinned, vec![first.name.clone()]);
    }

    /// A benchmark-shaped problem whose every job is due at its finish time in
    /// the CP-proven optimum: a schedule that meets them is known to exist,
    /// and the greedy start usually misses some.
    fn tightened(tasks: usize, seed: u64) -> Option<(Problem, Schedule)> {
        use crate::format::DeadlineEntry;
        let mut file = crate::benchmarks::hri_benchmark(tasks, seed);
        let problem = Problem::from_file(file.clone()).unwrap();
        let cp_config = CpConfig {
            time_limit: Duration::from_secs(20),
            ..CpConfig::default()
        };
        let outcome = cp::solve(&problem, &cp_config).unwrap();
        let optimum = outcome.solution()?.schedule.clone();
        let timing = crate::timing::Plan::new(&problem, &optimum).expected_timing();
        // Every job gets a deadline at its finish in the optimum.
        file.deadlines = (0..problem.jobs().len())
            .map(|j| DeadlineEntry {
                job: Some(problem.jobs()[j].name.clone()),
                by: Some(timing.finish[j]),
                from: None,
                to: None,
                within: None,
            })
            .collect();
        let problem = Problem::from_file(file).unwrap();
        let optimum = Schedule::new(&problem, optimum.lists().to_vec()).unwrap();
        Some((problem, optimum))
    }

    #[test]
    fn the_search_finds_a_robust_schedule_where_one_is_known_and_the_start_is_not() {
        let objective = Objective::default();
        let mut scorer = Scorer::default();
        let mut cases = 0;
        for seed in 0..12 {
            let Some((problem, optimum)) = tightened(12, seed) else {
                continue;
            };
            assert!(scorer.score(&problem, &optimum, &objective).robust);
            let edf = earliest_deadline_first(&problem);
            if scorer.score(&problem, &edf, &objective).robust {
                continue;
            }
            cases += 1;
            // The evolutionary search alone (no CP start): its feasibility
            // first ranking must lead it to a schedule that meets them.
            let config = SolveConfig {
                generations: Some(300),
                time_limit: 60.0,
                seed,
                cp_start_jobs: 0,
                ..SolveConfig::default()
            };
            let found = solve_from_greedy(&problem, &config);
            assert!(found.cp_start.is_none());
            assert!(
                found.result.best.score.robust,
                "seed {seed}: not robust, shortfall {}",
                found.result.best.score.shortfall
            );
        }
        assert!(cases >= 6, "only {cases} problems where the start misses");
    }

    #[test]
    fn the_cp_start_reaches_the_proven_optimum_of_a_deterministic_problem() {
        let problem = Problem::from_file(crate::benchmarks::hri_benchmark(14, 2)).unwrap();
        let exact = cp::solve(
            &problem,
            &CpConfig {
                time_limit: Duration::from_secs(20),
                ..CpConfig::default()
            },
        )
        .unwrap();
        assert!(exact.is_optimal());
        let optimum = exact.solution().unwrap().makespan;
        let config = SolveConfig {
            generations: Some(2),
            seed: 1,
            ..SolveConfig::default()
        };
        let found = solve_from_greedy(&problem, &config);
        let cp = found.cp_start.expect("14 jobs get a CP start");
        assert_eq!(cp.surrogate, Surrogate::Mean);
        assert!(cp.proven);
        let best = crate::timing::Plan::new(&problem, &found.result.best.schedule);
        assert_eq!(best.expected_timing().makespan, optimum);
        // Turned off, the same two generations stay above it.
        let off = SolveConfig {
            cp_start_jobs: 0,
            ..config
        };
        let alone = solve_from_greedy(&problem, &off);
        assert!(alone.cp_start.is_none());
        assert!(alone.result.best.score.z1 >= optimum);
    }
}
