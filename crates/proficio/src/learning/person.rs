//! Learning across tasks: a person effect shared by all of a person's tasks,
//! so that what was seen of a person at some tasks informs the prior of their
//! other tasks, above all the tasks they have not tried yet.
//!
//! # Model
//!
//! Each task `t` has its population prior `phi_t = ln (c, k, beta) ~ N(mu_t,
//! Sigma_t)` ([`PopulationPrior`]). Write `Sigma_t = L_t L_t'` (Cholesky, in
//! the order `c, k, beta`) and `u_t = L_t^-1 (phi_t - mu_t) ~ N(0, I)`, a
//! person's *whitened* deviation from the average person at task `t`: `u_t[0]`
//! is `ln c` standardised by the task's between-person sd, `u_t[1]` the part of
//! `ln k` that `ln c` does not explain, standardised, and `u_t[2]` likewise for
//! `ln beta`. The person effect is a factor `w ~ N(0, I)` of the person, common
//! to all their tasks:
//!
//! ```text
//! u_t = A w + N eta_t,   A = diag(sqrt(a)),  N = diag(sqrt(1 - a)),  eta_t ~ N(0, I)
//! ```
//!
//! independently across tasks, with `a` = [`PersonEffect::share`]. Every task's
//! prior is unchanged (`Var(u_t) = A^2 + N^2 = I`), and `a_j` is the correlation
//! of a person's `u_{s,j}` and `u_{t,j}` at two different tasks, the share of
//! the between-person variance common to all tasks. Whitening (rather than
//! dividing by the sds alone) keeps the model valid whatever a task's
//! correlations of `ln c, ln k, ln beta`: a shared factor on correlated
//! standardised parameters can ask for a negative residual variance. In the
//! generator, and in the pilot data, the correlations are small and the two
//! coincide.
//!
//! # What one task says about the person
//!
//! A person's observations `y_s` at task `s` enter through the Laplace
//! approximation of their posterior under the task's prior ([`map_fit`]): mode
//! `phi_s`, Gauss-Newton information `H_s` of the data (the fit's information
//! minus the prior precision, computed directly). In whitened coordinates the
//! posterior is `N(m_s, (I + J_s)^-1)` with `m_s = L_s^-1 (phi_s - mu_s)` and
//! `J_s = L_s' H_s L_s`; dividing out the prior `N(0, I)` leaves the likelihood
//! as a Gaussian potential `exp(-u' J_s u / 2 + u' h_s)`, `h_s = (I + J_s) m_s`
//! (this needs no inverse of `J_s`, which is singular when, say, `k` and `beta`
//! cannot be told apart yet).
//!
//! Integrating `u_s = v + N eta_s` over `eta_s` (with `v = A w`, `M = N^2`,
//! `B_s = N J_s N`) turns the potential into one of `v`:
//!
//! ```text
//! J'_s = N^-1 (I - (I + B_s)^-1) N^-1,   h'_s = N^-1 (I + B_s)^-1 N h_s
//! ```
//!
//! (the information form of `y | v ~ N(v, M + J_s^-1)`), times the constant
//! `|I + B_s|^-1/2 exp(h'_s N (I + B_s)^-1 N h_s / 2)`. The person factor's
//! posterior is then Gaussian with precision `P = I + sum_s A J'_s A` and mean
//! `m_w = P^-1 sum_s A h'_s`.
//!
//! # The informed prior
//!
//! At the target task `t` (none of whose observations are among the `others`),
//! `u_t | data ~ N(A m_w, A P^-1 A + M)`, so
//!
//! ```text
//! log_mean' = mu_t + L_t A m_w,   log_covariance' = L_t (A P^-1 A + M) L_t'
//! ```
//!
//! which is positive definite because `M` is (every share is below 1). The
//! noise sd is the task's. [`PersonEffect::informed_prior`] returns this; a
//! person's own observations of the target task then enter through the
//! posterior as before. The covariance shrinks from `Sigma_t` towards `L_t M
//! L_t'` as the person's other tasks pin `w` down; the mean moves by the shared
//! part of what was seen.
//!
//! # Estimating the shares
//!
//! [`PersonEffect::estimate`] maximises the approximate marginal likelihood of
//! the population data over `a` in `[0, 0.95]^3`. Per person seen at two or
//! more tasks, with the potentials above, the log-likelihood is, up to a term
//! free of `a`,
//!
//! ```text
//! sum_s [ -ln|I + B_s| / 2 + h_s' N (I + B_s)^-1 N h_s / 2 ] - ln|P| / 2 + g' P^-1 g / 2,   g = sum_s A h'_s
//! ```
//!
//! (coordinate-wise, a coarse grid then golden-section search, repeated until
//! the shares settle). With `a = 0` the person's tasks are independent, and the
//! term is each task's own marginal likelihood. This is better than the
//! covariance of people's fitted deviations across tasks: those are posterior
//! modes, shrunk towards the task mean, so their covariance over the task's
//! between-person variance is about the share times the product of the two
//! fits' reliabilities (the share of a mode's variance that is not fitting
//! noise, well below 1 for `k` and `beta` after a few repetitions); the
//! marginal likelihood accounts for how well each fit is determined, and its
//! approximation is the one [`PersonEffect::informed_prior`] uses.
//!
//! Flat curves (robots, `k = 0`) are not people's curves and carry no person
//! effect: callers pass only people's skills. Everything here is deterministic.
//!
//! # Measured
//!
//! The error of the predicted mean of a person's first repetition of a task
//! they have not tried, after 3 repetitions of each of 5 other tasks
//! (`tests/learning.rs`, `learning_across_tasks_*`): with the generator's
//! people (task priors and shares fitted from a generated pilot of 30 people
//! doing 6 repetitions of 6 tasks), the RMSE against the true `c + k` falls
//! from 11.9 s to 8.9 s (-26%); with people drawn around the bundled pilot's
//! priors with share 0.7 (the simulated study's setting, the shares estimated
//! from a simulated pilot of 20 people), from 17.3 s to 11.8 s (-32%). With the
//! same people shuffled across tasks (no person effect), or share 0, the
//! estimated shares of `c` and `k` are about 0 and the error is unchanged
//! (+0.1% and 0%). The gain depends on the task priors: their mean and
//! spread scale the person's shift at each task, and priors fitted from a
//! small pilot are noisy (with exact priors the generator's people gain about 34%,
//! with a pilot of 20 people doing 5 repetitions about 18%).

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::curve;
use super::posterior::{Sample, map_fit};
use super::prior::{MIN_PEOPLE, PopulationData, PopulationPrior, TaskPrior};

