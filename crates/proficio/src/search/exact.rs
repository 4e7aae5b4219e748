//! Exact optima of deterministic problems: the baseline the search is measured against.
//!
//! A problem is *deterministic* when every skill has `sd = 0` and `k = 0`: the
//! duration of job `j` on agent `a` is then the fixed `d[j, a] = clamp(c, min, max)`
//! (see [`deterministic_duration`]). Both solvers minimise the makespan over every
//! schedule (an agent for each job, an order for each agent) subject to the
//! precedences with their waits, the absolute deadlines `finish(j) <= by` and the
//! relative deadlines `finish(to) - start(from) <= within`, with the timing
//! semantics of `FORMAT.md`: jobs start as early as their agent and precedences
//! allow (semi-active schedules). Every returned schedule is re-evaluated with
//! [`Plan::expected_timing`] and its reported makespan is that re-evaluation.
//!
//! - [`exhaustive`]: a depth-first enumeration for tiny instances (at most
//!   [`ExhaustiveLimits::default`]'s 8 jobs and 3 agents). It builds schedules by
//!   appending one job at a time to one agent, in order of non-decreasing start
//!   time, so that every semi-active schedule is generated once (ties in start
//!   time are broken by job index, except after a zero-length job, whose
//!   dependants may start at the same instant). Only precedence-consistent orders
//!   arise. A branch is cut when a lower bound of its makespan (per unplaced job:
//!   its earliest start, its fastest duration and its fastest tail; the
//!   unplaced work spread over the agents) cannot beat the best found, or when a
//!   deadline can no longer be met. It is written independently of the MILP so
//!   that the two can check each other.
//! - [`milp`]: a mixed-integer model solved by good_lp with microlp.
//!
//! # The MILP
//!
//! With `H` a horizon (the greedy schedule's makespan when it meets every
//! deadline, else `sum_j max_a d[j, a] + sum of all waits`, which bounds every
//! semi-active schedule), `lb_j`/`ub_j` the earliest and latest starts from the
//! precedences, the deadlines and `H` (fastest durations), and `tail_j` the
//! longest chain of fastest durations and waits after `j`:
//!
//! ```text
//! minimise C
//! x[j,a] in {0,1} (a skilled for j),  sum_a x[j,a] = 1,  d_j = sum_a d[j,a] x[j,a]
//! lb_j <= S_j <= ub_j
//! S_after >= S_before + d_before + wait                        every precedence
//! C >= S_j + d_j + tail_j                                       every job (critical path)
//! C >= sum_j d[j,a] x[j,a]                                      every agent (its load)
//! C >= max(max_j (lb_j + min_a d[j,a] + tail_j), sum_j min_a d[j,a] / agents)
//! S_j + d_j <= by                                               absolute deadlines
//! S_to + d_to - S_from <= within                                relative deadlines
//! y[i,j] in {0,1} for i < j that share a skilled agent and are not ordered by
//! the precedences (y = 1: i first); for every shared agent a:
//!   S_j >= S_i + d[i,a] - M1 (3 - y - x[i,a] - x[j,a]),  M1 = ub_i + d[i,a] - lb_j
//!   S_i >= S_j + d[j,a] - M2 (2 + y - x[i,a] - x[j,a]),  M2 = ub_j + d[j,a] - lb_i
//! ```
//!
//! One order variable per pair (rather than one per pair and agent) suffices:
//! the pair's two jobs share at most one agent at a time. Pairs ordered by the
//! precedences cannot overlap anyway and get no variable. `x[j,a]` is fixed to 0
//! where `lb_j + d[j,a]` exceeds the job's latest finish. With integer durations
//! and waits (as in the benchmarks) every time is an integer, so `C` is an
//! integer variable, the bounds round up, and the solver stops as soon as its
//! bound is within less than 1 of the incumbent, which proves it optimal.
//!
//! [`milp`] works in three steps, each of which may finish: (1) the greedy
//! schedule ([`earliest_deadline_first`]), improved by a descent that moves
//! single jobs, optimal when it reaches the constant bound; (2) the model
//! without the disjunctions (the `y` constraints): its optimum is a lower
//! bound, and its assignment, each agent's jobs ordered by their start times
//! and improved by the same descent, is a candidate schedule, optimal when it
//! reaches that bound; (3) the full model, seeded with the best schedule so far
//! as the solver's incumbent and its makespan as `H`.
//!
//! Free start times and semi-active ones have the same optimum under precedences
//! and absolute deadlines: shifting every job as early as its order allows
//! lowers no constraint's slack. A relative deadline breaks that (delaying its
//! `from` job could meet it, but the timing semantics start jobs as early as
//! possible), so when the problem has relative deadlines the model also forces
//! every start to equal one of its inputs: selectors `z` with `sum z = 1` over
//! "time 0", each precedence and each job that may precede `j` on its agent, with
//! `S_j <= input + M (1 - z)`; an agent input may be chosen only if it is on
//! `j`'s agent and before `j`. This doubles the binaries; the benchmark-shaped
//! problems ([`crate::benchmarks`]) have absolute deadlines only.
//!
//! The solver is microlp (pure Rust, builds in seconds): good_lp's default CBC
//! back end needs a system library, and HiGHS needs cmake and libclang and adds
//! minutes to every clean build. microlp honours the time limit (shared by the
//! two solves); when it runs out with a schedule known the outcome is
//! [`MilpOutcome::Feasible`] (not proven optimal, with the best lower bound
//! known), and [`MilpOutcome::Unknown`] when none meets the deadlines yet.
//! microlp has no cuts and no presolve, so its proofs are slow: see
//! [`milp`] for measured times.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

use good_lp::{
    Expression, ProblemVariables, ResolutionError, Solution, SolutionStatus, SolverModel, Variable,
    WithInitialSolution, WithMipGap, WithTimeLimit, microlp, variable,
};

