//! `proficio study analyze`: the makespan-improvement analysis of recorded
//! study data as terminal tables or JSON, and its report (`proficio-lab`'s
//! study report) with `--out`.

use std::fmt::Write as _;
use std::io::Write as _;

use proficio::study::questionnaire::{QuestionnaireAnalysis, analyze_questionnaire};
use proficio::study::{self, StudyAnalysis};
use proficio::survey::parse_survey_csv;
use proficio_lab::study_report::{
    IMPROVEMENT_PLOT, MAKESPAN_PLOT, improvement_cells, kruskal_text, makespan_text,
    normality_text, p_text, pair_text, round_cell, round_numbers, seconds, write_study_report,
};

use proficio::study::power::{PowerAnalysis, between_power, progress_steps};
use proficio_lab::Progress as _;
use proficio_lab::power::{POWER_PLOT, needed_text, power_error, write_power_report};

use crate::args::{StudyAnalyzeArgs, StudyCommand, StudyPowerArgs};
use crate::commands::experiment::Bar;

use crate::commands::print_json;
use crate::failure::{Failure, display_name};
use crate::input::{in_file, read_text};
use crate::render::{num, table};

/// Runs a `study` subcommand.
pub fn run(command: &StudyCommand) -> Result<(), Failure> {
    match command {
        StudyCommand::Analyze(args) => analyze(args),
        StudyCommand::Power(args) => power(args),
    }
}

fn power(args: &StudyPowerArgs) -> Result<(), Failure> {
    let settings = args.power.settings();
    // Settings first, so that a bad flag is reported whatever the file holds.
    settings.check().map_err(power_error)?;
    let text = read_text(&args.data)?;
    let rows = study::parse_study_csv(&text).map_err(in_file(&args.data))?;
    let analysis = study::analyze(&rows).map_err(in_file(&args.data))?;
    let (names, groups) = analysis.improvements();
    let progress = Bar::default();
    progress.begin(progress_steps(&settings), "chunks of replicates");
    let power = between_power(&names, &groups, &settings, &|| progress.advance()).map_err(|e| {
        match power_error(e) {
            proficio_lab::LabError::Usage(message) => Failure::Input {
                file: args.data.clone(),
                error: proficio::InputError::Invalid {
                    place: "the sessions".into(),
                    message,
                },
            },
            other => other.into(),
        }
    })?;
    progress.finish();
    if let Some(dir) = &args.out {
        let preamble = format!(
            "Data: `{}`, {} sessions of {} strategies.",
            display_name(&args.data),
            analysis.sessions.len(),
            analysis.strategies.len()
        );
        write_power_report(
            dir,
            &[("Between subjects", &power)],
            "How many sessions: power from data",
            &preamble,
            "%",
        )?;
    }
    if args.json {
        print_json(&power.by_size())?;
    } else {
        let mut out = std::io::stdout().lock();
        out.write_all(power_tables(&power).as_bytes())?;
        out.flush()?;
    }
    if let Some(dir) = &args.out {
        eprintln!(
            "proficio: wrote {} (and power.csv, {POWER_PLOT})",
            dir.join("report.md").display()
        );
    }
    Ok(())
}

