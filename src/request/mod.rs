//! The front door of the planning core: the bodies a station sends (a plan request, a mission,
//! a replan's pose), with their frames, limits and algorithm choice, validated and converted
//! here, once, into the core's world and problem; and the three entry points [`plan`],
//! [`replan::replan`] and [`mission::simulate`], which answer in the station's frame. Uses
//! every core layer; knows nothing of HTTP.

pub mod fleet;
pub mod geofence;
pub mod mission;
pub mod replan;

use crate::dynamic::apf::{ApfParams, plan_field};
use crate::error::PlanError;
use crate::model::flyability::Departure;
use crate::model::frame::{Frame, GeoFrame};
use crate::model::geometry::{Point, heading_deg_to_angle};
use crate::model::polygon::Polygon;
use crate::model::world::{Airborne, Bounds, MAX_LATTICE_CELLS, NoFlyZone, Threat, Vehicle, World};
use crate::search::bounded::SearchLimits;
use crate::search::plan::{plan_route, route_search};
use crate::search::problem::{Algorithm, Plan, Problem};
use geofence::GeoFence;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::time::Instant;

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
    /// The true shape of a `wgs84` box on the tangent plane, set when the request is
    /// localised: never read from a body or written.
    #[serde(skip)]
    #[cfg_attr(feature = "service", schema(ignore))]
    pub bounds_shape: Option<Polygon>,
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
    /// Other aircraft to keep separation from, on the request's plane and clock: set when
    /// planning among them ([`fleet::plan_among`]), never read from a body or written.
    #[serde(skip)]
    #[cfg_attr(feature = "service", schema(ignore))]
    pub traffic: std::sync::Arc<Airborne>,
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
        self.operating_area.as_ref().map_or(0, Vec::len)
            + self
                .no_fly_zones
                .iter()
                .map(|z| z.polygon.len())
                .sum::<usize>()
            + self.geofence.as_ref().map_or(0, GeoFence::vertices)
    }

    /// The request on the local plane, with the geographic frame it was given in (`None`
    /// for `local`): every planner works on the former.
    ///
    /// # Errors
    /// `invalid_input` naming a position that is not a longitude and latitude within range
    /// of the origin, or an `origin` given with the `local` frame.
    pub fn localised(&self) -> Result<(Cow<'_, PlanRequest>, Option<GeoFrame>), PlanError> {
        let Some(geo) = self.geo_frame()? else {
            return Ok((Cow::Borrowed(self), None));
        };
        let start = geo.to_local("start", self.start)?;
        let start_heading_deg = self.start_heading_deg.map(|h| {
            if h.is_finite() {
                geo.heading_to_local(start, h)
            } else {
                h
            }
        });
        let (bounds, shape) = geo.local_box(&self.bounds)?;
        let ring = |field: &str, ring: &[Point]| geo.local_ring(field, ring);
        let mut operating_area = self
            .operating_area
            .as_deref()
            .map(|area| ring("operating_area", area))
            .transpose()?;
        let mut no_fly_zones = self
            .no_fly_zones
            .iter()
            .enumerate()
            .map(|(i, zone)| {
                Ok(NoFlyZone {
                    polygon: ring(&format!("no_fly_zones[{i}].polygon"), &zone.polygon)?,
                    ..zone.clone()
                })
            })
            .collect::<Result<Vec<_>, PlanError>>()?;
        if let Some(fence) = &self.geofence {
            let (zones, area) = geofence::on_plane(fence, &geo, &start)?;
            no_fly_zones.extend(zones);
            if area.is_some() {
                if operating_area.is_some() {
                    return Err(PlanError::invalid(
                        "geofence",
                        "has an inclusion fence and the request an operating_area: give it once",
                    ));
                }
                operating_area = area;
            }
        }
        let local = PlanRequest {
            bounds,
            operating_area,
            no_fly_zones,
            geofence: None,
            bounds_shape: Some(shape),
            start,
            start_heading_deg,
            goal: geo.to_local("goal", self.goal)?,
            threats: geo.local_threats("threats", &self.threats)?,
            frame: Frame::Local,
            origin: None,
            ..self.clone()
        };
        Ok((Cow::Owned(local), Some(geo)))
    }

    /// The bounds the planners work in: as given in the `local` frame, the east-north
    /// rectangle holding the longitude-latitude box in `wgs84`.
    ///
    /// # Errors
    /// As [`PlanRequest::localised`], for the origin and the bounds.
    pub fn planning_bounds(&self) -> Result<Bounds, PlanError> {
        match self.geo_frame()? {
            Some(geo) => geo.local_box(&self.bounds).map(|(outer, _)| outer),
            None => Ok(self.bounds),
        }
    }

    /// The validated world of a localised request: bounds (with their true shape), the
    /// operating area, the vehicle, the threats and the no-fly zones.
    ///
    /// # Errors
    /// The first validation failure, naming the field.
    pub fn world(&self) -> Result<World, PlanError> {
        let polygon = |field: &str, ring: &Option<Vec<Point>>| {
            ring.as_deref()
                .map(|ring| Polygon::new(field, ring))
                .transpose()
        };
        World::new(self.bounds, self.vehicle, self.threats.clone())?
            .with_areas(
                self.bounds_shape.clone(),
                polygon("operating_area", &self.operating_area)?,
            )?
            .with_no_fly_zones(&self.no_fly_zones)
            .map(|world| world.with_traffic(self.traffic.clone()))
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

    /// Validates the request into a world and a problem.
    ///
    /// # Errors
    /// The first validation failure, naming the field.
    pub fn validate(&self) -> Result<(World, Problem), PlanError> {
        // The deadline counts the world's building (polygons are checked and indexed) too.
        let limits = self.limits.from_now();
        if self.geofence.is_some() {
            return Err(PlanError::invalid(
                "geofence",
                "applies only with `frame: \"wgs84\"` (a QGroundControl fence is in latitude and longitude)",
            ));
        }
        let world = self.world()?;
        self.departure()?;
        world.vehicle.check_work(&world.bounds, MAX_LATTICE_CELLS)?;
        let max_start_turn = world.vehicle.max_turn_per_step();
        world.check_endpoint("start", &self.start)?;
        world.check_endpoint("goal", &self.goal)?;
        let earliest = (self.goal - self.start).norm() / world.vehicle.speed_mps;
        world.check_goal_held_from(&self.goal, earliest)?;
        if self.start == self.goal {
            return Err(PlanError::invalid("goal", "must differ from the start"));
        }
        let start_angle = match self.start_heading_deg {
            Some(h) if !h.is_finite() => {
                return Err(PlanError::invalid(
                    "start_heading_deg",
                    "must be a finite number",
                ));
            }
            Some(h) => Some(heading_deg_to_angle(h)),
            None => None,
        };
        if !self.exposure_weight.is_finite() || self.exposure_weight < 0.0 {
            return Err(PlanError::invalid(
                "exposure_weight",
                "must be a finite number >= 0",
            ));
        }
        if self.limits.max_expansions == 0 {
            return Err(PlanError::invalid(
                "limits.max_expansions",
                "must be at least 1",
            ));
        }
        self.apf.validate()?;
        if self.limits.timeout_ms == 0 {
            return Err(PlanError::invalid(
                "limits.timeout_ms",
                "must be at least 1",
            ));
        }
        Ok((
            world,
            Problem {
                start: self.start,
                // The path begins at the start; its first step may turn one step's worth.
                departure: Departure::at_start(start_angle, max_start_turn),
                goal: self.goal,
                exposure_weight: self.exposure_weight,
                limits,
                start_time_s: 0.0,
                time_slack_s: 0.0,
            },
        ))
    }
}

/// Plans a static route.
///
/// # Errors
/// Validation errors, `no_route` (proved unreachable, or the search space exhausted),
/// `search_budget_exceeded`.
pub fn plan(request: &PlanRequest) -> Result<Plan, PlanError> {
    let (local, geo) = request.localised()?;
    GeoFrame::answer(geo.as_ref(), plan_local(&local))
}

fn plan_local(request: &PlanRequest) -> Result<Plan, PlanError> {
    let began = Instant::now();
    let (world, problem) = request.validate()?;
    match route_search(request.algorithm) {
        Some(search) => plan_route(&world, &problem, search, began),
        None => plan_field(&world, &problem, &request.apf, began),
    }
}
