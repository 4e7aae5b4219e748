//! `proficio experiment study`: the paper's between-subjects study in
//! simulation, under several conditions of how people differ, with and
//! without re-planning within rounds.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use proficio::format::AgentKind;
use proficio::format::ProblemFile;
use proficio::learning::PersonEffect;
use proficio::online::experiment::{
    MeanSe, StudyDesign, StudySession, SweepDesign, SweepSession, pilot_person_effect, run_study,
    run_sweep, summarize_sweep, sweep_verdicts, sweep_worlds,
};
use proficio::online::session::Settings;
use proficio::online::{Strategy, TeamConfig};
use proficio::stats::{mean, sample_sd};
use proficio::study::questionnaire::{QuestionnaireAnalysis, analyze_questionnaire};
use proficio::study::{self, StudyRow};
use proficio::survey::synthetic::{StrategyEffect, SyntheticSurvey};
use proficio::survey::{parse_survey_csv, write_survey_csv};
use serde::Deserialize;

use crate::chart::{Series, line_chart};
use crate::in_file;
use crate::report::{prepare_out, write_file};
use crate::study_report::{markdown_sections, questionnaire_sections, write_plots};
use crate::{LabError, Progress};

/// The settings of the study experiment (`proficio experiment study`).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StudyExperiment {
    /// Directory for report.md, results.csv, sessions.csv and the plots (created if missing).
    pub out: PathBuf,
    /// The round template's name in messages (its file, as the user named it).
    pub problem: String,
    /// Sessions per strategy and condition.
    pub sessions: usize,
    /// Rounds per session.
    pub rounds: u32,
    /// Generations of each round's search.
    pub generations: usize,
    /// Share of a person's deviation common to all their tasks.
    pub shared: f64,
    /// Cross-training in the simulated people of every condition, in [0, 1];
    /// the scheduler's model is told it.
    pub transfer: f64,
    /// Skip the re-planning condition (the slowest).
    pub no_replan: bool,
    /// Sessions per weight and world in "where exploring pays".
    pub sweep_sessions: usize,
    /// The sweep's weights, in the paper's units (the first is the reference
    /// of the paired differences).
    pub lambdas: Vec<f64>,
    /// The strategy whose weight the sweep varies (annealed or explore-exploit).
    #[serde(deserialize_with = "strategy_by_name")]
    pub sweep_strategy: Strategy,
    /// Skip the sweep.
    pub no_sweep: bool,
    /// Only the sweep: skip the study's conditions.
    pub sweep_only: bool,
    /// Strategies' effects on the synthetic questionnaire answers (none by
    /// default).
    pub survey_effects: Vec<StrategyEffect>,
    /// Base seed (session i of every strategy uses seed + i).
    pub seed: u64,
}

impl Default for StudyExperiment {
    /// The command line's defaults (`proficio experiment study --help`), with no
    /// folder and the bundled cell's file as the template's name.
    fn default() -> Self {
        StudyExperiment {
            out: PathBuf::new(),
            problem: "examples/lego-cell.json".into(),
            sessions: 15,
            rounds: 5,
            generations: proficio::online::session::DEFAULT_GENERATIONS,
            shared: 0.7,
            transfer: 0.0,
            no_replan: false,
            sweep_sessions: 20,
            lambdas: vec![0.0, 25.0, 50.0, 100.0, 200.0],
            sweep_strategy: Strategy::Annealed,
            no_sweep: false,
            sweep_only: false,
            survey_effects: Vec::new(),
            seed: 1,
        }
    }
}

/// A strategy by its name (`annealed`, `explore-exploit`, ...).
fn strategy_by_name<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Strategy, D::Error> {
    let name = String::deserialize(d)?;
    Strategy::from_name(&name).ok_or_else(|| {
        serde::de::Error::custom(format!(
            "unknown strategy `{name}` (expected one of {})",
            Strategy::ALL.map(Strategy::as_str).join(", ")
        ))
    })
}

