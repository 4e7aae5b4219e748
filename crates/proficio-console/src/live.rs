//! Live rounds over HTTP (`FORMAT.md`, "Live rounds"): starting a round's
//! clock, its events, its state, and a stream of every new state
//! (Server-Sent Events), for the JSON API and the live page's forms
//! ([`crate::pages::live`]).
//!
//! The library's [`LiveRound`] checks and applies each event, decides whether
//! to re-plan and records the round at the end; this module gives it the
//! server's clock (Unix seconds), runs the re-plan's search off the async
//! threads, and stores each event's live round with the session it produced
//! in one transaction ([`crate::store::Store::write_live`]), only over the
//! versions it read: a request that lost a race to another (on this server
//! or another sharing the database) reads again and re-applies its event.
//! On one server the events of a session are taken in turn (a lock per
//! session in the [`Hub`]), so that such races, and repeated searches, come
//! only from other servers. The stream carries what this server stored.

use std::collections::HashMap;
use std::convert::Infallible;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, PathRejection};
use axum::extract::{Path, State};
use axum::http::{HeaderMap, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Extension, Router};
use futures_util::stream::{self, Stream, StreamExt};
use proficio::online::Session;
use proficio::online::live::{Applied, Decision, EventRequest, LiveError, LiveRound, LiveState};
use serde::{Deserialize, Serialize};
use tokio::sync::broadcast;

use crate::api::{body_text, fetch, session_id};
use crate::store::{LiveWrite, SessionWrite, Update};
use crate::{ApiError, AppState, authorize, blocking};

/// How often a request re-reads and re-applies its event after losing a
/// race to another writer before it gives up (409).
const ATTEMPTS: usize = 4;

/// How often the stream sends a comment when nothing changes, so that
/// proxies and clients keep the connection open.
const KEEP_ALIVE: Duration = Duration::from_secs(15);

/// How many states a slow stream reader may fall behind before it skips to
/// the newest (each state replaces the one before, so nothing is lost but
/// intermediate states).
const STREAM_BUFFER: usize = 64;

/// The live routes of the API and `pages`, the live page's routes
/// ([`crate::pages::live::routes`], given by the caller so that this module
/// need not import the page that imports it), each with the server's [`Hub`].
pub fn routes(pages: Router<AppState>) -> Router<AppState> {
    Router::new()
        .route("/api/sessions/{id}/rounds/{n}/start", post(start_json))
        .route("/api/sessions/{id}/rounds/{n}/events", post(event_json))
        .route("/api/sessions/{id}/rounds/{n}/live", get(live_json))
        .route("/api/sessions/{id}/live/stream", get(stream_states))
        .merge(pages)
        .layer(Extension(Arc::new(Hub::default())))
}

/// What the server's live handlers share: per session, a lock that takes its
/// events in turn and the channel its new states go out on.
#[derive(Default)]
pub struct Hub {
    sessions: Mutex<HashMap<i64, Channel>>,
}

#[derive(Clone)]
struct Channel {
    turn: Arc<tokio::sync::Mutex<()>>,
    states: broadcast::Sender<Arc<String>>,
}

impl Hub {
    fn channel(&self, id: i64) -> Channel {
        let mut sessions = self.sessions.lock().unwrap_or_else(PoisonError::into_inner);
        sessions
            .entry(id)
            .or_insert_with(|| Channel {
                turn: Arc::new(tokio::sync::Mutex::new(())),
                states: broadcast::channel(STREAM_BUFFER).0,
            })
            .clone()
    }

    /// Sends `views` to the session's stream readers, in order.
    fn publish(&self, id: i64, views: &[LiveView]) {
        let channel = self.channel(id);
        for view in views {
            // No reader is no error: nobody is watching.
            let _ = channel.states.send(Arc::new(view.json()));
        }
    }
}

/// A live state as the API answers it: the session's id and the library's state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct LiveView {
    /// The session.
    pub session: i64,
    /// The round's state.
    #[serde(flatten)]
    #[schema(value_type = crate::schemas::LiveState)]
    pub state: LiveState,
}

impl LiveView {
    fn json(&self) -> String {
        serde_json::to_string(self).expect("a live state serialises")
    }
}

/// The server's clock: Unix seconds (the live rounds' clock origin).
pub fn clock() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// A refused event as an answer: 409 when it conflicts with the round as it
/// stands, 422 when it is malformed.
fn live_error(e: LiveError) -> ApiError {
    match e {
        LiveError::Session(input) => ApiError::from(input),
        e if e.conflicts() => ApiError::new(StatusCode::CONFLICT, e.to_string()),
        e => ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, e.to_string()),
    }
}

