//! Transfer across tasks (cross-training): how much of a person's practice at
//! their other tasks counts toward a task, estimated from a population file.
//!
//! # Model
//!
//! A share `tau` in `[0, 1]` of a person's practice on their other tasks counts
//! toward a task: the effective practice of person `i` at task `t` before a
//! repetition is `p_eff = p_own + tau * p_elsewhere`, where `p_own` is the
//! person's completed repetitions of `t` and `p_elsewhere` the person's
//! completed repetitions of all their other tasks; the expected duration is
//! `c + k * exp(-beta * p_eff)`. With `tau = 0` it is the paper's per-task
//! curve. This is the transfer-of-learning form of the cross-training
//! literature, which counts experience on similar tasks at a discount (e.g.
//! Jaber, Kher and Davis 2003, "Countering forgetting through training and
//! deployment", Int. J. Production Economics 85), and the paper's own
//! explanation of its H1 by cross-training.
//!
//! In a population file `p_own` is a row's `repetition` and `p_elsewhere` the
//! number of the person's rows at their other tasks before it in the file
//! ([`PersonData::elsewhere`]); so the rows must be in the order people did
//! them, and practice that the file does not record is not counted.
//!
//! # Estimate
//!
//! People differ, most of all in their level (how fast they are at a task
//! after practice), and all of a person's durations at a task share that
//! level. Each person `i` therefore gets their own level `a_it` at each task
//! `t` in place of the task's `c`:
//!
//! ```text
//! y_itr = a_it + k_t exp(-beta_t (r + tau e_itr)) + eps,   eps ~ N(0, s_t^2)
//! ```
//!
//! (`r` the repetition, `e_itr` the practice elsewhere before it), so that
//! `tau` is estimated from how each person's durations change from one of
//! their repetitions to the next, and never from one person's level compared
//! with another's. A fit with one `c` per task would not be biased when people
//! are given their orders at random, but its residuals would carry each
//! person's level, the same in all of the person's rows, and its likelihood
//! would treat them as independent and claim a precision the data do not
//! have.
//!
//! For a given `tau` and `beta_t` the model is linear in the levels and
//! `k_t`, which are profiled out exactly (variable projection): with `g =
//! exp(-beta_t p_eff)`, `dy` and `dg` the durations and `g` minus their mean
//! over the person's rows at the task (durations divided by the task's
//! largest, which changes no estimate),
//!
//! ```text
//! k_t = <dg, dy> / <dg, dg>   (kept in [0, 100]),
//! RSS_t(beta_t, tau) = <dy, dy> - 2 k_t <dg, dy> + k_t^2 <dg, dg>.
//! ```
//!
//! `beta_t` minimises `RSS_t` over `[1e-3, 10]` (a grid of `ln beta`, then
//! golden-section search around the best grid point), the range of
//! [`super::curve::LogBounds`]. With each task's noise variance profiled out
//! too, the profile log-likelihood of `tau` is
//!
//! ```text
//! l(tau) = sum_t -(d_t / 2) ln (RSS_t(tau) / d_t),   d_t = n_t - G_t - 2,
//! ```
//!
//! `n_t` the rows of task `t` used (of people with two or more rows at it),
//! `G_t` their levels, and the 2 for `k_t` and `beta_t`: degrees of freedom
//! rather than rows, because with a level per person and task the maximum
//! likelihood variance `RSS_t / n_t` is too small by the share of rows the
//! levels use (the Neyman-Scott problem), and so would the standard error be.
//! `tau` maximises `l` on `[0, 1]` (a grid of [`TAU_GRID`] points, then
//! golden-section search around the best).
//!
//! # Standard error
//!
//! Near the maximum, `RSS_t(tau) ~ RSS_t(tau^) + I_t (tau - tau^)^2`, `I_t` the
//! Gauss-Newton information of `tau` at task `t` (the squared norm of the
//! fitted curve's derivative in `tau` after projecting out the levels, `k_t`
//! and `beta_t`). So `l''(tau^) ~ -sum_t d_t I_t / RSS_t = -sum_t I_t / s_t^2`
//! with `s_t^2 = RSS_t / d_t` the unbiased noise variance: the curvature is
//! the inverse of the usual nonlinear least-squares variance of `tau`. `l''` is
//! a central second difference with step [`CURVATURE_STEP`] (at a boundary, on
//! the three points nearest it inside `[0, 1]`).
//!
//! That variance takes the residuals as independent. People also differ in
//! `k` and `beta`, which the levels do not absorb, so a person's residuals are
//! alike across their rows, and the curvature alone claims too much (in the
//! simulation below, errors over the curvature's standard errors had sd 1.17
//! rather than 1).
//! So the standard error is the larger of `(-l'')^(-1/2)` and the
//! person-clustered (sandwich) one, `sqrt(V) / |l''|`, where `V` is the
//! variance over people of each person's profile score `sum r z / s_t^2` (over
//! the person's rows at every task, `r` the residual, `z` the row's derivative
//! in `tau` after projecting out the levels and the derivatives in `k_t` and
//! `ln beta_t`), times `G / (G - 1)` for `G` people. The larger of the two,
//! because with tens of people the clustered one is itself noisy.
//!
//! `se` is `None` when `l''` is not negative (a flat profile). At a boundary
//! the interval `tau^ +- se` is one-sided.
//!
//! Measured (`PROFICIO_CALIBRATION_RUNS=200 cargo test --release -p proficio --lib
//! the_standard_error_is_calibrated -- --nocapture`, 200 populations each of
//! 30 people doing 6 repetitions of 4 tasks, people's `c`, `k`, `beta` at each
//! task differing by log-normal factors of sd 0.15, 0.25 and 0.2, noise sd 6 s
//! on durations of about 60 to 140 s):
//!
//! | order | `tau` | spread | mean se | error / se: mean, sd | sd with the curvature's se | `tau^ +- 1.96 se` holds `tau` |
//! | --- | --- | --- | --- | --- | --- | --- |
//! | random per person | 0.5 | 1 | 0.079 | -0.10, 1.06 | 1.17 | 94.5% |
//! | random per person | 0.5 | 0 (levels only) | 0.063 | -0.11, 0.99 | 1.03 | 94.5% |
//! | random per person | 0.5 | 2 | 0.124 | -0.11, 1.11 | 1.34 | 92.5% |
//! | random per person | 0.2 | 1 | 0.035 | -0.02, 1.03 | 1.17 | 94.5% |
//! | random per person | 0 | 1 | 0.017 | (half at 0) | | 96.5% |
//! | blocks, random order per person | 0.5 | 1 | 0.084 | -0.17, 0.98 | 1.01 | 94.0% |
//! | blocks, random order per person | 0.5 | 2 | 0.090 | -0.41, 1.06 | 1.12 | 90.5% |
//!
//! ("spread" multiplies the sds of `k` and `beta`; errors over standard errors
//! are of the estimates inside `(0, 1)`, the coverage of all 200.) With twice
//! the spread and blocks the estimate is low by 0.4 standard errors on
//! average: the average of curves that differ in `beta` is not a curve of the
//! family, and in blocks `tau` is read from how much less a task done late is
//! learnt.
//!
//! # When the data do not identify `tau`
//!
//! When every person has the same practice elsewhere at each repetition of a
//! task (all did the tasks in the same order), transfer changes every
//! person's curve of that task in the same way and is confounded with the
//! task's own curve: in blocks, `k exp(-beta (p + tau e)) = k' exp(-beta p)`
//! with `k' = k exp(-beta tau e)`; in a common interleaved order, with `e`
//! about proportional to `p`, the same holds with another `beta`. Then, and
//! with one task or no practice elsewhere at all, the estimate is `tau = 0`
//! with `identified: false` and a note saying why. Different orders are needed:
//! counterbalanced blocks (tau shrinks the learning within a block of a task
//! done late) or interleaved repetitions.

