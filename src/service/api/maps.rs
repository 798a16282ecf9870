//! Map answers: a session's route as GeoJSON, as a QGroundControl plan and as an SVG map, and
//! the media types `/v1/simulate` can answer in. The drawings and formats are the core's
//! (`export`, `svg`); this module picks them by path or `Accept` and sets the media types.
#![expect(
    clippy::missing_errors_doc,
    reason = "a handler's errors are its declared OpenAPI responses"
)]

use crate::dynamic::hybrid::Detour;
use crate::dynamic::mission::{MissionEvent, MissionOutcome, MissionReport};
use crate::export::formats::{Finish, Firmware, PlanFile, feature_collection, qgc_plan};
use crate::export::svg::render;
use crate::model::frame::{GeoFrame, Positions};
use crate::model::route::{RouteMetrics, SearchStats, measure};
use crate::request::Scenario;
use crate::request::mission::MissionScenario;
use crate::service::AppState;
use crate::service::auth::Caller;
use crate::service::error::{ApiError, ProblemDocument, SessionRejections, UavId};
use crate::service::sessions::{HistoryEntry, Session};
use axum::Extension;
use axum::extract::{Query, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use utoipa::IntoParams;

/// GeoJSON's media type (RFC 7946).
pub const GEO_JSON: &str = "application/geo+json";
/// SVG's media type.
pub const SVG: &str = "image/svg+xml";

/// How `/v1/simulate` answers, from the request's `Accept`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Answer {
    /// The mission report, `application/json`.
    Report,
    /// The mission map, `application/geo+json`.
    GeoJson,
    /// The mission figure, `image/svg+xml`.
    Svg,
}

impl Answer {
    /// The offered media type `Accept` weighs highest (RFC 9110 `q`, earlier first on a tie;
    /// `q=0` refuses); the report when nothing offered is named, `*/*` included.
    #[must_use]
    pub fn from_accept(headers: &HeaderMap) -> Self {
        let mut best: Option<(f64, Answer)> = None;
        let items = headers
            .get_all(header::ACCEPT)
            .iter()
            .filter_map(|v| v.to_str().ok())
            .flat_map(|v| v.split(','));
        for item in items {
            let mut parts = item.split(';');
            let media = parts.next().unwrap_or_default().trim().to_ascii_lowercase();
            let q = parts
                .filter_map(|p| p.trim().strip_prefix("q="))
                .find_map(|q| q.trim().parse::<f64>().ok())
                .unwrap_or(1.0);
            let answer = match media.as_str() {
                GEO_JSON => Answer::GeoJson,
                SVG => Answer::Svg,
                "application/json" | "*/*" | "application/*" => Answer::Report,
                _ => continue,
            };
            if q > 0.0 && best.is_none_or(|(top, _)| q > top) {
                best = Some((q, answer));
            }
        }
        best.map_or(Answer::Report, |(_, answer)| answer)
    }
}

/// A body with its media type.
pub fn typed(media_type: &'static str, body: impl Into<axum::body::Body>) -> Response {
    let mut response = body.into().into_response();
    response
        .headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(media_type));
    response
}

/// 422 `no_geographic_frame`: the export needs longitudes and latitudes.
fn no_geographic_frame(what: &str) -> ApiError {
    ApiError::new(
        StatusCode::UNPROCESSABLE_ENTITY,
        "no_geographic_frame",
        format!("{what} needs a geographic mission: plan it with `\"frame\": \"wgs84\"`"),
    )
}

/// GeoJSON of a mission and its report on the local plane of `geo`.
pub fn geojson_answer(
    geo: Option<&GeoFrame>,
    mission: &MissionScenario,
    report: &MissionReport,
    flown_name: &str,
) -> Result<Response, ApiError> {
    let geo = geo.ok_or_else(|| no_geographic_frame("GeoJSON"))?;
    let collection = feature_collection(geo, mission, report, flown_name);
    let body = serde_json::to_vec(&collection).map_err(|e| {
        ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "internal",
            format!("GeoJSON could not be written: {e}"),
        )
    })?;
    Ok(typed(GEO_JSON, body))
}