/// The questionnaire analysis as terminal tables: per hypothesis, the
/// scores by strategy, the model's fixed effects and the tests beside the
/// paper's figures.
fn questionnaire_tables(q: &QuestionnaireAnalysis) -> String {
    let mut out = format!(
        "\nQuestionnaire: {} respondents in {} sessions; score ~ strategy + total + difference + \
         (1 | session), REML, strategy against `{}`\n",
        q.respondents,
        q.sessions,
        q.reference.as_deref().unwrap_or("-")
    );
    for note in &q.notes {
        let _ = writeln!(out, "note: {note}");
    }
    let p_or = |p: Option<f64>| p.map(p_text).unwrap_or_else(|| "-".into());
    for scale in &q.scales {
        let mut t = table(&["strategy", "respondents", "mean", "sd"]);
        for s in &scale.by_strategy {
            t.add_row(vec![
                comfy_table::Cell::new(&s.strategy),
                num(s.n),
                num(format!("{:.3}", s.mean)),
                num(s
                    .sd
                    .map(|v| format!("{v:.3}"))
                    .unwrap_or_else(|| "-".into())),
            ]);
        }
        let _ = writeln!(
            out,
            "\n{} ({})\n{t}",
            scale.hypothesis,
            scale.scale.as_str()
        );
        match (&scale.model.result, &scale.model.reason) {
            (Some(model), _) => {
                let mut t = table(&["fixed effect", "estimate", "se"]);
                for f in &model.fixed {
                    t.add_row(vec![
                        comfy_table::Cell::new(&f.term),
                        num(format!("{:.5}", f.estimate)),
                        num(format!("{:.5}", f.se)),
                    ]);
                }
                let _ = writeln!(
                    out,
                    "{t}\nsession sd {:.4}, residual sd {:.4}",
                    model.session_sd, model.residual_sd
                );
                if let Some(f) = model.strategy {
                    let _ = writeln!(
                        out,
                        "strategy: F({:.0}, {:.1}) = {:.3}, p = {} (the paper's p = {})",
                        f.df1,
                        f.df2,
                        f.f,
                        p_text(f.p),
                        p_or(scale.paper.strategy_p)
                    );
                }
            }
            (None, reason) => {
                let _ = writeln!(out, "mixed model: {}", reason.clone().unwrap_or_default());
            }
        }
        match &scale.residual_normality.result {
            Some(sw) => {
                let _ = writeln!(
                    out,
                    "Shapiro-Wilk, residuals: W = {:.4}, p = {} (the paper's p = {})",
                    sw.w,
                    p_text(sw.p),
                    p_or(scale.paper.shapiro_p)
                );
            }
            None => {
                let _ = writeln!(
                    out,
                    "Shapiro-Wilk, residuals: {}",
                    scale.residual_normality.reason.clone().unwrap_or_default()
                );
            }
        }
        match (&scale.levene.result, &scale.levene.reason) {
            (Some(l), _) => {
                let _ = writeln!(
                    out,
                    "Levene (median): F({:.0}, {:.0}) = {:.3}, p = {} (the paper's p = {})",
                    l.df1,
                    l.df2,
                    l.f,
                    p_text(l.p),
                    p_or(scale.paper.levene_p)
                );
            }
            (None, reason) => {
                let _ = writeln!(out, "Levene: {}", reason.clone().unwrap_or_default());
            }
        }
        if let Some(pairs) = &scale.tukey.result {
            let mut t = table(&["Tukey HSD", "diff", "lower", "upper", "p (adjusted)"]);
            for p in pairs {
                t.add_row(vec![
                    comfy_table::Cell::new(format!("{} - {}", p.b, p.a)),
                    num(format!("{:+.3}", p.diff)),
                    num(format!("{:+.3}", p.lower)),
                    num(format!("{:+.3}", p.upper)),
                    num(p_text(p.p_adj)),
                ]);
            }
            let _ = writeln!(out, "{t}");
        }
        let _ = writeln!(out, "the paper: {}", scale.paper.finding);
    }
    out
}

