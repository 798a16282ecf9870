//! The HTTP handlers: each validates, hands the planning to the worker pool, and records the
//! result in the session store. Thin by design: the planning itself is the core's.
#![expect(
    clippy::missing_errors_doc,
    reason = "a handler's errors are its declared OpenAPI responses"
)]

use super::AppState;
use super::airspace::{Airspace, AirspaceEvent, Conflict};
use super::auth::Caller;
use super::error::{
    ApiError, ApiJson, BodyOf, BodyRejections, Problem, SessionRejections, UavId, check_identifier,
    split_member, split_members,
};
use super::fleet::{
    FLEET_MEMBERS, FleetOptions, MAX_ALONE_ATTEMPTS, MAX_ATTEMPTS, Pilot, Planned, Snapshot,
    attempts, plan_among, until_committed,
};
use super::maps::simulate_figure;
use super::maps::{Answer, SVG, geojson_answer, typed};
use super::sessions::{HistoryEntry, Session, SessionSummary, StoreError, now_ms};
use super::tenancy::Tenancy;
use crate::dynamic::hybrid::Detour;
use crate::dynamic::mission::MissionReport;
use crate::model::route::{Route, RouteMetrics};
use crate::model::world::Detection;
use crate::request::mission::{Mission, simulate};
use crate::request::replan::{PoseReport, ReplanAnswer, lateness_s, replan};
use crate::request::{PlanRequest, plan};
use crate::search::problem::Algorithm;
use axum::Extension;
use axum::Json;
use axum::extract::rejection::QueryRejection;
use axum::extract::{Query, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

/// A plan request, optionally stored as an aircraft's session (the request body's schema;
/// handlers read it with [`split_member`] so that errors name their field).
#[derive(Debug, Clone, Deserialize, ToSchema)]
pub struct PlanBody {
    /// The planning problem.
    #[serde(flatten)]
    pub plan: PlanRequest,
    /// When given, the route becomes this aircraft's session (created, or replaced with a new
    /// version).
    #[serde(default)]
    pub uav_id: Option<String>,
    /// Where the aircraft flies among others.
    #[serde(flatten)]
    pub fleet: FleetOptions,
    /// A scenario file's threats the aircraft does not know of: checked for unknown members
    /// and not planned around (the static route knows only `threats`; `/v1/simulate` flies
    /// them), so that a scenario file is a plan body as it is.
    #[serde(default)]
    pub unknown_threats: Vec<Detection>,
    /// What a scenario file says for people.
    #[serde(flatten)]
    pub notes: ScenarioNotes,
}

/// What a scenario file carries for people, accepted with a plan or a mission and ignored.
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
pub struct ScenarioNotes {
    /// The scenario's name.
    #[serde(default)]
    pub name: Option<String>,
    /// What it shows.
    #[serde(default)]
    pub description: Option<String>,
    /// What the paper reports for it.
    #[serde(default)]
    #[schema(value_type = Option<Object>)]
    pub paper_outcome: Option<serde_json::Value>,
}

/// A mission to simulate, as a station or a scenario file gives it.
#[derive(Debug, Clone, Deserialize, ToSchema)]
pub struct SimulateBody {
    /// The mission.
    #[serde(flatten)]
    pub mission: Mission,
    /// What a scenario file says for people.
    #[serde(flatten)]
    pub notes: ScenarioNotes,
}

/// A planned route.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct PlanResponse {
    /// The aircraft, when the route was stored.
    pub uav_id: Option<String>,
    /// The session's route version, when stored.
    pub route_version: Option<u64>,
    /// The planner that produced the route.
    pub algorithm: Algorithm,
    /// The route from start to goal.
    pub route: Route,
    /// Its metrics.
    pub metrics: RouteMetrics,
    /// Where the route breaks separation with other aircraft of the airspace (stored and
    /// flagged without `deconflict`; with it, only lower-priority aircraft).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub conflicts: Vec<Conflict>,
}

/// Threats and zones the aircraft's radar reports, to be avoided from its current pose.
#[derive(Debug, Clone, Deserialize, ToSchema)]
pub struct ReplanBody {
    /// The aircraft.
    pub uav_id: String,
    /// The version the station last saw; a stale one is refused with 409.
    #[serde(default)]
    pub route_version: Option<u64>,
    /// Where the aircraft is.
    pub pose: PoseReport,
    /// The threats detected, and no-fly zones (items with a `polygon`, sensed within
    /// `radar_range_m`); one already known with the same geometry is not new.
    #[serde(default)]
    pub detected_threats: Vec<Detection>,
    /// Plan around the airspace's other aircraft (default: as the session's plan did).
    #[serde(default)]
    pub deconflict: Option<bool>,
}