/// Round `round` of a session as a live round: its stored document and
/// version, or a new one (no version) when it is the open round and has not
/// been started. Blocking.
fn load_live(
    state: &AppState,
    id: i64,
    session: &Session,
    round: u32,
) -> Result<(Option<u32>, LiveRound), ApiError> {
    match state.store.live_round(id, round)? {
        Some(stored) => {
            let live = LiveRound::from_json(&stored.document).map_err(|e| {
                ApiError::new(
                    StatusCode::INTERNAL_SERVER_ERROR,
                    format!("stored live round {round} of session {id} is unreadable: {e}"),
                )
            })?;
            Ok((Some(stored.version), live))
        }
        None if session.current().map(|r| r.round) == Some(round) => {
            Ok((None, LiveRound::new(round)))
        }
        None => Err(ApiError::new(
            StatusCode::NOT_FOUND,
            match session.current() {
                Some(open) => format!(
                    "round {round} of session {id} is not live: the open round is {}",
                    open.round
                ),
                None => format!("round {round} of session {id} was not run live"),
            },
        )),
    }
}

fn view_of(id: i64, live: &LiveRound, session: &Session, now: f64) -> Result<LiveView, ApiError> {
    Ok(LiveView {
        session: id,
        state: live.state(session, now).map_err(live_error)?,
    })
}

/// The state of round `round` of session `id` now. Blocking.
pub fn view(state: &AppState, id: i64, round: u32) -> Result<LiveView, ApiError> {
    let (_, session) = fetch(state, id)?;
    let (_, live) = load_live(state, id, &session, round)?;
    view_of(id, &live, &session, live.elapsed(clock()))
}

/// The state of session `id`'s current round (the open one, or the last
/// when the session is finished). Blocking.
pub fn current_view(state: &AppState, id: i64) -> Result<LiveView, ApiError> {
    let (_, session) = fetch(state, id)?;
    let (_, live) = load_live(state, id, &session, session.round())?;
    view_of(id, &live, &session, live.elapsed(clock()))
}

/// What a stored change produced: the states to answer and to publish.
struct Changed {
    /// The answer: the round's state after the change.
    answer: LiveView,
    /// Every new state, in order (the next round's too when this one was
    /// recorded), or none when nothing changed.
    published: Vec<LiveView>,
}

/// Applies `change` to round `round` of session `id` as read from the store
/// and stores what it did, reading again when another writer won a race.
/// `change` returns whether it changed anything. Blocking.
fn change_live(
    state: &AppState,
    id: i64,
    round: u32,
    change: &dyn Fn(&mut LiveRound, &mut Session, f64) -> Result<bool, ApiError>,
) -> Result<Changed, ApiError> {
    for _ in 0..ATTEMPTS {
        let (stored, mut session) = fetch(state, id)?;
        let (read, mut live) = load_live(state, id, &session, round)?;
        let before = session.to_json();
        let now = live.elapsed(clock());
        if !change(&mut live, &mut session, now)? {
            let answer = view_of(id, &live, &session, live.elapsed(clock()))?;
            return Ok(Changed {
                answer,
                published: Vec::new(),
            });
        }
        let document = session.to_json();
        let recorded = session
            .history()
            .iter()
            .filter(|r| r.times.is_some())
            .count() as u32;
        let live_document = live.to_json();
        let write = LiveWrite {
            session: id,
            round,
            read,
            document: &live_document,
            session_document: (document != before).then_some(SessionWrite {
                read: stored.recorded,
                recorded,
                document: &document,
            }),
        };
        match state.store.write_live(&write)? {
            Update::Done => {
                // The state as it stands after the change, on the clock it
                // started: a start has just set the round's origin, so the
                // time it was read at (0, before the start) is not now.
                let answer = view_of(id, &live, &session, live.elapsed(clock()))?;
                let mut published = vec![answer.clone()];
                if let Some(open) = session.current()
                    && open.round != round
                {
                    let next = LiveRound::new(open.round);
                    published.push(view_of(id, &next, &session, 0.0)?);
                }
                return Ok(Changed { answer, published });
            }
            Update::NotFound => return Err(ApiError::no_session(id)),
            Update::Conflict => continue,
        }
    }
    Err(ApiError::new(
        StatusCode::CONFLICT,
        format!("round {round} of session {id} kept changing under this request: try again"),
    ))
}

/// The most seconds ago a round may be said to have started (a day).
pub const MAX_AGO: f64 = 86_400.0;