/// The largest share [`PersonEffect::estimate`] gives, and the largest that
/// [`PersonEffect::informed_prior`] uses: each task keeps some of its own
/// between-person spread.
pub const MAX_SHARE: f64 = 0.95;

/// The share of the between-person variance of `ln c`, `ln k`, `ln beta` (in
/// the whitened coordinates of the module documentation) that is common to
/// all of a person's tasks.
///
/// ```
/// use nalgebra::{Matrix3, Vector3};
/// use proficio::learning::{PersonEffect, PopulationPrior, Sample};
///
/// let prior = |c: f64, k: f64| PopulationPrior {
///     log_mean: Vector3::new(c.ln(), k.ln(), 0.4f64.ln()),
///     log_covariance: Matrix3::from_diagonal(&Vector3::new(0.03, 0.05, 0.05)),
///     noise_sd: 5.0,
///     people: 30,
/// };
/// let (weld, paint) = (prior(60.0, 40.0), prior(80.0, 30.0));
/// // 30% slower than the average person at painting, three times.
/// let seen: Vec<Sample> = (0..3)
///     .map(|p| Sample { p: p as f64, y: 1.3 * (80.0 + 30.0 * (-0.4 * p as f64).exp()) })
///     .collect();
/// let informed = PersonEffect::generator_default().informed_prior(&weld, &[(&paint, &seen)]);
/// assert!(informed.log_mean[0] > weld.log_mean[0]);
/// assert!(informed.log_covariance[(0, 0)] < weld.log_covariance[(0, 0)]);
/// assert_eq!(PersonEffect::NONE.informed_prior(&weld, &[(&paint, &seen)]), weld);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PersonEffect {
    /// Shares of `c`, `k`, `beta`, each in `[0, 1)`; values outside
    /// `[0, MAX_SHARE]` are clamped when used (NaN counts as 0).
    pub share: [f64; 3],
}