/// One condition of the experiment.
struct Condition {
    /// Short name, used as the plots' file prefix.
    name: &'static str,
    /// What it is, in words.
    title: &'static str,
    team: TeamConfig,
    replan: bool,
}

fn conditions(shared: f64, transfer: f64) -> Vec<Condition> {
    vec![
        Condition {
            name: "standard",
            title: "people differ as the prior says",
            team: TeamConfig {
                spread: 1.0,
                shared,
                transfer,
            },
            replan: false,
        },
        Condition {
            name: "independent",
            title: "people's speed is not shared across tasks",
            team: TeamConfig {
                spread: 1.0,
                shared: 0.0,
                transfer,
            },
            replan: false,
        },
        Condition {
            name: "weak",
            title: "people differ weakly (half the prior's spread)",
            team: TeamConfig {
                spread: 0.5,
                shared,
                transfer,
            },
            replan: false,
        },
        Condition {
            name: "strong",
            title: "people differ strongly (twice the prior's spread)",
            team: TeamConfig {
                spread: 2.0,
                shared,
                transfer,
            },
            replan: false,
        },
        Condition {
            name: "replan",
            title: "as standard, re-planning within rounds",
            team: TeamConfig {
                spread: 1.0,
                shared,
                transfer,
            },
            replan: true,
        },
    ]
}

/// What one condition gave.
struct Outcome {
    condition: Condition,
    /// The person effect the sessions used, estimated from a simulated pilot.
    effect: PersonEffect,
    sessions: Vec<StudySession>,
    analysis: study::StudyAnalysis,
    seconds: f64,
}

impl StudyExperiment {
    /// Checks the settings, before any template is read or session run.
    pub fn check(&self) -> Result<(), LabError> {
        let settings = self;
        if settings.sessions < 3 {
            return Err(LabError::Usage(
                "--sessions must be at least 3 (the tests need a few sessions per strategy)".into(),
            ));
        }
        if settings.rounds < 2 {
            return Err(LabError::Usage(
                "--rounds must be at least 2 (the improvement is from the first round to the last)"
                    .into(),
            ));
        }
        if settings.generations == 0 {
            return Err(LabError::Usage("--generations must be at least 1".into()));
        }
        if !(0.0..=1.0).contains(&settings.shared) {
            return Err(LabError::Usage(format!(
                "--shared must lie in [0, 1], found {}",
                settings.shared
            )));
        }
        if !(0.0..=1.0).contains(&settings.transfer) {
            return Err(LabError::Usage(format!(
                "--transfer must lie in [0, 1], found {}",
                settings.transfer
            )));
        }
        let survey = SyntheticSurvey {
            effects: settings.survey_effects.clone(),
            ..SyntheticSurvey::default()
        };
        survey
            .check()
            .map_err(|e| LabError::Usage(format!("--survey-effect: {e}")))?;
        if settings.no_sweep && settings.sweep_only {
            return Err(LabError::Usage(
                "--no-sweep and --sweep-only leave nothing to run".into(),
            ));
        }
        if !settings.no_sweep {
            if !matches!(
                settings.sweep_strategy,
                Strategy::Annealed | Strategy::ExploreExploit
            ) {
                return Err(LabError::Usage(
                    "--sweep-strategy must be annealed or explore-exploit (the strategies with a weight)"
                        .into(),
                ));
            }
            if settings.sweep_sessions < 2 {
                return Err(LabError::Usage(
                    "--sweep-sessions must be at least 2 (the paired differences need a standard error)"
                        .into(),
                ));
            }
            if settings.lambdas.len() < 2
                || settings
                    .lambdas
                    .iter()
                    .any(|l| !(l.is_finite() && *l >= 0.0))
            {
                return Err(LabError::Usage(format!(
                    "--lambdas must be two or more finite weights >= 0, found {:?}",
                    settings.lambdas
                )));
            }
        }
        Ok(())
    }
}

