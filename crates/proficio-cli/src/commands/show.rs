//! `proficio show`.

use std::io::Write;

use comfy_table::Cell;
use proficio::evaluation::evaluate_montecarlo;
use proficio::format::AgentKind;
use proficio::{AgentId, MonteCarlo, Plan, Problem, Schedule, TaskId};

use crate::args::ShowArgs;
use crate::commands::check_samples;
use crate::failure::{Failure, display_name};
use crate::input::{check_stdin_once, load_problem, load_schedule};
use crate::render::{deadline_text, num, schedule_gantt, table};

/// Prints a summary of the problem and, if given, of the schedule.
pub fn run(args: &ShowArgs) -> Result<(), Failure> {
    let mut files = vec![args.problem.as_str()];
    files.extend(args.schedule.as_deref());
    check_stdin_once(&files)?;
    check_samples(args.samples, true)?;
    let problem = load_problem(&args.problem)?;
    let schedule = match &args.schedule {
        Some(file) => Some(load_schedule(file, &problem)?),
        None => None,
    };
    let mut out = std::io::stdout().lock();
    write!(out, "{}", problem_summary(&problem, &args.problem))?;
    if let (Some(schedule), Some(file)) = (&schedule, &args.schedule) {
        let width = args.width.unwrap_or_else(terminal_width);
        write!(
            out,
            "{}",
            schedule_summary(&problem, schedule, file, args, width)
        )?;
    }
    out.flush()?;
    Ok(())
}

/// The terminal's width from `COLUMNS`, or 100.
pub fn terminal_width() -> usize {
    std::env::var("COLUMNS")
        .ok()
        .and_then(|c| c.parse::<usize>().ok())
        .filter(|&c| c >= 40)
        .unwrap_or(100)
}

/// "3 agents, 12 tasks, ..." with singulars where they belong.
pub fn counts(problem: &Problem) -> String {
    [
        (problem.agents().len(), "agent"),
        (problem.tasks().len(), "task"),
        (problem.jobs().len(), "job"),
        (problem.precedences().len(), "precedence"),
        (problem.deadlines().len(), "deadline"),
    ]
    .iter()
    .map(|&(n, word)| plural(n, word))
    .collect::<Vec<_>>()
    .join(", ")
}

/// `n word` or `n words`.
pub fn plural(n: usize, word: &str) -> String {
    if n == 1 {
        format!("{n} {word}")
    } else {
        format!("{n} {word}s")
    }
}

fn problem_summary(problem: &Problem, file: &str) -> String {
    let mut out = format!(
        "Problem {}: {}, risk {}\n\n",
        display_name(file),
        counts(problem),
        problem.risk()
    );
    let mut agents = table(&["agent", "kind", "skills", "jobs it can do"]);
    for (a, agent) in problem.agents().iter().enumerate() {
        let id = AgentId::from_index(a);
        let skills = (0..problem.tasks().len())
            .filter(|&t| problem.skill(id, TaskId::from_index(t)).is_some())
            .count();
        let jobs = problem
            .jobs()
            .iter()
            .filter(|j| problem.skill(id, j.task).is_some())
            .count();
        agents.add_row(vec![
            Cell::new(&agent.name),
            Cell::new(agent.kind.as_str()),
            num(skills),
            num(jobs),
        ]);
    }
    out.push_str(&format!("{agents}\n\n"));

    out.push_str(
        "Skills: expected duration of the next repetition ± sd, in seconds \
         (curve c + k·exp(-beta·p); p = practice so far)\n",
    );
    let mut header = vec!["task", "jobs"];
    header.extend(problem.agents().iter().map(|a| a.name.as_str()));
    let mut skills = table(&header);
    for (t, task) in problem.tasks().iter().enumerate() {
        let task_id = TaskId::from_index(t);
        let jobs = problem.jobs().iter().filter(|j| j.task == task_id).count();
        let mut row = vec![Cell::new(&task.name), num(jobs)];
        for a in 0..problem.agents().len() {
            row.push(match problem.skill(AgentId::from_index(a), task_id) {
                Some(skill) => {
                    let mut text = format!("{:.1} ±{:.1}", skill.mean_of_repetition(0), skill.sd);
                    if skill.practice > 0 {
                        text.push_str(&format!(" p{}", skill.practice));
                    }
                    if problem.agents()[a].kind == AgentKind::Human && skill.curve.k > 0.0 {
                        text.push_str(&format!(" →{:.0}", skill.curve.c));
                    }
                    num(text)
                }
                None => num("·"),
            });
        }
        skills.add_row(row);
    }
    out.push_str(&format!("{skills}\n"));
    out.push_str("(→ c: the expert's duration the curve tends to; · no skill)\n");
    if !problem.deadlines().is_empty() {
        out.push('\n');
        let mut deadlines = table(&["deadline", "constraint"]);
        for (i, d) in problem.deadlines().iter().enumerate() {
            deadlines.add_row(vec![num(i), Cell::new(deadline_text(problem, d))]);
        }
        out.push_str(&format!("{deadlines}\n"));
    }
    out
}

