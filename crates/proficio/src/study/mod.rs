//! Recorded study data and the analysis of the paper's study: how much faster
//! each session's team became from its first round to its last, by strategy.
//!
//! A study file is CSV with one row per job ([`StudyRow`]): the header
//! `session,strategy,round,agent,task,duration` and optionally a `finish`
//! column, the job's finish in seconds from the start of its round (`FORMAT.md`
//! has the rules). [`parse_study_csv`] reads it with errors that name the line,
//! [`write_study_csv`] writes it back.
//!
//! [`analyze`] follows the paper's analysis: a round's makespan is its latest
//! finish, or without finishes the largest total duration of one agent
//! ([`makespan`]); a session's improvement is the paper's, "the percentage
//! improvement in completion times of the last round with respect to the first
//! round": `100 (first - last) / first` ([`improvement_percent`]; positive
//! means faster), with the same difference in seconds beside it
//! (`improvement_s`). Per strategy: the mean makespan by round, the
//! improvement's mean, median and sd (in percent and in seconds), and the
//! distinct (agent, task) pairs a session tried. Tests, on the improvement in
//! percent as the paper's: Shapiro-Wilk on the residuals of the one-way model `improvement ~ strategy` (each improvement
//! minus its strategy's mean), and, because those need not be normal (the
//! paper found p = 0.002), Kruskal-Wallis across the strategies with Dunn's
//! pairwise tests, Holm-adjusted ([`crate::stats`]). A test that cannot be
//! computed (too few sessions, all improvements equal) is absent with the
//! reason ([`Outcome`]).
//!
//! ```
//! use proficio::study::{analyze, parse_study_csv};
//!
//! let rows = parse_study_csv(
//!     "session,strategy,round,agent,task,duration\n\
//!      s1,exploit,1,ann,weld,100\ns1,exploit,1,bob,cut,80\n\
//!      s1,exploit,2,ann,weld,90\ns1,exploit,2,bob,cut,85\n",
//! )?;
//! let analysis = analyze(&rows)?;
//! // Round 1 takes 100 s (ann's weld), round 2 takes 90 s: 10 s, 10% faster.
//! assert_eq!(analysis.sessions[0].improvement_s, Some(10.0));
//! assert_eq!(analysis.sessions[0].improvement, Some(10.0));
//! assert!(analysis.kruskal_wallis.result.is_none()); // one strategy only
//! # Ok::<(), proficio::InputError>(())
//! ```

use std::collections::{BTreeMap, HashMap, HashSet};
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use crate::csv::{self, line_error};
use crate::error::InputError;
use crate::stats::{self, KruskalWallis, ShapiroWilk, StatsError};

pub mod power;
pub mod questionnaire;

/// The columns every study file has, in the order [`write_study_csv`] writes them.
pub const COLUMNS: [&str; 6] = ["session", "strategy", "round", "agent", "task", "duration"];

/// The optional column: a job's finish, seconds from the start of its round.
pub const FINISH_COLUMN: &str = "finish";

/// One job of a recorded study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyRow {
    /// The session (one team's run of the study).
    pub session: String,
    /// The session's strategy; the same on every row of a session.
    pub strategy: String,
    /// The round, from 1.
    pub round: u32,
    /// Who did the job.
    pub agent: String,
    /// The job's task.
    pub task: String,
    /// The job's duration, seconds (finite, > 0).
    pub duration: f64,
    /// The job's finish, seconds from the start of its round (at least its
    /// duration); given on every row of a study or on none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub finish: Option<f64>,
}

fn rounds_count_from_1(round: &str) -> String {
    format!("round `{round}` is not a whole number >= 1 (rounds count from 1)")
}

/// Checks what a study's rows must satisfy, naming a row by `place(index)`:
/// non-empty names, rounds from 1, durations finite and > 0, finishes finite
/// and at least the duration, one strategy per session, and a finish on every
/// row or on none.
fn check_rows(rows: &[StudyRow], place: &dyn Fn(usize) -> String) -> Result<(), InputError> {
    let mut strategy_of: HashMap<&str, (&str, usize)> = HashMap::new();
    let (mut with_finish, mut without_finish) = (None, None);
    for (i, row) in rows.iter().enumerate() {
        let invalid = |message: String| InputError::Invalid {
            place: place(i),
            message,
        };
        for (what, value) in [
            ("session", &row.session),
            ("strategy", &row.strategy),
            ("agent", &row.agent),
            ("task", &row.task),
        ] {
            if value.is_empty() {
                return Err(invalid(format!("the {what} is empty")));
            }
        }
        if row.round == 0 {
            return Err(invalid(rounds_count_from_1("0")));
        }
        if !(row.duration.is_finite() && row.duration > 0.0) {
            return Err(InputError::OutOfRange {
                place: format!("{}, duration", place(i)),
                value: row.duration,
                expected: "a duration must be a finite number of seconds > 0".into(),
            });
        }
        match row.finish {
            Some(finish) => {
                if !(finish.is_finite() && finish >= row.duration) {
                    return Err(InputError::OutOfRange {
                        place: format!("{}, finish", place(i)),
                        value: finish,
                        expected: format!(
                            "a finish must be a finite number of seconds from the round's \
                             start, at least the job's duration ({})",
                            row.duration
                        ),
                    });
                }
                with_finish.get_or_insert(i);
            }
            None => {
                without_finish.get_or_insert(i);
            }
        }
        if let (Some(a), Some(b)) = (with_finish, without_finish) {
            let (has, lacks) = (a, b);
            let later = has.max(lacks);
            return Err(InputError::Invalid {
                place: place(later),
                message: if later == lacks {
                    format!(
                        "no finish, but {} has one: give a finish on every row or on none",
                        place(has)
                    )
                } else {
                    format!(
                        "a finish, but {} has none: give a finish on every row or on none",
                        place(lacks)
                    )
                },
            });
        }
        let (strategy, first) = *strategy_of
            .entry(row.session.as_str())
            .or_insert((row.strategy.as_str(), i));
        if strategy != row.strategy {
            return Err(invalid(format!(
                "session `{}` has strategy `{}` here but `{strategy}` at {}: a session follows \
                 one strategy",
                row.session,
                row.strategy,
                place(first)
            )));
        }
    }
    Ok(())
}