/// The body of `POST .../start`, optional: the round started `ago` seconds
/// before the request (default 0), for a round whose Start was pressed late.
#[derive(Clone, Copy, Debug, Default, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct StartRequest {
    /// Seconds before now that the round started (0 to a day).
    #[serde(default)]
    #[schema(minimum = 0, maximum = 86400, default = 0)]
    pub ago: f64,
}

impl StartRequest {
    /// Reads the body (empty: started now), its `ago` checked.
    fn from_text(text: &str) -> Result<StartRequest, ApiError> {
        if text.trim().is_empty() {
            return Ok(StartRequest::default());
        }
        let value = proficio::parse::parse_value(text)?;
        let request: StartRequest = serde_json::from_value(value).map_err(|e| {
            ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                format!("the request: {e}"),
            )
        })?;
        if !(request.ago.is_finite() && (0.0..=MAX_AGO).contains(&request.ago)) {
            return Err(ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                format!(
                    "ago: {} is out of range: seconds from 0 to {MAX_AGO}",
                    request.ago
                ),
            ));
        }
        Ok(request)
    }
}

/// Starts round `round`'s clock `ago` seconds before now (a repeated start
/// changes nothing). Blocking.
fn start(state: &AppState, id: i64, round: u32, ago: f64) -> Result<Changed, ApiError> {
    change_live(state, id, round, &|live, session, _| {
        live.start(session, clock() - ago).map_err(live_error)
    })
}

/// Applies an event to round `round`: re-plans when it calls for it (the
/// search runs here, off the async threads, within the session's time
/// limit) and records the round when it completes it. Blocking.
fn apply_event(
    state: &AppState,
    id: i64,
    round: u32,
    request: &EventRequest,
) -> Result<Changed, ApiError> {
    change_live(state, id, round, &|live, session, now| match live
        .apply(session, request, now)
        .map_err(live_error)?
    {
        Applied::Duplicate => Ok(false),
        Applied::New { decision, complete } => {
            if let Decision::Replan(reason) = decision {
                let at = live.events().last().map_or(now, |e| e.at);
                let conditioned = live.condition(session, at).map_err(live_error)?;
                let best = conditioned.search();
                live.adopt_replan(session, &conditioned, &best, at, reason)
                    .map_err(live_error)?;
            }
            if complete {
                live.record(session).map_err(live_error)?;
            }
            Ok(true)
        }
    })
}

/// Starts round `round` of session `id` and publishes the new state; shared
/// by the API and the live page's form.
pub async fn start_round(
    state: AppState,
    hub: Arc<Hub>,
    id: i64,
    round: u32,
    ago: f64,
) -> Result<LiveView, ApiError> {
    let channel = hub.channel(id);
    let _turn = channel.turn.lock().await;
    let changed = blocking(move || start(&state, id, round, ago)).await?;
    hub.publish(id, &changed.published);
    Ok(changed.answer)
}

/// Applies an event to round `round` of session `id` and publishes the new
/// states; shared by the API and the live page's forms.
pub async fn post_event(
    state: AppState,
    hub: Arc<Hub>,
    id: i64,
    round: u32,
    request: EventRequest,
) -> Result<LiveView, ApiError> {
    let channel = hub.channel(id);
    let _turn = channel.turn.lock().await;
    let changed = blocking(move || apply_event(&state, id, round, &request)).await?;
    hub.publish(id, &changed.published);
    Ok(changed.answer)
}

/// The `{id}` and `{n}` of a round's path (a path that does not parse is 404).
pub fn round_path(
    path: Result<Path<(String, String)>, PathRejection>,
) -> Result<(i64, u32), ApiError> {
    let Path((id, round)) =
        path.map_err(|e| ApiError::new(StatusCode::NOT_FOUND, e.body_text()))?;
    let id = session_id(&id)?;
    let round = round
        .parse()
        .map_err(|_| ApiError::new(StatusCode::NOT_FOUND, format!("no round `{round}`")))?;
    Ok((id, round))
}

/// Starts the open round's clock, `ago` seconds before now (a second start
/// changes nothing), and answers its live state.
#[utoipa::path(post, path = "/api/sessions/{id}/rounds/{n}/start",
    params(("id" = i64, Path, description = "The session's id, from 1"), ("n" = u32, Path, description = "The round, from 1: the open one")),
    request_body(content = Option<StartRequest>, content_type = "application/json",
        description = "Optional (an empty body starts the clock now)"),
    responses((status = 200, description = "The round's live state", body = LiveView), (status = 400, response = crate::ErrorBody), (status = 401, response = crate::ErrorBody), (status = 404, description = "No such session, or a round that is neither open nor was run live", body = crate::ErrorBody), (status = 409, description = "The round is not open any more (recorded)", body = crate::ErrorBody), (status = 413, response = crate::ErrorBody), (status = 422, response = crate::ErrorBody)))]
