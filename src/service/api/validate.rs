//! `POST /v1/validate`: a mission made anywhere (a QGroundControl plan, a GeoJSON line, a
//! flown path) checked as it will be flown in a world, its certificate and every breach.
#![expect(
    clippy::missing_errors_doc,
    reason = "a handler's errors are its declared OpenAPI responses"
)]

use crate::request::validate::{ValidateRequest, Validation, validate};
use crate::service::AppState;
use crate::service::error::{ApiError, ApiJson, BodyRejections};
use axum::Json;
use axum::extract::State;

/// Validates a mission as the autopilot will fly it.
#[utoipa::path(post, path = "/v1/validate", operation_id = "validate_mission", security((), ("bearer" = [])), tag = "planning",
    request_body = ValidateRequest,
    responses(
        (status = 200, description = "The mission's certificate as flown, every violation in order along it (`item` the index in `mission.items`), and the path rebuilt as the autopilot flies it; an unsafe mission is 200 with `certificate.safe: false`", body = Validation),
        BodyRejections,
    ))]
pub async fn post_validate(
    State(state): State<AppState>,
    ApiJson(request): ApiJson<ValidateRequest>,
) -> Result<Json<Validation>, ApiError> {
    state.admit_sizes(request.threats.len(), request.polygon_vertices())?;
    let validation = state.pool.run(move || validate(&request)).await??;
    Ok(Json(validation))
}
