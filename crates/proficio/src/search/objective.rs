//! The objective `z = z1 + lambda * z2` and the robustness of a schedule.
//!
//! - [`makespan_term`] (`z1`): the makespan at the required confidence, the
//!   `1 - risk` quantile of the Gaussian bound (or the expected-duration
//!   makespan with [`MakespanMode::Mean`]).
//! - [`diversity_term`] (`z2`): the paper's assignment-diversity term; lower
//!   means experience spread more evenly over the skilled agents (exploration).
//! - [`robustness`]: whether every deadline's miss probability, bounded by the
//!   Gaussian bound, fits its share of the risk, and if not by how much the
//!   schedule misses. Non-robust schedules rank below every robust one, and
//!   among themselves by how far they miss, as the paper eliminates them.

use std::cmp::Ordering;

use crate::evaluators::bound::{BoundConfig, BoundSummary, BoundWorkspace};
use crate::ids::{AgentId, TaskId};
use crate::model::Problem;
use crate::risk::{RiskAllocation, shares};
use crate::schedule::Schedule;
use crate::timing::Plan;

/// Which makespan `z1` measures.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MakespanMode {
    /// The `1 - risk` quantile of the Gaussian bound (the default).
    #[default]
    Bound,
    /// The makespan with every duration at its expected value.
    Mean,
}

/// The objective's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Objective {
    /// Weight of the diversity term.
    pub lambda: f64,
    /// What `z1` measures.
    pub makespan: MakespanMode,
    /// How the risk is split over the deadlines when judging robustness
    /// (optimized by default: see [`Objective::default`]).
    pub allocation: RiskAllocation,
    /// The bound's settings.
    pub bound: BoundConfig,
}

impl Default for Objective {
    /// Exploiting (`lambda = 0`), the bound's quantile, and the optimized
    /// risk allocation: a schedule is robust when some split of the risk over
    /// the deadlines lets it meet all of them, which by Boole's inequality is
    /// still a guarantee that every deadline is met with probability `1 -
    /// risk`. The paper's uniform split ([`RiskAllocation::Uniform`]) calls a
    /// schedule with one tight deadline and others with slack not robust,
    /// and a search that believes no schedule is robust ranks by the shortfall
    /// and gives up the makespan.
    fn default() -> Self {
        Objective {
            lambda: 0.0,
            makespan: MakespanMode::Bound,
            allocation: RiskAllocation::Optimized,
            bound: BoundConfig::default(),
        }
    }
}

/// How good a schedule is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Score {
    /// The objective `z1 + lambda * z2`.
    pub z: f64,
    /// The makespan term.
    pub z1: f64,
    /// The diversity term.
    pub z2: f64,
    /// Every deadline within its share.
    pub robust: bool,
    /// Total miss probability beyond the shares (0 when robust).
    pub excess: f64,
    /// How far the deadlines are missed, in standard deviations beyond what
    /// their shares allow ([`shortfall`]; 0 when robust).
    pub shortfall: f64,
    /// Mean of the jobs' nominal finish times: breaks ties between schedules
    /// of equal `z`, so that the search moves along the plateaus of a makespan
    /// towards schedules that free the agents earlier.
    pub tiebreak: f64,
}

/// Shortfalls that differ by less than this many standard deviations
/// compare as equal in [`Score::rank`], so that the objective decides between
/// them.
pub const SHORTFALL_TOLERANCE: f64 = 0.01;

impl Score {
    /// The search's order: robust before not, then (feasibility first) the
    /// smaller shortfall, then smaller `z`, then the smaller exact shortfall
    /// and excess and the tie-break. The shortfall keeps its gradient where
    /// deadlines are missed so far that their miss probabilities are all 1.
    ///
    /// Shortfalls are compared in steps of [`SHORTFALL_TOLERANCE`]: when no
    /// schedule can meet a deadline, many miss it by the same amount to
    /// rounding (its job cannot finish earlier whatever the rest does), and
    /// ranking them by that rounding would never improve the makespan. Steps
    /// (rather than "closer than the tolerance") keep the order transitive.
    pub fn rank(&self, other: &Score) -> Ordering {
        other
            .robust
            .cmp(&self.robust)
            .then(shortfall_step(self.shortfall).total_cmp(&shortfall_step(other.shortfall)))
            .then(self.z.total_cmp(&other.z))
            .then(self.shortfall.total_cmp(&other.shortfall))
            .then(self.excess.total_cmp(&other.excess))
            .then(self.tiebreak.total_cmp(&other.tiebreak))
    }
}