impl Default for PersonEffect {
    fn default() -> Self {
        PersonEffect::NONE
    }
}

/// What one task's observations say about a person's whitened deviation `u`
/// there: the likelihood as the potential `exp(-u' j u / 2 + u' h)`.
#[derive(Clone, Copy, Debug)]
struct Evidence {
    j: Matrix3<f64>,
    h: Vector3<f64>,
}

/// The Cholesky factor of a usable prior's covariance.
fn prior_factor(prior: &PopulationPrior) -> Option<Matrix3<f64>> {
    let usable = prior.log_mean.iter().all(|x| x.is_finite())
        && prior.noise_sd.is_finite()
        && prior.noise_sd > 0.0
        && curve::is_positive_definite(&prior.log_covariance);
    if !usable {
        return None;
    }
    curve::symmetrize(&prior.log_covariance)
        .cholesky()
        .map(|ch| ch.l())
}

/// The likelihood potential of a history under its task's prior (module
/// documentation); `None` without observations or with an unusable prior.
fn evidence(prior: &PopulationPrior, history: &[Sample]) -> Option<Evidence> {
    if history.is_empty()
        || history
            .iter()
            .any(|s| !(s.p.is_finite() && s.y.is_finite()))
    {
        return None;
    }
    let l = prior_factor(prior)?;
    let fit = map_fit(prior, history);
    let theta = fit.theta();
    let inv_noise = 1.0 / (prior.noise_sd * prior.noise_sd);
    let mut data = Matrix3::zeros();
    for s in history {
        let g = curve::log_gradient(&theta, s.p);
        data += (g * g.transpose()) * inv_noise;
    }
    let j = curve::symmetrize(&(l.transpose() * data * l));
    let m = l.solve_lower_triangular(&(fit.phi - prior.log_mean))?;
    let h = (Matrix3::identity() + j) * m;
    (j.iter().all(|x| x.is_finite()) && h.iter().all(|x| x.is_finite()))
        .then_some(Evidence { j, h })
}

/// The person factor's posterior from a person's evidences, and (for the
/// estimate) their log marginal likelihood up to a term free of the shares.
struct Factor {
    /// Precision `P` of `w`.
    precision: Matrix3<f64>,
    /// `P^-1`.
    covariance: Matrix3<f64>,
    /// Posterior mean of `w`.
    mean: Vector3<f64>,
    /// The log marginal likelihood (module documentation).
    log_likelihood: f64,
}