/// A session drawn as a mission on the local plane: its current route as the flown one and
/// its detours as events.
fn session_map(session: &Session) -> Result<(MissionScenario, MissionReport), ApiError> {
    let scenario = Scenario::new(&session.request)?;
    let mut route = session.route.clone();
    let mut detours: Vec<Detour> = session
        .history
        .iter()
        .filter_map(|entry| match entry {
            HistoryEntry::Detoured { detour, .. } => Some(detour.clone()),
            _ => None,
        })
        .collect();
    if let Some(geo) = &scenario.geo {
        let project = |p| geo.project(p);
        route.map_positions(&project);
        detours.map_positions(&project);
    }
    let metrics = RouteMetrics::new(
        measure(&scenario.world, &route, None),
        SearchStats::default(),
    );
    let report = MissionReport {
        // A session is a route being flown, not a finished flight; the map's caption says
        // its version instead.
        outcome: MissionOutcome::ReachesGoal,
        algorithm: scenario.local.algorithm,
        static_route: None,
        flown_route: route,
        detours: detours.len(),
        events: detours
            .into_iter()
            .map(|detour| MissionEvent::Detour { detour })
            .collect(),
        metrics,
    };
    let mission = MissionScenario {
        scenario,
        unknown_threats: Vec::new(),
    };
    Ok((mission, report))
}

/// A session's mission as RFC 7946 GeoJSON.
#[utoipa::path(get, path = "/v1/sessions/{uav_id}/route.geojson", security((), ("bearer" = [])), tag = "sessions",
    params(("uav_id" = String, Path, description = "The aircraft")),
    responses(
        (status = 200, description = "A FeatureCollection: planning area, lethal and exposure circles, the current route, start, goal, detours with entry and exit points; each feature's `kind` property names it", body = serde_json::Value, content_type = "application/geo+json"),
        SessionRejections,
        (status = 422, description = "The session's mission is in the local frame (`no_geographic_frame`)", body = ProblemDocument, content_type = "application/problem+json"),
    ))]
pub async fn session_geojson(
    State(state): State<AppState>,
    Extension(caller): Extension<Caller>,
    UavId(uav_id): UavId,
) -> Result<Response, ApiError> {
    let session = state.visible_session(caller, &uav_id).await?;
    let (mission, report) = session_map(&session)?;
    geojson_answer(mission.scenario.geo.as_ref(), &mission, &report, "route")
}

/// Options of the QGroundControl export.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct PlanFileOptions {
    /// Flight altitude above home, metres (default 100).
    #[param(minimum = 0.0, maximum = 20000.0)]
    pub altitude_m: Option<f64>,
    /// Ground elevation of the launch point above mean sea level, metres: the planned home
    /// position's altitude (default 0; the items' altitudes are relative to home either way).
    #[param(minimum = -1000.0, maximum = 10000.0)]
    pub home_altitude_amsl_m: Option<f64>,
    /// The autopilot the plan is for (default `px4`).
    #[param(inline)]
    pub firmware: Option<Firmware>,
    /// A takeoff at the launch point first (default false; refused once the route was
    /// replanned in flight).
    pub takeoff: Option<bool>,
    /// What happens at the goal (default `none`): `land` there, or `rtl` (return to launch
    /// by the autopilot's own way, which the planner has not checked).
    #[param(inline)]
    pub finish: Option<Finish>,
}

impl PlanFileOptions {
    /// The options, checked, with their defaults.
    fn plan_file(&self) -> Result<PlanFile, ApiError> {
        let altitude_m = self.altitude_m.unwrap_or(100.0);
        if !altitude_m.is_finite() || !(0.0..=20_000.0).contains(&altitude_m) {
            return Err(ApiError::invalid(
                "altitude_m",
                "must be between 0 and 20000 metres",
            ));
        }
        let home_altitude_amsl_m = self.home_altitude_amsl_m.unwrap_or(0.0);
        if !home_altitude_amsl_m.is_finite()
            || !(-1000.0..=10_000.0).contains(&home_altitude_amsl_m)
        {
            return Err(ApiError::invalid(
                "home_altitude_amsl_m",
                "must be between -1000 and 10000 metres",
            ));
        }
        Ok(PlanFile {
            altitude_m,
            home_altitude_amsl_m,
            firmware: self.firmware.unwrap_or_default(),
            takeoff: self.takeoff.unwrap_or(false),
            finish: self.finish.unwrap_or_default(),
        })
    }
}

