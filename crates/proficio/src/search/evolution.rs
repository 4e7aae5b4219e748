//! Evolutionary search over assignments and orders, the paper's
//! population-based optimisation.
//!
//! The search is split as in argmin: a [`SearchProblem`] holds the facts (the
//! problem, the objective, the pinned jobs), an [`Evolution`] holds only its
//! parameters and implements [`SearchMethod`], the iteration [`State`] is
//! passed in and out, and [`run`] owns the loop: termination (generations,
//! time), progress observers, and the final answer. Another method can be
//! added beside `Evolution` by implementing [`SearchMethod`].
//!
//! Each generation draws `offspring` children from tournament-selected
//! parents, each with one to three mutations:
//! - move a job to another skilled agent, at a position its precedences allow;
//! - swap the agents of two jobs, when each is skilled for the other's agent;
//! - move a job within its agent's order;
//! - swap two jobs within an agent's order.
//!
//! A child whose orders contradict the precedences is redrawn. Children are
//! scored in parallel (rayon), each with the Gaussian bound; parents and
//! children are merged and the best `population` kept (non-robust ones rank
//! last, by how far they miss). Random numbers come from a ChaCha8 stream per
//! generation, drawn before the parallel scoring, so a seed and a generation
//! limit give the same schedule whatever the number of threads.
//!
//! Each generation also tries moves of the population's best schedule's
//! critical jobs to every position their precedences allow.
//!
//! After 25 generations in which the population's best did not improve, the
//! search restarts as an iterated local search does (Lourenço, Martin and
//! Stützle, "Iterated local search", Handbook of Metaheuristics, 2003): the
//! population is replaced by copies of the best schedule found so far (the
//! elite), each kicked by 2 to 15 random moves, and evolves from there. The
//! elite is kept aside, so a restart never loses it, and the search returns
//! it. A population converges on one local optimum of the move neighbourhood
//! within a second or two, and on noisy 40-job benchmark problems the local
//! optima of different seeds differed by up to 4% of the 95% makespan:
//! children of that population (even heavily mutated ones) lose to its
//! converged members and never enter it, whereas a whole population of
//! kicked copies gets the generations to descend into a neighbouring basin.
//!
//! The CP engine works inside the search in two ways ([`Repair`]). The
//! repair re-optimises a dozen jobs of the population's best every few
//! generations, and backs off (twice as far apart each time, up to
//! `REPAIR_BACKOFF` times) while it finds nothing better. The rescue is
//! aimed at the deadline the population's best misses most, and runs only
//! until some schedule meets every deadline: after a restart from a robust
//! elite, selection alone puts the kicked copies that meet them first.
//!
//! Jobs that are pinned keep their agent and their place at the head of its
//! list: mutations neither move them nor put a job before them.

use rustc_hash::FxHashMap;
use std::cell::RefCell;
use std::collections::HashMap;
use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::ids::{AgentId, JobId};
use crate::model::Problem;
use crate::schedule::Schedule;
use crate::search::cp::{self, CpConfig, Surrogate};
use crate::search::objective::{
    MakespanMode, Objective, Score, Scorer, Threshold, diversity_of_lists,
};
use crate::search::screen::NominalScreen;

/// The facts a search works on.
#[derive(Clone, Debug)]
pub struct SearchProblem<'a> {
    /// The problem.
    pub problem: &'a Problem,
    /// What to minimise.
    pub objective: Objective,
    /// Jobs that keep their agent and their place at the head of its list.
    pub pinned: Vec<JobId>,
}

/// One schedule of the population with its score.
#[derive(Clone, Debug)]
pub struct Candidate {
    /// The schedule.
    pub schedule: Schedule,
    /// Its score.
    pub score: Score,
    /// A critical chain under nominal durations, last job first: the jobs
    /// whose moves can shorten the makespan (mutations favour them).
    pub critical: Vec<JobId>,
}

/// A critical chain of a plan for slot-indexed `start` and `finish` times:
/// from the job that finishes last, repeatedly the input that released it
/// (the one whose finish plus wait equals its start), back to a job that
/// started at time 0.
fn critical_chain(plan: &crate::timing::Plan, start: &[f64], finish: &[f64]) -> Vec<JobId> {
    let n = plan.len();
    let Some(last) = (0..n).max_by(|&a, &b| finish[a].total_cmp(&finish[b])) else {
        return Vec::new();
    };
    chain_into(plan, start, finish, last)
}

/// Jobs a critical chain has room for before it grows.
const CHAIN_CAPACITY: usize = 32;

/// The chain of jobs that releases slot `s` (itself first): repeatedly the
/// input whose finish plus wait equals the start, back to a job that
/// started with nothing holding it.
fn chain_into(
    plan: &crate::timing::Plan,
    start: &[f64],
    finish: &[f64],
    mut s: usize,
) -> Vec<JobId> {
    // Room for a typical chain at once: grown from one job, every bounded
    // child's chain was reallocated three or four times (a sixth of a
    // search's allocations at 50 jobs x 3 agents).
    let mut chain = Vec::with_capacity(CHAIN_CAPACITY.min(plan.len()));
    chain.push(plan.job(s));
    loop {
        let (inputs, waits) = plan.inputs(s);
        let tolerance = 1e-9 * (1.0 + start[s].abs());
        let Some(next) = inputs
            .iter()
            .zip(waits)
            .find(|&(&p, &w)| (finish[p as usize] + w - start[s]).abs() <= tolerance)
            .map(|(&p, _)| p as usize)
        else {
            break;
        };
        s = next;
        chain.push(plan.job(s));
    }
    chain
}

/// The iteration state.
#[derive(Clone, Debug)]
pub struct State {
    /// The population, best first.
    pub population: Vec<Candidate>,
    /// Generations done.
    pub generation: usize,
    /// Schedules scored so far.
    pub evaluations: u64,
    /// Of those, the ones the Gaussian bound was run on (the others were
    /// screened out by their nominal makespan).
    pub bounded: u64,
    /// Mutated children rejected because their orders contradicted the precedences.
    pub rejected: u64,
    /// Generations since the best score last improved.
    pub stalled: usize,
    /// Of the schedules scored, the ones whose score was remembered from an
    /// earlier generation (the search keeps the scores it ran through the
    /// bound, by the lists) instead of run through the bound again.
    pub remembered: u64,
    /// The best candidate found so far, which a restart keeps aside while the
    /// population moves on (see the module documentation).
    pub elite: Candidate,
    /// Restarts so far.
    pub restarts: u64,
    /// Generations from one repair to the next: [`Repair::every`], doubled
    /// after each repair that finds nothing better, up to
    /// `REPAIR_BACKOFF` times it, and back to it after one that does.
    pub repair_interval: usize,
    /// The generation of the next repair.
    pub next_repair: usize,
    memo: ScoreMemo,
    spare: Spare,
}

/// The scores this search has run through the bound, by the children's
/// lists. A converged population breeds the same children again and again
/// (on generated problems of 50 jobs x 3 agents, 44% to 68% of the children
/// that passed the screen had been scored in an earlier generation), and a
/// score is a function of the lists alone, so a remembered one is the score
/// the bound would give again, to the bit: the search's schedules do not
/// depend on what is remembered, or on when it is forgotten.
#[derive(Clone)]
struct ScoreMemo {
    /// Fx-hashed: SipHash of the lists was 4% of a search's time (50 jobs x
    /// 3 agents, one thread), and the keys are the search's own schedules,
    /// not input an adversary could choose.
    entries: FxHashMap<Vec<Vec<JobId>>, (Score, Vec<JobId>)>,
    /// The most jobs held over all entries (every schedule of a search has
    /// them all) before it starts afresh ([`MEMO_JOBS`]).
    capacity: usize,
}

impl Default for ScoreMemo {
    fn default() -> Self {
        ScoreMemo {
            entries: FxHashMap::default(),
            capacity: MEMO_JOBS,
        }
    }
}

/// The most jobs a [`ScoreMemo`] holds over all its entries before it starts
/// afresh (about 20,000 schedules of 50 jobs, some ten megabytes; a hundred
/// of 10,000 jobs).
const MEMO_JOBS: usize = 1 << 20;

impl ScoreMemo {
    fn get(&self, lists: &[Vec<JobId>]) -> Option<&(Score, Vec<JobId>)> {
        self.entries.get(lists)
    }

    fn remember(&mut self, candidate: &Candidate) {
        let lists = candidate.schedule.lists();
        let jobs = lists.iter().map(Vec::len).sum::<usize>().max(1);
        if !self.entries.contains_key(lists) && (self.entries.len() + 1) * jobs > self.capacity {
            self.entries.clear();
        }
        self.entries.insert(
            lists.to_vec(),
            (candidate.score, candidate.critical.clone()),
        );
    }
}

impl std::fmt::Debug for ScoreMemo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ScoreMemo({} schedules)", self.entries.len())
    }
}

impl State {
    /// The best candidate found so far (the elite).
    pub fn best(&self) -> &Candidate {
        &self.elite
    }

    /// The best candidate of the current population: the schedule the
    /// generation's local moves and repairs start from.
    pub fn leader(&self) -> &Candidate {
        &self.population[0]
    }
}

