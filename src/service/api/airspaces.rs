//! `GET /v1/airspaces/{name}` and its event stream: the aircraft sharing an airspace, their
//! conflicts and its changes as they happen.
#![expect(
    clippy::missing_errors_doc,
    reason = "a handler's errors are its declared OpenAPI responses"
)]

use crate::service::AppState;
use crate::service::airspace::{Airspace, AirspaceEvent};
use crate::service::auth::Caller;
use crate::service::error::{
    ApiError, ProblemDocument, SessionRejections, UavId, check_identifier,
};
use axum::Extension;
use axum::Json;
use axum::extract::State;
use axum::http::{HeaderMap, StatusCode};

/// An airspace name from the path (400 `invalid_path` for one no plan could give, nor an
/// aircraft flying alone: `~` and its id).
pub struct AirspaceName(pub String);

impl<S: Send + Sync> axum::extract::FromRequestParts<S> for AirspaceName {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut axum::http::request::Parts,
        state: &S,
    ) -> Result<Self, ApiError> {
        let UavId(name) = UavId::from_request_parts(parts, state).await?;
        // A name no plan could give is a malformed path, as an undecodable segment is.
        let given = name
            .strip_prefix(crate::service::fleet::ALONE)
            .unwrap_or(&name);
        check_identifier("airspace", given).map_err(|_| {
            ApiError::new(
                StatusCode::BAD_REQUEST,
                "invalid_path",
                "an airspace name is 1-128 characters of letters, digits, '-', '_', '.' or ':'",
            )
        })?;
        Ok(AirspaceName(name))
    }
}

/// Reads an airspace: its aircraft, their route versions, priorities and conflicts, and its
/// latest events. An airspace the operator did not declare shared is the caller's own (no
/// other token reaches it by any name); in a shared one, other tenants' aircraft appear by
/// opaque ids with their priority and their conflicts with the caller's aircraft only, and
/// the events are those about the caller's aircraft.
#[utoipa::path(get, path = "/v1/airspaces/{name}", security((), ("bearer" = [])), tag = "airspaces",
    params(("name" = String, Path, description = "The airspace")),
    responses(
        (status = 200, description = "The airspace (an empty one, at version 0, when nothing was stored in it)", body = Airspace),
        SessionRejections,
    ))]
pub async fn get_airspace(
    State(state): State<AppState>,
    Extension(caller): Extension<Caller>,
    AirspaceName(name): AirspaceName,
) -> Result<Json<Airspace>, ApiError> {
    let key = state.tenancy.airspace(&caller, &name);
    let airspace = state.stored(move |s| s.airspace(&key)).await?;
    Ok(Json(state.tenancy.airspace_view(&caller, &airspace)))
}

/// Streams an airspace's changes as Server-Sent Events: `route` (`{uav_id, route_version}`,
/// the version null when the session was deleted) and `conflict` (`{uav_id, conflicts}`),
/// each with its own `id`, a decimal integer, one more than the airspace's event before it
/// (a tenant of a shared airspace sees only those about its own aircraft, so its ids may
/// skip). The stream starts after the latest event, or after the `Last-Event-ID` a
/// reconnecting client sends, and delivers every later event once; a client so far behind
/// that events it missed are no longer kept (or with an id the airspace never reached), or
/// that reads so slowly that the events passed it by, gets `resync` (`{version}`: read the
/// airspace afresh; the stream goes on after it, its id). Open streams are capped: past the
/// cap, 503 `overloaded` with `Retry-After`.
#[utoipa::path(get, path = "/v1/airspaces/{name}/events", security((), ("bearer" = [])), tag = "airspaces",
    params(
        ("name" = String, Path, description = "The airspace"),
        ("Last-Event-ID" = Option<String>, Header, description = "The last event id received (a decimal integer): the stream resumes after it"),
    ),
    responses(
        (status = 200, description = "An endless `text/event-stream` of `route`, `conflict` and `resync` events (data: the event as JSON)", body = String, content_type = "text/event-stream"),
        (status = 400, description = "A `Last-Event-ID` that is not a decimal event id (`invalid_header`)", body = ProblemDocument, content_type = "application/problem+json"),
        (status = 503, description = "As many streams are open as the service allows (`overloaded`); retry after the `Retry-After` seconds", body = ProblemDocument, content_type = "application/problem+json"),
        SessionRejections,
    ))]