fn schedule_summary(
    problem: &Problem,
    schedule: &Schedule,
    file: &str,
    args: &ShowArgs,
    width: usize,
) -> String {
    let plan = Plan::new(problem, schedule);
    let timing = plan.expected_timing();
    let mut out = format!(
        "\nSchedule {}: makespan {:.1} s with expected durations\n\n",
        display_name(file),
        timing.makespan
    );
    out.push_str(&schedule_gantt(problem, schedule, &timing, width));
    out.push('\n');

    let mut jobs = table(&[
        "agent",
        "#",
        "job",
        "repetition",
        "start",
        "finish",
        "duration",
    ]);
    for (a, agent) in problem.agents().iter().enumerate() {
        for (i, &j) in schedule.jobs_of(AgentId::from_index(a)).iter().enumerate() {
            let (s, f) = (timing.start[j.index()], timing.finish[j.index()]);
            jobs.add_row(vec![
                Cell::new(&agent.name),
                num(i + 1),
                Cell::new(&problem.job(j).name),
                num(plan.repetitions()[plan.slot(j)] + 1),
                num(format!("{s:.1}")),
                num(format!("{f:.1}")),
                num(format!("{:.1}", f - s)),
            ]);
        }
    }
    out.push_str(&format!("{jobs}\n"));

    if args.samples > 0 {
        let mc = evaluate_montecarlo(
            problem,
            &plan,
            MonteCarlo {
                samples: args.samples,
                seed: args.seed,
            },
        );
        out.push_str(&format!(
            "\nMonte Carlo ({} samples, seed {}): makespan mean {:.1} s, sd {:.1} s, \
             {:.0}% quantile {:.1} s\n",
            args.samples,
            args.seed,
            mc.makespan.mean,
            mc.makespan.sd,
            100.0 * (1.0 - problem.risk()),
            mc.makespan.quantile
        ));
        if !problem.deadlines().is_empty() {
            let mut deadlines = table(&[
                "deadline",
                "constraint",
                "slack (expected)",
                "risk share",
                "P(miss)",
                "met",
            ]);
            for (i, d) in problem.deadlines().iter().enumerate() {
                let outcome = mc.deadlines[i];
                deadlines.add_row(vec![
                    num(i),
                    Cell::new(deadline_text(problem, d)),
                    num(format!("{:.1}", timing.deadline_slack[i])),
                    num(format!("{:.4}", outcome.risk)),
                    num(format!("{:.4}", outcome.p_miss)),
                    Cell::new(if outcome.met { "yes" } else { "NO" }),
                ]);
            }
            out.push_str(&format!("{deadlines}\n"));
        }
        out.push_str(&format!(
            "P(all deadlines met) = {:.4}; robust at risk {}: {}\n",
            mc.p_all_met.unwrap_or(1.0),
            problem.risk(),
            if mc.robust { "yes" } else { "no" }
        ));
    }
    out
}