/// A search method: an initial state, then one generation at a time.
pub trait SearchMethod {
    /// The initial state from a start schedule.
    fn init(&mut self, problem: &SearchProblem<'_>, start: Schedule, seed: u64) -> State;
    /// One generation.
    fn next_generation(&mut self, problem: &SearchProblem<'_>, state: &mut State, seed: u64);
    /// The moment past which no more schedules should be scored ([`run`]
    /// sets it from the time limit); a method that ignores it overshoots the
    /// limit by up to a generation.
    fn set_deadline(&mut self, _deadline: Option<Instant>) {}
}

/// The evolutionary method's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evolution {
    /// Candidates kept from one generation to the next.
    pub population: usize,
    /// Children drawn per generation.
    pub offspring: usize,
    /// Candidates compared per tournament.
    pub tournament: usize,
    /// No schedule but the start is scored past this moment: on large
    /// problems one generation's scores take longer than a short time limit
    /// (a bound pass on 200,000 jobs takes about 0.4 s), so the limit is
    /// checked before each score, not only between generations. Set by
    /// [`run`]; without a time limit it is `None` and nothing is skipped.
    pub deadline: Option<Instant>,
    /// Large-neighbourhood repair of the best schedule by the CP engine
    /// (`None`: mutations only).
    pub repair: Option<Repair>,
    /// While no schedule found so far (the elite) meets every deadline, a
    /// repair of the population's best aimed at the one it misses most
    /// ([`rescue_neighbourhood`] and [`rescue_window`] in turn); `None`: none.
    pub rescue: Option<Repair>,
}

/// Large-neighbourhood search inside the evolution: every `every`
/// generations, the CP engine frees `size` jobs of the best schedule (a
/// window of its start times, or one or two agents' lists:
/// [`cp::neighbourhood`]), keeps every other job's agent and order, and
/// re-optimises the freed part exactly on a deterministic surrogate
/// ([`cp::repair`]). The repaired schedule joins the generation's children
/// and is judged by the bound like them, so a surrogate's gain that the
/// bound does not confirm is simply not kept. Mutations move one to three
/// jobs at a time; the repair rearranges a dozen at once, which is what
/// leaves the local optima where the mutations stall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Repair {
    /// Generations between repairs (0 or 1: every generation) while they
    /// find better schedules; the search backs off from repairs that do not
    /// ([`State::repair_interval`]).
    pub every: usize,

    /// Jobs freed per repair.
    pub size: usize,
    /// The solver's step limit per repair ([`CpConfig::step_limit`]), which
    /// keeps a search bounded by generations reproducible.
    pub steps: u64,
    /// Wall-clock limit per repair, seconds.
    pub seconds: f64,
    /// The surrogate the freed part is optimised on.
    pub surrogate: Surrogate,
}

impl Repair {
    /// [`Repair::every`] as a number of generations (0 counts as 1).
    fn interval(&self) -> usize {
        self.every.max(1)
    }
}

impl Default for Evolution {
    fn default() -> Self {
        Evolution {
            population: 24,
            offspring: 48,
            tournament: 3,
            deadline: None,
            repair: None,
            rescue: None,
        }
    }
}

/// When to stop.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Limits {
    /// Stop after this many generations.
    pub generations: Option<usize>,
    /// Stop once this much time has passed (checked between generations).
    pub time: Option<Duration>,
}

/// Why the search stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// The generation limit was reached.
    Generations,
    /// The time limit was reached.
    Time,
}

/// What an observer sees after each generation.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Generations done.
    pub generation: usize,
    /// Time since the start.
    pub elapsed: Duration,
    /// The best score so far.
    pub best: Score,
    /// Schedules scored so far.
    pub evaluations: u64,
}

/// The result of a search.
#[derive(Clone, Debug)]
pub struct SearchResult {
    /// The best schedule found and its score.
    pub best: Candidate,
    /// Generations done.
    pub generations: usize,
    /// Schedules scored.
    pub evaluations: u64,
    /// Of those, the ones the Gaussian bound was run on.
    pub bounded: u64,
    /// Of those, the ones whose score was remembered from an earlier
    /// generation instead of run through the bound again.
    pub remembered: u64,
    /// Restarts from kicked copies of the elite (see the module documentation).
    pub restarts: u64,
    /// Time taken.
    pub elapsed: Duration,
    /// Why it stopped.
    pub stop: Stop,
    /// The best score after each generation, with the time it was reached.
    pub history: Vec<(Duration, Score)>,
}

/// Runs a search method from `start` until a limit, reporting progress to `observe`.
///
/// With no limit at all, 100 generations are run.
pub fn run(
    method: &mut dyn SearchMethod,
    problem: &SearchProblem<'_>,
    start: Schedule,
    seed: u64,
    limits: Limits,
    observe: &mut dyn FnMut(&Progress),
) -> SearchResult {
    let clock = Instant::now();
    let generations = match (limits.generations, limits.time) {
        (None, None) => Some(100),
        (g, _) => g,
    };
    method.set_deadline(limits.time.map(|t| clock + t));
    let mut state = method.init(problem, start, seed);
    let mut history = vec![(clock.elapsed(), state.best().score)];
    let stop = loop {
        if generations.is_some_and(|g| state.generation >= g) {
            break Stop::Generations;
        }
        if limits.time.is_some_and(|t| clock.elapsed() >= t) {
            break Stop::Time;
        }
        method.next_generation(problem, &mut state, seed);
        let best = state.best().score;
        history.push((clock.elapsed(), best));
        observe(&Progress {
            generation: state.generation,
            elapsed: clock.elapsed(),
            best,
            evaluations: state.evaluations,
        });
    };
    SearchResult {
        best: state.best().clone(),
        generations: state.generation,
        evaluations: state.evaluations,
        bounded: state.bounded,
        remembered: state.remembered,
        restarts: state.restarts,
        elapsed: clock.elapsed(),
        stop,
        history,
    }
}

/// Static facts the mutations need: who may do what, what is pinned, and the
/// precedence ancestry (for small enough problems) to aim insertions.
struct Moves<'a> {
    problem: &'a Problem,
    pinned: Vec<bool>,
    /// `ancestors[j]` as a bit set over jobs, when the problem is small enough.
    ancestors: Option<Vec<Vec<u64>>>,
}

/// Generations without improvement of the population's best before a
/// restart. On the ten noisy 40-job problems (three seeds each, 5 s, kicks of
/// 2 to 15 moves) the search's 95% makespans came out at 0.9963, 0.9933,
/// 0.9895 and 0.9917 of the old restart's after 100, 50, 25 and 10.
const STALL_GENERATIONS: usize = 25;

/// Random moves of the elite per kicked copy at a restart: the `k`-th copy
/// gets `KICK_MOVES.0 + k % KICK_MOVES.1` of them, so the new population
/// holds near and far neighbours of the elite alike. On ten noisy 40-job
/// problems (three seeds each, 5 s, restarts after 100 stalled generations)
/// the search's 95% makespans came out at 0.9951 of the restart before
/// (fresh and heavily mutated children offered to the converged population)
/// with kicks of 2 to 9 moves, and 0.9938 with 2 to 15.
const KICK_MOVES: (usize, usize) = (2, 14);

/// How far the search backs off from repairs that find nothing: at most
/// this many times [`Repair::every`] generations between two. A repair costs
/// as much as 15 to 60 generations of mutations on 40 jobs, and once the
/// restarts explore the local optima it rarely improves on their best:
/// repairing every 20 generations took three quarters of a 10 s search on
/// the HybridNet instances, and its makespans were 0.5% longer than the same
/// search's without any repair (BENCHMARKS.md, "Repairs that back off").
const REPAIR_BACKOFF: usize = 64;

/// Problems up to this many jobs get an ancestry table (n^2 bits).
const ANCESTRY_LIMIT: usize = 4096;

