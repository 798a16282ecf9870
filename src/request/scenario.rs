//! A station's plan request made, once, into what the core works in: the request moved to
//! the local plane, the geographic frame it came in, the true shape of its bounds and its
//! validated world. Plans, replans, deconfliction's repeated plans, missions and their maps
//! all start from one, so a request is localised and its world built a single time.

use crate::dynamic::apf::plan_field;
use crate::error::PlanError;
use crate::model::flyability::Departure;
use crate::model::frame::{Frame, GeoFrame, Positions};
use crate::model::geometry::{Point, heading_deg_to_angle};
use crate::model::polygon::Polygon;
use crate::model::world::{Airborne, MAX_LATTICE_CELLS, NoFlyZone, World};
use crate::request::{PlanRequest, geofence};
use crate::search::plan::{plan_route, route_search};
use crate::search::problem::{Plan, Problem};
use std::borrow::Cow;
use std::sync::Arc;
use std::time::Instant;

/// A plan request on the local plane with its validated world (see the module docs).
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The request as the station gave it (what sessions keep and exports write).
    pub given: PlanRequest,
    /// The request on the local plane (as given when it was `local`), its deadline fixed
    /// when the scenario was made.
    pub local: PlanRequest,
    /// The tangent plane of a `wgs84` request; `None` for `local`.
    pub geo: Option<GeoFrame>,
    /// The true shape of a `wgs84` box on the tangent plane, inside `local.bounds`.
    pub bounds_shape: Option<Polygon>,
    /// The validated world: bounds, areas, vehicle, threats, no-fly zones and, once given
    /// ([`Scenario::with_traffic`]), other aircraft.
    pub world: World,
    /// When the scenario began to be made: an answer's `planning_ms` counts from it.
    made: Instant,
}

impl Scenario {
    /// Localises `request` and validates its world.
    ///
    /// # Errors
    /// `invalid_input` naming the field: a position that is not a longitude and latitude
    /// within range of the origin, an `origin` or a `geofence` with the `local` frame, a
    /// fence's inclusion beside an `operating_area`, and the world's validation failures.
    pub fn new(request: &PlanRequest) -> Result<Self, PlanError> {
        let made = Instant::now();
        // The deadline counts the world's building (polygons are checked and indexed) too.
        let limits = request.limits.from_now();
        let (mut local, geo, bounds_shape) = localise(request)?;
        local.limits = limits;
        let area = local
            .operating_area
            .as_deref()
            .map(|ring| Polygon::new("operating_area", ring))
            .transpose()?;
        let world = World::new(local.bounds, local.vehicle, local.threats.clone())?
            .with_areas(bounds_shape.clone(), area)?
            .with_no_fly_zones(&local.no_fly_zones)?;
        Ok(Self {
            given: request.clone(),
            local,
            geo,
            bounds_shape,
            world,
            made,
        })
    }

    /// When the scenario began to be made, which is when its request's planning began.
    #[must_use]
    pub fn made(&self) -> Instant {
        self.made
    }

