//! `POST /v1/simulate`: a whole mission flown, as a report, GeoJSON or an SVG figure.
#![expect(
    clippy::missing_errors_doc,
    reason = "a handler's errors are its declared OpenAPI responses"
)]

use super::maps::{Answer, SVG, geojson_answer, typed};
use super::plan::ScenarioNotes;
use crate::dynamic::mission::MissionReport;
use crate::export::svg::simulated_figure;
use crate::request::mission::{Mission, simulate};
use crate::service::AppState;
use crate::service::error::{ApiError, BodyOf, BodyRejections, split_member};
use axum::Json;
use axum::extract::State;
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use utoipa::ToSchema;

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

/// Simulates a whole mission: plan, fly, sense unknown threats, replan.
#[utoipa::path(post, path = "/v1/simulate", operation_id = "simulate_mission", security((), ("bearer" = [])), tag = "planning",
    request_body = SimulateBody,
    responses(
        (status = 200, description = "What the mission did: the report (`application/json`, the default), its map as RFC 7946 GeoJSON (`Accept: application/geo+json`, geographic missions only) or the figure the CLI draws, with the pure APF for comparison (`Accept: image/svg+xml`)", content(
            (MissionReport = "application/json"),
            (serde_json::Value = "application/geo+json"),
            (String = "image/svg+xml"),
        )),
        BodyRejections,
    ))]
pub async fn post_simulate(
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
            let (report, figure) = state.pool.run(move || simulated_figure(&mission)).await??;
            state.check_route_length(report.flown_route.waypoints.len())?;
            Ok(typed(SVG, figure))
        }
        Answer::GeoJson => {
            let (collection, waypoints) = state
                .pool
                .run(move || {
                    let made = mission.scenario()?;
                    let report = made.simulate_local()?;
                    let waypoints = report.flown_route.waypoints.len();
                    Ok::<_, ApiError>((
                        geojson_answer(made.scenario.geo.as_ref(), &made, &report, "flown_route")?,
                        waypoints,
                    ))
                })
                .await??;
            state.check_route_length(waypoints)?;
            Ok(collection)
        }
    }
}