use std::collections::HashMap;

use serde::Serialize;

use super::prior::{PersonData, PopulationData};
use crate::error::InputError;
use crate::format::SkillEntry;

/// The estimated transfer across tasks of a population file (module documentation).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TransferEstimate {
    /// The share of practice elsewhere that counts toward a task, in `[0, 1]`
    /// (0 when not identified).
    pub tau: f64,
    /// Its standard error (module documentation, "Standard error"); `None`
    /// when not identified or when the profile likelihood is flat at the estimate.
    pub se: Option<f64>,
    /// Whether the order of the rows lets the data tell transfer apart from
    /// each task's own curve.
    pub identified: bool,
    /// Why transfer was not estimated, or why it has no standard error.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// The skill entry's extra field that carries `tau` (absent: 0), which the
/// model reads.
pub use crate::model::TRANSFER_FIELD;

impl TransferEstimate {
    /// Writes `tau` into a skill entry's [`TRANSFER_FIELD`] when identified;
    /// otherwise removes the field.
    pub fn write(&self, entry: &mut SkillEntry) {
        if self.identified && self.tau.is_finite() {
            entry
                .extra
                .insert(TRANSFER_FIELD.into(), serde_json::Value::from(self.tau));
        } else {
            entry.extra.remove(TRANSFER_FIELD);
        }
    }

    fn not_identified(note: impl Into<String>) -> TransferEstimate {
        TransferEstimate {
            tau: 0.0,
            se: None,
            identified: false,
            note: Some(note.into()),
        }
    }
}

/// Points of the grid of `tau` on `[0, 1]` before the golden-section search.
pub const TAU_GRID: usize = 21;

/// The step of the numerical second derivative of the profile log-likelihood.
pub const CURVATURE_STEP: f64 = 1e-3;

/// Range of `beta` searched (per repetition), as [`super::curve::LogBounds`].
const BETA_RANGE: (f64, f64) = (1e-3, 10.0);

/// Points of the grid of `ln beta`.
const BETA_GRID: usize = 25;

/// Golden-section iterations (a bracket shrinks by 0.618 each: 40 take it to
/// about 1e-8 of its width).
const GOLDEN_ITERATIONS: usize = 40;