    /// The scenario among other aircraft `traffic` (on its plane and clock): itself when
    /// there are none.
    #[must_use]
    pub fn with_traffic(&self, traffic: &Arc<Airborne>) -> Cow<'_, Self> {
        if traffic.is_empty() && self.world.traffic.is_empty() {
            return Cow::Borrowed(self);
        }
        let mut among = self.clone();
        among.world = among.world.with_traffic(traffic.clone());
        Cow::Owned(among)
    }

    /// The static planning problem of the request: its start, heading, goal, exposure
    /// weight and limits, checked against the world.
    ///
    /// # Errors
    /// The first validation failure, naming the field.
    pub fn problem(&self) -> Result<Problem, PlanError> {
        let (request, world) = (&self.local, &self.world);
        request.departure()?;
        world.vehicle.check_work(&world.bounds, MAX_LATTICE_CELLS)?;
        world.check_endpoint("start", &request.start)?;
        world.check_endpoint("goal", &request.goal)?;
        let earliest = (request.goal - request.start).norm() / world.vehicle.speed_mps;
        world.check_goal_held_from(&request.goal, earliest)?;
        if request.start == request.goal {
            return Err(PlanError::invalid("goal", "must differ from the start"));
        }
        let start_angle = match request.start_heading_deg {
            Some(h) if !h.is_finite() => {
                return Err(PlanError::invalid(
                    "start_heading_deg",
                    "must be a finite number",
                ));
            }
            Some(h) => Some(heading_deg_to_angle(h)),
            None => None,
        };
        if !request.exposure_weight.is_finite() || request.exposure_weight < 0.0 {
            return Err(PlanError::invalid(
                "exposure_weight",
                "must be a finite number >= 0",
            ));
        }
        if request.limits.max_expansions == 0 {
            return Err(PlanError::invalid(
                "limits.max_expansions",
                "must be at least 1",
            ));
        }
        request.apf.validate()?;
        if request.limits.timeout_ms == 0 {
            return Err(PlanError::invalid(
                "limits.timeout_ms",
                "must be at least 1",
            ));
        }
        Ok(Problem {
            start: request.start,
            // The path begins at the start; its first step may turn one step's worth.
            departure: Departure::at_start(start_angle, world.vehicle.max_turn_per_step()),
            goal: request.goal,
            exposure_weight: request.exposure_weight,
            limits: request.limits,
            start_time_s: 0.0,
            time_slack_s: 0.0,
        })
    }

    /// Plans the static route with the request's algorithm, answered in its frame.
    ///
    /// # Errors
    /// [`Scenario::problem`]'s, `no_route` (proved unreachable, or the search space
    /// exhausted), `search_budget_exceeded`.
    pub fn plan(&self) -> Result<Plan, PlanError> {
        let planned = self
            .problem()
            .and_then(|problem| match route_search(self.local.algorithm) {
                Some(search) => plan_route(&self.world, &problem, search, self.made),
                None => plan_field(&self.world, &problem, &self.local.apf, self.made),
            });
        self.answer(planned.map(|plan| Plan {
            route: plan.route.certified(&self.world),
            ..plan
        }))
    }

    /// A position given in the request's frame, on the local plane; `field` names it in
    /// the error.
    ///
    /// # Errors
    /// `invalid_input` naming `field` when it is not a longitude and latitude within range
    /// of the origin.
    pub fn to_local(&self, field: &str, p: Point) -> Result<Point, PlanError> {
        self.geo.map_or(Ok(p), |geo| geo.to_local(field, p))
    }

    /// A planner's answer on the local plane in the request's frame ([`GeoFrame::answer`]).
    ///
    /// # Errors
    /// The planner's error, its positions in the request's frame.
    pub fn answer<T: Positions>(&self, planned: Result<T, PlanError>) -> Result<T, PlanError> {
        GeoFrame::answer(self.geo.as_ref(), planned)
    }
}

/// `request` on the local plane, with the geographic frame it was given in and the true shape
/// of its bounds (both `None` for `local`).
fn localise(
    request: &PlanRequest,
) -> Result<(PlanRequest, Option<GeoFrame>, Option<Polygon>), PlanError> {
    let Some(geo) = request.geo_frame()? else {
        if request.geofence.is_some() {
            return Err(PlanError::invalid(
                "geofence",
                "applies only with `frame: \"wgs84\"` (a QGroundControl fence is in latitude and longitude)",
            ));
        }
        return Ok((request.clone(), None, None));
    };
    let start = geo.to_local("start", request.start)?;
    let start_heading_deg = request.start_heading_deg.map(|h| {
        if h.is_finite() {
            geo.heading_to_local(start, h)
        } else {
            h
        }
    });
    let (bounds, shape) = geo.local_box(&request.bounds)?;
    let ring = |field: &str, ring: &[Point]| geo.local_ring(field, ring);
    let mut operating_area = request
        .operating_area
        .as_deref()
        .map(|area| ring("operating_area", area))
        .transpose()?;
    let mut no_fly_zones = request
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
    if let Some(fence) = &request.geofence {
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
        start,
        start_heading_deg,
        goal: geo.to_local("goal", request.goal)?,
        threats: geo.local_threats("threats", &request.threats)?,
        frame: Frame::Local,
        origin: None,
        ..request.clone()
    };
    Ok((local, Some(geo), Some(shape)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geographic() -> PlanRequest {
        let text = include_str!("../../examples/wgs84-mission.json");
        serde_json::from_str(text).unwrap()
    }

    /// A `wgs84` request is on its tangent plane before anything reads it as metres: its
    /// world spans kilometres (a box of a few tenths of a degree), not the degrees' numbers.
    #[test]
    fn a_geographic_request_is_validated_on_its_tangent_plane() {
        let request = geographic();
        let (world, problem) = request.validate().unwrap();
        let (width, height) = world.bounds.size();
        let (lon, lat) = (
            request.bounds.max.x - request.bounds.min.x,
            request.bounds.max.y - request.bounds.min.y,
        );
        let north = lat.to_radians() * 6_371_000.0;
        assert!(
            (height - north).abs() < 0.01 * north,
            "{height} m for {lat}°"
        );
        assert!(width > 1000.0 * lon, "{width} m for {lon}°");
        let scenario = Scenario::new(&request).unwrap();
        assert_eq!(scenario.given, request);
        assert_eq!(scenario.local.frame, Frame::Local);
        assert!(scenario.bounds_shape.is_some());
        assert_eq!(problem.start, scenario.local.start);
        let back = scenario.answer(Ok(scenario.local.start)).unwrap();
        assert!((back - request.start).norm() < 1e-9, "{back:?}");
    }
}