/// Parses a study file: a header naming the columns [`COLUMNS`] (in any order,
/// case-insensitive) and optionally [`FINISH_COLUMN`], then one row per job.
/// Blank lines are skipped and fields may be quoted. Every error names the line
/// (from 1, the header is line 1).
pub fn parse_study_csv(text: &str) -> Result<Vec<StudyRow>, InputError> {
    let records = csv::records(text)?;
    let Some((header, records)) = records.split_first() else {
        return Err(line_error(
            1,
            format!(
                "the file is empty (expected the header `{}`)",
                COLUMNS.join(",")
            ),
        ));
    };
    let expected = format!(
        "the columns are {} and optionally {FINISH_COLUMN}",
        COLUMNS.join(",")
    );
    let index = csv::header_index(
        header,
        &|name| COLUMNS.contains(&name) || name == FINISH_COLUMN,
        &COLUMNS,
        &expected,
    )?;
    let column = |name: &str| index[name];
    let finish_column = index.get(FINISH_COLUMN).copied();
    let mut rows = Vec::with_capacity(records.len());
    let mut lines = Vec::with_capacity(records.len());
    for record in records {
        record.check_width(header)?;
        let (line, fields) = (record.line, &record.fields);
        let text = |name: &str| fields[column(name)].clone();
        let round_text = &fields[column("round")];
        let round: u32 = round_text
            .parse()
            .map_err(|_| line_error(line, rounds_count_from_1(round_text)))?;
        let number = |what: &str, value: &str| -> Result<f64, InputError> {
            value
                .parse()
                .map_err(|_| line_error(line, format!("{what} `{value}` is not a number")))
        };
        let duration = number("duration", &fields[column("duration")])?;
        let finish = match finish_column.map(|c| fields[c].as_str()) {
            None | Some("") => None,
            Some(value) => Some(number("finish", value)?),
        };
        rows.push(StudyRow {
            session: text("session"),
            strategy: text("strategy"),
            round,
            agent: text("agent"),
            task: text("task"),
            duration,
            finish,
        });
        lines.push(line);
    }
    if rows.is_empty() {
        return Err(line_error(header.line, "the file has a header but no rows"));
    }
    check_rows(&rows, &|i| format!("line {}", lines[i]))?;
    Ok(rows)
}

/// Writes rows as a study file that [`parse_study_csv`] reads back as the same
/// rows: the header [`COLUMNS`], plus `finish` when any row has one (a row
/// without one then has an empty cell), fields quoted where needed, numbers in
/// their shortest exact form.
pub fn write_study_csv(rows: &[StudyRow]) -> String {
    let with_finish = rows.iter().any(|r| r.finish.is_some());
    let mut out = COLUMNS.join(",");
    if with_finish {
        out.push(',');
        out.push_str(FINISH_COLUMN);
    }
    out.push('\n');
    for row in rows {
        let _ = write!(
            out,
            "{},{},{},{},{},{}",
            csv::field(&row.session),
            csv::field(&row.strategy),
            row.round,
            csv::field(&row.agent),
            csv::field(&row.task),
            row.duration
        );
        if with_finish {
            out.push(',');
            if let Some(finish) = row.finish {
                let _ = write!(out, "{finish}");
            }
        }
        out.push('\n');
    }
    out
}

/// The analysis's sessions as CSV, one row per session:
/// `session,strategy,first,last,improvement,improvement_s,pairs` (makespans
/// and `improvement_s` in seconds, `improvement` in percent, each rounded to
/// the millionth; both improvements empty for a session of one round).
pub fn sessions_csv(analysis: &StudyAnalysis) -> String {
    let mut out = String::from("session,strategy,first,last,improvement,improvement_s,pairs\n");
    for s in &analysis.sessions {
        let _ = write!(
            out,
            "{},{},{},{},",
            csv::field(&s.session),
            csv::field(&s.strategy),
            micro(s.first),
            micro(s.last)
        );
        if let Some(improvement) = s.improvement {
            let _ = write!(out, "{}", micro(improvement));
        }
        out.push(',');
        if let Some(seconds) = s.improvement_s {
            let _ = write!(out, "{}", micro(seconds));
        }
        let _ = writeln!(out, ",{}", s.pairs);
    }
    out
}