impl<'a> Moves<'a> {
    fn new(problem: &'a Problem, pinned: &[JobId]) -> Moves<'a> {
        let n = problem.jobs().len();
        let mut is_pinned = vec![false; n];
        for &j in pinned {
            is_pinned[j.index()] = true;
        }
        let ancestors = (n <= ANCESTRY_LIMIT).then(|| {
            let words = n.div_ceil(64);
            // Kahn order of the precedences, then ancestors as unions.
            let mut indegree = vec![0usize; n];
            let mut successors = vec![Vec::new(); n];
            for p in problem.precedences() {
                indegree[p.after.index()] += 1;
                successors[p.before.index()].push(p.after.index());
            }
            let mut ready: Vec<usize> = (0..n).filter(|&j| indegree[j] == 0).collect();
            let mut sets = vec![vec![0u64; words]; n];
            while let Some(j) = ready.pop() {
                for &s in &successors[j] {
                    let (from, to) = if j < s {
                        let (a, b) = sets.split_at_mut(s);
                        (&a[j], &mut b[0])
                    } else {
                        let (a, b) = sets.split_at_mut(j);
                        (&b[0], &mut a[s])
                    };
                    for (t, f) in to.iter_mut().zip(from) {
                        *t |= f;
                    }
                    to[j / 64] |= 1 << (j % 64);
                    indegree[s] -= 1;
                    if indegree[s] == 0 {
                        ready.push(s);
                    }
                }
            }
            sets
        });
        Moves {
            problem,
            pinned: is_pinned,
            ancestors,
        }
    }

    fn is_ancestor(&self, a: JobId, of: JobId) -> bool {
        self.ancestors
            .as_ref()
            .is_some_and(|sets| sets[of.index()][a.index() / 64] >> (a.index() % 64) & 1 == 1)
    }

    /// Whether `job` at `position` of `list` (the entry there being replaced)
    /// keeps its precedence ancestors before it and its descendants after it
    /// within that list (true when the ancestry is not known).
    fn fits(&self, list: &[JobId], position: usize, job: JobId) -> bool {
        list.iter().enumerate().all(|(i, &other)| {
            i == position
                || (i < position && !self.is_ancestor(job, other))
                || (i > position && !self.is_ancestor(other, job))
        })
    }

    fn pinned_prefix(&self, list: &[JobId]) -> usize {
        list.iter().take_while(|j| self.pinned[j.index()]).count()
    }

    /// A random insertion position for `job` in `list` (see [`Moves::window`]).
    fn insertion(&self, list: &[JobId], job: JobId, rng: &mut ChaCha8Rng) -> usize {
        let (lo, hi) = self.window(list, job);
        rng.random_range(lo..=hi)
    }

    /// The positions where `job` may be inserted in `list`: after the pinned
    /// prefix, after its last precedence ancestor and before its first
    /// descendant in that list (when the ancestry is known).
    fn window(&self, list: &[JobId], job: JobId) -> (usize, usize) {
        let mut lo = self.pinned_prefix(list);
        let mut hi = list.len();
        if self.ancestors.is_some() {
            for (i, &other) in list.iter().enumerate() {
                if self.is_ancestor(other, job) {
                    lo = lo.max(i + 1);
                }
            }
            for (i, &other) in list.iter().enumerate().rev() {
                if self.is_ancestor(job, other) && i >= lo {
                    hi = hi.min(i);
                }
            }
        }
        if hi < lo {
            hi = lo;
        }
        (lo, hi)
    }

    /// [`Moves::window`] of `job` in `list` with the entry at `at` (`job`
    /// itself) taken out, without building that list.
    fn window_without(&self, list: &[JobId], at: usize, job: JobId) -> (usize, usize) {
        // Pinned jobs form each list's head and `job` is not pinned, so taking
        // it out leaves the pinned prefix as it is.
        let mut lo = self.pinned_prefix(list);
        let mut hi = list.len() - 1;
        if self.ancestors.is_some() {
            let shifted = |i: usize| if i > at { i - 1 } else { i };
            for (i, &other) in list.iter().enumerate() {
                if i != at && self.is_ancestor(other, job) {
                    lo = lo.max(shifted(i) + 1);
                }
            }
            for (i, &other) in list.iter().enumerate().rev() {
                if i != at && self.is_ancestor(job, other) && shifted(i) >= lo {
                    hi = hi.min(shifted(i));
                }
            }
        }
        if hi < lo {
            hi = lo;
        }
        (lo, hi)
    }

    /// A random movable job and where it is.
    fn pick(&self, lists: &[Vec<JobId>], rng: &mut ChaCha8Rng) -> Option<(usize, usize)> {
        let movable: usize = lists.iter().map(|l| l.len() - self.pinned_prefix(l)).sum();
        if movable == 0 {
            return None;
        }
        let mut k = rng.random_range(0..movable);
        for (a, list) in lists.iter().enumerate() {
            let prefix = self.pinned_prefix(list);
            let here = list.len() - prefix;
            if k < here {
                return Some((a, prefix + k));
            }
            k -= here;
        }
        None
    }

    /// A job of the critical chain that may move, and where it is.
    fn pick_critical(
        &self,
        lists: &[Vec<JobId>],
        critical: &[JobId],
        rng: &mut ChaCha8Rng,
    ) -> Option<(usize, usize)> {
        if critical.is_empty() {
            return None;
        }
        let job = critical[rng.random_range(0..critical.len())];
        if self.pinned[job.index()] {
            return None;
        }
        lists
            .iter()
            .enumerate()
            .find_map(|(a, list)| list.iter().position(|&j| j == job).map(|i| (a, i)))
    }

    /// Applies one random mutation; false when none applied. Half the time
    /// the job is drawn from the parent's critical chain.
    fn mutate(&self, lists: &mut [Vec<JobId>], critical: &[JobId], rng: &mut ChaCha8Rng) -> bool {
        let picked = if rng.random_bool(0.5) {
            self.pick_critical(lists, critical, rng)
        } else {
            None
        };
        let Some((a, i)) = picked.or_else(|| self.pick(lists, rng)) else {
            return false;
        };
        let job = lists[a][i];
        let task = self.problem.job(job).task;
        match rng.random_range(0..4u32) {
            0 => {
                // Move to another skilled agent.
                let skilled = self.problem.skilled_agents(task);
                if skilled.len() < 2 {
                    return false;
                }
                let mut b = skilled[rng.random_range(0..skilled.len())];
                if b.index() == a {
                    b = skilled
                        [(skilled.iter().position(|&x| x == b).unwrap_or(0) + 1) % skilled.len()];
                }
                lists[a].remove(i);
                let at = self.insertion(&lists[b.index()], job, rng);
                lists[b.index()].insert(at, job);
                true
            }
            1 => {
                // Swap agents with another movable job.
                let Some((b, k)) = self.pick(lists, rng) else {
                    return false;
                };
                let other = lists[b][k];
                if b == a
                    || self.problem.skill(AgentId::from_index(b), task).is_none()
                    || self
                        .problem
                        .skill(AgentId::from_index(a), self.problem.job(other).task)
                        .is_none()
                {
                    return false;
                }
                if !self.fits(&lists[b], k, job) || !self.fits(&lists[a], i, other) {
                    return false;
                }
                lists[a][i] = other;
                lists[b][k] = job;
                true
            }
            2 => {
                // Move within the agent's order.
                if lists[a].len() < 2 {
                    return false;
                }
                lists[a].remove(i);
                let at = self.insertion(&lists[a], job, rng);
                lists[a].insert(at, job);
                true
            }
            _ => {
                // Swap two jobs of the same agent.
                let prefix = self.pinned_prefix(&lists[a]);
                let len = lists[a].len();
                if len - prefix < 2 {
                    return false;
                }
                let k = rng.random_range(prefix..len);
                if k == i {
                    return false;
                }
                lists[a].swap(i, k);
                let (x, y) = (lists[a][k], lists[a][i]);
                if !self.fits(&lists[a], k, x) || !self.fits(&lists[a], i, y) {
                    lists[a].swap(i, k);
                    return false;
                }
                true
            }
        }
    }
}

/// A child's lists, mutated from a parent's lists (not yet validated);
/// `critical` is the parent's critical chain, which mutations favour.
fn child_lists(
    moves: &Moves<'_>,
    parent: &[Vec<JobId>],
    critical: &[JobId],
    spare: &mut Spare,
    rng: &mut ChaCha8Rng,
) -> Option<Vec<Vec<JobId>>> {
    for _ in 0..4 {
        let mut lists = spare.copy_with_room(parent, 3);
        let count = rng.random_range(1..=3usize);
        let mut changed = false;
        for _ in 0..count {
            changed |= moves.mutate(&mut lists, critical, rng);
        }
        if changed {
            return Some(lists);
        }
        spare.give(lists);
    }
    None
}

/// The lists of children that were screened out or refused, kept for the
/// next children to be built in. Four in five children of a search end at
/// the screen, and each had cost an allocation per agent and one for the
/// vector of lists, all freed at once: the allocator was 7.7% of a noisy
/// 40-job search's instructions (callgrind, one thread), and 5.0% with
/// these buffers kept. Only buffers are kept, each cleared before it is
/// filled, so no schedule depends on them.
#[derive(Clone, Default)]
struct Spare(Vec<Vec<Vec<JobId>>>);

impl std::fmt::Debug for Spare {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Spare({} children's lists)", self.0.len())
    }
}

/// The most children's lists a [`Spare`] keeps: a generation's children
/// (48 mutated, 48 critical moves by default) and some.
const SPARE_LISTS: usize = 128;

impl Spare {
    /// A copy of `lists` in which each list has room for `room` more jobs,
    /// in kept buffers when there are some: a child's moves insert into the
    /// copies, and a copy of exactly its length was reallocated at the first
    /// insertion (realloc was 3% of a search's instructions at 50 jobs x 3
    /// agents).
    fn copy_with_room(&mut self, lists: &[Vec<JobId>], room: usize) -> Vec<Vec<JobId>> {
        let mut copy = self.0.pop().unwrap_or_default();
        copy.resize_with(lists.len(), Vec::new);
        for (copy, list) in copy.iter_mut().zip(lists) {
            copy.clear();
            copy.reserve(list.len() + room);
            copy.extend_from_slice(list);
        }
        copy
    }