/// The route after a replan.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ReplanResponse {
    /// The aircraft.
    pub uav_id: String,
    /// The route version, bumped only when the route changed.
    pub route_version: u64,
    /// The detour, or null when no new threat touches the remaining route.
    pub detour: Option<Detour>,
    /// The whole remaining route, from the pose to the goal.
    pub route: Route,
    /// Its metrics.
    pub metrics: RouteMetrics,
    /// How late the aircraft is at the pose against the route it was flying, seconds
    /// (negative: early); absent when the pose gives no `time_s`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lateness_s: Option<f64>,
    /// Where the remaining route breaks separation with other aircraft of the airspace.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub conflicts: Vec<Conflict>,
}

/// A liveness or readiness answer.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Health {
    /// `ok`.
    pub status: &'static str,
}

/// Plans a static route.
#[utoipa::path(post, path = "/v1/plan", security((), ("bearer" = [])), tag = "planning",
    request_body = PlanBody,
    responses(
        (status = 200, description = "The route and its metrics", body = PlanResponse),
        (status = 409, description = "With `deconflict`, no route keeps separation from aircraft it must avoid (`conflict`, listing them in `conflicts`); or the airspace kept changing while planning (`version_conflict`)", body = Problem, content_type = "application/problem+json"),
        BodyRejections,
    ))]
pub async fn plan_route(
    State(state): State<AppState>,
    Extension(caller): Extension<Caller>,
    BodyOf(body, _): BodyOf<PlanBody>,
) -> Result<Json<PlanResponse>, ApiError> {
    let (options, body): (FleetOptions, _) = split_members(body, &FLEET_MEMBERS)?;
    let (uav_id, mut request): (Option<String>, PlanRequest) = split_member(body, "uav_id")?;
    state.admit(&mut request, &[])?;
    if let Some(id) = &uav_id {
        check_identifier("uav_id", id)?;
    }
    let pilot = Pilot::new(&state.tenancy, &caller, uav_id.as_deref(), &options)?;
    // A plan that is not stored and names no airspace stays out of the airspaces.
    let alone = uav_id.is_none() && options.airspace.is_none() && !options.deconflict;
    let lock = uav_id.as_ref().map(|_| state.session_lock(&pilot.uav_id));
    let _serial = match &lock {
        Some(lock) => Some(lock.lock().await),
        None => None,
    };
    let (state, caller, uav_id, request, pilot) = (&state, &caller, &uav_id, &request, &pilot);
    let planned = &Planned::new();
    until_committed(attempts(pilot), || async move {
        let snapshot = if alone {
            Snapshot {
                airspace: Airspace::empty(&pilot.airspace),
                others: std::sync::Arc::default(),
                gone: Vec::new(),
            }
        } else {
            state.snapshot(pilot, Some((request, 0.0))).await?
        };
        let (job, who, reused) = (request.clone(), pilot.clone(), planned.reused(pilot));
        let shared = state.filing(pilot);
        let (among, snapshot) = state
            .pool
            .run(move || {
                let departure = ((job.start, 0.0), shared.as_slice());
                let again = |r: &PlanRequest| reused.clone().map_or_else(|| plan(r), Ok);
                let among = plan_among(&snapshot, &who, &job, departure, again, |p| &p.route);
                (among, snapshot)
            })
            .await?;
        if let Ok(among) = &among {
            state.refile(pilot, &snapshot, request, among.filed_alone);
        }
        let algorithm = request.algorithm.name();
        let outcome = among.as_ref().map_or_else(ApiError::code, |_| "ok");
        metrics::counter!("plans_total", "algorithm" => algorithm, "outcome" => outcome)
            .increment(1);
        let among = among.map_err(|e| state.seen_by(caller, e))?;
        planned.keep(&among.answer);
        let planned = among.answer;
        state.check_route_length(planned.route.waypoints.len())?;
        let route_version = match uav_id.as_deref() {
            Some(_) => Some(
                state
                    .store_plan(
                        pilot,
                        caller.0.clone(),
                        request.clone(),
                        (&planned.route, &planned.metrics),
                        snapshot,
                        (&among.pairs, among.footprint),
                    )
                    .await?,
            ),
            None => None,
        };
        Ok(Json(PlanResponse {
            uav_id: uav_id.clone(),
            route_version,
            algorithm: planned.algorithm,
            route: planned.route,
            metrics: planned.metrics,
            conflicts: among
                .pairs
                .iter()
                .map(|p| state.tenancy.conflict_seen(caller, &p.mine))
                .collect(),
        }))
    })
    .await
}

/// Replans an aircraft's route around threats its radar just detected.
#[utoipa::path(post, path = "/v1/replan", security((), ("bearer" = [])), tag = "planning",
    request_body = ReplanBody,
    responses(
        (status = 200, description = "The remaining route, with the detour when one was needed", body = ReplanResponse),
        (status = 404, description = "No session for this aircraft (`session_not_found`)", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The route version is stale, or the airspace kept changing while replanning (`version_conflict`); with `deconflict`, no route keeps separation from aircraft it must avoid (`conflict`)", body = Problem, content_type = "application/problem+json"),
        BodyRejections,
    ))]
