//! The OpenAPI document of the JSON API (`GET /api/openapi.json`), generated
//! by utoipa from the handlers' `#[utoipa::path]` attributes and the
//! `ToSchema` types of [`crate::api`] and [`crate::live`] (with
//! [`crate::schemas`] for the library's formats); this module owns the document's frame (title, the
//! optional bearer token) and the list of described handlers.
//!
//! It serves the document itself ([`document`], routed by [`crate::app`], so
//! that the API's module does not import this one, which imports it). A
//! route added to the API is described by adding its handler to
//! [`ApiDoc`]'s `paths`; `tests/openapi.rs` checks the document with a real
//! OpenAPI validator and the API's real answers against its schemas.

use std::sync::LazyLock;

use axum::http::header;
use axum::response::{IntoResponse, Response};
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityRequirement, SecurityScheme};
use utoipa::{Modify, OpenApi};

use crate::{api, live};

/// The API's description.
#[derive(OpenApi)]
#[openapi(
    info(
        title = "proficio operator console",
        version = "1",
        description = "Sessions of real people, run by proficio's online session (FORMAT.md, \
            \"Session file\"). When the console was started with a token, every request but \
            this document and `/api/health` needs `Authorization: Bearer TOKEN` (reads too). \
            Errors answer {\"error\": \"...\"}; bodies over 1 MiB are refused (413)."
    ),
    paths(
        document,
        api::health,
        api::list_sessions,
        api::create_session,
        api::get_session,
        api::record_times,
        api::export_session,
        api::export_all,
        api::list_surveys,
        api::submit_survey_json,
        api::export_session_surveys,
        api::export_all_surveys,
        live::start_json,
        live::event_json,
        live::live_json,
        live::stream_states,
    ),
    components(responses(crate::ErrorBody)),
    modifiers(&BearerToken)
)]
pub struct ApiDoc;

/// The OpenAPI description of this API.
#[utoipa::path(get, path = "/api/openapi.json", security(()),
    responses((status = 200, description = "This document (OpenAPI 3.1)", content_type = "application/json", body = Object)))]
pub async fn document() -> Response {
    ([(header::CONTENT_TYPE, "application/json")], json()).into_response()
}

/// The document as JSON, built once.
pub fn json() -> &'static str {
    static JSON: LazyLock<String> = LazyLock::new(|| {
        ApiDoc::openapi()
            .to_pretty_json()
            .expect("the OpenAPI document serialises")
    });
    &JSON
}

/// The bearer token: a security scheme, needed by every operation that does
/// not say otherwise, and only when the console has a token (the empty
/// requirement beside it).
struct BearerToken;

impl Modify for BearerToken {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        let components = openapi.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "bearer",
            SecurityScheme::Http(
                HttpBuilder::new()
                    .scheme(HttpAuthScheme::Bearer)
                    .description(Some(
                        "The token `proficio serve` was started with (`--token` or \
                         `PROFICIO_TOKEN`); without one, nothing is needed.",
                    ))
                    .build(),
            ),
        );
        openapi.security = Some(vec![
            SecurityRequirement::new("bearer", Vec::<String>::new()),
            SecurityRequirement::default(),
        ]);
    }
}
