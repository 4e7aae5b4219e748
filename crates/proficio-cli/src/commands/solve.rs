//! `proficio solve`.

use std::io::Write;

use comfy_table::Cell;
use indicatif::{ProgressBar, ProgressStyle};
use proficio::evaluation::{EvaluateOptions, deadlines_at_risk, evaluate};
use proficio::format::ScheduleFile;
use proficio::risk::RiskAllocation;
use proficio::search::cp::Surrogate;
use proficio::search::evolution::Stop;
use proficio::search::objective::{MakespanMode, Objective};
use proficio::search::solve::{SolveConfig, Start, solve, start_from};
use proficio::{Deadline, Method, Plan, Problem, Schedule};

use crate::args::{AllocationArg, MakespanArg, SolveArgs};
use crate::commands::print_json;
use crate::failure::Failure;
use crate::input::{check_stdin_once, in_file, load_problem, read_text};
use crate::render::{deadline_text, num, table};

/// The start schedule (read and checked against the problem) and its pins.
fn start(args: &SolveArgs, problem: &Problem) -> Result<Start, Failure> {
    let file = match &args.start {
        None => None,
        Some(path) => {
            let parsed: ScheduleFile =
                proficio::parse::from_text(&read_text(path)?).map_err(in_file(path))?;
            let schedule = Schedule::from_file(problem, &parsed).map_err(in_file(path))?;
            Some((parsed, schedule))
        }
    };
    start_from(
        problem,
        file.as_ref().map(|(f, s)| (f, s.clone())),
        &args.pin,
    )
    .map_err(|e| Failure::Usage(e.to_string()))
}