/// What a schedule must beat to enter a full population of robust
/// schedules: the objective and tie-break of its worst member. A schedule
/// whose objective is known to be at least some lower estimate can be
/// screened out before the bound is run when that estimate already loses
/// ([`Threshold::excludes`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Threshold {
    /// The worst member's `z`.
    pub z: f64,
    /// The worst member's tie-break.
    pub tiebreak: f64,
}

impl Threshold {
    /// No threshold: nothing is screened out.
    pub const NONE: Threshold = Threshold {
        z: f64::INFINITY,
        tiebreak: f64::INFINITY,
    };

    /// The threshold that the robust `score` sets.
    pub fn of(score: &Score) -> Threshold {
        Threshold {
            z: score.z,
            tiebreak: score.tiebreak,
        }
    }

    /// Whether some screen is set (a finite `z`).
    pub fn is_set(&self) -> bool {
        self.z.is_finite()
    }

    /// Whether a schedule whose `z` is at least `z_below`, and whose
    /// tie-break is `tiebreak`, cannot rank before the worst member: its `z`
    /// is larger, or it can at best equal that `z` and then loses or ties on
    /// the tie-break. A robust schedule of equal `z` is ranked by the
    /// tie-break alone ([`Score::rank`]; its shortfall and excess are 0), and
    /// a non-robust one ranks after every robust one. The estimate equals
    /// `z` itself where `z1` is the expected-duration makespan (the nominal
    /// pass computes exactly that), and a population converged on one
    /// makespan may then only move along its plateau, which the tie-break is
    /// there for: screening out every child of equal `z` froze it until the
    /// next restart. (The bound's quantile sits a little above the nominal
    /// makespan even without spread, so there ties were never screened out.)
    pub fn excludes(&self, z_below: f64, tiebreak: f64) -> bool {
        z_below > self.z || (z_below == self.z && tiebreak >= self.tiebreak)
    }
}

/// A shortfall in whole steps of [`SHORTFALL_TOLERANCE`] (0 for a robust schedule).
fn shortfall_step(shortfall: f64) -> f64 {
    (shortfall / SHORTFALL_TOLERANCE).floor()
}

/// `z1`: the makespan term, from a bound pass (or the expected-duration pass).
pub fn makespan_term(mode: MakespanMode, plan: &Plan, bound: &BoundSummary) -> f64 {
    match mode {
        MakespanMode::Bound => bound.quantile,
        MakespanMode::Mean => plan.expected_timing().makespan,
    }
}

/// `z2`, the paper's assignment-diversity term, over the choices that exist:
///
/// `z2 = 1 / (n_t * n_a) * sum over shared tasks t of sum over agents a
/// skilled for t of |mean over t's skilled agents of r - r_{a,t}|`,
///
/// where `r_{a,t}` is how often `a` has done `t` (its completed `practice`
/// plus the jobs of `t` this schedule gives it), a *shared* task is one that
/// more than one agent can do, `n_t` counts the shared tasks and `n_a` the
/// agents skilled for at least one of them.
///
/// How this reads the paper (Liu, Natarajan and Gombolay, section
/// "Scheduling with learning curves", the diversity term): the paper writes
/// `1 / (n_t n_a)` over all tasks and agents, and its study has exactly six
/// kits that either person can build and two people, so its normaliser is
/// `1/12`. Taken literally on a cell that also models the robot and its fetch
/// tasks (which no person can take), the sum is the same (a task with one
/// skilled agent adds `|r - r| = 0`) but the normaliser grows to `1/36`, which
/// makes the same trade three times cheaper and left the paper's
/// `lambda = 50` unable to move a kit. Counting only the tasks and agents
/// among which there is a choice keeps the term in the paper's units whatever
/// else the cell models. A problem without a shared task has `z2 = 0`.
pub fn diversity_term(problem: &Problem, schedule: &Schedule) -> f64 {
    diversity_of_lists(problem, schedule.lists())
}

