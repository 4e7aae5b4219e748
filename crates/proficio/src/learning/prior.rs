//! The population prior: how a new person is expected to learn a task, and how
//! people differ, from recorded durations of other people.
//!
//! Input is CSV text with the header `person,task,repetition,duration`
//! ([`parse_population_csv`]). For each task, [`fit_task_prior`] fits a
//! hierarchical model: person `i`'s log-parameters `phi_i = ln (c, k, beta)` are
//! drawn from `N(mu, Sigma)` and each of their durations is
//! `c_i + k_i exp(-beta_i p) + N(0, sigma^2)`. `mu`, `Sigma` and `sigma` are
//! estimated by expectation-maximisation with a Laplace approximation of each
//! person's posterior (the first-order conditional method of nonlinear
//! mixed-effects models): each iteration refits every person under the current
//! prior (a maximum a posteriori fit with covariance `C_i`), then sets
//! `mu = mean(phi_i)`, `Sigma = mean((phi_i - mu)(phi_i - mu)' + C_i)` and
//! `sigma^2` to the mean squared residual plus the parameter uncertainty. So
//! `Sigma` is the *between-person* covariance, with each person's fitting noise
//! removed, not the standard error of the population mean (which is about `N`
//! times smaller and would leave a filter unable to move).
//!
//! The paper's bootstrap over people is kept, for what it measures: the
//! hierarchical fit is repeated on people resampled with replacement, and the
//! spread of the population-mean parameters over the replicates is the
//! uncertainty of the mean (`mean_covariance`). The Kalman filter's initial
//! covariance is the between-person covariance plus that uncertainty: what a
//! new person's parameters may be, around our estimate of the average person.

use std::collections::HashMap;

use nalgebra::{Matrix3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::curve::{self, LogBounds, LogPrior, Point};
use crate::csv::{self, line_error as row_error};
use crate::error::InputError;

/// The fewest people of a task from whom a prior is estimated (a 3x3 covariance
/// of how people differ needs a few more people than parameters).
pub const MIN_PEOPLE: usize = 5;

/// The fewest distinct repetitions of a task (a curve has three parameters).
pub const MIN_REPETITIONS: usize = 3;

/// One person's durations at one task.
#[derive(Clone, Debug, PartialEq)]
pub struct PersonData {
    /// The person's name as written.
    pub name: String,
    /// `(repetition, duration)`, in file order.
    pub durations: Vec<(u32, f64)>,
    /// For each duration of `durations` (same index), the person's practice
    /// elsewhere before it: how many of the person's rows at their other tasks
    /// come before it in the file (`p_elsewhere` of [`super::transfer`]).
    /// Empty when the order across tasks is not known (data not read from a
    /// population file); then transfer across tasks is not estimated.
    pub elsewhere: Vec<u32>,
}

/// Every person's durations at one task.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskData {
    /// The task's name as written.
    pub name: String,
    /// The people, in order of first appearance.
    pub people: Vec<PersonData>,
}

/// A population CSV file, grouped by task then person (orders of first appearance).
#[derive(Clone, Debug, PartialEq)]
pub struct PopulationData {
    /// The tasks.
    pub tasks: Vec<TaskData>,
}

/// Expectation-maximisation iterations of each bootstrap replicate.
pub const BOOTSTRAP_ITERATIONS: usize = 5;

/// The header a population file must start with.
pub const CSV_HEADER: &str = "person,task,repetition,duration";