pub(crate) async fn start_json(
    State(state): State<AppState>,
    Extension(hub): Extension<Arc<Hub>>,
    headers: HeaderMap,
    path: Result<Path<(String, String)>, PathRejection>,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    authorize(&state.config, &headers)?;
    let (id, round) = round_path(path)?;
    let request = StartRequest::from_text(&body_text(body)?)?;
    let view = start_round(state, hub, id, round, request.ago).await?;
    Ok(axum::Json(view).into_response())
}

/// Applies one event of the live round (re-planning the remaining jobs when
/// it calls for it, recording the round when it is the last finish) and
/// answers the round's live state. The same `id` again is the same event.
#[utoipa::path(post, path = "/api/sessions/{id}/rounds/{n}/events",
    params(("id" = i64, Path, description = "The session's id, from 1"), ("n" = u32, Path, description = "The round, from 1: the open one")),
    request_body(content = crate::schemas::EventRequest, content_type = "application/json"),
    responses((status = 200, description = "The round's live state after the event", body = LiveView), (status = 400, response = crate::ErrorBody), (status = 401, response = crate::ErrorBody), (status = 404, description = "No such session, or a round that is neither open nor was run live", body = crate::ErrorBody), (status = 409, description = "The event conflicts with the round as it stands (not started, a job already started or finished, a predecessor running, a busy agent, an id used for another event)", body = crate::ErrorBody), (status = 413, response = crate::ErrorBody), (status = 422, description = "A malformed event (unknown job or agent, a time out of order or in the future, ...)", body = crate::ErrorBody)))]
pub(crate) async fn event_json(
    State(state): State<AppState>,
    Extension(hub): Extension<Arc<Hub>>,
    headers: HeaderMap,
    path: Result<Path<(String, String)>, PathRejection>,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    authorize(&state.config, &headers)?;
    let (id, round) = round_path(path)?;
    let request = EventRequest::from_json(&body_text(body)?)?;
    let view = post_event(state, hub, id, round, request).await?;
    Ok(axum::Json(view).into_response())
}

/// The live state of round `n`: the open one, or one that ran live.
#[utoipa::path(get, path = "/api/sessions/{id}/rounds/{n}/live",
    params(("id" = i64, Path, description = "The session's id, from 1"), ("n" = u32, Path, description = "The round, from 1")),
    responses((status = 200, description = "The round's live state", body = LiveView), (status = 401, response = crate::ErrorBody), (status = 404, description = "No such session, or a round that is neither open nor was run live", body = crate::ErrorBody)))]
pub(crate) async fn live_json(
    State(state): State<AppState>,
    path: Result<Path<(String, String)>, PathRejection>,
) -> Result<Response, ApiError> {
    let (id, round) = round_path(path)?;
    let view = blocking(move || view(&state, id, round)).await?;
    Ok(axum::Json(view).into_response())
}

/// The current round's live state, then every new state this server
/// stores, as Server-Sent Events (one JSON state per `data:` line), with a
/// keep-alive comment every 15 s.
#[utoipa::path(get, path = "/api/sessions/{id}/live/stream",
    params(("id" = i64, Path, description = "The session's id, from 1")),
    responses((status = 200, description = "Server-Sent Events: one `data:` line per state, each a `LiveView` as JSON \
        (the current round's first, then every new one this server stores: a recorded round's last, then the next round's), \
        and a comment line every 15 s", content_type = "text/event-stream", body = String), (status = 401, response = crate::ErrorBody), (status = 404, response = crate::ErrorBody)))]
pub(crate) async fn stream_states(
    State(state): State<AppState>,
    Extension(hub): Extension<Arc<Hub>>,
    path: Result<Path<String>, PathRejection>,
) -> Result<Sse<impl Stream<Item = Result<Event, Infallible>>>, ApiError> {
    let id = crate::api::path_session_id(path)?;
    // Subscribed before the current state is read, so that no change falls
    // between the two.
    let receiver = hub.channel(id).states.subscribe();
    let current = blocking(move || current_view(&state, id)).await?;
    let first = stream::once(async move { Ok(Event::default().data(current.json())) });
    let rest = stream::unfold(receiver, |mut receiver| async move {
        loop {
            match receiver.recv().await {
                Ok(json) => return Some((Ok(Event::default().data(json.as_str())), receiver)),
                Err(broadcast::error::RecvError::Lagged(_)) => continue,
                Err(broadcast::error::RecvError::Closed) => return None,
            }
        }
    });
    Ok(Sse::new(first.chain(rest)).keep_alive(KeepAlive::new().interval(KEEP_ALIVE)))
}
