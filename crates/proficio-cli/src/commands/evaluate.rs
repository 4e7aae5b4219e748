//! `proficio evaluate`.

use proficio::evaluation::EvaluateOptions;
use proficio::evaluators::bound::{BoundConfig, Moments};
use proficio::evaluators::grid::GridConfig;
use proficio::risk::RiskAllocation;
use proficio::{Method, MonteCarlo, Plan, evaluation};

use crate::args::{AllocationArg, EvaluateArgs, MethodArg, MomentsArg};
use crate::commands::{check_samples, print_json};
use crate::failure::Failure;
use crate::input::{check_stdin_once, load_problem, load_schedule};

/// Evaluates a schedule and prints the evaluation JSON.
pub fn run(args: &EvaluateArgs) -> Result<(), Failure> {
    check_stdin_once(&[&args.problem, &args.schedule])?;
    check_samples(args.samples, false)?;
    if let Some(step) = args.grid_step
        && !(step.is_finite() && step > 0.0)
    {
        return Err(Failure::Usage(format!(
            "--grid-step must be a positive number of seconds, found {step}"
        )));
    }
    let problem = load_problem(&args.problem)?;
    let schedule = load_schedule(&args.schedule, &problem)?;
    let plan = Plan::new(&problem, &schedule);
    let method = match args.method {
        MethodArg::Bound => Method::Bound,
        MethodArg::BoundPaper => Method::BoundPaper,
        MethodArg::GridBound => Method::GridBound,
        MethodArg::Clark => Method::Clark,
        MethodArg::Quadrature => Method::Quadrature,
        MethodArg::Mean => Method::Mean,
        MethodArg::Montecarlo => Method::MonteCarlo,
    };
    let options = EvaluateOptions {
        allocation: match args.risk_allocation {
            AllocationArg::Uniform => RiskAllocation::Uniform,
            AllocationArg::Optimized => RiskAllocation::Optimized,
        },
        montecarlo: MonteCarlo {
            samples: args.samples,
            seed: args.seed,
        },
        grid: GridConfig {
            step: args.grid_step,
            memory_budget: Some(args.memory_budget),
            ..GridConfig::default()
        },
        bound: BoundConfig {
            moments: match args.moments {
                MomentsArg::Fast => Moments::Fast,
                MomentsArg::Tight => Moments::Tight,
            },
            ..BoundConfig::default()
        },
    };
    let evaluation = evaluation::try_evaluate(&problem, &plan, method, &options)
        .map_err(|refusal| Failure::Usage(refusal.to_string()))?;
    // What the samples cannot resolve is in the JSON too; say it where a
    // person reading the terminal sees it.
    if let Some(resolution) = &evaluation.resolution {
        for note in &resolution.notes {
            eprintln!("note: {note}");
        }
    }
    print_json(&evaluation)
}
