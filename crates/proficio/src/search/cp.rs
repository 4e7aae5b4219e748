//! A constraint-programming engine: exact makespan optima of a deterministic
//! surrogate of a problem, and large-neighbourhood repair of a schedule.
//!
//! The engine is pumpkin-solver (lazy clause generation, pure Rust). It solves
//! a *surrogate* of the problem in which every job has a fixed integer duration
//! on each skilled agent, and returns schedules (an agent and a list order per
//! job) that are always re-timed with [`Plan::expected_timing`]: the reported
//! makespans are that re-timing's, and only schedules that meet every deadline
//! when re-timed are returned.
//!
//! # The surrogate
//!
//! A job's duration on an agent is its expected value ([`Surrogate::Mean`], the
//! clamped mean the timing uses) or that mean padded by `z` standard deviations
//! of the clamped duration ([`Surrogate::Padded`], clamped again). People learn,
//! so the duration depends on the *practice* of the agent at the job's
//! repetition; the surrogate fixes it from a reference schedule (the warm start
//! when given, else [`earliest_deadline_first`]): a job on its reference agent
//! has the practice it has there (the earlier jobs of its task in that list),
//! and on another agent the number of that agent's jobs of the same task that
//! start earlier in the reference timing, which is the practice it would have
//! if it were inserted there at its reference time. So the surrogate evaluates
//! the reference exactly, and a move changes the practice of the moved job
//! only; it ignores that a move also shifts the practice of the jobs after it
//! (the re-timing does not), which is why the re-timed makespan is reported.
//! Deterministic problems (`sd = 0`, `k = 0`) have no such gap: their
//! surrogate is the problem itself.
//!
//! Times are integers in the CP. When every surrogate duration, wait and
//! deadline is an integer and the trivial horizon (every job at its slowest,
//! every wait) is at most [`MAX_UNIT_HORIZON`], one CP unit is one time unit
//! and the CP times are the timing's exactly (the benchmarks of
//! [`crate::benchmarks`] are such problems). Otherwise the CP unit is the
//! trivial horizon divided by [`SCALED_HORIZON`]; durations and waits are
//! rounded *up* and absolute deadlines *down*, so that a schedule meeting its
//! absolute deadlines in the CP meets them in the re-timing too (every time
//! there is a longest path of durations and waits, and each is over-estimated).
//! Relative deadlines are differences of two such times and keep no such
//! guarantee, which the re-timing filter catches. An optimum of a scaled
//! surrogate is optimal for the rounded durations only.
//!
//! # The model
//!
//! With `H` a horizon (the surrogate makespan of the warm start, or of the
//! greedy schedule, when it meets every deadline; else the trivial horizon),
//! `d[j,a]` the surrogate durations, `lb_j` the earliest start from the
//! precedences (fastest durations) and `lf_j` the latest finish from `H`, the
//! deadlines and the successors:
//!
//! ```text
//! minimise C
//! S_j in [lb_j, lf_j - min_a d[j,a]],  F_j in [lb_j + min_a d[j,a], lf_j]
//! x[j,a] boolean (a skilled for j, and lb_j + d[j,a] <= lf_j),  sum_a x[j,a] = 1
//! x[j,a] -> F_j - S_j = d[j,a]
//! F_before + wait <= S_after                                     every precedence
//! F_j + tail_j <= C                                              every job
//! sum_j d[j,a] x[j,a] <= C                                       every agent (its load)
//! F_j <= by;   F_to - S_from <= within                           deadlines
//! b[i,j] -> F_i <= S_j   for i != j that may share an agent and are not ordered
//! (not x[i,a] or not x[j,a] or b[i,j] or b[j,i])                 every shared agent a
//! ```
//!
//! Jobs that can go to one agent only (single skill, pinned, or kept by
//! [`repair`]) also get pumpkin's `disjunctive_strict` (edge finding) per agent
//! over their fixed durations, which propagates much more than the pairwise
//! literals. A pair ordered by the precedences needs no literal: its order is
//! a constant.
//!
//! The timing semantics start every job as early as its agent and precedences
//! allow (semi-active schedules). Free start times and semi-active ones have
//! the same optimum under precedences and absolute deadlines, but a relative
//! deadline can be met by delaying its `from` job, which the timing would not
//! do. So the model also makes every start equal to one of its inputs: one
//! clause per job,
//!
//! ```text
//! S_j <= 0  or  e[j,p] for a precedence (p, w) into j  or  g[i,j] for a job i
//! e[j,p] -> S_j <= F_p + w;   g[i,j] -> S_j <= F_i and b[i,j] and (x[j,a] -> x[i,a])
//! ```
//!
//! With the lower bounds above this makes `S_j` the maximum of its inputs, so
//! every CP solution is semi-active: its times are the timing's for its lists
//! (exactly in unit 1), relative deadlines are modelled as the timing checks
//! them, and the solver does not waste search on start times the schedule
//! cannot express.
//!
//! Pinned jobs keep their agent and their place at the head of its list in the
//! warm start (pinning a job pins every job before it in its list, as the
//! search does): their `x` are fixed, their orders are constants, and every
//! other job on that agent must come after the last pinned one.
//!
//! # The optimisation loop
//!
//! [`solve`] runs pumpkin's default search (VSIDS with solution-guided phases,
//! restarts, its fixed internal seed, so the same inputs give the same
//! answers up to where a time limit cuts them) under the assumption
//! `C <= best - 1`, re-times each solution and tightens the bound, until the
//! assumption is refuted (the incumbent is optimal) or the time runs out. The
//! warm start is the first incumbent: the solver only looks for strictly
//! better schedules. Its lower bound, when time runs out, is the larger of the
//! static bound (longest chain, work spread over the agents) and the bound
//! propagated at the root.
//!
//! [`repair`] is large-neighbourhood search: the same model with every job
//! outside `free` fixed to its agent and with its relative order on that agent
//! as constants, so only the free jobs are assigned and sequenced; it returns
//! a schedule only when its re-timed makespan beats the input's.
//! [`neighbourhood`] draws the free set.
//!
//! # What it is good for (measured)
//!
//! Measured with `cargo run --release -p proficio --example cp_baseline` on
//! [`crate::benchmarks::hri_benchmark`], seeds 0 to 4, against
//! [`crate::search::exact::milp`] with the same limits (one run, 2 cores
//! shared with other builds; the tables are in `BENCHMARKS.md`, "The CP
//! engine (pumpkin-solver)"):
//!
//! - *Exact baseline up to about 20 jobs.* Every 16-job optimum is proven in
//!   about 0.1 s (the MILP takes 0.6 s), 4 of 5 at 20 jobs within 10 s (the
//!   MILP 2 of 5), and the two never disagreed on a proven optimum. At 30 and
//!   44 jobs neither proves anything in 10 s. Lazy clause generation learns
//!   from each conflict on the order literals, where microlp re-solves LPs
//!   with big-M rows that bound little.
//! - *Large-neighbourhood repair at 44 jobs.* [`repair`] of
//!   [`neighbourhood`]s of 12 jobs, 0.5 s each, brings earliest-deadline-first
//!   from 439 to 361 and from 569 to 440 in 10 s, where the MILP ends at 404
//!   and 527: small neighbourhoods are proven optimal quickly, and the fixed
//!   jobs' edge finding keeps the models small. On a generated 100-job
//!   problem with learning it improved once in 27 calls: building the model
//!   takes much of each call, and the surrogate's fixed practice is not the
//!   re-timed one.
//! - *Not a warm start at scale.* A full solve from earliest-deadline-first
//!   at 44 jobs first improves after seconds or not at all in 10 s; only where
//!   it proves optimality (up to about 20 jobs) is it the start to give the
//!   search.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

