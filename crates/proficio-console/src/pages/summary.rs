//! The summary page of a session (`/sessions/{id}/summary`): the makespan by
//! round, each person's estimated learning curve at each task against their
//! recorded times, and once the session is finished the questionnaire, one
//! form per person who has not answered it yet (`POST /sessions/{id}/survey`).
//!
//! Every number drawn comes from the library ([`Session::people_progress`],
//! the rounds' recorded and expected makespans, [`proficio::survey`]'s
//! scores); the questionnaire is checked and stored by the JSON API's own
//! [`api::submit_survey`].

use axum::extract::rejection::PathRejection;
use axum::extract::{Form, Path, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Redirect, Response};
use maud::{Markup, html};
use proficio::online::Session;
use proficio::online::session::SkillProgress;
use proficio::survey::{ANSWER_RANGE, ITEM_COUNT, ITEMS};

use proficio_lab::chart::{BLUE, Chart, Mark, ORANGE};

use super::{chart, error_page, load_by_path, styled_page};
use crate::api::{self, SessionSummary, SurveyRequest, SurveyView, session_id};
use crate::auth::{Signed, check_form};
use crate::store::StoredSession;
use crate::{ApiError, AppState, blocking};

/// The words of the seven answers, from 1 to 7.
pub const ANSWER_LABELS: [&str; 7] = [
    "strongly disagree",
    "disagree",
    "somewhat disagree",
    "neither agree nor disagree",
    "somewhat agree",
    "agree",
    "strongly agree",
];

/// A questionnaire that came back with errors: what the person chose, and
/// the message of each item that is missing or wrong.
struct Draft {
    person: String,
    values: Vec<String>,
    errors: Vec<Option<String>>,
    message: Option<String>,
}

/// The styles only this page needs (the page's own style sheet is shared).
const SUMMARY_STYLE: &str = ".plots{display:grid;grid-template-columns:repeat(auto-fill,minmax(19rem,1fr));gap:1rem}\
.plots figure{margin:0}.plots figcaption{font-size:.95rem;color:#333}\
.survey td,.survey th{text-align:center;padding:.3rem .2rem}.survey td.item{text-align:left;min-width:10rem;max-width:26rem}\
.survey .error{display:block;margin-left:0}.survey tr.invalid{background:#fdecee}\
.survey input[type=radio]{width:1.6rem;height:1.6rem}.survey th small{display:block;font-weight:normal}\
fieldset{border:1px solid #ccc;margin:1rem 0}.wide{max-width:46rem}";

fn title_of(stored: &StoredSession) -> String {
    if stored.name.is_empty() {
        format!("Session {}", stored.id)
    } else {
        format!("Session {}: {}", stored.id, stored.name)
    }
}

/// The makespan of every round: observed where recorded, and the expected
/// makespan each round was planned with (the open round's too).
pub fn makespan_svg(session: &Session) -> String {
    let history = session.history();
    let observed: Vec<(f64, f64)> = history
        .iter()
        .filter_map(|r| Some((f64::from(r.round), r.makespan?)))
        .collect();
    let expected: Vec<(f64, f64)> = history
        .iter()
        .map(|r| (f64::from(r.round), r.expected.makespan))
        .collect();
    let top = observed
        .iter()
        .chain(&expected)
        .map(|p| p.1)
        .fold(0.0, f64::max);
    let chart = Chart {
        title: "Observed and expected makespan".into(),
        x_label: "round".into(),
        y_label: "makespan (seconds)".into(),
        x_range: (0.5, f64::from(session.rounds()) + 0.5),
        y_range: (0.0, (top * 1.1).max(1.0)),
        whole_x: true,
        log_y: false,
        marks: vec![
            Mark::Line {
                points: expected.clone(),
                colour: ORANGE,
                dashed: true,
            },
            Mark::Dots {
                points: expected
                    .iter()
                    .map(|&(r, m)| (r, m, format!("round {r}: expected {m:.0} s")))
                    .collect(),
                colour: ORANGE,
                hollow: true,
            },
            Mark::Line {
                points: observed.clone(),
                colour: BLUE,
                dashed: false,
            },
            Mark::Dots {
                points: observed
                    .iter()
                    .map(|&(r, m)| (r, m, format!("round {r}: observed {m:.1} s")))
                    .collect(),
                colour: BLUE,
                hollow: false,
            },
        ],
        legend: vec![
            ("observed".into(), BLUE, false),
            ("expected when planned".into(), ORANGE, true),
        ],
        width: 640.0,
        height: 320.0,
    };
    chart.svg()
}

