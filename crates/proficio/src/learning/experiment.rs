//! The paper's learning experiment as pure computation: populations, a new
//! person, every model's predictions, and the statistics of the comparison.
//!
//! One instance ([`run_instance`]): a task and `population + 1` people are drawn
//! by the generator's recipe ([`crate::generate`]: task, agent and joint
//! components of each curve parameter, noise sd `(c + k) U(0.05, 0.15)`, here
//! multiplied by `noise_scale`); the first `population` people each perform
//! `population_iterations` repetitions (durations normal around their curve,
//! floored at 5% of it), from which the prior is fitted; the last person
//! performs `iterations` repetitions. Before each of that person's repetitions,
//! every model predicts its duration from the repetitions before it; a model's
//! error is the sum over the repetitions of `|prediction - true curve|`.
//!
//! Deterministic: instance `i` depends only on the seed and `i`.

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::curve;
use super::kalman::{KalmanConfig, KalmanState};
use super::posterior::{Posterior, PosteriorConfig, Sample, map_fit};
use super::prior::{PersonData, PopulationPrior, PriorConfig, TaskData, fit_task_prior};
use super::state::SkillState;
use crate::error::InputError;
use crate::generate::{GeneratorConfig, generate};
// The paired test and the median moved to `crate::stats` with the other tests;
// re-exported so that this module's earlier paths keep working.
pub use crate::stats::{Wilcoxon, median, wilcoxon_signed_rank};

/// The protocol's sizes and settings.
#[derive(Clone, Debug, PartialEq)]
pub struct ProtocolConfig {
    /// Instances (the paper: 50).
    pub instances: usize,
    /// People in each population (the paper: 50).
    pub population: usize,
    /// Repetitions of each person of the population (the paper: 20).
    pub population_iterations: usize,
    /// Repetitions of the new person (the paper: 20).
    pub iterations: usize,
    /// Multiplier of the generator's noise sd.
    pub noise_scale: f64,
    /// Forgetting factors of the Kalman filter to compare.
    pub alphas: Vec<f64>,
    /// Base seed.
    pub seed: u64,
    /// How the prior is fitted.
    pub prior: PriorConfig,
    /// How the posterior is sampled.
    pub posterior: PosteriorConfig,
}

impl Default for ProtocolConfig {
    fn default() -> Self {
        ProtocolConfig {
            instances: 50,
            population: 50,
            population_iterations: 20,
            iterations: 20,
            noise_scale: 1.0,
            alphas: vec![0.0, 0.25, 0.5, 0.75, 0.9, 1.0],
            seed: 1,
            prior: PriorConfig::default(),
            posterior: PosteriorConfig::default(),
        }
    }
}

/// A model that predicts the new person's next duration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Model {
    /// The population-average curve (the prior's predictive mean), never updated.
    Population,
    /// The curve at the population's mean parameters, never updated (for comparison:
    /// it is not what the population expects of a new person).
    PopulationMeanParameters,
    /// The adaptive Kalman filter with this forgetting factor, started from the prior.
    Kalman(f64),
    /// The Kalman filter (alpha 0.9) started with the paper's covariance: the
    /// bootstrap's standard error of the population mean instead of the
    /// between-person covariance.
    KalmanStandardError,
    /// The empirical-Bayes MAP refit.
    Map,
    /// The posterior predictive mean.
    Posterior,
    /// The exponential curve written to the skill by the posterior estimator, at the next repetition.
    PosteriorWritten,
    /// A reference, not an estimator: the posterior with the new person's true
    /// noise sd in place of the population's.
    PosteriorKnownNoise,
}

impl Model {
    /// A short label for tables and plots.
    pub fn label(&self) -> String {
        match self {
            Model::Population => "population".into(),
            Model::PopulationMeanParameters => "population (mean parameters)".into(),
            Model::Kalman(a) => format!("kalman a={a}"),
            Model::KalmanStandardError => "kalman a=0.9, P = s.e. of mean".into(),
            Model::Map => "map".into(),
            Model::Posterior => "posterior".into(),
            Model::PosteriorWritten => "posterior (written curve)".into(),
            Model::PosteriorKnownNoise => "reference: posterior, true noise sd".into(),
        }
    }
}

