//! `proficio session new|record|show|export`: a session of real people from the
//! command line, kept in a file between rounds.

use std::io::Write;
use std::path::Path;

use comfy_table::Cell;
use proficio::format::{ObservationsFile, ProblemFile};
use proficio::learning::{Estimator, PersonEffect};
use proficio::online::{Session, SessionConfig, Settings};
use proficio::{AgentId, Plan};

use crate::args::{
    EstimatorArg, SessionCommand, SessionExportArgs, SessionNewArgs, SessionOptions,
    SessionRecordArgs, SessionShowArgs,
};
use crate::commands::print_json;
use crate::commands::show::terminal_width;
use crate::failure::{Failure, display_name};
use crate::input::{check_stdin_once, in_file, read_text};
use crate::render::{moves_text, num, schedule_gantt, table};

/// Runs a session subcommand.
pub fn run(command: &SessionCommand) -> Result<(), Failure> {
    match command {
        SessionCommand::New(a) => new(a),
        SessionCommand::Record(a) => record(a),
        SessionCommand::Show(a) => show(a),
        SessionCommand::Export(a) => export(a),
    }
}

/// The library's estimator of a command-line one.
pub fn estimator(arg: EstimatorArg) -> Estimator {
    match arg {
        EstimatorArg::Posterior => Estimator::Posterior,
        EstimatorArg::Map => Estimator::Map,
        EstimatorArg::Kalman => Estimator::Kalman,
    }
}

/// The session's configuration from the flags, checked.
pub fn config(options: &SessionOptions, name: Option<String>) -> Result<SessionConfig, Failure> {
    let config = SessionConfig {
        strategy: options.strategy.strategy(),
        rounds: options.rounds,
        seed: options.seed,
        name,
        settings: Settings {
            generations: options.generations,
            population: options.population,
            time_limit: options.time_limit,
            estimator: estimator(options.estimator).as_str().into(),
            person_effect: person_effect(&options.person_effect)?,
            lambda: options.lambda,
        },
    };
    config.check().map_err(usage)?;
    Ok(config)
}

/// A setting out of its limits, with the setting spelled as its flag.
pub fn usage(error: proficio::online::SettingError) -> Failure {
    Failure::Usage(error.message(&error.flag()))
}

/// The person effect of `--person-effect`.
fn person_effect(text: &str) -> Result<PersonEffect, Failure> {
    PersonEffect::from_text(text).map_err(|e| Failure::Usage(format!("--person-effect {e}")))
}

/// Reads a round template.
pub fn load_template(file: &str) -> Result<ProblemFile, Failure> {
    proficio::parse::from_text(&read_text(file)?).map_err(in_file(file))
}

/// Reads and checks a session file.
pub fn load_session(file: &str) -> Result<Session, Failure> {
    Session::from_json(&read_text(file)?).map_err(in_file(file))
}

fn new(args: &SessionNewArgs) -> Result<(), Failure> {
    let config = config(&args.session, args.name.clone())?;
    let template = load_template(&args.problem)?;
    let session = Session::new(template, config).map_err(in_file(&args.problem))?;
    print_json(session.file())?;
    let mut err = std::io::stderr().lock();
    if let Some(round) = session.current() {
        writeln!(
            err,
            "proficio: session of {} rounds ({}); round 1: \"{}\" Expected makespan {:.1} s.",
            session.rounds(),
            session.strategy().as_str(),
            round.announcement,
            round.expected.makespan
        )?;
    }
    Ok(())
}

fn record(args: &SessionRecordArgs) -> Result<(), Failure> {
    check_stdin_once(&[args.session.as_str(), args.times.as_str()])?;
    if args.in_place && args.session == "-" {
        return Err(Failure::Usage(
            "--in-place needs a session file, not standard input".into(),
        ));
    }
    let mut session = load_session(&args.session)?;
    let times: ObservationsFile =
        proficio::parse::from_text(&read_text(&args.times)?).map_err(in_file(&args.times))?;
    let round = args
        .round
        .or(times.round)
        .unwrap_or_else(|| session.round());
    session
        .record(round, &times)
        .map_err(in_file(&args.times))?;
    if args.in_place {
        write_atomically(Path::new(&args.session), &session.to_json())?;
    } else {
        print_json(session.file())?;
    }
    let recorded = &session.history()[round as usize - 1];
    let mut err = std::io::stderr().lock();
    write!(
        err,
        "proficio: round {round} recorded, makespan {:.1} s (expected {:.1} s).",
        recorded.makespan.unwrap_or(f64::NAN),
        recorded.expected.makespan
    )?;
    match session.current() {
        Some(next) => {
            writeln!(
                err,
                " Round {}: \"{}\" Expected makespan {:.1} s.",
                next.round, next.announcement, next.expected.makespan
            )?;
            if !next.explored.is_empty() {
                writeln!(
                    err,
                    "proficio: moved by exploring: {}.",
                    moves_text(&next.explored_moves())
                )?;
            }
        }
        None => writeln!(err, " The session is finished.")?,
    }
    Ok(())
}