/// The normaliser `n_t * n_a` of [`diversity_term`]: the tasks that more than
/// one agent can do, times the agents skilled for at least one of them (0
/// when no task is shared).
pub fn diversity_choices(problem: &Problem) -> (usize, usize) {
    // Counted once, when the problem is validated: the search reads it for
    // every candidate.
    problem.shared_choices()
}

/// [`diversity_term`] of the schedule that `lists` (indexed by agent)
/// describe, for a search that screens candidates before building them.
pub fn diversity_of_lists(problem: &Problem, lists: &[Vec<crate::ids::JobId>]) -> f64 {
    let (n_shared_tasks, n_choosing_agents) = diversity_choices(problem);
    if n_shared_tasks == 0 || n_choosing_agents == 0 {
        return 0.0;
    }
    let (n_agents, n_tasks) = (problem.agents().len(), problem.tasks().len());
    let mut repetitions = vec![0.0f64; n_agents * n_tasks];
    for (a, list) in lists.iter().enumerate() {
        for &job in list {
            repetitions[a * n_tasks + problem.job(job).task.index()] += 1.0;
        }
    }
    let mut total = 0.0;
    for t in 0..n_tasks {
        let task = TaskId::from_index(t);
        let skilled = problem.skilled_agents(task);
        if skilled.len() < 2 {
            continue;
        }
        let r = |a: AgentId| {
            let practice = problem.skill(a, task).map_or(0, |s| s.practice);
            f64::from(practice) + repetitions[a.index() * n_tasks + t]
        };
        let mean = skilled.iter().map(|&a| r(a)).sum::<f64>() / skilled.len() as f64;
        total += skilled.iter().map(|&a| (mean - r(a)).abs()).sum::<f64>();
    }
    total / (n_shared_tasks * n_choosing_agents) as f64
}

/// Whether the deadlines' miss probabilities (in the bound's modified system,
/// `p_own`, plus the common `charge`) fit the risk, and the total excess.
///
/// The charge is reserved once; the rest of the risk is split by `allocation`
/// over `p_own`, exactly as [`crate::evaluation::finish`] does.
pub fn robustness(
    allocation: RiskAllocation,
    risk: f64,
    charge: f64,
    p_own: &[f64],
) -> (bool, f64) {
    if p_own.is_empty() {
        return (true, 0.0);
    }
    let left = risk - charge;
    if left <= 0.0 {
        return (false, p_own.iter().sum::<f64>() + charge - risk);
    }
    let shares = shares(allocation, left, p_own);
    let excess: f64 = p_own
        .iter()
        .zip(&shares)
        .map(|(p, s)| (p - s).max(0.0))
        .sum();
    (excess == 0.0, excess)
}

/// How far a schedule misses its deadlines, for the search's feasibility
/// first: the sum over deadlines of `max(0, z_share - margin)`, where
/// `margin` is the deadline's margin in standard deviations
/// ([`BoundWorkspace::margin`]) and `z_share` the margin its share of the risk
/// needs (`Phi^-1(1 - share)`, the shares split as [`robustness`] splits
/// them). 0 for a robust schedule. Unlike the miss probabilities it does not
/// saturate: a deadline missed by an hour counts more than one missed by a
/// minute.
pub fn shortfall(
    allocation: RiskAllocation,
    risk: f64,
    charge: f64,
    p_own: &[f64],
    margin: &[f64],
) -> f64 {
    if p_own.is_empty() {
        return 0.0;
    }
    let left = (risk - charge).max(f64::MIN_POSITIVE);
    let shares = shares(allocation, left, p_own);
    shares
        .iter()
        .zip(margin)
        .map(|(&share, &m)| (crate::normal::inverse_sf(share.max(1e-300)) - m).max(0.0))
        .sum()
}