/// The paper's improvement of a session: `100 (first - last) / first`, the
/// percentage by which its last round's makespan is shorter than its first's
/// (negative when it got slower). `first` is a makespan, so positive.
pub fn improvement_percent(first: f64, last: f64) -> f64 {
    100.0 * (first - last) / first
}

/// Seconds rounded to the microsecond, so that sums print without binary noise.
fn micro(seconds: f64) -> f64 {
    (seconds * 1e6).round() / 1e6
}

/// A round's makespan from its jobs: the latest finish when every job has one,
/// otherwise the largest sum of one agent's durations (the agents working
/// without waiting). 0 for no jobs.
pub fn makespan(jobs: &[&StudyRow]) -> f64 {
    if !jobs.is_empty() && jobs.iter().all(|j| j.finish.is_some()) {
        return jobs
            .iter()
            .filter_map(|j| j.finish)
            .fold(f64::NEG_INFINITY, f64::max);
    }
    let mut by_agent: HashMap<&str, f64> = HashMap::new();
    for job in jobs {
        *by_agent.entry(job.agent.as_str()).or_insert(0.0) += job.duration;
    }
    by_agent.values().copied().fold(0.0, f64::max)
}

/// How the makespans were computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MakespanSource {
    /// Each round's latest finish.
    Finish,
    /// Each round's largest sum of one agent's durations.
    Durations,
}

/// A test's result, or why it could not be computed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Outcome<T> {
    /// The result, when the test could be computed.
    pub result: Option<T>,
    /// Why not, otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

impl<T> Outcome<T> {
    fn computed(result: T) -> Self {
        Outcome {
            result: Some(result),
            reason: None,
        }
    }

    fn absent(reason: impl Into<String>) -> Self {
        Outcome {
            result: None,
            reason: Some(reason.into()),
        }
    }
}

/// One round of a session.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RoundMakespan {
    /// The round.
    pub round: u32,
    /// Its makespan, seconds.
    pub makespan: f64,
    /// Its jobs.
    pub jobs: usize,
}

/// One session's figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SessionResult {
    /// The session.
    pub session: String,
    /// Its strategy.
    pub strategy: String,
    /// Its rounds, in order.
    pub rounds: Vec<RoundMakespan>,
    /// The makespan of its first round, seconds.
    pub first: f64,
    /// The makespan of its last round, seconds.
    pub last: f64,
    /// The paper's improvement, `100 (first - last) / first` in percent
    /// (positive: faster at the end); absent for a session of one round.
    pub improvement: Option<f64>,
    /// `first - last` in seconds; absent for a session of one round.
    pub improvement_s: Option<f64>,
    /// The distinct (agent, task) pairs the session tried.
    pub pairs: usize,
}

/// The makespans of one round over a strategy's sessions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RoundSummary {
    /// The round.
    pub round: u32,
    /// Sessions with this round.
    pub sessions: usize,
    /// Their mean makespan, seconds.
    pub mean: f64,
    /// Their makespans' sample sd, seconds (absent for one session).
    pub sd: Option<f64>,
}

/// Mean, median and sd of some values.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// How many.
    pub n: usize,
    /// The mean.
    pub mean: f64,
    /// The median.
    pub median: f64,
    /// The sample sd (absent for one value).
    pub sd: Option<f64>,
}

impl Summary {
    /// The summary of values; `None` when there are none.
    pub fn of(values: &[f64]) -> Option<Summary> {
        (!values.is_empty()).then(|| Summary {
            n: values.len(),
            mean: stats::mean(values),
            median: stats::median(values),
            sd: stats::sample_sd(values),
        })
    }
}

/// One strategy's figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StrategyResult {
    /// The strategy.
    pub strategy: String,
    /// Its sessions.
    pub sessions: usize,
    /// Mean makespan by round.
    pub by_round: Vec<RoundSummary>,
    /// The improvement in percent over its sessions of two or more rounds
    /// (absent when none has two).
    pub improvement: Option<Summary>,
    /// The same sessions' improvement in seconds.
    pub improvement_s: Option<Summary>,
    /// The mean number of distinct (agent, task) pairs a session tried.
    pub mean_pairs: f64,
}

/// Dunn's test of two strategies.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StrategyPair {
    /// The first strategy.
    pub a: String,
    /// The second strategy.
    pub b: String,
    /// Positive when `a`'s sessions tend to improve more than `b`'s.
    pub z: f64,
    /// Two-sided p-value.
    pub p: f64,
    /// Holm-adjusted over all the pairs.
    pub p_holm: f64,
}