/// Parses a population file: the header [`CSV_HEADER`], then one row per
/// duration. Blank lines are skipped; fields may be quoted. Every error names
/// the line (1-based, the header is line 1).
pub fn parse_population_csv(text: &str) -> Result<PopulationData, InputError> {
    let records = csv::records(text)?;
    let Some((header, rows)) = records.split_first() else {
        return Err(InputError::Empty);
    };
    let fields: Vec<String> = header
        .fields
        .iter()
        .map(|f| f.to_ascii_lowercase())
        .collect();
    if fields != ["person", "task", "repetition", "duration"] {
        return Err(row_error(
            header.line,
            format!(
                "the header must be `{CSV_HEADER}`, found `{}`",
                header.fields.join(",")
            ),
        ));
    }
    let mut tasks: Vec<TaskData> = Vec::new();
    let mut task_index: HashMap<String, usize> = HashMap::new();
    let mut person_index: HashMap<(usize, String), usize> = HashMap::new();
    let mut seen: HashMap<(usize, usize, u32), usize> = HashMap::new();
    // Each person's rows so far, at every task.
    let mut rows_of: HashMap<String, u32> = HashMap::new();
    for record in rows {
        let (line, fields) = (record.line, &record.fields);
        if fields.len() != 4 {
            return Err(row_error(
                line,
                format!(
                    "expected 4 fields (person,task,repetition,duration), found {}",
                    fields.len()
                ),
            ));
        }
        let (person, task) = (fields[0].as_str(), fields[1].as_str());
        if person.is_empty() {
            return Err(row_error(line, "the person is empty"));
        }
        if task.is_empty() {
            return Err(row_error(line, "the task is empty"));
        }
        let repetition: u32 = fields[2].parse().map_err(|_| {
            row_error(
                line,
                format!(
                    "repetition `{}` is not a whole number >= 0 (repetitions count from 0)",
                    fields[2]
                ),
            )
        })?;
        let duration: f64 = fields[3]
            .parse()
            .map_err(|_| row_error(line, format!("duration `{}` is not a number", fields[3])))?;
        if !(duration.is_finite() && duration > 0.0) {
            return Err(InputError::OutOfRange {
                place: format!("line {line}, duration"),
                value: duration,
                expected: "a duration must be a finite number of seconds > 0".into(),
            });
        }
        let t = *task_index.entry(task.to_string()).or_insert_with(|| {
            tasks.push(TaskData {
                name: task.to_string(),
                people: Vec::new(),
            });
            tasks.len() - 1
        });
        let people = &mut tasks[t].people;
        let i = *person_index
            .entry((t, person.to_string()))
            .or_insert_with(|| {
                people.push(PersonData {
                    name: person.to_string(),
                    durations: Vec::new(),
                    elsewhere: Vec::new(),
                });
                people.len() - 1
            });
        if let Some(first) = seen.insert((t, i, repetition), line) {
            return Err(row_error(
                line,
                format!(
                    "person `{person}` has repetition {repetition} of task `{task}` twice \
                     (also on line {first})"
                ),
            ));
        }
        let total = rows_of.entry(person.to_string()).or_insert(0);
        // Rows of this person at other tasks before this one (saturating: a file
        // of 2^32 rows is not read, but nothing here may panic).
        let own = u32::try_from(people[i].durations.len()).unwrap_or(u32::MAX);
        people[i].elsewhere.push(total.saturating_sub(own));
        *total = total.saturating_add(1);
        people[i].durations.push((repetition, duration));
    }
    if rows.is_empty() {
        return Err(row_error(header.line, "the file has a header but no rows"));
    }
    Ok(PopulationData { tasks })
}

/// The population's distribution of a person's curve parameters at one task,
/// in log space: `ln (c, k, beta) ~ N(log_mean, log_covariance)`, durations
/// around the curve with sd `noise_sd`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PopulationPrior {
    /// Mean of `ln (c, k, beta)` over people.
    pub log_mean: Vector3<f64>,
    /// Between-person covariance of `ln (c, k, beta)` (positive definite).
    pub log_covariance: Matrix3<f64>,
    /// Standard deviation of a duration around a person's curve, seconds (> 0).
    pub noise_sd: f64,
    /// How many people it was estimated from (0 for a default prior).
    pub people: usize,
}

impl PopulationPrior {
    /// Mean of the parameters `(c, k, beta)` over people (log-normal moments).
    pub fn parameter_mean(&self) -> Vector3<f64> {
        Vector3::from_fn(|i, _| (self.log_mean[i] + 0.5 * self.log_covariance[(i, i)]).exp())
    }

    /// Between-person covariance of the parameters `(c, k, beta)` (log-normal moments).
    pub fn parameter_covariance(&self) -> Matrix3<f64> {
        let m = self.parameter_mean();
        Matrix3::from_fn(|i, j| m[i] * m[j] * (self.log_covariance[(i, j)].exp() - 1.0))
    }