/// A session's route as a QGroundControl `.plan` file.
#[utoipa::path(get, path = "/v1/sessions/{uav_id}/mission.plan", security((), ("bearer" = [])), tag = "sessions",
    params(("uav_id" = String, Path, description = "The aircraft"), PlanFileOptions),
    responses(
        (status = 200, description = "A QGroundControl plan: the planned home at the launch point, an optional takeoff, `MAV_CMD_NAV_WAYPOINT` items along the flown path at the altitude, an optional landing or return to launch, lethal circles as exclusion geofences and the bounds as the inclusion one", body = serde_json::Value, content_type = "application/json"),
        (status = 400, description = "The query string is malformed (`invalid_query`)", body = ProblemDocument, content_type = "application/problem+json"),
        SessionRejections,
        (status = 422, description = "The session's mission is in the local frame (`no_geographic_frame`), or an option is refused (`invalid_input` naming it: an altitude out of range, a takeoff on a route replanned in flight)", body = ProblemDocument, content_type = "application/problem+json"),
    ))]
pub async fn session_plan_file(
    State(state): State<AppState>,
    Extension(caller): Extension<Caller>,
    UavId(uav_id): UavId,
    query: Result<Query<PlanFileOptions>, axum::extract::rejection::QueryRejection>,
) -> Result<Response, ApiError> {
    let Query(options) = query.map_err(|e| ApiError::invalid_query(e.body_text()))?;
    let file = options.plan_file()?;
    let session = state.visible_session(caller, &uav_id).await?;
    if session.request.frame != crate::model::frame::Frame::Wgs84 {
        return Err(no_geographic_frame("a QGroundControl plan"));
    }
    let geo = session.request.geo_frame()?;
    let geo = geo.ok_or_else(|| no_geographic_frame("a QGroundControl plan"))?;
    let mut route = session.route.clone();
    route.map_positions(&|p| geo.project(p));
    let plan = qgc_plan(&geo, &session.request, &route, &file)?;
    let mut response = typed("application/json", plan.to_string());
    let disposition = format!("attachment; filename=\"{uav_id}.plan\"");
    if let Ok(value) = HeaderValue::from_str(&disposition) {
        response
            .headers_mut()
            .insert(header::CONTENT_DISPOSITION, value);
    }
    Ok(response)
}

/// A session's map as SVG, drawn as the CLI draws missions.
#[utoipa::path(get, path = "/v1/sessions/{uav_id}/map.svg", security((), ("bearer" = [])), tag = "sessions",
    params(("uav_id" = String, Path, description = "The aircraft")),
    responses(
        (status = 200, description = "The map: bounds, threats, the current route, detours", body = String, content_type = "image/svg+xml"),
        SessionRejections,
    ))]
pub async fn session_svg(
    State(state): State<AppState>,
    Extension(caller): Extension<Caller>,
    UavId(uav_id): UavId,
) -> Result<Response, ApiError> {
    let session = state.visible_session(caller, &uav_id).await?;
    let (mission, report) = session_map(&session)?;
    let caption = format!("route version {}", session.route_version);
    Ok(typed(SVG, render(&mission, &report, None, &caption)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn answer_to(accept: &str) -> Answer {
        let mut headers = HeaderMap::new();
        headers.insert(header::ACCEPT, HeaderValue::from_str(accept).unwrap());
        Answer::from_accept(&headers)
    }

    #[test]
    fn the_highest_weighted_offered_type_wins() {
        assert_eq!(answer_to("image/svg+xml"), Answer::Svg);
        assert_eq!(
            answer_to("text/html, application/geo+json"),
            Answer::GeoJson
        );
        assert_eq!(
            answer_to("application/json;q=0.5, image/svg+xml"),
            Answer::Svg
        );
        assert_eq!(
            answer_to("image/svg+xml;q=0.2, application/json"),
            Answer::Report
        );
        assert_eq!(answer_to("application/geo+json;q=0, */*"), Answer::Report);
        assert_eq!(answer_to("text/html"), Answer::Report);
        assert_eq!(
            answer_to("application/geo+json, image/svg+xml"),
            Answer::GeoJson
        );
        assert_eq!(Answer::from_accept(&HeaderMap::new()), Answer::Report);
    }
}