use crate::constraints::{
    absolute_deadline_slack, clamp_duration, precedence_release, relative_deadline_slack,
};
use crate::ids::{AgentId, JobId};
use crate::model::{Deadline, Problem};
use crate::schedule::Schedule;
use crate::search::greedy::earliest_deadline_first;
use crate::timing::Plan;

/// An optimal (or, for a time-limited MILP, the best found) schedule.
#[derive(Clone, Debug, PartialEq)]
pub struct ExactSolution {
    /// Each agent's order of jobs.
    pub schedule: Schedule,
    /// The schedule's makespan, as [`Plan::expected_timing`] computes it.
    pub makespan: f64,
}

/// What an exact solver found: [`milp`] here, and the CP engine
/// ([`crate::search::cp::solve`], where optimality and infeasibility are
/// those of its surrogate). Makespans are always re-timed.
#[derive(Clone, Debug, PartialEq)]
pub enum ExactOutcome {
    /// A proven optimum.
    Optimal(ExactSolution),
    /// The time limit was reached: the best schedule found, not proven optimal.
    Feasible {
        /// The best schedule found.
        solution: ExactSolution,
        /// A lower bound of the optimal makespan.
        lower_bound: f64,
    },
    /// No schedule meets every deadline.
    Infeasible,
    /// The time limit was reached before any schedule meeting the deadlines was found.
    Unknown {
        /// A lower bound of the optimal makespan, if any schedule is feasible.
        lower_bound: f64,
    },
}

/// What [`milp`] found.
pub type MilpOutcome = ExactOutcome;

impl ExactOutcome {
    /// The schedule found, proven optimal or not.
    pub fn solution(&self) -> Option<&ExactSolution> {
        match self {
            ExactOutcome::Optimal(solution) | ExactOutcome::Feasible { solution, .. } => {
                Some(solution)
            }
            ExactOutcome::Infeasible | ExactOutcome::Unknown { .. } => None,
        }
    }

    /// True for a proven optimum.
    pub fn is_optimal(&self) -> bool {
        matches!(self, ExactOutcome::Optimal(_))
    }
}

/// The sizes [`exhaustive`] accepts, and its work budget.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ExhaustiveLimits {
    /// Largest number of jobs (default 8).
    pub max_jobs: usize,
    /// Largest number of agents (default 3).
    pub max_agents: usize,
    /// Largest number of search nodes before giving up (default 50 million).
    pub max_nodes: u64,
}

impl Default for ExhaustiveLimits {
    fn default() -> Self {
        ExhaustiveLimits {
            max_jobs: 8,
            max_agents: 3,
            max_nodes: 50_000_000,
        }
    }
}

/// Why an exact solver could not answer.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ExactError {
    /// A skill with noise or learning: the exact solvers need fixed durations.
    #[error(
        "the skill of agent `{agent}` at task `{task}` is not deterministic (k = {k}, sd = {sd}); \
         exact solvers need k = 0 and sd = 0 for every skill"
    )]
    NotDeterministic {
        /// The agent's id.
        agent: String,
        /// The task's name.
        task: String,
        /// The skill's learning amplitude.
        k: f64,
        /// The skill's noise.
        sd: f64,
    },
    /// The instance exceeds the exhaustive enumeration's limits.
    #[error(
        "{jobs} jobs and {agents} agents exceed the exhaustive limits \
         ({max_jobs} jobs, {max_agents} agents)"
    )]
    TooLarge {
        /// Jobs in the problem.
        jobs: usize,
        /// Agents in the problem.
        agents: usize,
        /// The job limit.
        max_jobs: usize,
        /// The agent limit.
        max_agents: usize,
    },
    /// The exhaustive enumeration used up its node budget.
    #[error("exhaustive enumeration stopped at its limit of {nodes} nodes")]
    NodeLimit {
        /// The budget used.
        nodes: u64,
    },
    /// The MILP solver failed (other than by infeasibility or the time limit).
    #[error("the MILP solver failed: {0}")]
    Solver(String),
    /// A solution did not re-evaluate to what the solver reported (a bug).
    #[error("the exact solution does not re-evaluate: {0}")]
    Verification(String),
}

/// Checks that every skill is deterministic (`sd = 0`, `k = 0`); the error names
/// the first that is not, in agent order, then task order.
pub fn check_deterministic(problem: &Problem) -> Result<(), ExactError> {
    for (a, agent) in problem.agents().iter().enumerate() {
        for (t, task) in problem.tasks().iter().enumerate() {
            let skill = problem.skill(AgentId::from_index(a), crate::ids::TaskId::from_index(t));
            if let Some(skill) = skill
                && (skill.sd != 0.0 || skill.curve.k != 0.0)
            {
                return Err(ExactError::NotDeterministic {
                    agent: agent.name.clone(),
                    task: task.name.clone(),
                    k: skill.curve.k,
                    sd: skill.sd,
                });
            }
        }
    }
    Ok(())
}

/// The fixed duration of `job` on `agent` in a deterministic problem,
/// `clamp(c, min, max)`; `None` when the agent is not skilled for the job.
pub fn deterministic_duration(problem: &Problem, job: JobId, agent: AgentId) -> Option<f64> {
    let spec = problem.job(job);
    problem
        .skill(agent, spec.task)
        .map(|skill| clamp_duration(skill.curve.c, spec.min, spec.max))
}