fn factor(share: &[f64; 3], evidences: &[Evidence]) -> Option<Factor> {
    let a = Vector3::from_fn(|i, _| share[i].sqrt());
    let n = Vector3::from_fn(|i, _| (1.0 - share[i]).sqrt());
    let a_diag = Matrix3::from_diagonal(&a);
    let n_diag = Matrix3::from_diagonal(&n);
    let n_inv = Matrix3::from_diagonal(&n.map(|x| 1.0 / x));
    let mut precision = Matrix3::identity();
    let mut g = Vector3::zeros();
    let mut log_likelihood = 0.0;
    for e in evidences {
        let b = curve::symmetrize(&(n_diag * e.j * n_diag));
        let ch = (Matrix3::identity() + b).cholesky()?;
        let inv = curve::symmetrize(&ch.inverse());
        let j_v = curve::symmetrize(&(n_inv * (Matrix3::identity() - inv) * n_inv));
        let nh = n_diag * e.h;
        let h_v = n_inv * (inv * nh);
        precision += a_diag * j_v * a_diag;
        g += a_diag * h_v;
        let log_det = 2.0 * (0..3).map(|i| ch.l()[(i, i)].ln()).sum::<f64>();
        log_likelihood += -0.5 * log_det + 0.5 * nh.dot(&(inv * nh));
    }
    let precision = curve::symmetrize(&precision);
    let ch = precision.cholesky()?;
    let covariance = curve::symmetrize(&ch.inverse());
    let mean = ch.solve(&g);
    let log_det = 2.0 * (0..3).map(|i| ch.l()[(i, i)].ln()).sum::<f64>();
    log_likelihood += -0.5 * log_det + 0.5 * g.dot(&mean);
    log_likelihood.is_finite().then_some(Factor {
        precision,
        covariance,
        mean,
        log_likelihood,
    })
}

fn clamp_share(x: f64) -> f64 {
    if x.is_nan() {
        0.0
    } else {
        x.clamp(0.0, MAX_SHARE)
    }
}

/// Golden-section steps of each one-dimensional refinement (the bracket
/// shrinks to `0.618^14`, about 1e-3 of its width).
const GOLDEN_STEPS: usize = 14;

/// Half-width of the bracket of the sweeps after the first.
const REFINE_WIDTH: f64 = 0.02;

/// The grid step of each coordinate's coarse search.
const GRID_STEP: f64 = 0.05;

/// Most coordinate sweeps of the estimate.
const MAX_SWEEPS: usize = 8;

impl PersonEffect {
    /// No sharing: every task is learned on its own, today's behaviour exactly.
    pub const NONE: PersonEffect = PersonEffect { share: [0.0; 3] };