/// The models of a protocol, in report order.
pub fn models(config: &ProtocolConfig) -> Vec<Model> {
    let mut m = vec![Model::Population, Model::PopulationMeanParameters];
    m.extend(config.alphas.iter().map(|&a| Model::Kalman(a)));
    m.extend([
        Model::KalmanStandardError,
        Model::Map,
        Model::Posterior,
        Model::PosteriorWritten,
        Model::PosteriorKnownNoise,
    ]);
    m
}

/// One instance's outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct InstanceResult {
    /// Instance number.
    pub index: usize,
    /// The seed it was generated from.
    pub seed: u64,
    /// The new person's true `(c, k, beta)`.
    pub truth: [f64; 3],
    /// The new person's noise sd.
    pub noise_sd: f64,
    /// The sum of the true curve over the new person's repetitions.
    pub total_true: f64,
    /// Each model's total absolute error (order of [`models`]).
    pub errors: Vec<f64>,
    /// Each model's absolute error at each repetition.
    pub step_errors: Vec<Vec<f64>>,
    /// The smallest effective sample size of the posterior over the steps.
    pub min_effective_size: f64,
}

impl InstanceResult {
    /// A model's total error as a percentage of the total true duration.
    pub fn percent(&self, model: usize) -> f64 {
        100.0 * self.errors[model] / self.total_true
    }
}

fn instance_seed(config: &ProtocolConfig, index: usize) -> u64 {
    config
        .seed
        .wrapping_mul(1_000_003)
        .wrapping_add(index as u64)
}