/// The analysis of a study.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StudyAnalysis {
    /// Rows (jobs) analysed.
    pub rows: usize,
    /// How the makespans were computed.
    pub makespan_from: MakespanSource,
    /// The sessions, in order of first appearance.
    pub sessions: Vec<SessionResult>,
    /// The strategies, in order of first appearance.
    pub strategies: Vec<StrategyResult>,
    /// Shapiro-Wilk on the residuals of `improvement ~ strategy` (percent).
    pub residual_normality: Outcome<ShapiroWilk>,
    /// Kruskal-Wallis of the improvement across the strategies.
    pub kruskal_wallis: Outcome<KruskalWallis>,
    /// Dunn's pairwise tests of the improvement (Holm-adjusted).
    pub dunn: Outcome<Vec<StrategyPair>>,
}

impl StudyAnalysis {
    /// Each strategy's improvements (percent), in order of first appearance,
    /// leaving out strategies without a session of two or more rounds: what
    /// the tests compare, and what [`power::between_power`] resamples.
    pub fn improvements(&self) -> (Vec<String>, Vec<Vec<f64>>) {
        self.strategies
            .iter()
            .map(|s| {
                let values: Vec<f64> = self
                    .sessions
                    .iter()
                    .filter(|x| x.strategy == s.strategy)
                    .filter_map(|x| x.improvement)
                    .collect();
                (s.strategy.clone(), values)
            })
            .filter(|(_, v)| !v.is_empty())
            .unzip()
    }
}

/// The largest round makespan [`analyze`] accepts, seconds (about 30 million
/// years): sums and squares of makespans then stay far from overflow.
pub const MAX_MAKESPAN: f64 = 1e15;

/// Analyses a study's rows (module documentation); errors name the row (from 1)
/// for rows that break the rules of [`parse_study_csv`], and the session and
/// round of a makespan above [`MAX_MAKESPAN`].
pub fn analyze(rows: &[StudyRow]) -> Result<StudyAnalysis, InputError> {
    if rows.is_empty() {
        return Err(InputError::Invalid {
            place: "rows".into(),
            message: "a study needs at least one row".into(),
        });
    }
    check_rows(rows, &|i| format!("row {}", i + 1))?;
    let makespan_from = if rows[0].finish.is_some() {
        MakespanSource::Finish
    } else {
        MakespanSource::Durations
    };

    // Sessions in order of first appearance, each with its rounds' jobs.
    let mut session_index: HashMap<&str, usize> = HashMap::new();
    let mut grouped: Vec<(&StudyRow, BTreeMap<u32, Vec<&StudyRow>>)> = Vec::new();
    for row in rows {
        let s = *session_index
            .entry(row.session.as_str())
            .or_insert_with(|| {
                grouped.push((row, BTreeMap::new()));
                grouped.len() - 1
            });
        grouped[s].1.entry(row.round).or_default().push(row);
    }
    let mut sessions: Vec<SessionResult> = Vec::with_capacity(grouped.len());
    for (first_row, rounds) in &grouped {
        let mut made = Vec::with_capacity(rounds.len());
        for (&round, jobs) in rounds {
            let m = makespan(jobs);
            if m > MAX_MAKESPAN {
                return Err(InputError::OutOfRange {
                    place: format!("session `{}`, round {round}, makespan", first_row.session),
                    value: m,
                    expected: format!(
                        "a round's makespan must be at most {MAX_MAKESPAN:e} s to be analysed"
                    ),
                });
            }
            made.push(RoundMakespan {
                round,
                makespan: m,
                jobs: jobs.len(),
            });
        }
        sessions.push({
            let rounds = made;
            let pairs: HashSet<(&str, &str)> = rows
                .iter()
                .filter(|r| r.session == first_row.session)
                .map(|r| (r.agent.as_str(), r.task.as_str()))
                .collect();
            let (first, last) = (rounds[0].makespan, rounds[rounds.len() - 1].makespan);
            SessionResult {
                session: first_row.session.clone(),
                strategy: first_row.strategy.clone(),
                improvement: (rounds.len() >= 2).then(|| improvement_percent(first, last)),
                improvement_s: (rounds.len() >= 2).then_some(first - last),
                first,
                last,
                rounds,
                pairs: pairs.len(),
            }
        });
    }

    // Strategies in order of first appearance.
    let mut names: Vec<&str> = Vec::new();
    for s in &sessions {
        if !names.contains(&s.strategy.as_str()) {
            names.push(&s.strategy);
        }
    }
    let of_strategy = |name: &str| -> Vec<&SessionResult> {
        sessions.iter().filter(|s| s.strategy == name).collect()
    };
    let improvements: Vec<Vec<f64>> = names
        .iter()
        .map(|name| {
            of_strategy(name)
                .iter()
                .filter_map(|s| s.improvement)
                .collect()
        })
        .collect();
    let strategies: Vec<StrategyResult> = names
        .iter()
        .zip(&improvements)
        .map(|(name, improvement)| {
            let mine = of_strategy(name);
            let mut by_round: BTreeMap<u32, Vec<f64>> = BTreeMap::new();
            for s in &mine {
                for r in &s.rounds {
                    by_round.entry(r.round).or_default().push(r.makespan);
                }
            }
            StrategyResult {
                strategy: name.to_string(),
                sessions: mine.len(),
                by_round: by_round
                    .into_iter()
                    .map(|(round, makespans)| RoundSummary {
                        round,
                        sessions: makespans.len(),
                        mean: stats::mean(&makespans),
                        sd: stats::sample_sd(&makespans),
                    })
                    .collect(),
                improvement: Summary::of(improvement),
                improvement_s: Summary::of(
                    &mine
                        .iter()
                        .filter_map(|s| s.improvement_s)
                        .collect::<Vec<_>>(),
                ),
                mean_pairs: stats::mean(&mine.iter().map(|s| s.pairs as f64).collect::<Vec<_>>()),
            }
        })
        .collect();

    let (kruskal_wallis, dunn) = rank_tests(&names, &improvements);
    Ok(StudyAnalysis {
        rows: rows.len(),
        makespan_from,
        residual_normality: residual_normality(&improvements),
        kruskal_wallis,
        dunn,
        sessions,
        strategies,
    })
}