/// One person's curve at one task: the current estimate as a line (with a
/// band of one sd either side) over repetitions 1 to the last recorded one,
/// and the recorded times as dots.
pub fn curve_svg(progress: &SkillProgress) -> String {
    let last = progress.last_repetition().max(2);
    let steps = 4 * (last - 1);
    let samples: Vec<f64> = (0..=steps).map(|i| 1.0 + f64::from(i) / 4.0).collect();
    let line: Vec<(f64, f64)> = samples.iter().map(|&r| (r, progress.expected(r))).collect();
    let band: Vec<(f64, f64, f64)> = line
        .iter()
        .map(|&(r, m)| (r, (m - progress.sd).max(0.0), m + progress.sd))
        .collect();
    let dots: Vec<(f64, f64, String)> = progress
        .observed
        .iter()
        .map(|o| {
            (
                f64::from(o.repetition),
                o.duration,
                format!(
                    "repetition {} (round {}): {:.1} s",
                    o.repetition, o.round, o.duration
                ),
            )
        })
        .collect();
    let top = band
        .iter()
        .map(|b| b.2)
        .chain(dots.iter().map(|d| d.1))
        .fold(0.0, f64::max);
    let chart = Chart {
        title: format!("{} at {}", progress.agent, progress.task),
        x_label: "repetition".into(),
        y_label: "duration (seconds)".into(),
        x_range: (0.5, f64::from(last) + 0.5),
        y_range: (0.0, (top * 1.08).max(1.0)),
        whole_x: true,
        log_y: false,
        marks: vec![
            Mark::Band {
                points: band,
                colour: ORANGE,
            },
            Mark::Line {
                points: line,
                colour: ORANGE,
                dashed: false,
            },
            Mark::Dots {
                points: dots,
                colour: BLUE,
                hollow: false,
            },
        ],
        legend: Vec::new(),
        width: 320.0,
        height: 240.0,
    };
    chart.svg()
}

/// The learning-curve section: per person, one plot per task they have
/// done, and the tasks they have not tried yet.
fn curves_html(session: &Session) -> Markup {
    let progress = session.people_progress();
    let people = api::people(session);
    html! {
        h2 #curves { "Learning curves" }
        p {
            "Each plot is one person at one task: the line is the session's current estimate of \
             their curve (the shaded band one standard deviation either side), the dots their \
             recorded times."
        }
        @if people.is_empty() {
            p { "This problem has no people (human agents)." }
        } @else if progress.iter().all(|p| p.observed.is_empty()) {
            p { "No times recorded yet: the curves appear after round 1." }
        } @else {
            @for person in &people {
                @let theirs: Vec<&SkillProgress> = progress.iter().filter(|p| p.agent == *person).collect();
                @let done: Vec<&&SkillProgress> = theirs.iter().filter(|p| !p.observed.is_empty()).collect();
                @let untried: Vec<&str> = theirs
                    .iter()
                    .filter(|p| p.observed.is_empty())
                    .map(|p| p.task.as_str())
                    .collect();
                h3 { (person) }
                @if done.is_empty() {
                    p { "No recorded times yet." }
                } @else {
                    div.plots {
                        @for p in &done {
                            @let next = p.last_repetition() + 1;
                            figure {
                                (chart(curve_svg(p)))
                                figcaption {
                                    (p.task)
                                    (format!(
                                        ": c {:.1} s, k {:.1} s, beta {:.2}, sd {:.1} s; repetition {next} expected {:.0} s.",
                                        p.curve.c,
                                        p.curve.k,
                                        p.curve.beta,
                                        p.sd,
                                        p.expected(f64::from(next)),
                                    ))
                                }
                            }
                        }
                    }
                }
                @if !untried.is_empty() {
                    p { "Not tried yet: " (untried.join(", ")) "." }
                }
            }
        }
    }
}

