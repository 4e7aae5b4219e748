//! The analytical and numerical evaluators of a schedule.
//!
//! Each walks the plan's slots once in topological order: a start is the *max*
//! of the agent's previous finish and the precedences' releases, a finish is
//! the start plus the duration (a *sum*). They differ in how they represent a
//! distribution and therefore in what they promise:
//!
//! | method | represents a finish as | promise |
//! | --- | --- | --- |
//! | [`bound`] | one Gaussian, plus a risk budget | an upper bound of the quantiles and miss probabilities |
//! | [`grid`] | its cdf on a uniform time grid | `quadrature`: the independence model's distribution (a numerical reference); `grid-bound`: a rigorous upper bound |
//! | [`clark`] | a canonical form over independent sources (correlations kept) | an estimate, no bound |
//! | [`bound_paper`] | one Gaussian, by the source paper's 12-point line search | none: called a bound, but carries no risk budget |
//! | [`mean`] | one number, with every duration at its expected value | a lower bound of the makespan's mean; each deadline missed with probability 0 or 1 |
//!
//! [`montecarlo`] samples the full model: it is the ground truth of the others.
//! Every evaluator returns an [`Estimate`](crate::estimate::Estimate);
//! [`crate::evaluation`] dispatches to them and splits the risk.

pub mod bound;
pub mod bound_paper;
pub mod clark;
pub mod grid;
pub mod mean;
pub mod montecarlo;
