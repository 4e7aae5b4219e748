//! Deterministic problems shaped like the public human-robot team benchmarks.
//!
//! The scheduling benchmarks of this field (for example those of Gombolay et al.
//! for human-robot teams) have two robots and two humans, a few dozen tasks
//! whose integer durations differ per agent, a few minimum waits between tasks
//! and a few absolute deadlines. [`hri_benchmark`] draws problems of that shape
//! by its own recipe; it copies no data. The problems are deterministic (no
//! noise, no learning), so the exact solvers of [`crate::search::exact`] apply.
//!
//! | quantity | recipe |
//! | --- | --- |
//! | team | `robot-1`, `robot-2`, `human-1`, `human-2` |
//! | jobs | `tasks` jobs, one per task: task `task-07` has the job `task-07#1` |
//! | skills | each human has every task; each robot has each task with probability 4/5 |
//! | durations | each agent-task pair its own integer, uniform on 15..=100 s: `c` = that, `k = 0`, `beta = 0`, `sd = 0`; no clamp |
//! | minimum waits | `ceil(tasks / 4)` precedences between distinct pairs of jobs (the earlier job in the list first), each with an integer wait uniform on 5..=30 s |
//! | deadlines | `max(1, tasks / 6)` distinct jobs get `by = finish + slack`, where `finish` is the job's finish in the earliest-deadline-first schedule of the problem without deadlines, and `slack` an integer uniform on `0..=makespan / 10` of that schedule |
//!
//! That greedy schedule meets every deadline, so every generated problem is
//! feasible; the deadlines bind the optimum only now and then. The public
//! benchmarks have 9 to 44 tasks; any `tasks >= 1` works (0 is taken as 1).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::format::{
    AgentEntry, AgentKind, DeadlineEntry, FORMAT_VERSION, JobEntry, PrecedenceEntry, ProblemFile,
    SkillEntry,
};
use crate::model::Problem;
use crate::search::greedy::earliest_deadline_first;
use crate::timing::Plan;

/// A deterministic problem of `tasks` jobs for two robots and two humans (recipe
/// in the module documentation); the same `tasks` and `seed` give the same problem.
pub fn hri_benchmark(tasks: usize, seed: u64) -> ProblemFile {
    let tasks = tasks.max(1);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let team = [
        ("robot-1", AgentKind::Robot),
        ("robot-2", AgentKind::Robot),
        ("human-1", AgentKind::Human),
        ("human-2", AgentKind::Human),
    ];
    let agents: Vec<AgentEntry> = team
        .iter()
        .map(|&(id, kind)| AgentEntry {
            id: id.to_string(),
            kind,
        })
        .collect();
    let width = tasks.to_string().len();
    let task_names: Vec<String> = (1..=tasks).map(|t| format!("task-{t:0width$}")).collect();

    let mut skills = Vec::new();
    for (id, kind) in team {
        for task in &task_names {
            // Humans can do everything; a robot lacks a task now and then.
            let skilled = kind == AgentKind::Human || rng.random_bool(0.8);
            let duration = rng.random_range(15u32..=100);
            if skilled {
                skills.push(SkillEntry {
                    agent: id.to_string(),
                    task: task.clone(),
                    c: f64::from(duration),
                    k: 0.0,
                    beta: 0.0,
                    sd: 0.0,
                    practice: 0,
                    extra: Default::default(),
                });
            }
        }
    }
    let jobs: Vec<JobEntry> = task_names
        .iter()
        .map(|task| JobEntry {
            id: format!("{task}#1"),
            task: task.clone(),
            min: None,
            max: None,
        })
        .collect();

    let wanted = if tasks >= 2 { tasks.div_ceil(4) } else { 0 };
    let mut pairs: Vec<(usize, usize)> = Vec::with_capacity(wanted);
    while pairs.len() < wanted {
        let a = rng.random_range(0..tasks);
        let b = rng.random_range(0..tasks);
        let pair = (a.min(b), a.max(b));
        if a != b && !pairs.contains(&pair) {
            pairs.push(pair);
        }
    }
    let precedence = pairs
        .iter()
        .map(|&(before, after)| PrecedenceEntry {
            before: jobs[before].id.clone(),
            after: jobs[after].id.clone(),
            wait: f64::from(rng.random_range(5u32..=30)),
        })
        .collect();

    let mut file = ProblemFile {
        version: FORMAT_VERSION,
        risk: 0.05,
        agents,
        skills,
        jobs,
        precedence,
        deadlines: Vec::new(),
    };
    let problem = Problem::from_file(file.clone()).expect("the recipe yields a valid problem");
    let timing = Plan::new(&problem, &earliest_deadline_first(&problem)).expected_timing();
    // Integer durations and waits: the finishes are integers.
    let most_slack = (timing.makespan / 10.0).floor() as u32;
    let mut chosen: Vec<usize> = Vec::new();
    while chosen.len() < (tasks / 6).max(1) {
        let j = rng.random_range(0..tasks);
        if !chosen.contains(&j) {
            chosen.push(j);
        }
    }
    file.deadlines = chosen
        .into_iter()
        .map(|j| DeadlineEntry {
            job: Some(file.jobs[j].id.clone()),
            by: Some(timing.finish[j].ceil() + f64::from(rng.random_range(0..=most_slack))),
            ..DeadlineEntry::default()
        })
        .collect();
    file
}

