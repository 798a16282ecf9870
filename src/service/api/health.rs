//! Operations: liveness, readiness, the OpenAPI document and the metrics.
#![expect(
    clippy::missing_errors_doc,
    reason = "a handler's errors are its declared OpenAPI responses"
)]

use crate::service::AppState;
use crate::service::error::{ApiError, ProblemDocument};
use axum::Json;
use axum::extract::State;
use axum::response::IntoResponse;
use serde::Serialize;
use utoipa::ToSchema;

/// A liveness or readiness answer.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Health {
    /// `ok`.
    pub status: &'static str,
}

/// Liveness: the process answers.
#[utoipa::path(get, path = "/healthz", tag = "operations",
    responses((status = 200, description = "Alive", body = Health)))]
pub async fn healthz() -> Json<Health> {
    Json(Health { status: "ok" })
}

/// Readiness: the session store answers.
#[utoipa::path(get, path = "/readyz", tag = "operations",
    responses(
        (status = 200, description = "Ready", body = Health),
        (status = 503, description = "The store does not answer (`store_unavailable`)", body = ProblemDocument, content_type = "application/problem+json"),
    ))]
pub async fn readyz(State(state): State<AppState>) -> Result<Json<Health>, ApiError> {
    state.stored(|s| s.ping()).await?;
    Ok(Json(Health { status: "ok" }))
}

/// This OpenAPI document.
#[utoipa::path(get, path = "/openapi.json", tag = "operations",
    responses((status = 200, description = "The OpenAPI 3.1 document of this service", body = serde_json::Value)))]
pub async fn openapi_json(
    axum::Extension(spec): axum::Extension<std::sync::Arc<serde_json::Value>>,
) -> Json<serde_json::Value> {
    Json((*spec).clone())
}

/// Prometheus metrics: requests by route and status, plans by algorithm and outcome,
/// sessions live.
#[utoipa::path(get, path = "/metrics", tag = "operations",
    responses(
        (status = 200, description = "Prometheus text exposition", body = String, content_type = "text/plain"),
        (status = 401, description = "With `--protect-metrics`, no valid token was sent (`unauthorized`)", body = ProblemDocument, content_type = "application/problem+json"),
    ))]
pub async fn metrics_text(State(state): State<AppState>) -> impl IntoResponse {
    (
        [(
            axum::http::header::CONTENT_TYPE,
            "text/plain; version=0.0.4",
        )],
        state.metrics.render(),
    )
}
