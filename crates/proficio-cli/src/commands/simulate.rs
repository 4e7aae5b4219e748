//! `proficio simulate`: one simulated session, round by round.

use std::io::Write;

use comfy_table::Cell;
use proficio::format::{AgentKind, SkillEntry};
use proficio::online::limits::check_model_transfer;
use proficio::online::{SimulationConfig, TeamConfig, simulate};
use proficio::{Plan, Problem, Schedule};

use crate::args::SimulateArgs;
use crate::commands::print_json;
use crate::commands::session::{config, load_template, usage};
use crate::commands::show::terminal_width;
use crate::failure::Failure;
use crate::input::in_file;
use crate::render::{moves_text, num, schedule_gantt, table};

/// Runs the simulation and prints the report (or the trace).
pub fn run(args: &SimulateArgs) -> Result<(), Failure> {
    let team = TeamConfig {
        spread: args.spread,
        shared: args.shared,
        transfer: args.transfer,
    };
    team.check().map_err(usage)?;
    let model_transfer = match args.model_transfer.as_deref() {
        None => Some(args.transfer),
        Some("template") => None,
        Some(text) => match text.parse::<f64>() {
            Ok(t) if check_model_transfer(t).is_ok() => Some(t),
            _ => {
                return Err(Failure::Usage(format!(
                    "--model-transfer must be a share in [0, 1] or `template`, found `{text}`"
                )));
            }
        },
    };
    let session = config(&args.session, None)?;
    let template = load_template(&args.problem)?;
    let simulation = SimulationConfig {
        session,
        team,
        replan: args.replan,
        model_transfer,
    };
    let trace =
        simulate(&template, &simulation, args.session.seed).map_err(in_file(&args.problem))?;
    if args.json {
        return print_json(&trace);
    }
    let width = args.width.unwrap_or_else(terminal_width);
    let problem = Problem::from_file(template.clone()).map_err(in_file(&args.problem))?;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "Simulated session: {} rounds, strategy {}, seed {}; people differ by {} x the prior's \
         spread, {:.0}% of it shared across tasks{}.",
        trace.rounds.len(),
        trace.strategy,
        trace.seed,
        args.spread,
        100.0 * args.shared,
        if args.transfer > 0.0 {
            format!(
                "; {:.0}% of practice at other tasks counts toward a task",
                100.0 * args.transfer
            )
        } else {
            String::new()
        }
    )?;
    let mut before: Vec<SkillEntry> = template.skills.clone();
    for round in &trace.rounds {
        let schedule = Schedule::from_file(&problem, &round.schedule)
            .expect("the session's schedules are valid");
        let plan = Plan::new(&problem, &schedule);
        let timing = round.observed_timing(&problem, &plan);
        writeln!(
            out,
            "\n== Round {} of {} ({}{})",
            round.round,
            trace.rounds.len(),
            if round.explore {
                format!(
                    "exploring: {} job{} moved",
                    round.explored.len(),
                    if round.explored.len() == 1 { "" } else { "s" }
                )
            } else if round.lambda > 0.0 {
                "exploiting: nothing moved".into()
            } else {
                "exploiting".into()
            },
            if round.lambda > 0.0 {
                format!(", lambda {:.1}", round.lambda)
            } else {
                String::new()
            }
        )?;
        writeln!(out, "Robot: \"{}\"", round.announcement)?;
        if !round.explored.is_empty() {
            writeln!(
                out,
                "Moved by exploring (to another agent than the exploiting schedule's): {}",
                moves_text(&trace.session.history()[round.round as usize - 1].explored_moves())
            )?;
        }
        writeln!(out)?;
        write!(
            out,
            "{}",
            schedule_gantt(&problem, &schedule, &timing, width)
        )?;
        writeln!(
            out,
            "makespan {:.1} s observed, {:.1} s expected{}\n",
            round.makespan,
            round.expected_makespan,
            match round.replans {
                0 => String::new(),
                1 => "; re-planned once while it ran".into(),
                n => format!("; re-planned {n} times while it ran"),
            }
        )?;
        writeln!(out, "{}", estimate_moves(&template, &before, round)?)?;
        before = round.skills.clone();
    }
    let mut summary = table(&[
        "round",
        "mode",
        "jobs moved",
        "expected makespan",
        "observed makespan",
    ]);
    for round in &trace.rounds {
        summary.add_row(vec![
            num(round.round),
            Cell::new(if round.explore { "explore" } else { "exploit" }),
            num(round.explored.len()),
            num(format!("{:.1}", round.expected_makespan)),
            num(format!("{:.1}", round.makespan)),
        ]);
    }
    writeln!(out, "\n{summary}")?;
    if let (Some(first), Some(last)) = (trace.rounds.first(), trace.rounds.last()) {
        writeln!(
            out,
            "makespan improvement from round 1 to round {}: {:.1} s",
            last.round,
            first.makespan - last.makespan
        )?;
    }
    out.flush()?;
    Ok(())
}

/// A table of the people's skills observed in a round: the times, and the
/// expected duration of the next repetition before and after the update.
fn estimate_moves(
    template: &proficio::format::ProblemFile,
    before: &[SkillEntry],
    round: &proficio::online::simulate::SimulatedRound,
) -> Result<String, Failure> {
    let humans: Vec<&str> = template
        .agents
        .iter()
        .filter(|a| a.kind == AgentKind::Human)
        .map(|a| a.id.as_str())
        .collect();
    let mut t = table(&[
        "person",
        "task",
        "observed (s)",
        "estimate before",
        "estimate now",
    ]);
    // The curve at the practice that counts now (with transfer, practice elsewhere too).
    let next = proficio::learning::next_mean_of;
    let mut rows = 0;
    for (i, skill) in round.skills.iter().enumerate() {
        if !humans.contains(&skill.agent.as_str()) {
            continue;
        }
        let times: Vec<String> = round
            .observations
            .iter()
            .filter(|o| o.agent == skill.agent && o.task == skill.task)
            .map(|o| format!("{:.1}", o.duration))
            .collect();
        if times.is_empty() {
            continue;
        }
        let (old, old_sd) = before
            .iter()
            .position(|s| s.agent == skill.agent && s.task == skill.task)
            .map_or((f64::NAN, f64::NAN), |j| (next(before, j), before[j].sd));
        t.add_row(vec![
            Cell::new(&skill.agent),
            Cell::new(&skill.task),
            num(times.join(", ")),
            num(format!("{old:.1} ±{old_sd:.1}")),
            num(format!("{:.1} ±{:.1}", next(&round.skills, i), skill.sd)),
        ]);
        rows += 1;
    }
    Ok(if rows == 0 {
        "(no person worked this round)".into()
    } else {
        format!("How the estimates moved (expected duration of the next repetition, s):\n{t}")
    })
}