/// Runs the experiment on the round template `template` (named
/// `settings.problem` in messages) and writes the report.
pub fn run(
    settings: &StudyExperiment,
    template: &ProblemFile,
    progress: &dyn Progress,
) -> Result<(), LabError> {
    settings.check()?;
    prepare_out(&settings.out)?;
    let conditions: Vec<Condition> = conditions(settings.shared, settings.transfer)
        .into_iter()
        .filter(|c| !settings.sweep_only && (!c.replan || !settings.no_replan))
        .collect();
    let strategies = Strategy::ALL.to_vec();
    let sweep = (!settings.no_sweep).then(|| SweepDesign {
        strategy: settings.sweep_strategy,
        lambdas: settings.lambdas.clone(),
        worlds: sweep_worlds(settings.shared),
        sessions: settings.sweep_sessions,
        rounds: settings.rounds,
        settings: Settings {
            generations: settings.generations,
            ..Settings::default()
        },
        seed: settings.seed,
    });
    let total = (conditions.len() * strategies.len() * settings.sessions) as u64
        + sweep.as_ref().map_or(0, |d| {
            (d.worlds.len() * d.lambdas.len() * d.sessions) as u64
        });
    progress.begin(total, "sessions");
    let mut outcomes = Vec::new();
    for condition in conditions {
        progress.message(condition.name);
        let effect = pilot_person_effect(template, &condition.team, settings.seed)
            .map_err(in_file(&settings.problem))?;
        let design = StudyDesign {
            sessions: settings.sessions,
            rounds: settings.rounds,
            strategies: strategies.clone(),
            team: condition.team,
            settings: Settings {
                generations: settings.generations,
                person_effect: effect,
                ..Settings::default()
            },
            replan: condition.replan,
            model_transfer: Some(settings.transfer),
            seed: settings.seed,
        };
        let clock = Instant::now();
        let sessions = run_study(template, &design, &|| progress.advance())
            .map_err(in_file(&settings.problem))?;
        let seconds = clock.elapsed().as_secs_f64();
        let rows: Vec<StudyRow> = sessions.iter().flat_map(|s| s.rows.clone()).collect();
        let analysis = study::analyze(&rows).map_err(|e| {
            LabError::Output(std::io::Error::other(format!(
                "the simulated study data did not analyse: {e}"
            )))
        })?;
        outcomes.push(Outcome {
            condition,
            effect,
            sessions,
            analysis,
            seconds,
        });
    }
    let swept = match &sweep {
        Some(design) => {
            progress.message("where exploring pays");
            let clock = Instant::now();
            let sessions = run_sweep(template, design, &|| progress.advance())
                .map_err(in_file(&settings.problem))?;
            Some((sessions, clock.elapsed().as_secs_f64()))
        }
        None => None,
    };
    progress.finish();

    let mut csv =
        String::from("condition,session,strategy,team,round,makespan,true_makespan,replans\n");
    let mut all_rows = Vec::new();
    for outcome in &outcomes {
        for s in &outcome.sessions {
            for (r, ((m, t), replans)) in s
                .makespans
                .iter()
                .zip(&s.true_makespans)
                .zip(&s.replans)
                .enumerate()
            {
                let _ = writeln!(
                    csv,
                    "{},{},{},{},{},{m:.3},{t:.3},{replans}",
                    outcome.condition.name,
                    s.name(),
                    s.strategy.as_str(),
                    s.index + 1,
                    r + 1
                );
            }
        }
        if outcome.condition.name == "standard" {
            all_rows.extend(outcome.sessions.iter().flat_map(|s| s.rows.clone()));
        }
    }
    let mut questionnaire = None;
    if !outcomes.is_empty() {
        write_file(&settings.out, "results.csv", &csv)?;
        // The standard condition's jobs, in the study CSV that `study analyze` reads.
        write_file(
            &settings.out,
            "sessions.csv",
            &study::write_study_csv(&all_rows),
        )?;
        questionnaire = Some(synthetic_questionnaire(settings, template, &all_rows)?);
    }

    let mut report = String::from("# The study in simulation\n\n");
    if !outcomes.is_empty() {
        let _ = writeln!(
            report,
            "The paper's between-subjects design on `{}`: sessions of two people and a robot, {} \
             sessions per strategy, {} rounds each, every round's search bounded by {} \
             generations (so the run is deterministic). Session *i* of every strategy schedules \
             the same simulated team (seed {} + *i*), so strategies are compared on the same \
             people; the tests below still treat the groups as independent, as the paper's \
             analysis did. {:.0}% of a person's deviation from the prior is shared across their \
             tasks{}. `results.csv` has every round's makespan, `sessions.csv` the standard \
             condition's jobs in the study CSV (`proficio study analyze sessions.csv` repeats \
             its analysis).\n",
            settings.problem,
            settings.sessions,
            settings.rounds,
            settings.generations,
            settings.seed,
            100.0 * settings.shared,
            if settings.transfer > 0.0 {
                format!(
                    ", and {:.0}% of their practice at other tasks counts toward a task (which the \
                     scheduler's model is told)",
                    100.0 * settings.transfer
                )
            } else {
                String::new()
            }
        );
    }
    let _ = writeln!(
        report,
        "Rerun with `proficio experiment study --out DIR --sessions {} --rounds {} \
         --generations {} --seed {}{}{}{}`.\n",
        settings.sessions,
        settings.rounds,
        settings.generations,
        settings.seed,
        if settings.transfer > 0.0 {
            format!(" --transfer {}", settings.transfer)
        } else {
            String::new()
        },
        match &sweep {
            Some(d) => format!(
                " --sweep-sessions {} --lambdas {}",
                d.sessions,
                d.lambdas
                    .iter()
                    .map(|l| l.to_string())
                    .collect::<Vec<_>>()
                    .join(",")
            ),
            None => " --no-sweep".into(),
        },
        settings
            .survey_effects
            .iter()
            .flat_map(|e| {
                [
                    ("fluency", e.fluency),
                    ("trust", e.trust),
                    ("difficulty", e.difficulty),
                ]
                .into_iter()
                .filter(|(_, v)| *v != 0.0)
                .map(|(scale, v)| format!(" --survey-effect {}:{scale}={v}", e.strategy))
                .collect::<Vec<_>>()
            })
            .collect::<String>()
    );
    if let (Some(design), Some((sessions, seconds))) = (&sweep, &swept) {
        report.push_str(&sweep_section(settings, design, sessions, *seconds)?);
    }
    if !outcomes.is_empty() {
        report.push_str(&final_round_table(&outcomes, &strategies));
        report.push_str(&first_try_section(&outcomes));
    }
    for outcome in &outcomes {
        let prefix = format!("{}-", outcome.condition.name);
        let plots = write_plots(&settings.out, &outcome.analysis, &prefix)?;
        let _ = writeln!(
            report,
            "## Condition `{}`: {}\n\n(Spread {} x the prior's, {:.0}% shared across tasks; the \
             sessions' person effect, estimated from a simulated pilot, {}; {} sessions in {:.0} s \
             on this machine.)\n",
            outcome.condition.name,
            outcome.condition.title,
            outcome.condition.team.spread,
            100.0 * outcome.condition.team.shared,
            share_text(&outcome.effect),
            outcome.sessions.len(),
            outcome.seconds
        );
        report.push_str(&markdown_sections(&outcome.analysis, &plots, "###"));
        report.push('\n');
    }
    if let Some(q) = &questionnaire {
        let _ = writeln!(
            report,
            "## The questionnaire in simulation: H2 to H4\n\nThe standard condition's people \
             answered the paper's questionnaire synthetically (`survey.csv`, as the console \
             exports it; `proficio study analyze sessions.csv --survey survey.csv` repeats this \
             analysis): a latent score per scale from a base level, the session's shared \
             deviation (sd 0.4), the person's own (sd 0.6) and the person's total time (per \
             minute above the mean: fluency and trust -0.05, difficulty +0.1), each item that \
             plus noise (sd 0.8) rounded to the 1 to 7 scale. {}\n",
            if settings.survey_effects.is_empty() {
                "No strategy has an effect on the answers, so any difference found here is chance."
                    .to_string()
            } else {
                format!(
                    "Strategy effects on the latent scores: {}.",
                    settings
                        .survey_effects
                        .iter()
                        .map(|e| format!(
                            "{} (fluency {:+}, trust {:+}, difficulty {:+})",
                            e.strategy, e.fluency, e.trust, e.difficulty
                        ))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            }
        );
        report.push_str(&questionnaire_sections(q, "###"));
    }
    if let Some(replan) = outcomes.iter().find(|o| o.condition.replan)
        && let Some(standard) = outcomes.iter().find(|o| o.condition.name == "standard")
    {
        report.push_str(&replan_section(standard, replan, &strategies));
    }
    write_file(&settings.out, "report.md", &report)?;
    progress.note(&format!(
        "wrote report.md{}{} and plots to {}",
        if outcomes.is_empty() {
            ""
        } else {
            ", results.csv, sessions.csv, survey.csv"
        },
        if sweep.is_some() { ", sweep.csv" } else { "" },
        settings.out.display()
    ));
    Ok(())
}

/// The standard condition's people answer the questionnaire (the library's
/// synthetic generator, seeded by the experiment's seed): `survey.csv`, and
/// its analysis.
fn synthetic_questionnaire(
    settings: &StudyExperiment,
    template: &ProblemFile,
    rows: &[StudyRow],
) -> Result<QuestionnaireAnalysis, LabError> {
    let people: Vec<String> = template
        .agents
        .iter()
        .filter(|a| a.kind == AgentKind::Human)
        .map(|a| a.id.clone())
        .collect();
    let generator = SyntheticSurvey {
        effects: settings.survey_effects.clone(),
        ..SyntheticSurvey::default()
    };
    let answers = generator.answers(rows, &people, settings.seed);
    let csv = write_survey_csv(&answers);
    write_file(&settings.out, "survey.csv", &csv)?;
    // The file as written is what is analysed (scores to four decimals), so
    // that `study analyze --survey survey.csv` gives the same figures.
    let scored = parse_survey_csv(&csv).and_then(|scored| analyze_questionnaire(rows, &scored));
    scored.map_err(|e| {
        LabError::Output(std::io::Error::other(format!(
            "the synthetic questionnaires did not analyse: {e}"
        )))
    })
}

/// "Where exploring pays": the sweep's table per world, the verdicts, the
/// plot of the paired last-round differences, and `sweep.csv`.
fn sweep_section(
    settings: &StudyExperiment,
    design: &SweepDesign,
    sessions: &[SweepSession],
    seconds: f64,
) -> Result<String, LabError> {
    let mut csv = String::from(
        "world,transfer,model_transfer,spread,lambda,team,final_true_makespan,session_true_time,\
         session_observed_time,pairs_tried,jobs_moved\n",
    );
    let mut sorted: Vec<&SweepSession> = sessions.iter().collect();
    sorted.sort_by_key(|s| (s.world, s.lambda, s.index));
    for s in sorted {
        let world = &design.worlds[s.world];
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{:.3},{:.3},{:.3},{},{}",
            proficio::csv::field(&world.name),
            world.team.transfer,
            world.model_transfer,
            world.team.spread,
            design.lambdas[s.lambda],
            s.index + 1,
            s.final_true,
            s.session_true,
            s.session_observed,
            s.pairs_tried,
            s.moved
        );
    }
    write_file(&settings.out, "sweep.csv", &csv)?;
    let cells = summarize_sweep(design, sessions);
    let verdicts = sweep_verdicts(design, &cells);
    let series: Vec<Series> = design
        .worlds
        .iter()
        .enumerate()
        .map(|(w, world)| Series {
            name: world.name.clone(),
            points: cells
                .iter()
                .filter(|c| c.world == w)
                .map(|c| (c.lambda, c.final_difference.mean))
                .collect(),
        })
        .collect();
    let svg = line_chart(
        "Where exploring pays: the last round against exploiting, on the same teams",
        "lambda (the paper's units)",
        "last-round makespan minus exploiting's (s)",
        &series,
        false,
    )
    .map_err(|e| LabError::Output(std::io::Error::other(format!("cannot draw the plot: {e}"))))?;
    write_file(&settings.out, "sweep.svg", &svg)?;

    let mut r = String::from(
        "## Where exploring pays

",
    );
    let _ = writeln!(
        r,
        "`{}` at weights {} (the paper's units; 0 exploits, 50 is the paper's){} in {} worlds: \
         people who differ as the prior says or twice as much, without cross-training transfer, \
         and with transfer 0.5 (half of a person's practice at their other tasks counts toward a \
         task) either known to the scheduler's model (as a pilot study done in varied orders \
         estimates it) or unknown to it (it assumes none, as a pilot done in blocks, like the \
         bundled one, leaves it). {} sessions per weight and world, {} rounds \
         each; session *i* of every weight and world schedules the team of seed {} + *i*, so the \
         differences are paired on the same people. Makespans are at the people's true mean \
         durations (what the schedules are worth, without one execution's noise); the \
         differences are against lambda {} on the same teams, with standard errors over the \
         pairs. Every session is in `sweep.csv`; {} sessions in {:.0} s on this machine.\n",
        design.strategy.as_str(),
        design
            .lambdas
            .iter()
            .map(|l| l.to_string())
            .collect::<Vec<_>>()
            .join(", "),
        if design.strategy == Strategy::Annealed {
            ", in the first half of the rounds and exploiting after, so that the last round \
             measures what exploring taught"
        } else {
            ", in every round after the first"
        },
        design.worlds.len(),
        design.sessions,
        design.rounds,
        design.seed,
        design.lambdas[0],
        sessions.len(),
        seconds
    );
    for verdict in &verdicts {
        let _ = writeln!(r, "- {}", verdict.sentence);
    }
    r.push_str(
        "
![The last round's makespan against exploiting's](sweep.svg)

",
    );
    r.push_str(
        "| world | lambda | last round (s) | vs exploiting (s) | session (s) | vs exploiting (s) | \
         person-task pairs tried | jobs moved |\n|---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for c in &cells {
        let diff = |m: proficio::online::experiment::MeanSe| {
            if c.lambda == design.lambdas[0] {
                "".to_string()
            } else {
                format!("{:+.1} ± {:.1}", m.mean, m.se)
            }
        };
        let _ = writeln!(
            r,
            "| {} | {} | {:.1} ± {:.1} | {} | {:.1} ± {:.1} | {} | {:.2} ± {:.2} | {:.1} ± {:.1} |",
            design.worlds[c.world].name,
            c.lambda,
            c.final_true.mean,
            c.final_true.se,
            diff(c.final_difference),
            c.session_true.mean,
            c.session_true.se,
            diff(c.session_difference),
            c.pairs_tried.mean,
            c.pairs_tried.se,
            c.moved.mean,
            c.moved.se
        );
    }
    r.push('\n');
    Ok(r)
}