/// Scores schedules, keeping buffers between calls.
#[derive(Clone, Debug, Default)]
pub struct Scorer {
    workspace: BoundWorkspace,
    start: Vec<f64>,
    finish: Vec<f64>,
}

impl Scorer {
    /// Scores a schedule of `problem`.
    pub fn score(
        &mut self,
        problem: &Problem,
        schedule: &Schedule,
        objective: &Objective,
    ) -> Score {
        let plan = Plan::new(problem, schedule);
        self.score_plan(problem, schedule, &plan, objective)
    }

    /// Scores a schedule whose plan is already built.
    pub fn score_plan(
        &mut self,
        problem: &Problem,
        schedule: &Schedule,
        plan: &Plan,
        objective: &Objective,
    ) -> Score {
        self.score_below(problem, schedule, plan, objective, Threshold::NONE)
            .expect("nothing is screened out without a threshold")
    }

    /// Scores a schedule unless its cheap lower estimate of `z` (the nominal
    /// makespan, below the bound's quantile in practice, plus the exact
    /// diversity term) with its tie-break already loses to `threshold`
    /// ([`Threshold::excludes`]): then
    /// `None`, without running the bound. The nominal pass also gives the
    /// tie-break, and its times stay available in [`Scorer::nominal_times`].
    pub fn score_below(
        &mut self,
        problem: &Problem,
        schedule: &Schedule,
        plan: &Plan,
        objective: &Objective,
        threshold: Threshold,
    ) -> Option<Score> {
        let (nominal, tiebreak) =
            plan.nominal_makespan_and_mean_finish(&mut self.start, &mut self.finish);
        let z2 = if objective.lambda == 0.0 {
            0.0
        } else {
            diversity_term(problem, schedule)
        };
        if threshold.excludes(nominal + objective.lambda * z2, tiebreak) {
            return None;
        }
        let needs_bound =
            objective.makespan == MakespanMode::Bound || !problem.deadlines().is_empty();
        let (z1, robust, excess, shortfall) = if needs_bound {
            let summary = self.workspace.run(plan, problem.risk(), &objective.bound);
            let (robust, excess) = robustness(
                objective.allocation,
                problem.risk(),
                summary.charge,
                &self.workspace.p_miss,
            );
            // Only non-robust schedules are ranked by it: among robust ones
            // the objective alone decides, as before.
            let shortfall = if robust {
                0.0
            } else {
                shortfall(
                    objective.allocation,
                    problem.risk(),
                    summary.charge,
                    &self.workspace.p_miss,
                    &self.workspace.margin,
                )
            };
            (
                makespan_term(objective.makespan, plan, &summary),
                robust,
                excess,
                shortfall,
            )
        } else {
            (
                makespan_term(MakespanMode::Mean, plan, &BoundSummary::default()),
                true,
                0.0,
                0.0,
            )
        };
        Some(Score {
            z: z1 + objective.lambda * z2,
            z1,
            z2,
            robust,
            excess,
            shortfall,
            tiebreak,
        })
    }

    /// The bound's workspace after the last score (finish Gaussians, miss bounds).
    pub fn workspace(&self) -> &BoundWorkspace {
        &self.workspace
    }

    /// Slot-indexed start and finish times of the last score's nominal pass
    /// (every duration at its curve mean, clamped).
    pub fn nominal_times(&self) -> (&[f64], &[f64]) {
        (&self.start, &self.finish)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ids::JobId;

    fn problem() -> Problem {
        // Three agents; `carol` cannot do task `u`. Alex has done `t` twice already.
        Problem::from_json(
            r#"{"version": 1,
            "agents": [{"id": "alex", "kind": "human"}, {"id": "bo", "kind": "human"},
                       {"id": "carol", "kind": "robot"}],
            "skills": [
              {"agent": "alex", "task": "t", "c": 10, "k": 5, "beta": 0.5, "sd": 1, "practice": 2},
              {"agent": "bo", "task": "t", "c": 10, "k": 5, "beta": 0.5, "sd": 1},
              {"agent": "carol", "task": "t", "c": 12, "k": 0, "beta": 0, "sd": 0.5},
              {"agent": "alex", "task": "u", "c": 20, "k": 5, "beta": 0.5, "sd": 2},
              {"agent": "bo", "task": "u", "c": 20, "k": 5, "beta": 0.5, "sd": 2}],
            "jobs": [{"id": "t1", "task": "t"}, {"id": "t2", "task": "t"},
                     {"id": "u1", "task": "u"}, {"id": "u2", "task": "u"}]}"#,
        )
        .unwrap()
    }

