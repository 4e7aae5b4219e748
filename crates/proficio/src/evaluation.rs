//! The result of evaluating a schedule, in the shape of `FORMAT.md`'s evaluation
//! output: the dispatch to the evaluators and the split of the risk over the
//! deadlines.
//!
//! The evaluators ([`crate::evaluators`]) return an [`Estimate`] (defined in
//! [`crate::estimate`], below both them and this module, and re-exported
//! here); none of them imports this module. [`estimate_mean`] is re-exported
//! from [`crate::evaluators::mean`].

use serde::{Deserialize, Serialize};

pub use crate::estimate::{
    Estimate, GaussianSummary, MakespanSummary, QuantilePoint, REPORTED_LEVELS, Resolution,
};
use crate::evaluators::bound::{self, BoundConfig};
use crate::evaluators::grid::{self, GridConfig};
pub use crate::evaluators::mean::estimate_mean;
use crate::evaluators::montecarlo::{MonteCarlo, estimate_montecarlo};
use crate::evaluators::{bound_paper, clark};
use crate::format::FORMAT_VERSION;
use crate::model::{Deadline, Problem};
use crate::risk::{self, RiskAllocation};
use crate::timing::Plan;

/// An evaluation method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Method {
    /// The Gaussian upper bound with a risk budget (the default).
    Bound,
    /// The source paper's Gaussian bound, reproduced for comparison.
    BoundPaper,
    /// A rigorous numerical upper bound on a grid with masses rounded up.
    GridBound,
    /// Clark's moment matching with correlations: an estimate.
    Clark,
    /// The independence model's exact distribution on a grid (the paper's reference).
    Quadrature,
    /// Every duration at its expected value: one deterministic pass.
    Mean,
    /// Seeded Monte Carlo sampling of the exact model.
    #[serde(rename = "montecarlo")]
    MonteCarlo,
}

impl Method {
    /// Every method, in the order of `--help`.
    pub const ALL: [Method; 7] = [
        Method::Bound,
        Method::BoundPaper,
        Method::GridBound,
        Method::Clark,
        Method::Quadrature,
        Method::Mean,
        Method::MonteCarlo,
    ];

    /// The method of a name (as [`Method::as_str`] writes it), if any.
    pub fn from_name(name: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.as_str() == name)
    }

    /// The method's name in files and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Bound => "bound",
            Method::BoundPaper => "bound-paper",
            Method::GridBound => "grid-bound",
            Method::Clark => "clark",
            Method::Quadrature => "quadrature",
            Method::Mean => "mean",
            Method::MonteCarlo => "montecarlo",
        }
    }
}

/// Turns an estimate into an evaluation: splits the risk, marks each deadline.
pub fn finish(
    problem: &Problem,
    method: Method,
    estimate: Estimate,
    allocation: RiskAllocation,
) -> Evaluation {
    // The common charge is reserved once from the risk; the rest is split over
    // the deadlines by their own miss probabilities, and each share then
    // carries the charge again so that `met` reads `p_miss <= risk`.
    let charge = estimate.charge;
    let own: Vec<f64> = estimate
        .p_miss
        .iter()
        .map(|p| (p - charge).max(0.0))
        .collect();
    let shares: Vec<f64> = risk::shares(allocation, (problem.risk() - charge).max(0.0), &own)
        .into_iter()
        .map(|s| s + charge)
        .collect();
    let deadlines: Vec<DeadlineOutcome> = estimate
        .p_miss
        .iter()
        .zip(&shares)
        .enumerate()
        .map(|(index, (&p_miss, &risk))| DeadlineOutcome {
            index,
            risk,
            p_miss,
            met: p_miss <= risk,
        })
        .collect();
    let robust = deadlines.iter().all(|d| d.met);
    Evaluation {
        version: FORMAT_VERSION,
        method,
        risk: problem.risk(),
        makespan: estimate.makespan,
        deadlines,
        robust,
        allocation,
        p_all_met: estimate.p_all_met,
        charge: (charge > 0.0).then_some(charge),
        quantiles: estimate.quantiles,
        samples: estimate.samples,
        seed: estimate.seed,
        dominating_gaussian: estimate.dominating_gaussian,
        resolution: estimate.resolution,
    }
}

/// Settings of every evaluator; each method reads the part it needs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EvaluateOptions {
    /// How the risk is split over the deadlines.
    pub allocation: RiskAllocation,
    /// Samples and seed of `montecarlo`.
    pub montecarlo: MonteCarlo,
    /// Budget of `bound`.
    pub bound: BoundConfig,
    /// Grid of `quadrature` and `grid-bound`.
    pub grid: GridConfig,
}

/// How one deadline fares.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DeadlineOutcome {
    /// Position of the deadline in the problem's list.
    pub index: usize,
    /// This deadline's share of the overall risk.
    pub risk: f64,
    /// Probability that it is missed, as the method computes it.
    pub p_miss: f64,
    /// `p_miss <= risk`.
    pub met: bool,
}

/// An evaluation, serialised exactly as `FORMAT.md` describes (plus optional fields).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Evaluation {
    /// Format version.
    pub version: u32,
    /// The method that produced this.
    pub method: Method,
    /// The overall risk.
    pub risk: f64,
    /// The makespan distribution.
    pub makespan: MakespanSummary,
    /// Each deadline, in problem order.
    pub deadlines: Vec<DeadlineOutcome>,
    /// Every deadline met.
    pub robust: bool,
    /// How the risk was split over the deadlines.
    pub allocation: RiskAllocation,
    /// Probability that every deadline is met, where the method computes it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p_all_met: Option<f64>,
    /// For `bound`: the probability common to every `p_miss` (see [`Estimate::charge`]);
    /// each deadline's `risk` share includes it, and they overlap by it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub charge: Option<f64>,
    /// Makespan quantiles at a few levels, where the method computes them.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub quantiles: Vec<QuantilePoint>,
    /// Number of samples, for sampling methods.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub samples: Option<usize>,
    /// The seed, for sampling methods.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// For `bound`: the Gaussian that dominates the makespan on its central
    /// range (formerly reported as `makespan.mean` and `makespan.sd`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dominating_gaussian: Option<GaussianSummary>,
    /// For sampling methods: what the samples cannot resolve.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub resolution: Option<Resolution>,
}