/// Largest `k` over the task's largest duration.
const K_MAX: f64 = 100.0;

/// One row of a task, centred within its person.
#[derive(Clone, Copy, Debug)]
struct Row {
    /// Repetitions of the task before this one.
    p: f64,
    /// Practice elsewhere before this one.
    e: f64,
    /// Duration over the task's largest, minus the person's mean of those.
    dy: f64,
}

/// The rows of one task used for the estimate: people with two or more rows.
#[derive(Clone, Debug)]
struct TaskRows {
    rows: Vec<Row>,
    /// `(start, end, person)` of each person's rows in `rows`; `person`
    /// indexes the people of the whole file (matched by name).
    groups: Vec<(usize, usize, usize)>,
    /// `<dy, dy>`.
    syy: f64,
    /// Degrees of freedom `n - G - 2`.
    df: f64,
}

/// The fitted curve of one task at a given `tau`.
#[derive(Clone, Copy, Debug)]
struct TaskFit {
    beta: f64,
    k: f64,
    rss: f64,
}

impl TaskRows {
    /// `(<dg, dg>, <dg, dy>)` for `beta` and `tau`.
    fn projection(&self, tau: f64, beta: f64, scratch: &mut Vec<f64>) -> (f64, f64) {
        let (mut sgg, mut sgy) = (0.0, 0.0);
        for &(start, end, _) in &self.groups {
            let rows = &self.rows[start..end];
            scratch.clear();
            scratch.extend(rows.iter().map(|r| (-beta * (r.p + tau * r.e)).exp()));
            let mean = scratch.iter().sum::<f64>() / rows.len() as f64;
            for (g, r) in scratch.iter().zip(rows) {
                let dg = g - mean;
                sgg += dg * dg;
                sgy += dg * r.dy;
            }
        }
        (sgg, sgy)
    }

    /// The least-squares `k` and residual sum of squares for `beta` and `tau`.
    fn fit_k(&self, tau: f64, beta: f64, scratch: &mut Vec<f64>) -> TaskFit {
        let (sgg, sgy) = self.projection(tau, beta, scratch);
        let k = if sgg > 0.0 && sgy > 0.0 {
            (sgy / sgg).min(K_MAX)
        } else {
            0.0
        };
        let rss = self.syy - 2.0 * k * sgy + k * k * sgg;
        // Below this the subtraction is rounding (an exact fit).
        let rss = if rss.is_finite() {
            rss.max(1e-15 * self.syy)
        } else {
            f64::INFINITY
        };
        TaskFit { beta, k, rss }
    }

    /// The best curve at `tau`: `beta` by grid and golden-section search.
    fn fit(&self, tau: f64, scratch: &mut Vec<f64>) -> TaskFit {
        let (lo, hi) = (BETA_RANGE.0.ln(), BETA_RANGE.1.ln());
        let step = (hi - lo) / (BETA_GRID - 1) as f64;
        let grid: Vec<TaskFit> = (0..BETA_GRID)
            .map(|i| self.fit_k(tau, (lo + step * i as f64).exp(), scratch))
            .collect();
        let best = argmin(grid.iter().map(|f| f.rss));
        let a = lo + step * best.saturating_sub(1) as f64;
        let b = lo + step * (best + 1).min(BETA_GRID - 1) as f64;
        let mut fit = grid[best];
        let (x, _) = golden(a, b, |x| -self.fit_k(tau, x.exp(), scratch).rss);
        let refined = self.fit_k(tau, x.exp(), scratch);
        if refined.rss < fit.rss {
            fit = refined;
        }
        fit
    }
}

/// Index of the smallest value (the first of equals; NaN never wins).
fn argmin(values: impl Iterator<Item = f64>) -> usize {
    let mut best = (0, f64::INFINITY);
    for (i, v) in values.enumerate() {
        if v < best.1 {
            best = (i, v);
        }
    }
    best.0
}

/// Golden-section search for a maximum of `f` inside `[a, b]` (the ends are not evaluated).
fn golden(mut a: f64, mut b: f64, mut f: impl FnMut(f64) -> f64) -> (f64, f64) {
    const R: f64 = 0.618_033_988_749_894_9;
    let mut x1 = b - R * (b - a);
    let mut x2 = a + R * (b - a);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..GOLDEN_ITERATIONS {
        // A NaN compares as not less: the search moves on, it does not stop.
        if f1.partial_cmp(&f2) == Some(std::cmp::Ordering::Less) {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + R * (b - a);
            f2 = f(x2);
        } else {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - R * (b - a);
            f1 = f(x1);
        }
    }
    if f1.partial_cmp(&f2) == Some(std::cmp::Ordering::Less) {
        (x2, f2)
    } else {
        (x1, f1)
    }
}

/// The profile log-likelihood of `tau` (module documentation).
fn profile(tasks: &[TaskRows], tau: f64, scratch: &mut Vec<f64>) -> f64 {
    tasks
        .iter()
        .map(|t| {
            let fit = t.fit(tau, scratch);
            -0.5 * t.df * (fit.rss / t.df).ln()
        })
        .sum()
}

