//! The earliest-deadline-first list heuristic.
//!
//! A serial schedule-generation scheme: repeatedly take, among the jobs whose
//! predecessors are all scheduled, the one with the earliest *due time*, and
//! append it to the skilled agent on which it is expected to finish first.
//!
//! A job's due time is its own absolute deadline or, if earlier, a successor's
//! due time less that successor's wait and fastest expected duration, so that a
//! job feeding a tight deadline is not left behind (the usual backward pass of
//! deadline propagation). Jobs with no deadline downstream come last, longest
//! remaining path first; ties go to the lower job index, so the result is
//! deterministic. Expected durations use the agent's learning curve at the
//! repetition it would be on and the job's clamp.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::ids::{AgentId, JobId};
use crate::model::{Deadline, Problem};
use crate::normal::clamped_mean;
use crate::schedule::Schedule;

/// Expected duration of `job` as the agent's next job after `done` of its
/// task and `other` of other tasks in the schedule so far.
fn expected_duration(problem: &Problem, job: JobId, agent: AgentId, done: u32, other: u32) -> f64 {
    let spec = problem.job(job);
    let skill = problem
        .skill(agent, spec.task)
        .expect("only skilled agents are considered");
    let mean = problem
        .job_mean(agent, spec.task, done, other)
        .expect("only skilled agents are considered");
    clamped_mean(mean, skill.sd, spec.min, spec.max)
}

/// The fastest expected first repetition of a job over its skilled agents.
fn fastest(problem: &Problem, job: JobId) -> f64 {
    let task = problem.job(job).task;
    problem
        .skilled_agents(task)
        .iter()
        .map(|&a| expected_duration(problem, job, a, 0, 0))
        .fold(f64::INFINITY, f64::min)
}

/// Builds the earliest-deadline-first schedule of a problem.
pub fn earliest_deadline_first(problem: &Problem) -> Schedule {
    list_schedule(problem, None)
}

/// A randomised variant for diverse starting points: each ready job is taken
/// in earliest-due-time order with probability 1/2, else at random, and
/// placed on the earliest-finishing agent with probability 3/4, else on a
/// random skilled one. Deterministic for a given generator state.
pub fn randomized(problem: &Problem, rng: &mut rand_chacha::ChaCha8Rng) -> Schedule {
    list_schedule(problem, Some(rng))
}

/// A ready job in the list schedule's heap, ordered so that the heap's top
/// is the job that `priority` puts first.
struct Ready<'a> {
    job: usize,
    priority: &'a dyn Fn(usize, usize) -> Ordering,
}

impl PartialEq for Ready<'_> {
    fn eq(&self, other: &Self) -> bool {
        self.job == other.job
    }
}

impl Eq for Ready<'_> {}

impl PartialOrd for Ready<'_> {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Ready<'_> {
    fn cmp(&self, other: &Self) -> Ordering {
        // Reversed: `BinaryHeap` is a max-heap.
        (self.priority)(other.job, self.job)
    }
}