    /// Keeps `lists` for later copies, up to [`SPARE_LISTS`] of them.
    fn give(&mut self, lists: Vec<Vec<JobId>>) {
        if self.0.len() < SPARE_LISTS {
            self.0.push(lists);
        }
    }
}

/// Every move of a critical job of `best` to any position its precedences
/// allow on any skilled agent (its own included): a local search around the
/// best schedule. At most `cap` are returned, drawn at random beyond that.
fn critical_neighbours(
    moves: &Moves<'_>,
    best: &Candidate,
    cap: usize,
    spare: &mut Spare,
    rng: &mut ChaCha8Rng,
) -> Vec<Vec<Vec<JobId>>> {
    let lists = best.schedule.lists();
    // The neighbourhood (every critical job to every place it may go) is kept
    // as runs of positions, one per job and agent, and only the `cap` moves
    // drawn are built as schedules. Built whole, a copy of every list per
    // move, it took gigabytes at 2,000 jobs, and a chain of 200,000 jobs has
    // about 10^10 moves: memory stays linear in the problem.
    struct Run {
        job: JobId,
        from: usize,
        at: usize,
        to: usize,
        lo: usize,
        /// Positions in the run, `at` left out when moving within one list.
        len: usize,
        /// Whether `at` falls in the run and is left out.
        skips: bool,
    }
    let mut runs: Vec<Run> = Vec::new();
    let mut total = 0usize;
    for &job in &best.critical {
        if moves.pinned[job.index()] {
            continue;
        }
        let from = best.schedule.agent_of(job).index();
        let at = best.schedule.position_of(job);
        let task = moves.problem.job(job).task;
        for &agent in moves.problem.skilled_agents(task) {
            let to = agent.index();
            let (lo, hi) = if to == from {
                moves.window_without(&lists[from], at, job)
            } else {
                moves.window(&lists[to], job)
            };
            let skips = to == from && (lo..=hi).contains(&at);
            let len = hi - lo + 1 - usize::from(skips);
            if len > 0 {
                total += len;
                runs.push(Run {
                    job,
                    from,
                    at,
                    to,
                    lo,
                    len,
                    skips,
                });
            }
        }
    }
    // The moves drawn, as indices into the neighbourhood in the order above:
    // all of them when they are few, else a partial Fisher-Yates shuffle of
    // the indices, kept sparse (only the entries it swapped are stored).
    let picked: Vec<usize> = if total <= cap {
        (0..total).collect()
    } else {
        let mut swapped: HashMap<usize, usize> = HashMap::new();
        for i in 0..cap {
            let j = rng.random_range(i..total);
            let at_i = *swapped.get(&i).unwrap_or(&i);
            let at_j = *swapped.get(&j).unwrap_or(&j);
            swapped.insert(i, at_j);
            swapped.insert(j, at_i);
        }
        (0..cap).map(|i| *swapped.get(&i).unwrap_or(&i)).collect()
    };
    let mut starts = Vec::with_capacity(runs.len());
    let mut sum = 0usize;
    for run in &runs {
        starts.push(sum);
        sum += run.len;
    }
    picked
        .into_iter()
        .map(|index| {
            let r = starts.partition_point(|&s| s <= index) - 1;
            let run = &runs[r];
            let mut position = run.lo + (index - starts[r]);
            if run.skips && position >= run.at {
                position += 1;
            }
            let mut next = spare.copy_with_room(lists, 1);
            next[run.from].remove(run.at);
            next[run.to].insert(position, run.job);
            next
        })
        .collect()
}

fn tournament(population: &[Candidate], size: usize, rng: &mut ChaCha8Rng) -> usize {
    let mut best = rng.random_range(0..population.len());
    for _ in 1..size.max(1) {
        let other = rng.random_range(0..population.len());
        if population[other]
            .score
            .rank(&population[best].score)
            .is_lt()
        {
            best = other;
        }
    }
    best
}

/// Children per parallel task in [`score_lists`].
const MIN_CHUNK: usize = 24;

/// The buffers one child's score needs: the screen's, the plan's and the
/// scorer's (the bound's workspace).
type ChildWorkspace = (Scorer, NominalScreen, crate::timing::Plan);

thread_local! {
    /// Each thread's [`ChildWorkspace`], kept from one chunk of children and
    /// one generation to the next. Built afresh per chunk (rayon's
    /// `map_init`), every buffer regrew from empty about every 24 children:
    /// a tenth of a search's instructions went to `malloc` and `realloc`
    /// (callgrind, 50 jobs x 3 agents). Only buffers live here, each
    /// cleared or overwritten before it is read, so a score never depends
    /// on what the thread scored before, and the search stays the same
    /// whatever the number of threads.
    static CHILD_WORKSPACE: RefCell<ChildWorkspace> = RefCell::default();
}

/// What [`score_lists`] found of a generation's children.
struct Scored {
    /// The children scored (run through the bound, or remembered), in input order.
    candidates: Vec<Candidate>,
    /// Children rejected because their orders contradict the precedences.
    rejected: u64,
    /// Children not scored, the time being up.
    skipped: u64,
    /// Of the candidates, the ones whose score `memo` remembered.
    remembered: u64,
    /// The lists of the children screened out or refused, for [`Spare`].
    spare: Vec<Vec<Vec<JobId>>>,
}

/// Validates and scores children in parallel. Children that
/// [`Scorer::score_below`] screens out against `threshold` (they could not
/// enter the population) are dropped without running the bound, so only
/// bound-scored candidates are ever ranked; a child whose lists `memo`
/// holds takes the remembered score, and every child run through the bound
/// is remembered. The result is in input order, so it does not depend on the
/// number of threads.
fn score_lists(
    problem: &SearchProblem<'_>,
    children: Vec<Vec<Vec<JobId>>>,
    threshold: Threshold,
    deadline: Option<Instant>,
    memo: &mut ScoreMemo,
) -> Scored {
    // `None`: not scored, the time being up.
    // Chunks of at least `MIN_CHUNK` children: most are screened out in
    // about a microsecond, and smaller tasks cost more in scheduling
    // between threads than they save.
    let known = &*memo;
    let score = |lists: Vec<Vec<JobId>>| {
        if deadline.is_some_and(|d| Instant::now() >= d) {
            return None;
        }
        // Nothing in a child's score runs on rayon, so the thread cannot
        // start another child while it holds its workspace; the fresh one is
        // only a guard against that changing.
        CHILD_WORKSPACE.with(|cell| {
            let mut fresh = None;
            let mut kept = cell.try_borrow_mut();
            let workspace = match &mut kept {
                Ok(kept) => &mut **kept,
                Err(_) => fresh.insert(ChildWorkspace::default()),
            };
            Some(score_child(problem, lists, threshold, known, workspace))
        })
    };
    // With one thread the children are scored in place: rayon would hand
    // them to its one worker and put this thread to sleep until it is done,
    // twice or more a generation (the yields and wake-ups were 3% of a
    // one-thread search). The order, and so the result, is the same.
    let outcomes: Vec<Option<Outcome>> = if rayon::current_num_threads() > 1 {
        children
            .into_par_iter()
            .with_min_len(MIN_CHUNK)
            .map(&score)
            .collect()
    } else {
        children.into_iter().map(&score).collect()
    };
    let mut scored = Scored {
        candidates: Vec::new(),
        rejected: 0,
        skipped: 0,
        remembered: 0,
        spare: Vec::new(),
    };
    for outcome in outcomes {
        match outcome {
            None => scored.skipped += 1,
            Some(Outcome::Invalid(lists)) => {
                scored.rejected += 1;
                scored.spare.extend(lists);
            }
            Some(Outcome::Screened(lists)) => scored.spare.extend(lists),
            Some(Outcome::Scored(Child::Bounded(candidate))) => {
                memo.remember(&candidate);
                scored.candidates.push(candidate);
            }
            Some(Outcome::Scored(Child::Remembered(candidate))) => {
                scored.remembered += 1;
                scored.candidates.push(candidate);
            }
        }
    }
    scored
}

/// A child that [`score_child`] scored.
enum Child {
    /// Run through the bound.
    Bounded(Candidate),
    /// Its score remembered from an earlier generation.
    Remembered(Candidate),
}

/// What became of one child of [`score_lists`].
enum Outcome {
    /// Scored.
    Scored(Child),
    /// Screened out against the threshold, with its lists when the screen
    /// itself did it (after the bound's own screen they are in a dropped
    /// schedule).
    Screened(Option<Vec<Vec<JobId>>>),
    /// Not a valid schedule, with its lists when the screen found it.
    Invalid(Option<Vec<Vec<JobId>>>),
}

/// One child of [`score_lists`].
fn score_child(
    problem: &SearchProblem<'_>,
    lists: Vec<Vec<JobId>>,
    threshold: Threshold,
    memo: &ScoreMemo,
    (scorer, screen, plan): &mut ChildWorkspace,
) -> Outcome {
    let objective = &problem.objective;
    // The screen first, on the lists alone: most children end here, and
    // building their schedule and plan would cost more than the screen
    // itself.
    let Some(nominal) = screen.nominal(problem.problem, &lists) else {
        return Outcome::Invalid(Some(lists));
    };
    if threshold.is_set() {
        let z2 = if objective.lambda == 0.0 {
            0.0
        } else {
            diversity_of_lists(problem.problem, &lists)
        };
        // Both are lower bounds of z1 where it is the bound's quantile; only
        // the nominal makespan where it is the expected-duration makespan.
        let z1_below = match objective.makespan {
            MakespanMode::Bound => nominal.makespan.max(nominal.quantile_below),
            MakespanMode::Mean => nominal.makespan,
        };
        if threshold.excludes(z1_below + objective.lambda * z2, nominal.mean_finish) {
            return Outcome::Screened(Some(lists));
        }
    }
    let Ok(schedule) = Schedule::new(problem.problem, lists) else {
        return Outcome::Invalid(None);
    };
    // The screen passed, so `score_below` would run the bound (its own
    // nominal test is the screen's with a lower estimate): a remembered
    // score is what it would return.
    if let Some((score, critical)) = memo.get(schedule.lists()) {
        return Outcome::Scored(Child::Remembered(Candidate {
            schedule,
            score: *score,
            critical: critical.clone(),
        }));
    }
    plan.rebuild(problem.problem, &schedule);
    let Some(score) = scorer.score_below(problem.problem, &schedule, plan, objective, threshold)
    else {
        return Outcome::Screened(None);
    };
    let (start, finish) = scorer.nominal_times();
    let critical = critical_chain(plan, start, finish);
    Outcome::Scored(Child::Bounded(Candidate {
        schedule,
        score,
        critical,
    }))
}

/// Keeps the first `cap` distinct schedules of a sorted population: copies
/// of one schedule would crowd out the variety the search needs to escape a
/// local optimum.
fn keep_distinct(population: &mut Vec<Candidate>, cap: usize) {
    let mut kept: Vec<Candidate> = Vec::with_capacity(cap);
    for candidate in population.drain(..) {
        if kept.len() == cap {
            break;
        }
        if !kept.iter().any(|k| k.schedule == candidate.schedule) {
            kept.push(candidate);
        }
    }
    *population = kept;
}

fn sort_population(population: &mut [Candidate]) {
    // A stable sort keeps earlier candidates first among equals, so the order
    // depends on nothing but the scores.
    population.sort_by(|a, b| a.score.rank(&b.score));
}

impl Evolution {
    /// The CP engine's settings for one repair or rescue: its surrogate and
    /// step limit, within its own time and the search's deadline; `None`
    /// when no time is left.
    fn repair_config(&self, problem: &SearchProblem<'_>, repair: &Repair) -> Option<CpConfig> {
        let mut time = Duration::from_secs_f64(repair.seconds);
        if let Some(deadline) = self.deadline {
            time = time.min(deadline.saturating_duration_since(Instant::now()));
        }
        (!time.is_zero()).then(|| CpConfig {
            durations: repair.surrogate,
            time_limit: time,
            warm_start: None,
            pinned: problem.pinned.clone(),
            step_limit: Some(repair.steps),
        })
    }

