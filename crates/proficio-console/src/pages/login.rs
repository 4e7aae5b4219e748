//! The sign-in form of a console with a token (`GET`/`POST /login`) and
//! signing out (`POST /logout`); what a sign-in is, and its cookie, are
//! [`crate::auth`]'s.

use axum::Router;
use axum::extract::rejection::QueryRejection;
use axum::extract::{Form, Query, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Redirect, Response};
use axum::routing::{get, post};
use maud::{Markup, html};

use super::page;
use crate::AppState;
use crate::auth::{LOGIN, Signed, check_form, safe_next, sign_in, sign_out};

/// How long a wrong token's answer waits, so that guessing is slow.
const WRONG_TOKEN_DELAY: std::time::Duration = std::time::Duration::from_secs(1);

/// The sign-in routes (the form, and signing out).
pub fn routes() -> Router<AppState> {
    Router::new()
        .route(LOGIN, get(login_page).post(login))
        .route("/logout", post(logout))
}

#[derive(serde::Deserialize)]
struct LoginQuery {
    next: Option<String>,
}

/// The sign-in page, with a message when the last try was wrong.
fn login_html(next: &str, message: Option<&str>) -> Markup {
    let body = html! {
        h1 { "Sign in" }
        p { "This console needs its token (the one it was started with) for every page." }
        @if let Some(message) = message {
            p.error role="alert" { (message) }
        }
        form method="post" action=(LOGIN) {
            input type="hidden" name="next" value=(next);
            label {
                "Token "
                input type="password" name="token" autocomplete="current-password" required autofocus;
            }
            button type="submit" { "Sign in" }
        }
    };
    page("Sign in", body)
}

async fn login_page(
    State(state): State<AppState>,
    query: Result<Query<LoginQuery>, QueryRejection>,
) -> Response {
    // A query that does not parse leads to the list, like a bad `next`.
    let next = query.ok().and_then(|Query(q)| q.next);
    let next = safe_next(next.as_deref());
    if state.config.token.is_none() {
        return Redirect::to(next).into_response();
    }
    login_html(next, None).into_response()
}

async fn login(
    State(state): State<AppState>,
    Form(fields): Form<Vec<(String, String)>>,
) -> Response {
    let field = |name: &str| {
        fields
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    };
    let next = safe_next(field("next"));
    if state.config.token.is_none() {
        return Redirect::to(next).into_response();
    }
    match sign_in(&state, field("token")) {
        Some(cookie) => {
            let mut response = Redirect::to(next).into_response();
            response.headers_mut().insert(header::SET_COOKIE, cookie);
            response
        }
        None => {
            tokio::time::sleep(WRONG_TOKEN_DELAY).await;
            (
                StatusCode::UNAUTHORIZED,
                login_html(next, Some("That is not this console's token.")),
            )
                .into_response()
        }
    }
}

async fn logout(
    State(state): State<AppState>,
    signed: Signed,
    Form(fields): Form<Vec<(String, String)>>,
) -> Response {
    let given = fields
        .iter()
        .find(|(k, _)| k == "csrf")
        .map(|(_, v)| v.as_str());
    if let Err(e) = check_form(&state, &signed, given) {
        return e.into_response();
    }
    let mut response = Redirect::to(LOGIN).into_response();
    response
        .headers_mut()
        .insert(header::SET_COOKIE, sign_out());
    response
}
