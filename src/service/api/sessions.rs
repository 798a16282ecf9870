//! `GET /v1/sessions`, `GET` and `DELETE /v1/sessions/{uav_id}`: the stored sessions, each
//! seen only by its token.
#![expect(
    clippy::missing_errors_doc,
    reason = "a handler's errors are its declared OpenAPI responses"
)]

use crate::service::AppState;
use crate::service::auth::Caller;
use crate::service::error::{ApiError, ProblemDocument, SessionRejections, UavId};
use crate::service::fleet::{MAX_ATTEMPTS, Pilot, Reading, until_committed};
use crate::service::sessions::{Session, SessionSummary};
use crate::service::tenancy::Tenancy;
use axum::Extension;
use axum::Json;
use axum::extract::rejection::QueryRejection;
use axum::extract::{Query, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use utoipa::IntoParams;

/// Largest page of `GET /v1/sessions`.
const MAX_PAGE: usize = 1000;

/// A page of the session listing.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ListQuery {
    /// The last aircraft id of the previous page (from its `Link: rel="next"`).
    pub after: Option<String>,
    /// Sessions per page, 1 to 1000 (default 1000).
    pub limit: Option<usize>,
}

/// Lists the live sessions, a page at a time, in aircraft-id order.
#[utoipa::path(get, path = "/v1/sessions", security((), ("bearer" = [])), tag = "sessions",
    params(ListQuery),
    responses(
        (status = 200, description = "A page of the live sessions the caller may see, in aircraft-id order; when more follow, a `Link: <…>; rel=\"next\"` header gives the next page", body = Vec<SessionSummary>),
        (status = 400, description = "A malformed or out-of-range query (`invalid_query`)", body = ProblemDocument, content_type = "application/problem+json"),
        (status = 401, description = "A tokens file is configured and no valid token was sent (`unauthorized`)", body = ProblemDocument, content_type = "application/problem+json"),
    ))]
pub async fn list_sessions(
    State(state): State<AppState>,
    Extension(caller): Extension<Caller>,
    query: Result<Query<ListQuery>, QueryRejection>,
) -> Result<Response, ApiError> {
    let Query(query) = query.map_err(|e| ApiError::invalid_query(e.body_text()))?;
    let limit = query.limit.unwrap_or(MAX_PAGE);
    if !(1..=MAX_PAGE).contains(&limit) {
        return Err(ApiError::invalid_query(format!(
            "limit must be between 1 and {MAX_PAGE}"
        )));
    }
    // A tenant's sessions are the store's names under its prefix, contiguous in id order.
    let prefix = Tenancy::prefix(&caller);
    let after = match (&query.after, prefix.is_empty()) {
        (Some(id), _) => Some(format!("{prefix}{id}")),
        (None, false) => Some(prefix.clone()),
        (None, true) => None,
    };
    // One more than the page tells whether another page follows.
    let mut page = state
        .stored(move |s| s.list(after.as_deref(), limit + 1))
        .await?;
    page.retain(|s| caller.may_see(s.owner.as_ref()) && Tenancy::owns(&caller, &s.uav_id));
    for summary in &mut page {
        summary.uav_id = state.tenancy.aircraft_seen(&caller, &summary.uav_id);
    }
    let more = page.len() > limit;
    page.truncate(limit);
    let next = page.last().filter(|_| more).map(|last| {
        format!(
            "</v1/sessions?after={}&limit={limit}>; rel=\"next\"",
            percent_encode(&last.uav_id)
        )
    });
    let mut response = Json(page).into_response();
    if let Some(link) = next.and_then(|l| HeaderValue::from_str(&l).ok()) {
        response.headers_mut().insert(header::LINK, link);
    }
    Ok(response)
}

/// `id` with every byte outside the URL's unreserved set percent-encoded.
fn percent_encode(id: &str) -> String {
    id.bytes()
        .map(|b| {
            if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
                char::from(b).to_string()
            } else {
                format!("%{b:02X}")
            }
        })
        .collect()
}

/// Reads one aircraft's session.
#[utoipa::path(get, path = "/v1/sessions/{uav_id}", security((), ("bearer" = [])), tag = "sessions",
    params(("uav_id" = String, Path, description = "The aircraft")),
    responses(
        (status = 200, description = "The session", body = Session),
        SessionRejections,
    ))]
pub async fn get_session(
    State(state): State<AppState>,
    Extension(caller): Extension<Caller>,
    UavId(uav_id): UavId,
) -> Result<Json<Session>, ApiError> {
    let mut session = state.visible_session(caller.clone(), &uav_id).await?;
    let name = session.airspace.clone();
    let airspace = state.stored(move |s| s.airspace(&name)).await?;
    let conflicts = airspace
        .aircraft
        .get(&session.uav_id)
        .map(|m| m.conflicts.as_slice())
        .unwrap_or_default();
    session.conflicts = state.tenancy.conflicts_seen(&caller, conflicts);
    session.airspace = state.tenancy.airspace_seen(&caller, &session.airspace);
    session.uav_id = uav_id;
    session.route = state.tenancy.route_seen(&caller, session.route);
    Ok(Json(session))
}

/// Deletes one aircraft's session.
#[utoipa::path(delete, path = "/v1/sessions/{uav_id}", security((), ("bearer" = [])), tag = "sessions",
    params(("uav_id" = String, Path, description = "The aircraft")),
    responses(
        (status = 204, description = "Deleted"),
        SessionRejections,
    ))]
pub async fn delete_session(
    State(state): State<AppState>,
    Extension(caller): Extension<Caller>,
    UavId(uav_id): UavId,
) -> Result<StatusCode, ApiError> {
    let (state, caller, uav_id) = (&state, &caller, &uav_id);
    until_committed(MAX_ATTEMPTS, || async move {
        let session = state.visible_session(caller.clone(), uav_id).await?;
        let key = session.uav_id.clone();
        let snapshot = state
            .snapshot(&Pilot::of(&session, None), Reading::Record)
            .await?;
        let removed = state
            .store_call(move |store| {
                snapshot.commit_rebasing(store, &key, (&[], None), |snapshot| {
                    store.withdraw(&key, &[snapshot.after_removal(&key)])
                })
            })
            .await?;
        if !removed {
            return Err(ApiError::session_not_found(uav_id).into());
        }
        state.airspace_changed(&session.airspace);
        state.note_sessions().await;
        Ok(StatusCode::NO_CONTENT)
    })
    .await
}