    /// One large-neighbourhood repair of `best` ([`Repair`]), within the
    /// search's deadline.
    fn repaired(
        &self,
        problem: &SearchProblem<'_>,
        best: &Candidate,
        repair: &Repair,
        rng: &mut ChaCha8Rng,
    ) -> Option<Vec<Vec<JobId>>> {
        let config = self.repair_config(problem, repair)?;
        let free = cp::neighbourhood(problem.problem, &best.schedule, repair.size, rng);
        cp::repair(problem.problem, &best.schedule, &free, &config)
            .map(|(schedule, _)| schedule.lists().to_vec())
    }
}

impl Evolution {
    /// One repair of `best` aimed at the deadline it misses most, within the
    /// search's deadline: [`rescue_window`] when `wide`, else
    /// [`rescue_neighbourhood`].
    fn rescued(
        &self,
        problem: &SearchProblem<'_>,
        best: &Candidate,
        rescue: &Repair,
        wide: bool,
    ) -> Option<Vec<Vec<JobId>>> {
        let config = self.repair_config(problem, rescue)?;
        let free = rescue_free(problem, &best.schedule, rescue.size, wide)?;
        cp::rescue(problem.problem, &best.schedule, &free, &config)
            .map(|schedule| schedule.lists().to_vec())
    }
}

/// The jobs to free for a repair aimed at the deadline `schedule` misses
/// most (the smallest margin of the bound): the chain of jobs that releases
/// the deadline's job under nominal durations (for a relative deadline, the
/// job that closes its window), then the other jobs of the agents on that
/// chain that start before the deadline's job finishes, nearest to it first,
/// up to `size` jobs in all. `None` when every deadline is met.
///
/// A deadline that no mutation meets is usually held up by a chain: the
/// job's own agent busy with earlier work, or a predecessor on another agent
/// that starts late. Freeing that chain and the agents it crosses lets the
/// CP engine reorder exactly what delays the job, while the rest of the
/// schedule, and so most of its makespan, stays as it is.
pub fn rescue_neighbourhood(
    problem: &SearchProblem<'_>,
    schedule: &Schedule,
    size: usize,
) -> Option<Vec<JobId>> {
    rescue_free(problem, schedule, size, false)
}

/// The jobs to free for the wider repair aimed at the deadline `schedule`
/// misses most: the chain of [`rescue_neighbourhood`], then the jobs of
/// *every* agent that start before the deadline's job finishes, nearest to
/// it first, up to `size` jobs in all. `None` when every deadline is met.
///
/// Where several deadlines are tight, the job that misses one often cannot
/// move to another agent without pushing that agent's early jobs past
/// deadlines of their own: meeting them all takes a rearrangement of the
/// beginning of the schedule across the team (on the HybridNet instance that
/// showed it, four agents' first jobs trade places), which the chain's
/// agents alone do not contain. The search alternates the two.
pub fn rescue_window(
    problem: &SearchProblem<'_>,
    schedule: &Schedule,
    size: usize,
) -> Option<Vec<JobId>> {
    rescue_free(problem, schedule, size, true)
}

/// The free set of [`rescue_neighbourhood`] (`every_agent` false) or
/// [`rescue_window`] (true).
fn rescue_free(
    problem: &SearchProblem<'_>,
    schedule: &Schedule,
    size: usize,
    every_agent: bool,
) -> Option<Vec<JobId>> {
    let plan = crate::timing::Plan::new(problem.problem, schedule);
    let mut scorer = Scorer::default();
    let score = scorer.score_plan(problem.problem, schedule, &plan, &problem.objective);
    if score.robust || plan.deadlines().is_empty() {
        return None;
    }
    let missed = scorer
        .workspace()
        .margin
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1).then(a.0.cmp(&b.0)))
        .map(|(d, _)| d)?;
    let slot = match plan.deadlines()[missed] {
        crate::timing::SlotDeadline::Absolute { slot, .. } => slot as usize,
        crate::timing::SlotDeadline::Relative { to, .. } => to as usize,
    };
    let (start, finish) = scorer.nominal_times();
    let mut free = chain_into(&plan, start, finish, slot);
    free.truncate(size.max(1));
    let by = finish[slot];
    let mut agents: Vec<crate::ids::AgentId> = if every_agent {
        (0..problem.problem.agents().len())
            .map(crate::ids::AgentId::from_index)
            .collect()
    } else {
        free.iter().map(|&j| schedule.agent_of(j)).collect()
    };
    agents.sort();
    agents.dedup();
    let mut around: Vec<(f64, JobId)> = agents
        .iter()
        .flat_map(|&a| schedule.jobs_of(a).iter().copied())
        .filter(|j| !free.contains(j))
        .filter(|&j| start[plan.slot(j)] < by)
        .map(|j| ((by - start[plan.slot(j)]).abs(), j))
        .collect();
    around.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    for (_, j) in around {
        if free.len() >= size {
            break;
        }
        free.push(j);
    }
    free.sort();
    Some(free)
}

impl SearchMethod for Evolution {
    fn set_deadline(&mut self, deadline: Option<Instant>) {
        self.deadline = deadline;
    }

    fn init(&mut self, problem: &SearchProblem<'_>, start: Schedule, seed: u64) -> State {
        let moves = Moves::new(problem.problem, &problem.pinned);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(u64::MAX);
        // The start, mutated copies of it, and (without pinned jobs, which a
        // fresh list schedule would not respect) randomised list schedules,
        // for variety.
        let mut lists = vec![start.lists().to_vec()];
        let mut spare = Spare::default();
        for k in 1..self.population.max(1) {
            if k % 2 == 0 && problem.pinned.is_empty() {
                let fresh = crate::search::greedy::randomized(problem.problem, &mut rng);
                lists.push(fresh.lists().to_vec());
            } else if let Some(c) = child_lists(&moves, start.lists(), &[], &mut spare, &mut rng) {
                lists.push(c);
            }
        }
        // The start is always scored, whatever the time: a search returns at
        // least the schedule it was given.
        let others = lists.split_off(1);
        let offered = 1 + others.len() as u64;
        let mut memo = ScoreMemo::default();
        let first = score_lists(problem, lists, Threshold::NONE, None, &mut memo);
        let rest = score_lists(problem, others, Threshold::NONE, self.deadline, &mut memo);
        let rejected = first.rejected + rest.rejected;
        let evaluations = offered - rejected - rest.skipped;
        let remembered = first.remembered + rest.remembered;
        let mut population = first.candidates;
        population.extend(rest.candidates);
        let bounded = population.len() as u64 - remembered;
        sort_population(&mut population);
        let elite = population[0].clone();
        State {
            elite,
            restarts: 0,
            repair_interval: self.repair.map_or(1, |r| r.interval()),
            next_repair: 0,
            population,
            generation: 0,
            evaluations,
            bounded,
            rejected,
            stalled: 0,
            remembered,
            memo,
            spare,
        }
    }

    fn next_generation(&mut self, problem: &SearchProblem<'_>, state: &mut State, seed: u64) {
        let moves = Moves::new(problem.problem, &problem.pinned);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(state.generation as u64);
        let restart = state.stalled >= STALL_GENERATIONS;
        let mut children = Vec::with_capacity(self.offspring);
        if restart {
            // The population is replaced by kicked copies of the elite (see
            // the module documentation); this generation breeds nothing else.
            state.stalled = 0;
            state.restarts += 1;
            for k in 0..self.population.max(1) {
                let mut lists = state.elite.schedule.lists().to_vec();
                for _ in 0..KICK_MOVES.0 + k % KICK_MOVES.1 {
                    moves.mutate(&mut lists, &[], &mut rng);
                }
                children.push(lists);
            }
        } else {
            for _ in 0..self.offspring {
                let parent = tournament(&state.population, self.tournament, &mut rng);
                let parent = &state.population[parent];
                if let Some(c) = child_lists(
                    &moves,
                    parent.schedule.lists(),
                    &parent.critical,
                    &mut state.spare,
                    &mut rng,
                ) {
                    children.push(c);
                }
            }
            children.extend(critical_neighbours(
                &moves,
                &state.population[0],
                self.offspring,
                &mut state.spare,
                &mut rng,
            ));
            if let Some(repair) = self.repair
                && state.generation >= state.next_repair
            {
                let repaired = self.repaired(problem, state.leader(), &repair, &mut rng);
                state.repair_interval = if repaired.is_some() {
                    repair.interval()
                } else {
                    (2 * state.repair_interval).min(REPAIR_BACKOFF * repair.interval())
                };
                state.next_repair = state.generation + state.repair_interval;
                children.extend(repaired);
            }
            // Only while no schedule so far meets every deadline: after a
            // restart from a robust elite, the kicked copies that miss one
            // fall behind those that do by selection alone, and rescuing
            // them cost a third of the generations of a 10 s search on the
            // HybridNet instances, for no shorter makespans.
            if let Some(rescue) = self.rescue
                && !state.elite.score.robust
                && state.generation.is_multiple_of(rescue.interval())
            {
                // Every other rescue frees the beginning of every agent's list
                // rather than the chain's agents' only.
                let wide = (state.generation / rescue.interval()) % 2 == 1;
                children.extend(self.rescued(problem, state.leader(), &rescue, wide));
            }
        }
        // Screen only once the population is full of robust schedules: then a
        // child must beat the worst of them to enter. A restart's kicked
        // copies make the new population, so none is screened out.
        let cap = self.population.max(1);
        let threshold = if !restart
            && state.population.len() >= cap
            && state.population.iter().all(|c| c.score.robust)
        {
            Threshold::of(&state.population[cap - 1].score)
        } else {
            Threshold::NONE
        };
        let before = state.leader().score;
        let offered = children.len() as u64;
        let scored = score_lists(problem, children, threshold, self.deadline, &mut state.memo);
        state.rejected += scored.rejected;
        state.evaluations += offered - scored.rejected - scored.skipped;
        state.bounded += scored.candidates.len() as u64 - scored.remembered;
        state.remembered += scored.remembered;
        for lists in scored.spare {
            state.spare.give(lists);
        }
        // A restart whose copies all came too late (past the time limit) or
        // all contradicted the precedences leaves the population as it was.
        if restart && !scored.candidates.is_empty() {
            state.population = scored.candidates;
        } else {
            state.population.extend(scored.candidates);
        }
        sort_population(&mut state.population);
        keep_distinct(&mut state.population, self.population.max(1));
        if state.leader().score.rank(&before).is_lt() {
            state.stalled = 0;
        } else {
            state.stalled += 1;
        }
        if state.leader().score.rank(&state.elite.score).is_lt() {
            state.elite = state.leader().clone();
        }
        state.generation += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::generated_problem;
    use crate::search::greedy::earliest_deadline_first;

    /// `problem` under the default objective, nothing pinned.
    fn unpinned(problem: &Problem) -> SearchProblem<'_> {
        SearchProblem {
            problem,
            objective: Objective::default(),
            pinned: Vec::new(),
        }
    }