/// The scale scores of those who answered, and a form for each who has not.
fn survey_html(
    signed: &Signed,
    stored: &StoredSession,
    session: &Session,
    surveys: &[SurveyView],
    draft: Option<&Draft>,
) -> Markup {
    let people = api::people(session);
    let waiting: Vec<String> = if session.is_finished() {
        people
            .iter()
            .filter(|p| !surveys.iter().any(|s| s.person == **p))
            .cloned()
            .collect()
    } else {
        Vec::new()
    };
    // A message about someone without a form (already answered, not a person
    // of the session, or too early) goes at the top, where it is seen.
    let top_message = draft
        .filter(|d| !waiting.contains(&d.person))
        .and_then(|d| d.message.as_deref());
    html! {
        h2 #survey { "Questionnaire" }
        @if let Some(message) = top_message {
            p.error { (message) }
        }
        @if !session.is_finished() {
            p {
                "The questionnaire comes after the last round (round " (session.round())
                " of " (session.rounds()) " is open)."
            }
        } @else {
            @if !surveys.is_empty() {
                table {
                    tr { th { "person" } th { "fluency" } th { "trust" } th { "difficulty" } }
                    @for s in surveys {
                        tr {
                            td { (s.person) }
                            td { (format!("{:.2}", s.scores.fluency)) }
                            td { (format!("{:.2}", s.scores.trust)) }
                            td { (format!("{:.2}", s.scores.difficulty)) }
                        }
                    }
                }
                p {
                    "Scores are the mean of each scale's items on the 1 to 7 scale, items 4 and 13 \
                     reversed; difficulty is higher when the work was harder."
                }
            }
            @if people.is_empty() {
                p { "This problem has no people to ask." }
            } @else if waiting.is_empty() {
                p { "Everyone has answered the questionnaire." }
            }
            @for (n, person) in waiting.iter().enumerate() {
                (survey_form(signed, stored.id, n, person, draft.filter(|d| d.person == *person)))
            }
        }
    }
}

/// One person's questionnaire form: the eighteen statements, each a row of
/// seven radio buttons, and what came back wrong beside its item.
fn survey_form(signed: &Signed, id: i64, n: usize, person: &str, draft: Option<&Draft>) -> Markup {
    let (low, high) = ANSWER_RANGE;
    html! {
        fieldset id={ "survey-" (n) } {
            legend { "Questionnaire of " strong { (person) } }
            form method="post" action={ "/sessions/" (id) "/survey" } {
                input type="hidden" name="person" value=(person);
                @if let Some(message) = draft.and_then(|d| d.message.as_deref()) {
                    p.error { (message) }
                }
                table.survey {
                    tr {
                        th { "statement" }
                        @for (i, label) in ANSWER_LABELS.iter().enumerate() {
                            th { (i + 1) small { (label) } }
                        }
                    }
                    @for (i, item) in ITEMS.iter().enumerate() {
                        @let k = item.number;
                        @let chosen = draft.and_then(|d| d.values.get(i)).map(String::as_str);
                        @let error = draft.and_then(|d| d.errors.get(i)).and_then(Option::as_deref);
                        tr class=[error.map(|_| "invalid")] {
                            td.item id={ "s" (n) "-q" (k) } {
                                (k) ". " (item.text)
                                @if let Some(error) = error {
                                    span.error { (error) }
                                }
                            }
                            @for value in low..=high {
                                td {
                                    input type="radio" id={ "s" (n) "-q" (k) "-" (value) } name={ "q" (k) }
                                        value=(value)
                                        aria-label={ "item " (k) ": " (value) " " (ANSWER_LABELS[usize::from(value - low)]) }
                                        aria-describedby={ "s" (n) "-q" (k) }
                                        checked[chosen == Some(value.to_string().as_str())];
                                }
                            }
                        }
                    }
                }
                (signed.field())
                button type="submit" { "Save the answers of " (person) }
            }
        }
    }
}