/// Runs the search and prints the schedule, with a summary on stderr.
pub fn run(args: &SolveArgs) -> Result<(), Failure> {
    let allocation = match args.risk_allocation {
        AllocationArg::Uniform => RiskAllocation::Uniform,
        AllocationArg::Optimized => RiskAllocation::Optimized,
    };
    let config = SolveConfig {
        objective: Objective {
            lambda: args.lambda,
            makespan: match args.makespan {
                MakespanArg::Bound => MakespanMode::Bound,
                MakespanArg::Mean => MakespanMode::Mean,
            },
            allocation,
            ..Objective::default()
        },
        population: args.population,
        generations: args.generations,
        time_limit: args.time_limit,
        seed: args.seed,
        cp_start_jobs: args.cp_start_jobs,
        cp_repair_jobs: args.cp_repair_jobs,
    };
    config.check().map_err(|e| Failure::Usage(e.to_string()))?;
    let mut files = vec![args.problem.as_str()];
    files.extend(args.start.as_deref());
    check_stdin_once(&files)?;
    let problem = load_problem(&args.problem)?;
    let start = start(args, &problem)?;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new_spinner().with_style(
            ProgressStyle::with_template("{spinner} {elapsed} {msg}").expect("a valid template"),
        )
    };
    let solution = solve(&problem, &config, start, &mut |p| {
        bar.set_message(format!(
            "generation {}: z = {:.1} ({}), {} schedules scored",
            p.generation,
            p.best.z,
            if p.best.robust {
                "robust"
            } else {
                "not robust"
            },
            p.evaluations
        ));
        bar.tick();
    })
    .map_err(|e| Failure::Usage(e.to_string()))?;
    bar.finish_and_clear();
    let result = &solution.result;
    let best = &result.best;
    print_json(&solution.file)?;

    // The summary, from a full (refined) bound evaluation of the best schedule.
    let plan = Plan::new(&problem, &best.schedule);
    let options = EvaluateOptions {
        allocation,
        ..EvaluateOptions::default()
    };
    let evaluation = evaluate(&problem, &plan, Method::Bound, &options);
    let mut err = std::io::stderr().lock();
    let seconds = result.elapsed.as_secs_f64();
    writeln!(
        err,
        "proficio: {} generations, {} schedules scored ({} through the bound, {} remembered from an earlier generation, the rest screened out by a lower bound of their objective) in {:.2} s ({:.0} per second), {} restarts from the best{}",
        result.generations,
        result.evaluations,
        result.bounded,
        result.remembered,
        seconds,
        result.evaluations as f64 / seconds.max(1e-9),
        result.restarts,
        match result.stop {
            Stop::Time => ", stopped by the time limit",
            Stop::Generations => "",
        }
    )?;
    if let Some(cp) = &solution.cp_start {
        let surrogate = match cp.surrogate {
            Surrogate::Mean => "durations at their means".to_string(),
            Surrogate::Padded { z } => format!("durations padded to mean + {z:.3} sd"),
        };
        let found = match cp.makespan {
            Some(m) => format!(
                "makespan {m:.1} s{}",
                if cp.proven { " (proven optimal)" } else { "" }
            ),
            None => "no schedule that meets the deadlines".to_string(),
        };
        writeln!(
            err,
            "CP start ({surrogate}): {found} in {:.2} s, {}",
            cp.seconds,
            if cp.taken {
                "the search started from it"
            } else {
                "not better than the given start"
            }
        )?;
    }
    writeln!(
        err,
        "objective z = {:.2} = z1 {:.2} + lambda {} x z2 {:.4}; makespan {:.0}% quantile (bound) {:.1} s, \
         expected-duration makespan {:.1} s",
        best.score.z,
        best.score.z1,
        args.lambda,
        best.score.z2,
        100.0 * (1.0 - problem.risk()),
        evaluation.makespan.quantile,
        plan.expected_timing().makespan
    )?;
    if !problem.deadlines().is_empty() {
        let mut t = table(&[
            "deadline",
            "constraint",
            "risk share",
            "P(miss) bound",
            "met",
        ]);
        for (d, outcome) in problem.deadlines().iter().zip(&evaluation.deadlines) {
            t.add_row(vec![
                num(outcome.index),
                Cell::new(deadline_text(&problem, d)),
                num(format!("{:.2e}", outcome.risk)),
                num(format!("{:.2e}", outcome.p_miss)),
                Cell::new(if outcome.met { "yes" } else { "NO" }),
            ]);
        }
        writeln!(err, "{t}")?;
    }
    if evaluation.robust {
        writeln!(
            err,
            "robust: every deadline is met with probability at least {} (risk split {})",
            1.0 - problem.risk(),
            allocation_text(allocation)
        )?;
    } else {
        writeln!(
            err,
            "NOT ROBUST: no schedule found meets every deadline at risk {} (risk split {}); the \
             best one found is printed. Deadlines it misses:",
            problem.risk(),
            allocation_text(allocation)
        )?;
        for at_risk in deadlines_at_risk(&problem, &plan, &evaluation, &options.bound) {
            let mut line = format!(
                "  deadline {} ({}): share {:.2e}, miss probability up to {:.2e}",
                at_risk.index, at_risk.constraint, at_risk.share, at_risk.p_miss
            );
            if let Some(late) = at_risk.late {
                line.push_str(&format!(
                    "; finishes by {:.1} s at that confidence, {late:.1} s late",
                    late + deadline_by(&problem, at_risk.index)
                ));
            }
            writeln!(err, "{line}")?;
        }
    }
    Ok(())
}

/// How the risk was split, in words for the summary.
fn allocation_text(allocation: RiskAllocation) -> &'static str {
    match allocation {
        RiskAllocation::Optimized => "optimized: shares moved to the tight deadlines",
        RiskAllocation::Uniform => "uniform: equal shares",
    }
}

/// The `by` of an absolute deadline (0 for a relative one).
fn deadline_by(problem: &Problem, index: usize) -> f64 {
    match problem.deadlines()[index] {
        Deadline::Absolute { by, .. } => by,
        Deadline::Relative { .. } => 0.0,
    }
}