    /// A person effect as front ends spell it: `generator` (the generator's
    /// shares), `none`, or three shares `C,K,BETA` in `[0, MAX_SHARE]`. The
    /// error says what was expected.
    pub fn from_text(text: &str) -> Result<PersonEffect, String> {
        match text.trim() {
            "generator" => return Ok(PersonEffect::generator_default()),
            "none" => return Ok(PersonEffect::NONE),
            _ => {}
        }
        let shares: Vec<f64> = text
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| {
                format!("must be `generator`, `none` or three shares C,K,BETA, found `{text}`")
            })?;
        match shares[..] {
            [c, k, beta] if [c, k, beta].iter().all(|x| (0.0..=MAX_SHARE).contains(x)) => {
                Ok(PersonEffect {
                    share: [c, k, beta],
                })
            }
            _ => Err(format!(
                "needs three shares in [0, {MAX_SHARE}], found `{text}`"
            )),
        }
    }

    /// The generator's own shares ([`crate::generate`]): a human's parameter at
    /// a task is the task's component times `1 + agent + pair`, with agent
    /// components of sd 0.15, 0.20, 0.20 (for `c`, `k`, `beta`) shared by all
    /// the person's tasks and pair components of sd 0.10. On the log scale
    /// (`ln (1 + x) ~ x`), the shares are agent variance over agent plus pair
    /// variance: `0.15^2 / (0.15^2 + 0.10^2) = 0.692` for `c` and `0.20^2 /
    /// (0.20^2 + 0.10^2) = 0.8` for `k` and `beta`. The generator's components
    /// are independent across parameters, so its whitened and standardised
    /// deviations coincide.
    pub fn generator_default() -> PersonEffect {
        let share = |agent: f64, pair: f64| agent * agent / (agent * agent + pair * pair);
        PersonEffect {
            share: [share(0.15, 0.10), share(0.20, 0.10), share(0.20, 0.10)],
        }
    }

    /// Whether no share is positive (the effect changes nothing).
    pub fn is_none(&self) -> bool {
        self.share.iter().all(|&x| clamp_share(x) == 0.0)
    }

    fn clamped(&self) -> [f64; 3] {
        self.share.map(clamp_share)
    }

    /// The shares estimated from population data (a population CSV with
    /// several tasks of the same people, [`super::prior::parse_population_csv`])
    /// and each task's fitted prior ([`super::prior::fit_task_prior`]; matched
    /// to the data's tasks by name, tasks without one are left out): the
    /// maximum of the approximate marginal likelihood over `[0, MAX_SHARE]^3`
    /// (module documentation). People are matched across tasks by name; only
    /// people seen at two or more tasks inform it. [`PersonEffect::NONE`] with
    /// fewer than two tasks, or fewer than [`MIN_PEOPLE`] people seen at two or
    /// more. Shares are rounded to 1e-4 (about what the search resolves).
    pub fn estimate(data: &PopulationData, priors: &[TaskPrior]) -> PersonEffect {
        let tasks: Vec<_> = data
            .tasks
            .iter()
            .filter_map(|t| {
                priors
                    .iter()
                    .find(|p| p.task == t.name)
                    .map(|p| (t, &p.population))
            })
            .collect();
        if tasks.len() < 2 {
            return PersonEffect::NONE;
        }
        // Each person's evidences, people in order of first appearance.
        let mut people: Vec<Vec<Evidence>> = Vec::new();
        let mut index = std::collections::HashMap::new();
        for (task, prior) in &tasks {
            for person in &task.people {
                let history: Vec<Sample> = person
                    .durations
                    .iter()
                    .map(|&(p, y)| Sample { p: f64::from(p), y })
                    .collect();
                let Some(e) = evidence(prior, &history) else {
                    continue;
                };
                let i = *index.entry(person.name.as_str()).or_insert_with(|| {
                    people.push(Vec::new());
                    people.len() - 1
                });
                people[i].push(e);
            }
        }
        people.retain(|e| e.len() >= 2);
        if people.len() < MIN_PEOPLE {
            return PersonEffect::NONE;
        }
        let log_likelihood = |share: &[f64; 3]| -> f64 {
            people
                .iter()
                .map(|e| factor(share, e).map_or(f64::NEG_INFINITY, |f| f.log_likelihood))
                .sum()
        };
        let mut share = [0.0; 3];
        let mut best = log_likelihood(&share);
        for sweep in 0..MAX_SWEEPS {
            let before = share;
            for j in 0..3 {
                let at = |x: f64, share: &[f64; 3]| {
                    let mut s = *share;
                    s[j] = x;
                    log_likelihood(&s)
                };
                let (mut x_best, mut v_best) = (share[j], best);
                // The first sweep searches a coarse grid, later ones refine
                // around the current shares.
                let width = if sweep == 0 {
                    let steps = (MAX_SHARE / GRID_STEP).round() as usize;
                    for g in 0..=steps {
                        let x = (g as f64 * GRID_STEP).min(MAX_SHARE);
                        let v = at(x, &share);
                        if v > v_best {
                            (x_best, v_best) = (x, v);
                        }
                    }
                    GRID_STEP
                } else {
                    REFINE_WIDTH
                };
                let (mut lo, mut hi) = ((x_best - width).max(0.0), (x_best + width).min(MAX_SHARE));
                let r = 0.5 * (5f64.sqrt() - 1.0);
                let (mut x1, mut x2) = (hi - r * (hi - lo), lo + r * (hi - lo));
                let (mut v1, mut v2) = (at(x1, &share), at(x2, &share));
                for _ in 0..GOLDEN_STEPS {
                    if v1 >= v2 {
                        hi = x2;
                        (x2, v2) = (x1, v1);
                        x1 = hi - r * (hi - lo);
                        v1 = at(x1, &share);
                    } else {
                        lo = x1;
                        (x1, v1) = (x2, v2);
                        x2 = lo + r * (hi - lo);
                        v2 = at(x2, &share);
                    }
                }
                for (x, v) in [(x1, v1), (x2, v2)] {
                    if v > v_best {
                        (x_best, v_best) = (x, v);
                    }
                }
                share[j] = x_best;
                best = v_best;
            }
            let moved = (0..3)
                .map(|j| (share[j] - before[j]).abs())
                .fold(0.0, f64::max);
            // Far below any sampling error of a share.
            if moved < 1e-3 {
                break;
            }
        }
        // The search resolves a share to about 1e-4; rounding there writes a
        // share at the boundary as 0 rather than 1e-6.
        PersonEffect {
            share: share.map(|x| (x * 1e4).round() / 1e4),
        }
    }

    /// The prior of a person's curve at `target`'s task, informed by the
    /// person's observations at other tasks (module documentation): each
    /// `others` entry is that task's population prior and the person's history
    /// there (the target's own history must not be among them: it enters the
    /// posterior as usual). Entries without observations, or with an unusable
    /// prior, are skipped; pass people's skills only (no flat curves). With
    /// [`PersonEffect::NONE`], no observations, or an unusable `target`, it
    /// returns `target` unchanged. The result has `target`'s noise sd and
    /// count of people, and a positive definite covariance.
    pub fn informed_prior(
        &self,
        target: &PopulationPrior,
        others: &[(&PopulationPrior, &[Sample])],
    ) -> PopulationPrior {
        if self.is_none() {
            return *target;
        }
        let Some(l) = prior_factor(target) else {
            return *target;
        };
        let evidences: Vec<Evidence> = others
            .iter()
            .filter_map(|(prior, history)| evidence(prior, history))
            .collect();
        if evidences.is_empty() {
            return *target;
        }
        let share = self.clamped();
        let Some(f) = factor(&share, &evidences) else {
            return *target;
        };
        debug_assert!(curve::is_positive_definite(&f.precision));
        let a = Matrix3::from_diagonal(&Vector3::from_fn(|i, _| share[i].sqrt()));
        let m = Matrix3::from_diagonal(&Vector3::from_fn(|i, _| 1.0 - share[i]));
        let mean_u = a * f.mean;
        let cov_u = curve::symmetrize(&(a * f.covariance * a + m));
        let informed = PopulationPrior {
            log_mean: target.log_mean + l * mean_u,
            log_covariance: curve::symmetrize(&(l * cov_u * l.transpose())),
            ..*target
        };
        let usable = informed.log_mean.iter().all(|x| x.is_finite())
            && curve::is_positive_definite(&informed.log_covariance);
        if usable { informed } else { *target }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learning::prior::{PersonData, PriorConfig, TaskData, fit_task_prior};
    use crate::learning::{Posterior, PosteriorConfig};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn person_effects_are_read_from_their_spellings() {
        assert_eq!(PersonEffect::from_text("none"), Ok(PersonEffect::NONE));
        assert_eq!(
            PersonEffect::from_text(" generator "),
            Ok(PersonEffect::generator_default())
        );
        assert_eq!(
            PersonEffect::from_text("0.1, 0.2,0.3").unwrap().share,
            [0.1, 0.2, 0.3]
        );
        assert!(
            PersonEffect::from_text("0.1,0.2")
                .unwrap_err()
                .contains("three shares")
        );
        assert!(PersonEffect::from_text("0.1,0.2,0.99").is_err());
        assert!(
            PersonEffect::from_text("lots")
                .unwrap_err()
                .contains("`lots`")
        );
    }

    fn prior(c: f64, k: f64, beta: f64) -> PopulationPrior {
        PopulationPrior {
            log_mean: Vector3::new(c.ln(), k.ln(), beta.ln()),
            log_covariance: Matrix3::from_diagonal(&Vector3::new(0.18f64.powi(2), 0.05, 0.05)),
            noise_sd: 5.0,
            people: 40,
        }
    }

    /// A person `factor` times slower than average at every repetition.
    fn history(prior: &PopulationPrior, factor: f64, reps: u32) -> Vec<Sample> {
        let theta = prior.log_mean.map(f64::exp);
        (0..reps)
            .map(|p| Sample {
                p: f64::from(p),
                y: factor * curve::value(&theta, f64::from(p)),
            })
            .collect()
    }

    #[test]
    fn the_generator_default_is_agent_over_agent_plus_pair_variance() {
        let s = PersonEffect::generator_default().share;
        assert!((s[0] - 0.0225 / 0.0325).abs() < 1e-12, "{s:?}");
        assert!((s[1] - 0.8).abs() < 1e-12 && (s[2] - 0.8).abs() < 1e-12);
        assert!(PersonEffect::NONE.is_none() && !PersonEffect::generator_default().is_none());
    }

    #[test]
    fn no_sharing_or_no_observations_leave_the_prior_unchanged() {
        let target = prior(60.0, 40.0, 0.4);
        let other = prior(80.0, 30.0, 0.3);
        let seen = history(&other, 1.4, 5);
        let others: [(&PopulationPrior, &[Sample]); 1] = [(&other, &seen)];
        assert_eq!(PersonEffect::NONE.informed_prior(&target, &others), target);
        let effect = PersonEffect::generator_default();
        assert_eq!(effect.informed_prior(&target, &[]), target);
        assert_eq!(effect.informed_prior(&target, &[(&other, &[])]), target);
        // Negative and NaN shares count as none.
        let odd = PersonEffect {
            share: [-0.5, f64::NAN, 0.0],
        };
        assert_eq!(odd.informed_prior(&target, &others), target);
    }

    #[test]
    fn a_person_slow_elsewhere_gets_a_slower_and_narrower_prior() {
        let target = prior(60.0, 40.0, 0.4);
        let others_priors = [
            prior(80.0, 30.0, 0.3),
            prior(45.0, 50.0, 0.5),
            prior(70.0, 35.0, 0.6),
        ];
        let config = PosteriorConfig::default();
        let plain = Posterior::new(&target, &[], &config).predict(0.0).0;
        for (factor, slower) in [(1.3, true), (0.75, false)] {
            let seen: Vec<Vec<Sample>> = others_priors
                .iter()
                .map(|p| history(p, factor, 4))
                .collect();
            let others: Vec<(&PopulationPrior, &[Sample])> = others_priors
                .iter()
                .zip(&seen)
                .map(|(p, h)| (p, h.as_slice()))
                .collect();
            let informed = PersonEffect::generator_default().informed_prior(&target, &others);
            assert!(curve::is_positive_definite(&informed.log_covariance));
            assert_eq!(informed.noise_sd, target.noise_sd);
            // ln c moves by a sizeable part of ln 1.3 = 0.26 (or ln 0.75 = -0.29).
            let moved = informed.log_mean[0] - target.log_mean[0];
            assert_eq!(moved > 0.1, slower, "{moved}");
            assert_eq!(moved < -0.1, !slower, "{moved}");
            let predicted = Posterior::new(&informed, &[], &config).predict(0.0).0;
            assert_eq!(predicted > 1.1 * plain, slower, "{predicted} vs {plain}");
            assert_eq!(predicted < 0.9 * plain, !slower, "{predicted} vs {plain}");
            for i in 0..2 {
                assert!(
                    informed.log_covariance[(i, i)] < 0.6 * target.log_covariance[(i, i)],
                    "{i}: {} vs {}",
                    informed.log_covariance[(i, i)],
                    target.log_covariance[(i, i)]
                );
                // Never below the task's own part of the spread.
                let floor = (1.0 - PersonEffect::generator_default().share[i])
                    * target.log_covariance[(i, i)];
                assert!(informed.log_covariance[(i, i)] > floor);
            }
        }
    }

    /// Each task's true prior.
    fn true_priors(tasks: usize) -> Vec<TaskPrior> {
        (0..tasks)
            .map(|t| TaskPrior {
                task: format!("task{t}"),
                population: prior(
                    50.0 + 10.0 * t as f64,
                    40.0 - 3.0 * t as f64,
                    0.3 + 0.05 * t as f64,
                ),
                mean_covariance: Matrix3::zeros(),
                people: Vec::new(),
                iterations: 0,
            })
            .collect()
    }

    /// `people` people at `tasks` tasks ([`true_priors`]), `reps` repetitions
    /// each, whose whitened deviations share `share` of their variance across
    /// tasks (the module's model).
    fn population(share: f64, people: usize, tasks: usize, reps: u32, seed: u64) -> PopulationData {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut normal = move || -> f64 { StandardNormal.sample(&mut rng) };
        let priors: Vec<PopulationPrior> =
            true_priors(tasks).iter().map(|p| p.population).collect();
        let w: Vec<Vector3<f64>> = (0..people)
            .map(|_| Vector3::from_fn(|_, _| normal()))
            .collect();
        let tasks = priors
            .iter()
            .enumerate()
            .map(|(t, pr)| {
                let l = pr.log_covariance.cholesky().unwrap().l();
                TaskData {
                    name: format!("task{t}"),
                    people: w
                        .iter()
                        .enumerate()
                        .map(|(i, w)| {
                            let eta = Vector3::from_fn(|_, _| normal());
                            let u = share.sqrt() * w + (1.0 - share).sqrt() * eta;
                            let theta = (pr.log_mean + l * u).map(f64::exp);
                            PersonData {
                                name: format!("p{i}"),
                                durations: (0..reps)
                                    .map(|p| {
                                        let f = curve::value(&theta, f64::from(p));
                                        (p, (f + pr.noise_sd * normal()).max(1.0))
                                    })
                                    .collect(),
                                elsewhere: Vec::new(),
                            }
                        })
                        .collect(),
                }
            })
            .collect();
        PopulationData { tasks }
    }

    #[test]
    fn the_estimate_recovers_a_known_share() {
        let (people, tasks) = (150, 4);
        for (share, seed) in [(0.7, 1), (0.0, 2)] {
            let data = population(share, people, tasks, 10, seed);
            let estimate = PersonEffect::estimate(&data, &true_priors(tasks)).share;
            // The intraclass correlation of m tasks from n people, well-measured
            // people: se = sqrt(2 / (m (m - 1) n)) (1 - a) (1 + (m - 1) a),
            // 0.029 at a = 0 and 0.025 at a = 0.7 here. Fitting noise widens
            // it, most for beta: 4 se and a little more for c and k, twice that for beta.
            let m = tasks as f64;
            let se = (2.0 / (m * (m - 1.0) * people as f64)).sqrt()
                * (1.0 - share)
                * (1.0 + (m - 1.0) * share);
            for (j, tolerance) in [(0, 5.0 * se), (1, 5.0 * se), (2, 10.0 * se)] {
                assert!(
                    (estimate[j] - share).abs() < tolerance.max(0.05),
                    "share {share}, parameter {j}: {estimate:?}"
                );
            }
        }
    }

    #[test]
    fn the_estimate_needs_two_tasks_and_shared_people() {
        let config = PriorConfig {
            bootstrap: 0,
            ..PriorConfig::default()
        };
        let mut data = population(0.7, 20, 2, 6, 3);
        let priors: Vec<TaskPrior> = data
            .tasks
            .iter()
            .map(|t| fit_task_prior(t, &config).unwrap())
            .collect();
        assert_eq!(
            PersonEffect::estimate(&data, &priors[..1]),
            PersonEffect::NONE
        );
        // Different people at the two tasks: nobody is shared.
        for p in &mut data.tasks[1].people {
            p.name.push_str("-other");
        }
        assert_eq!(PersonEffect::estimate(&data, &priors), PersonEffect::NONE);
    }
}