/// A deterministic problem in flat arrays, with the static bounds both solvers use.
struct Instance {
    n: usize,
    m: usize,
    /// `duration[j * m + a]`, `None` when `a` is not skilled for `j`.
    duration: Vec<Option<f64>>,
    /// The skilled agents of each job.
    agents_of: Vec<Vec<usize>>,
    /// Fastest duration of each job.
    fastest: Vec<f64>,
    /// Incoming precedences, duplicates merged (largest wait).
    preds: Vec<Vec<(usize, f64)>>,
    /// A topological order of the precedences, and each job's place in it.
    topo: Vec<usize>,
    rank: Vec<usize>,
    /// `reach[i * n + j]`: `i` is a precedence ancestor of `j`.
    reach: Vec<bool>,
    /// Earliest absolute deadline of each job (infinite when none).
    due: Vec<f64>,
    /// Relative deadlines as `(from, to, within)`.
    relative: Vec<(usize, usize, f64)>,
    /// Earliest start from the precedences with fastest durations.
    est: Vec<f64>,
    /// Longest chain of waits and fastest durations after a job's finish.
    tail: Vec<f64>,
}

/// The precedences as the exact solvers read them: each job's distinct
/// predecessors with the largest wait, a topological order and each job's
/// rank in it, and the transitive ancestry (`reach[i * n + j]`: `i` must
/// finish before `j` starts), `n^2` booleans for the small problems these
/// solvers take.
pub(crate) struct PrecedenceGraph {
    pub(crate) preds: Vec<Vec<(usize, f64)>>,
    pub(crate) topo: Vec<usize>,
    pub(crate) rank: Vec<usize>,
    pub(crate) reach: Vec<bool>,
}

impl PrecedenceGraph {
    /// The graph of `problem`'s precedences; `None` on a cycle, which a
    /// validated problem does not have.
    pub(crate) fn of(problem: &Problem) -> Option<PrecedenceGraph> {
        let n = problem.jobs().len();
        let mut preds: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        let mut succs: Vec<Vec<u32>> = vec![Vec::new(); n];
        for p in problem.precedences() {
            let (b, a) = (p.before.index(), p.after.index());
            match preds[a].iter_mut().find(|(q, _)| *q == b) {
                Some(existing) => existing.1 = existing.1.max(p.wait),
                None => {
                    preds[a].push((b, p.wait));
                    succs[b].push(a as u32);
                }
            }
        }
        let topo: Vec<usize> = crate::graph::topological_order(&succs)
            .ok()?
            .into_iter()
            .map(|j| j as usize)
            .collect();
        let mut rank = vec![0; n];
        for (r, &j) in topo.iter().enumerate() {
            rank[j] = r;
        }
        let mut reach = vec![false; n * n];
        for &j in &topo {
            for &(p, _) in &preds[j] {
                reach[p * n + j] = true;
                for i in 0..n {
                    if reach[i * n + p] {
                        reach[i * n + j] = true;
                    }
                }
            }
        }
        Some(PrecedenceGraph {
            preds,
            topo,
            rank,
            reach,
        })
    }
}

impl Instance {
    fn new(problem: &Problem) -> Result<Instance, ExactError> {
        check_deterministic(problem)?;
        let n = problem.jobs().len();
        let m = problem.agents().len();
        let mut duration = vec![None; n * m];
        let mut agents_of = vec![Vec::new(); n];
        let mut fastest = vec![f64::INFINITY; n];
        for j in 0..n {
            for a in 0..m {
                let d =
                    deterministic_duration(problem, JobId::from_index(j), AgentId::from_index(a));
                if let Some(d) = d {
                    agents_of[j].push(a);
                    fastest[j] = fastest[j].min(d);
                }
                duration[j * m + a] = d;
            }
        }
        let PrecedenceGraph {
            preds,
            topo,
            rank,
            reach,
        } = PrecedenceGraph::of(problem)
            .ok_or_else(|| ExactError::Verification("precedence cycle".into()))?;
        let mut est = vec![0.0f64; n];
        for &j in &topo {
            for &(p, w) in &preds[j] {
                est[j] = est[j].max(precedence_release(est[p] + fastest[p], w));
            }
        }
        let mut tail = vec![0.0f64; n];
        for &j in topo.iter().rev() {
            for &(p, w) in &preds[j] {
                tail[p] = tail[p].max(w + fastest[j] + tail[j]);
            }
        }
        let mut due = vec![f64::INFINITY; n];
        let mut relative = Vec::new();
        for d in problem.deadlines() {
            match *d {
                Deadline::Absolute { job, by } => due[job.index()] = due[job.index()].min(by),
                Deadline::Relative { from, to, within } => {
                    relative.push((from.index(), to.index(), within))
                }
            }
        }
        Ok(Instance {
            n,
            m,
            duration,
            agents_of,
            fastest,
            preds,
            topo,
            rank,
            reach,
            due,
            relative,
            est,
            tail,
        })
    }

    #[inline]
    fn d(&self, j: usize, a: usize) -> Option<f64> {
        self.duration[j * self.m + a]
    }

    /// Whether every duration and wait is an integer (then so is every time).
    fn is_integral(&self) -> bool {
        let whole = |v: f64| v.is_finite() && v.fract() == 0.0;
        self.duration.iter().flatten().all(|&d| whole(d))
            && self.preds.iter().flatten().all(|&(_, w)| whole(w))
    }

    /// A constant lower bound of the makespan: the longest chain of fastest
    /// durations, and the fastest total work spread over the agents.
    fn lower_bound(&self) -> f64 {
        let chain = (0..self.n)
            .map(|j| self.est[j] + self.fastest[j] + self.tail[j])
            .fold(0.0, f64::max);
        let work: f64 = self.fastest.iter().sum();
        chain.max(work / self.m.max(1) as f64)
    }

    /// A makespan no semi-active schedule exceeds: its critical path visits each
    /// job and each precedence at most once.
    fn trivial_horizon(&self) -> f64 {
        let slowest: f64 = (0..self.n)
            .map(|j| {
                self.agents_of[j]
                    .iter()
                    .filter_map(|&a| self.d(j, a))
                    .fold(0.0, f64::max)
            })
            .sum();
        let waits: f64 = self.preds.iter().flatten().map(|&(_, w)| w).sum();
        slowest + waits
    }
}

