//! The post-session questionnaire: eighteen statements, each answered on a
//! seven-point agreement scale (1 strongly disagree to 7 strongly agree), and
//! the three scale scores the study reports: fluency of the team's work, trust
//! in the robot's schedules, and difficulty of the work.
//!
//! The instrument follows the paper's: eighteen items, items 4 and 13 worded
//! against their scale and so reverse-scaled (an answer `a` counts as `8 - a`).
//! A scale's score is the mean of its items after reversal, so it stays on the
//! 1 to 7 scale of the answers and scales of different lengths compare. The
//! wording here is this project's; [`ITEMS`] is the one place it lives, so a
//! lab that needs other wording changes the text, not the scoring.
//!
//! ```
//! use proficio::survey::{Answers, Scale, score};
//!
//! let answers = Answers::new(vec![6; 18])?;
//! let scores = score(&answers);
//! // Item 4 (fluency) and item 13 (trust) are reversed: 6 counts as 2.
//! assert!((scores.of(Scale::Fluency) - (7.0 * 6.0 + 2.0) / 8.0).abs() < 1e-12);
//! assert!((scores.of(Scale::Difficulty) - 6.0).abs() < 1e-12);
//! # Ok::<(), proficio::survey::SurveyError>(())
//! ```

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use crate::csv::line_error;
use crate::error::InputError;

pub mod synthetic;

/// The number of items.
pub const ITEM_COUNT: usize = 18;

/// The lowest and highest answer.
pub const ANSWER_RANGE: (u8, u8) = (1, 7);

/// What a scale measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scale {
    /// How fluently the team worked together.
    Fluency,
    /// How far the person trusted the robot's schedules.
    Trust,
    /// How hard the work was (higher is harder).
    Difficulty,
}

impl Scale {
    /// Every scale, in the order of the export's columns.
    pub const ALL: [Scale; 3] = [Scale::Fluency, Scale::Trust, Scale::Difficulty];

    /// The scale's name in files (`fluency`, `trust`, `difficulty`).
    pub fn as_str(self) -> &'static str {
        match self {
            Scale::Fluency => "fluency",
            Scale::Trust => "trust",
            Scale::Difficulty => "difficulty",
        }
    }
}

/// One statement of the questionnaire.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Item {
    /// Its number, from 1.
    pub number: usize,
    /// The scale it belongs to.
    pub scale: Scale,
    /// Whether agreement counts against the scale (`8 - answer`).
    pub reversed: bool,
    /// The statement shown to the person.
    pub text: &'static str,
}

const fn item(number: usize, scale: Scale, reversed: bool, text: &'static str) -> Item {
    Item {
        number,
        scale,
        reversed,
        text,
    }
}

/// The eighteen items, in the order they are asked and answered.
pub const ITEMS: [Item; ITEM_COUNT] = [
    item(
        1,
        Scale::Fluency,
        false,
        "The robot and I worked together fluently.",
    ),
    item(
        2,
        Scale::Fluency,
        false,
        "The team worked fluently together.",
    ),
    item(
        3,
        Scale::Fluency,
        false,
        "The team's fluency improved over the rounds.",
    ),
    item(
        4,
        Scale::Fluency,
        true,
        "I often had to wait for the robot or my teammate.",
    ),
    item(
        5,
        Scale::Fluency,
        false,
        "The schedule let each of us work at our own pace.",
    ),
    item(
        6,
        Scale::Fluency,
        false,
        "The robot contributed to the fluency of the work.",
    ),
    item(
        7,
        Scale::Fluency,
        false,
        "The team finished the rounds efficiently.",
    ),
    item(
        8,
        Scale::Fluency,
        false,
        "The robot was committed to the team's success.",
    ),
    item(
        9,
        Scale::Trust,
        false,
        "I trusted the robot to plan the work.",
    ),
    item(
        10,
        Scale::Trust,
        false,
        "The robot's schedules made good use of my skills.",
    ),
    item(
        11,
        Scale::Trust,
        false,
        "The robot understood how fast each of us worked.",
    ),
    item(
        12,
        Scale::Trust,
        false,
        "I would work with this robot again.",
    ),
    item(
        13,
        Scale::Trust,
        true,
        "I would rather have planned the work myself.",
    ),
    item(
        14,
        Scale::Trust,
        false,
        "The robot's reasons for its schedules made sense to me.",
    ),
    item(
        15,
        Scale::Difficulty,
        false,
        "The tasks were hard to learn.",
    ),
    item(
        16,
        Scale::Difficulty,
        false,
        "The work was mentally demanding.",
    ),
    item(
        17,
        Scale::Difficulty,
        false,
        "I had to hurry to keep up with the schedule.",
    ),
    item(
        18,
        Scale::Difficulty,
        false,
        "Switching between tasks was difficult.",
    ),
];

