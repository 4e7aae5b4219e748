//! The `mean` evaluator: every duration at its expected value, one
//! deterministic pass of the timing.

use crate::estimate::{Estimate, MakespanSummary};
use crate::timing::Plan;

/// The deterministic estimate with expected durations: each deadline is
/// missed with probability 0 or 1, and the makespan has no spread. Its mean is
/// a lower bound of the makespan's mean (the makespan is a convex function of
/// the durations, so Jensen's inequality applies). Cost: one timing pass,
/// `O(jobs + precedences)` time and `O(jobs)` memory.
pub fn estimate_mean(plan: &Plan) -> Estimate {
    let timing = plan.expected_timing();
    let p_miss: Vec<f64> = timing
        .deadline_slack
        .iter()
        .map(|&slack| if slack < 0.0 { 1.0 } else { 0.0 })
        .collect();
    let all_met = p_miss.iter().all(|&p| p == 0.0);
    Estimate {
        makespan: MakespanSummary::new(timing.makespan, 0.0, timing.makespan),
        p_miss,
        p_all_met: Some(if all_met { 1.0 } else { 0.0 }),
        quantiles: Vec::new(),
        samples: None,
        seed: None,
        charge: 0.0,
        dominating_gaussian: None,
        resolution: None,
    }
}