/// Builds the schedule of `lists`, re-evaluates it and checks it against the
/// solver's claim: the makespan within `1e-6` (relative above 1) of `claimed`
/// (`exact`), or at most that (a time-limited MILP, whose free start times
/// semi-active timing can only improve), and every deadline met within `1e-6`.
fn verified(
    problem: &Problem,
    lists: Vec<Vec<JobId>>,
    claimed: f64,
    exact: bool,
) -> Result<ExactSolution, ExactError> {
    let schedule = Schedule::new(problem, lists)
        .map_err(|e| ExactError::Verification(format!("invalid schedule: {e}")))?;
    let timing = Plan::new(problem, &schedule).expected_timing();
    let tolerance = 1e-6 * claimed.abs().max(1.0);
    let off = timing.makespan - claimed;
    if off > tolerance || (exact && off < -tolerance) {
        return Err(ExactError::Verification(format!(
            "makespan {} re-evaluates to {}",
            claimed, timing.makespan
        )));
    }
    if let Some((i, slack)) = timing
        .deadline_slack
        .iter()
        .enumerate()
        .find(|(_, s)| **s < -1e-6)
    {
        return Err(ExactError::Verification(format!(
            "deadline {i} is missed by {}",
            -slack
        )));
    }
    Ok(ExactSolution {
        schedule,
        makespan: timing.makespan,
    })
}

fn to_lists(lists: &[Vec<usize>]) -> Vec<Vec<JobId>> {
    lists
        .iter()
        .map(|l| l.iter().map(|&j| JobId::from_index(j)).collect())
        .collect()
}

// ---------------------------------------------------------------------------
// Exhaustive enumeration
// ---------------------------------------------------------------------------

/// The optimum of a tiny deterministic problem by complete enumeration (see the
/// module documentation); `Ok(None)` when no schedule meets every deadline.
///
/// Refuses problems larger than `limits` ([`ExactError::TooLarge`]) and stops
/// with [`ExactError::NodeLimit`] after `limits.max_nodes` search nodes.
pub fn exhaustive(
    problem: &Problem,
    limits: ExhaustiveLimits,
) -> Result<Option<ExactSolution>, ExactError> {
    let (jobs, agents) = (problem.jobs().len(), problem.agents().len());
    if jobs > limits.max_jobs || agents > limits.max_agents {
        return Err(ExactError::TooLarge {
            jobs,
            agents,
            max_jobs: limits.max_jobs,
            max_agents: limits.max_agents,
        });
    }
    let inst = Instance::new(problem)?;
    let mut search = Enumeration {
        inst: &inst,
        placed: vec![false; jobs],
        waiting: inst.preds.iter().map(Vec::len).collect(),
        start: vec![0.0; jobs],
        finish: vec![0.0; jobs],
        free: vec![0.0; agents],
        lists: vec![Vec::new(); agents],
        unplaced_work: inst.fastest.iter().sum(),
        best: f64::INFINITY,
        best_lists: None,
        nodes: 0,
        max_nodes: limits.max_nodes,
    };
    search.descend(0, (f64::NEG_INFINITY, 0, 1.0), 0.0)?;
    match search.best_lists.take() {
        None => Ok(None),
        Some(lists) => verified(problem, to_lists(&lists), search.best, true).map(Some),
    }
}

struct Enumeration<'a> {
    inst: &'a Instance,
    placed: Vec<bool>,
    /// Unplaced precedence predecessors of each job.
    waiting: Vec<usize>,
    start: Vec<f64>,
    finish: Vec<f64>,
    /// When each agent's last placed job finishes.
    free: Vec<f64>,
    lists: Vec<Vec<usize>>,
    /// Sum of the fastest durations of the unplaced jobs.
    unplaced_work: f64,
    best: f64,
    best_lists: Option<Vec<Vec<usize>>>,
    nodes: u64,
    max_nodes: u64,
}

