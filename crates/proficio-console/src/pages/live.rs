//! The live page of a session's open round (`/sessions/{id}/live`): a Start
//! button for the round's clock, a Start and a Done button per job (large,
//! for a tablet at each station), the Gantt chart of the round as it now
//! stands with a "now" line (what happened, and the current plan's
//! expectation for the rest), the deadlines with those at risk standing out,
//! and the re-plans made. Every button is a plain form post; when scripts
//! run, the page follows the live stream and redraws itself on every new
//! state, and moves the "now" line as time passes.

use axum::Router;
use axum::extract::rejection::PathRejection;
use axum::extract::{Extension, Form, Path, State};
use axum::http::StatusCode;
use axum::response::{Html, IntoResponse, Redirect, Response};
use axum::routing::{get, post};
use maud::{DOCTYPE, Markup, PreEscaped, html};
use proficio::online::live::{EventKind, EventRequest, JobState, LiveState};
use proficio_lab::chart::{Bar, Gantt, Lane};
use serde::Deserialize;
use std::sync::Arc;

use crate::api::path_session_id;
use crate::auth::{Signed, check_form};
use crate::live::{Hub, LiveView, current_view, post_event, start_round};
use crate::{ApiError, AppState, blocking};

/// The live page's routes.
pub fn routes() -> Router<AppState> {
    Router::new()
        .route("/sessions/{id}/live", get(live_page))
        .route("/sessions/{id}/live/start", post(start_form))
        .route("/sessions/{id}/live/events", post(event_form))
}