fn summary_html(
    signed: &Signed,
    stored: &StoredSession,
    session: &Session,
    surveys: &[SurveyView],
    draft: Option<&Draft>,
) -> Markup {
    let summary = SessionSummary::of(stored);
    let title = format!("{}: summary", title_of(stored));
    let id = stored.id;
    let body = html! {
        p {
            a href="/" { "Sessions" }
            " · "
            a href={ "/sessions/" (id) } { "Round page" }
        }
        h1 { (title) }
        p {
            "Strategy " (summary.strategy) @if summary.drawn { " (drawn)" } "; "
            @if summary.finished {
                "finished (" (summary.rounds) " rounds)"
            } @else {
                "round " (summary.round) " of " (summary.rounds) " is open ("
                a href={ "/sessions/" (id) } { "the round page" }
                ")"
            }
            ". "
            a href={ "/api/sessions/" (id) "/export.csv" } { "Export (study CSV)" }
            " · "
            a href={ "/api/sessions/" (id) "/survey.csv" } { "Questionnaires (CSV)" }
        }
        h2 #makespan { "Makespan by round" }
        div.wide { (chart(makespan_svg(session))) }
        (curves_html(session))
        (survey_html(signed, stored, session, surveys, draft))
    };
    styled_page(&title, SUMMARY_STYLE, body)
}

/// `GET /sessions/{id}/summary`.
pub async fn summary_page(
    State(state): State<AppState>,
    signed: Signed,
    path: Result<Path<String>, PathRejection>,
) -> Response {
    let id = match load_by_path(path) {
        Ok(id) => id,
        Err(e) => return error_page(e),
    };
    let state2 = state.clone();
    let loaded = blocking(move || {
        let (stored, session) = api::fetch(&state2, id)?;
        let surveys = api::session_surveys(&state2, id)?;
        Ok((stored, session, surveys))
    })
    .await;
    match loaded {
        Ok((stored, session, surveys)) => {
            summary_html(&signed, &stored, &session, &surveys, None).into_response()
        }
        Err(e) => error_page(e),
    }
}

/// Each item's chosen value (`q1` to `q18`), and what is wrong with it before
/// the API sees it: missing, or not a whole number.
fn read_answers(fields: &[(String, String)]) -> (Vec<String>, Vec<Option<String>>, Vec<i64>) {
    let mut values = Vec::with_capacity(ITEM_COUNT);
    let mut errors = Vec::with_capacity(ITEM_COUNT);
    let mut answers = Vec::with_capacity(ITEM_COUNT);
    for item in &ITEMS {
        let key = format!("q{}", item.number);
        let value = fields
            .iter()
            .find(|(k, _)| *k == key)
            .map(|(_, v)| v.trim().to_string())
            .unwrap_or_default();
        let (error, answer) = match value.parse::<i64>() {
            _ if value.is_empty() => (Some("an answer is needed".to_string()), 0),
            Ok(a) => (None, a),
            Err(_) => (
                Some(format!("`{value}` is not a whole number from 1 to 7")),
                0,
            ),
        };
        values.push(value);
        errors.push(error);
        answers.push(answer);
    }
    (values, errors, answers)
}