    #[test]
    fn a_threshold_excludes_what_cannot_rank_before_its_worst_member() {
        let worst = Threshold {
            z: 100.0,
            tiebreak: 50.0,
        };
        // A larger objective loses whatever its tie-break.
        assert!(worst.excludes(100.5, 0.0));
        // A smaller one may win whatever its tie-break.
        assert!(!worst.excludes(99.5, 1e9));
        // At equal objective the tie-break decides; a tie does not enter.
        assert!(!worst.excludes(100.0, 49.9));
        assert!(worst.excludes(100.0, 50.0));
        assert!(worst.excludes(100.0, 50.1));
        // No threshold excludes nothing finite.
        assert!(!Threshold::NONE.is_set());
        assert!(!Threshold::NONE.excludes(1e300, 1e300));
    }

    /// alex: t1, u1; bo: t2, u2; carol: nothing.
    fn split(p: &Problem) -> Schedule {
        Schedule::new(
            p,
            vec![vec![JobId(0), JobId(2)], vec![JobId(1), JobId(3)], vec![]],
        )
        .unwrap()
    }

    #[test]
    fn diversity_matches_a_hand_computation() {
        let p = problem();
        // alex: t1, u1; bo: t2, u2; carol: nothing.
        let s = split(&p);
        // Task t: r = (2 + 1, 1, 0), mean 4/3: |4/3-3| + |4/3-1| + |4/3-0| = 5/3 + 1/3 + 4/3 = 10/3.
        // Task u (carol unskilled): r = (1, 1), mean 1: 0.
        // z2 = (10/3) / (2 tasks * 3 agents) = 10/18.
        assert!((diversity_term(&p, &s) - 10.0 / 18.0).abs() < 1e-12);
        // Everything on alex: t: r = (4, 0, 0), mean 4/3: 8/3 + 4/3 + 4/3 = 16/3;
        // u: r = (2, 0), mean 1: 2. z2 = (16/3 + 2) / 6 = 22/18.
        let all = Schedule::new(
            &p,
            vec![vec![JobId(0), JobId(1), JobId(2), JobId(3)], vec![], vec![]],
        )
        .unwrap();
        assert!((diversity_term(&p, &all) - 22.0 / 18.0).abs() < 1e-12);
    }