/// Checks hand-made data: a parallel `elsewhere` of the right length, durations > 0.
fn check(task: &str, person: &PersonData) -> Result<(), InputError> {
    let place = || format!("task `{task}`, person `{}`", person.name);
    if !person.elsewhere.is_empty() && person.elsewhere.len() != person.durations.len() {
        return Err(InputError::Invalid {
            place: place(),
            message: format!(
                "{} durations but {} counts of practice elsewhere (one per duration)",
                person.durations.len(),
                person.elsewhere.len()
            ),
        });
    }
    if let Some(&(_, y)) = person
        .durations
        .iter()
        .find(|(_, y)| !(y.is_finite() && *y > 0.0))
    {
        return Err(InputError::OutOfRange {
            place: place(),
            value: y,
            expected: "a duration must be a finite number of seconds > 0".into(),
        });
    }
    Ok(())
}

/// The note when every person did the tasks in the same blocks.
pub const BLOCKED_NOTE: &str = "the rows do not say in what order people did the tasks \
     (every person did them in the same blocks), so transfer is left at 0";

/// Estimates the transfer across tasks of a population (module documentation).
///
/// Not identified (`tau` 0, a note): one task, no practice elsewhere, every
/// person in the same order, the order not known (data without
/// [`PersonData::elsewhere`]), or no task with enough repetitions per person.
/// Errors only for malformed data (an `elsewhere` of the wrong length, a
/// duration not finite and positive), which [`super::prior::parse_population_csv`]
/// never gives.
pub fn estimate_transfer(data: &PopulationData) -> Result<TransferEstimate, InputError> {
    let mut unknown_order = false;
    for task in &data.tasks {
        for person in &task.people {
            check(&task.name, person)?;
            unknown_order |= person.elsewhere.is_empty() && !person.durations.is_empty();
        }
    }
    if data.tasks.len() < 2 {
        return Ok(TransferEstimate::not_identified(
            "the file has one task, so there is no practice elsewhere to transfer; \
             transfer is left at 0",
        ));
    }
    if unknown_order {
        return Ok(TransferEstimate::not_identified(
            "the order of the rows across tasks is not known, so transfer is left at 0",
        ));
    }
    let Design {
        tasks,
        any_elsewhere,
        orders_differ,
        blocked,
    } = design(data);
    if tasks.is_empty() {
        return Ok(TransferEstimate::not_identified(
            "no task has people with enough repetitions whose durations differ to fit a \
             curve, so transfer is left at 0",
        ));
    }
    if !any_elsewhere {
        return Ok(TransferEstimate::not_identified(
            "no person did a task after another one, so there is no practice elsewhere \
             to transfer; transfer is left at 0",
        ));
    }
    if !orders_differ {
        return Ok(TransferEstimate::not_identified(if blocked {
            BLOCKED_NOTE
        } else {
            "every person did the tasks in the same order, so transfer cannot be told \
             apart from each task's own curve and is left at 0"
        }));
    }
    Ok(maximise(&tasks))
}

/// The rows used for the estimate, and what their order says.
struct Design {
    /// The tasks with a degree of freedom left after the levels and the curve.
    tasks: Vec<TaskRows>,
    /// Whether some used row has practice elsewhere before it.
    any_elsewhere: bool,
    /// Whether at some repetition of a used task two people had different practice elsewhere.
    orders_differ: bool,
    /// Whether every person's rows at every used task are one block (no rows elsewhere between).
    blocked: bool,
}

/// Builds the [`Design`] of checked data (every `elsewhere` parallel to its durations).
fn design(data: &PopulationData) -> Design {
    let mut person_index: HashMap<&str, usize> = HashMap::new();
    let mut tasks: Vec<TaskRows> = Vec::new();
    // For the identification: practice elsewhere at each (used task, repetition).
    let (mut any_elsewhere, mut orders_differ, mut blocked) = (false, false, true);
    for task in &data.tasks {
        let all: Vec<f64> = task
            .people
            .iter()
            .flat_map(|p| p.durations.iter().map(|d| d.1))
            .collect();
        // The largest duration: durations of any size stay finite in the sums.
        let scale = all.iter().copied().fold(f64::MIN_POSITIVE, f64::max);
        let mut rows: Vec<Row> = Vec::new();
        let mut groups = Vec::new();
        let mut at_repetition: HashMap<u32, u32> = HashMap::new();
        let (mut task_elsewhere, mut task_orders_differ, mut task_blocked) = (false, false, true);
        for person in task.people.iter().filter(|p| p.durations.len() >= 2) {
            let n = person_index.len();
            let index = *person_index.entry(person.name.as_str()).or_insert(n);
            let mean = person.durations.iter().map(|d| d.1 / scale).sum::<f64>()
                / person.durations.len() as f64;
            let start = rows.len();
            for (&(r, y), &e) in person.durations.iter().zip(&person.elsewhere) {
                rows.push(Row {
                    p: f64::from(r),
                    e: f64::from(e),
                    dy: y / scale - mean,
                });
                task_elsewhere |= e > 0;
                if *at_repetition.entry(r).or_insert(e) != e {
                    task_orders_differ = true;
                }
            }
            task_blocked &= person.elsewhere.windows(2).all(|w| w[0] == w[1]);
            groups.push((start, rows.len(), index));
        }
        let syy: f64 = rows.iter().map(|r| r.dy * r.dy).sum();
        let df = rows.len() as f64 - groups.len() as f64 - 2.0;
        if df >= 1.0 && syy.is_finite() && syy > 0.0 {
            any_elsewhere |= task_elsewhere;
            orders_differ |= task_orders_differ;
            blocked &= task_blocked;
            tasks.push(TaskRows {
                rows,
                groups,
                syy,
                df,
            });
        }
    }
    Design {
        tasks,
        any_elsewhere,
        orders_differ,
        blocked,
    }
}