/// Replaces a file by writing a sibling and renaming it over, so that a
/// failure leaves the old file whole.
fn write_atomically(path: &Path, text: &str) -> Result<(), Failure> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "session.json".into());
    let temporary = path.with_file_name(format!(".{name}.tmp"));
    let written = std::fs::write(&temporary, format!("{text}\n"))
        .and_then(|()| std::fs::rename(&temporary, path));
    written.map_err(|error| {
        let _ = std::fs::remove_file(&temporary);
        Failure::Output(error)
    })
}

fn show(args: &SessionShowArgs) -> Result<(), Failure> {
    let session = load_session(&args.session)?;
    let width = args.width.unwrap_or_else(terminal_width);
    let mut out = std::io::stdout().lock();
    let file = session.file();
    writeln!(
        out,
        "Session {}{}: strategy {}, {} rounds, seed {}",
        display_name(&args.session),
        file.name
            .as_deref()
            .map(|n| format!(" ({n})"))
            .unwrap_or_default(),
        session.strategy().as_str(),
        session.rounds(),
        file.seed
    )?;
    let mut rounds = table(&[
        "round",
        "mode",
        "jobs moved",
        "lambda",
        "expected makespan",
        "observed makespan",
    ]);
    for round in session.history() {
        rounds.add_row(vec![
            num(round.round),
            Cell::new(if round.explore { "explore" } else { "exploit" }),
            num(round.explored.len()),
            num(format!("{:.1}", round.lambda)),
            num(format!("{:.1}", round.expected.makespan)),
            num(round
                .makespan
                .map_or_else(|| "(open)".into(), |m| format!("{m:.1}"))),
        ]);
    }
    writeln!(out, "{rounds}")?;
    let Some(open) = session.current() else {
        writeln!(out, "\nThe session is finished.")?;
        return Ok(());
    };
    let problem = session.problem();
    let schedule = session
        .schedule_of(open.round)
        .expect("a checked session's schedules are valid");
    let plan = Plan::new(problem, &schedule);
    let timing = plan.expected_timing();
    writeln!(
        out,
        "\nRound {} of {}. Robot: \"{}\"",
        open.round,
        session.rounds(),
        open.announcement
    )?;
    if !open.explored.is_empty() {
        writeln!(
            out,
            "Moved by exploring (to another agent than the exploiting schedule's): {}",
            moves_text(&open.explored_moves())
        )?;
    }
    writeln!(out)?;
    write!(
        out,
        "{}",
        schedule_gantt(problem, &schedule, &timing, width)
    )?;
    writeln!(
        out,
        "\nexpected makespan {:.1} s; {:.0}% quantile (bound) {}",
        open.expected.makespan,
        100.0 * (1.0 - problem.risk()),
        open.expected
            .quantile
            .map_or_else(|| "unbounded".into(), |q| format!("{q:.1} s"))
    )?;
    for at_risk in &open.expected.at_risk {
        writeln!(
            out,
            "AT RISK: deadline {} ({}): miss probability up to {:.2e} against its share {:.2e}{}",
            at_risk.index,
            at_risk.constraint,
            at_risk.p_miss,
            at_risk.share,
            at_risk
                .late
                .map(|l| format!(", {l:.1} s late at that confidence"))
                .unwrap_or_default()
        )?;
    }
    let mut jobs = table(&["agent", "job", "expected start", "expected finish"]);
    for (a, agent) in problem.agents().iter().enumerate() {
        for &j in schedule.jobs_of(AgentId::from_index(a)) {
            jobs.add_row(vec![
                Cell::new(&agent.name),
                Cell::new(&problem.job(j).name),
                num(format!("{:.1}", timing.start[j.index()])),
                num(format!("{:.1}", timing.finish[j.index()])),
            ]);
        }
    }
    writeln!(out, "{jobs}")?;
    writeln!(
        out,
        "Record the times with: proficio session record {} TIMES.json --in-place",
        display_name(&args.session)
    )?;
    Ok(())
}
fn export(args: &SessionExportArgs) -> Result<(), Failure> {
    let session = load_session(&args.session)?;
    let name = session
        .file()
        .name
        .clone()
        .unwrap_or_else(|| default_session_name(&args.session));
    let rows = proficio::online::session::study_rows(&session, &name);
    let mut out = std::io::stdout().lock();
    write!(out, "{}", proficio::study::write_study_csv(&rows))?;
    out.flush()?;
    Ok(())
}

/// A session's name in exports when it has none: its file name without `.json`.
fn default_session_name(file: &str) -> String {
    Path::new(file)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty() && file != "-")
        .unwrap_or_else(|| "session".into())
}