    /// The prior as a Gaussian on `phi` with its precision, for the fits.
    pub fn log_prior(&self) -> Option<LogPrior> {
        curve::spd_inverse(&self.log_covariance).map(|precision| LogPrior {
            mean: self.log_mean,
            precision,
        })
    }
}

/// How a prior is estimated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PriorConfig {
    /// Bootstrap replicates over people for the uncertainty of the mean (0 to skip).
    pub bootstrap: usize,
    /// Seed of the bootstrap's resampling.
    pub seed: u64,
    /// Most expectation-maximisation iterations of the full fit.
    pub max_iterations: usize,
    /// Process noise of the Kalman filter as a multiple of its initial covariance (`Q = q P`).
    pub process_noise_scale: f64,
}

impl Default for PriorConfig {
    fn default() -> Self {
        PriorConfig {
            bootstrap: 100,
            seed: 0,
            max_iterations: 200,
            process_noise_scale: DEFAULT_PROCESS_NOISE_SCALE,
        }
    }
}

/// `Q = q P` for a filter started from a prior. The parameters are static, so
/// the process noise only keeps the filter from locking up; larger values make
/// it forget what the first repetitions said about `k` and `beta` (0.01 was
/// measurably worse in the learning experiment, 0.001 and 0 alike).
pub const DEFAULT_PROCESS_NOISE_SCALE: f64 = 0.001;

/// The prior of one task, with what was learned about each person.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskPrior {
    /// The task's name.
    pub task: String,
    /// The fitted population distribution.
    pub population: PopulationPrior,
    /// Covariance of the population-mean parameters `(c, k, beta)` over the
    /// bootstrap replicates (the standard error of the mean, the paper's `P`).
    pub mean_covariance: Matrix3<f64>,
    /// Each person's fitted `(c, k, beta)` (posterior mode under the population), in input order.
    pub people: Vec<Vector3<f64>>,
    /// Expectation-maximisation iterations of the full fit.
    pub iterations: usize,
}

impl TaskPrior {
    /// The initial covariance of a Kalman filter for a new person: between-person
    /// covariance of `(c, k, beta)` plus the uncertainty of the population mean.
    pub fn filter_covariance(&self) -> Matrix3<f64> {
        curve::symmetrize(&(self.population.parameter_covariance() + self.mean_covariance))
    }
}

fn points_of(person: &PersonData) -> Vec<Point> {
    person
        .durations
        .iter()
        .map(|&(p, y)| Point {
            p: f64::from(p),
            y,
            w: 1.0,
        })
        .collect()
}

/// The result of one hierarchical fit.
struct Hierarchical {
    prior: PopulationPrior,
    phis: Vec<Vector3<f64>>,
    iterations: usize,
}

/// Expectation-maximisation of the hierarchical model (module documentation),
/// from `start` (the population and each person's log-parameters).
fn fit_hierarchical(
    people: &[&[Point]],
    bounds: &LogBounds,
    start: (PopulationPrior, Vec<Vector3<f64>>),
    max_iterations: usize,
) -> Hierarchical {
    let (mut prior, mut phis) = start;
    let n = people.len() as f64;
    let n_obs: usize = people.iter().map(|p| p.len()).sum();
    let mut iterations = 0;
    while iterations < max_iterations {
        iterations += 1;
        let Some(log_prior) = prior.log_prior() else {
            break;
        };
        let noise_var = prior.noise_sd * prior.noise_sd;
        let mut covs = Vec::with_capacity(people.len());
        for (points, phi) in people.iter().zip(phis.iter_mut()) {
            let fit = curve::fit_log(points, noise_var, Some(&log_prior), *phi, bounds);
            *phi = fit.phi;
            covs.push(curve::spd_inverse(&fit.information).unwrap_or(prior.log_covariance));
        }
        let mean = phis.iter().sum::<Vector3<f64>>() / n;
        let mut cov = Matrix3::zeros();
        let mut squares = 0.0;
        for ((points, phi), c) in people.iter().zip(&phis).zip(&covs) {
            let d = phi - mean;
            cov += d * d.transpose() + c;
            let theta = phi.map(f64::exp);
            for pt in points.iter() {
                let r = pt.y - curve::value(&theta, pt.p);
                let g = curve::log_gradient(&theta, pt.p);
                squares += r * r + g.dot(&(c * g));
            }
        }
        // A small ridge keeps the covariance invertible when people do not differ.
        let cov = curve::symmetrize(&(cov / n)) + Matrix3::identity() * 1e-8;
        let noise_sd = (squares / n_obs.max(1) as f64)
            .sqrt()
            .max(1e-6 * bounds.hi[0].exp());
        let change = (mean - prior.log_mean)
            .amax()
            .max((cov - prior.log_covariance).amax())
            .max(((noise_sd - prior.noise_sd) / prior.noise_sd).abs());
        prior = PopulationPrior {
            log_mean: mean,
            log_covariance: cov,
            noise_sd,
            people: people.len(),
        };
        if change < 1e-7 {
            break;
        }
    }
    Hierarchical {
        prior,
        phis,
        iterations,
    }
}

