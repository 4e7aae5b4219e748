//! A constraint-programming engine: exact makespan optima of a deterministic
//! surrogate of a problem, and large-neighbourhood repair of a schedule.
//!
//! The engine is pumpkin (lazy clause generation, pure Rust). It solves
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
//! better schedules. A warm start that misses a deadline is none; the solver
//! then tries its agents and start times first (pumpkin's warm-start brancher
//! ahead of the default search, until the first solution), so that a rescue
//! searches near the schedule it repairs (measured on HybridNet instances in
//! `BENCHMARKS.md`, "HybridNet large test set"). Its lower
//! bound, when time runs out, is the larger of the static bound (longest
//! chain, work spread over the agents) and the bound propagated at the root.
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
//!
//! [`Plan::expected_timing`]: crate::timing::Plan::expected_timing
//! [`earliest_deadline_first`]: crate::search::greedy::earliest_deadline_first

use std::time::Duration;

use crate::ids::JobId;
use crate::model::Problem;
use crate::schedule::Schedule;
use crate::search::exact::ExactOutcome;

// The engine by concern: the surrogate in CP units, what a model holds fixed,
// the model itself, the optimisation loop behind `solve`, and repair with its
// neighbourhoods. The types every part shares are defined here.
mod frame;
mod model;
mod repair;
mod solve;
mod surrogate;
#[cfg(test)]
mod tests;

pub use repair::{neighbourhood, repair, rescue};
pub use solve::{CpStats, solve, solve_with_stats};
pub use surrogate::{MAX_UNIT_HORIZON, SCALED_HORIZON};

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

/// Checks that `schedule` has the problem's agents and jobs (a schedule built
/// for another problem would index out of range).
pub(super) fn check_schedule(problem: &Problem, schedule: &Schedule) -> Result<(), CpError> {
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
