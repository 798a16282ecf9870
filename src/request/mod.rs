//! The front door of the planning core: the bodies a station sends (a plan request, a mission,
//! a replan's pose), with their frames, limits and algorithm choice, validated and converted
//! here, once, into the core's world and problem; and the three entry points [`plan`],
//! [`replan::replan`] and [`mission::simulate`], which answer in the station's frame. Uses
//! every core layer; knows nothing of HTTP.

pub mod fleet;
pub mod geofence;
pub mod mission;
pub mod replan;
pub mod scenario;
pub mod validate;

use crate::dynamic::apf::ApfParams;
use crate::error::PlanError;
use crate::model::frame::{Frame, GeoFrame};
use crate::model::geometry::Point;
use crate::model::world::{Bounds, NoFlyZone, Threat, Vehicle, World};
use crate::search::bounded::SearchLimits;
use crate::search::problem::{Algorithm, Plan, Problem};
use geofence::GeoFence;
pub use scenario::Scenario;
use serde::{Deserialize, Serialize};

fn default_exposure_weight() -> f64 {
    1.0
}

/// A request for a static route. Members it does not name are ignored when it is read (the
/// service refuses them before, naming them).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct PlanRequest {
    /// Map rectangle (with `wgs84`, a longitude-latitude box: paths stay inside its true
    /// shape, edges and corners included).
    pub bounds: Bounds,
    /// A polygon the whole flown path stays inside, `vehicle.safety_margin_m` from its
    /// edges, besides the bounds: `[[x, y], ...]` metres, or `[[lon, lat], ...]` with
    /// `wgs84` (edges straight on the tangent plane); simple, either orientation, closed or
    /// open, at most 1000 vertices.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = Option<Vec<Vec<f64>>>))]
    pub operating_area: Option<Vec<Point>>,
    /// A QGroundControl plan's `geoFence` object as it is (`wgs84` only): exclusion polygons
    /// and circles become no-fly zones (ids `geofence.polygons[k]`, `geofence.circles[k]`;
    /// circles as circumscribed 36-gons), an inclusion polygon or circle (inscribed) the
    /// operating area; at most one inclusion fence.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub geofence: Option<GeoFence>,
    /// Start position: `[x, y]` metres, or `[lon, lat]` degrees with `wgs84`.
    #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
    pub start: Point,
    /// Heading at the start, degrees clockwise from (true) north; free when absent.
    #[serde(default)]
    pub start_heading_deg: Option<f64>,
    /// Goal position: `[x, y]` metres, or `[lon, lat]` degrees with `wgs84`.
    #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
    pub goal: Point,
    /// Vehicle limits.
    pub vehicle: Vehicle,
    /// Known threats.
    #[serde(default)]
    pub threats: Vec<Threat>,
    /// Polygons never entered (the safety margin kept from their edges) where their altitude
    /// band holds `vehicle.cruise_altitude_m`; no exposure band.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub no_fly_zones: Vec<NoFlyZone>,
    /// Planner to run.
    #[serde(default)]
    pub algorithm: Algorithm,
    /// Extra cost per metre flown inside exposure bands (0: shortest lethal-free route).
    #[serde(default = "default_exposure_weight")]
    #[cfg_attr(feature = "service", schema(minimum = 0.0, default = 1.0))]
    pub exposure_weight: f64,
    /// Search bounds.
    #[serde(default)]
    pub limits: SearchLimits,
    /// Potential-field gains (pure APF runs and replanning detours).
    #[serde(default)]
    pub apf: ApfParams,
    /// How positions are given: `local` `[x, y]` metres, or `wgs84` `[lon, lat]` degrees
    /// (answers come back in the same frame).
    #[serde(default)]
    pub frame: Frame,
    /// With `wgs84`: the tangent plane's origin `[lon, lat]`; the start when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = Option<Vec<f64>>, min_items = 2, max_items = 2))]
    pub origin: Option<Point>,
    /// When t = 0 is, RFC 3339 (`2026-12-15T09:30:00Z`): it labels the route's times (a
    /// route's exports show them as dates) and changes nothing in planning.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub departure_time: Option<String>,
}

impl PlanRequest {
    /// The departure time, read.
    ///
    /// # Errors
    /// `invalid_input` naming `departure_time` when it is not an RFC 3339 date and time.
    pub fn departure(&self) -> Result<Option<time::OffsetDateTime>, PlanError> {
        self.departure_time
            .as_deref()
            .map(|text| {
                time::OffsetDateTime::parse(text, &time::format_description::well_known::Rfc3339)
                    .map_err(|e| {
                        PlanError::invalid(
                            "departure_time",
                            format!("must be an RFC 3339 date and time: {e}"),
                        )
                    })
            })
            .transpose()
    }

    /// How many polygon vertices it gives: its operating area, zones and geofence.
    #[must_use]
    pub fn polygon_vertices(&self) -> usize {
        polygon_vertices(
            self.operating_area.as_deref(),
            &self.no_fly_zones,
            self.geofence.as_ref(),
        )
    }

    /// The bounds the planners work in: as given in the `local` frame, the east-north
    /// rectangle holding the longitude-latitude box in `wgs84`.
    ///
    /// # Errors
    /// As [`Scenario::new`], for the origin and the bounds.
    pub fn planning_bounds(&self) -> Result<Bounds, PlanError> {
        match self.geo_frame()? {
            Some(geo) => geo.local_box(&self.bounds).map(|(outer, _)| outer),
            None => Ok(self.bounds),
        }
    }

    /// The tangent plane of a `wgs84` request, at its origin (the start when absent).
    pub(crate) fn geo_frame(&self) -> Result<Option<GeoFrame>, PlanError> {
        match (self.frame, self.origin) {
            (Frame::Local, None) => Ok(None),
            (Frame::Local, Some(_)) => Err(PlanError::invalid(
                "origin",
                "applies only with `frame: \"wgs84\"`",
            )),
            (Frame::Wgs84, Some(origin)) => GeoFrame::new("origin", origin).map(Some),
            (Frame::Wgs84, None) => GeoFrame::new("start", self.start).map(Some),
        }
    }

    /// Validates the request into its world and static problem on the local plane (a
    /// [`Scenario`] taken apart).
    ///
    /// # Errors
    /// The first validation failure, naming the field.
    pub fn validate(&self) -> Result<(World, Problem), PlanError> {
        let scenario = Scenario::new(self)?;
        let problem = scenario.problem()?;
        Ok((scenario.world, problem))
    }
}

/// How many polygon vertices a world gives: its operating area, zones and geofence (what the
/// service's vertex limit counts).
#[must_use]
pub fn polygon_vertices(
    operating_area: Option<&[Point]>,
    no_fly_zones: &[NoFlyZone],
    geofence: Option<&GeoFence>,
) -> usize {
    operating_area.map_or(0, <[Point]>::len)
        + no_fly_zones.iter().map(|z| z.polygon.len()).sum::<usize>()
        + geofence.map_or(0, GeoFence::vertices)
}

/// Plans a static route, answered in the request's frame.
///
/// # Errors
/// Validation errors, `no_route` (proved unreachable, or the search space exhausted),
/// `search_budget_exceeded`.
pub fn plan(request: &PlanRequest) -> Result<Plan, PlanError> {
    Scenario::new(request)?.plan()
}
