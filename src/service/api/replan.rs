//! `POST /v1/replan`: an aircraft's route from its pose around what its radar just found,
//! the detour spliced in and the session moved on.
#![expect(
    clippy::missing_errors_doc,
    reason = "a handler's errors are its declared OpenAPI responses"
)]

use crate::dynamic::hybrid::Detour;
use crate::model::route::{Route, RouteMetrics};
use crate::model::world::Detection;
use crate::request::Scenario;
use crate::request::replan::{PoseReport, ReplanAnswer, lateness_s, replan};
use crate::service::AppState;
use crate::service::airspace::Conflict;
use crate::service::auth::Caller;
use crate::service::error::{ApiError, ApiJson, BodyRejections, ProblemDocument, check_identifier};
use crate::service::fleet::{
    MAX_ALONE_ATTEMPTS, MAX_ATTEMPTS, Pilot, Planned, Reading, plan_among, until_committed,
};
use crate::service::sessions::{Session, StoreError};
use axum::Extension;
use axum::Json;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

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

/// Replans an aircraft's route around threats its radar just detected.
#[utoipa::path(post, path = "/v1/replan", operation_id = "replan_route", security((), ("bearer" = [])), tag = "planning",
    request_body = ReplanBody,
    responses(
        (status = 200, description = "The remaining route, with the detour when one was needed", body = ReplanResponse),
        (status = 404, description = "No session for this aircraft (`session_not_found`)", body = ProblemDocument, content_type = "application/problem+json"),
        (status = 409, description = "The route version is stale, or the airspace kept changing while replanning (`version_conflict`); with `deconflict`, no route keeps separation from aircraft it must avoid (`conflict`)", body = ProblemDocument, content_type = "application/problem+json"),
        BodyRejections,
    ))]
pub async fn post_replan(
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
        pose.check(&session.request).map_err(ApiError::from)?;
        let mut request = session.request.clone();
        state.admit(&mut request, &body.detected_threats)?;
        let pilot = Pilot::of(&session, body.deconflict);
        let from = pose.time_s.unwrap_or(0.0);
        let reading = Reading::reach(&request, from);
        let snapshot = state.snapshot(&pilot, reading).await?;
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
                let among = Scenario::new(&request)
                    .map_err(ApiError::from)
                    .and_then(|scenario| {
                        let late = lateness_s(&scenario, &flying, &report);
                        plan_among(
                            &snapshot,
                            &who,
                            &scenario,
                            departure,
                            |among| match &reused {
                                Some(answer) => Ok(answer.clone()),
                                None => {
                                    replan(among, &route, &report, &detected).map(|r| (r, late))
                                }
                            },
                            |(r, _)| &r.route,
                        )
                    });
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
        let mut next = session.replanned(&r, *pose, lateness_s, pilot.deconflict);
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
        Ok(Json(ReplanResponse {
            uav_id: body.uav_id.clone(),
            route_version: next.route_version,
            detour: r.detour,
            route: state.tenancy.route_seen(caller, next.route),
            metrics: r.metrics,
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