pub async fn replan_route(
    State(state): State<AppState>,
    Extension(caller): Extension<Caller>,
    ApiJson(body): ApiJson<ReplanBody>,
) -> Result<Json<ReplanResponse>, ApiError> {
    check_identifier("uav_id", &body.uav_id)?;
    // Replans of one aircraft run one at a time; different aircraft in parallel.
    let lock = state.session_lock(&state.tenancy.aircraft(&caller, &body.uav_id));
    let _serial = lock.lock().await;
    let (state, caller, body) = (&state, &caller, &body);
    // Replanned from one version of the session: what a try planned holds for the next only
    // while the session is at that version.
    let planned: &Planned<(u64, (ReplanAnswer, Option<f64>))> = &Planned::new();
    let tries = if body.deconflict == Some(false) {
        MAX_ALONE_ATTEMPTS
    } else {
        MAX_ATTEMPTS
    };
    until_committed(tries, || async move {
        let session = state.visible_session(caller.clone(), &body.uav_id).await?;
        is_current(body.route_version, &session)?;
        let pose = &body.pose;
        check_pose(pose, &session.request)?;
        let mut request = session.request.clone();
        state.admit(&mut request, &body.detected_threats)?;
        let pilot = Pilot::of(&session, body.deconflict);
        let from = pose.time_s.unwrap_or(0.0);
        let snapshot = state.snapshot(&pilot, Some((&request, from))).await?;
        let route = session.route.waypoints.clone();
        let detected = body.detected_threats.clone();
        let report = *pose;
        let flying = session.route.clone();
        let who = pilot.clone();
        let shared = state.filing(&pilot);
        let version = session.route_version;
        let reused = planned
            .reused(&pilot)
            .filter(|(v, _)| *v == version)
            .map(|(_, a)| a);
        let (among, snapshot) = state
            .pool
            .run(move || {
                let departure = ((report.position, from), shared.as_slice());
                let among = plan_among(
                    &snapshot,
                    &who,
                    &request,
                    departure,
                    |request| {
                        if let Some(answer) = &reused {
                            return Ok(answer.clone());
                        }
                        let late = lateness_s(request, &flying, &report)?;
                        replan(request, &route, &report, &detected).map(|r| (r, late))
                    },
                    |(r, _)| &r.route,
                );
                (among, snapshot)
            })
            .await?;
        if let Ok(among) = &among {
            state.refile(&pilot, &snapshot, &session.request, among.filed_alone);
        }
        let among = among.map_err(|e| state.seen_by(caller, e))?;
        planned.keep(&(version, among.answer.clone()));
        let (r, lateness_s) = among.answer;
        state.check_route_length(r.route.waypoints.len())?;
        let metrics = r.metrics;
        let mut next = session.clone();
        next.request.threats.clone_from(&r.threats);
        next.request.no_fly_zones.clone_from(&r.no_fly_zones);
        next.last_pose = Some(*pose);
        next.lateness_s = lateness_s;
        next.updated_at_ms = now_ms();
        next.deconflict = pilot.deconflict;
        if r.changed {
            next.route_version += 1;
        }
        next.history.extend(replan_entry(&r, next.route_version));
        next.route = r.route;
        state.trim_history(&mut next);
        state
            .store_replan(
                &pilot,
                next.clone(),
                session.route_version,
                snapshot,
                (&among.pairs, among.footprint),
            )
            .await?;
        state.airspace_changed(&pilot.airspace);
        Ok(Json(ReplanResponse {
            uav_id: body.uav_id.clone(),
            route_version: next.route_version,
            detour: r.detour,
            route: next.route,
            metrics,
            lateness_s,
            conflicts: among
                .pairs
                .iter()
                .map(|p| state.tenancy.conflict_seen(caller, &p.mine))
                .collect(),
        }))
    })
    .await
}

/// 409 `version_conflict` when the station saw a route version that is not `session`'s.
fn is_current(seen: Option<u64>, session: &Session) -> Result<(), StoreError> {
    match seen {
        Some(v) if v != session.route_version => Err(StoreError::VersionConflict {
            expected: v,
            current: session.route_version,
        }),
        _ => Ok(()),
    }
}

/// What a replan adds to its session's history: the detour, the way back onto the route,
/// or the threats noted (nothing when it changed nothing and noted nothing new).
fn replan_entry(
    r: &crate::request::replan::ReplanAnswer,
    route_version: u64,
) -> Option<HistoryEntry> {
    if let Some(d) = &r.detour {
        Some(HistoryEntry::Detoured {
            route_version,
            detour: d.clone(),
        })
    } else if r.changed {
        Some(HistoryEntry::Rejoined { route_version })
    } else if !r.new_threat_ids.is_empty() {
        Some(HistoryEntry::ThreatsNoted {
            threat_ids: r.new_threat_ids.clone(),
        })
    } else {
        None
    }
}