/// Estimates one task's prior (module documentation).
///
/// Errors name the task: fewer than [`MIN_PEOPLE`] people, or fewer than
/// [`MIN_REPETITIONS`] distinct repetitions.
pub fn fit_task_prior(task: &TaskData, config: &PriorConfig) -> Result<TaskPrior, InputError> {
    let place = format!("task `{}`", task.name);
    if task.people.len() < MIN_PEOPLE {
        return Err(InputError::Invalid {
            place,
            message: format!(
                "{} {} recorded; a prior needs at least {MIN_PEOPLE} people to tell how people differ",
                task.people.len(),
                if task.people.len() == 1 {
                    "person is"
                } else {
                    "people are"
                }
            ),
        });
    }
    let mut repetitions: Vec<u32> = task
        .people
        .iter()
        .flat_map(|p| p.durations.iter().map(|d| d.0))
        .collect();
    repetitions.sort_unstable();
    repetitions.dedup();
    if repetitions.len() < MIN_REPETITIONS {
        return Err(InputError::Invalid {
            place,
            message: format!(
                "only {} distinct repetition{} recorded; a learning curve needs at least {MIN_REPETITIONS}",
                repetitions.len(),
                if repetitions.len() == 1 {
                    " is"
                } else {
                    "s are"
                }
            ),
        });
    }
    let points: Vec<Vec<Point>> = task.people.iter().map(points_of).collect();
    let all: Vec<Point> = points.iter().flatten().copied().collect();
    let scale = all.iter().map(|pt| pt.y).sum::<f64>() / all.len() as f64;
    let bounds = LogBounds::for_scale(scale);

    // Start: one curve through everybody's data, people alike, a broad spread.
    let pooled = curve::fit_log(&all, 1.0, None, curve::heuristic_start(&all), &bounds);
    let theta = pooled.theta();
    let residual = (all
        .iter()
        .map(|pt| (pt.y - curve::value(&theta, pt.p)).powi(2))
        .sum::<f64>()
        / all.len() as f64)
        .sqrt()
        .max(1e-3 * scale);
    let start = PopulationPrior {
        log_mean: pooled.phi,
        log_covariance: Matrix3::from_diagonal_element(0.3 * 0.3),
        noise_sd: residual,
        people: points.len(),
    };
    let slices: Vec<&[Point]> = points.iter().map(Vec::as_slice).collect();
    let full = fit_hierarchical(
        &slices,
        &bounds,
        (start, vec![pooled.phi; points.len()]),
        config.max_iterations,
    );

    // Bootstrap over people: the spread of the population mean.
    let mut means: Vec<Vector3<f64>> = Vec::with_capacity(config.bootstrap);
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    for _ in 0..config.bootstrap {
        let picks: Vec<usize> = (0..points.len())
            .map(|_| rng.random_range(0..points.len()))
            .collect();
        let sample: Vec<&[Point]> = picks.iter().map(|&i| slices[i]).collect();
        let phis: Vec<Vector3<f64>> = picks.iter().map(|&i| full.phis[i]).collect();
        // Warm-started from the full fit, a few iterations move the replicate most of the way.
        let replicate =
            fit_hierarchical(&sample, &bounds, (full.prior, phis), BOOTSTRAP_ITERATIONS);
        means.push(replicate.prior.parameter_mean());
    }
    let mean_covariance = if means.len() >= 2 {
        let m = means.iter().sum::<Vector3<f64>>() / means.len() as f64;
        curve::symmetrize(
            &(means
                .iter()
                .map(|x| (x - m) * (x - m).transpose())
                .sum::<Matrix3<f64>>()
                / (means.len() - 1) as f64),
        )
    } else {
        full.prior.parameter_covariance() / points.len() as f64
    };
    Ok(TaskPrior {
        task: task.name.clone(),
        population: full.prior,
        mean_covariance,
        people: full.phis.iter().map(|phi| phi.map(f64::exp)).collect(),
        iterations: full.iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(result: Result<PopulationData, InputError>) -> String {
        result.unwrap_err().to_string()
    }

    #[test]
    fn rows_are_grouped_by_task_and_person() {
        let data = parse_population_csv(
            "person,task,repetition,duration\r\nann,weld,0,10\n\nann,weld,1,9\nbob,weld,0,12\nann,cut,0,5\n",
        )
        .unwrap();
        assert_eq!(data.tasks.len(), 2);
        assert_eq!(data.tasks[0].name, "weld");
        assert_eq!(data.tasks[0].people.len(), 2);
        assert_eq!(data.tasks[0].people[0].durations, vec![(0, 10.0), (1, 9.0)]);
        // Practice elsewhere: ann's rows at other tasks before each row.
        assert_eq!(data.tasks[0].people[0].elsewhere, vec![0, 0]);
        assert_eq!(data.tasks[1].people[0].elsewhere, vec![2]);
        assert_eq!(data.tasks[0].people[1].elsewhere, vec![0]);
    }

    #[test]
    fn practice_elsewhere_counts_rows_before_in_file_order() {
        let data = parse_population_csv(
            "person,task,repetition,duration\n\
             ann,weld,0,10\nann,cut,0,5\nbob,cut,0,6\nann,weld,1,9\n\
             ann,paint,0,7\nann,cut,1,4\nbob,weld,0,12\nann,weld,2,8\n",
        )
        .unwrap();
        let of = |task: usize, person: usize| {
            let p = &data.tasks[task].people[person];
            (p.name.as_str(), p.elsewhere.clone())
        };
        // weld: ann, bob; cut: ann, bob; paint: ann.
        assert_eq!(of(0, 0), ("ann", vec![0, 1, 3]));
        assert_eq!(of(0, 1), ("bob", vec![1]));
        assert_eq!(of(1, 0), ("ann", vec![1, 3]));
        assert_eq!(of(1, 1), ("bob", vec![0]));
        assert_eq!(of(2, 0), ("ann", vec![3]));
        for task in &data.tasks {
            for person in &task.people {
                assert_eq!(person.elsewhere.len(), person.durations.len());
            }
        }
    }

    #[test]
    fn bad_rows_are_named_by_line() {
        let h = "person,task,repetition,duration\n";
        for (text, expected) in [
            ("", "empty"),
            ("name,task,rep,time\n", "line 1: the header must be"),
            (
                &format!("{h}a,t,0,10\na,t,1\n") as &str,
                "line 3: expected 4 fields",
            ),
            (&format!("{h}a,t,-1,10\n"), "line 2: repetition `-1`"),
            (&format!("{h}a,t,0,ten\n"), "line 2: duration `ten`"),
            (
                &format!("{h}a,t,0,0\n"),
                "line 2, duration: 0 is out of range",
            ),
            (&format!("{h}a,t,0,-3\n"), "line 2, duration: -3"),
            (&format!("{h}a,t,0,NaN\n"), "line 2, duration"),
            (
                &format!("{h}a,t,0,1\na,t,0,2\n"),
                "line 3: person `a` has repetition 0",
            ),
            (&format!("{h},t,0,1\n"), "line 2: the person is empty"),
            (h, "line 1: the file has a header but no rows"),
        ] {
            let m = message(parse_population_csv(text));
            assert!(m.contains(expected), "{text:?}: {m}");
        }
    }
}