use pumpkin_solver::Solver;
use pumpkin_solver::conflict_resolvers::resolvers::ResolutionResolver;
use pumpkin_solver::core::predicate;
use pumpkin_solver::core::results::{ProblemSolution, SatisfactionResultUnderAssumptions};
use pumpkin_solver::core::termination::TimeBudget;
use pumpkin_solver::core::variables::{AffineView, DomainId, Literal, TransformableVariable};
use pumpkin_solver::propagators::disjunctive::ArgDisjunctiveTask;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use crate::ids::{AgentId, JobId};
use crate::model::{Deadline, Problem};
use crate::normal::{clamped_mean, clamped_moments};
use crate::schedule::Schedule;
use crate::search::exact::{ExactOutcome, ExactSolution, PrecedenceGraph};
use crate::search::greedy::earliest_deadline_first;
use crate::timing::Plan;

/// The largest trivial horizon for which one CP unit is one time unit.
pub const MAX_UNIT_HORIZON: f64 = 1e7;

/// The trivial horizon in CP units when times must be scaled.
pub const SCALED_HORIZON: f64 = 1e5;

/// The fixed durations the CP works with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Surrogate {
    /// Each duration at its expected value (the clamped mean).
    Mean,
    /// Each duration at `mean + z * sd` of its clamped distribution, clamped again.
    Padded {
        /// Standard deviations of padding (finite).
        z: f64,
    },
}

/// What [`solve`] and [`repair`] are asked to do.
#[derive(Clone, Debug)]
pub struct CpConfig {
    /// The surrogate durations.
    pub durations: Surrogate,
    /// Wall-clock limit of the solver (`Duration::MAX` for none).
    pub time_limit: Duration,
    /// A schedule to start from: the first incumbent, the reference for the
    /// surrogate's practice, and the source of the pinned jobs' places.
    pub warm_start: Option<Schedule>,
    /// Jobs that keep their agent and their place at the head of its list in
    /// the warm start (with every job before them in that list).
    pub pinned: Vec<JobId>,
    /// A limit on the solver's steps (the times it asks whether to stop, about
    /// once per decision), beside the time limit. Unlike time it does not
    /// depend on the machine, so a search bounded by generations stays
    /// reproducible with the CP engine inside. `None`: time alone.
    pub step_limit: Option<u64>,
}

/// Stops the solver at a wall-clock moment or after a number of steps,
/// whichever comes first.
struct Budget {
    time: TimeBudget,
    steps_left: Option<u64>,
}

impl pumpkin_solver::core::termination::TerminationCondition for Budget {
    fn should_stop(&mut self) -> bool {
        if let Some(left) = &mut self.steps_left {
            if *left == 0 {
                return true;
            }
            *left -= 1;
        }
        self.time.should_stop()
    }
}

impl Default for CpConfig {
    fn default() -> Self {
        CpConfig {
            durations: Surrogate::Mean,
            time_limit: Duration::from_secs(10),
            warm_start: None,
            pinned: Vec::new(),
            step_limit: None,
        }
    }
}

/// What [`solve`] found ([`ExactOutcome`]). Optimality and infeasibility are
/// for the surrogate (see the module documentation); the schedules' makespans
/// are re-timed.
pub type CpOutcome = ExactOutcome;

/// Why the CP engine cannot answer.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CpError {
    /// Pinned jobs were given without a warm start to take their places from.
    #[error("pinned jobs need a warm start: they keep their place in it")]
    PinsNeedWarmStart,
    /// A job id (pinned or free) is not in the problem.
    #[error("job index {index} is not in the problem ({jobs} jobs)")]
    UnknownJob {
        /// The index given.
        index: usize,
        /// Jobs in the problem.
        jobs: usize,
    },
    /// The padding of [`Surrogate::Padded`] is not finite.
    #[error("the padding z = {0} is not finite")]
    InvalidPadding(f64),
    /// A duration, wait or deadline is not finite, or the times do not fit the
    /// solver's 32-bit integers.
    #[error("the problem's times cannot be modelled: {0}")]
    Unrepresentable(String),
    /// A schedule given (warm start or repair input) is not one of this problem.
    #[error(
        "the schedule has {jobs} jobs on {agents} agents; the problem has {problem_jobs} on {problem_agents}"
    )]
    ScheduleMismatch {
        /// Jobs in the schedule.
        jobs: usize,
        /// Agents (lists) in the schedule.
        agents: usize,
        /// Jobs in the problem.
        problem_jobs: usize,
        /// Agents in the problem.
        problem_agents: usize,
    },
    /// The solver failed.
    #[error("the CP solver failed: {0}")]
    Solver(String),
}

/// The best schedule of the surrogate by constraint programming (model in the
/// module documentation), within `config.time_limit`.
pub fn solve(problem: &Problem, config: &CpConfig) -> Result<CpOutcome, CpError> {
    solve_with_stats(problem, config).map(|(outcome, _)| outcome)
}

/// How a run of the engine went, for measurements.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CpStats {
    /// Solutions the solver found (each strictly better in the surrogate than
    /// the one before, the warm start or greedy schedule included).
    pub solutions: usize,
    /// When the solver found its first solution, from the call.
    pub first_solution: Option<Duration>,
    /// Time spent building the model, from the call.
    pub build: Duration,
    /// Time of the whole call.
    pub total: Duration,
}