/// "Every session's improvement is the same" and the like, for a test that failed.
fn reason(error: &StatsError, values: &str) -> String {
    match error {
        StatsError::AllEqual { .. } => format!("not computed: all {values} are equal"),
        other => format!("not computed: {other}"),
    }
}

fn residual_normality(improvements: &[Vec<f64>]) -> Outcome<ShapiroWilk> {
    let residuals: Vec<f64> = improvements
        .iter()
        .filter(|v| !v.is_empty())
        .flat_map(|v| {
            let m = stats::mean(v);
            v.iter().map(move |x| x - m)
        })
        .collect();
    if residuals.len() < stats::SHAPIRO_WILK_MIN {
        return Outcome::absent(format!(
            "not computed: the Shapiro-Wilk test needs at least {} sessions of two or more \
             rounds, found {}",
            stats::SHAPIRO_WILK_MIN,
            residuals.len()
        ));
    }
    // Residuals at rounding level (every session as its strategy's mean) are zero.
    let scale = improvements
        .iter()
        .flatten()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let largest = residuals.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if largest <= 1e-9 * scale {
        return Outcome::absent(
            "not computed: every residual is 0 (each session improved exactly as its strategy's \
             mean)",
        );
    }
    match stats::shapiro_wilk(&residuals) {
        Ok(result) => Outcome::computed(result),
        Err(e) => Outcome::absent(reason(&e, "residuals")),
    }
}