/// [`hri_benchmark`] made noisy: each duration's sd 15% of its mean
/// (`sd = 0.15 c`), durations clamped at 0. The noisy problems of the search
/// experiment and of its CP-SAT peer.
pub fn noisy_benchmark(tasks: usize, seed: u64) -> ProblemFile {
    let mut noisy = hri_benchmark(tasks, seed);
    for skill in &mut noisy.skills {
        skill.sd = 0.15 * skill.c;
    }
    for job in &mut noisy.jobs {
        job.min = Some(0.0);
    }
    noisy
}

/// A noisy problem as a practitioner makes it deterministic for an exact
/// solver: every duration padded to `mean + z sd`, `z` the normal quantile at
/// `1 - risk`, rounded up to whole seconds like the benchmark's own durations
/// (the exact solver's optimality proof relies on integer data), and no noise.
/// The search experiment's padded exact schedule is the optimum of this.
pub fn padded_benchmark(noisy: &ProblemFile) -> ProblemFile {
    let z = crate::normal::inverse_sf(noisy.risk);
    let mut padded = noisy.clone();
    for skill in &mut padded.skills {
        skill.c = (skill.c + z * skill.sd).ceil();
        skill.sd = 0.0;
    }
    padded
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padding_rounds_every_duration_up_to_its_quantile() {
        let noisy = noisy_benchmark(12, 5);
        let padded = padded_benchmark(&noisy);
        let z = crate::normal::inverse_sf(noisy.risk);
        assert!(z > 1.0);
        for (n, p) in noisy.skills.iter().zip(&padded.skills) {
            assert_eq!(p.sd, 0.0);
            assert_eq!(p.c, p.c.ceil());
            assert!(p.c >= n.c + z * n.sd && p.c < n.c + z * n.sd + 1.0);
        }
        assert_eq!(noisy.jobs, padded.jobs);
    }

    #[test]
    fn the_same_seed_gives_the_same_problem() {
        assert_eq!(hri_benchmark(20, 3), hri_benchmark(20, 3));
        assert_ne!(hri_benchmark(20, 3), hri_benchmark(20, 4));
    }

    #[test]
    fn problems_have_the_benchmark_shape() {
        for tasks in [1, 2, 9, 20, 44] {
            for seed in 0..5 {
                let file = hri_benchmark(tasks, seed);
                assert_eq!(file.jobs.len(), tasks);
                assert_eq!(file.agents.len(), 4);
                assert!(file.skills.iter().all(|s| s.c == s.c.round()
                    && (15.0..=100.0).contains(&s.c)
                    && s.k == 0.0
                    && s.sd == 0.0));
                assert!(file.precedence.iter().all(|p| p.wait >= 5.0));
                assert_eq!(file.deadlines.len(), (tasks / 6).max(1));
                let problem = Problem::from_file(file).unwrap();
                // The greedy schedule of the problem without deadlines met them.
                assert!(problem.deadlines().iter().all(|d| matches!(
                    d,
                    crate::model::Deadline::Absolute { by, .. } if *by >= 15.0
                )));
            }
        }
    }
}