/// What is wrong with a set of answers.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SurveyError {
    /// Not one answer per item.
    #[error("answers: expected {ITEM_COUNT} answers (one per item), found {0}")]
    Count(usize),
    /// An answer outside 1 to 7 (`item` from 1).
    #[error("answers[{index}] (item {item}): {value} is out of range: 1 to 7")]
    Range {
        /// The answer's place in the list, from 0.
        index: usize,
        /// The item's number, from 1.
        item: usize,
        /// The answer given.
        value: i64,
    },
}

/// One person's answers, checked: one per item, each 1 to 7.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "Vec<i64>", into = "Vec<i64>")]
pub struct Answers(Vec<u8>);

impl Answers {
    /// Checks `answers` (in item order).
    pub fn new(answers: Vec<i64>) -> Result<Answers, SurveyError> {
        if answers.len() != ITEM_COUNT {
            return Err(SurveyError::Count(answers.len()));
        }
        let (low, high) = ANSWER_RANGE;
        answers
            .iter()
            .enumerate()
            .map(|(index, &value)| {
                if (i64::from(low)..=i64::from(high)).contains(&value) {
                    Ok(value as u8)
                } else {
                    Err(SurveyError::Range {
                        index,
                        item: index + 1,
                        value,
                    })
                }
            })
            .collect::<Result<Vec<u8>, _>>()
            .map(Answers)
    }

    /// The answers in item order.
    pub fn as_slice(&self) -> &[u8] {
        &self.0
    }
}

impl TryFrom<Vec<i64>> for Answers {
    type Error = SurveyError;
    fn try_from(answers: Vec<i64>) -> Result<Self, Self::Error> {
        Answers::new(answers)
    }
}

impl From<Answers> for Vec<i64> {
    fn from(answers: Answers) -> Self {
        answers.0.into_iter().map(i64::from).collect()
    }
}

/// The answer to `item` as it counts for its scale (reversed items flipped).
pub fn scored_answer(item: &Item, answer: u8) -> f64 {
    let (low, high) = ANSWER_RANGE;
    if item.reversed {
        f64::from(low + high - answer)
    } else {
        f64::from(answer)
    }
}

/// A person's three scale scores, each on the answers' 1 to 7 scale.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Scores {
    /// Fluency of the team's work.
    pub fluency: f64,
    /// Trust in the robot's schedules.
    pub trust: f64,
    /// Difficulty of the work (higher is harder).
    pub difficulty: f64,
}

impl Scores {
    /// The score of `scale`.
    pub fn of(&self, scale: Scale) -> f64 {
        match scale {
            Scale::Fluency => self.fluency,
            Scale::Trust => self.trust,
            Scale::Difficulty => self.difficulty,
        }
    }
}

/// The mean of `scale`'s items after reversal.
pub fn scale_score(answers: &Answers, scale: Scale) -> f64 {
    let (sum, count) = ITEMS
        .iter()
        .zip(answers.as_slice())
        .filter(|(item, _)| item.scale == scale)
        .fold((0.0, 0usize), |(sum, count), (item, &answer)| {
            (sum + scored_answer(item, answer), count + 1)
        });
    sum / count as f64
}

/// All three scale scores.
pub fn score(answers: &Answers) -> Scores {
    Scores {
        fluency: scale_score(answers, Scale::Fluency),
        trust: scale_score(answers, Scale::Trust),
        difficulty: scale_score(answers, Scale::Difficulty),
    }
}

/// One person's questionnaire in a session, for the survey export.
#[derive(Clone, Debug, PartialEq)]
pub struct SurveyRow {
    /// The session's label (as in the study file).
    pub session: String,
    /// The session's strategy.
    pub strategy: String,
    /// The person (an agent id of the session's problem).
    pub person: String,
    /// The answers.
    pub answers: Answers,
}

/// The survey export: a header, then one row per person with the session,
/// strategy, person, the three scale scores (four decimals) and the eighteen
/// raw answers (`q1` to `q18`), fields quoted as in the study file.
pub fn write_survey_csv(rows: &[SurveyRow]) -> String {
    let mut out = String::from("session,strategy,person");
    for scale in Scale::ALL {
        out.push(',');
        out.push_str(scale.as_str());
    }
    for item in &ITEMS {
        out.push_str(&format!(",q{}", item.number));
    }
    out.push('\n');
    for row in rows {
        let scores = score(&row.answers);
        out.push_str(&crate::csv::field(&row.session));
        out.push(',');
        out.push_str(&crate::csv::field(&row.strategy));
        out.push(',');
        out.push_str(&crate::csv::field(&row.person));
        for scale in Scale::ALL {
            out.push_str(&format!(",{:.4}", scores.of(scale)));
        }
        for answer in row.answers.as_slice() {
            out.push_str(&format!(",{answer}"));
        }
        out.push('\n');
    }
    out
}