/// A power analysis as terminal tables.
fn power_tables(power: &PowerAnalysis) -> String {
    let mut out = String::new();
    let mut t = table(&["strategy", "sessions", "mean (%)", "sd (%)"]);
    for g in &power.groups {
        t.add_row(vec![
            comfy_table::Cell::new(&g.strategy),
            num(g.n),
            num(format!("{:.2}", g.mean)),
            num(format!("{:.2}", g.sd)),
        ]);
    }
    let _ = writeln!(out, "Improvement in the data\n{t}\n");
    let pairs: Vec<String> = power.sizes[0]
        .pairs
        .iter()
        .map(|p| format!("{} vs {}", p.a, p.b))
        .collect();
    let mut header = vec![
        "sessions per strategy".to_string(),
        power.test.to_string(),
        "detectable (%)".to_string(),
    ];
    header.extend(pairs.iter().cloned());
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut t = table(&header);
    for size in &power.sizes {
        let mut row = vec![
            num(size.sessions),
            num(format!("{:.3} ± {:.3}", size.rate.power, size.rate.se)),
            num(size
                .detectable
                .map(|d| format!("{d:.2}"))
                .unwrap_or_else(|| "-".into())),
        ];
        row.extend(
            size.pairs
                .iter()
                .map(|p| num(format!("{:.3} ± {:.3}", p.rate.power, p.rate.se))),
        );
        t.add_row(row);
    }
    let _ = writeln!(
        out,
        "Power ({} replicates, alpha {}; pairs by {})\n{t}\n",
        power.replicates, power.alpha, power.pair_test
    );
    for reached in &power.reached {
        let _ = writeln!(
            out,
            "{}: {}",
            reached.test,
            match reached.sessions {
                Some(n) => format!("80% power from {n} sessions per strategy"),
                None => "no size tried reaches 80% power".into(),
            }
        );
    }
    if let Some(needed) = &power.needed {
        let _ = writeln!(out, "{}", needed_text(needed, "%"));
    }
    out
}

/// `study analyze --json`: the analysis, and with `--survey` its
/// questionnaire beside it.
#[derive(serde::Serialize)]
struct AnalysisJson<'a> {
    #[serde(flatten)]
    analysis: &'a StudyAnalysis,
    #[serde(skip_serializing_if = "Option::is_none")]
    questionnaire: Option<&'a QuestionnaireAnalysis>,
}

fn analyze(args: &StudyAnalyzeArgs) -> Result<(), Failure> {
    let text = read_text(&args.data)?;
    let rows = study::parse_study_csv(&text).map_err(in_file(&args.data))?;
    let analysis = study::analyze(&rows).map_err(in_file(&args.data))?;
    let questionnaire = match &args.survey {
        Some(file) => {
            let text = read_text(file)?;
            let answers = parse_survey_csv(&text).map_err(in_file(file))?;
            Some(analyze_questionnaire(&rows, &answers).map_err(in_file(file))?)
        }
        None => None,
    };
    if let Some(dir) = &args.out {
        let mut preamble = format!("Data: `{}`", display_name(&args.data));
        if let Some(file) = &args.survey {
            let _ = write!(preamble, ", questionnaires `{}`", display_name(file));
        }
        preamble.push('.');
        write_study_report(
            dir,
            &analysis,
            questionnaire.as_ref(),
            "Study analysis",
            &preamble,
        )?;
    }
    if args.json {
        print_json(&AnalysisJson {
            analysis: &analysis,
            questionnaire: questionnaire.as_ref(),
        })?;
    } else {
        let mut text = tables(&analysis);
        if let Some(q) = &questionnaire {
            text.push_str(&questionnaire_tables(q));
        }
        let mut out = std::io::stdout().lock();
        out.write_all(text.as_bytes())?;
        out.flush()?;
    }
    if let Some(dir) = &args.out {
        eprintln!(
            "proficio: wrote {} (and results.csv, {MAKESPAN_PLOT}, {IMPROVEMENT_PLOT})",
            dir.join("report.md").display()
        );
    }
    Ok(())
}

