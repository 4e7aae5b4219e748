//! The study report: the makespan-improvement analysis of study data (the
//! library's `study::analyze`) as `report.md`, `results.csv` and two plots,
//! written by `proficio study analyze --out` and, in parts ([`markdown_sections`],
//! [`write_plots`]), by the study experiment; and the texts of its figures, which
//! the command line's terminal tables use too.

use std::fmt::Write as _;
use std::path::Path;

use proficio::stats::{KruskalWallis, ShapiroWilk};
use proficio::study::questionnaire::QuestionnaireAnalysis;
use proficio::study::{self, MakespanSource, Outcome, StrategyPair, StudyAnalysis};

use crate::LabError;
use crate::chart::{BoxGroup, BoxPlot, Series, colour, line_chart_whole_x};
use crate::report::{prepare_out, write_file};

/// The file name of the makespan-by-round line plot.
pub const MAKESPAN_PLOT: &str = "makespan-by-round.svg";
/// The file name of the improvement box plot.
pub const IMPROVEMENT_PLOT: &str = "improvement.svg";

/// Writes `report.md` (titled `title`, `preamble` under the title), `results.csv`
/// and the two plots into `dir`, creating it if needed; with a questionnaire
/// analysis, its section (H2 to H4) too.
pub fn write_study_report(
    dir: &Path,
    analysis: &StudyAnalysis,
    questionnaire: Option<&QuestionnaireAnalysis>,
    title: &str,
    preamble: &str,
) -> Result<(), LabError> {
    prepare_out(dir)?;
    write_file(dir, "results.csv", &study::sessions_csv(analysis))?;
    let plots = write_plots(dir, analysis, "")?;
    let mut report = format!("# {title}\n\n");
    if !preamble.is_empty() {
        let _ = writeln!(report, "{}\n", preamble.trim_end());
    }
    report.push_str(&markdown_sections(analysis, &plots, "##"));
    if let Some(q) = questionnaire {
        let _ = writeln!(report, "## The questionnaire: H2 to H4\n");
        report.push_str(&questionnaire_sections(q, "###"));
    }
    write_file(dir, "report.md", &report)
}

/// The plots written for one analysis: file names, `None` where there was nothing to plot.
pub struct StudyPlots {
    /// The average makespan by round per strategy.
    pub makespan: Option<String>,
    /// The improvement per strategy.
    pub improvement: Option<String>,
}

/// Writes `{prefix}makespan-by-round.svg` and `{prefix}improvement.svg` into
/// `dir` (a plot with nothing to show is not written).
pub fn write_plots(
    dir: &Path,
    analysis: &StudyAnalysis,
    prefix: &str,
) -> Result<StudyPlots, LabError> {
    let mut plots = StudyPlots {
        makespan: None,
        improvement: None,
    };
    if let Some(svg) = makespan_plot(analysis)? {
        let name = format!("{prefix}{MAKESPAN_PLOT}");
        write_file(dir, &name, &svg)?;
        plots.makespan = Some(name);
    }
    if let Some(svg) = improvement_plot(analysis)? {
        let name = format!("{prefix}{IMPROVEMENT_PLOT}");
        write_file(dir, &name, &svg)?;
        plots.improvement = Some(name);
    }
    Ok(plots)
}

fn svg_error(e: impl std::fmt::Display) -> LabError {
    LabError::Output(std::io::Error::other(e.to_string()))
}

/// The average makespan by round, one line per strategy (like the paper's figure).
pub fn makespan_plot(analysis: &StudyAnalysis) -> Result<Option<String>, LabError> {
    let series: Vec<Series> = analysis
        .strategies
        .iter()
        .map(|s| Series {
            name: format!("{} ({} sessions)", s.strategy, s.sessions),
            points: s
                .by_round
                .iter()
                .map(|r| (f64::from(r.round), r.mean))
                .collect(),
        })
        .collect();
    if series.iter().all(|s| s.points.is_empty()) {
        return Ok(None);
    }
    line_chart_whole_x(
        "Average makespan by round",
        "round",
        "mean makespan (s)",
        &series,
    )
    .map(Some)
    .map_err(svg_error)
}