/// Runs one instance (module documentation).
pub fn run_instance(config: &ProtocolConfig, index: usize) -> Result<InstanceResult, InputError> {
    let seed = instance_seed(config, index);
    let people = config.population + 1;
    let generator = GeneratorConfig {
        jobs: 1,
        agents: people,
        humans: Some(people),
        repetitions: 1,
        risk: 0.05,
        deadline_share: 0.0,
    };
    let file = generate(&generator, seed).map_err(|e| InputError::Invalid {
        place: "protocol".into(),
        message: e.to_string(),
    })?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6c65_6172_6e69_6e67);
    let mut draw = |theta: &Vector3<f64>, sd: f64, p: usize| -> f64 {
        let f = curve::value(theta, p as f64);
        let z: f64 = StandardNormal.sample(&mut rng);
        (f + sd * z).max(0.05 * f)
    };
    let curves: Vec<(Vector3<f64>, f64)> = file
        .skills
        .iter()
        .map(|s| (Vector3::new(s.c, s.k, s.beta), s.sd * config.noise_scale))
        .collect();
    let (population, newcomer) = curves.split_at(config.population);
    let task = TaskData {
        name: "task".into(),
        people: population
            .iter()
            .enumerate()
            .map(|(i, (theta, sd))| PersonData {
                name: format!("person-{i}"),
                durations: (0..config.population_iterations)
                    .map(|p| (p as u32, draw(theta, *sd, p)))
                    .collect(),
                // One task: no practice elsewhere.
                elsewhere: vec![0; config.population_iterations],
            })
            .collect(),
    };
    let (truth, sd) = newcomer[0];
    let observed: Vec<f64> = (0..config.iterations)
        .map(|p| draw(&truth, sd, p))
        .collect();
    let prior = fit_task_prior(&task, &config.prior)?;
    let models = models(config);

    let post_config = config.posterior;
    let population = Posterior::new(&prior.population, &[], &post_config);
    let start = population.curve_fit(0.0, &post_config);
    let state = SkillState::from_prior(&prior, start, config.prior.process_noise_scale);
    let mean_parameters = prior.population.parameter_mean();
    let mut filters: Vec<Option<(KalmanState, KalmanConfig)>> = models
        .iter()
        .map(|m| match *m {
            Model::Kalman(alpha) => Some((state.kalman, KalmanConfig { alpha })),
            Model::KalmanStandardError => {
                let p = prior.mean_covariance;
                Some((
                    KalmanState::new(
                        start,
                        p,
                        p * config.prior.process_noise_scale,
                        state.kalman.observation_noise,
                        false,
                    ),
                    KalmanConfig::default(),
                ))
            }
            _ => None,
        })
        .collect();
    let mut step_errors = vec![Vec::with_capacity(config.iterations); models.len()];
    let mut history: Vec<Sample> = Vec::with_capacity(config.iterations);
    let mut min_effective_size = f64::INFINITY;
    let mut total_true = 0.0;
    for (i, &y) in observed.iter().enumerate() {
        let p = i as f64;
        let true_value = curve::value(&truth, p);
        total_true += true_value;
        let posterior = Posterior::new(&prior.population, &history, &post_config);
        min_effective_size = min_effective_size.min(posterior.effective_size);
        let map = map_fit(&prior.population, &history);
        let known_noise = PopulationPrior {
            noise_sd: sd,
            ..prior.population
        };
        let oracle = Posterior::new(&known_noise, &history, &post_config);
        for (m, model) in models.iter().enumerate() {
            let prediction = match model {
                Model::Population => population.predict(p).0,
                Model::PopulationMeanParameters => curve::value(&mean_parameters, p),
                Model::Kalman(_) | Model::KalmanStandardError => {
                    filters[m].as_ref().map_or(f64::NAN, |(k, _)| k.predict(p))
                }
                Model::Map => curve::value(&map.theta(), p),
                Model::Posterior => posterior.predict(p).0,
                Model::PosteriorWritten => curve::value(&posterior.curve_fit(p, &post_config), p),
                Model::PosteriorKnownNoise => oracle.predict(p).0,
            };
            step_errors[m].push((prediction - true_value).abs());
        }
        for (kalman, kalman_config) in filters.iter_mut().flatten() {
            kalman.update(p, y, kalman_config);
        }
        history.push(Sample { p, y });
    }
    Ok(InstanceResult {
        index,
        seed,
        truth: [truth[0], truth[1], truth[2]],
        noise_sd: sd,
        total_true,
        errors: step_errors.iter().map(|e| e.iter().sum()).collect(),
        step_errors,
        min_effective_size,
    })
}

/// One model's figures over the instances of a class.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelSummary {
    /// The model's label.
    pub label: String,
    /// Median total absolute error, seconds.
    pub median_error: f64,
    /// Median total absolute error, percent of the total true duration.
    pub median_percent: f64,
    /// Share of instances where the model's total error is below the population model's.
    pub share_better: f64,
    /// The paired test against the population model (differences model - population).
    pub wilcoxon: Wilcoxon,
    /// Largest excess of the model's error over the population model's, percent of the total true duration.
    pub worst_excess_percent: f64,
}

/// Summarises the instances, model by model; the first model is the reference.
pub fn summarize(models: &[Model], results: &[InstanceResult]) -> Vec<ModelSummary> {
    models
        .iter()
        .enumerate()
        .map(|(m, model)| {
            let errors: Vec<f64> = results.iter().map(|r| r.errors[m]).collect();
            let percents: Vec<f64> = results.iter().map(|r| r.percent(m)).collect();
            let differences: Vec<f64> = results.iter().map(|r| r.errors[m] - r.errors[0]).collect();
            let better = results.iter().filter(|r| r.errors[m] < r.errors[0]).count();
            ModelSummary {
                label: model.label(),
                median_error: median(&errors),
                median_percent: median(&percents),
                share_better: better as f64 / results.len().max(1) as f64,
                wilcoxon: wilcoxon_signed_rank(&differences),
                worst_excess_percent: results
                    .iter()
                    .map(|r| 100.0 * (r.errors[m] - r.errors[0]) / r.total_true)
                    .fold(f64::NEG_INFINITY, f64::max),
            }
        })
        .collect()
}