/// Mean and standard error of values.
fn mean_se(values: &[f64]) -> (f64, f64) {
    let MeanSe { mean, se } = MeanSe::of(values);
    (mean, se)
}

/// The final round's makespan per strategy and condition, observed and with
/// true mean durations, and the fourth strategy against the best of the
/// paper's three on the same teams.
fn final_round_table(outcomes: &[Outcome], strategies: &[Strategy]) -> String {
    let mut r = String::from(
        "## Final-round makespan\n\nMean ± standard error (seconds) of the last round's makespan \
         per strategy and condition: as observed, and with every duration at its true mean (what \
         the schedule is worth without the noise of one execution; the sharper comparison). The \
         best of each condition is in bold.\n\n",
    );
    type Pick = fn(&StudySession) -> Option<f64>;
    let kinds: [(&str, Pick); 2] = [
        ("observed", |x| x.makespans.last().copied()),
        ("true means", |x| x.true_makespans.last().copied()),
    ];
    let _ = write!(r, "| condition | makespan |");
    for s in strategies {
        let _ = write!(r, " {} |", s.as_str());
    }
    let _ = write!(r, "\n|---|---|");
    for _ in strategies {
        let _ = write!(r, "---:|");
    }
    r.push('\n');
    for outcome in outcomes {
        for (kind, pick) in kinds {
            let cells: Vec<(f64, f64)> = strategies
                .iter()
                .map(|&s| {
                    let last: Vec<f64> = of_strategy(outcome, s)
                        .into_iter()
                        .filter_map(pick)
                        .collect();
                    mean_se(&last)
                })
                .collect();
            let best = cells.iter().map(|c| c.0).fold(f64::INFINITY, f64::min);
            let _ = write!(r, "| {} | {kind} |", outcome.condition.name);
            for (m, se) in cells {
                if m == best {
                    let _ = write!(r, " **{m:.1}** ± {se:.1} |");
                } else {
                    let _ = write!(r, " {m:.1} ± {se:.1} |");
                }
            }
            r.push('\n');
        }
    }
    r.push_str(
        "\nThe fourth strategy against the best of the paper's three in each condition (the one \
         with the lowest mean), paired on the same teams: mean difference of the last round's \
         true-mean makespan, thompson minus that strategy, with its standard error (negative: \
         thompson is faster).\n\n| condition | best of the paper's three | difference (s) |\n|---|---|---:|\n",
    );
    for outcome in outcomes {
        let last = |s: Strategy| -> Vec<f64> {
            of_strategy(outcome, s)
                .into_iter()
                .filter_map(|x| x.true_makespans.last().copied())
                .collect()
        };
        let paper = [
            Strategy::Exploit,
            Strategy::ExploreExploit,
            Strategy::Annealed,
        ];
        let Some(best) = paper
            .into_iter()
            .filter(|s| strategies.contains(s))
            .min_by(|&a, &b| mean(&last(a)).total_cmp(&mean(&last(b))))
        else {
            continue;
        };
        let ours = last(Strategy::Thompson);
        let theirs = last(best);
        let diff: Vec<f64> = ours.iter().zip(&theirs).map(|(a, b)| a - b).collect();
        let (d, se) = mean_se(&diff);
        let _ = writeln!(
            r,
            "| {} | {} | {d:+.1} ± {se:.1} |",
            outcome.condition.name,
            best.as_str()
        );
    }
    r.push('\n');
    r
}