/// Box plots of the improvement (percent) per strategy, with each session as a point
/// and a line at zero (right of it a session got faster); quartiles and
/// whiskers as [`BoxStats`](crate::chart::BoxStats) computes them. Each strategy keeps its colour of
/// the makespan plot.
pub fn improvement_plot(analysis: &StudyAnalysis) -> Result<Option<String>, LabError> {
    let groups: Vec<BoxGroup> = analysis
        .strategies
        .iter()
        .enumerate()
        .map(|(i, s)| BoxGroup {
            label: s.strategy.clone(),
            values: analysis
                .sessions
                .iter()
                .filter(|x| x.strategy == s.strategy)
                .filter_map(|x| x.improvement)
                .collect(),
            colour: colour(i),
        })
        .filter(|g| !g.values.is_empty())
        .collect();
    if groups.is_empty() {
        return Ok(None);
    }
    let all = groups.iter().flat_map(|g| g.values.iter().copied());
    let (lo, hi) = all.fold((0.0f64, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !(hi - lo).is_finite() {
        // The library bounds makespans; a session without a finite
        // improvement leaves the plot out, as the report says nothing of it.
        return Ok(None);
    }
    let plot = BoxPlot {
        title: "Makespan improvement, the last round against the first".into(),
        value_label: "percent faster in the last round".into(),
        groups,
        zero_line: true,
        width: 760.0,
    };
    Ok(Some(plot.svg()))
}

/// A p-value for reading: 4 decimals, or 3 significant digits below 0.001.
pub fn p_text(p: f64) -> String {
    if p < 0.001 {
        format!("{p:.2e}")
    } else {
        format!("{p:.4}")
    }
}

/// Seconds to one decimal.
pub fn seconds(v: f64) -> String {
    format!("{v:.1}")
}

/// A standard deviation in seconds, `-` where there is none.
pub fn sd_text(sd: Option<f64>) -> String {
    sd.map(seconds).unwrap_or_else(|| "-".into())
}

/// What a round's makespan is taken to be, in words.
pub fn makespan_text(analysis: &StudyAnalysis) -> &'static str {
    match analysis.makespan_from {
        MakespanSource::Finish => "its latest finish",
        MakespanSource::Durations => "the largest sum of one agent's durations in it",
    }
}

/// The Shapiro-Wilk outcome in words, or why it was not run.
pub fn normality_text(outcome: &Outcome<ShapiroWilk>) -> String {
    match (&outcome.result, &outcome.reason) {
        (Some(sw), _) => format!(
            "W = {:.4}, p = {} ({} sessions){}",
            sw.w,
            p_text(sw.p),
            sw.n,
            if sw.p < 0.05 {
                ": not normal at the 5% level, so the rank tests below are the ones to read"
            } else {
                ""
            }
        ),
        (None, reason) => reason.clone().unwrap_or_default(),
    }
}

/// The Kruskal-Wallis outcome in words, or why it was not run.
pub fn kruskal_text(outcome: &Outcome<KruskalWallis>) -> String {
    match (&outcome.result, &outcome.reason) {
        (Some(kw), _) => format!(
            "H = {:.3}, df = {}, p = {} ({} sessions)",
            kw.h,
            kw.df,
            p_text(kw.p),
            kw.n
        ),
        (None, reason) => reason.clone().unwrap_or_default(),
    }
}

/// Every round number of the analysis, ascending.
pub fn round_numbers(analysis: &StudyAnalysis) -> Vec<u32> {
    let mut rounds: Vec<u32> = analysis
        .strategies
        .iter()
        .flat_map(|s| s.by_round.iter().map(|r| r.round))
        .collect();
    rounds.sort_unstable();
    rounds.dedup();
    rounds
}

/// `mean ± sd` of a strategy's round, `-` when it has none.
pub fn round_cell(strategy: &study::StrategyResult, round: u32) -> String {
    match strategy.by_round.iter().find(|r| r.round == round) {
        Some(r) => match r.sd {
            Some(sd) => format!("{:.1} ± {:.1}", r.mean, sd),
            None => format!("{:.1}", r.mean),
        },
        None => "-".into(),
    }
}

/// A strategy's improvement as table cells: sessions, then the mean, median
/// and sd in percent (one decimal), then the mean in seconds.
pub fn improvement_cells(strategy: &study::StrategyResult) -> [String; 5] {
    match (&strategy.improvement, &strategy.improvement_s) {
        (Some(i), Some(s)) => [
            i.n.to_string(),
            format!("{:.1}", i.mean),
            format!("{:.1}", i.median),
            i.sd.map(|sd| format!("{sd:.1}"))
                .unwrap_or_else(|| "-".into()),
            seconds(s.mean),
        ],
        _ => ["0".into(), "-".into(), "-".into(), "-".into(), "-".into()],
    }
}

/// Two strategies compared, `a vs b`.
pub fn pair_text(pair: &StrategyPair) -> String {
    format!("{} vs {}", pair.a, pair.b)
}

/// Text for a markdown table cell.
pub fn md(text: &str) -> String {
    text.replace('|', "\\|").replace('\n', " ")
}

/// The analysis as markdown sections under headings of `level` (`"##"`, ...),
/// with the plots of [`write_plots`] linked.
pub fn markdown_sections(analysis: &StudyAnalysis, plots: &StudyPlots, level: &str) -> String {
    let mut r = String::new();
    let _ = writeln!(
        r,
        "{} jobs in {} sessions of {} strategies. A round's makespan is {}; a session's \
         improvement is the paper's, the percentage by which its last round's makespan is \
         shorter than its first's (100 (first - last) / first; positive: faster), and the \
         tests below are on it; the same difference in seconds is beside it. *Pairs tried* counts the distinct (agent, task) pairs of a session. \
         Per-session figures are in `results.csv`.\n",
        analysis.rows,
        analysis.sessions.len(),
        analysis.strategies.len(),
        makespan_text(analysis)
    );

    let _ = writeln!(r, "{level} Makespan by round\n");
    let rounds = round_numbers(analysis);
    let _ = write!(r, "| strategy | sessions |");
    for round in &rounds {
        let _ = write!(r, " round {round} |");
    }
    let _ = write!(r, "\n| --- | ---: |");
    for _ in &rounds {
        let _ = write!(r, " ---: |");
    }
    r.push('\n');
    for s in &analysis.strategies {
        let _ = write!(r, "| {} | {} |", md(&s.strategy), s.sessions);
        for &round in &rounds {
            let _ = write!(r, " {} |", round_cell(s, round));
        }
        r.push('\n');
    }
    let _ = writeln!(r, "\nMean ± sample sd of the sessions' makespans (s).\n");
    if let Some(name) = &plots.makespan {
        let _ = writeln!(r, "![average makespan by round]({name})\n");
    }

    let _ = writeln!(r, "{level} Improvement from the first round to the last\n");
    let _ = writeln!(
        r,
        "| strategy | sessions with 2+ rounds | mean (%) | median (%) | sd (%) | mean (s) | pairs tried (mean) |"
    );
    let _ = writeln!(r, "| --- | ---: | ---: | ---: | ---: | ---: | ---: |");
    for s in &analysis.strategies {
        let [n, mean, median, sd, mean_s] = improvement_cells(s);
        let _ = writeln!(
            r,
            "| {} | {n} | {mean} | {median} | {sd} | {mean_s} | {:.1} |",
            md(&s.strategy),
            s.mean_pairs
        );
    }
    r.push('\n');
    if let Some(name) = &plots.improvement {
        let _ = writeln!(r, "![makespan improvement per strategy]({name})\n");
    }

    let _ = writeln!(r, "{level} Tests\n");
    let _ = writeln!(
        r,
        "- Normality of the residuals of the linear model improvement ~ strategy (each \
         improvement minus its strategy's mean), Shapiro-Wilk: {}.",
        normality_text(&analysis.residual_normality)
    );
    let _ = writeln!(
        r,
        "- Kruskal-Wallis rank sum test of the improvement across strategies (tie-corrected): {}.",
        kruskal_text(&analysis.kruskal_wallis)
    );
    match (&analysis.dunn.result, &analysis.dunn.reason) {
        (Some(pairs), _) => {
            let _ = writeln!(
                r,
                "- Dunn's pairwise tests on the same ranks (two-sided, Holm-adjusted; z > 0: the \
                 first strategy improved more):\n"
            );
            let _ = writeln!(r, "| strategies | z | p | p (Holm) |");
            let _ = writeln!(r, "| --- | ---: | ---: | ---: |");
            for pair in pairs {
                let _ = writeln!(
                    r,
                    "| {} | {:+.3} | {} | {} |",
                    md(&pair_text(pair)),
                    pair.z,
                    p_text(pair.p),
                    p_text(pair.p_holm)
                );
            }
        }
        (None, reason) => {
            let _ = writeln!(
                r,
                "- Dunn's pairwise tests: {}.",
                reason.clone().unwrap_or_default()
            );
        }
    }
    r.push('\n');
    r
}

/// A p-value, or `-` where there is none.
fn p_or_dash(p: Option<f64>) -> String {
    p.map(p_text).unwrap_or_else(|| "-".into())
}

/// The questionnaire analysis (H2 to H4) as markdown under headings of
/// `level`: per hypothesis the scores by strategy, the mixed model's fixed
/// effects and variance components, the tests, and the paper's figures
/// beside ours.
pub fn questionnaire_sections(q: &QuestionnaireAnalysis, level: &str) -> String {
    let mut r = String::new();
    let _ = writeln!(
        r,
        "{} respondents in {} sessions. Per scale, a linear mixed-effects model fitted by REML, \
         score ~ strategy + total + difference + (1 | session), with strategy in treatment \
         contrasts against `{}`, `total` the person's total recorded time over the session's \
         rounds and `difference` its absolute difference from the other participant's (seconds); \
         the F test of strategy with Satterthwaite's degrees of freedom; Shapiro-Wilk on the \
         model's residuals; Levene's test (median-centred) and Tukey's HSD of the scores across \
         strategies.\n",
        q.respondents,
        q.sessions,
        q.reference.as_deref().unwrap_or("-")
    );
    for note in &q.notes {
        let _ = writeln!(r, "- Note: {note}.");
    }
    if !q.notes.is_empty() {
        r.push('\n');
    }
    for scale in &q.scales {
        let _ = writeln!(
            r,
            "{level} {}: {}\n",
            scale.hypothesis,
            scale.scale.as_str()
        );
        let _ = writeln!(r, "| strategy | respondents | mean | sd |");
        let _ = writeln!(r, "| --- | ---: | ---: | ---: |");
        for s in &scale.by_strategy {
            let _ = writeln!(
                r,
                "| {} | {} | {:.3} | {} |",
                md(&s.strategy),
                s.n,
                s.mean,
                s.sd.map(|v| format!("{v:.3}"))
                    .unwrap_or_else(|| "-".into())
            );
        }
        r.push('\n');
        match (&scale.model.result, &scale.model.reason) {
            (Some(model), _) => {
                let _ = writeln!(r, "| fixed effect | estimate | se |");
                let _ = writeln!(r, "| --- | ---: | ---: |");
                for f in &model.fixed {
                    let _ = writeln!(r, "| {} | {:.5} | {:.5} |", md(&f.term), f.estimate, f.se);
                }
                let _ = writeln!(
                    r,
                    "\nSession sd {:.4}, residual sd {:.4}, REML criterion {:.2}.\n",
                    model.session_sd, model.residual_sd, model.reml_criterion
                );
            }
            (None, reason) => {
                let _ = writeln!(r, "Mixed model: {}.\n", reason.clone().unwrap_or_default());
            }
        }
        let strategy = scale
            .model
            .result
            .as_ref()
            .and_then(|m| m.strategy)
            .map(|t| {
                format!(
                    "F({:.0}, {:.1}) = {:.3}, p = {}",
                    t.df1,
                    t.df2,
                    t.f,
                    p_text(t.p)
                )
            })
            .unwrap_or_else(|| "-".into());
        let shapiro = match &scale.residual_normality.result {
            Some(sw) => format!("W = {:.4}, p = {}", sw.w, p_text(sw.p)),
            None => scale.residual_normality.reason.clone().unwrap_or_default(),
        };
        let levene = match (&scale.levene.result, &scale.levene.reason) {
            (Some(l), _) => format!(
                "F({:.0}, {:.0}) = {:.3}, p = {}",
                l.df1,
                l.df2,
                l.f,
                p_text(l.p)
            ),
            (None, reason) => reason.clone().unwrap_or_default(),
        };
        let paper = &scale.paper;
        let _ = writeln!(r, "| test | ours | the paper's |");
        let _ = writeln!(r, "| --- | --- | --- |");
        let _ = writeln!(
            r,
            "| strategy in the model | {strategy} | p = {} |",
            p_or_dash(paper.strategy_p)
        );
        let _ = writeln!(
            r,
            "| Shapiro-Wilk, residuals | {} | p = {} |",
            md(&shapiro),
            p_or_dash(paper.shapiro_p)
        );
        let _ = writeln!(
            r,
            "| Levene (median) | {} | p = {} |",
            md(&levene),
            p_or_dash(paper.levene_p)
        );
        let _ = writeln!(r, "| finding | | {} |\n", paper.finding);
        match (&scale.tukey.result, &scale.tukey.reason) {
            (Some(pairs), _) => {
                let _ = writeln!(
                    r,
                    "Tukey's HSD (diff = mean of the second minus the first, 95% family-wise \
                     interval):\n"
                );
                let _ = writeln!(
                    r,
                    "| strategies | diff | lower | upper | p (adjusted) | the paper's p |"
                );
                let _ = writeln!(r, "| --- | ---: | ---: | ---: | ---: | ---: |");
                for p in pairs {
                    let theirs = paper
                        .tukey
                        .as_ref()
                        .filter(|(a, b, _)| (a == &p.a && b == &p.b) || (a == &p.b && b == &p.a))
                        .map(|t| p_text(t.2))
                        .unwrap_or_else(|| "-".into());
                    let _ = writeln!(
                        r,
                        "| {} vs {} | {:+.3} | {:+.3} | {:+.3} | {} | {theirs} |",
                        md(&p.a),
                        md(&p.b),
                        p.diff,
                        p.lower,
                        p.upper,
                        p_text(p.p_adj)
                    );
                }
                r.push('\n');
            }
            (None, reason) => {
                let _ = writeln!(r, "Tukey's HSD: {}.\n", reason.clone().unwrap_or_default());
            }
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    fn analysis() -> StudyAnalysis {
        let mut csv = String::from("session,strategy,round,agent,task,duration\n");
        for (s, strategy, first, last) in [
            ("a1", "explore", 100, 70),
            ("a2", "explore", 110, 75),
            ("a3", "explore", 105, 80),
            ("b1", "exploit", 100, 95),
            ("b2", "exploit", 102, 99),
            ("b3", "exploit", 98, 90),
        ] {
            let _ = writeln!(csv, "{s},{strategy},1,ann,weld,{first}");
            let _ = writeln!(csv, "{s},{strategy},2,ann,weld,{last}");
        }
        study::analyze(&study::parse_study_csv(&csv).unwrap()).unwrap()
    }

    #[test]
    fn plots_are_svg() {
        let a = analysis();
        let line = makespan_plot(&a).unwrap().unwrap();
        assert!(line.starts_with("<svg") && line.contains("explore (3 sessions)"));
        let boxes = improvement_plot(&a).unwrap().unwrap();
        assert!(boxes.starts_with("<svg") && boxes.contains("exploit"));
    }

    #[test]
    fn report_parts_hold_the_figures() {
        let a = analysis();
        let plots = StudyPlots {
            makespan: Some("m.svg".into()),
            improvement: None,
        };
        let md = markdown_sections(&a, &plots, "##");
        assert!(
            md.contains("| explore | 3 | 105.0 ± 5.0 | 75.0 ± 5.0 |"),
            "{md}"
        );
        assert!(md.contains("![average makespan by round](m.svg)"));
        assert!(md.contains("Kruskal-Wallis") && md.contains("| explore vs exploit |"));
        assert_eq!(p_text(0.01234), "0.0123");
        assert_eq!(p_text(0.0001234), "1.23e-4");
    }
}
