//! The nominal screen of a candidate: its makespan with every duration at its
//! nominal value, straight from the agents' lists.
//!
//! Most children of a generation cannot enter the population: their nominal
//! makespan (a lower estimate of the bound's quantile) is already no better
//! than the worst schedule kept. Building a [`crate::Schedule`] and a
//! [`crate::Plan`] for each of them (about twenty vectors) only to read that
//! one number cost more than the number itself, so the screen computes it
//! from the lists with buffers kept between candidates, and checks on the way
//! that the orders do not contradict the precedences. Only the children that
//! pass are built and run through the bound.
//!
//! On the way the screen also bounds the Gaussian bound's quantile from
//! below. Every job finishes no earlier than any chain of jobs and waits
//! that ends with it, and a duration `clamp(N, min, max)` is at least the
//! normal draw `N` when `max` is absent (or, up to a probability of
//! `P(N > 8 sd) < 6.3e-16`, when it lies at least 8 sd above the mean) and at
//! least `min` always. So along the chain that releases each job under
//! nominal durations, the makespan is at least a constant plus a sum of
//! independent normal draws, and its `1 - risk` quantile at least that sum's
//! (`constant + mean + z sd`, `z` taken at `1 - risk - jobs * 6.3e-16`); the
//! bound, an upper bound of the true quantile, is above it too. On noisy
//! problems it lies close below the bound's quantile, far closer than the
//! nominal makespan, and screens out many more children; being a true lower
//! bound it never drops one that could have entered the population.
//!
//! The pass visits the jobs in exactly the order of [`crate::Schedule`]'s
//! topological sort (Kahn's algorithm, the same queue discipline) and applies
//! the same operations as [`crate::Plan::nominal_makespan_and_mean_finish`],
//! so the two agree to the last bit: a child's screen and its later score
//! never disagree about the threshold.

use crate::constraints::precedence_release;
use crate::ids::JobId;
use crate::model::Problem;
use crate::timing::Tally;

/// An upper bound of `P(N > 8)` for a standard normal `N` (6.2210e-16).
const SF_8: f64 = 6.23e-16;

/// Marks a job not yet placed in any list, and a list's ends.
const NONE: u32 = u32::MAX;

/// Buffers of the nominal pass, kept between candidates.
#[derive(Clone, Debug, Default)]
pub struct NominalScreen {
    placed: Vec<Placed>,
    indegree: Vec<u32>,
    timed: Vec<Timed>,
    /// Kahn's queue: every job enters it once, so a vector read from
    /// `head` onwards is the queue, without a ring buffer's wrapping.
    ready: Vec<u32>,
    done_per_task: Vec<Tally>,
    list_epoch: u64,
    /// The risk and number of jobs for which `z` was computed, cached
    /// between candidates.
    risk: f64,
    jobs: usize,
    z: f64,
}

/// Where the lists put a job: read once from the lists, so that the pass
/// looks up nothing in them.
#[derive(Clone, Copy, Debug)]
struct Placed {
    /// The agent (`NONE` until the lists place the job).
    agent: u32,
    /// Its position in the agent's list.
    position: u32,
    /// Earlier jobs of the same task in that list.
    repetition: u32,
    /// The jobs before and after it in that list (`NONE` at the ends).
    previous: u32,
    next: u32,
}

impl Placed {
    const UNPLACED: Placed = Placed {
        agent: NONE,
        position: 0,
        repetition: 0,
        previous: NONE,
        next: NONE,
    };
}

/// A job's nominal finish and the chain that releases it, written when the
/// pass reaches the job and read only by the jobs after it.
#[derive(Clone, Copy, Debug, Default)]
struct Timed {
    finish: f64,
    path: Path,
}

/// What the screen found of one candidate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nominal {
    /// The makespan with nominal durations.
    pub makespan: f64,
    /// The mean of the jobs' nominal finish times (the search's tie-break).
    pub mean_finish: f64,
    /// A lower bound of the makespan's `1 - risk` quantile, hence of the
    /// Gaussian bound's (which is above the true one): the largest, over the jobs, of the
    /// `1 - risk` quantile of the chain of jobs and waits that releases the job, taken as a
    /// constant plus a sum of normal draws (see the module documentation).
    pub quantile_below: f64,
}

/// A chain of jobs and waits, as a lower bound of its length: a constant
/// plus a sum of independent normal draws.
///
/// Every job finishes no earlier than any chain of jobs and waits that ends
/// with it, and a duration `clamp(N, min, max)` is at least `N` when `max` is
/// infinite and at least `min` always. So the makespan is at least
/// `constant + N(mean, variance)` along any chain, and its `1 - risk`
/// quantile at least that sum's, `constant + mean + z sqrt(variance)` with `z
/// = Phi^-1(1 - risk)`. The screen follows the chain that releases each job
/// under nominal durations. Where durations have spread this is far closer
/// to the bound's quantile than the nominal makespan is, so many more
/// children are screened out without running the bound, and since it is a
/// true lower bound no child that could enter the population is lost.
///
/// An upper clamp `max` at least 8 sd above the mean is treated as absent: the
/// draw exceeds it with probability at most `SF_8`, so along a chain of such
/// jobs `P(length <= t) <= Phi((t - constant - mean) / sd) + jobs * SF_8`,
/// and the quantile is taken at `1 - risk - jobs * SF_8` (every job counted,
/// so that `z` is computed once per problem).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Path {
    constant: f64,
    mean: f64,
    variance: f64,
}

