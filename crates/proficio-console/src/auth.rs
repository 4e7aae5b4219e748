//! Who may read and write when the console has a token. Without one there is
//! nothing to check (the console then listens on loopback only,
//! [`crate::check_bind`]); with one, [`guard`] stands before every route:
//!
//! - The API (`/api/...`) needs `Authorization: Bearer TOKEN` for every
//!   request, reads included. A read (`GET`, `HEAD`) may instead carry the
//!   pages' sign-in cookie, so that the pages' links to the CSV exports work
//!   in the browser; a write always needs the header.
//! - Every page needs the sign-in cookie; a page asked for without it
//!   redirects to the sign-in form ([`LOGIN`], the page of
//!   `pages::login`), which takes the token and sets the cookie ([`sign_in`]).
//! - Open to all: [`OPEN`] (the OpenAPI document, the health route and the
//!   sign-in form).
//!
//! The cookie holds no token: it is a random value with a keyed hash of it
//! (HMAC-SHA256 under a key drawn when the console starts), so it proves that
//! this console issued it, and every cookie stops counting when the console
//! restarts. The pages' forms carry a second keyed hash of the same random
//! value (`csrf`), which a page of another site cannot know, and every form's
//! handler checks it ([`check_form`]); the cookie is also `SameSite=Strict`,
//! so a browser does not send it with another site's requests at all.

use axum::extract::{FromRequestParts, Request, State};
use axum::http::{HeaderMap, HeaderValue, Method, StatusCode, header, request::Parts};
use axum::middleware::Next;
use axum::response::{IntoResponse, Redirect, Response};
use hmac::{Hmac, KeyInit, Mac};
use maud::{Markup, html};
use sha2::Sha256;

use crate::{ApiError, AppState, bearer_matches, token_matches};

/// The sign-in form's path.
pub const LOGIN: &str = "/login";

/// The routes every client may reach, with or without the token.
pub const OPEN: [&str; 3] = ["/api/openapi.json", "/api/health", LOGIN];

/// The sign-in cookie's name.
pub const COOKIE: &str = "proficio_session";

/// The key of this console's cookies and forms, drawn when it starts.
pub struct Keys {
    key: [u8; 32],
}

impl std::fmt::Debug for Keys {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Keys(..)")
    }
}

/// Bytes as lower-case hexadecimal (a cookie's and a form field's text).
fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

impl Keys {
    /// A fresh key from the operating system's random numbers.
    pub fn random() -> Keys {
        let mut key = [0u8; 32];
        // Without the system's random numbers no cookie could be trusted,
        // and nothing else would work either: this is not the user's input.
        getrandom::fill(&mut key).expect("the operating system gives random numbers");
        Keys { key }
    }

    fn mac(&self, purpose: &str, nonce: &str) -> Hmac<Sha256> {
        let mut mac =
            Hmac::<Sha256>::new_from_slice(&self.key).expect("HMAC takes a key of any length");
        mac.update(purpose.as_bytes());
        mac.update(b":");
        mac.update(nonce.as_bytes());
        mac
    }

    /// A new sign-in cookie's value: a random value and its keyed hash.
    pub fn new_session(&self) -> String {
        let mut nonce = [0u8; 16];
        getrandom::fill(&mut nonce).expect("the operating system gives random numbers");
        let nonce = hex(&nonce);
        let tag = hex(&self.mac("session", &nonce).finalize().into_bytes());
        format!("{nonce}.{tag}")
    }

    /// The signed-in state a cookie value proves, if this console issued it.
    pub fn verify(&self, value: &str) -> Option<Signed> {
        let (nonce, tag) = value.split_once('.')?;
        let tag = unhex(tag)?;
        // `verify_slice` compares in constant time.
        self.mac("session", nonce).verify_slice(&tag).ok()?;
        Some(Signed {
            csrf: Some(hex(&self.mac("csrf", nonce).finalize().into_bytes())),
        })
    }
}

/// The bytes of lower-case hexadecimal text (`None` for anything else).
fn unhex(text: &str) -> Option<Vec<u8>> {
    if !text.len().is_multiple_of(2) {
        return None;
    }
    (0..text.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(text.get(i..i + 2)?, 16).ok())
        .collect()
}

/// What a signed-in page request carries: the value its forms must send
/// back as `csrf`. Without a token (or on the API) it has none, and forms
/// carry nothing.
#[derive(Clone, Debug, Default)]
pub struct Signed {
    csrf: Option<String>,
}

impl Signed {
    /// The hidden field a page's form carries (nothing without a token).
    pub fn field(&self) -> Markup {
        html! {
            @if let Some(csrf) = &self.csrf {
                input type="hidden" name="csrf" value=(csrf);
            }
        }
    }
}

impl<S: Send + Sync> FromRequestParts<S> for Signed {
    type Rejection = std::convert::Infallible;

    async fn from_request_parts(parts: &mut Parts, _: &S) -> Result<Self, Self::Rejection> {
        Ok(parts
            .extensions
            .get::<Signed>()
            .cloned()
            .unwrap_or_default())
    }
}

/// Checks a page form's `csrf` field against the request's sign-in (always
/// passes without a token): 403 for a form not from this console's pages, or
/// from a page older than the console's last start.
pub fn check_form(state: &AppState, signed: &Signed, given: Option<&str>) -> Result<(), ApiError> {
    if state.config.token.is_none() {
        return Ok(());
    }
    let matches = match (&signed.csrf, given) {
        (Some(expected), Some(given)) => {
            let (a, b) = (expected.as_bytes(), given.as_bytes());
            a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
        }
        _ => false,
    };
    if matches {
        Ok(())
    } else {
        Err(ApiError::new(
            StatusCode::FORBIDDEN,
            "this form did not come from this console's own page (or the page is older than the \
             console's last start): reload the page and send it again",
        ))
    }
}