/// Maximises the profile log-likelihood over `tau` and takes its curvature.
fn maximise(tasks: &[TaskRows]) -> TransferEstimate {
    let mut scratch = Vec::new();
    let step = 1.0 / (TAU_GRID - 1) as f64;
    let grid: Vec<f64> = (0..TAU_GRID)
        .map(|i| profile(tasks, step * i as f64, &mut scratch))
        .collect();
    let best = argmin(grid.iter().map(|l| -l));
    let mut tau = step * best as f64;
    let a = step * best.saturating_sub(1) as f64;
    let b = step * (best + 1).min(TAU_GRID - 1) as f64;
    let (x, l) = golden(a, b, |x| profile(tasks, x, &mut scratch));
    if l > grid[best] {
        tau = x;
    }
    let curvature = curvature(tasks, tau, &mut scratch);
    let se = (curvature.is_finite() && curvature < 0.0).then(|| {
        let model = -1.0 / curvature;
        let robust = clustered_meat(tasks, tau).map_or(0.0, |meat| meat / (curvature * curvature));
        model.max(robust).sqrt()
    });
    TransferEstimate {
        tau,
        se,
        identified: true,
        note: se.is_none().then(|| {
            "the profile likelihood of transfer is flat at the estimate, so it has no \
             standard error"
                .to_string()
        }),
    }
}

/// The second derivative of the profile log-likelihood at `tau` (at a
/// boundary, on the three points nearest it inside `[0, 1]`).
fn curvature(tasks: &[TaskRows], tau: f64, scratch: &mut Vec<f64>) -> f64 {
    let h = CURVATURE_STEP;
    let m = tau.clamp(h, 1.0 - h);
    let down = profile(tasks, m - h, scratch);
    let mid = profile(tasks, m, scratch);
    let up = profile(tasks, m + h, scratch);
    (up - 2.0 * mid + down) / (h * h)
}