/// What re-planning within rounds changes: per strategy, the mean makespan
/// over all rounds and of the last round, with and without.
fn replan_section(standard: &Outcome, replan: &Outcome, strategies: &[Strategy]) -> String {
    let mut r = String::from(
        "## Re-planning within rounds\n\nThe same teams and seeds as the standard condition, \
         re-planning whenever a job finishes more than one estimated sd from its expected \
         duration. Mean observed makespan (seconds) over all rounds and in the last round; \
         the difference is re-planned minus not, with its standard error over the paired \
         sessions.\n\n| strategy | all rounds | all rounds, re-planned | difference | last round | \
         last, re-planned | difference | re-plans per round |\n|---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for &s in strategies {
        let (a, b) = (of_strategy(standard, s), of_strategy(replan, s));
        let all =
            |v: &[&StudySession]| -> Vec<f64> { v.iter().map(|x| mean(&x.makespans)).collect() };
        let last = |v: &[&StudySession]| -> Vec<f64> {
            v.iter()
                .filter_map(|x| x.makespans.last().copied())
                .collect()
        };
        let diff =
            |x: &[f64], y: &[f64]| -> Vec<f64> { y.iter().zip(x).map(|(b, a)| b - a).collect() };
        let (all_a, all_b) = (all(&a), all(&b));
        let (last_a, last_b) = (last(&a), last(&b));
        let (d_all, se_all) = mean_se(&diff(&all_a, &all_b));
        let (d_last, se_last) = mean_se(&diff(&last_a, &last_b));
        let replans: Vec<f64> = b
            .iter()
            .flat_map(|x| x.replans.iter().map(|&n| f64::from(n)))
            .collect();
        let _ = writeln!(
            r,
            "| {} | {:.1} | {:.1} | {d_all:+.1} ± {se_all:.1} | {:.1} | {:.1} | {d_last:+.1} ± {se_last:.1} | {:.2} |",
            s.as_str(),
            mean(&all_a),
            mean(&all_b),
            mean(&last_a),
            mean(&last_b),
            mean(&replans)
        );
    }
    r.push('\n');
    r
}

