//! Large-neighbourhood repair: [`repair`] re-optimises a free set of jobs
//! exactly while every other job keeps its agent and order, and
//! [`neighbourhood`] draws the free set.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use crate::ids::{AgentId, JobId};
use crate::model::Problem;
use crate::schedule::Schedule;
use crate::timing::Plan;

use super::frame::Frame;
use super::solve::{Found, run};
use super::{CpConfig, check_schedule};

/// Large-neighbourhood repair: re-assigns and re-sequences the jobs of `free`
/// exactly (within `config.time_limit`) while every other job keeps its agent
/// and its relative order on that agent in `schedule`; pinned jobs (as in
/// `config.pinned`, their places taken from `schedule`) are respected. Returns
/// the best re-timed schedule found when it meets every deadline and its
/// makespan is smaller than `schedule`'s, else `None` (also when the engine
/// fails: repair is an improvement step, never a requirement).
pub fn repair(
    problem: &Problem,
    schedule: &Schedule,
    free: &[JobId],
    config: &CpConfig,
) -> Option<(Schedule, f64)> {
    let best = reoptimised(problem, schedule, free, config)?;
    let before = Plan::new(problem, schedule).expected_timing();
    let met = |slack: &[f64]| slack.iter().all(|&s| s >= 0.0);
    let improves = best.solution.makespan < before.makespan - 1e-9 * before.makespan.abs().max(1.0)
        || !met(&before.deadline_slack);
    improves.then_some((best.solution.schedule, best.solution.makespan))
}

/// A repair aimed at a missed deadline: as [`repair`], but the result is
/// kept whatever its makespan, as long as it meets every deadline on the
/// surrogate (and at the means) and differs from `schedule`. On a padded
/// surrogate (durations at `mean + z sd`) that is the schedule a
/// practitioner would call safe, which the search then judges by the bound;
/// comparing its padded makespan with `schedule`'s mean one, as [`repair`]
/// does, would refuse every rescue of a noisy problem.
pub fn rescue(
    problem: &Problem,
    schedule: &Schedule,
    free: &[JobId],
    config: &CpConfig,
) -> Option<Schedule> {
    let found = reoptimised(problem, schedule, free, config)?
        .solution
        .schedule;
    (found != *schedule).then_some(found)
}

/// The CP engine's best schedule with `free` re-optimised and every other
/// job kept on its agent and in its order (`schedule` the warm start), for
/// [`repair`] and [`rescue`], which differ only in what they keep.
fn reoptimised(
    problem: &Problem,
    schedule: &Schedule,
    free: &[JobId],
    config: &CpConfig,
) -> Option<Found> {
    check_schedule(problem, schedule).ok()?;
    let config = CpConfig {
        warm_start: Some(schedule.clone()),
        ..config.clone()
    };
    let mut frame = Frame::pinned(problem, &config).ok()?;
    frame.keep(problem, schedule, free).ok()?;
    run(problem, &config, &frame, Some(schedule)).ok()?.best
}

/// Draws the free jobs of a repair step: with probability 1/2 the jobs that
/// start in a random window of the schedule's timing holding about `size`
/// jobs; else every job of one random agent, or of two when one agent has
/// fewer than `size / 2` jobs. Deterministic for a given generator state.
pub fn neighbourhood(
    problem: &Problem,
    schedule: &Schedule,
    size: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<JobId> {
    let n = problem.jobs().len();
    let m = problem.agents().len();
    if n == 0 || m == 0 {
        return Vec::new();
    }
    let size = size.clamp(1, n);
    if rng.random_bool(0.5) {
        let timing = Plan::new(problem, schedule).expected_timing();
        let mut by_start: Vec<usize> = (0..n).collect();
        by_start.sort_by(|&i, &j| timing.start[i].total_cmp(&timing.start[j]).then(i.cmp(&j)));
        let first = rng.random_range(0..=n - size);
        let mut free: Vec<JobId> = by_start[first..first + size]
            .iter()
            .map(|&j| JobId::from_index(j))
            .collect();
        free.sort();
        free
    } else {
        let a = rng.random_range(0..m);
        let mut free: Vec<JobId> = schedule.jobs_of(AgentId::from_index(a)).to_vec();
        if m > 1 && free.len() < size / 2 {
            let b = (a + 1 + rng.random_range(0..m - 1)) % m;
            free.extend_from_slice(schedule.jobs_of(AgentId::from_index(b)));
        }
        free.sort();
        free
    }
}
