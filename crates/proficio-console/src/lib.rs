//! The proficio operator console: sessions of real people kept in a
//! [`store::Store`], run by the library's [`proficio::online::Session`], served
//! over HTTP as a JSON API ([`api`]) and server-rendered pages ([`pages`]).
//!
//! The console keeps sessions; the library runs them. Nothing here plans,
//! updates skills or checks times: a round's times go to
//! [`proficio::online::Session::record`], and the new document replaces the
//! stored one only if the stored session still has the round open (one
//! conditional update in one transaction), so a stale or repeated submission
//! changes nothing.

pub mod api;
pub mod auth;
pub mod live;
pub mod openapi;
pub mod pages;
pub mod schemas;
pub mod serve;
pub mod store;

use std::net::SocketAddr;
use std::sync::Arc;

use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::http::{HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use proficio::InputError;

use crate::store::{Store, StoreError};

/// The largest request body accepted, bytes.
pub const MAX_BODY: usize = 1 << 20;

/// The default per-round search time limit, seconds.
pub const DEFAULT_TIME_LIMIT: f64 = 10.0;

/// The most rounds a session may have, and the most generations a round's
/// search may be given: the library's limits, which every front end shares.
pub use proficio::online::{MAX_GENERATIONS, MAX_ROUNDS};

/// How the console runs.
#[derive(Clone, Debug)]
pub struct Config {
    /// With a token, every API request needs `Authorization: Bearer TOKEN`
    /// and every page a sign-in with it ([`auth`]).
    pub token: Option<String>,
    /// Each round's search stops after this many seconds at the latest (it is
    /// written into every new session's settings).
    pub time_limit: f64,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            token: None,
            time_limit: DEFAULT_TIME_LIMIT,
        }
    }
}

/// What every handler shares.
#[derive(Clone)]
pub struct AppState {
    /// The sessions.
    pub store: Arc<dyn Store>,
    /// The settings.
    pub config: Arc<Config>,
    /// The key of the sign-in cookies and the forms' CSRF values, drawn when
    /// the app is built.
    pub keys: Arc<auth::Keys>,
}

/// The whole application: API, pages, sign-in, the token's guard, body limit.
pub fn app(store: Arc<dyn Store>, config: Config) -> Router {
    let state = AppState {
        store,
        config: Arc::new(config),
        keys: Arc::new(auth::Keys::random()),
    };
    api::routes()
        .route("/api/openapi.json", axum::routing::get(openapi::document))
        .merge(pages::routes())
        .merge(live::routes(pages::live::routes()))
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            auth::guard,
        ))
        .layer(DefaultBodyLimit::max(MAX_BODY))
        .with_state(state)
}

/// An error answer: a status and a message saying what is wrong.
#[derive(Debug)]
pub struct ApiError {
    /// The status.
    pub status: StatusCode,
    /// What is wrong.
    pub message: String,
    /// The questionnaire answer it is about (its place in the answers, from
    /// 0), when it is about one: the summary page shows the message beside
    /// that item.
    pub answer: Option<usize>,
}

impl ApiError {
    /// An error of `status`.
    pub fn new(status: StatusCode, message: impl Into<String>) -> ApiError {
        ApiError {
            status,
            message: message.into(),
            answer: None,
        }
    }

    /// The same error, about questionnaire answer `index` (from 0).
    pub fn about_answer(mut self, index: usize) -> ApiError {
        self.answer = Some(index);
        self
    }

    /// 404 for a session that does not exist.
    pub fn no_session(id: impl std::fmt::Display) -> ApiError {
        ApiError::new(StatusCode::NOT_FOUND, format!("no session `{id}`"))
    }
}

impl From<InputError> for ApiError {
    /// Text that is not JSON is 400; JSON that is not valid input is 422.
    fn from(e: InputError) -> Self {
        let status = match e {
            InputError::Empty | InputError::Syntax { .. } => StatusCode::BAD_REQUEST,
            _ => StatusCode::UNPROCESSABLE_ENTITY,
        };
        ApiError::new(status, e.to_string())
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, e.to_string())
    }
}

/// The body of every error answer.
#[derive(Debug, serde::Serialize, utoipa::ToSchema, utoipa::ToResponse)]
#[response(description = "What is wrong, naming the place")]
pub struct ErrorBody {
    /// What is wrong.
    pub error: String,
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (
            self.status,
            axum::Json(ErrorBody {
                error: self.message,
            }),
        )
            .into_response()
    }
}

/// Runs blocking work (the store, the search) off the async threads.
pub async fn blocking<T: Send + 'static>(
    work: impl FnOnce() -> Result<T, ApiError> + Send + 'static,
) -> Result<T, ApiError> {
    tokio::task::spawn_blocking(work).await.map_err(|e| {
        ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("internal error: {e}"),
        )
    })?
}

