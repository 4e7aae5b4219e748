//! `proficio study analyze`: the makespan-improvement analysis of recorded
//! study data as terminal tables or JSON, and its report (`proficio-lab`'s
//! study report) with `--out`.

use std::fmt::Write as _;
use std::io::Write as _;

use proficio::study::{self, StudyAnalysis};
use proficio_lab::study_report::{
    IMPROVEMENT_PLOT, MAKESPAN_PLOT, improvement_cells, kruskal_text, makespan_text,
    normality_text, p_text, pair_text, round_cell, round_numbers, seconds, write_study_report,
};

use crate::args::{StudyAnalyzeArgs, StudyCommand};

use crate::commands::print_json;
use crate::failure::{Failure, display_name};
use crate::input::{in_file, read_text};
use crate::render::{num, table};

/// Runs a `study` subcommand.
pub fn run(command: &StudyCommand) -> Result<(), Failure> {
    match command {
        StudyCommand::Analyze(args) => analyze(args),
    }
}

fn analyze(args: &StudyAnalyzeArgs) -> Result<(), Failure> {
    let text = read_text(&args.data)?;
    let rows = study::parse_study_csv(&text).map_err(in_file(&args.data))?;
    let analysis = study::analyze(&rows).map_err(in_file(&args.data))?;
    if let Some(dir) = &args.out {
        let preamble = format!("Data: `{}`.", display_name(&args.data));
        write_study_report(dir, &analysis, "Study analysis", &preamble)?;
    }
    if args.json {
        print_json(&analysis)?;
    } else {
        let mut out = std::io::stdout().lock();
        out.write_all(tables(&analysis).as_bytes())?;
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
            num(s.improvement.map(seconds).unwrap_or_else(|| "-".into())),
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
        "mean (s)",
        "median (s)",
        "sd (s)",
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
        "Improvement, first round minus last (positive: faster)\n{t}\n"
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
