//! Shared helpers of the fuzz targets: a small valid problem and schedule
//! built from the fuzzer's bytes.

use proficio::generate::{GeneratorConfig, generate};
use proficio::ids::JobId;
use proficio::{Problem, Schedule};

/// A small problem from the generator, shaped by the first bytes of `data`,
/// and a schedule whose agents the remaining bytes choose.
///
/// The generator is the source rather than arbitrary problems because the
/// properties checked (finite outputs, bounds above Monte Carlo) concern
/// valid problems; invalid ones are the `read_files` target's business.
pub fn small_problem(data: &[u8]) -> Option<(Problem, Schedule, u64)> {
    if data.len() < 14 {
        return None;
    }
    let seed = u64::from_le_bytes(data[..8].try_into().ok()?);
    let agents = 1 + usize::from(data[9] % 4);
    let humans = match data[10] % 6 {
        5 => None,
        h => Some(usize::from(h).min(agents)),
    };
    let config = GeneratorConfig {
        jobs: 1 + usize::from(data[8] % 12),
        agents,
        humans,
        repetitions: 1 + usize::from(data[11] % 4),
        // Risks that 20,000 Monte Carlo samples resolve (at least 20 samples
        // above the quantile), so that the bound comparison is meaningful.
        risk: [0.05, 0.01, 0.2, 0.001][usize::from(data[12] % 4)],
        deadline_share: f64::from(data[13]) / 255.0,
    };
    let file = generate(&config, seed).expect("a configuration in range generates");
    let problem = Problem::from_file(file).expect("a generated problem is valid");
    // Every precondition of a generated problem is on an earlier job, so lists
    // in job order never contradict the precedences, whichever agents run them.
    let mut lists = vec![Vec::new(); problem.agents().len()];
    let choices = &data[14..];
    for (j, job) in problem.jobs().iter().enumerate() {
        let skilled = problem.skilled_agents(job.task);
        let pick = choices.get(j).copied().unwrap_or(0);
        let agent = skilled[usize::from(pick) % skilled.len()];
        lists[agent.index()].push(JobId::from_index(j));
    }
    let schedule = Schedule::new(&problem, lists).expect("lists in job order are valid");
    Some((problem, schedule, seed))
}