    #[test]
    fn diversity_counts_only_the_tasks_and_agents_with_a_choice() {
        // The problem above with a fetch task `f` only the robot can do: the
        // sum is unchanged and so is the normaliser (2 shared tasks, 3 agents
        // able to do one of them), where counting every task would divide by 9.
        let p = Problem::from_json(
            r#"{"version": 1,
            "agents": [{"id": "alex", "kind": "human"}, {"id": "bo", "kind": "human"},
                       {"id": "carol", "kind": "robot"}, {"id": "dan", "kind": "robot"}],
            "skills": [
              {"agent": "alex", "task": "t", "c": 10, "k": 5, "beta": 0.5, "sd": 1, "practice": 2},
              {"agent": "bo", "task": "t", "c": 10, "k": 5, "beta": 0.5, "sd": 1},
              {"agent": "carol", "task": "t", "c": 12, "k": 0, "beta": 0, "sd": 0.5},
              {"agent": "alex", "task": "u", "c": 20, "k": 5, "beta": 0.5, "sd": 2},
              {"agent": "bo", "task": "u", "c": 20, "k": 5, "beta": 0.5, "sd": 2},
              {"agent": "dan", "task": "f", "c": 3, "k": 0, "beta": 0, "sd": 0.1}],
            "jobs": [{"id": "t1", "task": "t"}, {"id": "t2", "task": "t"},
                     {"id": "u1", "task": "u"}, {"id": "u2", "task": "u"},
                     {"id": "f1", "task": "f"}]}"#,
        )
        .unwrap();
        assert_eq!(diversity_choices(&p), (2, 3));
        let s = Schedule::new(
            &p,
            vec![
                vec![JobId(0), JobId(2)],
                vec![JobId(1), JobId(3)],
                vec![],
                vec![JobId(4)],
            ],
        )
        .unwrap();
        assert!((diversity_term(&p, &s) - 10.0 / 18.0).abs() < 1e-12);
        // Nothing shared: no choice, no term.
        let alone = Problem::from_json(
            r#"{"version": 1, "agents": [{"id": "a", "kind": "human"}, {"id": "b", "kind": "human"}],
            "skills": [{"agent": "a", "task": "t", "c": 10, "k": 5, "beta": 0.5, "sd": 1},
                       {"agent": "b", "task": "u", "c": 10, "k": 5, "beta": 0.5, "sd": 1}],
            "jobs": [{"id": "t1", "task": "t"}, {"id": "u1", "task": "u"}]}"#,
        )
        .unwrap();
        let s = Schedule::new(&alone, vec![vec![JobId(0)], vec![JobId(1)]]).unwrap();
        assert_eq!(diversity_choices(&alone), (0, 0));
        assert_eq!(diversity_term(&alone, &s), 0.0);
    }

    #[test]
    fn on_the_lego_cell_the_normaliser_is_the_papers() {
        let cell = Problem::from_json(include_str!("../../../../examples/lego-cell.json")).unwrap();
        // Six kits either person can build, two people: the paper's 1/12.
        assert_eq!(diversity_choices(&cell), (6, 2));
    }

    #[test]
    fn the_objective_adds_lambda_times_diversity() {
        let p = problem();
        let s = split(&p);
        let mut scorer = Scorer::default();
        let plain = scorer.score(&p, &s, &Objective::default());
        let weighted = scorer.score(
            &p,
            &s,
            &Objective {
                lambda: 30.0,
                ..Objective::default()
            },
        );
        assert_eq!(plain.z, plain.z1);
        assert!((weighted.z - (weighted.z1 + 30.0 * 10.0 / 18.0)).abs() < 1e-9);
        assert_eq!(weighted.z1, plain.z1);
    }

    #[test]
    fn robustness_reserves_the_charge_once() {
        // Two deadlines at 1% each in the modified system, a 1% charge, risk 5%:
        // uniform shares of the remaining 4% are 2% each: robust.
        assert_eq!(
            robustness(RiskAllocation::Uniform, 0.05, 0.01, &[0.01, 0.01]),
            (true, 0.0)
        );
        // 3% and 0.5%: uniform misses the first by 1%, optimized fits both.
        let (robust, excess) = robustness(RiskAllocation::Uniform, 0.05, 0.01, &[0.03, 0.005]);
        assert!(!robust && (excess - 0.01).abs() < 1e-12);
        assert!(robustness(RiskAllocation::Optimized, 0.05, 0.01, &[0.03, 0.005]).0);
        // A charge above the risk leaves nothing.
        assert!(!robustness(RiskAllocation::Optimized, 0.05, 0.06, &[0.0]).0);
        assert_eq!(
            robustness(RiskAllocation::Uniform, 0.05, 0.0, &[]),
            (true, 0.0)
        );
    }

    #[test]
    fn robust_schedules_rank_first_then_by_shortfall_then_by_objective() {
        let s = |z, robust, excess| Score {
            z,
            z1: z,
            z2: 0.0,
            robust,
            excess,
            shortfall: excess,
            tiebreak: 0.0,
        };
        assert_eq!(
            s(100.0, true, 0.0).rank(&s(10.0, false, 0.1)),
            Ordering::Less
        );
        assert_eq!(
            s(10.0, false, 0.2).rank(&s(100.0, false, 0.1)),
            Ordering::Greater
        );
        assert_eq!(s(10.0, true, 0.0).rank(&s(20.0, true, 0.0)), Ordering::Less);
        // Among schedules that miss, the smaller shortfall wins even where
        // both miss with probability 1.
        let far = Score {
            shortfall: 9.0,
            ..s(10.0, false, 0.95)
        };
        let near = Score {
            shortfall: 2.0,
            ..s(50.0, false, 0.95)
        };
        assert_eq!(near.rank(&far), Ordering::Less);
        // Shortfalls within a step of the tolerance compare on the
        // objective: the shorter makespan wins although it misses by a
        // hair more.
        let shorter = Score {
            shortfall: 3.0 + 0.3 * SHORTFALL_TOLERANCE,
            ..s(1800.0, false, 0.02)
        };
        let longer = Score {
            shortfall: 3.0,
            ..s(2900.0, false, 0.02)
        };
        assert_eq!(shorter.rank(&longer), Ordering::Less);
        // A whole step more is worse, whatever the objective.
        let worse = Score {
            shortfall: 3.0 + 1.5 * SHORTFALL_TOLERANCE,
            ..s(1000.0, false, 0.02)
        };
        assert_eq!(worse.rank(&longer), Ordering::Greater);
        // Equal objectives fall back on the exact shortfall.
        let hair = Score {
            shortfall: 3.0 + 0.3 * SHORTFALL_TOLERANCE,
            ..s(2900.0, false, 0.02)
        };
        assert_eq!(longer.rank(&hair), Ordering::Less);
    }

    #[test]
    fn the_shortfall_counts_standard_deviations_beyond_the_share_and_does_not_saturate() {
        // One deadline, the whole risk 0.05 its share: z_share = 1.645.
        let z = crate::normal::inverse_sf(0.05);
        let met = shortfall(RiskAllocation::Uniform, 0.05, 0.0, &[0.01], &[3.0]);
        assert_eq!(met, 0.0);
        let near = shortfall(RiskAllocation::Uniform, 0.05, 0.0, &[0.5], &[0.0]);
        assert!((near - z).abs() < 1e-12, "{near}");
        // Missed by 20 and by 40 sd: both miss with probability 1, and the
        // shortfall still tells them apart.
        let far = shortfall(RiskAllocation::Uniform, 0.05, 0.0, &[1.0], &[-20.0]);
        let farther = shortfall(RiskAllocation::Uniform, 0.05, 0.0, &[1.0], &[-40.0]);
        assert!((far - (z + 20.0)).abs() < 1e-9);
        assert!(farther > far);
        assert_eq!(shortfall(RiskAllocation::Uniform, 0.05, 0.0, &[], &[]), 0.0);
    }

    #[test]
    fn a_workspace_margin_is_the_deadlines_slack_in_standard_deviations() {
        let problem = crate::model::Problem::from_json(
            r#"{"version": 1, "risk": 0.05,
                "agents": [{"id": "a", "kind": "human"}],
                "skills": [{"agent": "a", "task": "t", "c": 100, "k": 0, "beta": 0, "sd": 10}],
                "jobs": [{"id": "j", "task": "t"}],
                "deadlines": [{"job": "j", "by": 80}]}"#,
        )
        .unwrap();
        let schedule = crate::search::greedy::earliest_deadline_first(&problem);
        let mut scorer = Scorer::default();
        let score = scorer.score(&problem, &schedule, &Objective::default());
        assert!(!score.robust);
        // The finish is N(100, 10^2): a margin of -2 sd against 80 s.
        let margin = scorer.workspace().margin[0];
        assert!((margin + 2.0).abs() < 1e-9, "{margin}");
        let z = crate::normal::inverse_sf(0.05);
        assert!(
            (score.shortfall - (z + 2.0)).abs() < 1e-6,
            "{}",
            score.shortfall
        );
    }
}