fn rank_tests(
    names: &[&str],
    improvements: &[Vec<f64>],
) -> (Outcome<KruskalWallis>, Outcome<Vec<StrategyPair>>) {
    let tested: Vec<(usize, &[f64])> = improvements
        .iter()
        .enumerate()
        .filter(|(_, v)| !v.is_empty())
        .map(|(i, v)| (i, v.as_slice()))
        .collect();
    if tested.len() < 2 {
        let why = format!(
            "not computed: comparing strategies needs at least 2 with a session of two or more \
             rounds, found {}",
            tested.len()
        );
        return (Outcome::absent(why.clone()), Outcome::absent(why));
    }
    let groups: Vec<&[f64]> = tested.iter().map(|(_, v)| *v).collect();
    let kw = match stats::kruskal_wallis(&groups) {
        Ok(result) => Outcome::computed(result),
        Err(e) => Outcome::absent(reason(&e, "improvements")),
    };
    let dunn = match stats::dunn(&groups) {
        Ok(pairs) => Outcome::computed(
            pairs
                .into_iter()
                .map(|pair| StrategyPair {
                    a: names[tested[pair.a].0].to_string(),
                    b: names[tested[pair.b].0].to_string(),
                    z: pair.z,
                    p: pair.p,
                    p_holm: pair.p_holm,
                })
                .collect(),
        ),
        Err(e) => Outcome::absent(reason(&e, "improvements")),
    };
    (kw, dunn)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "session,strategy,round,agent,task,duration\n";

    fn row(session: &str, strategy: &str, round: u32, agent: &str, task: &str, d: f64) -> StudyRow {
        StudyRow {
            session: session.into(),
            strategy: strategy.into(),
            round,
            agent: agent.into(),
            task: task.into(),
            duration: d,
            finish: None,
        }
    }

    fn message<T: std::fmt::Debug>(result: Result<T, InputError>) -> String {
        result.unwrap_err().to_string()
    }

    #[test]
    fn rows_are_parsed_in_any_column_order_with_quotes() {
        let rows = parse_study_csv(
            "Round,Session,Strategy,Agent,Task,Duration,Finish\r\n\
             1,\"team, one\",exploit,ann,weld,10.5,10.5\n\n\
             1,\"team, one\",exploit,\"bo \"\"b\"\"\",cut,4,14.5\n",
        )
        .unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].session, "team, one");
        assert_eq!(rows[0].round, 1);
        assert_eq!(rows[0].finish, Some(10.5));
        assert_eq!(rows[1].agent, "bo \"b\"");
        assert_eq!(rows[1].duration, 4.0);
    }

    #[test]
    fn bad_rows_are_named_by_line() {
        let h = HEADER;
        let ok = "s,e,1,a,t,5\n";
        for (text, expected) in [
            ("", "empty"),
            (
                "session,strategy,round,agent,task\n",
                "line 1: the header has no column `duration`",
            ),
            (
                "session,strategy,round,agent,task,duration,colour\n",
                "line 1: unknown column `colour`",
            ),
            (
                "session,strategy,round,agent,task,duration,round\n",
                "line 1: column `round` appears twice",
            ),
            (h, "line 1: the file has a header but no rows"),
            (
                &format!("{h}{ok}s,e,1,a,t\n") as &str,
                "line 3: expected 6 fields",
            ),
            (
                &format!("{h}{ok}s,e,0,a,t,5\n"),
                "line 3: round `0` is not a whole number >= 1",
            ),
            (
                &format!("{h}s,e,1.5,a,t,5\n"),
                "line 2: round `1.5` is not a whole number",
            ),
            (&format!("{h}s,e,-1,a,t,5\n"), "line 2: round `-1`"),
            (
                &format!("{h}s,e,1,a,t,five\n"),
                "line 2: duration `five` is not a number",
            ),
            (
                &format!("{h}\n{ok}s,e,1,a,t,0\n"),
                "line 4, duration: 0 is out of range",
            ),
            (
                &format!("{h}s,e,1,a,t,-2\n"),
                "line 2, duration: -2 is out of range",
            ),
            (
                &format!("{h}s,e,1,a,t,inf\n"),
                "line 2, duration: inf is out of range",
            ),
            (&format!("{h}s,e,1,a,t,NaN\n"), "line 2, duration"),
            (&format!("{h},e,1,a,t,5\n"), "line 2: the session is empty"),
            (&format!("{h}s,e,1,,t,5\n"), "line 2: the agent is empty"),
            (
                &format!("{h}{ok}s,explore,2,a,t,5\n"),
                "line 3: session `s` has strategy `explore` here but `e` at line 2",
            ),
            (
                &format!("{h}s,e,1,a,\"t,5\n"),
                "line 2: a quoted field is not closed",
            ),
        ] {
            let m = message(parse_study_csv(text));
            assert!(m.contains(expected), "{text:?}: {m}");
        }
        let hf = "session,strategy,round,agent,task,duration,finish\n";
        for (text, expected) in [
            (
                &format!("{hf}s,e,1,a,t,5,5\ns,e,1,b,t,5,\n") as &str,
                "line 3: no finish, but line 2 has one",
            ),
            (
                &format!("{hf}s,e,1,a,t,5,\ns,e,1,b,t,5,9\n"),
                "line 3: a finish, but line 2 has none",
            ),
            (
                &format!("{hf}s,e,1,a,t,5,4\n"),
                "line 2, finish: 4 is out of range",
            ),
            (
                &format!("{hf}s,e,1,a,t,5,soon\n"),
                "line 2: finish `soon` is not a number",
            ),
        ] {
            let m = message(parse_study_csv(text));
            assert!(m.contains(expected), "{text:?}: {m}");
        }
        // An empty finish column is no finish at all.
        let rows = parse_study_csv(&format!("{hf}s,e,1,a,t,5,\n")).unwrap();
        assert_eq!(rows[0].finish, None);
    }

    #[test]
    fn written_rows_read_back() {
        let mut rows = vec![
            row(
                "team, \"one\"",
                "explore-exploit",
                1,
                " ann ",
                "build-car",
                95.2,
            ),
            row("two\nlines", "exploit", 3, "bob", "t", 1e-7),
            row("s", "exploit", 1, "bob", "t", 123456789.125),
        ];
        assert_eq!(parse_study_csv(&write_study_csv(&rows)).unwrap(), rows);
        for (r, f) in rows.iter_mut().zip([100.0, 1.0, 2e8]) {
            r.finish = Some(f);
        }
        let text = write_study_csv(&rows);
        assert!(text.starts_with("session,strategy,round,agent,task,duration,finish\n"));
        assert_eq!(parse_study_csv(&text).unwrap(), rows);
    }

    #[test]
    fn makespans_from_durations_or_finishes() {
        let a = row("s", "e", 1, "ann", "weld", 30.0);
        let b = row("s", "e", 1, "ann", "cut", 20.0);
        let c = row("s", "e", 1, "bob", "fetch", 45.0);
        // ann 30 + 20 = 50 beats bob's 45.
        assert_eq!(makespan(&[&a, &b, &c]), 50.0);
        let with = |r: &StudyRow, f: f64| StudyRow {
            finish: Some(f),
            ..r.clone()
        };
        // bob waited: his fetch finished at 70.
        let (a, b, c) = (with(&a, 30.0), with(&b, 50.0), with(&c, 70.0));
        assert_eq!(makespan(&[&a, &b, &c]), 70.0);
        assert_eq!(makespan(&[]), 0.0);
    }

    /// Two strategies, three sessions each, two agents, rounds 1 to 3.
    fn study() -> Vec<StudyRow> {
        let mut rows = Vec::new();
        // (session, strategy, round makespans); ann's job sets the makespan, bob's is short.
        let sessions = [
            ("e1", "explore", [100.0, 90.0, 70.0]),
            ("e2", "explore", [110.0, 95.0, 80.0]),
            ("e3", "explore", [120.0, 100.0, 85.0]),
            ("x1", "exploit", [100.0, 95.0, 92.0]),
            ("x2", "exploit", [104.0, 100.0, 100.0]),
            ("x3", "exploit", [98.0, 97.0, 96.0]),
        ];
        for (session, strategy, makespans) in sessions {
            for (r, m) in makespans.iter().enumerate() {
                let round = r as u32 + 1;
                // Explore sessions swap tasks in round 2: a third and fourth pair.
                let (ta, tb) = if strategy == "explore" && round == 2 {
                    ("cut", "weld")
                } else {
                    ("weld", "cut")
                };
                rows.push(row(session, strategy, round, "ann", ta, *m));
                rows.push(row(session, strategy, round, "bob", tb, 10.0));
            }
        }
        rows
    }

    #[test]
    fn analysis_matches_a_hand_computation() {
        let a = analyze(&study()).unwrap();
        assert_eq!(a.rows, 36);
        assert_eq!(a.makespan_from, MakespanSource::Durations);
        assert_eq!(a.sessions.len(), 6);
        let e1 = &a.sessions[0];
        assert_eq!(
            (e1.first, e1.last, e1.improvement_s, e1.improvement),
            (100.0, 70.0, Some(30.0), Some(30.0))
        );
        // e2: 110 s to 80 s, 30 s and 300/11 percent.
        assert!((a.sessions[1].improvement.unwrap() - 300.0 / 11.0).abs() < 1e-12);
        assert_eq!(e1.pairs, 4);
        assert_eq!(a.sessions[3].pairs, 2);
        assert_eq!(a.strategies.len(), 2);
        let explore = &a.strategies[0];
        assert_eq!(explore.strategy, "explore");
        assert_eq!(explore.sessions, 3);
        // Round 1: 100, 110, 120: mean 110, sd 10.
        assert_eq!(explore.by_round[0].round, 1);
        assert_eq!(explore.by_round[0].mean, 110.0);
        assert!((explore.by_round[0].sd.unwrap() - 10.0).abs() < 1e-12);
        // Improvements in seconds 30, 30, 35 and 8, 4, 2.
        let imp = explore.improvement_s.unwrap();
        assert_eq!((imp.n, imp.median), (3, 30.0));
        assert!((imp.mean - 95.0 / 3.0).abs() < 1e-12);
        let exploit = a.strategies[1].improvement_s.unwrap();
        assert!((exploit.mean - 14.0 / 3.0).abs() < 1e-12);
        assert_eq!(exploit.median, 4.0);
        // In percent: 30, 300/11, 35/1.2 and 8, 400/104, 200/98.
        let percent = [
            [30.0, 300.0 / 11.0, 35.0 / 1.2],
            [8.0, 400.0 / 104.0, 200.0 / 98.0],
        ];
        for (s, p) in a.strategies.iter().zip(&percent) {
            let imp = s.improvement.unwrap();
            assert!((imp.mean - stats::mean(p)).abs() < 1e-12, "{imp:?}");
            assert!((imp.median - stats::median(p)).abs() < 1e-12, "{imp:?}");
        }
        assert_eq!(a.strategies[0].mean_pairs, 4.0);
        assert_eq!(a.strategies[1].mean_pairs, 2.0);

        // Kruskal-Wallis by hand, on the percentages: explore's ranks 4, 5, 6,
        // exploit's 1, 2, 3 (no ties, where the seconds tie at 30).
        // H = 12 / 42 (15^2 / 3 + 6^2 / 3) - 21 = 27 / 7.
        let kw = a.kruskal_wallis.result.unwrap();
        assert_eq!((kw.n, kw.df), (6, 1));
        assert!((kw.h - 27.0 / 7.0).abs() < 1e-12, "{kw:?}");
        assert!((kw.p - libm::erfc((kw.h / 2.0).sqrt())).abs() < 1e-12);
        // Dunn: mean ranks 5 and 2, variance 42 / 12 = 3.5, se sqrt(3.5 * 2 / 3).
        let dunn = a.dunn.result.unwrap();
        assert_eq!(dunn.len(), 1);
        assert_eq!(
            (dunn[0].a.as_str(), dunn[0].b.as_str()),
            ("explore", "exploit")
        );
        assert!((dunn[0].z - 3.0 / (3.5f64 * 2.0 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(dunn[0].p, dunn[0].p_holm);
        // Residuals: each percentage minus its strategy's mean.
        let sw = a.residual_normality.result.unwrap();
        assert_eq!(sw.n, 6);
        let residuals: Vec<f64> = percent
            .iter()
            .flat_map(|p| p.iter().map(|x| x - stats::mean(p)))
            .collect();
        let direct = stats::shapiro_wilk(&residuals).unwrap();
        assert!((sw.w - direct.w).abs() < 1e-12 && (sw.p - direct.p).abs() < 1e-12);
        assert!(a.residual_normality.reason.is_none());
    }

    #[test]
    fn tests_are_absent_with_a_reason_when_there_is_too_little() {
        // One session of one strategy: no improvement anywhere else.
        let rows: Vec<StudyRow> = study().into_iter().filter(|r| r.session == "e1").collect();
        let a = analyze(&rows).unwrap();
        assert!(a.kruskal_wallis.result.is_none());
        let why = a.kruskal_wallis.reason.unwrap();
        assert!(
            why.contains("at least 2") && why.contains("found 1"),
            "{why}"
        );
        assert!(a.dunn.reason.is_some());
        let why = a.residual_normality.reason.unwrap();
        assert!(
            why.contains("at least 3 sessions") && why.contains("found 1"),
            "{why}"
        );

        // One round each: no improvements at all.
        let rows: Vec<StudyRow> = study().into_iter().filter(|r| r.round == 1).collect();
        let a = analyze(&rows).unwrap();
        assert!(a.sessions.iter().all(|s| s.improvement.is_none()));
        assert!(a.strategies.iter().all(|s| s.improvement.is_none()));
        assert!(a.kruskal_wallis.reason.unwrap().contains("found 0"));

        // Every session improved by the same amount: nothing to rank, residuals 0.
        let mut rows = Vec::new();
        for (s, strategy) in [("a", "x"), ("b", "x"), ("c", "y"), ("d", "y")] {
            rows.push(row(s, strategy, 1, "ann", "t", 50.0));
            rows.push(row(s, strategy, 2, "ann", "t", 40.0));
        }
        let a = analyze(&rows).unwrap();
        assert!(
            a.kruskal_wallis
                .reason
                .as_ref()
                .unwrap()
                .contains("all improvements are equal")
        );
        assert!(a.dunn.reason.is_some());
        assert!(
            a.residual_normality
                .reason
                .as_ref()
                .unwrap()
                .contains("every residual is 0")
        );
        // And the JSON says so.
        let json = serde_json::to_value(&a).unwrap();
        assert!(json["kruskal_wallis"]["result"].is_null());
        assert!(json["kruskal_wallis"]["reason"].is_string());
    }

    #[test]
    fn analyze_checks_rows_it_is_given() {
        assert!(message(analyze(&[])).contains("at least one row"));
        let mut rows = study();
        rows[5].duration = f64::NAN;
        assert!(message(analyze(&rows)).starts_with("row 6, duration"));
        let mut rows = study();
        rows[7].strategy = "other".into();
        let m = message(analyze(&rows));
        assert!(
            m.contains("row 8: session `e2` has strategy `other` here but `explore` at row 7"),
            "{m}"
        );
        let mut rows = study();
        rows[0].finish = Some(200.0);
        assert!(message(analyze(&rows)).starts_with("row 2: no finish, but row 1 has one"));
    }

    #[test]
    fn sessions_csv_has_one_row_per_session() {
        let mut rows = study();
        rows.push(row("only, one", "exploit", 1, "ann", "t", 5.0));
        let csv = sessions_csv(&analyze(&rows).unwrap());
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 8);
        assert_eq!(
            lines[0],
            "session,strategy,first,last,improvement,improvement_s,pairs"
        );
        assert_eq!(lines[1], "e1,explore,100,70,30,30,4");
        // 30 / 110 of 100 percent, to the millionth.
        assert_eq!(lines[2], "e2,explore,110,80,27.272727,30,4");
        assert_eq!(lines[7], "\"only, one\",exploit,5,5,,,1");
    }

    #[test]
    fn absurd_makespans_are_rejected_not_overflowed() {
        let rows = vec![
            row("s", "e", 1, "ann", "t", 1e308),
            row("s", "e", 1, "ann", "t", 1e308),
            row("s", "e", 2, "ann", "t", 5.0),
        ];
        let m = message(analyze(&rows));
        assert!(
            m.starts_with("session `s`, round 1, makespan: inf is out of range"),
            "{m}"
        );
    }

    #[test]
    fn finishes_set_the_makespan() {
        let mut rows = Vec::new();
        for (round, finishes) in [(1, [40.0, 100.0]), (2, [40.0, 60.0])] {
            for (agent, f) in ["ann", "bob"].iter().zip(finishes) {
                rows.push(StudyRow {
                    finish: Some(f),
                    ..row("s", "e", round, agent, "t", 30.0)
                });
            }
        }
        let a = analyze(&rows).unwrap();
        assert_eq!(a.makespan_from, MakespanSource::Finish);
        assert_eq!(a.sessions[0].improvement_s, Some(40.0));
        assert_eq!(a.sessions[0].improvement, Some(40.0));
        assert_eq!(a.strategies[0].by_round[1].sd, None);
    }
}