/// The sign-in cookie's value in `headers`, if any. Parsed by hand: one
/// name in a `name=value; ...` list, which needs no cookie crate.
fn cookie(headers: &HeaderMap) -> Option<&str> {
    headers
        .get_all(header::COOKIE)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(';'))
        .find_map(|pair| {
            let (name, value) = pair.trim().split_once('=')?;
            (name == COOKIE).then_some(value)
        })
}

/// The signed-in state of a request, if its cookie is this console's.
fn signed_in(state: &AppState, headers: &HeaderMap) -> Option<Signed> {
    state.keys.verify(cookie(headers)?)
}

/// Where the sign-in form leads after it: `next` when it is a path of this
/// console made of plain characters (no scheme, no `//host`, nothing to
/// encode), else the session list. Anything else could send a signed-in
/// operator to another site.
pub fn safe_next(next: Option<&str>) -> &str {
    match next {
        Some(path)
            if path.starts_with('/')
                && !path.starts_with("//")
                && path
                    .bytes()
                    .all(|b| b.is_ascii_alphanumeric() || b"/-_.#".contains(&b)) =>
        {
            path
        }
        _ => "/",
    }
}

/// The middleware before every route (see the module's documentation).
pub async fn guard(State(state): State<AppState>, mut request: Request, next: Next) -> Response {
    if state.config.token.is_none() {
        return next.run(request).await;
    }
    let path = request.uri().path();
    if OPEN.contains(&path) {
        return next.run(request).await;
    }
    let signed = signed_in(&state, request.headers());
    let reading = matches!(*request.method(), Method::GET | Method::HEAD);
    if path.starts_with("/api/") {
        if bearer_matches(&state.config, request.headers()) || (reading && signed.is_some()) {
            return next.run(request).await;
        }
        let mut refused = ApiError::new(
            StatusCode::UNAUTHORIZED,
            "this console needs `Authorization: Bearer TOKEN` for every API request, reads too",
        )
        .into_response();
        refused
            .headers_mut()
            .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
        return refused;
    }
    match signed {
        Some(signed) => {
            request.extensions_mut().insert(signed);
            next.run(request).await
        }
        None => {
            // A form sent without a sign-in cannot be resent from the sign-in
            // form, so it leads back to the list; a page, to itself.
            let back = if reading { safe_next(Some(path)) } else { "/" };
            Redirect::to(&format!("{LOGIN}?next={back}")).into_response()
        }
    }
}

/// Signs in with `given`: the `Set-Cookie` header of a new sign-in when it
/// is the console's token, `None` otherwise (and always without a token).
pub fn sign_in(state: &AppState, given: Option<&str>) -> Option<HeaderValue> {
    state.config.token.as_ref()?;
    if !token_matches(&state.config, given.filter(|t| !t.is_empty())) {
        return None;
    }
    let cookie = format!(
        "{COOKIE}={}; HttpOnly; SameSite=Strict; Path=/",
        state.keys.new_session()
    );
    HeaderValue::from_str(&cookie).ok()
}

/// The `Set-Cookie` header that ends a sign-in in the browser.
pub fn sign_out() -> HeaderValue {
    HeaderValue::from_static("proficio_session=; HttpOnly; SameSite=Strict; Path=/; Max-Age=0")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cookie_counts_only_with_the_key_that_made_it() {
        let keys = Keys::random();
        let value = keys.new_session();
        let signed = keys.verify(&value).expect("its own cookie");
        assert!(signed.csrf.is_some());
        assert!(Keys::random().verify(&value).is_none(), "another console's");
        // Any change to the value or its tag is refused.
        let (nonce, tag) = value.split_once('.').unwrap();
        let mut other = tag.to_string();
        other.replace_range(0..1, if tag.starts_with('0') { "1" } else { "0" });
        assert!(keys.verify(&format!("{nonce}.{other}")).is_none());
        assert!(keys.verify(&format!("{nonce}0.{tag}")).is_none());
        assert!(keys.verify(nonce).is_none());
        assert!(keys.verify("").is_none());
        // Two sign-ins get different cookies and different form values.
        let second = keys.new_session();
        assert_ne!(second, value);
        assert_ne!(keys.verify(&second).unwrap().csrf, signed.csrf);
    }

    #[test]
    fn only_plain_paths_of_this_console_are_followed_after_signing_in() {
        assert_eq!(
            safe_next(Some("/sessions/3/summary")),
            "/sessions/3/summary"
        );
        assert_eq!(safe_next(Some("//evil.example/")), "/");
        assert_eq!(safe_next(Some("https://evil.example/")), "/");
        assert_eq!(safe_next(Some("/a?b=c")), "/");
        assert_eq!(safe_next(Some("/\\evil")), "/");
        assert_eq!(safe_next(None), "/");
    }

    #[test]
    fn the_cookie_is_found_among_others() {
        let mut headers = HeaderMap::new();
        headers.insert(
            header::COOKIE,
            HeaderValue::from_static("a=1; proficio_session=xyz; b=2"),
        );
        assert_eq!(cookie(&headers), Some("xyz"));
        assert_eq!(cookie(&HeaderMap::new()), None);
    }
}