/// [`solve`], with statistics of the run.
pub fn solve_with_stats(
    problem: &Problem,
    config: &CpConfig,
) -> Result<(CpOutcome, CpStats), CpError> {
    if let Some(warm) = &config.warm_start {
        check_schedule(problem, warm)?;
    }
    let frame = Frame::pinned(problem, config)?;
    let run = run(problem, config, &frame, config.warm_start.as_ref())?;
    let stats = run.stats.clone();
    Ok((run.outcome(), stats))
}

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
    check_schedule(problem, schedule).ok()?;
    let before = Plan::new(problem, schedule).expected_timing();
    let config = CpConfig {
        warm_start: Some(schedule.clone()),
        ..config.clone()
    };
    let mut frame = Frame::pinned(problem, &config).ok()?;
    frame.keep(problem, schedule, free).ok()?;
    let run = run(problem, &config, &frame, Some(schedule)).ok()?;
    let met = |slack: &[f64]| slack.iter().all(|&s| s >= 0.0);
    let best = run.best?;
    let improves = best.solution.makespan < before.makespan - 1e-9 * before.makespan.abs().max(1.0)
        || !met(&before.deadline_slack);
    improves.then_some((best.solution.schedule, best.solution.makespan))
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

/// Checks that `schedule` has the problem's agents and jobs (a schedule built
/// for another problem would index out of range).
fn check_schedule(problem: &Problem, schedule: &Schedule) -> Result<(), CpError> {
    let jobs: usize = schedule.lists().iter().map(Vec::len).sum();
    let agents = schedule.lists().len();
    let (problem_jobs, problem_agents) = (problem.jobs().len(), problem.agents().len());
    let known = schedule
        .lists()
        .iter()
        .flatten()
        .all(|j| j.index() < problem_jobs);
    if jobs == problem_jobs && agents == problem_agents && known {
        Ok(())
    } else {
        Err(CpError::ScheduleMismatch {
            jobs,
            agents,
            problem_jobs,
            problem_agents,
        })
    }
}

// ---------------------------------------------------------------------------
// The surrogate in CP units
// ---------------------------------------------------------------------------

/// A surrogate of a problem in integer CP units, with the static bounds.
struct Data {
    n: usize,
    m: usize,
    /// `dur[j * m + a]`, `None` when `a` is not skilled for `j`.
    dur: Vec<Option<i64>>,
    /// Incoming precedences, duplicates merged (largest wait).
    preds: Vec<Vec<(usize, i64)>>,
    /// A topological order's rank of each job.
    rank: Vec<usize>,
    topo: Vec<usize>,
    /// `reach[i * n + j]`: `i` is a precedence ancestor of `j`.
    reach: Vec<bool>,
    /// Earliest absolute deadline of each job.
    due: Vec<Option<i64>>,
    /// Relative deadlines as `(from, to, within)`.
    relative: Vec<(usize, usize, i64)>,
    /// CP units per time unit.
    scale: f64,
    /// Number of precedences (for the rounding slack of a scaled bound).
    waits: usize,
}

impl Data {
    fn new(problem: &Problem, surrogate: Surrogate, reference: &Schedule) -> Result<Data, CpError> {
        if let Surrogate::Padded { z } = surrogate
            && !z.is_finite()
        {
            return Err(CpError::InvalidPadding(z));
        }
        let n = problem.jobs().len();
        let m = problem.agents().len();
        let nt = problem.tasks().len();
        // The practice of each job on each agent, from the reference (see the
        // module documentation).
        let timing = Plan::new(problem, reference).expected_timing();
        // `practice` counts earlier jobs of the job's task, `other` those of
        // other tasks (practice elsewhere, for skills with transfer).
        let mut practice = vec![0u32; n * m];
        let mut other = vec![0u32; n * m];
        for (a, list) in reference.lists().iter().enumerate() {
            let mut done = vec![0u32; nt];
            for (i, &job) in list.iter().enumerate() {
                let t = problem.job(job).task.index();
                practice[job.index() * m + a] = done[t];
                other[job.index() * m + a] = i as u32 - done[t];
                done[t] += 1;
            }
        }
        for j in 0..n {
            let job = JobId::from_index(j);
            let task = problem.job(job).task;
            let own = reference.agent_of(job).index();
            for &agent in problem.skilled_agents(task) {
                let a = agent.index();
                if a == own {
                    continue;
                }
                let (mut same, mut elsewhere) = (0u32, 0u32);
                for &k in reference.jobs_of(agent) {
                    if timing.start[k.index()] < timing.start[j] {
                        if problem.job(k).task == task {
                            same += 1;
                        } else {
                            elsewhere += 1;
                        }
                    }
                }
                practice[j * m + a] = same;
                other[j * m + a] = elsewhere;
            }
        }
        let mut real = vec![None; n * m];
        for j in 0..n {
            let spec = problem.job(JobId::from_index(j));
            for a in 0..m {
                let Some(skill) = problem.skill(AgentId::from_index(a), spec.task) else {
                    continue;
                };
                let mean = skill.mean_after_jobs(practice[j * m + a], other[j * m + a]);
                let d = match surrogate {
                    Surrogate::Mean => clamped_mean(mean, skill.sd, spec.min, spec.max),
                    Surrogate::Padded { z } => {
                        let (mu, var) = clamped_moments(mean, skill.sd, spec.min, spec.max);
                        // max-then-min rather than clamp: no panic on any bounds.
                        (mu + z * var.max(0.0).sqrt()).max(spec.min).min(spec.max)
                    }
                };
                if !d.is_finite() || d < 0.0 {
                    return Err(CpError::Unrepresentable(format!(
                        "job {j} on agent {a} has duration {d}"
                    )));
                }
                real[j * m + a] = Some(d);
            }
        }
        if let Some(p) = problem.precedences().iter().find(|p| !p.wait.is_finite()) {
            return Err(CpError::Unrepresentable(format!("wait {}", p.wait)));
        }
        let PrecedenceGraph {
            preds: preds_real,
            topo,
            rank,
            reach,
        } = PrecedenceGraph::of(problem)
            .ok_or_else(|| CpError::Unrepresentable("precedence cycle".into()))?;
        let whole = |v: f64| v.fract() == 0.0;
        let slowest: f64 = (0..n)
            .map(|j| (0..m).filter_map(|a| real[j * m + a]).fold(0.0, f64::max))
            .sum();
        let waits_total: f64 = preds_real.iter().flatten().map(|&(_, w)| w.max(0.0)).sum();
        let trivial = slowest + waits_total;
        let deadline_values = problem.deadlines().iter().map(|d| match *d {
            Deadline::Absolute { by, .. } => by,
            Deadline::Relative { within, .. } => within,
        });
        let integral = real.iter().flatten().all(|&d| whole(d))
            && preds_real.iter().flatten().all(|&(_, w)| whole(w))
            && deadline_values.clone().all(|v| !v.is_finite() || whole(v));
        let scale = if integral && trivial <= MAX_UNIT_HORIZON {
            1.0
        } else if trivial > 0.0 {
            SCALED_HORIZON / trivial
        } else {
            1.0
        };
        let limit = f64::from(i32::MAX / 8);
        let up = |v: f64| -> Result<i64, CpError> {
            let t = (v * scale).ceil();
            if t.abs() > limit {
                return Err(CpError::Unrepresentable(format!("time {v}")));
            }
            Ok(t as i64)
        };
        // Deadlines below every reachable time are clipped (they stay unmeetable).
        let down = |v: f64| -> i64 { (v * scale).floor().clamp(-limit, limit) as i64 };
        let mut dur = vec![None; n * m];
        for (slot, d) in real.iter().enumerate() {
            if let Some(d) = *d {
                dur[slot] = Some(up(d)?);
            }
        }
        let mut preds = vec![Vec::new(); n];
        for (j, list) in preds_real.iter().enumerate() {
            for &(p, w) in list {
                preds[j].push((p, up(w)?));
            }
        }
        let mut due = vec![None; n];
        let mut relative = Vec::new();
        for d in problem.deadlines() {
            match *d {
                Deadline::Absolute { job, by } => {
                    if by.is_nan() {
                        return Err(CpError::Unrepresentable(format!("deadline {by}")));
                    }
                    if by < f64::INFINITY {
                        let by = down(by);
                        let slot = &mut due[job.index()];
                        *slot = Some(slot.map_or(by, |b: i64| b.min(by)));
                    }
                }
                Deadline::Relative { from, to, within } => {
                    if within.is_nan() {
                        return Err(CpError::Unrepresentable(format!("window {within}")));
                    }
                    if within < f64::INFINITY {
                        relative.push((from.index(), to.index(), down(within)));
                    }
                }
            }
        }
        Ok(Data {
            n,
            m,
            dur,
            preds,
            rank,
            topo,
            reach,
            due,
            relative,
            scale,
            waits: problem.precedences().len(),
        })
    }