/// The deterministic evaluation with expected durations (uniform risk shares).
pub fn evaluate_mean(problem: &Problem, plan: &Plan) -> Evaluation {
    finish(
        problem,
        Method::Mean,
        estimate_mean(plan),
        RiskAllocation::Uniform,
    )
}

/// Evaluates a plan by Monte Carlo with uniform risk shares.
pub fn evaluate_montecarlo(problem: &Problem, plan: &Plan, config: MonteCarlo) -> Evaluation {
    finish(
        problem,
        Method::MonteCarlo,
        estimate_montecarlo(problem, plan, config),
        RiskAllocation::Uniform,
    )
}

/// An evaluation that a method refuses to run.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum EvaluateError {
    /// A grid method would exceed its memory budget.
    TooLarge {
        /// The method.
        method: Method,
        /// What it would need.
        source: grid::GridError,
    },
}

impl std::fmt::Display for EvaluateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EvaluateError::TooLarge { method, source } => {
                write!(f, "--method {}: {source}", method.as_str())
            }
        }
    }
}

impl std::error::Error for EvaluateError {}

/// What the chosen method computes of a plan, before the risk is split, or
/// why it refuses to (only the grid methods do, over their memory budget).
pub fn try_estimate(
    problem: &Problem,
    plan: &Plan,
    method: Method,
    options: &EvaluateOptions,
) -> Result<Estimate, EvaluateError> {
    let refused = |source| EvaluateError::TooLarge { method, source };
    Ok(match method {
        Method::Mean => estimate_mean(plan),
        Method::MonteCarlo => estimate_montecarlo(problem, plan, options.montecarlo),
        Method::Bound => bound::estimate(problem, plan, &options.bound),
        Method::BoundPaper => bound_paper::estimate(problem, plan),
        Method::GridBound => {
            grid::try_estimate_grid_bound(problem, plan, &options.grid).map_err(refused)?
        }
        Method::Clark => clark::estimate(problem, plan),
        Method::Quadrature => {
            grid::try_estimate_quadrature(problem, plan, &options.grid).map_err(refused)?
        }
    })
}

/// What the chosen method computes of a plan, before the risk is split, with
/// no memory budget (`options.grid.memory_budget` is ignored; see
/// [`try_estimate`]).
pub fn estimate(
    problem: &Problem,
    plan: &Plan,
    method: Method,
    options: &EvaluateOptions,
) -> Estimate {
    let mut unlimited = *options;
    unlimited.grid.memory_budget = None;
    try_estimate(problem, plan, method, &unlimited)
        .expect("without a memory budget no method refuses")
}

/// Evaluates a plan with the chosen method, or says why the method refuses.
pub fn try_evaluate(
    problem: &Problem,
    plan: &Plan,
    method: Method,
    options: &EvaluateOptions,
) -> Result<Evaluation, EvaluateError> {
    let estimate = try_estimate(problem, plan, method, options)?;
    Ok(finish(problem, method, estimate, options.allocation))
}

/// Evaluates a plan with the chosen method, with no memory budget (see
/// [`estimate`] and [`try_evaluate`]).
pub fn evaluate(
    problem: &Problem,
    plan: &Plan,
    method: Method,
    options: &EvaluateOptions,
) -> Evaluation {
    let estimate = estimate(problem, plan, method, options);
    finish(problem, method, estimate, options.allocation)
}

/// A deadline that a schedule misses at its share of the risk, and by how much.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeadlineAtRisk {
    /// Position of the deadline in the problem's list.
    pub index: usize,
    /// The deadline in words.
    pub constraint: String,
    /// Its share of the overall risk.
    pub share: f64,
    /// Its miss probability (an upper bound, from `bound`).
    pub p_miss: f64,
    /// For an absolute deadline: how late the job finishes at the confidence
    /// that its share demands, seconds (the bound's finish quantile minus `by`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub late: Option<f64>,
}

/// The deadlines that a `bound` evaluation of `plan` finds missed, with the
/// lateness of absolute ones at their share's confidence.
pub fn deadlines_at_risk(
    problem: &Problem,
    plan: &Plan,
    evaluation: &Evaluation,
    config: &BoundConfig,
) -> Vec<DeadlineAtRisk> {
    if evaluation.robust {
        return Vec::new();
    }
    let mut workspace = bound::BoundWorkspace::default();
    workspace.run(plan, problem.risk(), config);
    let charge = evaluation.charge.unwrap_or(0.0);
    problem
        .deadlines()
        .iter()
        .zip(&evaluation.deadlines)
        .filter(|(_, outcome)| !outcome.met)
        .map(|(deadline, outcome)| {
            let late = match *deadline {
                Deadline::Absolute { job, by } => {
                    // The finish time that the share allows, against the deadline.
                    let (g, _) = workspace.finish_of(plan.slot(job));
                    let own = (outcome.risk - charge).max(1e-300);
                    Some(g.mean + g.sd() * crate::normal::inverse_sf(own) - by)
                }
                Deadline::Relative { .. } => None,
            };
            DeadlineAtRisk {
                index: outcome.index,
                constraint: problem.describe_deadline(deadline),
                share: outcome.risk,
                p_miss: outcome.p_miss,
                late,
            }
        })
        .collect()
}