/// One person's scale scores as a survey file gives them (the input of the
/// questionnaire analysis).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScoredRow {
    /// The session's label, as in the study file.
    pub session: String,
    /// The session's strategy.
    pub strategy: String,
    /// The person.
    pub person: String,
    /// The three scale scores.
    pub scores: Scores,
    /// The line of the file it came from (0 when not from a file).
    pub line: usize,
}

/// The columns a survey file must have, in the order [`write_survey_csv`]
/// writes them; `q1` to `q18` may follow.
pub const SURVEY_COLUMNS: [&str; 6] = [
    "session",
    "strategy",
    "person",
    "fluency",
    "trust",
    "difficulty",
];

/// Parses a survey file (the console's export, [`write_survey_csv`]): the
/// header names [`SURVEY_COLUMNS`] in any order (case-insensitive),
/// optionally followed by the item columns `q1` to `q18`, which are read as
/// answers 1 to 7 but not re-scored (the scores given are what is analysed,
/// so that a lab's own scoring stands). Scores are numbers from 1 to 7; a
/// person answers once per session; a session has one strategy. Every error
/// names the line.
pub fn parse_survey_csv(text: &str) -> Result<Vec<ScoredRow>, InputError> {
    let records = crate::csv::records(text)?;
    let Some((header, records)) = records.split_first() else {
        return Err(line_error(
            1,
            format!(
                "the file is empty (expected the header `{}`)",
                SURVEY_COLUMNS.join(",")
            ),
        ));
    };
    let is_item = |name: &str| {
        name.strip_prefix('q')
            .and_then(|n| n.parse::<usize>().ok())
            .is_some_and(|n| (1..=ITEM_COUNT).contains(&n))
    };
    let index = crate::csv::header_index(
        header,
        &|name| SURVEY_COLUMNS.contains(&name) || is_item(name),
        &SURVEY_COLUMNS,
        &format!(
            "the columns are {} and optionally q1 to q{ITEM_COUNT}",
            SURVEY_COLUMNS.join(",")
        ),
    )?;
    let mut rows = Vec::with_capacity(records.len());
    let mut seen: HashMap<(String, String), usize> = HashMap::new();
    let mut strategy_of: HashMap<String, (String, usize)> = HashMap::new();
    let (low, high) = ANSWER_RANGE;
    for record in records {
        record.check_width(header)?;
        let (line, fields) = (record.line, &record.fields);
        let text = |name: &str| fields[index[name]].clone();
        for name in ["session", "strategy", "person"] {
            if text(name).is_empty() {
                return Err(line_error(line, format!("the {name} is empty")));
            }
        }
        let score = |scale: Scale| -> Result<f64, InputError> {
            let raw = &fields[index[scale.as_str()]];
            match raw.parse::<f64>() {
                Ok(v) if (f64::from(low)..=f64::from(high)).contains(&v) => Ok(v),
                _ => Err(line_error(
                    line,
                    format!(
                        "{} `{raw}` is not a score from {low} to {high}",
                        scale.as_str()
                    ),
                )),
            }
        };
        let scores = Scores {
            fluency: score(Scale::Fluency)?,
            trust: score(Scale::Trust)?,
            difficulty: score(Scale::Difficulty)?,
        };
        for n in 1..=ITEM_COUNT {
            if let Some(&column) = index.get(&format!("q{n}")) {
                let raw = &fields[column];
                if !raw.is_empty() && !raw.parse::<u8>().is_ok_and(|a| (low..=high).contains(&a)) {
                    return Err(line_error(
                        line,
                        format!("q{n} `{raw}` is not an answer from {low} to {high}"),
                    ));
                }
            }
        }
        let (session, person, strategy) = (text("session"), text("person"), text("strategy"));
        if let Some(first) = seen.insert((session.clone(), person.clone()), line) {
            return Err(line_error(
                line,
                format!("`{person}` answered for session `{session}` already, at line {first}"),
            ));
        }
        let (known, first) = strategy_of
            .entry(session.clone())
            .or_insert((strategy.clone(), line))
            .clone();
        if known != strategy {
            return Err(line_error(
                line,
                format!(
                    "session `{session}` has strategy `{strategy}` here but `{known}` at line \
                     {first}"
                ),
            ));
        }
        rows.push(ScoredRow {
            session,
            strategy,
            person,
            scores,
            line,
        });
    }
    if rows.is_empty() {
        return Err(line_error(header.line, "the file has a header but no rows"));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn items_are_numbered_in_order_and_only_4_and_13_are_reversed() {
        for (i, item) in ITEMS.iter().enumerate() {
            assert_eq!(item.number, i + 1);
            assert_eq!(item.reversed, item.number == 4 || item.number == 13);
        }
        for scale in Scale::ALL {
            assert!(ITEMS.iter().any(|item| item.scale == scale));
        }
    }

    #[test]
    fn reversed_items_count_against_their_scale() {
        // Everything 7 except the reversed items at 1: the strongest
        // agreement, so every scale scores 7.
        let mut raw = vec![7; ITEM_COUNT];
        raw[3] = 1;
        raw[12] = 1;
        let scores = score(&Answers::new(raw).unwrap());
        assert_eq!(scores.fluency, 7.0);
        assert_eq!(scores.trust, 7.0);
        assert_eq!(scores.difficulty, 7.0);
        // Flipping only item 4 to 7 lowers fluency by 6/8 and nothing else.
        let mut raw = vec![7; ITEM_COUNT];
        raw[12] = 1;
        let scores = score(&Answers::new(raw).unwrap());
        assert_eq!(scores.fluency, 7.0 - 6.0 / 8.0);
        assert_eq!(scores.trust, 7.0);
    }

    #[test]
    fn answers_outside_the_scale_or_miscounted_are_refused() {
        assert_eq!(Answers::new(vec![4; 17]), Err(SurveyError::Count(17)));
        let mut raw = vec![4; ITEM_COUNT];
        raw[5] = 8;
        let error = Answers::new(raw).unwrap_err();
        assert_eq!(
            error.to_string(),
            "answers[5] (item 6): 8 is out of range: 1 to 7"
        );
        let mut raw = vec![4; ITEM_COUNT];
        raw[0] = 0;
        assert!(Answers::new(raw).is_err());
        let parsed: Result<Answers, _> = serde_json::from_str("[1,2,3]");
        assert!(parsed.is_err());
    }

    #[test]
    fn the_export_has_scores_then_raw_answers() {
        let rows = [SurveyRow {
            session: "3 pilot, day 1".into(),
            strategy: "exploit".into(),
            person: "alex".into(),
            answers: Answers::new((0..ITEM_COUNT as i64).map(|i| i % 7 + 1).collect()).unwrap(),
        }];
        let text = write_survey_csv(&rows);
        let mut lines = text.lines();
        let header = lines.next().unwrap();
        assert!(header.starts_with("session,strategy,person,fluency,trust,difficulty,q1,"));
        assert!(header.ends_with(",q18"));
        let row = lines.next().unwrap();
        assert!(row.starts_with("\"3 pilot, day 1\",exploit,alex,"), "{row}");
        assert_eq!(row.split(',').count(), 3 + 1 + 3 + ITEM_COUNT);
        assert!(lines.next().is_none());
        // And it reads back, with the scores it wrote.
        let read = parse_survey_csv(&text).unwrap();
        assert_eq!(read.len(), 1);
        assert_eq!(read[0].session, "3 pilot, day 1");
        let scores = score(&rows[0].answers);
        assert!((read[0].scores.trust - scores.trust).abs() < 5e-5);
        assert_eq!(read[0].line, 2);
    }

    #[test]
    fn bad_survey_files_are_named_by_line() {
        let header = "session,strategy,person,fluency,trust,difficulty";
        let cases = [
            ("", "line 1: the file is empty"),
            (
                "session,strategy,person,fluency,trust\n",
                "line 1: the header has no column `difficulty`",
            ),
            (
                "session,strategy,person,fluency,trust,difficulty,mood\n",
                "line 1: unknown column `mood`",
            ),
            (
                &format!("{header}\n"),
                "line 1: the file has a header but no rows",
            ),
            (
                &format!("{header}\ns,x,ann,8,4,4\n"),
                "line 2: fluency `8` is not a score",
            ),
            (
                &format!("{header}\ns,x,,4,4,4\n"),
                "line 2: the person is empty",
            ),
            (
                &format!("{header}\ns,x,ann,4,4\n"),
                "line 2: expected 6 fields (session,strategy,person,fluency,trust,difficulty), found 5",
            ),
            (
                &format!("{header}\ns,x,ann,4,4,4\ns,x,ann,5,5,5\n"),
                "line 3: `ann` answered for session `s` already, at line 2",
            ),
            (
                &format!("{header}\ns,x,ann,4,4,4\ns,y,bob,5,5,5\n"),
                "line 3: session `s` has strategy `y` here but `x` at line 2",
            ),
            (
                &format!("{header},q3\ns,x,ann,4,4,4,9\n"),
                "line 2: q3 `9` is not an answer",
            ),
        ];
        for (text, expected) in cases {
            let message = parse_survey_csv(text).unwrap_err().to_string();
            assert!(message.starts_with(expected), "{text:?}: {message}");
        }
    }
}