fn of_strategy(outcome: &Outcome, strategy: Strategy) -> Vec<&StudySession> {
    outcome
        .sessions
        .iter()
        .filter(|x| x.strategy == strategy)
        .collect()
}

fn share_text(effect: &PersonEffect) -> String {
    let [c, k, beta] = effect.share;
    format!("shares {c:.2}, {k:.2}, {beta:.2} of ln c, ln k, ln beta")
}

/// The error of the predicted mean of a person's first repetition of a task
/// after they have done others, with learning across tasks and without.
fn first_try_section(outcomes: &[Outcome]) -> String {
    let mut r = String::from(
        "## Learning across tasks: a person's first try of a task\n\nEvery time a person does a \
         task for the first time after other tasks, the session's predicted mean duration is \
         compared with the person's true mean there: with learning across tasks (the prior \
         informed by the person's other tasks, through the person effect estimated from a \
         simulated pilot of 20 people) and without (the task's own prior). RMSE in seconds over \
         all strategies' first tries; the ratio's standard error is from the paired squared \
         errors (delta method).\n\n| condition | person effect | first tries | RMSE without | RMSE with | \
         ratio |\n|---|---|---:|---:|---:|---:|\n",
    );
    for outcome in outcomes {
        let tries: Vec<(f64, f64)> = outcome
            .sessions
            .iter()
            .flat_map(|s| s.first_tries.iter())
            .filter(|t| t.predicted_alone.is_finite())
            .map(|t| {
                (
                    (t.predicted - t.true_mean).powi(2),
                    (t.predicted_alone - t.true_mean).powi(2),
                )
            })
            .collect();
        if tries.len() < 2 {
            let _ = writeln!(
                r,
                "| {} | {} | {} | | | |",
                outcome.condition.name,
                share_text(&outcome.effect),
                tries.len()
            );
            continue;
        }
        let with: Vec<f64> = tries.iter().map(|t| t.0).collect();
        let without: Vec<f64> = tries.iter().map(|t| t.1).collect();
        let (mw, mo) = (mean(&with), mean(&without));
        // Var of the ratio of means of paired values, by the delta method.
        let n = tries.len() as f64;
        let (sw, so) = (
            sample_sd(&with).unwrap_or(0.0),
            sample_sd(&without).unwrap_or(0.0),
        );
        let cov = with
            .iter()
            .zip(&without)
            .map(|(a, b)| (a - mw) * (b - mo))
            .sum::<f64>()
            / (n - 1.0);
        let ratio = mw / mo;
        let var =
            ratio * ratio * (sw * sw / (mw * mw) + so * so / (mo * mo) - 2.0 * cov / (mw * mo)) / n;
        // The RMSE ratio is the square root of the MSE ratio.
        let rmse_ratio = ratio.sqrt();
        let se = 0.5 * var.max(0.0).sqrt() / rmse_ratio;
        let _ = writeln!(
            r,
            "| {} | {} | {} | {:.2} | {:.2} | {rmse_ratio:.3} ± {se:.3} |",
            outcome.condition.name,
            share_text(&outcome.effect),
            tries.len(),
            mo.sqrt(),
            mw.sqrt()
        );
    }
    r.push('\n');
    r
}