    fn d(&self, j: usize, a: usize) -> Option<i64> {
        self.dur[j * self.m + a]
    }

    /// Whether `lists` meets every deadline in CP units, and its makespan.
    fn surrogate_makespan(&self, lists: &[Vec<JobId>]) -> Option<i64> {
        let n = self.n;
        let mut agent = vec![usize::MAX; n];
        let mut previous = vec![None; n];
        for (a, list) in lists.iter().enumerate() {
            for (i, &job) in list.iter().enumerate() {
                agent[job.index()] = a;
                if i > 0 {
                    previous[job.index()] = Some(list[i - 1].index());
                }
            }
        }
        // A forward pass in an order that respects both the precedences and
        // the lists (Kahn over both kinds of edges).
        let mut indegree = vec![0usize; n];
        let mut next: Vec<Vec<usize>> = vec![Vec::new(); n];
        for j in 0..n {
            if let Some(p) = previous[j] {
                next[p].push(j);
                indegree[j] += 1;
            }
            for &(p, _) in &self.preds[j] {
                next[p].push(j);
                indegree[j] += 1;
            }
        }
        let mut ready: Vec<usize> = (0..n).filter(|&j| indegree[j] == 0).collect();
        let (mut start, mut finish) = (vec![0i64; n], vec![0i64; n]);
        let mut seen = 0;
        while let Some(j) = ready.pop() {
            seen += 1;
            let mut s = previous[j].map_or(0, |p| finish[p]);
            for &(p, w) in &self.preds[j] {
                s = s.max(finish[p] + w);
            }
            start[j] = s;
            finish[j] = s + self.d(j, *agent.get(j)?)?;
            for &k in &next[j] {
                indegree[k] -= 1;
                if indegree[k] == 0 {
                    ready.push(k);
                }
            }
        }
        if seen < n {
            return None;
        }
        let absolute = (0..n).all(|j| self.due[j].is_none_or(|by| finish[j] <= by));
        let relative = self
            .relative
            .iter()
            .all(|&(from, to, within)| finish[to] - start[from] <= within);
        (absolute && relative).then(|| finish.iter().copied().max().unwrap_or(0))
    }
}

// ---------------------------------------------------------------------------
// What is fixed
// ---------------------------------------------------------------------------

/// The jobs whose agent is fixed and the orders that are constants.
struct Frame {
    /// The fixed agent of each job, if any.
    agent: Vec<Option<usize>>,
    /// Pairs `(i, j)`: `i` before `j` on their common (fixed) agent.
    order: Vec<(usize, usize)>,
    /// Per agent, its pinned prefix (every other job on it comes later).
    heads: Vec<Vec<usize>>,
}

impl Frame {
    /// The frame of `config`'s pins (every job free otherwise).
    fn pinned(problem: &Problem, config: &CpConfig) -> Result<Frame, CpError> {
        let n = problem.jobs().len();
        let m = problem.agents().len();
        let mut frame = Frame {
            agent: vec![None; n],
            order: Vec::new(),
            heads: vec![Vec::new(); m],
        };
        if config.pinned.is_empty() {
            return Ok(frame);
        }
        let Some(warm) = &config.warm_start else {
            return Err(CpError::PinsNeedWarmStart);
        };
        let mut depth = vec![0usize; m];
        for &job in &config.pinned {
            if job.index() >= n {
                return Err(CpError::UnknownJob {
                    index: job.index(),
                    jobs: n,
                });
            }
            let a = warm.agent_of(job).index();
            depth[a] = depth[a].max(warm.position_of(job) + 1);
        }
        for (a, list) in warm.lists().iter().enumerate() {
            let head: Vec<usize> = list[..depth[a]].iter().map(|j| j.index()).collect();
            for w in head.windows(2) {
                frame.order.push((w[0], w[1]));
            }
            for &j in &head {
                frame.agent[j] = Some(a);
            }
            frame.heads[a] = head;
        }
        Ok(frame)
    }