/// `POST /sessions/{id}/survey`: one person's answers from the form, stored
/// through [`api::submit_survey`] (the JSON API's checks); on an error the
/// summary comes back with the message beside the item, and nothing is stored.
pub async fn survey_form_post(
    State(state): State<AppState>,
    signed: Signed,
    path: Result<Path<String>, PathRejection>,
    Form(fields): Form<Vec<(String, String)>>,
) -> Response {
    let Ok(Path(id)) = path else {
        return error_page(ApiError::new(StatusCode::NOT_FOUND, "no such page"));
    };
    let id = match session_id(&id) {
        Ok(id) => id,
        Err(e) => return error_page(e),
    };
    let field = |name: &str| {
        fields
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.clone())
    };
    if let Err(e) = check_form(&state, &signed, field("csrf").as_deref()) {
        return error_page(e);
    }
    let person = field("person").unwrap_or_default();
    let (values, mut errors, answers) = read_answers(&fields);
    let state2 = state.clone();
    let outcome = blocking(move || {
        let mut message = None;
        let mut status = StatusCode::UNPROCESSABLE_ENTITY;
        if errors.iter().all(Option::is_none) {
            let request = SurveyRequest {
                person: person.clone(),
                answers: answers.into_iter().map(serde_json::Value::from).collect(),
            };
            match api::submit_survey(&state2, id, request) {
                Ok(_) => return Ok(None),
                Err(e) if e.status.is_client_error() => {
                    status = e.status;
                    match e.answer.filter(|&i| i < errors.len()) {
                        Some(i) => errors[i] = Some(e.message),
                        None => message = Some(e.message),
                    }
                }
                Err(e) => return Err(e),
            }
        } else {
            let missing = errors.iter().filter(|e| e.is_some()).count();
            message = Some(format!(
                "{missing} of the {ITEM_COUNT} statements have no valid answer (marked below); nothing was saved"
            ));
        }
        let (stored, session) = api::fetch(&state2, id)?;
        let surveys = api::session_surveys(&state2, id)?;
        let draft = Draft {
            person,
            values,
            errors,
            message,
        };
        Ok(Some((status, stored, session, surveys, draft)))
    })
    .await;
    match outcome {
        Ok(None) => Redirect::to(&format!("/sessions/{id}/summary#survey")).into_response(),
        Ok(Some((status, stored, session, surveys, draft))) => (
            status,
            summary_html(&signed, &stored, &session, &surveys, Some(&draft)),
        )
            .into_response(),
        Err(e) => error_page(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proficio::LearningCurve;
    use proficio::online::session::ObservedRepetition;

    fn progress(observed: &[f64]) -> SkillProgress {
        SkillProgress {
            agent: "a<b".into(),
            task: "build-car".into(),
            curve: LearningCurve {
                c: 60.0,
                k: 40.0,
                beta: 0.5,
            },
            sd: 5.0,
            practice_before: 1,
            observed: observed
                .iter()
                .enumerate()
                .map(|(i, &d)| ObservedRepetition {
                    repetition: 2 + i as u32,
                    round: 1,
                    duration: d,
                })
                .collect(),
        }
    }

    #[test]
    fn a_curve_plot_has_the_estimate_a_band_and_a_dot_per_time() {
        let svg = curve_svg(&progress(&[90.0, 80.0, 75.0]));
        assert_eq!(svg.matches("<polyline").count(), 1);
        assert_eq!(svg.matches("<polygon").count(), 1);
        assert_eq!(svg.matches("<circle").count(), 3);
        assert!(svg.contains("aria-label=\"a&lt;b at build-car\""));
        assert!(svg.contains("<title>repetition 4 (round 1): 75.0 s</title>"));
        // The line starts at repetition 1 (no practice: c + k) and ends at the last time.
        let line = svg.split("<polyline points=\"").nth(1).unwrap();
        let points: Vec<&str> = line[..line.find('"').unwrap()].split(' ').collect();
        assert_eq!(points.len(), 4 * 3 + 1, "repetitions 1 to 4 in quarters");
    }

    #[test]
    fn form_answers_are_read_with_their_errors() {
        let fields = vec![
            ("q1".to_string(), " 7 ".to_string()),
            ("q2".into(), "x".into()),
        ];
        let (values, errors, answers) = read_answers(&fields);
        assert_eq!(
            (values[0].as_str(), answers[0], errors[0].clone()),
            ("7", 7, None)
        );
        assert!(
            errors[1]
                .as_deref()
                .unwrap()
                .contains("`x` is not a whole number")
        );
        assert_eq!(errors[2].as_deref(), Some("an answer is needed"));
        assert_eq!(
            errors.iter().filter(|e| e.is_some()).count(),
            ITEM_COUNT - 1
        );
    }
}
