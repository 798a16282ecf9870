//! The browser viewer at `/`: one page with its script, style sheet and the four paper
//! missions as samples, all compiled into the binary so that it works offline. It calls the
//! service's own JSON API; it is not part of the OpenAPI document.

use axum::Router;
use axum::extract::Path;
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;

use super::error::ApiError;

const PAGE: &str = include_str!("../../assets/viewer/index.html");
const SCRIPT: &str = include_str!("../../assets/viewer/viewer.js");
const STYLE: &str = include_str!("../../assets/viewer/viewer.css");
const SAMPLES: [&str; 4] = [
    include_str!("../../examples/scenarios/paper-1.json"),
    include_str!("../../examples/scenarios/paper-2.json"),
    include_str!("../../examples/scenarios/paper-3.json"),
    include_str!("../../examples/scenarios/paper-4.json"),
];

/// Everything is served from this origin; nothing inline runs but the page's own files.
const POLICY: &str = "default-src 'self'; img-src 'self' data:; style-src 'self'; script-src 'self'; connect-src 'self'";

fn asset(media_type: &'static str, body: &'static str) -> Response {
    let mut response = body.into_response();
    let headers = response.headers_mut();
    headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(media_type));
    headers.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(POLICY),
    );
    headers.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    response
}

async fn sample(Path(name): Path<String>) -> Result<Response, ApiError> {
    let body = name
        .strip_prefix("paper-")
        .and_then(|rest| rest.strip_suffix(".json"))
        .and_then(|n| n.parse::<usize>().ok())
        .and_then(|n| n.checked_sub(1))
        .and_then(|i| SAMPLES.get(i))
        .ok_or_else(|| {
            ApiError::new(
                axum::http::StatusCode::NOT_FOUND,
                "not_found",
                "the samples are paper-1.json to paper-4.json",
            )
        })?;
    Ok(asset("application/json", body))
}

/// The viewer's routes.
pub fn routes<S: Clone + Send + Sync + 'static>() -> Router<S> {
    Router::new()
        .route(
            "/",
            get(|| async { asset("text/html; charset=utf-8", PAGE) }),
        )
        .route(
            "/viewer/viewer.js",
            get(|| async { asset("text/javascript; charset=utf-8", SCRIPT) }),
        )
        .route(
            "/viewer/viewer.css",
            get(|| async { asset("text/css; charset=utf-8", STYLE) }),
        )
        .route("/viewer/samples/{name}", get(sample))
}