/// The variance of the profile score of `tau` estimated from its spread over
/// people (module documentation, "Standard error"): each person's efficient
/// score `sum r z / s_t^2` over their rows at every task, `z` the row's
/// derivative in `tau` after projecting out the derivatives in `k_t` and
/// `ln beta_t` (and the levels, by centring), and `G / (G - 1)` times the sum
/// of the scores' squared deviations from their mean over the `G` people.
/// `None` with fewer than two people.
fn clustered_meat(tasks: &[TaskRows], tau: f64) -> Option<f64> {
    let mut scratch = Vec::new();
    let people = tasks
        .iter()
        .flat_map(|t| t.groups.iter().map(|g| g.2 + 1))
        .max()
        .unwrap_or(0);
    let mut scores = vec![0.0; people];
    let mut seen = vec![false; people];
    // Per row: the centred derivatives in k, ln beta and tau, the residual, the person.
    let mut rows: Vec<([f64; 3], f64, usize)> = Vec::new();
    for task in tasks {
        let fit = task.fit(tau, &mut scratch);
        let s2 = fit.rss / task.df;
        rows.clear();
        for &(start, end, person) in &task.groups {
            seen[person] = true;
            let group = &task.rows[start..end];
            let first = rows.len();
            let mut mean = [0.0; 3];
            for r in group {
                let p_eff = r.p + tau * r.e;
                let g = (-fit.beta * p_eff).exp();
                let slope = -fit.k * fit.beta * g;
                let d = [g, slope * p_eff, slope * r.e];
                for (m, x) in mean.iter_mut().zip(d) {
                    *m += x / group.len() as f64;
                }
                rows.push((d, r.dy, person));
            }
            for (d, dy, _) in &mut rows[first..] {
                for (x, m) in d.iter_mut().zip(mean) {
                    *x -= m;
                }
                // `dy` is centred already; the residual of the centred fit.
                *dy -= fit.k * d[0];
            }
        }
        // Project the tau-derivative on the nuisance derivatives (least squares).
        let (mut n00, mut n01, mut n11, mut t0, mut t1) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (d, _, _) in &rows {
            n00 += d[0] * d[0];
            n01 += d[0] * d[1];
            n11 += d[1] * d[1];
            t0 += d[0] * d[2];
            t1 += d[1] * d[2];
        }
        let det = n00 * n11 - n01 * n01;
        let coef = if det > 1e-12 * n00 * n11 && det > 0.0 {
            [(n11 * t0 - n01 * t1) / det, (n00 * t1 - n01 * t0) / det]
        } else if n00 > 0.0 {
            [t0 / n00, 0.0]
        } else {
            [0.0, 0.0]
        };
        for (d, r, person) in &rows {
            let z = d[2] - coef[0] * d[0] - coef[1] * d[1];
            scores[*person] += r * z / s2;
        }
    }
    let scores: Vec<f64> = scores
        .into_iter()
        .zip(seen)
        .filter_map(|(s, seen)| seen.then_some(s))
        .collect();
    let g = scores.len() as f64;
    if scores.len() < 2 {
        return None;
    }
    let mean = scores.iter().sum::<f64>() / g;
    let meat = scores.iter().map(|s| (s - mean).powi(2)).sum::<f64>() * g / (g - 1.0);
    meat.is_finite().then_some(meat)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learning::prior::parse_population_csv;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    /// How the synthetic people order their rows.
    #[derive(Clone, Copy, Debug, PartialEq)]
    enum Order {
        /// Every repetition of every task in a random order of the person's own.
        Interleaved,
        /// Each task in one block, the blocks in a random order of the person's own.
        Counterbalanced,
        /// Each task in one block, the same order for everybody.
        Blocked,
    }

    /// A population file of people learning with transfer `tau`: task `t`'s
    /// curve has `c = 60 + 10 t`, `k = 50`, `beta = 0.35`; people differ by
    /// log-normal factors (sd 0.15 on `c`, 0.25 on `k`, 0.2 on `beta`, per
    /// person and task), noise sd 6 s.
    fn population(
        tau: f64,
        spread: f64,
        people: usize,
        tasks: usize,
        reps: u32,
        order: Order,
        seed: u64,
    ) -> String {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let normal = |rng: &mut ChaCha8Rng| -> f64 { StandardNormal.sample(rng) };
        let mut csv = String::from("person,task,repetition,duration\n");
        for i in 0..people {
            let theta: Vec<[f64; 3]> = (0..tasks)
                .map(|t| {
                    [
                        (60.0 + 10.0 * t as f64) * (0.15 * normal(&mut rng)).exp(),
                        50.0 * (spread * 0.25 * normal(&mut rng)).exp(),
                        0.35 * (spread * 0.2 * normal(&mut rng)).exp(),
                    ]
                })
                .collect();
            let mut blocks: Vec<usize> = (0..tasks).collect();
            if order != Order::Blocked {
                for j in (1..tasks).rev() {
                    blocks.swap(j, rng.random_range(0..=j));
                }
            }
            let mut sequence: Vec<usize> = blocks
                .iter()
                .flat_map(|&t| std::iter::repeat_n(t, reps as usize))
                .collect();
            if order == Order::Interleaved {
                for j in (1..sequence.len()).rev() {
                    sequence.swap(j, rng.random_range(0..=j));
                }
            }
            let mut done = vec![0u32; tasks];
            for (n, &t) in sequence.iter().enumerate() {
                let [c, k, beta] = theta[t];
                let elsewhere = (n as u32 - done[t]) as f64;
                let p_eff = f64::from(done[t]) + tau * elsewhere;
                let y = (c + k * (-beta * p_eff).exp() + 6.0 * normal(&mut rng)).max(1.0);
                csv.push_str(&format!("person{i},task{t},{},{y:.2}\n", done[t]));
                done[t] += 1;
            }
        }
        csv
    }

    fn estimate(csv: &str) -> TransferEstimate {
        estimate_transfer(&parse_population_csv(csv).unwrap()).unwrap()
    }

    /// The estimates, their standard errors, and the curvature's alone, on `runs` populations.
    fn z_scores(tau: f64, spread: f64, order: Order, runs: u64) -> Vec<(f64, f64, f64)> {
        (0..runs)
            .filter_map(|seed| {
                let csv = population(tau, spread, 30, 4, 6, order, 1000 + seed);
                let data = parse_population_csv(&csv).unwrap();
                let e = estimate_transfer(&data).unwrap();
                let l2 = curvature(&design(&data).tasks, e.tau, &mut Vec::new());
                e.se.map(|se| (e.tau, se, (-1.0 / l2).sqrt()))
            })
            .collect()
    }

    /// The calibration of the standard error quoted in the module
    /// documentation, on 80 populations per row (about 20 s in the test
    /// build); `PROFICIO_CALIBRATION_RUNS=200` repeats the documented study.
    #[test]
    fn the_standard_error_is_calibrated() {
        let populations = std::env::var("PROFICIO_CALIBRATION_RUNS")
            .ok()
            .and_then(|runs| runs.parse().ok())
            .unwrap_or(80);
        // Each row with the coverage the 200-population study measured.
        for (order, tau, spread, studied) in [
            (Order::Interleaved, 0.5, 0.0, 0.945),
            (Order::Interleaved, 0.5, 1.0, 0.945),
            (Order::Interleaved, 0.5, 2.0, 0.925),
            (Order::Interleaved, 0.2, 1.0, 0.945),
            (Order::Interleaved, 0.0, 1.0, 0.965),
            (Order::Counterbalanced, 0.5, 1.0, 0.94),
            (Order::Counterbalanced, 0.5, 2.0, 0.905),
        ] {
            let runs = z_scores(tau, spread, order, populations);
            let inside: Vec<&(f64, f64, f64)> =
                runs.iter().filter(|r| r.0 > 0.0 && r.0 < 1.0).collect();
            let n = inside.len() as f64;
            let moments = |z: &dyn Fn(&(f64, f64, f64)) -> f64| {
                let mean = inside.iter().map(|r| z(r)).sum::<f64>() / n;
                let var = inside.iter().map(|r| (z(r) - mean).powi(2)).sum::<f64>() / (n - 1.0);
                (mean, var.sqrt())
            };
            let (mean, sd) = moments(&|r| (r.0 - tau) / r.1);
            let (_, sd_curvature) = moments(&|r| (r.0 - tau) / r.2);
            // Coverage of every run's interval, at a boundary too.
            let cover = runs
                .iter()
                .filter(|r| (r.0 - tau).abs() < 1.96 * r.1)
                .count() as f64
                / runs.len() as f64;
            let se = runs.iter().map(|r| r.1).sum::<f64>() / runs.len() as f64;
            println!(
                "{order:?}, tau {tau}, spread {spread}: {} of {} inside (0, 1), mean se {se:.4}, \
                 error / se (inside) mean {mean:.2} sd {sd:.2} (curvature alone: sd \
                 {sd_curvature:.2}), |tau^ - tau| < 1.96 se in {:.1}%",
                inside.len(),
                runs.len(),
                100.0 * cover
            );
            // The coverage within three binomial standard errors of the
            // study's, and the errors' sd (whose standard error is about
            // sd / sqrt(2 n)) within three of 1.1.
            let binomial = (studied * (1.0 - studied) / runs.len() as f64).sqrt();
            assert!(
                cover > studied - 3.0 * binomial,
                "{order:?} {tau} {spread}: sd {sd}, cover {cover}"
            );
            let limit = 1.1 * (1.0 + 3.0 / (2.0 * n).sqrt());
            assert!(
                tau == 0.0 || sd < limit,
                "{order:?} {tau} {spread}: sd {sd} over {limit}"
            );
        }
    }

    #[test]
    fn a_known_transfer_is_recovered_from_interleaved_orders() {
        let e = estimate(&population(0.5, 1.0, 30, 4, 6, Order::Interleaved, 7));
        assert!(e.identified && e.note.is_none(), "{e:?}");
        let se = e.se.unwrap();
        // 720 rows: the calibration's se is about 0.08.
        assert!(se > 0.02 && se < 0.2, "{e:?}");
        assert!((e.tau - 0.5).abs() < 3.0 * se, "{e:?}");
        // The unit of the durations changes nothing.
        let data =
            parse_population_csv(&population(0.5, 1.0, 30, 4, 6, Order::Interleaved, 7)).unwrap();
        let mut scaled = data.clone();
        for task in &mut scaled.tasks {
            for person in &mut task.people {
                for d in &mut person.durations {
                    d.1 *= 1e200;
                }
            }
        }
        let s = estimate_transfer(&scaled).unwrap();
        assert!((s.tau - e.tau).abs() < 1e-6, "{s:?} vs {e:?}");
        assert!((s.se.unwrap() - se).abs() < 1e-6 * se, "{s:?} vs {e:?}");
    }

    #[test]
    fn a_known_transfer_is_recovered_from_counterbalanced_blocks() {
        let e = estimate(&population(0.5, 1.0, 30, 4, 6, Order::Counterbalanced, 8));
        assert!(e.identified, "{e:?}");
        let se = e.se.unwrap();
        assert!(se > 0.02 && se < 0.25, "{e:?}");
        assert!((e.tau - 0.5).abs() < 3.0 * se, "{e:?}");
    }

    #[test]
    fn prior_skills_carry_an_identified_transfer() {
        use crate::learning::{self, PriorConfig};
        let config = PriorConfig {
            bootstrap: 0,
            ..PriorConfig::default()
        };
        let csv = population(0.5, 1.0, 30, 4, 6, Order::Interleaved, 7);
        let estimate = learning::prior_transfer(&csv).unwrap();
        assert!(estimate.identified);
        let (skills, with) =
            learning::prior_skills_with_transfer(&csv, "new", None, &config).unwrap();
        assert_eq!(with, estimate);
        assert_eq!(skills.len(), 4);
        for s in &skills {
            assert_eq!(s.extra[TRANSFER_FIELD], serde_json::json!(estimate.tau));
        }
        let blocked = population(0.5, 1.0, 30, 4, 6, Order::Blocked, 7);
        for s in learning::prior_skills(&blocked, "new", None, &config).unwrap() {
            assert!(!s.extra.contains_key(TRANSFER_FIELD), "{s:?}");
        }
        assert!(learning::prior_transfer("person,task\n").is_err());
    }

    #[test]
    fn no_transfer_is_estimated_near_0() {
        let e = estimate(&population(0.0, 1.0, 30, 4, 6, Order::Interleaved, 9));
        assert!(e.identified, "{e:?}");
        let se = e.se.unwrap();
        assert!(se > 0.0 && se < 0.1, "{e:?}");
        assert!(e.tau < 3.0 * se, "{e:?}");
    }

    #[test]
    fn the_same_order_for_everybody_does_not_identify_transfer() {
        let blocked = estimate(&population(0.5, 1.0, 30, 4, 6, Order::Blocked, 10));
        assert_eq!(
            blocked,
            TransferEstimate {
                tau: 0.0,
                se: None,
                identified: false,
                note: Some(BLOCKED_NOTE.to_string()),
            }
        );
        // A common interleaved order: task0, task1, task0, task1, ...
        let mut csv = String::from("person,task,repetition,duration\n");
        for i in 0..8 {
            for r in 0..5 {
                for t in 0..2 {
                    let y = 50.0 + 30.0 * (-0.4 * (2 * r + t) as f64).exp() + (i % 3) as f64;
                    csv.push_str(&format!("p{i},t{t},{r},{y}\n"));
                }
            }
        }
        let common = estimate(&csv);
        assert!(!common.identified && common.tau == 0.0 && common.se.is_none());
        assert!(common.note.unwrap().contains("same order"));
    }

    #[test]
    fn one_task_or_unknown_orders_leave_transfer_at_0() {
        let one = estimate("person,task,repetition,duration\na,t,0,10\na,t,1,9\na,t,2,8\n");
        assert!(!one.identified && one.tau == 0.0);
        assert!(one.note.unwrap().contains("one task"));
        // Tasks done by different people: no practice elsewhere.
        let mut csv = String::from("person,task,repetition,duration\n");
        for i in 0..6 {
            for r in 0..4 {
                csv.push_str(&format!("p{i},t{},{r},{}\n", i % 2, 20 + i - r));
            }
        }
        let apart = estimate(&csv);
        assert!(!apart.identified && apart.note.unwrap().contains("no practice elsewhere"));
        // Hand-made data without the order.
        let mut data =
            parse_population_csv(&population(0.5, 1.0, 6, 2, 3, Order::Interleaved, 11)).unwrap();
        for task in &mut data.tasks {
            for person in &mut task.people {
                person.elsewhere.clear();
            }
        }
        let unknown = estimate_transfer(&data).unwrap();
        assert!(!unknown.identified && unknown.note.unwrap().contains("not known"));
    }

    #[test]
    fn malformed_data_are_errors_and_odd_data_are_not() {
        let good =
            parse_population_csv(&population(0.5, 1.0, 6, 2, 3, Order::Interleaved, 12)).unwrap();
        let mut short = good.clone();
        short.tasks[0].people[0].elsewhere.pop();
        let m = estimate_transfer(&short).unwrap_err().to_string();
        let place = format!(
            "task `{}`, person `{}`",
            good.tasks[0].name, good.tasks[0].people[0].name
        );
        assert!(
            m.starts_with(&place) && m.contains("counts of practice elsewhere"),
            "{m}"
        );
        let mut nan = good.clone();
        nan.tasks[1].people[2].durations[0].1 = f64::NAN;
        let m = estimate_transfer(&nan).unwrap_err().to_string();
        assert!(m.contains(&format!("task `{}`", good.tasks[1].name)), "{m}");
        assert!(m.contains("NaN is out of range: a duration"), "{m}");
        // Constant durations, a person with one row, huge and tiny durations: an
        // estimate (or a note), never a panic or a non-finite number.
        let mut csv = String::from("person,task,repetition,duration\n");
        for (i, y) in ["5", "5", "1e300", "1e-300"].iter().enumerate() {
            for r in 0..3 {
                for t in 0..2 {
                    csv.push_str(&format!("p{i},t{t},{r},{y}\n"));
                }
            }
            if i % 2 == 0 {
                csv.push_str(&format!("p{i},t2,0,{y}\n"));
            }
        }
        csv.push_str("q,t0,0,7\nq,t1,0,9\nq,t0,1,8\n");
        let e = estimate(&csv);
        assert!(!e.identified && e.note.unwrap().contains("durations differ"));
        // One task's durations all alike: the other task still gives an estimate.
        let mut flat = good.clone();
        for person in &mut flat.tasks[0].people {
            for d in &mut person.durations {
                d.1 = 5.0;
            }
        }
        let e = estimate_transfer(&flat).unwrap();
        assert!(
            e.identified && e.tau.is_finite() && (0.0..=1.0).contains(&e.tau),
            "{e:?}"
        );
        assert!(e.se.is_none_or(|se| se.is_finite() && se > 0.0), "{e:?}");
        let empty = PopulationData { tasks: Vec::new() };
        assert!(!estimate_transfer(&empty).unwrap().identified);
    }
}