fn list_schedule(problem: &Problem, mut rng: Option<&mut rand_chacha::ChaCha8Rng>) -> Schedule {
    use rand::RngExt;
    let n = problem.jobs().len();
    let mut successors: Vec<Vec<(JobId, f64)>> = vec![Vec::new(); n];
    let mut waiting_for = vec![0usize; n];
    for p in problem.precedences() {
        successors[p.before.index()].push((p.after, p.wait));
        waiting_for[p.after.index()] += 1;
    }
    let fastest: Vec<f64> = (0..n)
        .map(|j| fastest(problem, JobId::from_index(j)))
        .collect();

    // Backward pass in reverse topological order (Kahn order of the precedences).
    let mut order = Vec::with_capacity(n);
    let mut indegree = waiting_for.clone();
    let mut stack: Vec<usize> = (0..n).filter(|&j| indegree[j] == 0).rev().collect();
    while let Some(j) = stack.pop() {
        order.push(j);
        for &(s, _) in successors[j].iter().rev() {
            indegree[s.index()] -= 1;
            if indegree[s.index()] == 0 {
                stack.push(s.index());
            }
        }
    }
    let mut due = vec![f64::INFINITY; n];
    for d in problem.deadlines() {
        if let Deadline::Absolute { job, by } = *d {
            due[job.index()] = due[job.index()].min(by);
        }
    }
    let mut tail = vec![0.0f64; n];
    for &j in order.iter().rev() {
        for &(s, wait) in &successors[j] {
            let s = s.index();
            due[j] = due[j].min(due[s] - fastest[s] - wait);
            tail[j] = tail[j].max(wait + fastest[s] + tail[s]);
        }
    }
    let priority = |a: usize, b: usize| -> Ordering {
        due[a]
            .total_cmp(&due[b])
            .then((tail[b] + fastest[b]).total_cmp(&(tail[a] + fastest[a])))
            .then(a.cmp(&b))
    };

    let n_agents = problem.agents().len();
    let n_tasks = problem.tasks().len();
    let mut lists: Vec<Vec<JobId>> = vec![Vec::new(); n_agents];
    let mut agent_free = vec![0.0f64; n_agents];
    let mut done = vec![0u32; n_agents * n_tasks];
    let mut release = vec![0.0f64; n];
    // The ready jobs: a list in the order the random picks index (each pick
    // swap-removes, each release pushes), and a heap on the priority for the
    // earliest-due pick. Scanning the list for the minimum, as once done, made
    // a schedule of wide problems quadratic (20,000 jobs: 4 s); the heap gives
    // the same minimum (the priority is a total order) in logarithmic time.
    // Jobs taken by a random pick stay in the heap and are skipped when they
    // surface.
    let mut ready: Vec<usize> = (0..n).filter(|&j| waiting_for[j] == 0).collect();
    let mut place = vec![usize::MAX; n];
    for (i, &j) in ready.iter().enumerate() {
        place[j] = i;
    }
    let mut by_priority: BinaryHeap<Ready<'_>> = ready
        .iter()
        .map(|&job| Ready {
            job,
            priority: &priority,
        })
        .collect();
    while !ready.is_empty() {
        let mut job = loop {
            let top = by_priority
                .pop()
                .expect("every ready job is in the heap")
                .job;
            if place[top] != usize::MAX {
                break top;
            }
        };
        let mut pos = place[job];
        if let Some(rng) = rng.as_deref_mut()
            && rng.random_bool(0.5)
        {
            // The earliest-due job goes back: it is still ready.
            by_priority.push(Ready {
                job,
                priority: &priority,
            });
            pos = rng.random_range(0..ready.len());
            job = ready[pos];
        }
        ready.swap_remove(pos);
        place[job] = usize::MAX;
        if let Some(&moved) = ready.get(pos) {
            place[moved] = pos;
        }
        let job_id = JobId::from_index(job);
        let task = problem.job(job_id).task;
        let mut best: Option<(f64, AgentId)> = None;
        for &agent in problem.skilled_agents(task) {
            let a = agent.index();
            let start = agent_free[a].max(release[job]);
            let same = done[a * n_tasks + task.index()];
            let other = lists[a].len() as u32 - same;
            let finish = start + expected_duration(problem, job_id, agent, same, other);
            if best.is_none_or(|(f, _)| finish < f) {
                best = Some((finish, agent));
            }
        }
        let (mut finish, mut agent) = best.expect("every task has a skilled agent");
        if let Some(rng) = rng.as_deref_mut()
            && rng.random_bool(0.25)
        {
            let skilled = problem.skilled_agents(task);
            agent = skilled[rng.random_range(0..skilled.len())];
            let a = agent.index();
            let same = done[a * n_tasks + task.index()];
            let other = lists[a].len() as u32 - same;
            finish = agent_free[a].max(release[job])
                + expected_duration(problem, job_id, agent, same, other);
        }
        let a = agent.index();
        lists[a].push(job_id);
        agent_free[a] = finish;
        done[a * n_tasks + task.index()] += 1;
        for &(s, wait) in &successors[job] {
            let s = s.index();
            release[s] = release[s].max(finish + wait);
            waiting_for[s] -= 1;
            if waiting_for[s] == 0 {
                place[s] = ready.len();
                ready.push(s);
                by_priority.push(Ready {
                    job: s,
                    priority: &priority,
                });
            }
        }
    }
    Schedule::new(problem, lists).expect("list scheduling in precedence order is valid")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::generated_problem;

    #[test]
    fn greedy_schedules_are_valid_for_generated_problems() {
        for (jobs, agents) in [(1, 1), (25, 3), (100, 5), (300, 10)] {
            for seed in 0..5 {
                let problem = generated_problem(jobs, agents, seed);
                let schedule = earliest_deadline_first(&problem);
                let placed: usize = schedule.lists().iter().map(Vec::len).sum();
                assert_eq!(placed, jobs);
            }
        }
    }

    #[test]
    fn a_job_goes_to_the_agent_that_finishes_it_first() {
        let problem = Problem::from_json(
            r#"{"version": 1,
            "agents": [{"id": "slow", "kind": "human"}, {"id": "fast", "kind": "human"}],
            "skills": [
              {"agent": "slow", "task": "t", "c": 100, "k": 0, "beta": 0, "sd": 0},
              {"agent": "fast", "task": "t", "c": 10, "k": 0, "beta": 0, "sd": 0}],
            "jobs": [{"id": "a", "task": "t"}, {"id": "b", "task": "t"}]}"#,
        )
        .unwrap();
        let schedule = earliest_deadline_first(&problem);
        // Both on `fast` (10 then 20) beats putting one on `slow` (100).
        assert_eq!(schedule.jobs_of(AgentId(1)).len(), 2);
    }

    #[test]
    fn the_earliest_deadline_goes_first() {
        let problem = Problem::from_json(
            r#"{"version": 1,
            "agents": [{"id": "ann", "kind": "human"}],
            "skills": [{"agent": "ann", "task": "t", "c": 10, "k": 0, "beta": 0, "sd": 0}],
            "jobs": [{"id": "late", "task": "t"}, {"id": "soon", "task": "t"}],
            "deadlines": [{"job": "late", "by": 100}, {"job": "soon", "by": 15}]}"#,
        )
        .unwrap();
        let schedule = earliest_deadline_first(&problem);
        assert_eq!(schedule.jobs_of(AgentId(0)), &[JobId(1), JobId(0)]);
    }
}
