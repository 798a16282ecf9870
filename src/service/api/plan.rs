//! `POST /v1/plan`: a static route, stored as an aircraft's session when it names one,
//! planned among its airspace's aircraft.
#![expect(
    clippy::missing_errors_doc,
    reason = "a handler's errors are its declared OpenAPI responses"
)]

use crate::model::route::{Route, RouteMetrics};
use crate::model::world::Detection;
use crate::request::{PlanRequest, Scenario};
use crate::search::problem::Algorithm;
use crate::service::AppState;
use crate::service::airspace::{Airspace, Conflict};
use crate::service::auth::Caller;
use crate::service::error::{
    ApiError, BodyOf, BodyRejections, ProblemDocument, check_identifier, split_member,
    split_members,
};
use crate::service::fleet::{
    FLEET_MEMBERS, FleetOptions, Pilot, Planned, Reading, Snapshot, attempts, plan_among,
    until_committed,
};
use axum::Extension;
use axum::Json;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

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

/// Plans a static route.
#[utoipa::path(post, path = "/v1/plan", operation_id = "plan_route", security((), ("bearer" = [])), tag = "planning",
    request_body = PlanBody,
    responses(
        (status = 200, description = "The route and its metrics", body = PlanResponse),
        (status = 409, description = "With `deconflict`, no route keeps separation from aircraft it must avoid (`conflict`, listing them in `conflicts`); or the airspace kept changing while planning (`version_conflict`)", body = ProblemDocument, content_type = "application/problem+json"),
        BodyRejections,
    ))]
pub async fn post_plan(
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
            state.snapshot(pilot, Reading::reach(request, 0.0)).await?
        };
        let (job, who, reused) = (request.clone(), pilot.clone(), planned.reused(pilot));
        let shared = state.filing(pilot);
        let (among, snapshot) = state
            .pool
            .run(move || {
                let departure = ((job.start, 0.0), shared.as_slice());
                let again = |s: &Scenario| reused.clone().map_or_else(|| s.plan(), Ok);
                let among = Scenario::new(&job)
                    .map_err(ApiError::from)
                    .and_then(|scenario| {
                        plan_among(&snapshot, &who, &scenario, departure, again, |p| &p.route)
                    });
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
            route: state.tenancy.route_seen(caller, planned.route),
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