/// Whether `given` is the configured token (always, without one); compares
/// in time independent of where the strings differ.
pub fn token_matches(config: &Config, given: Option<&str>) -> bool {
    let Some(token) = &config.token else {
        return true;
    };
    let Some(given) = given else {
        return false;
    };
    let (a, b) = (token.as_bytes(), given.as_bytes());
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// Whether `headers` carry `Authorization: Bearer TOKEN` with the configured
/// token (always, without one).
pub fn bearer_matches(config: &Config, headers: &HeaderMap) -> bool {
    let given = headers
        .get(axum::http::header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "));
    token_matches(config, given)
}

/// Checks the `Authorization: Bearer TOKEN` of a write (401 otherwise).
pub fn authorize(config: &Config, headers: &HeaderMap) -> Result<(), ApiError> {
    if bearer_matches(config, headers) {
        Ok(())
    } else {
        Err(ApiError::new(
            StatusCode::UNAUTHORIZED,
            "this console needs `Authorization: Bearer TOKEN` for every write",
        ))
    }
}

/// Refuses to listen beyond this machine without a token.
pub fn check_bind(addr: SocketAddr, token: Option<&str>) -> Result<(), String> {
    if token.is_some_and(str::is_empty) {
        return Err("--token (or PROFICIO_TOKEN) must not be empty".into());
    }
    if !addr.ip().is_loopback() && token.is_none() {
        return Err(format!(
            "refusing to listen on {addr} (not a loopback address) without --token (or PROFICIO_TOKEN)"
        ));
    }
    Ok(())
}

/// How `proficio serve` starts the console.
#[derive(Clone, Debug)]
pub struct ServeOptions {
    /// The store: a `postgres://` or `postgresql://` URL, or the path of an
    /// SQLite file ([`store::open`]).
    pub db: String,
    /// The address to listen on.
    pub addr: SocketAddr,
    /// The token every API request and every page needs ([`Config::token`]).
    pub token: Option<String>,
    /// The per-round search time limit, seconds.
    pub time_limit: f64,
    /// No line per request on stderr ([`serve::log_request`]).
    pub quiet: bool,
}

/// Why [`run`] stopped.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The options cannot be used, the address cannot be listened on, or the
    /// store they name cannot be opened (`proficio serve` exits with status 2).
    #[error("{0}")]
    Setup(String),
    /// Serving failed (status 1).
    #[error("{0}")]
    Serve(String),
}

/// Listens, opens the store and serves until SIGTERM or Ctrl-C, then
/// finishes the requests in flight (blocking; builds its own runtime).
pub fn run(options: ServeOptions) -> Result<(), ServeError> {
    check_bind(options.addr, options.token.as_deref()).map_err(ServeError::Setup)?;
    if !(options.time_limit.is_finite() && options.time_limit > 0.0) {
        return Err(ServeError::Setup(format!(
            "--time-limit must be a positive number of seconds, found {}",
            options.time_limit
        )));
    }
    // The address before the store: a console that cannot listen should not
    // create an SQLite file or run migrations first.
    let listener = serve::listen(options.addr).map_err(ServeError::Setup)?;
    // Opened before the runtime exists: the PostgreSQL client blocks, which
    // is not allowed on an async thread.
    let store = store::open(&options.db).map_err(|e| ServeError::Setup(e.0))?;
    let shown = if store::is_postgres(&options.db) {
        store::redact(&options.db)
    } else {
        options.db.clone()
    };
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| ServeError::Serve(e.to_string()))?;
    // Dropping the runtime at the end waits for every blocking task (the
    // store's writes, a round's search) to return, so a request whose client
    // went away still finishes its one transaction.
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::from_std(listener)
            .map_err(|e| ServeError::Serve(format!("cannot listen on {}: {e}", options.addr)))?;
        let local = listener
            .local_addr()
            .map_err(|e| ServeError::Serve(e.to_string()))?;
        eprintln!("proficio: console at http://{local}/ (sessions in {shown})");
        let app = app(
            store,
            Config {
                token: options.token,
                time_limit: options.time_limit,
            },
        );
        let app = if options.quiet {
            app
        } else {
            app.layer(axum::middleware::from_fn(serve::log_request))
        };
        axum::serve(listener, app)
            .with_graceful_shutdown(serve::shutdown_signal())
            .await
            .map_err(|e| ServeError::Serve(e.to_string()))
    })?;
    eprintln!("proficio: stopped");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_loopback_without_a_token() {
        let local: SocketAddr = "127.0.0.1:8080".parse().unwrap();
        let v6: SocketAddr = "[::1]:8080".parse().unwrap();
        let open: SocketAddr = "0.0.0.0:8080".parse().unwrap();
        assert!(check_bind(local, None).is_ok());
        assert!(check_bind(v6, None).is_ok());
        assert!(check_bind(open, None).unwrap_err().contains("--token"));
        assert!(check_bind(open, Some("s3cret")).is_ok());
        assert!(check_bind(local, Some("")).is_err());
    }

    #[test]
    fn tokens_compare_whole() {
        let config = Config {
            token: Some("abc".into()),
            ..Config::default()
        };
        assert!(token_matches(&config, Some("abc")));
        assert!(!token_matches(&config, Some("abd")));
        assert!(!token_matches(&config, Some("ab")));
        assert!(!token_matches(&config, None));
        assert!(token_matches(&Config::default(), None));
    }
}
