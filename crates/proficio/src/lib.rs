//! proficio: scheduling human-robot teams whose human members learn.
//!
//! The library holds the algorithms and does no file, terminal or network I/O:
//! it parses and writes text, takes seeds explicitly, and returns typed errors.
//!
//! - [`format`](mod@format): the version-1 file formats as plain serde data.
//! - [`Problem`] ([`model`]): the validated, index-based problem.
//! - [`Schedule`] ([`schedule`]): a validated assignment and order of jobs.
//! - [`Plan`] ([`timing`]): a schedule compiled for one-pass timing.
//! - [`evaluation`], [`evaluators`] and [`montecarlo`]: what a schedule achieves (each
//!   evaluator returns an [`estimate::Estimate`]), and
//!   [`risk`]: how the overall risk is split over the deadlines.
//! - [`generate`]: random problems by the paper's simulation recipe.
//! - [`learning`]: population priors and updates of each person's learning curve.
//! - [`online`]: the rounds loop ([`online::Session`]), exploration strategies and a
//!   simulated team.
//! - [`benchmarks`]: deterministic problems shaped like the public human-robot benchmarks.
//! - [`stats`]: the statistical tests (Shapiro-Wilk, Kruskal-Wallis, Dunn, Wilcoxon, the
//!   analysis of variance, Levene, Tukey's HSD, Friedman) and the random-intercept mixed model.
//! - [`study`]: recorded study data (CSV) and the makespan-improvement analysis.
//!
//! ```
//! use proficio::{MonteCarlo, Plan, Problem, Schedule, evaluation};
//!
//! let problem = Problem::from_json(r#"{
//!   "version": 1,
//!   "agents": [{"id": "ann", "kind": "human"}],
//!   "skills": [{"agent": "ann", "task": "weld", "c": 50, "k": 30, "beta": 0.5, "sd": 0}],
//!   "jobs": [{"id": "w1", "task": "weld"}, {"id": "w2", "task": "weld"}]
//! }"#)?;
//! let schedule = Schedule::from_json(&problem, r#"{"version": 1, "agents": {"ann": ["w1", "w2"]}}"#)?;
//! let plan = Plan::new(&problem, &schedule);
//! let result = evaluation::evaluate_mean(&problem, &plan);
//! // 50 + 30 for the first weld, 50 + 30 e^-0.5 for the second.
//! assert!((result.makespan.mean - (160.0 + 30.0 * (-0.5f64).exp() - 30.0)).abs() < 1e-9);
//! # Ok::<(), proficio::InputError>(())
//! ```

pub mod benchmarks;
pub mod bundled;
pub mod constraints;
pub mod csv;
pub mod error;
pub mod estimate;
pub mod evaluation;
pub mod evaluators;
pub mod format;
pub mod generate;
mod graph;
pub mod ids;
pub mod learning;
pub mod model;
pub mod normal;
pub mod observations;
pub mod online;
pub mod parse;
pub mod risk;
pub mod schedule;
pub mod search;
pub mod stats;
pub mod study;
pub mod survey;
pub mod timing;

pub use error::InputError;
pub use evaluation::{Evaluation, Method};
pub use ids::{AgentId, JobId, TaskId};
// Monte Carlo lives with the other evaluators; `proficio::montecarlo` stays a
// path to it for the front ends and the tests that name it so.
pub use evaluators::montecarlo;
pub use evaluators::montecarlo::MonteCarlo;
pub use model::{Agent, Deadline, Job, LearningCurve, Precedence, Problem, Skill, Task};
pub use schedule::Schedule;
pub use timing::{Plan, Timing};