    /// A deterministic problem of two people, `a` and `b`, who take 10 s a
    /// job of task `t`, with more `skills`, and the `jobs` and `deadlines`
    /// given (JSON lists' insides).
    fn two_people(skills: &str, jobs: &str, deadlines: &str) -> Problem {
        Problem::from_json(&format!(
            r#"{{"version": 1, "risk": 0.05,
                "agents": [{{"id": "a", "kind": "human"}}, {{"id": "b", "kind": "human"}}],
                "skills": [{{"agent": "a", "task": "t", "c": 10, "k": 0, "beta": 0, "sd": 0}},
                           {{"agent": "b", "task": "t", "c": 10, "k": 0, "beta": 0, "sd": 0}}{skills}],
                "jobs": [{jobs}], "deadlines": [{deadlines}]}}"#
        ))
        .unwrap()
    }

    /// The schedule of `problem` whose agents' lists are the jobs named.
    fn schedule_of(problem: &Problem, lists: &[&[&str]]) -> Schedule {
        let lists = lists
            .iter()
            .map(|list| {
                list.iter()
                    .map(|name| problem.job_by_name(name).unwrap())
                    .collect()
            })
            .collect();
        Schedule::new(problem, lists).unwrap()
    }

    /// The CP engine's settings of the rescue tests: a rescue's step limit,
    /// and time enough for it on any machine.
    fn rescue_config() -> CpConfig {
        CpConfig {
            durations: Surrogate::Mean,
            time_limit: Duration::from_secs(5),
            warm_start: None,
            pinned: Vec::new(),
            step_limit: Some(3_000),
        }
    }

    /// Two people, six jobs, and a deadline that only the first job on an
    /// agent can meet: job `j6` by 12 s.
    fn one_tight_deadline() -> Problem {
        two_people(
            "",
            r#"{"id": "j1", "task": "t"}, {"id": "j2", "task": "t"}, {"id": "j3", "task": "t"},
               {"id": "j4", "task": "t"}, {"id": "j5", "task": "t"}, {"id": "j6", "task": "t"}"#,
            r#"{"job": "j6", "by": 12}"#,
        )
    }

    #[test]
    fn a_rescue_frees_the_chain_that_holds_up_the_missed_deadline() {
        let problem = one_tight_deadline();
        let job = |name: &str| problem.job_by_name(name).unwrap();
        // a: j1 j2 j3; b: j4 j5 j6, so j6 finishes at 30 s.
        let missing = schedule_of(&problem, &[&["j1", "j2", "j3"], &["j4", "j5", "j6"]]);
        let sp = unpinned(&problem);
        let free = rescue_neighbourhood(&sp, &missing, 16).unwrap();
        // The chain into j6 is b's list: j6, j5, j4 (a's jobs do not hold it up).
        assert_eq!(free, vec![job("j4"), job("j5"), job("j6")]);
        // A size of 2 keeps the two nearest the deadline's job.
        assert_eq!(
            rescue_neighbourhood(&sp, &missing, 2).unwrap(),
            vec![job("j5"), job("j6")]
        );
        // The CP engine reorders the freed jobs so that j6 goes first.
        let rescued = cp::rescue(&problem, &missing, &free, &rescue_config()).unwrap();
        assert_eq!(rescued.position_of(job("j6")), 0);
        let score = Scorer::default().score(&problem, &rescued, &sp.objective);
        assert!(score.robust);
        // A schedule that meets its deadlines needs no rescue.
        assert!(rescue_neighbourhood(&sp, &rescued, 16).is_none());
    }

    /// Two people, four jobs of 10 s (30 s for `x` on `b`), and four deadlines
    /// that only one arrangement meets: `a: x q`, `b: p s`.
    fn crossed_deadlines() -> Problem {
        two_people(
            r#", {"agent": "a", "task": "slow-on-b", "c": 10, "k": 0, "beta": 0, "sd": 0},
                 {"agent": "b", "task": "slow-on-b", "c": 30, "k": 0, "beta": 0, "sd": 0}"#,
            r#"{"id": "p", "task": "t"}, {"id": "q", "task": "t"}, {"id": "s", "task": "t"},
               {"id": "x", "task": "slow-on-b"}"#,
            r#"{"job": "x", "by": 10}, {"job": "p", "by": 10}, {"job": "q", "by": 20},
               {"job": "s", "by": 20}"#,
        )
    }

    #[test]
    fn the_wide_rescue_frees_every_agent_where_the_chains_agents_cannot_meet_the_deadlines() {
        let problem = crossed_deadlines();
        let job = |name: &str| problem.job_by_name(name).unwrap();
        // a: p x (x finishes at 20, due at 10); b: q s.
        let missing = schedule_of(&problem, &[&["p", "x"], &["q", "s"]]);
        let sp = unpinned(&problem);
        let config = rescue_config();
        // The chain into x is a's list. With b's order kept, p can go first on
        // b only by pushing s past its deadline, and after x only past its
        // own: no schedule of that neighbourhood meets them all.
        let narrow = rescue_neighbourhood(&sp, &missing, 16).unwrap();
        assert_eq!(narrow, vec![job("p"), job("x")]);
        assert!(cp::rescue(&problem, &missing, &narrow, &config).is_none());
        // Every job starts before x finishes, so the wide one frees them all,
        // and the CP engine finds the one arrangement that meets every deadline.
        let wide = rescue_window(&sp, &missing, 16).unwrap();
        assert_eq!(wide, vec![job("p"), job("q"), job("s"), job("x")]);
        let rescued = cp::rescue(&problem, &missing, &wide, &config).unwrap();
        assert_eq!(rescued.lists()[0], vec![job("x"), job("q")]);
        assert_eq!(rescued.lists()[1], vec![job("p"), job("s")]);
        assert!(
            Scorer::default()
                .score(&problem, &rescued, &sp.objective)
                .robust
        );
        // A size of 3 keeps the chain and the job that starts nearest x's finish.
        assert_eq!(
            rescue_window(&sp, &missing, 3).unwrap(),
            vec![job("p"), job("s"), job("x")]
        );
        assert!(rescue_window(&sp, &rescued, 16).is_none());
    }

    #[test]
    fn the_search_never_ends_worse_than_its_start() {
        let problem = generated_problem(30, 3, 4);
        let start = earliest_deadline_first(&problem);
        let sp = unpinned(&problem);
        let start_score = Scorer::default().score(&problem, &start, &sp.objective);
        let limits = Limits {
            generations: Some(15),
            time: None,
        };
        let result = run(
            &mut Evolution::default(),
            &sp,
            start,
            1,
            limits,
            &mut |_| {},
        );
        assert!(result.best.score.rank(&start_score).is_le());
        assert_eq!(result.generations, 15);
        assert_eq!(result.stop, Stop::Generations);
        // The history never gets worse.
        for pair in result.history.windows(2) {
            assert!(pair[1].1.rank(&pair[0].1).is_le());
        }
    }

    #[test]
    fn a_stalled_population_restarts_from_kicked_copies_of_the_elite() {
        let problem = generated_problem(30, 3, 4);
        let sp = unpinned(&problem);
        let mut evolution = Evolution::default();
        let mut state = evolution.init(&sp, earliest_deadline_first(&problem), 5);
        for _ in 0..20 {
            evolution.next_generation(&sp, &mut state, 5);
        }
        assert_eq!(state.restarts, 0);
        let elite = state.elite.clone();
        let before: Vec<Schedule> = state
            .population
            .iter()
            .map(|c| c.schedule.clone())
            .collect();
        state.stalled = STALL_GENERATIONS;
        evolution.next_generation(&sp, &mut state, 5);
        assert_eq!(state.restarts, 1);
        // The elite stays (a kicked copy could only better it), the
        // population is new: kicked copies, most of them valid and distinct
        // (a kick can make a cycle across agents, or repeat another) and not
        // in the population before (a kick of a few moves can land on one of
        // its members, which were all near the elite).
        assert!(state.elite.score.rank(&elite.score).is_le());
        assert!(state.population.len() <= evolution.population);
        let new = state
            .population
            .iter()
            .filter(|c| !before.contains(&c.schedule))
            .count();
        assert!(new > evolution.population / 2, "{new} new");
        // The elite is never behind the population, whether a kick bettered
        // it or not.
        assert!(state.elite.score.rank(&state.leader().score).is_le());
    }

    /// Two people and four jobs of 10 s, no deadlines: 20 s at best.
    fn four_jobs() -> Problem {
        two_people(
            "",
            r#"{"id": "j1", "task": "t"}, {"id": "j2", "task": "t"}, {"id": "j3", "task": "t"},
               {"id": "j4", "task": "t"}"#,
            "",
        )
    }

    /// An evolution that breeds nothing (one candidate, no offspring), so
    /// that only its repair or rescue can change the population.
    fn repairs_only(repair: Option<Repair>, rescue: Option<Repair>) -> Evolution {
        Evolution {
            population: 1,
            offspring: 0,
            repair,
            rescue,
            ..Evolution::default()
        }
    }

    fn every_two_generations() -> Repair {
        Repair {
            every: 2,
            size: 4,
            steps: 3_000,
            seconds: 5.0,
            surrogate: Surrogate::Mean,
        }
    }

    #[test]
    fn repairs_that_find_nothing_come_ever_further_apart_up_to_the_limit() {
        let problem = four_jobs();
        let sp = unpinned(&problem);
        let mut evolution = repairs_only(Some(every_two_generations()), None);
        // The optimum already: no repair can better it.
        let optimal = schedule_of(&problem, &[&["j1", "j2"], &["j3", "j4"]]);
        let mut state = evolution.init(&sp, optimal, 1);
        let mut repaired_at = Vec::new();
        for _ in 0..40 {
            // No restart: a kicked copy could give a repair something to find.
            state.stalled = 0;
            let due = state.next_repair;
            let generation = state.generation;
            evolution.next_generation(&sp, &mut state, 1);
            if generation == due {
                repaired_at.push(generation);
            }
        }
        // Every 2 generations at first, then 4, 8, 16 and 32 apart.
        assert_eq!(repaired_at, vec![0, 4, 12, 28]);
        assert_eq!((state.repair_interval, state.next_repair), (32, 60));
        // The interval stops growing at REPAIR_BACKOFF times `every`.
        state.repair_interval = 2 * REPAIR_BACKOFF;
        state.next_repair = state.generation;
        evolution.next_generation(&sp, &mut state, 1);
        assert_eq!(state.repair_interval, 2 * REPAIR_BACKOFF);
        assert!((state.leader().score.z - 20.0).abs() < 1e-6);
    }

    #[test]
    fn a_repair_that_finds_a_better_schedule_brings_the_next_one_back_to_every() {
        let problem = four_jobs();
        let sp = unpinned(&problem);
        let mut evolution = repairs_only(Some(every_two_generations()), None);
        // 30 s: three jobs on one person.
        let slow = schedule_of(&problem, &[&["j1", "j2", "j3"], &["j4"]]);
        let mut state = evolution.init(&sp, slow, 1);
        // (The bound's quantile of a deterministic makespan is it to 1e-9.)
        assert!((state.leader().score.z - 30.0).abs() < 1e-6);
        state.repair_interval = 32;
        evolution.next_generation(&sp, &mut state, 1);
        assert!(
            (state.leader().score.z - 20.0).abs() < 1e-6,
            "the repair's schedule joins"
        );
        assert_eq!((state.repair_interval, state.next_repair), (2, 2));
    }

    #[test]
    fn the_rescue_runs_only_while_no_schedule_so_far_meets_every_deadline() {
        let problem = one_tight_deadline();
        let sp = unpinned(&problem);
        let rescue = Repair {
            every: 1,
            size: 16,
            ..every_two_generations()
        };
        let mut evolution = repairs_only(None, Some(rescue));
        let missing = schedule_of(&problem, &[&["j1", "j2", "j3"], &["j4", "j5", "j6"]]);
        // Nothing meets j6's deadline yet: the rescue moves j6 first.
        let mut state = evolution.init(&sp, missing.clone(), 1);
        assert!(!state.elite.score.robust);
        evolution.next_generation(&sp, &mut state, 1);
        assert!(state.leader().score.robust);
        let robust_elite = state.elite.clone();
        assert!(robust_elite.score.robust);
        // A population (as after a restart) whose best misses the deadline,
        // with a robust elite aside: no rescue, the population stays.
        let mut state = evolution.init(&sp, missing.clone(), 1);
        state.elite = robust_elite;
        for _ in 0..3 {
            evolution.next_generation(&sp, &mut state, 1);
        }
        assert!(!state.leader().score.robust);
        assert_eq!(state.leader().schedule, missing);
    }

    #[test]
    fn a_search_that_restarts_returns_the_best_it_has_seen() {
        let problem = generated_problem(20, 3, 6);
        let sp = unpinned(&problem);
        let limits = Limits {
            generations: Some(600),
            time: None,
        };
        let mut best_seen = None::<Score>;
        let result = run(
            &mut Evolution::default(),
            &sp,
            earliest_deadline_first(&problem),
            3,
            limits,
            &mut |progress| {
                if best_seen.is_none_or(|b| progress.best.rank(&b).is_lt()) {
                    best_seen = Some(progress.best);
                }
            },
        );
        assert!(result.restarts > 0, "600 generations of 20 jobs stall");
        // The reported best never gets worse across restarts, and it is the
        // best the observer saw.
        for pair in result.history.windows(2) {
            assert!(pair[1].1.rank(&pair[0].1).is_le());
        }
        assert_eq!(Some(result.best.score), best_seen);
        let rescored = Scorer::default().score(&problem, &result.best.schedule, &sp.objective);
        assert_eq!(rescored, result.best.score);
    }

    /// The neighbourhood built whole, as it once was: the reference that the
    /// streamed [`critical_neighbours`] must draw exactly like.
    fn critical_neighbours_built_whole(
        moves: &Moves<'_>,
        best: &Candidate,
        cap: usize,
        rng: &mut ChaCha8Rng,
    ) -> Vec<Vec<Vec<JobId>>> {
        let lists = best.schedule.lists();
        let mut all = Vec::new();
        for &job in &best.critical {
            if moves.pinned[job.index()] {
                continue;
            }
            let from = best.schedule.agent_of(job).index();
            let at = best.schedule.position_of(job);
            for &agent in moves.problem.skilled_agents(moves.problem.job(job).task) {
                let b = agent.index();
                let mut base = lists.to_vec();
                base[from].remove(at);
                let (lo, hi) = moves.window(&base[b], job);
                for position in lo..=hi {
                    if b == from && position == at {
                        continue;
                    }
                    let mut next = base.clone();
                    next[b].insert(position, job);
                    all.push(next);
                }
            }
        }
        if all.len() > cap {
            for i in 0..cap {
                let j = rng.random_range(i..all.len());
                all.swap(i, j);
            }
            all.truncate(cap);
        }
        all
    }

    #[test]
    fn the_streamed_neighbourhood_draws_as_the_whole_one_would() {
        for (jobs, agents, seed, pin) in [(30, 3, 1, 0), (60, 4, 2, 3), (12, 2, 3, 1)] {
            let problem = generated_problem(jobs, agents, seed);
            let start = earliest_deadline_first(&problem);
            let pinned: Vec<JobId> = start
                .lists()
                .iter()
                .flat_map(|l| l.iter().take(pin).copied())
                .collect();
            let moves = Moves::new(&problem, &pinned);
            let sp = SearchProblem {
                problem: &problem,
                objective: Objective::default(),
                pinned: pinned.clone(),
            };
            let population = score_lists(
                &sp,
                vec![start.lists().to_vec()],
                Threshold::NONE,
                None,
                &mut ScoreMemo::default(),
            )
            .candidates;
            let best = &population[0];
            assert!(!best.critical.is_empty());
            for cap in [1, 5, 48, 100_000] {
                let mut a = ChaCha8Rng::seed_from_u64(cap as u64);
                let mut b = a.clone();
                let streamed =
                    critical_neighbours(&moves, best, cap, &mut Spare::default(), &mut a);
                let whole = critical_neighbours_built_whole(&moves, best, cap, &mut b);
                assert_eq!(streamed, whole, "{jobs} jobs, cap {cap}");
                assert!(!streamed.is_empty());
                // Both consumed the generator alike.
                assert_eq!(a.random::<u64>(), b.random::<u64>());
            }
        }
    }

    #[test]
    fn a_time_limit_shorter_than_one_score_still_returns_the_start() {
        let problem = generated_problem(40, 3, 6);
        let start = earliest_deadline_first(&problem);
        let sp = unpinned(&problem);
        let limits = Limits {
            generations: None,
            time: Some(Duration::ZERO),
        };
        let result = run(
            &mut Evolution::default(),
            &sp,
            start.clone(),
            1,
            limits,
            &mut |_| {},
        );
        assert_eq!(result.stop, Stop::Time);
        assert_eq!(result.generations, 0);
        // Nothing but the start was scored: the deadline had passed.
        assert_eq!(result.evaluations, 1);
        assert_eq!(result.best.schedule, start);
    }

    /// Children of a generated problem's randomised schedules: the
    /// schedules themselves and mutated copies, some of them repeated.
    fn some_children(problem: &Problem, seed: u64) -> Vec<Vec<Vec<JobId>>> {
        let moves = Moves::new(problem, &[]);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut children = Vec::new();
        for _ in 0..12 {
            let schedule = crate::search::greedy::randomized(problem, &mut rng);
            children.push(schedule.lists().to_vec());
            for _ in 0..3 {
                if let Some(c) = child_lists(
                    &moves,
                    schedule.lists(),
                    &[],
                    &mut Spare::default(),
                    &mut rng,
                ) {
                    children.push(c);
                }
            }
        }
        let repeated: Vec<_> = children.iter().step_by(5).cloned().collect();
        children.extend(repeated);
        children
    }

    /// The same candidates, field by field, the scores to the bit.
    fn assert_same_candidates(a: &[Candidate], b: &[Candidate]) {
        assert_eq!(a.len(), b.len());
        for (a, b) in a.iter().zip(b) {
            assert_eq!(a.schedule, b.schedule);
            assert_eq!(a.score.z.to_bits(), b.score.z.to_bits());
            assert_eq!(a.score, b.score);
            assert_eq!(a.critical, b.critical);
        }
    }

    #[test]
    fn a_kept_buffer_copies_lists_of_any_shape_exactly() {
        let j = |i: u32| JobId(i);
        let mut spare = Spare::default();
        // Kept buffers of other shapes: more agents and longer lists, fewer
        // agents, and an empty one.
        spare.give(vec![
            vec![j(9); 7],
            vec![j(8); 5],
            vec![j(7)],
            vec![j(6); 3],
        ]);
        spare.give(vec![vec![j(5)]]);
        spare.give(Vec::new());
        let lists = vec![vec![j(0), j(1)], vec![], vec![j(2), j(3), j(4)]];
        for _ in 0..4 {
            let copy = spare.copy_with_room(&lists, 3);
            assert_eq!(copy, lists);
            assert!(copy.iter().all(|list| list.capacity() >= list.len() + 3));
        }
        // Only a bounded number are kept.
        for _ in 0..2 * SPARE_LISTS {
            spare.give(lists.clone());
        }
        assert_eq!(spare.0.len(), SPARE_LISTS);
    }

    #[test]
    fn a_full_population_lets_in_a_child_of_equal_makespan_that_frees_the_agents_earlier() {
        // Alex's 30 s job sets the makespan; Bo's two jobs finish at 10 and
        // 25 s in one order, at 15 and 25 s in the other.
        let problem = two_people(
            r#", {"agent": "a", "task": "u", "c": 30, "k": 0, "beta": 0, "sd": 0},
               {"agent": "b", "task": "u", "c": 30, "k": 0, "beta": 0, "sd": 0},
               {"agent": "a", "task": "v", "c": 15, "k": 0, "beta": 0, "sd": 0},
               {"agent": "b", "task": "v", "c": 15, "k": 0, "beta": 0, "sd": 0}"#,
            r#"{"id": "u1", "task": "u"}, {"id": "t1", "task": "t"}, {"id": "v1", "task": "v"}"#,
            "",
        );
        // The expected-duration makespan: the screen's lower estimate of it
        // is the makespan itself, so the two orders tie on `z` exactly.
        let mut sp = unpinned(&problem);
        sp.objective.makespan = MakespanMode::Mean;
        let earlier = schedule_of(&problem, &[&["u1"], &["t1", "v1"]]);
        let later = schedule_of(&problem, &[&["u1"], &["v1", "t1"]]);
        let mut memo = ScoreMemo::default();
        let scores = score_lists(
            &sp,
            vec![earlier.lists().to_vec(), later.lists().to_vec()],
            Threshold::NONE,
            None,
            &mut memo,
        );
        let (a, b) = (scores.candidates[0].score, scores.candidates[1].score);
        assert_eq!(a.z, b.z, "a plateau: the same makespan");
        assert!(
            a.rank(&b).is_lt(),
            "the tie-break prefers the earlier finishes"
        );
        // The later order is the full population's worst member: the child
        // that ranks before it is scored, the one that only ties is not.
        let threshold = Threshold::of(&b);
        let scored = score_lists(
            &sp,
            vec![earlier.lists().to_vec(), later.lists().to_vec()],
            threshold,
            None,
            &mut ScoreMemo::default(),
        );
        assert_eq!(scored.candidates.len(), 1);
        assert_eq!(scored.candidates[0].schedule, earlier);
    }

    #[test]
    fn a_remembered_score_is_the_one_the_bound_gives_again() {
        let problem = generated_problem(50, 3, 2);
        let sp = unpinned(&problem);
        let children = some_children(&problem, 7);
        let mut fresh = ScoreMemo::default();
        let first = score_lists(&sp, children.clone(), Threshold::NONE, None, &mut fresh);
        // Repeats within one call are all run through the bound.
        assert_eq!(first.remembered, 0);
        assert!(first.candidates.len() > 40);
        // A finite threshold: the median, so that about half are screened
        // out, the same ones whether remembered or not.
        let mut scores: Vec<Score> = first.candidates.iter().map(|c| c.score).collect();
        scores.sort_by(|a, b| a.rank(b));
        for threshold in [Threshold::NONE, Threshold::of(&scores[scores.len() / 2])] {
            let mut none = ScoreMemo::default();
            let bounded = score_lists(&sp, children.clone(), threshold, None, &mut none);
            let again = score_lists(&sp, children.clone(), threshold, None, &mut fresh);
            assert_eq!(bounded.remembered, 0);
            assert_eq!(again.remembered, again.candidates.len() as u64);
            assert_same_candidates(&again.candidates, &bounded.candidates);
            assert_eq!(again.rejected, bounded.rejected);
        }
    }

    #[test]
    fn the_memo_starts_afresh_when_full_and_the_scores_stay_the_same() {
        let problem = generated_problem(50, 3, 3);
        let sp = unpinned(&problem);
        let children = some_children(&problem, 9);
        let mut unbounded = ScoreMemo::default();
        let reference = score_lists(&sp, children.clone(), Threshold::NONE, None, &mut unbounded);
        // Room for two schedules of 50 jobs: the memo forgets all but the
        // last one or two, and the scores are the same as without it.
        let mut small = ScoreMemo {
            capacity: 100,
            ..ScoreMemo::default()
        };
        for round in 0..2 {
            let held = children
                .iter()
                .filter(|c| small.entries.contains_key(*c))
                .count();
            assert_eq!(held > 0, round == 1);
            let scored = score_lists(&sp, children.clone(), Threshold::NONE, None, &mut small);
            assert!(small.entries.len() * 50 <= 100 && !small.entries.is_empty());
            // Only what the memo held when the call began is remembered.
            assert_eq!(scored.remembered, held as u64);
            assert_same_candidates(&scored.candidates, &reference.candidates);
        }
        assert!(unbounded.entries.len() > 2);
    }

    #[test]
    fn the_same_seed_gives_the_same_schedule_whatever_the_threads() {
        let problem = generated_problem(25, 3, 9);
        let sp = SearchProblem {
            problem: &problem,
            objective: Objective {
                lambda: 20.0,
                ..Objective::default()
            },
            pinned: Vec::new(),
        };
        let limits = Limits {
            generations: Some(8),
            time: None,
        };
        let solve = |threads: usize, seed: u64| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let start = earliest_deadline_first(&problem);
                run(
                    &mut Evolution::default(),
                    &sp,
                    start,
                    seed,
                    limits,
                    &mut |_| {},
                )
                .best
                .schedule
            })
        };
        assert_eq!(solve(1, 3), solve(2, 3));
        assert_eq!(solve(1, 3), solve(1, 3));
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config {
            cases: 40,
            failure_persistence: None,
            rng_seed: proptest::test_runner::RngSeed::Fixed(7),
            ..proptest::test_runner::Config::default()
        })]

        /// On random problems, mutated lists hold every job exactly once, each
        /// on a skilled agent, with pinned jobs untouched; and most of them
        /// respect the precedences (the insertion windows aim for that; the
        /// others are redrawn before scoring).
        #[test]
        fn mutations_keep_schedules_valid(
            jobs in 2usize..40,
            agents in 1usize..5,
            seed in 0u64..1000,
        ) {
            let problem = generated_problem(jobs, agents, seed);
            let start = earliest_deadline_first(&problem);
            let pinned: Vec<JobId> = start.lists().iter().filter_map(|l| l.first().copied()).take(1).collect();
            let moves = Moves::new(&problem, &pinned);
            let parent = Candidate {
                score: Scorer::default().score(&problem, &start, &Objective::default()),
                critical: Vec::new(),
                schedule: start.clone(),
            };
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let (mut produced, mut consistent) = (0, 0);
            for _ in 0..50 {
                let Some(lists) = child_lists(&moves, parent.schedule.lists(), &parent.critical, &mut Spare::default(), &mut rng) else { continue };
                produced += 1;
                let mut seen = vec![0u32; jobs];
                for (a, list) in lists.iter().enumerate() {
                    for &j in list {
                        seen[j.index()] += 1;
                        proptest::prop_assert!(problem.skill(AgentId::from_index(a), problem.job(j).task).is_some());
                    }
                }
                proptest::prop_assert!(seen.iter().all(|&c| c == 1));
                for &p in &pinned {
                    let a = start.agent_of(p).index();
                    proptest::prop_assert_eq!(lists[a][0], p);
                }
                consistent += usize::from(Schedule::new(&problem, lists).is_ok());
            }
            // Fewer than half would waste most of the search's evaluations.
            proptest::prop_assert!(consistent * 2 >= produced, "{consistent} of {produced} consistent");
        }
    }

    /// A valid child of `parent`, redrawing up to eight times.
    fn child(
        moves: &Moves<'_>,
        problem: &Problem,
        parent: &Schedule,
        rng: &mut ChaCha8Rng,
    ) -> Option<Schedule> {
        (0..8).find_map(|_| {
            child_lists(moves, parent.lists(), &[], &mut Spare::default(), rng)
                .and_then(|l| Schedule::new(problem, l).ok())
        })
    }

    #[test]
    fn every_mutation_keeps_jobs_on_skilled_agents_and_pinned_jobs_in_place() {
        let problem = generated_problem(40, 4, 2);
        let start = earliest_deadline_first(&problem);
        // Pin the first job of every agent.
        let pinned: Vec<JobId> = start
            .lists()
            .iter()
            .filter_map(|l| l.first().copied())
            .collect();
        let moves = Moves::new(&problem, &pinned);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut current = start.clone();
        let mut accepted = 0;
        for _ in 0..500 {
            if let Some(next) = child(&moves, &problem, &current, &mut rng) {
                // Schedule::new checked skills, completeness and precedence cycles.
                for &p in &pinned {
                    assert_eq!(next.agent_of(p), start.agent_of(p));
                    assert_eq!(next.position_of(p), 0);
                }
                current = next;
                accepted += 1;
            }
        }
        assert!(accepted > 400, "only {accepted} children accepted");
    }
}