    /// Fixes every job outside `free` to its agent in `schedule`, in its order.
    fn keep(
        &mut self,
        problem: &Problem,
        schedule: &Schedule,
        free: &[JobId],
    ) -> Result<(), CpError> {
        let n = problem.jobs().len();
        let mut is_free = vec![false; n];
        for &job in free {
            if job.index() >= n {
                return Err(CpError::UnknownJob {
                    index: job.index(),
                    jobs: n,
                });
            }
            is_free[job.index()] = true;
        }
        for (a, list) in schedule.lists().iter().enumerate() {
            let kept: Vec<usize> = list
                .iter()
                .map(|j| j.index())
                .filter(|&j| !is_free[j])
                .collect();
            for &j in &kept {
                self.agent[j] = Some(a);
            }
            for w in kept.windows(2) {
                self.order.push((w[0], w[1]));
            }
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// Building and running the model
// ---------------------------------------------------------------------------

type Var = AffineView<DomainId>;

/// A schedule found, with its CP times.
struct Found {
    solution: ExactSolution,
    /// The solver's start and finish of each job, in CP units (empty for the
    /// warm start). Only the tests read them: they check them against the timing.
    #[cfg_attr(not(test), allow(dead_code))]
    cp_start: Vec<i64>,
    #[cfg_attr(not(test), allow(dead_code))]
    cp_finish: Vec<i64>,
}

/// The result of one run of the optimisation loop.
struct Run {
    best: Option<Found>,
    /// The surrogate optimum was proven (or infeasibility, with no best).
    proven: bool,
    /// Lower bound of the surrogate makespan, in time units.
    lower_bound: f64,
    stats: CpStats,
}

impl Run {
    fn outcome(self) -> CpOutcome {
        match (self.best, self.proven) {
            (Some(best), true) => CpOutcome::Optimal(best.solution),
            (Some(best), false) => CpOutcome::Feasible {
                solution: best.solution,
                lower_bound: self.lower_bound,
            },
            (None, true) => CpOutcome::Infeasible,
            (None, false) => CpOutcome::Unknown {
                lower_bound: self.lower_bound,
            },
        }
    }
}

/// The schedule of `lists` re-timed, if it is valid and meets every deadline.
fn retimed(problem: &Problem, lists: Vec<Vec<JobId>>) -> Option<ExactSolution> {
    let schedule = Schedule::new(problem, lists).ok()?;
    let timing = Plan::new(problem, &schedule).expected_timing();
    timing
        .deadline_slack
        .iter()
        .all(|&s| s >= 0.0)
        .then_some(ExactSolution {
            schedule,
            makespan: timing.makespan,
        })
}

fn run(
    problem: &Problem,
    config: &CpConfig,
    frame: &Frame,
    warm: Option<&Schedule>,
) -> Result<Run, CpError> {
    let began = Instant::now();
    let greedy;
    let reference = match warm {
        Some(w) => w,
        None => {
            greedy = earliest_deadline_first(problem);
            &greedy
        }
    };
    let data = Data::new(problem, config.durations, reference)?;
    let (n, m) = (data.n, data.m);
    if n == 0 {
        let solution = retimed(problem, vec![Vec::new(); m]);
        return Ok(Run {
            proven: true,
            lower_bound: 0.0,
            stats: CpStats::default(),
            best: solution.map(|solution| Found {
                solution,
                cp_start: Vec::new(),
                cp_finish: Vec::new(),
            }),
        });
    }
    let to_time = |t: i64| t as f64 / data.scale;
    // The bound of a scaled surrogate loses up to one unit per duration and
    // wait on the critical path (the durations were rounded up).
    let slack = if data.scale == 1.0 {
        0
    } else {
        (n + data.waits) as i64
    };

    // The incumbent: the warm start (or the greedy schedule) when it meets the
    // deadlines, both in the surrogate and re-timed.
    let reference_ms = data.surrogate_makespan(reference.lists());
    let mut best: Option<Found> = None;
    if let Some(solution) = retimed(problem, reference.lists().to_vec())
        && reference_ms.is_some()
    {
        best = Some(Found {
            solution,
            cp_start: Vec::new(),
            cp_finish: Vec::new(),
        });
    }
    // Keep a reference that violates the frame (it cannot, but a caller's pins
    // or free set are taken from it) out of the bound.
    let horizon = reference_ms.filter(|_| best.is_some());

    let Some(model) = Model::build(&data, frame, horizon)? else {
        // Empty windows: no schedule of makespan at most the horizon exists.
        return Ok(Run {
            proven: true,
            lower_bound: 0.0,
            best,
            stats: CpStats {
                total: began.elapsed(),
                ..CpStats::default()
            },
        });
    };
    let lower_static = to_time((model.lower - slack).max(0));
    let mut bound = match horizon {
        Some(h) => h - 1,
        None => model.horizon,
    };
    let built = began.elapsed();
    let remaining = config.time_limit.saturating_sub(built);
    let Model {
        mut solver,
        start,
        finish,
        x,
        c,
        ..
    } = model;
    let solved = catch_unwind(AssertUnwindSafe(|| {
        let mut brancher = solver.default_brancher();
        let mut resolver = ResolutionResolver::default();
        // One budget over every call of the loop below, so the limits bound
        // the whole solve.
        let mut termination = Budget {
            time: TimeBudget::starting_now(remaining),
            steps_left: config.step_limit,
        };
        let mut proven = false;
        let mut lists_found: Vec<(Vec<usize>, Vec<i64>, Vec<i64>)> = Vec::new();
        let mut first = None;
        loop {
            if bound < 0 {
                proven = true;
                break;
            }
            let result = solver.satisfy_under_assumptions(
                &mut brancher,
                &mut termination,
                &mut resolver,
                &[predicate![c <= bound as i32]],
            );
            match result {
                SatisfactionResultUnderAssumptions::Satisfiable(satisfiable) => {
                    let solution = satisfiable.solution();
                    let s: Vec<i64> = start
                        .iter()
                        .map(|&v| i64::from(solution.get_integer_value(v)))
                        .collect();
                    let f: Vec<i64> = finish
                        .iter()
                        .map(|&v| i64::from(solution.get_integer_value(v)))
                        .collect();
                    let agent: Vec<usize> = x
                        .iter()
                        .map(|options| {
                            options
                                .iter()
                                .find(|(_, lit)| solution.get_literal_value(*lit))
                                .map_or(usize::MAX, |&(a, _)| a)
                        })
                        .collect();
                    bound = f.iter().copied().max().unwrap_or(0) - 1;
                    first = first.or_else(|| Some(began.elapsed()));
                    lists_found.push((agent, s, f));
                }
                SatisfactionResultUnderAssumptions::UnsatisfiableUnderAssumptions(_)
                | SatisfactionResultUnderAssumptions::Unsatisfiable(_) => {
                    proven = true;
                    break;
                }
                SatisfactionResultUnderAssumptions::Unknown(_) => break,
            }
        }
        let root = i64::from(solver.lower_bound(&c));
        (proven, lists_found, root, first)
    }))
    .map_err(|_| CpError::Solver("pumpkin panicked".into()))?;
    let (proven, found, root, first_solution) = solved;
    let stats = CpStats {
        solutions: found.len(),
        first_solution,
        build: built,
        total: began.elapsed(),
    };

    for (agent, s, f) in found {
        if agent.contains(&usize::MAX) {
            return Err(CpError::Solver("a job has no agent in a solution".into()));
        }
        let mut lists: Vec<Vec<usize>> = vec![Vec::new(); m];
        for j in 0..n {
            lists[agent[j]].push(j);
        }
        for list in &mut lists {
            list.sort_by_key(|&j| (s[j], f[j], data.rank[j]));
        }
        let lists = lists
            .into_iter()
            .map(|l| l.into_iter().map(JobId::from_index).collect())
            .collect();
        if let Some(solution) = retimed(problem, lists)
            && best
                .as_ref()
                .is_none_or(|b| solution.makespan < b.solution.makespan)
        {
            best = Some(Found {
                solution,
                cp_start: s,
                cp_finish: f,
            });
        }
    }
    let lower_bound = lower_static.max(to_time((root - slack).max(0)));
    Ok(Run {
        best,
        proven,
        lower_bound,
        stats,
    })
}

/// The CP model of the module documentation, built and ready to solve.
struct Model {
    solver: Solver,
    start: Vec<Var>,
    finish: Vec<Var>,
    /// Per job, its possible agents with their assignment literals.
    x: Vec<Vec<(usize, Literal)>>,
    c: Var,
    /// The horizon and the static lower bound, in CP units.
    horizon: i64,
    lower: i64,
}

impl Model {
    /// `Ok(None)` when some job's window is empty for makespans up to the horizon.
    fn build(data: &Data, frame: &Frame, horizon: Option<i64>) -> Result<Option<Model>, CpError> {
        let (n, m) = (data.n, data.m);
        let fits = |v: i64| -> Result<i32, CpError> {
            i32::try_from(v).map_err(|_| CpError::Unrepresentable(format!("time {v}")))
        };
        // Possible agents: skilled, and the fixed one when there is one.
        let possible: Vec<Vec<usize>> = (0..n)
            .map(|j| {
                (0..m)
                    .filter(|&a| data.d(j, a).is_some())
                    .filter(|&a| frame.agent[j].is_none_or(|f| f == a))
                    .collect()
            })
            .collect();
        if possible.iter().any(Vec::is_empty) {
            return Ok(None);
        }
        let fastest: Vec<i64> = (0..n)
            .map(|j| {
                possible[j]
                    .iter()
                    .filter_map(|&a| data.d(j, a))
                    .min()
                    .unwrap_or(0)
            })
            .collect();
        let mut est = vec![0i64; n];
        for &j in &data.topo {
            for &(p, w) in &data.preds[j] {
                est[j] = est[j].max(est[p] + fastest[p] + w);
            }
        }
        let mut tail = vec![0i64; n];
        for &j in data.topo.iter().rev() {
            for &(p, w) in &data.preds[j] {
                tail[p] = tail[p].max(w + fastest[j] + tail[j]);
            }
        }
        let chain = (0..n)
            .map(|j| est[j] + fastest[j] + tail[j])
            .max()
            .unwrap_or(0);
        let work: i64 = fastest.iter().sum();
        let lower = chain.max((work + m as i64 - 1) / m.max(1) as i64);
        let trivial: i64 = (0..n)
            .map(|j| {
                possible[j]
                    .iter()
                    .filter_map(|&a| data.d(j, a))
                    .max()
                    .unwrap_or(0)
            })
            .sum::<i64>()
            + data
                .preds
                .iter()
                .flatten()
                .map(|&(_, w)| w.max(0))
                .sum::<i64>();
        let horizon = horizon.unwrap_or(trivial).min(trivial);
        fits(horizon)?;
        let mut latest: Vec<i64> = (0..n)
            .map(|j| (horizon - tail[j]).min(data.due[j].unwrap_or(i64::MAX)))
            .collect();
        for &j in data.topo.iter().rev() {
            for &(p, w) in &data.preds[j] {
                latest[p] = latest[p].min(latest[j] - fastest[j] - w);
            }
        }
        if (0..n).any(|j| latest[j] - fastest[j] < est[j]) || lower > horizon {
            return Ok(None);
        }
        let possible: Vec<Vec<usize>> = (0..n)
            .map(|j| {
                possible[j]
                    .iter()
                    .copied()
                    .filter(|&a| est[j] + data.d(j, a).unwrap_or(0) <= latest[j])
                    .collect()
            })
            .collect();

        let mut solver = Solver::default();
        let tag = solver.new_constraint_tag();
        let truth = solver.get_true_literal();
        let var_of = |lit: Literal| lit.get_integer_variable();
        let c = solver
            .new_bounded_integer(fits(lower)?, fits(horizon)?)
            .scaled(1);
        let mut start = Vec::with_capacity(n);
        let mut finish = Vec::with_capacity(n);
        let mut x: Vec<Vec<(usize, Literal)>> = Vec::with_capacity(n);
        for j in 0..n {
            let s = solver
                .new_bounded_integer(fits(est[j])?, fits(latest[j] - fastest[j])?)
                .scaled(1);
            start.push(s);
            if possible[j].len() == 1 {
                let a = possible[j][0];
                x.push(vec![(a, truth)]);
                finish.push(s.offset(fits(data.d(j, a).unwrap_or(0))?));
            } else {
                let f = solver
                    .new_bounded_integer(fits(est[j] + fastest[j])?, fits(latest[j])?)
                    .scaled(1);
                finish.push(f);
                let options: Vec<(usize, Literal)> = possible[j]
                    .iter()
                    .map(|&a| (a, solver.new_literal()))
                    .collect();
                let terms: Vec<Var> = options.iter().map(|&(_, l)| var_of(l)).collect();
                solver
                    .add_constraint(pumpkin_solver::equals(terms, 1, tag))
                    .post();
                for &(a, lit) in &options {
                    let d = fits(data.d(j, a).unwrap_or(0))?;
                    solver
                        .add_constraint(pumpkin_solver::equals(vec![f, s.scaled(-1)], d, tag))
                        .implied_by(lit);
                }
                x.push(options);
            }
        }
        let x_of = |j: usize, a: usize| -> Option<Literal> {
            x[j].iter().find(|(b, _)| *b == a).map(|&(_, l)| l)
        };
        let leq = |solver: &mut Solver, terms: Vec<Var>, rhs: i64| -> Result<(), CpError> {
            solver
                .add_constraint(pumpkin_solver::less_than_or_equals(terms, fits(rhs)?, tag))
                .post();
            Ok(())
        };
        for j in 0..n {
            for &(p, w) in &data.preds[j] {
                leq(&mut solver, vec![finish[p], start[j].scaled(-1)], -w)?;
            }
            leq(&mut solver, vec![finish[j], c.scaled(-1)], -tail[j])?;
            if let Some(by) = data.due[j] {
                leq(&mut solver, vec![finish[j]], by)?;
            }
        }
        for &(from, to, within) in &data.relative {
            leq(
                &mut solver,
                vec![finish[to], start[from].scaled(-1)],
                within,
            )?;
        }
        for a in 0..m {
            let mut terms = vec![c.scaled(-1)];
            let mut fixed = 0;
            for j in 0..n {
                if let (Some(lit), Some(d)) = (x_of(j, a), data.d(j, a)) {
                    if lit == truth {
                        fixed += d;
                    } else {
                        terms.push(var_of(lit).scaled(fits(d)?));
                    }
                }
            }
            leq(&mut solver, terms, -fixed)?;
            // Edge finding over the jobs that can only go to this agent.
            let tasks: Vec<ArgDisjunctiveTask<Var>> = (0..n)
                .filter(|&j| possible[j] == [a])
                .filter_map(|j| {
                    let d = data.d(j, a)?;
                    (d > 0).then(|| ArgDisjunctiveTask {
                        start_time: start[j],
                        processing_time: d as i32,
                    })
                })
                .collect();
            if tasks.len() >= 2 {
                solver
                    .add_constraint(pumpkin_solver::disjunctive_strict(tasks, tag))
                    .post();
            }
        }

        // Order literals: before[i * n + j] means i before j on a common agent.
        let shared = |i: usize, j: usize| -> Vec<usize> {
            possible[i]
                .iter()
                .copied()
                .filter(|a| possible[j].contains(a))
                .collect()
        };
        let mut before: Vec<Option<Literal>> = vec![None; n * n];
        for i in 0..n {
            for j in i + 1..n {
                let common = shared(i, j);
                if common.is_empty() {
                    continue;
                }
                if data.reach[i * n + j] {
                    before[i * n + j] = Some(truth);
                    before[j * n + i] = Some(!truth);
                    continue;
                }
                if data.reach[j * n + i] {
                    before[j * n + i] = Some(truth);
                    before[i * n + j] = Some(!truth);
                    continue;
                }
                let (bij, bji) = (solver.new_literal(), solver.new_literal());
                solver
                    .add_constraint(pumpkin_solver::less_than_or_equals(
                        vec![finish[i], start[j].scaled(-1)],
                        0,
                        tag,
                    ))
                    .implied_by(bij);
                solver
                    .add_constraint(pumpkin_solver::less_than_or_equals(
                        vec![finish[j], start[i].scaled(-1)],
                        0,
                        tag,
                    ))
                    .implied_by(bji);
                for a in common {
                    let (Some(xi), Some(xj)) = (x_of(i, a), x_of(j, a)) else {
                        continue;
                    };
                    solver.add_clause(
                        [
                            xi.get_false_predicate(),
                            xj.get_false_predicate(),
                            bij.get_true_predicate(),
                            bji.get_true_predicate(),
                        ],
                        tag,
                    );
                }
                before[i * n + j] = Some(bij);
                before[j * n + i] = Some(bji);
            }
        }
        // Orders fixed by pins and by repair.
        for &(i, j) in &frame.order {
            match before[i * n + j] {
                Some(lit) => solver.add_clause([lit.get_true_predicate()], tag),
                None => return Ok(None),
            }
        }
        for (a, head) in frame.heads.iter().enumerate() {
            let Some(&last) = head.last() else {
                continue;
            };
            for q in 0..n {
                if head.contains(&q) {
                    continue;
                }
                let Some(xq) = x_of(q, a) else {
                    continue;
                };
                match before[last * n + q] {
                    Some(lit) => {
                        solver.add_clause([xq.get_false_predicate(), lit.get_true_predicate()], tag)
                    }
                    None => solver.add_clause([xq.get_false_predicate()], tag),
                }
            }
        }

        // Semi-active starts: each start equals one of its inputs.
        for j in 0..n {
            let mut clause = vec![predicate![start[j] <= 0]];
            for &(p, w) in &data.preds[j] {
                let e = solver.new_literal();
                solver
                    .add_constraint(pumpkin_solver::less_than_or_equals(
                        vec![start[j], finish[p].scaled(-1)],
                        fits(w)?,
                        tag,
                    ))
                    .implied_by(e);
                clause.push(e.get_true_predicate());
            }
            for i in 0..n {
                let Some(bij) = before[i * n + j] else {
                    continue;
                };
                if i == j || bij == !truth {
                    continue;
                }
                let g = solver.new_literal();
                solver
                    .add_constraint(pumpkin_solver::less_than_or_equals(
                        vec![start[j], finish[i].scaled(-1)],
                        0,
                        tag,
                    ))
                    .implied_by(g);
                solver.add_clause([g.get_false_predicate(), bij.get_true_predicate()], tag);
                for &(a, xj) in &x[j] {
                    match x_of(i, a) {
                        Some(xi) => solver.add_clause(
                            [
                                g.get_false_predicate(),
                                xj.get_false_predicate(),
                                xi.get_true_predicate(),
                            ],
                            tag,
                        ),
                        None => solver
                            .add_clause([g.get_false_predicate(), xj.get_false_predicate()], tag),
                    }
                }
                clause.push(g.get_true_predicate());
            }
            solver.add_clause(clause, tag);
        }
        Ok(Some(Model {
            solver,
            start,
            finish,
            x,
            c,
            horizon,
            lower,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::benchmarks::hri_benchmark;
    use crate::search::exact::{self, MilpOutcome};
    use rand::SeedableRng;

    const LIMIT: Duration = Duration::from_secs(20);

    fn config() -> CpConfig {
        CpConfig {
            time_limit: LIMIT,
            ..CpConfig::default()
        }
    }

    fn hri(tasks: usize, seed: u64) -> Problem {
        Problem::from_file(hri_benchmark(tasks, seed)).unwrap()
    }

    fn meets_deadlines(problem: &Problem, schedule: &Schedule) -> bool {
        let timing = Plan::new(problem, schedule).expected_timing();
        timing.deadline_slack.iter().all(|&s| s >= 0.0)
    }

    #[test]
    fn proven_optima_match_the_milp_on_benchmark_problems() {
        let mut compared = 0;
        for (tasks, seed) in [(9, 0), (9, 1), (10, 2), (12, 0), (12, 2)] {
            let problem = hri(tasks, seed);
            let cp = solve(&problem, &config()).unwrap();
            let milp = exact::milp(&problem, LIMIT).unwrap();
            if let (CpOutcome::Optimal(c), MilpOutcome::Optimal(m)) = (&cp, &milp) {
                assert_eq!(c.makespan, m.makespan, "{tasks} tasks, seed {seed}");
                compared += 1;
            }
            assert!(cp.is_optimal(), "{tasks} tasks, seed {seed}: {cp:?}");
        }
        assert!(compared >= 4, "only {compared} comparisons");
    }

    #[test]
    fn the_solver_times_are_the_timing_of_its_schedules() {
        // Without a warm start that the solver cannot beat, every best schedule
        // comes from the solver; its own times must be the re-timing's.
        let mut checked = 0;
        for (tasks, seed) in [(9, 0), (10, 1), (12, 0), (12, 3), (14, 2)] {
            let problem = hri(tasks, seed);
            let frame = Frame::pinned(&problem, &config()).unwrap();
            let run = run(&problem, &config(), &frame, None).unwrap();
            let best = run.best.unwrap();
            if best.cp_start.is_empty() {
                continue;
            }
            let timing = Plan::new(&problem, &best.solution.schedule).expected_timing();
            for j in 0..problem.jobs().len() {
                assert_eq!(best.cp_start[j] as f64, timing.start[j], "job {j}");
                assert_eq!(best.cp_finish[j] as f64, timing.finish[j], "job {j}");
            }
            assert_eq!(
                best.cp_finish.iter().copied().max().unwrap() as f64,
                best.solution.makespan
            );
            checked += 1;
        }
        assert!(
            checked >= 3,
            "only {checked} schedules came from the solver"
        );
    }

    #[test]
    fn pinned_jobs_keep_their_agent_and_place() {
        let problem = hri(14, 4);
        let warm = earliest_deadline_first(&problem);
        // Pin the second job of each list (and so the first).
        let pinned: Vec<JobId> = warm
            .lists()
            .iter()
            .filter_map(|list| list.get(1).copied())
            .collect();
        let config = CpConfig {
            warm_start: Some(warm.clone()),
            pinned: pinned.clone(),
            ..config()
        };
        let outcome = solve(&problem, &config).unwrap();
        let solution = outcome.solution().unwrap();
        for (a, list) in warm.lists().iter().enumerate() {
            let head = &list[..list.len().min(2)];
            assert_eq!(&solution.schedule.lists()[a][..head.len()], head);
        }
        assert!(meets_deadlines(&problem, &solution.schedule));
        // Pins only restrict: never better than the free optimum.
        let free = solve(&problem, &self::config()).unwrap();
        assert!(free.solution().unwrap().makespan <= solution.makespan);
    }

    #[test]
    fn repair_improves_or_declines_and_keeps_the_other_jobs() {
        let problem = hri(24, 0);
        let start = earliest_deadline_first(&problem);
        let mut current = start.clone();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let config = CpConfig {
            time_limit: Duration::from_millis(300),
            ..CpConfig::default()
        };
        let mut improved = 0;
        for _ in 0..6 {
            let free = neighbourhood(&problem, &current, 8, &mut rng);
            let before = Plan::new(&problem, &current).expected_timing().makespan;
            if let Some((schedule, makespan)) = repair(&problem, &current, &free, &config) {
                assert!(makespan < before);
                assert_eq!(
                    makespan,
                    Plan::new(&problem, &schedule).expected_timing().makespan
                );
                assert!(meets_deadlines(&problem, &schedule));
                for (a, list) in current.lists().iter().enumerate() {
                    let kept: Vec<JobId> =
                        list.iter().copied().filter(|j| !free.contains(j)).collect();
                    let now: Vec<JobId> = schedule.lists()[a]
                        .iter()
                        .copied()
                        .filter(|j| !free.contains(j))
                        .collect();
                    assert_eq!(kept, now, "agent {a}");
                }
                current = schedule;
                improved += 1;
            }
        }
        assert!(improved >= 1, "no repair improved the greedy schedule");
    }

    #[test]
    fn learning_problems_get_a_scaled_surrogate_and_deadline_meeting_schedules() {
        let generated = crate::generate::GeneratorConfig {
            jobs: 15,
            agents: 3,
            ..Default::default()
        };
        let problem =
            Problem::from_file(crate::generate::generate(&generated, 3).unwrap()).unwrap();
        let greedy = earliest_deadline_first(&problem);
        let config = CpConfig {
            time_limit: Duration::from_secs(2),
            warm_start: Some(greedy.clone()),
            ..CpConfig::default()
        };
        let data = Data::new(&problem, Surrogate::Mean, &greedy).unwrap();
        assert!(
            data.scale != 1.0,
            "learning curves give fractional durations"
        );
        let padded = Data::new(&problem, Surrogate::Padded { z: 1.0 }, &greedy).unwrap();
        // Padding lengthens every duration (up to the rounding of the two
        // scales, one unit each).
        let longer = padded.dur.iter().zip(&data.dur).all(|(p, d)| match (p, d) {
            (Some(p), Some(d)) => (*p + 1) as f64 / padded.scale >= (*d - 1) as f64 / data.scale,
            (p, d) => p.is_none() && d.is_none(),
        });
        assert!(longer);
        let outcome = solve(&problem, &config).unwrap();
        if let Some(solution) = outcome.solution() {
            assert!(meets_deadlines(&problem, &solution.schedule));
            if meets_deadlines(&problem, &greedy) {
                let greedy_ms = Plan::new(&problem, &greedy).expected_timing().makespan;
                assert!(solution.makespan <= greedy_ms);
            }
        }
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let problem = hri(5, 0);
        let pins = CpConfig {
            pinned: vec![JobId::from_index(0)],
            ..config()
        };
        assert_eq!(solve(&problem, &pins), Err(CpError::PinsNeedWarmStart));
        let nan = CpConfig {
            durations: Surrogate::Padded { z: f64::NAN },
            ..config()
        };
        assert!(matches!(
            solve(&problem, &nan),
            Err(CpError::InvalidPadding(_))
        ));
        let other = earliest_deadline_first(&hri(6, 0));
        let mismatch = CpConfig {
            warm_start: Some(other.clone()),
            ..config()
        };
        assert!(matches!(
            solve(&problem, &mismatch),
            Err(CpError::ScheduleMismatch { .. })
        ));
        assert!(repair(&problem, &other, &[], &config()).is_none());
        let zero = CpConfig {
            time_limit: Duration::ZERO,
            ..config()
        };
        // No time: the greedy schedule at best, never a claimed optimum unless
        // the bounds alone prove it.
        match solve(&problem, &zero).unwrap() {
            CpOutcome::Optimal(s) | CpOutcome::Feasible { solution: s, .. } => {
                assert!(meets_deadlines(&problem, &s.schedule))
            }
            CpOutcome::Unknown { .. } => {}
            CpOutcome::Infeasible => panic!("the benchmark problems are feasible"),
        }
    }
}