const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:1rem;max-width:80rem}\
table{border-collapse:collapse;width:100%}td,th{padding:.4rem .6rem;border-bottom:1px solid #ccc;text-align:left}\
button.big{font-size:1.4rem;min-width:7rem;min-height:3.2rem;padding:.4rem 1rem;border-radius:.4rem}\
button.start{background:#1565c0;color:#fff;border:0}button.done{background:#2e7d32;color:#fff;border:0}\
ul.deadlines{list-style:none;padding:0;margin:.5rem 0}ul.deadlines li{padding:.3rem 0}\
ul.deadlines li.at-risk{background:#b00020;color:#fff;font-size:1.25rem;padding:.6rem .9rem;border-radius:.4rem}\
.error{color:#b00020;font-weight:bold}\
tr.finished{color:#777}tr.started{background:#fff8e1}svg{max-width:100%;height:auto}\
form.inline{display:inline}";

/// Follows the live stream: on every new state the page is fetched again
/// and its `main` replaced (the server draws the chart; the script only
/// swaps it in), and the "now" line moves with the clock in between.
const SCRIPT: &str = r#"(function(){
var main=document.getElementById('live');if(!main||!window.EventSource)return;
var loaded=Date.now()/1000;
function tick(){var line=document.querySelector('line.now');var m=document.getElementById('live');
if(!line||!m||m.dataset.started!=='true')return;
var now=parseFloat(m.dataset.now)+(Date.now()/1000-loaded);
var left=parseFloat(line.dataset.left),width=parseFloat(line.dataset.width),span=parseFloat(line.dataset.span);
var x=left+width*Math.min(Math.max(now,0),span)/span;line.setAttribute('x1',x);line.setAttribute('x2',x);
var shown=document.getElementById('now');if(shown)shown.textContent=now.toFixed(0);}
setInterval(tick,1000);
var source=new EventSource(main.dataset.stream);
source.onmessage=function(){fetch(window.location.pathname,{headers:{'Accept':'text/html'}}).then(function(r){return r.text();}).then(function(text){
var page=new DOMParser().parseFromString(text,'text/html');var fresh=page.getElementById('live');
if(fresh){document.getElementById('live').replaceWith(fresh);loaded=Date.now()/1000;}});};
})();"#;

/// The round's chart: one lane per agent of the plan, each job a bar from
/// its start to its finish (as happened, or as expected), and the now line.
fn gantt(state: &LiveState) -> String {
    let mut lanes: Vec<Lane> = state
        .plan
        .agents
        .0
        .iter()
        .map(|(agent, _)| Lane {
            name: agent.clone(),
            bars: Vec::new(),
        })
        .collect();
    // Each task's colour by its name's place among the round's tasks, not
    // by where its first job stands in the plan: a re-plan reorders the
    // jobs, and a task's bars should not change colour with it.
    let mut tasks: Vec<&str> = state.jobs.iter().map(|j| j.task.as_str()).collect();
    tasks.sort_unstable();
    tasks.dedup();
    for job in &state.jobs {
        let colour_index = tasks.binary_search(&job.task.as_str()).unwrap_or(0);
        let what = match job.state {
            JobState::Planned => "planned",
            JobState::Started => "started",
            JobState::Finished => "finished",
        };
        if let Some(lane) = lanes.iter_mut().find(|l| l.name == job.agent) {
            lane.bars.push(Bar {
                start: job.start,
                finish: job.finish,
                label: job.job.clone(),
                colour: proficio_lab::chart::colour(colour_index),
                tooltip: format!(
                    "{} ({what}): {:.0} s to {:.0} s",
                    job.job, job.start, job.finish
                ),
            });
        }
    }
    let horizon = state
        .jobs
        .iter()
        .map(|j| j.finish)
        .fold(state.now.max(state.end.mean), f64::max)
        .max(1.0);
    Gantt {
        title: format!("live schedule of round {}", state.round),
        lanes,
        horizon,
        unit: "s".into(),
        width: 900.0,
    }
    .svg_at(state.started.then_some(state.now))
}

/// A button posting one event of `job` (its id fixed by the page's version,
/// so that a form sent twice is one event).
fn event_button(
    signed: &Signed,
    view: &LiveView,
    job: &str,
    kind: EventKind,
    version: usize,
) -> Markup {
    let (label, class) = match kind {
        EventKind::Start => ("Start", "big start"),
        EventKind::Finish => ("Done", "big done"),
    };
    let id = format!(
        "page-{}-{job}-{}-{version}",
        view.state.round,
        kind.as_str()
    );
    html! {
        form.inline method="post" action=(format!("/sessions/{}/live/events", view.session)) {
            input type="hidden" name="round" value=(view.state.round);
            input type="hidden" name="job" value=(job);
            input type="hidden" name="event" value=(kind.as_str());
            input type="hidden" name="id" value=(id);
            (signed.field())
            button class=(class) type="submit" aria-label=(format!("{label} {job}")) { (label) }
        }
    }
}

/// The live page of `view`, with `message` (a refused event) at the top.
pub fn live_html(signed: &Signed, view: &LiveView, message: Option<&str>) -> String {
    let live = &view.state;
    let version = live
        .jobs
        .iter()
        .map(|j| match j.state {
            JobState::Planned => 0,
            JobState::Started => 1,
            JobState::Finished => 2,
        })
        .sum::<usize>();
    let stream = format!("/api/sessions/{}/live/stream", view.session);
    let markup = html! {
        (DOCTYPE)
        html lang="en" {
            head {
                meta charset="utf-8";
                meta name="viewport" content="width=device-width, initial-scale=1";
                title { "Session " (view.session) ": live round " (live.round) }
                style { (PreEscaped(STYLE)) }
            }
            body {
                main #live data-stream=(stream) data-now=(live.now) data-started=(live.started) {
                    p {
                        a href="/" { "Sessions" } " · "
                        a href=(format!("/sessions/{}", view.session)) { "Round page" } " · "
                        a href=(format!("/sessions/{}/summary", view.session)) { "Summary" }
                    }
                    h1 { "Session " (view.session) ": live round " (live.round) }
                    @if let Some(message) = message {
                        p.error role="alert" { (message) }
                    }
                    @if live.recorded {
                        p { "Round " (live.round) " is recorded." }
                    } @else if live.started {
                        p.status {
                            "Now " span #now { (format!("{:.0}", live.now)) } " s. Expected end "
                            (format!("{:.0}", live.end.mean)) " s"
                            @if let Some(q) = live.end.quantile { " (at most " (format!("{q:.0}")) " s at the risk)" }
                            "."
                        }
                    } @else {
                        form method="post" action=(format!("/sessions/{}/live/start", view.session)) {
                            input type="hidden" name="round" value=(live.round);
                            (signed.field())
                            button.big.start type="submit" { "Start round " (live.round) }
                        }
                    }
                    // The deadlines before the chart, those at risk as a
                    // banner: on a tablet they are what must not scroll away.
                    @if !live.deadlines.is_empty() {
                        ul.deadlines aria-label="deadlines" {
                            @for d in &live.deadlines {
                                li class=[(!d.met).then_some("at-risk")] role=[(!d.met).then_some("alert")] {
                                    @if !d.met { strong { "AT RISK: " } }
                                    "Deadline " (d.constraint) ": probability of missing it "
                                    (format!("{:.3}", d.p_miss)) ", its share " (format!("{:.3}", d.risk))
                                }
                            }
                        }
                    }
                    div.chart { (PreEscaped(gantt(live))) }
                    // The re-plans above the jobs, so that a change of plan
                    // is seen without scrolling past every job.
                    @if !live.replans.is_empty() {
                        h2 { "Re-plans" }
                        ul.replans {
                            @for r in &live.replans {
                                li { (format!("{:.0}", r.at)) " s: " (r.reason)
                                     @if !r.changed { " (the plan stood)" } }
                            }
                        }
                    }
                    h2 { "Jobs" }
                    table.jobs {
                        tr { th { "Job" } th { "Agent" } th { "State" } th { "Start (s)" } th { "Finish (s)" } th {} }
                        @for job in &live.jobs {
                            @let class = match job.state { JobState::Planned => "planned", JobState::Started => "started", JobState::Finished => "finished" };
                            tr class=(class) data-job=(job.job) {
                                td { (job.job) }
                                td { (job.agent) }
                                td { (class) }
                                td { (format!("{:.0}", job.start)) }
                                td { (format!("{:.0}", job.finish)) }
                                td {
                                    @if live.started && !live.recorded {
                                        @match job.state {
                                            JobState::Planned => (event_button(signed, view, &job.job, EventKind::Start, version)),
                                            JobState::Started => (event_button(signed, view, &job.job, EventKind::Finish, version)),
                                            JobState::Finished => {},
                                        }
                                    }
                                }
                            }
                        }
                    }
                }
                script { (PreEscaped(SCRIPT)) }
            }
        }
    };
    markup.into_string()
}

fn error_page(e: ApiError) -> Response {
    let markup = html! {
        (DOCTYPE)
        html lang="en" { head { meta charset="utf-8"; title { "Error" } }
            body { p.error role="alert" { (e.message) } p { a href="/" { "Sessions" } } } }
    };
    (e.status, Html(markup.into_string())).into_response()
}

async fn live_page(
    State(state): State<AppState>,
    signed: Signed,
    path: Result<Path<String>, PathRejection>,
) -> Response {
    let id = match path_session_id(path) {
        Ok(id) => id,
        Err(e) => return error_page(e),
    };
    let reading = state.clone();
    match blocking(move || current_view(&reading, id)).await {
        Ok(view) => Html(live_html(&signed, &view, None)).into_response(),
        Err(e) => error_page(e),
    }
}

/// The fields of the start form.
#[derive(Deserialize)]
struct StartForm {
    round: u32,
    /// The page's CSRF value (with a token).
    #[serde(default)]
    csrf: Option<String>,
}

/// The fields of an event button's form.
#[derive(Deserialize)]
struct EventForm {
    round: u32,
    job: String,
    event: EventKind,
    id: String,
    #[serde(default)]
    agent: Option<String>,
    /// The page's CSRF value (with a token).
    #[serde(default)]
    csrf: Option<String>,
}

/// After a form: back to the live page, or the page again with the message
/// (the status of the refusal) when it was refused.
async fn after_form(
    state: AppState,
    signed: Signed,
    id: i64,
    outcome: Result<LiveView, ApiError>,
) -> Response {
    match outcome {
        Ok(_) => Redirect::to(&format!("/sessions/{id}/live")).into_response(),
        Err(e) => {
            let reading = state.clone();
            match blocking(move || current_view(&reading, id)).await {
                Ok(view) => {
                    (e.status, Html(live_html(&signed, &view, Some(&e.message)))).into_response()
                }
                Err(_) => error_page(e),
            }
        }
    }
}

async fn start_form(
    State(state): State<AppState>,
    Extension(hub): Extension<Arc<Hub>>,
    signed: Signed,
    path: Result<Path<String>, PathRejection>,
    form: Result<Form<StartForm>, axum::extract::rejection::FormRejection>,
) -> Response {
    let id = match path_session_id(path) {
        Ok(id) => id,
        Err(e) => return error_page(e),
    };
    let Ok(Form(form)) = form else {
        return error_page(ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "the form needs its round",
        ));
    };
    let outcome = match check_form(&state, &signed, form.csrf.as_deref()) {
        Ok(()) => start_round(state.clone(), hub, id, form.round, 0.0).await,
        Err(e) => Err(e),
    };
    after_form(state, signed, id, outcome).await
}

async fn event_form(
    State(state): State<AppState>,
    Extension(hub): Extension<Arc<Hub>>,
    signed: Signed,
    path: Result<Path<String>, PathRejection>,
    form: Result<Form<EventForm>, axum::extract::rejection::FormRejection>,
) -> Response {
    let id = match path_session_id(path) {
        Ok(id) => id,
        Err(e) => return error_page(e),
    };
    let form = match form {
        Ok(Form(form)) => form,
        Err(e) => {
            return after_form(
                state,
                signed,
                id,
                Err(ApiError::new(
                    StatusCode::UNPROCESSABLE_ENTITY,
                    format!("the form: {}", e.body_text()),
                )),
            )
            .await;
        }
    };
    let outcome = match check_form(&state, &signed, form.csrf.as_deref()) {
        Ok(()) => {
            let request = EventRequest {
                id: form.id,
                job: form.job,
                event: form.event,
                at: None,
                agent: form.agent.filter(|a| !a.is_empty()),
            };
            post_event(state.clone(), hub, id, form.round, request).await
        }
        Err(e) => Err(e),
    };
    after_form(state, signed, id, outcome).await
}