impl Enumeration<'_> {
    /// Whether a better schedule can still be found after placing `j` at `[s, f]`
    /// on agent `a` (already applied to the state), with makespan so far `span`.
    fn promising(&self, s: f64, span: f64) -> bool {
        let inst = self.inst;
        let cutoff = self.best - 1e-9 * self.best.abs().max(1.0);
        if span >= cutoff {
            return false;
        }
        // The remaining work, spread over the agents, from no earlier than `s`.
        let busy: f64 = self.free.iter().map(|&f| f.max(s)).sum();
        if (busy + self.unplaced_work) / inst.m as f64 >= cutoff {
            return false;
        }
        for k in 0..inst.n {
            if self.placed[k] {
                continue;
            }
            let mut head = s.max(inst.est[k]);
            for &(p, w) in &inst.preds[k] {
                if self.placed[p] {
                    head = head.max(precedence_release(self.finish[p], w));
                }
            }
            let finish = head + inst.fastest[k];
            if finish + inst.tail[k] >= cutoff || absolute_deadline_slack(inst.due[k], finish) < 0.0
            {
                return false;
            }
            for &(from, to, within) in &inst.relative {
                if to == k
                    && self.placed[from]
                    && relative_deadline_slack(within, self.start[from], finish) < 0.0
                {
                    return false;
                }
            }
        }
        true
    }

    /// Whether placing `j` at `[s, f]` keeps the deadlines that it completes.
    fn deadlines_hold(&self, j: usize, s: f64, f: f64) -> bool {
        let inst = self.inst;
        if absolute_deadline_slack(inst.due[j], f) < 0.0 {
            return false;
        }
        inst.relative.iter().all(|&(from, to, within)| {
            let (start_from, finish_to) = match (from == j, to == j) {
                (true, true) => (s, f),
                (true, false) if self.placed[to] => (s, self.finish[to]),
                (false, true) if self.placed[from] => (self.start[from], f),
                _ => return true,
            };
            relative_deadline_slack(within, start_from, finish_to) >= 0.0
        })
    }

    /// Extends the partial schedule; `last` is the previous placement's
    /// `(start, job, duration)` and `span` the makespan so far.
    fn descend(
        &mut self,
        depth: usize,
        last: (f64, usize, f64),
        span: f64,
    ) -> Result<(), ExactError> {
        let inst = self.inst;
        if depth == inst.n {
            if span < self.best {
                self.best = span;
                self.best_lists = Some(self.lists.clone());
            }
            return Ok(());
        }
        let mut children: Vec<(f64, usize, usize, f64)> = Vec::new();
        for j in 0..inst.n {
            if self.placed[j] || self.waiting[j] > 0 {
                continue;
            }
            let release = inst.preds[j]
                .iter()
                .map(|&(p, w)| precedence_release(self.finish[p], w))
                .fold(0.0, f64::max);
            for &a in &inst.agents_of[j] {
                let s = self.free[a].max(release);
                // Canonical order: non-decreasing starts, ties by job index
                // unless the previous job took no time (its dependants may tie).
                let canonical = s > last.0 || (s == last.0 && (j > last.1 || last.2 == 0.0));
                if !canonical {
                    continue;
                }
                let d = inst.d(j, a).unwrap_or(f64::INFINITY);
                let f = s + d;
                if self.deadlines_hold(j, s, f) {
                    children.push((f, j, a, s));
                }
            }
        }
        children.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
        for (f, j, a, s) in children {
            self.nodes += 1;
            if self.nodes > self.max_nodes {
                return Err(ExactError::NodeLimit {
                    nodes: self.max_nodes,
                });
            }
            // Apply.
            let previous_free = self.free[a];
            self.placed[j] = true;
            self.start[j] = s;
            self.finish[j] = f;
            self.free[a] = f;
            self.lists[a].push(j);
            self.unplaced_work -= inst.fastest[j];
            for k in 0..inst.n {
                if inst.preds[k].iter().any(|&(p, _)| p == j) {
                    self.waiting[k] -= 1;
                }
            }
            let span_now = span.max(f);
            if self.promising(s, span_now) {
                self.descend(depth + 1, (s, j, f - s), span_now)?;
            }
            // Undo.
            for k in 0..inst.n {
                if inst.preds[k].iter().any(|&(p, _)| p == j) {
                    self.waiting[k] += 1;
                }
            }
            self.unplaced_work += inst.fastest[j];
            self.lists[a].pop();
            self.free[a] = previous_free;
            self.placed[j] = false;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// MILP
// ---------------------------------------------------------------------------

/// Time limits at or above this many seconds are treated as none (microlp
/// converts the limit back to a `Duration`, which overflows near `Duration::MAX`).
const NO_TIME_LIMIT: f64 = 1e9;

/// The optimum of a deterministic problem by a MILP (formulation in the module
/// documentation), solved by microlp within `time_limit` in all (`Duration::MAX`
/// for none). Meant for up to about 20 jobs.
///
/// Measured on [`crate::benchmarks::hri_benchmark`] (2 robots, 2 humans), seeds
/// 0 to 4, release build, one core, 60 s limit:
///
/// | jobs | proven optimal | median | slowest |
/// | --- | --- | --- | --- |
/// | 9-13 | 25/25 | <= 0.05 s | 0.5 s |
/// | 14-17 | 20/20 | 0.15-0.6 s | 1.6 s |
/// | 18 | 4/5 | 2.7 s | limit (best 171, bound 154) |
/// | 19 | 5/5 | 3.0 s | 42 s |
/// | 20 | 4/5 | 11 s | limit (best 215, bound 213) |
///
/// [`exhaustive`], run beyond its limits, is faster up to about 14 jobs and
/// much slower from 16 on.
pub fn milp(problem: &Problem, time_limit: Duration) -> Result<MilpOutcome, ExactError> {
    let began = Instant::now();
    let total = time_limit.as_secs_f64();
    let remaining =
        || (total < NO_TIME_LIMIT).then(|| (total - began.elapsed().as_secs_f64()).max(0.0));
    let inst = Instance::new(problem)?;
    if inst.n == 0 {
        return verified(problem, vec![Vec::new(); inst.m], 0.0, true).map(MilpOutcome::Optimal);
    }
    // With integer durations and waits every semi-active time is an integer, and
    // so is the optimal makespan: bounds round up, C can be an integer variable,
    // and a gap below 1 proves an incumbent optimal.
    let integral_data = inst.is_integral();
    let mut lower = inst.lower_bound();
    if integral_data {
        lower = lower.ceil();
    }
    let proven = |best: &Option<Incumbent>, lower: f64| {
        best.as_ref()
            .is_some_and(|b| b.makespan <= lower + 1e-9 * lower.abs().max(1.0))
    };
    let out_of_time = |best: Option<Incumbent>, lower: f64| match best {
        Some(best) => MilpOutcome::Feasible {
            solution: best.into_solution(),
            lower_bound: lower,
        },
        None => MilpOutcome::Unknown { lower_bound: lower },
    };

    // Local search gets a tenth of the time (its descent usually ends far sooner).
    let polish_until = (total < NO_TIME_LIMIT).then(|| began + time_limit / 10);
    let polish = |inc: Incumbent| improve(problem, inc, polish_until);
    let mut best = Incumbent::of(problem, earliest_deadline_first(problem)).map(polish);
    if proven(&best, lower) {
        return Ok(MilpOutcome::Optimal(best.expect("proven").into_solution()));
    }
    let horizon = |best: &Option<Incumbent>| {
        best.as_ref()
            .map_or_else(|| inst.trivial_horizon(), |b| b.makespan)
    };

    // First the relaxation without the disjunctions: a lower bound, and an
    // assignment that often orders into an optimal schedule.
    let Some(window) = Window::new(&inst, horizon(&best)) else {
        return Ok(MilpOutcome::Infeasible);
    };
    let integral = integral_data && window.horizon < f64::from(i32::MAX);
    let relaxed = solve_model(
        &inst,
        &window,
        lower,
        integral,
        false,
        best.as_ref(),
        remaining(),
    )?;
    match relaxed {
        Solved::Infeasible => return Ok(MilpOutcome::Infeasible),
        Solved::OutOfTime => return Ok(out_of_time(best, lower)),
        Solved::Found {
            optimal,
            makespan,
            lists,
        } => {
            if optimal {
                let bound = if integral {
                    makespan.round()
                } else {
                    makespan - 1e-7 * makespan.abs().max(1.0)
                };
                lower = lower.max(bound);
            }
            let candidate = Schedule::new(problem, lists)
                .ok()
                .and_then(|s| Incumbent::of(problem, s))
                .map(polish);
            if let Some(candidate) = candidate
                && best
                    .as_ref()
                    .is_none_or(|b| candidate.makespan < b.makespan)
            {
                best = Some(candidate);
            }
        }
    }
    if proven(&best, lower) {
        return Ok(MilpOutcome::Optimal(best.expect("proven").into_solution()));
    }

    // Then the full model.
    let Some(window) = Window::new(&inst, horizon(&best)) else {
        return Ok(MilpOutcome::Infeasible);
    };
    match solve_model(
        &inst,
        &window,
        lower,
        integral,
        true,
        best.as_ref(),
        remaining(),
    )? {
        Solved::Infeasible => match best {
            None => Ok(MilpOutcome::Infeasible),
            Some(_) => Err(ExactError::Solver(
                "microlp reported infeasible although a schedule meets every deadline".into(),
            )),
        },
        Solved::OutOfTime => Ok(out_of_time(best, lower)),
        Solved::Found {
            optimal,
            makespan,
            lists,
        } => {
            let found = verified(problem, lists, makespan, optimal)?;
            if optimal {
                return Ok(MilpOutcome::Optimal(found));
            }
            let solution = match best {
                Some(best) if best.makespan < found.makespan => best.into_solution(),
                _ => found,
            };
            Ok(MilpOutcome::Feasible {
                solution,
                lower_bound: lower,
            })
        }
    }
}

/// A descent from `inc`: moves one job to any place in any skilled agent's
/// list and keeps the first move that leaves a valid schedule meeting every
/// deadline with a smaller makespan, or the same makespan and a smaller sum of
/// finishes (so that plateaus are crossed); until no move does or `until`.
fn improve(problem: &Problem, mut inc: Incumbent, until: Option<Instant>) -> Incumbent {
    let key = |i: &Incumbent| (i.makespan, i.finish.iter().sum::<f64>());
    let better =
        |a: (f64, f64), b: (f64, f64)| a.0 < b.0 - 1e-9 || (a.0 <= b.0 + 1e-9 && a.1 < b.1 - 1e-9);
    'descent: loop {
        for j in 0..problem.jobs().len() {
            let job = JobId::from_index(j);
            let (from, at) = (inc.schedule.agent_of(job), inc.schedule.position_of(job));
            let mut without = inc.schedule.lists().to_vec();
            without[from.index()].remove(at);
            for &agent in problem.skilled_agents(problem.job(job).task) {
                for place in 0..=without[agent.index()].len() {
                    if until.is_some_and(|t| Instant::now() >= t) {
                        return inc;
                    }
                    if agent == from && place == at {
                        continue;
                    }
                    let mut lists = without.clone();
                    lists[agent.index()].insert(place, job);
                    let candidate = Schedule::new(problem, lists)
                        .ok()
                        .and_then(|s| Incumbent::of(problem, s));
                    if let Some(candidate) = candidate
                        && better(key(&candidate), key(&inc))
                    {
                        inc = candidate;
                        continue 'descent;
                    }
                }
            }
        }
        return inc;
    }
}

/// A schedule that meets every deadline, with its times.
struct Incumbent {
    schedule: Schedule,
    start: Vec<f64>,
    finish: Vec<f64>,
    makespan: f64,
}

impl Incumbent {
    /// The schedule with its timing, if it meets every deadline.
    fn of(problem: &Problem, schedule: Schedule) -> Option<Incumbent> {
        let timing = Plan::new(problem, &schedule).expected_timing();
        timing
            .deadline_slack
            .iter()
            .all(|&s| s >= 0.0)
            .then_some(Incumbent {
                schedule,
                start: timing.start,
                finish: timing.finish,
                makespan: timing.makespan,
            })
    }

    fn into_solution(self) -> ExactSolution {
        ExactSolution {
            schedule: self.schedule,
            makespan: self.makespan,
        }
    }

    /// Whether `i` precedes `j` on a common agent.
    fn before_on_agent(&self, i: usize, j: usize) -> bool {
        let (ji, jj) = (JobId::from_index(i), JobId::from_index(j));
        self.schedule.agent_of(ji) == self.schedule.agent_of(jj)
            && self.schedule.position_of(ji) < self.schedule.position_of(jj)
    }
}

/// Each agent's jobs ordered by start time (then finish, then precedence rank).
fn orders(inst: &Instance, agent: &[usize], start: &[f64]) -> Vec<Vec<usize>> {
    let mut lists: Vec<Vec<usize>> = vec![Vec::new(); inst.m];
    let finish: Vec<f64> = (0..inst.n)
        .map(|j| start[j] + inst.d(j, agent[j]).unwrap_or(0.0))
        .collect();
    for j in 0..inst.n {
        lists[agent[j]].push(j);
    }
    for list in &mut lists {
        list.sort_by(|&i, &j| {
            start[i]
                .total_cmp(&start[j])
                .then(finish[i].total_cmp(&finish[j]))
                .then(inst.rank[i].cmp(&inst.rank[j]))
        });
    }
    lists
}

/// The start windows of the jobs in schedules of makespan at most `horizon`.
struct Window {
    horizon: f64,
    /// Earliest start.
    lb: Vec<f64>,
    /// Latest start (with the fastest duration).
    ub: Vec<f64>,
    /// Latest finish, from the horizon, the deadlines and the successors.
    latest_finish: Vec<f64>,
}

impl Window {
    /// `None` when some job's window is empty: no schedule meets the deadlines.
    fn new(inst: &Instance, horizon: f64) -> Option<Window> {
        let n = inst.n;
        let mut latest_finish: Vec<f64> = (0..n)
            .map(|j| inst.due[j].min(horizon - inst.tail[j]))
            .collect();
        for &j in inst.topo.iter().rev() {
            for &(p, w) in &inst.preds[j] {
                let bound = latest_finish[j] - inst.fastest[j] - w;
                latest_finish[p] = latest_finish[p].min(bound);
            }
        }
        let lb = inst.est.clone();
        let ub: Vec<f64> = (0..n).map(|j| latest_finish[j] - inst.fastest[j]).collect();
        if (0..n).any(|j| ub[j] < lb[j] - 1e-9) {
            return None;
        }
        let ub = (0..n).map(|j| ub[j].max(lb[j])).collect();
        Some(Window {
            horizon,
            lb,
            ub,
            latest_finish,
        })
    }
}

/// What one solve of the model gave.
enum Solved {
    Found {
        /// Proven optimal (or within a gap below 1 of an integral optimum).
        optimal: bool,
        makespan: f64,
        /// Each agent's jobs, in the order of their starts in the solution.
        lists: Vec<Vec<JobId>>,
    },
    Infeasible,
    OutOfTime,
}

/// The input that sets a job's start in a semi-active schedule.
enum Input {
    Zero,
    Precedence(usize, f64),
    Agent(usize),
}

/// Builds and solves the model of the module documentation: with `orders`, the
/// full MILP; without, its relaxation that drops the disjunctions and the
/// semi-active selectors (assignment, precedences, bounds and deadlines only).
fn solve_model(
    inst: &Instance,
    window: &Window,
    lower: f64,
    integral: bool,
    orders: bool,
    hint: Option<&Incumbent>,
    time_limit: Option<f64>,
) -> Result<Solved, ExactError> {
    let (n, m) = (inst.n, inst.m);
    let (lb, ub) = (&window.lb, &window.ub);
    let horizon = window.horizon.max(lower);
    let mut vars = ProblemVariables::new();
    let c = if integral {
        vars.add(variable().integer().min(lower).max(horizon))
    } else {
        vars.add(variable().min(lower).max(horizon))
    };
    let start: Vec<Variable> = (0..n)
        .map(|j| vars.add(variable().min(lb[j]).max(ub[j])))
        .collect();
    // x[j][k] for the k-th skilled agent of j; fixed to 0 where the job could
    // not finish in time on that agent even at its earliest start.
    let x: Vec<Vec<Variable>> = (0..n)
        .map(|j| {
            inst.agents_of[j]
                .iter()
                .map(|&a| {
                    let finish = lb[j] + inst.d(j, a).unwrap_or(0.0);
                    if finish > window.latest_finish[j] + 1e-9 {
                        vars.add(variable().binary().max(0.0))
                    } else {
                        vars.add(variable().binary())
                    }
                })
                .collect()
        })
        .collect();
    let x_of = |j: usize, a: usize| -> Option<Variable> {
        inst.agents_of[j]
            .iter()
            .position(|&b| b == a)
            .map(|k| x[j][k])
    };
    let dur = |j: usize| -> Expression {
        let mut e = Expression::with_capacity(inst.agents_of[j].len());
        for (k, &a) in inst.agents_of[j].iter().enumerate() {
            e.add_mul(inst.d(j, a).unwrap_or(0.0), x[j][k]);
        }
        e
    };
    let shared = |i: usize, j: usize| -> Vec<usize> {
        inst.agents_of[i]
            .iter()
            .copied()
            .filter(|a| inst.agents_of[j].contains(a))
            .collect()
    };
    // Order variables for the pairs that may share an agent and are not ordered.
    let mut pairs: Vec<(usize, usize, Variable)> = Vec::new();
    let mut pair_of = vec![None; n * n];
    let mut selectors: Vec<(usize, Input, Variable)> = Vec::new();
    if orders {
        for i in 0..n {
            for j in i + 1..n {
                if inst.reach[i * n + j] || inst.reach[j * n + i] || shared(i, j).is_empty() {
                    continue;
                }
                pair_of[i * n + j] = Some(pairs.len());
                pairs.push((i, j, vars.add(variable().binary())));
            }
        }
        // Binding-input selectors, for relative deadlines only.
        if !inst.relative.is_empty() {
            for j in 0..n {
                selectors.push((j, Input::Zero, vars.add(variable().binary())));
                for &(p, w) in &inst.preds[j] {
                    selectors.push((j, Input::Precedence(p, w), vars.add(variable().binary())));
                }
                for i in 0..n {
                    if i != j && !inst.reach[j * n + i] && !shared(i, j).is_empty() {
                        selectors.push((j, Input::Agent(i), vars.add(variable().binary())));
                    }
                }
            }
        }
    }

    // The incumbent as the solver's starting point.
    let mut initial: Vec<(Variable, f64)> = Vec::new();
    if let Some(inc) = hint {
        let flag = |b: bool| f64::from(u8::from(b));
        initial.push((c, inc.makespan));
        for j in 0..n {
            initial.push((start[j], inc.start[j]));
            let agent = inc.schedule.agent_of(JobId::from_index(j)).index();
            for (k, &a) in inst.agents_of[j].iter().enumerate() {
                initial.push((x[j][k], flag(a == agent)));
            }
        }
        for &(i, j, y) in &pairs {
            let first = inc.before_on_agent(i, j)
                || (!inc.before_on_agent(j, i) && inc.start[i] <= inc.start[j]);
            initial.push((y, flag(first)));
        }
        let mut chosen = vec![false; n];
        for &(j, ref input, z) in &selectors {
            let s = inc.start[j];
            let binding = !chosen[j]
                && match *input {
                    Input::Zero => s == 0.0,
                    Input::Precedence(p, w) => s == precedence_release(inc.finish[p], w),
                    Input::Agent(i) => inc.before_on_agent(i, j) && s == inc.finish[i],
                };
            chosen[j] |= binding;
            initial.push((z, flag(binding)));
        }
    }

    let mut model = vars.minimise(c).using(microlp);
    if let Some(seconds) = time_limit {
        model = model.with_time_limit(seconds);
    }
    if !initial.is_empty() {
        model = model.with_initial_solution(initial);
    }
    if integral && horizon > 0.0 {
        // Stops once incumbent - bound <= 0.999 incumbent / horizon < 1.
        let gap = (0.999 / horizon) as f32;
        model = model
            .with_mip_gap(gap)
            .map_err(|e| ExactError::Solver(e.to_string()))?;
    }
    for j in 0..n {
        let assigned: Expression = x[j].iter().copied().sum();
        model.add_constraint(assigned.eq(1.0));
        model.add_constraint((start[j] + dur(j) + inst.tail[j]).leq(c));
        if inst.due[j].is_finite() {
            model.add_constraint((start[j] + dur(j)).leq(inst.due[j]));
        }
        for &(p, w) in &inst.preds[j] {
            model.add_constraint((start[p] + dur(p) + w).leq(start[j]));
        }
    }
    for a in 0..m {
        let mut load = Expression::with_capacity(n);
        for j in 0..n {
            if let (Some(v), Some(d)) = (x_of(j, a), inst.d(j, a)) {
                load.add_mul(d, v);
            }
        }
        model.add_constraint(load.leq(c));
    }
    for &(from, to, within) in &inst.relative {
        model.add_constraint((start[to] + dur(to) - start[from]).leq(within));
    }
    for &(i, j, y) in &pairs {
        for a in shared(i, j) {
            let (Some(xi), Some(xj)) = (x_of(i, a), x_of(j, a)) else {
                continue;
            };
            let (di, dj) = (inst.d(i, a).unwrap_or(0.0), inst.d(j, a).unwrap_or(0.0));
            let m1 = (ub[i] + di - lb[j]).max(0.0);
            let m2 = (ub[j] + dj - lb[i]).max(0.0);
            // y = 1: i first on a; y = 0: j first.
            model.add_constraint((start[i] + di - m1 * (3.0 - y - xi - xj)).leq(start[j]));
            model.add_constraint((start[j] + dj - m2 * (2.0 + y - xi - xj)).leq(start[i]));
        }
    }
    let mut sums: Vec<Expression> = vec![Expression::with_capacity(n); n];
    for &(j, ref input, z) in &selectors {
        sums[j].add_mul(1.0, z);
        match *input {
            Input::Zero => {
                model.add_constraint((start[j] + ub[j] * z).leq(ub[j]));
            }
            Input::Precedence(p, w) => {
                let big = (ub[j] - lb[p] - inst.fastest[p] - w).max(0.0);
                model.add_constraint((start[j] - big * (1.0 - z)).leq(start[p] + dur(p) + w));
            }
            Input::Agent(i) => {
                let big = (ub[j] - lb[i] - inst.fastest[i]).max(0.0);
                model.add_constraint((start[j] - big * (1.0 - z)).leq(start[i] + dur(i)));
                // Only a job before j (a precedence ancestor always is)...
                let (lo, hi) = (i.min(j), i.max(j));
                if let Some(p) = pair_of[lo * n + hi] {
                    let y = pairs[p].2;
                    if i < j {
                        model.add_constraint(Expression::from(z).leq(y));
                    } else {
                        model.add_constraint((z + y).leq(1.0));
                    }
                }
                // ...on j's agent.
                for (k, &a) in inst.agents_of[j].iter().enumerate() {
                    let xj = x[j][k];
                    match x_of(i, a) {
                        Some(xi) => model.add_constraint((z + xj - xi).leq(1.0)),
                        None => model.add_constraint((z + xj).leq(1.0)),
                    };
                }
            }
        }
    }
    if !selectors.is_empty() {
        for sum in sums {
            model.add_constraint(sum.eq(1.0));
        }
    }

    let solved = catch_unwind(AssertUnwindSafe(move || model.solve()))
        .map_err(|_| ExactError::Solver("microlp panicked".into()))?;
    let solution = match solved {
        Ok(solution) => solution,
        Err(ResolutionError::Infeasible) => return Ok(Solved::Infeasible),
        Err(ResolutionError::Other(message)) if message.contains("Time limit") => {
            return Ok(Solved::OutOfTime);
        }
        Err(e) => return Err(ExactError::Solver(e.to_string())),
    };
    let optimal = match solution.status() {
        SolutionStatus::Optimal => true,
        SolutionStatus::GapLimit => integral,
        _ => false,
    };
    let agent: Vec<usize> = (0..n)
        .map(|j| {
            let k = (0..x[j].len())
                .max_by(|&p, &q| solution.value(x[j][p]).total_cmp(&solution.value(x[j][q])))
                .unwrap_or(0);
            inst.agents_of[j][k]
        })
        .collect();
    let start: Vec<f64> = start.iter().map(|&v| solution.value(v)).collect();
    Ok(Solved::Found {
        optimal,
        makespan: solution.value(c),
        lists: to_lists(&self::orders(inst, &agent, &start)),
    })
}