impl Path {
    fn quantile(&self, z: f64) -> f64 {
        self.constant + self.mean + z * self.variance.sqrt()
    }
}

impl NominalScreen {
    /// The nominal makespan and mean finish of the schedule that `lists`
    /// (indexed by agent) describe, or `None` when the lists do not make a
    /// schedule: a job missing, listed twice or given to an agent without the
    /// skill, or orders that contradict the precedences.
    pub fn nominal(&mut self, problem: &Problem, lists: &[Vec<JobId>]) -> Option<Nominal> {
        let n = problem.jobs().len();
        if lists.len() != problem.agents().len() {
            return None;
        }
        self.placed.clear();
        self.placed.resize(n, Placed::UNPLACED);
        // Every placed job's indegree and timing are written before they are
        // read, so these two keep whatever they held.
        self.indegree.resize(n, 0);
        self.timed.resize(n, Timed::default());
        self.done_per_task
            .resize(problem.tasks().len(), Tally::default());
        let mut listed = 0usize;
        for (a, list) in lists.iter().enumerate() {
            self.list_epoch += 1;
            let mut previous = NONE;
            for (i, &job) in list.iter().enumerate() {
                let j = job.index();
                if j >= n || self.placed[j].agent != NONE {
                    return None;
                }
                let task = problem.job(job).task;
                self.placed[j] = Placed {
                    agent: a as u32,
                    position: i as u32,
                    repetition: self.done_per_task[task.index()].next(self.list_epoch),
                    previous,
                    next: NONE,
                };
                if previous != NONE {
                    self.placed[previous as usize].next = j as u32;
                }
                self.indegree[j] = problem.predecessors(job).len() as u32 + u32::from(i > 0);
                previous = j as u32;
            }
            listed += list.len();
        }
        // No job is listed twice, so all are listed when the count is `n`.
        if listed != n {
            return None;
        }
        self.ready.clear();
        self.ready
            .extend((0..n as u32).filter(|&j| self.indegree[j as usize] == 0));
        if self.risk.to_bits() != problem.risk().to_bits() || self.jobs != n {
            // Each job whose upper clamp is treated as absent may exceed it
            // with probability at most SF_8 (see `Path`): that much risk is
            // given up once per job.
            self.risk = problem.risk();
            self.jobs = n;
            self.z = crate::normal::inverse_sf((problem.risk() + n as f64 * SF_8).min(1.0));
        }
        let (mut makespan, mut sum, mut head) = (0.0f64, 0.0f64, 0usize);
        let mut quantile_below = f64::NEG_INFINITY;
        while let Some(&j) = self.ready.get(head) {
            head += 1;
            let j = j as usize;
            let job = JobId::from_index(j);
            let placed = self.placed[j];
            // The start, and the path of jobs and waits that releases it
            // (`NONE`, at the head of a list, is past the end of `timed`).
            let (mut t, mut path) = match self.timed.get(placed.previous as usize) {
                Some(previous) => (previous.finish, previous.path),
                None => (0.0, Path::default()),
            };
            for &(before, wait) in problem.predecessors(job) {
                let before = &self.timed[before.index()];
                let release = precedence_release(before.finish, wait);
                if release > t {
                    path = before.path;
                    path.constant += wait;
                }
                t = t.max(release);
            }
            let spec = problem.job(job);
            let agent_id = crate::ids::AgentId::from_index(placed.agent as usize);
            let same = placed.repetition;
            let mean = problem.job_mean(agent_id, spec.task, same, placed.position - same)?;
            let duration = mean.clamp(spec.min, spec.max);
            // Below the duration: the normal draw itself when the upper
            // clamp is absent or 8 sd away (`max(N, min) >= N`), else the
            // lower clamp; an exact constant without spread.
            let sd = problem.skill(agent_id, spec.task).map_or(0.0, |k| k.sd);
            if sd == 0.0 {
                path.constant += duration;
            } else if spec.max - mean >= 8.0 * sd {
                path.mean += mean;
                path.variance += sd * sd;
            } else {
                path.constant += spec.min;
            }
            // The square root is needed only when this path's quantile may
            // exceed the largest so far: `c + m + z sqrt(v) <= q` holds when
            // `q - c - m >= 0` and `(q - c - m)^2 >= z^2 v` (`z` is positive
            // below a risk of one half). Skipping it moves the maximum by a
            // rounding at most, far inside the hair taken off at the end.
            let room = quantile_below - path.constant - path.mean;
            if !(self.z >= 0.0 && room >= 0.0 && room * room >= self.z * self.z * path.variance) {
                quantile_below = quantile_below.max(path.quantile(self.z));
            }
            let f = t + duration;
            self.timed[j] = Timed { finish: f, path };
            makespan = makespan.max(f);
            sum += f;
            for &s in problem.successors(job) {
                self.indegree[s.index()] -= 1;
                if self.indegree[s.index()] == 0 {
                    self.ready.push(s.0);
                }
            }
            if let Some(next) = self.indegree.get_mut(placed.next as usize) {
                *next -= 1;
                if *next == 0 {
                    self.ready.push(placed.next);
                }
            }
        }
        // Every job left the queue unless the orders contradict the precedences.
        (head == n).then(|| Nominal {
            makespan,
            mean_finish: sum / n.max(1) as f64,
            // A hair lower, so that rounding never lifts it above the bound.
            quantile_below: quantile_below - 1e-9 * (1.0 + quantile_below.abs()),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::generated_problem;
    use crate::schedule::Schedule;
    use crate::search::greedy::randomized;
    use crate::timing::Plan;
    use rand::SeedableRng;

    #[test]
    fn the_screen_agrees_with_the_plan_to_the_last_bit() {
        // One screen for problems that grow and then shrink: its buffers
        // keep what the last candidate left, and must not leak it.
        let mut screen = NominalScreen::default();
        for (jobs, agents, seed) in [(12, 2, 1), (120, 6, 3), (50, 3, 2)] {
            let problem = generated_problem(jobs, agents, seed);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            for _ in 0..20 {
                let schedule = randomized(&problem, &mut rng);
                let plan = Plan::new(&problem, &schedule);
                let (makespan, mean) =
                    plan.nominal_makespan_and_mean_finish(&mut Vec::new(), &mut Vec::new());
                let got = screen.nominal(&problem, schedule.lists()).unwrap();
                assert_eq!(got.makespan.to_bits(), makespan.to_bits());
                assert_eq!(got.mean_finish.to_bits(), mean.to_bits());
            }
        }
    }

    #[test]
    fn the_lower_bound_is_below_the_bound_and_above_the_nominal_makespan_of_chains() {
        let objective = crate::search::objective::Objective::default();
        let mut scorer = crate::search::objective::Scorer::default();
        let mut screen = NominalScreen::default();
        let mut closer = 0;
        for (jobs, agents, seed) in [(12, 2, 1), (50, 3, 2), (120, 6, 3)] {
            let problem = generated_problem(jobs, agents, seed);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            for _ in 0..20 {
                let schedule = randomized(&problem, &mut rng);
                let got = screen.nominal(&problem, schedule.lists()).unwrap();
                let score = scorer.score(&problem, &schedule, &objective);
                assert!(
                    got.quantile_below <= score.z1,
                    "{} above the bound's {}",
                    got.quantile_below,
                    score.z1
                );
                closer += usize::from(got.quantile_below > got.makespan);
            }
        }
        // The point of it: with spread in the durations it screens more
        // than the nominal makespan does.
        assert!(closer >= 50, "above the nominal makespan on {closer} of 60");
    }

    #[test]
    fn without_spread_the_lower_bound_is_the_nominal_makespan() {
        let problem = Problem::from_file(crate::benchmarks::hri_benchmark(16, 3)).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut screen = NominalScreen::default();
        for _ in 0..20 {
            let schedule = randomized(&problem, &mut rng);
            let got = screen.nominal(&problem, schedule.lists()).unwrap();
            let makespan = Plan::new(&problem, &schedule).expected_timing().makespan;
            assert!(got.quantile_below <= makespan);
            assert!(got.quantile_below >= makespan - 1e-6 * makespan);
        }
    }

    #[test]
    fn lists_that_are_not_a_schedule_are_refused() {
        let problem = generated_problem(20, 3, 5);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let schedule = randomized(&problem, &mut rng);
        let mut screen = NominalScreen::default();
        assert!(screen.nominal(&problem, schedule.lists()).is_some());
        // A job dropped, then listed twice.
        let mut lists = schedule.lists().to_vec();
        let a = lists.iter().position(|l| !l.is_empty()).unwrap();
        let job = lists[a].pop().unwrap();
        assert!(screen.nominal(&problem, &lists).is_none());
        lists[a].push(job);
        lists[a].push(job);
        assert!(screen.nominal(&problem, &lists).is_none());
        // A precedence reversed within one agent's list: a cycle, which the
        // schedule's own validation refuses too.
        let (before, after, agent) = problem
            .precedences()
            .iter()
            .find_map(|p| {
                let (b, a) = (problem.job(p.before).task, problem.job(p.after).task);
                (0..problem.agents().len())
                    .map(crate::ids::AgentId::from_index)
                    .find(|&g| problem.skill(g, b).is_some() && problem.skill(g, a).is_some())
                    .map(|g| (p.before, p.after, g))
            })
            .expect("the generated problem has a precedence two tasks of one agent");
        let mut lists = schedule.lists().to_vec();
        for list in &mut lists {
            list.retain(|&j| j != before && j != after);
        }
        lists[agent.index()].extend([after, before]);
        assert!(Schedule::new(&problem, lists.clone()).is_err());
        assert!(screen.nominal(&problem, &lists).is_none());
    }
}
