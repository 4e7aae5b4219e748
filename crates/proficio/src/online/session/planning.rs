//! Planning a round: the exploiting schedule (the search with `lambda = 0`),
//! the strategy's own when it explores (a diversity weight, or posterior
//! sampling over the rounds that remain), the jobs exploring moved, and what
//! the round's schedule is expected to achieve. Every search is bounded by
//! generations and seeded from the session's seed, so that the same session
//! gives the same schedules.

use std::time::Duration;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::across_tasks::informed_states;
use super::document::with_skills;
use super::{Expected, RoundEntry, Session, Settings};
use crate::Method;
use crate::evaluation::{EvaluateOptions, deadlines_at_risk, evaluate};
use crate::format::SkillEntry;
use crate::ids::JobId;
use crate::learning::{self, PosteriorConfig};
use crate::model::Problem;
use crate::schedule::Schedule;
use crate::search::evolution::{Evolution, Limits, SearchProblem, run};
use crate::search::greedy::earliest_deadline_first;
use crate::search::objective::{Objective, Scorer};
use crate::timing::Plan;

/// A seed for one purpose of one round, from the session's seed (SplitMix64
/// finaliser, so nearby seeds and rounds give unrelated streams).
pub(super) fn round_seed(seed: u64, round: u32, purpose: u64) -> u64 {
    let mut z = seed
        ^ (u64::from(round).wrapping_mul(0x9E37_79B9_7F4A_7C15))
        ^ purpose.wrapping_mul(0xD1B5_4A32_D192_ED69);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

pub(super) const SEARCH_SEED: u64 = 1;
const THOMPSON_SEED: u64 = 2;

/// The most jobs that the rounds a posterior sample is planned over may have.
pub const MAX_HORIZON_JOBS: usize = 240;
pub(super) const REPLAN_SEED: u64 = 3;

impl Session {
    /// The exploiting schedule of round `round` for the current estimates: the
    /// search with `lambda = 0` and the round's search seed, which every
    /// round's `explored` is measured against.
    pub(super) fn exploiting_schedule(&self, round: u32) -> Schedule {
        let seed = round_seed(self.file.seed, round, SEARCH_SEED);
        search(&self.problem, 0.0, &self.file.settings, seed)
    }

    /// The entry of an open round that runs `schedule`, searched with
    /// `lambda`, against the exploiting schedule `exploit`: it explores, and
    /// the robot says so, exactly when some job moved.
    pub(super) fn round_entry(
        &self,
        round: u32,
        schedule: &Schedule,
        exploit: &Schedule,
        lambda: f64,
    ) -> RoundEntry {
        let explored = moved_jobs(&self.problem, schedule, exploit);
        let explore = !explored.is_empty();
        RoundEntry {
            round,
            explore,
            explored,
            lambda,
            announcement: crate::online::strategy::announcement(round, explore).into(),
            expected: expected(&self.problem, schedule),
            schedule: schedule.to_file(&self.problem),
            replans: 0,
            planned: None,
            times: None,
            makespan: None,
        }
    }

    /// Plans round `round` on the current skills: the exploiting schedule,
    /// and the strategy's own when it explores (a diversity weight, or
    /// posterior sampling), judged against it. Returns the round's entry and
    /// its schedule.
    pub(super) fn plan_round(&self, round: u32) -> (RoundEntry, Schedule) {
        let rounds = self.file.rounds;
        let mode = self
            .strategy
            .mode_with(round, rounds, self.file.settings.lambda);
        let lambda = mode.paper_lambda * self.file.lambda_scale;
        let settings = &self.file.settings;
        let search_seed = round_seed(self.file.seed, round, SEARCH_SEED);
        // The exploiting schedule: the reference of `explored`, the round's own
        // unless the strategy explores, and the fallback (and starting point)
        // of posterior sampling.
        let exploit = self.exploiting_schedule(round);
        let (schedule, lambda) = if mode.temperature > 0.0 {
            let mut rng =
                ChaCha8Rng::seed_from_u64(round_seed(self.file.seed, round, THOMPSON_SEED));
            let drawn = self.drawn_skills(mode.temperature, &mut rng);
            let candidate =
                self.posterior_sample_schedule(drawn, &exploit, rounds - round + 1, search_seed);
            // A drawn schedule that misses a deadline under the estimates gives way
            // to the exploiting one when that one meets them.
            let mut scorer = Scorer::default();
            let objective = Objective::default();
            let drawn_robust = scorer.score(&self.problem, &candidate, &objective).robust;
            if drawn_robust || !scorer.score(&self.problem, &exploit, &objective).robust {
                (candidate, 0.0)
            } else {
                (exploit.clone(), 0.0)
            }
        } else if lambda > 0.0 {
            (search(&self.problem, lambda, settings, search_seed), lambda)
        } else {
            (exploit.clone(), 0.0)
        };
        let entry = self.round_entry(round, &schedule, &exploit, lambda);
        (entry, schedule)
    }

    /// The fastest schedule of this round for drawn skills, over the `horizon`
    /// rounds that remain ([`crate::online::horizon::unroll`]): the first of the
    /// copies' schedules, which weighs what this round's practice is worth in
    /// the later ones. The search starts from `exploit` repeated in every
    /// round, so that it departs from exploiting only where the draw says it
    /// pays. The horizon is shortened so that the copies have at most
    /// [`MAX_HORIZON_JOBS`] jobs.
    fn posterior_sample_schedule(
        &self,
        drawn: Vec<SkillEntry>,
        exploit: &Schedule,
        horizon: u32,
        seed: u64,
    ) -> Schedule {
        let n = self.problem.jobs().len().max(1);
        let horizon = horizon.min((MAX_HORIZON_JOBS / n).max(1) as u32).max(1);
        let round = with_skills(&self.file.template, &drawn);
        let unrolled = Problem::from_file(crate::online::horizon::unroll(&round, horizon))
            .expect("copies of a valid round are valid");
        let repeated: Vec<Vec<JobId>> = exploit
            .lists()
            .iter()
            .map(|list| {
                (0..horizon as usize)
                    .flat_map(|k| {
                        list.iter()
                            .map(move |j| JobId::from_index(j.index() + k * n))
                    })
                    .collect()
            })
            .collect();
        let start = Schedule::new(&unrolled, repeated)
            .expect("a round's schedule repeated is valid for its copies");
        let best = search_from(&unrolled, 0.0, &self.file.settings, seed, start, Vec::new());
        // Copy 1's jobs keep the template's indices; they come first in each list.
        let lists = best
            .lists()
            .iter()
            .map(|list| list.iter().copied().filter(|j| j.index() < n).collect())
            .collect();
        Schedule::new(&self.problem, lists).expect("copy 1 of a valid unrolled schedule is valid")
    }

    /// Each person's skills with their learning curves drawn from their
    /// posterior, the draw's deviation from the estimate scaled by
    /// `sqrt(temperature)` (in `ln (c, k, beta)`). Flat curves keep their estimate.
    fn drawn_skills(&self, temperature: f64, rng: &mut ChaCha8Rng) -> Vec<SkillEntry> {
        let mut skills = self.file.skills.clone();
        let states = informed_states(
            &self.file.template,
            &self.file.skills,
            &self.file.settings.person_effect,
        );
        let posterior = PosteriorConfig::default();
        let scale = temperature.clamp(0.0, 1.0).sqrt();
        for (entry, state) in skills.iter_mut().zip(states) {
            let Some(state) = state else {
                continue;
            };
            let sample = learning::Posterior::new(&state.population, &state.history, &posterior);
            let u: f64 = rng.random();
            let mut acc = 0.0;
            let mut pick = sample.particles.len() - 1;
            for (j, w) in sample.weights.iter().enumerate() {
                acc += w;
                if u < acc {
                    pick = j;
                    break;
                }
            }
            let mean_log = sample
                .particles
                .iter()
                .zip(&sample.weights)
                .map(|(t, &w)| t.map(f64::ln) * w)
                .sum::<nalgebra::Vector3<f64>>();
            let drawn = sample.particles[pick].map(f64::ln) - mean_log;
            let estimate = [entry.c, entry.k, entry.beta];
            let [c, k, beta] = std::array::from_fn(|d| {
                if estimate[d] > 0.0 {
                    (estimate[d].ln() + scale * drawn[d]).exp()
                } else {
                    estimate[d]
                }
            });
            if c.is_finite() && k.is_finite() && beta.is_finite() {
                (entry.c, entry.k, entry.beta) = (c, k, beta);
            }
        }
        skills
    }
}

/// The names of the jobs that `schedule` gives to another agent than
/// `reference` does, in job order.
pub fn moved_jobs(problem: &Problem, schedule: &Schedule, reference: &Schedule) -> Vec<String> {
    (0..problem.jobs().len())
        .map(JobId::from_index)
        .filter(|&j| schedule.agent_of(j) != reference.agent_of(j))
        .map(|j| problem.job(j).name.clone())
        .collect()
}

/// The best schedule of a search from the earliest-deadline-first start.
pub(super) fn search(problem: &Problem, lambda: f64, settings: &Settings, seed: u64) -> Schedule {
    let start = earliest_deadline_first(problem);
    search_from(problem, lambda, settings, seed, start, Vec::new())
}

/// The best schedule of a search from `start`, with `pinned` jobs kept in place.
pub(super) fn search_from(
    problem: &Problem,
    lambda: f64,
    settings: &Settings,
    seed: u64,
    start: Schedule,
    pinned: Vec<JobId>,
) -> Schedule {
    let search_problem = SearchProblem {
        problem,
        objective: Objective {
            lambda,
            ..Objective::default()
        },
        pinned,
    };
    let mut method = Evolution {
        population: settings.population,
        offspring: 2 * settings.population,
        ..Evolution::default()
    };
    let limits = Limits {
        generations: Some(settings.generations),
        time: settings.time_limit.map(Duration::from_secs_f64),
    };
    run(
        &mut method,
        &search_problem,
        start,
        seed,
        limits,
        &mut |_| {},
    )
    .best
    .schedule
}

/// What a schedule is expected to achieve under a problem's estimates.
fn expected(problem: &Problem, schedule: &Schedule) -> Expected {
    let plan = Plan::new(problem, schedule);
    // The search's own score gives the quantile and robustness with one pass
    // of the bound. A whole evaluation would add the bounds of the makespan's
    // mean and sd (milliseconds of integration), which a round does not
    // report; it is run only to say which deadlines are at risk.
    let objective = Objective::default();
    let score = Scorer::default().score_plan(problem, schedule, &plan, &objective);
    let at_risk = if score.robust {
        Vec::new()
    } else {
        // Split as the search split it, so that the deadlines said to be at
        // risk are those its score missed.
        let options = EvaluateOptions {
            allocation: objective.allocation,
            ..EvaluateOptions::default()
        };
        let evaluation = evaluate(problem, &plan, Method::Bound, &options);
        deadlines_at_risk(problem, &plan, &evaluation, &options.bound)
    };
    Expected {
        makespan: plan.expected_timing().makespan,
        quantile: score.z1.is_finite().then_some(score.z1),
        robust: score.robust,
        at_risk,
    }
}