fn check_pose(pose: &PoseReport, request: &PlanRequest) -> Result<(), ApiError> {
    for (i, value) in [pose.position.x, pose.position.y].into_iter().enumerate() {
        if !value.is_finite() {
            return Err(ApiError::invalid(
                format!("pose.position[{i}]"),
                "must be a finite number",
            ));
        }
    }
    if !request.bounds.contains(&pose.position) {
        return Err(ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "out_of_bounds",
            "pose.position is outside the session's bounds",
        ));
    }
    if pose.heading_deg.is_some_and(|h| !h.is_finite()) {
        return Err(ApiError::invalid(
            "pose.heading_deg",
            "must be a finite number",
        ));
    }
    if let Some(turn) = pose.turn_remaining_m {
        let full_turn = std::f64::consts::TAU * request.vehicle.min_turn_radius_m;
        if !turn.is_finite() || turn.abs() >= full_turn {
            return Err(ApiError::invalid(
                "pose.turn_remaining_m",
                format!(
                    "must be a finite number of metres, less than a full turn ({full_turn:.1} m)"
                ),
            ));
        }
        if pose.heading_deg.is_none() && turn != 0.0 {
            return Err(ApiError::invalid(
                "pose.turn_remaining_m",
                "needs pose.heading_deg",
            ));
        }
    }
    Ok(())
}

/// Simulates a whole mission: plan, fly, sense unknown threats, replan.
#[utoipa::path(post, path = "/v1/simulate", security((), ("bearer" = [])), tag = "planning",
    request_body = SimulateBody,
    responses(
        (status = 200, description = "What the mission did: the report (`application/json`, the default), its map as RFC 7946 GeoJSON (`Accept: application/geo+json`, geographic missions only) or the figure the CLI draws, with the pure APF for comparison (`Accept: image/svg+xml`)", content(
            (MissionReport = "application/json"),
            (serde_json::Value = "application/geo+json"),
            (String = "image/svg+xml"),
        )),
        BodyRejections,
    ))]
pub async fn simulate_mission(
    State(state): State<AppState>,
    headers: HeaderMap,
    BodyOf(body, _): BodyOf<SimulateBody>,
) -> Result<Response, ApiError> {
    let (unknown_threats, plan) = split_member(body, "unknown_threats")?;
    let mut mission = Mission {
        plan,
        unknown_threats,
    };
    state.admit(&mut mission.plan, &mission.unknown_threats)?;
    match Answer::from_accept(&headers) {
        Answer::Report => {
            let report = state.pool.run(move || simulate(&mission)).await??;
            state.check_route_length(report.flown_route.waypoints.len())?;
            Ok(Json(report).into_response())
        }
        Answer::Svg => {
            let (report, figure) = state.pool.run(move || simulate_figure(&mission)).await??;
            state.check_route_length(report.flown_route.waypoints.len())?;
            Ok(typed(SVG, figure))
        }
        Answer::GeoJson => {
            let (collection, waypoints) = state
                .pool
                .run(move || {
                    let (local, geo) = mission.localised()?;
                    let report = simulate(&local)?;
                    let waypoints = report.flown_route.waypoints.len();
                    Ok::<_, ApiError>((
                        geojson_answer(geo.as_ref(), &local, &report, "flown_route")?,
                        waypoints,
                    ))
                })
                .await??;
            state.check_route_length(waypoints)?;
            Ok(collection)
        }
    }
}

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
        (status = 400, description = "A malformed or out-of-range query (`invalid_query`)", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "A tokens file is configured and no valid token was sent (`unauthorized`)", body = Problem, content_type = "application/problem+json"),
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
        let snapshot = state.snapshot(&Pilot::of(&session, None), None).await?;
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
        let given = name.strip_prefix(super::fleet::ALONE).unwrap_or(&name);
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
        (status = 400, description = "A `Last-Event-ID` that is not a decimal event id (`invalid_header`)", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "As many streams are open as the service allows (`overloaded`); retry after the `Retry-After` seconds", body = Problem, content_type = "application/problem+json"),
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
    use super::streams::Fanned;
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
    let seen = |tenancy: &super::tenancy::Tenancy, caller: &Caller, e: &AirspaceEvent| {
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
        (status = 503, description = "The store does not answer (`store_unavailable`)", body = Problem, content_type = "application/problem+json"),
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
        (status = 401, description = "With `--protect-metrics`, no valid token was sent (`unauthorized`)", body = Problem, content_type = "application/problem+json"),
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