/// The analysis as terminal tables.
fn tables(analysis: &StudyAnalysis) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{} jobs, {} sessions, {} strategies; a round's makespan is {}.\n",
        analysis.rows,
        analysis.sessions.len(),
        analysis.strategies.len(),
        makespan_text(analysis)
    );

    let mut t = table(&[
        "session",
        "strategy",
        "rounds",
        "first (s)",
        "last (s)",
        "improvement (%)",
        "improvement (s)",
        "pairs tried",
    ]);
    for s in &analysis.sessions {
        t.add_row(vec![
            comfy_table::Cell::new(&s.session),
            comfy_table::Cell::new(&s.strategy),
            num(s.rounds.len()),
            num(seconds(s.first)),
            num(seconds(s.last)),
            num(s
                .improvement
                .map(|p| format!("{p:.1}"))
                .unwrap_or_else(|| "-".into())),
            num(s.improvement_s.map(seconds).unwrap_or_else(|| "-".into())),
            num(s.pairs),
        ]);
    }
    let _ = writeln!(out, "Sessions\n{t}\n");

    let rounds = round_numbers(analysis);
    let mut header = vec!["strategy".to_string(), "sessions".to_string()];
    header.extend(rounds.iter().map(|r| format!("round {r}")));
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut t = table(&header);
    for s in &analysis.strategies {
        let mut row = vec![comfy_table::Cell::new(&s.strategy), num(s.sessions)];
        row.extend(rounds.iter().map(|&r| num(round_cell(s, r))));
        t.add_row(row);
    }
    let _ = writeln!(out, "Makespan by round, mean ± sd (s)\n{t}\n");

    let mut t = table(&[
        "strategy",
        "sessions",
        "mean (%)",
        "median (%)",
        "sd (%)",
        "mean (s)",
        "pairs tried (mean)",
    ]);
    for s in &analysis.strategies {
        let mut row = vec![comfy_table::Cell::new(&s.strategy)];
        row.extend(improvement_cells(s).into_iter().map(num));
        row.push(num(format!("{:.1}", s.mean_pairs)));
        t.add_row(row);
    }
    let _ = writeln!(
        out,
        "Improvement, the last round's makespan against the first's (positive: faster)\n{t}\n"
    );

    let _ = writeln!(
        out,
        "Shapiro-Wilk, residuals of improvement ~ strategy: {}",
        normality_text(&analysis.residual_normality)
    );
    let _ = writeln!(
        out,
        "Kruskal-Wallis, improvement across strategies: {}",
        kruskal_text(&analysis.kruskal_wallis)
    );
    match (&analysis.dunn.result, &analysis.dunn.reason) {
        (Some(pairs), _) => {
            let mut t = table(&["strategies", "z", "p", "p (Holm)"]);
            for pair in pairs {
                t.add_row(vec![
                    comfy_table::Cell::new(pair_text(pair)),
                    num(format!("{:+.3}", pair.z)),
                    num(p_text(pair.p)),
                    num(p_text(pair.p_holm)),
                ]);
            }
            let _ = writeln!(
                out,
                "Dunn's tests (z > 0: the first strategy improved more)\n{t}"
            );
        }
        (None, reason) => {
            let _ = writeln!(out, "Dunn's tests: {}", reason.clone().unwrap_or_default());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_power_flags_default_to_the_librarys_settings() {
        use clap::Parser;
        let cli = crate::args::Cli::try_parse_from(["proficio", "study", "power", "x.csv"])
            .expect("the arguments parse");
        let crate::args::Command::Study(StudyCommand::Power(args)) = cli.command else {
            unreachable!("study power was parsed")
        };
        assert_eq!(
            args.power.settings(),
            proficio::study::power::PowerSettings::default()
        );
    }

    #[test]
    fn the_tables_hold_the_tests() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../examples/study-example.csv"
        );
        let csv = std::fs::read_to_string(path).unwrap();
        let analysis = study::analyze(&study::parse_study_csv(&csv).unwrap()).unwrap();
        let text = tables(&analysis);
        assert!(text.contains("Dunn's tests") && text.contains("exploit vs explore-exploit"));
        assert!(
            text.contains("ee-1") && text.contains("Kruskal-Wallis"),
            "{text}"
        );
    }
}