pub async fn airspace_events(
    State(state): State<AppState>,
    Extension(caller): Extension<Caller>,
    headers: HeaderMap,
    AirspaceName(name): AirspaceName,
) -> Result<
    axum::response::sse::Sse<
        impl futures_util::Stream<Item = Result<axum::response::sse::Event, std::convert::Infallible>>,
    >,
    ApiError,
> {
    use crate::service::streams::Fanned;
    use axum::response::sse::{Event, KeepAlive, Sse};
    let resume = match headers.get("last-event-id") {
        None => None,
        Some(v) => Some(
            v.to_str()
                .ok()
                .map(str::trim)
                .filter(|v| !v.is_empty() && v.bytes().all(|b| b.is_ascii_digit()))
                .and_then(|v| v.parse::<u64>().ok())
                .ok_or_else(|| {
                    ApiError::new(
                        StatusCode::BAD_REQUEST,
                        "invalid_header",
                        "Last-Event-ID must be an event id: a decimal integer below 2^64",
                    )
                })?,
        ),
    };
    let key = state.tenancy.airspace(&caller, &name);
    let read = key.clone();
    let before = state.stored(move |s| s.airspace(&read)).await?;
    let subscription = state
        .streams
        .subscribe(&state.store, &key, &before)
        .ok_or_else(ApiError::overloaded)?;
    // Read again once subscribed: every event the watcher has not sent it is in this read,
    // every later one it sends (those in both are told apart by id).
    let read = key.clone();
    let now = state.stored(move |s| s.airspace(&read)).await?;
    let resync = |through: u64, version: u64| {
        Event::default()
            .event("resync")
            .id(through.to_string())
            .data(serde_json::json!({ "version": version }).to_string())
    };
    let seen = |tenancy: &crate::service::tenancy::Tenancy, caller: &Caller, e: &AirspaceEvent| {
        let e = tenancy.event_view(caller, e)?;
        // The event's name is the stream's `event:`; the data is the rest.
        let mut data = serde_json::to_value(&e.change).unwrap_or_default();
        if let Some(fields) = data.as_object_mut() {
            fields.remove("event");
        }
        Some(
            Event::default()
                .event(e.change.name())
                .id(e.id.to_string())
                .data(data.to_string()),
        )
    };
    let mut backlog = std::collections::VecDeque::new();
    let mut last = resume.unwrap_or_else(|| now.last_event());
    if !now.resumes_after(last) {
        backlog.push_back(resync(now.last_event(), now.version));
        last = now.last_event();
    }
    for e in now.events_after(last) {
        backlog.extend(seen(&state.tenancy, &caller, e));
    }
    last = last.max(now.last_event());
    let stream = futures_util::stream::unfold(
        (state, key, caller, subscription, backlog, last),
        move |(state, key, caller, mut subscription, mut backlog, mut last)| async move {
            loop {
                if let Some(event) = backlog.pop_front() {
                    return Some((Ok(event), (state, key, caller, subscription, backlog, last)));
                }
                match subscription.events.recv().await {
                    Ok(Fanned::Event(e)) if e.id > last => {
                        last = e.id;
                        backlog.extend(seen(&state.tenancy, &caller, &e));
                    }
                    Ok(Fanned::Resync { through, version }) if through > last => {
                        last = through;
                        backlog.push_back(resync(through, version));
                    }
                    Ok(_) => {}
                    Err(tokio::sync::broadcast::error::RecvError::Lagged(_)) => {
                        // Read too slowly: the ring moved past this stream. It alone reads
                        // the airspace to say where to go on from.
                        let read = key.clone();
                        if let Ok(now) = state.stored(move |s| s.airspace(&read)).await {
                            last = now.last_event();
                            backlog.push_back(resync(last, now.version));
                        }
                    }
                    Err(tokio::sync::broadcast::error::RecvError::Closed) => return None,
                }
            }
        },
    );
    Ok(Sse::new(stream).keep_alive(KeepAlive::default()))
}
