//! A mission a station made without us — a QGroundControl `.plan`, a GeoJSON line or a flown
//! path — rebuilt as the autopilot will fly it (fixed wing: legs joined by arcs of the minimum
//! turn radius inside each corner, loiters as circles of their radius; multirotor: straight
//! legs) and judged in a world: its certificate and every breach in order along it.

use crate::error::{Budget, PlanError};
use crate::model::certificate::{Certificate, ClearanceClass, breaches, certify};
use crate::model::frame::{Frame, Positions};
use crate::model::geometry::Point;
use crate::model::path::{PathElement, TurnDirection, corner_arc};
use crate::model::route::{Route, TimedPathElement};
use crate::model::world::{Bounds, NoFlyZone, Threat, Vehicle};
use crate::request::geofence::GeoFence;
use crate::request::{PlanRequest, Scenario, polygon_vertices};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// What a validation is asked: the world (as a plan request gives it) and exactly one mission.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct ValidateRequest {
    /// Map rectangle, as in a plan request.
    pub bounds: Bounds,
    /// Polygon the mission must stay inside, as in a plan request.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = Option<Vec<Vec<f64>>>))]
    pub operating_area: Option<Vec<Point>>,
    /// A QGroundControl `geoFence` (`wgs84` only), as in a plan request.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub geofence: Option<GeoFence>,
    /// The vehicle: its speed times the path, its minimum turn radius shapes a fixed wing's
    /// corners and loiters.
    pub vehicle: Vehicle,
    /// Threats, as in a plan request.
    #[serde(default)]
    pub threats: Vec<Threat>,
    /// No-fly zones, as in a plan request.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub no_fly_zones: Vec<NoFlyZone>,
    /// How positions are given (`qgc_plan` needs `wgs84`).
    #[serde(default)]
    pub frame: Frame,
    /// With `wgs84`: the tangent plane's origin; the mission's first point when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = Option<Vec<f64>>, min_items = 2, max_items = 2))]
    pub origin: Option<Point>,
    /// When t = 0 is (RFC 3339), as in a plan request.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub departure_time: Option<String>,
    /// A QGroundControl `.plan` file's object as QGroundControl writes it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = Option<Object>))]
    pub qgc_plan: Option<Value>,
    /// A GeoJSON `LineString` geometry, or a `Feature` holding one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = Option<Object>))]
    pub geojson: Option<Value>,
    /// A flown path: `route.path` elements as an answer gives them (lines and arcs, their
    /// times ignored), flown as they are.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = Option<Vec<Object>>))]
    pub path: Option<Vec<Value>>,
    /// How the autopilot flies between the mission's points.
    #[serde(default)]
    pub vehicle_type: VehicleType,
}

/// How an autopilot joins a mission's points.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum VehicleType {
    /// Legs joined by an arc of `vehicle.min_turn_radius_m` tangent to both, inside the
    /// corner; loiters as circles of their radius.
    #[default]
    FixedWing,
    /// Straight legs through the points; loiters hover at their point.
    Multirotor,
}

impl ValidateRequest {
    /// How many polygon vertices its world gives (see [`polygon_vertices`]).
    #[must_use]
    pub fn polygon_vertices(&self) -> usize {
        polygon_vertices(
            self.operating_area.as_deref(),
            &self.no_fly_zones,
            self.geofence.as_ref(),
        )
    }
}

/// A validation's answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Validation {
    /// The mission's certificate as flown.
    pub certificate: Certificate,
    /// Every breach, in order along the path.
    pub violations: Vec<MissionViolation>,
    /// The path rebuilt as the autopilot flies it, as `route.path`: each element also
    /// carries `t_start_s` and `t_end_s`, seconds from the mission's start.
    #[cfg_attr(feature = "service", schema(value_type = Vec<PathElement>))]
    pub path: Vec<TimedPathElement>,
}

/// Something the mission enters (or leaves) that it must not, at its deepest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct MissionViolation {
    /// The index in `mission.items` (or the GeoJSON vertex) the aircraft is flying to then;
    /// absent for a path given as elements.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub item: Option<usize>,
    /// Where it is deepest: `[x, y]` metres, or `[lon, lat]` with `wgs84`.
    #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
    pub position: Point,
    /// When, seconds from the mission's start.
    pub time_s: f64,
    /// How deep, metres.
    pub depth_m: f64,
    /// What is entered (`lethal`, `no_fly_zone`) or left (`operating_area`, `bounds`).
    pub class: ClearanceClass,
    /// The threat's or zone's id.
    pub object_id: Option<String>,
}

/// Most mission items or points read.
pub const MAX_MISSION_ITEMS: usize = 2_000;

/// How far a fillet's tangent point may lie past the end of its leg and still fit, metres: a
/// QGroundControl file's seven decimals of a degree move a point by up to a centimetre, so
/// fillets that fitted exactly when planned may overlap by that much when read back. Lines
/// shorter than this between two fillets are left out.
const FIT_ROUNDING_M: f64 = 0.05;

/// MAVLink `MAV_CMD_NAV_WAYPOINT`.
pub(crate) const MAV_CMD_NAV_WAYPOINT: u16 = 16;
/// MAVLink `MAV_CMD_NAV_LOITER_UNLIM`: circle for ever (radius: parameter 3).
const MAV_CMD_NAV_LOITER_UNLIM: u16 = 17;
/// MAVLink `MAV_CMD_NAV_LOITER_TURNS`: circle some turns (radius: parameter 3).
const MAV_CMD_NAV_LOITER_TURNS: u16 = 18;
/// MAVLink `MAV_CMD_NAV_LOITER_TIME`: circle some time (radius: parameter 3).
const MAV_CMD_NAV_LOITER_TIME: u16 = 19;
/// MAVLink `MAV_CMD_NAV_RETURN_TO_LAUNCH`.
pub(crate) const MAV_CMD_NAV_RETURN_TO_LAUNCH: u16 = 20;
/// MAVLink `MAV_CMD_NAV_LAND`.
pub(crate) const MAV_CMD_NAV_LAND: u16 = 21;
/// MAVLink `MAV_CMD_NAV_TAKEOFF`.
pub(crate) const MAV_CMD_NAV_TAKEOFF: u16 = 22;
/// MAVLink `MAV_CMD_NAV_LOITER_TO_ALT`: circle to an altitude (radius: parameter 2).
const MAV_CMD_NAV_LOITER_TO_ALT: u16 = 31;

/// A point the autopilot flies to, the item it comes from and, for a loiter, its circle's
/// signed radius (positive clockwise, as MAVLink's).
type Stop = (Point, Option<usize>, Option<f64>);

/// A mission as the points the autopilot flies to.
struct Points {
    points: Vec<Stop>,
}

/// Validates a mission in its world.
///
/// # Errors
/// `invalid_input` naming the field: not exactly one mission, a file that is not a
/// QGroundControl plan (its `fileType`, its mission `version`, an item's missing or
/// non-numeric `params`, a complex item), a GeoJSON that is not a line, too many items, and
/// the world's own validation failures.
pub fn validate(request: &ValidateRequest) -> Result<Validation, PlanError> {
    let mission = read_mission(request)?;
    let first = match &mission {
        Given::Points(p) => p.points[0].0,
        Given::Path(e) => e[0].start(),
    };
    let scenario = Scenario::new(&world_request(request, first))?;
    let (path, items, kinked) = match mission {
        Given::Points(points) => {
            let local = points
                .points
                .iter()
                .enumerate()
                .map(|(i, (p, item, loiter))| {
                    Ok((
                        scenario.to_local(&format!("mission[{i}]"), *p)?,
                        *item,
                        *loiter,
                    ))
                })
                .collect::<Result<Vec<_>, PlanError>>()?;
            rebuilt(
                &local,
                request.vehicle_type,
                request.vehicle.min_turn_radius_m,
            )
        }
        Given::Path(elements) => {
            let local: Vec<PathElement> = match &scenario.geo {
                Some(geo) => elements
                    .iter()
                    .map(|e| e.mapped(&|p| geo.project(p)))
                    .collect(),
                None => elements,
            };
            let n = local.len();
            (local, vec![None; n], false)
        }
    };
    let world = &scenario.world;
    let mut route = Route {
        waypoints: Vec::new(),
        path,
        eta_s: Vec::new(),
        path_times: Vec::new(),
        certificate: None,
    }
    .timed(world.vehicle.speed_mps, 0.0);
    let (path, times) = (&route.path, &route.path_times);
    let deadline = scenario.local.limits.deadline;
    let late = || PlanError::SearchBudgetExceeded {
        limit: Budget::Time,
        expanded_nodes: 0,
        elapsed_ms: scenario.made().elapsed().as_secs_f64() * 1000.0,
    };
    let mut certificate = certify(world, path, times, 0.0, deadline).ok_or_else(late)?;
    if kinked {
        // A corner the minimum turn radius cannot round on its legs: flown as a point turn
        // it is no fixed wing's.
        certificate.min_turn_radius_m = Some(0.0);
        certificate.safe = false;
    }
    let mut violations: Vec<MissionViolation> = breaches(world, path, times, 0.0, deadline)
        .ok_or_else(late)?
        .into_iter()
        .map(|b| MissionViolation {
            item: items[b.element],
            position: b.position,
            time_s: b.time_s,
            depth_m: b.depth_m,
            class: b.class,
            object_id: b.object_id,
        })
        .collect();
    if let Some(geo) = &scenario.geo {
        let back = |p| geo.to_geographic(p);
        certificate.map_positions(&back);
        for v in &mut violations {
            v.position = back(v.position);
        }
        route.map_positions(&back);
    }
    Ok(Validation {
        certificate,
        violations,
        path: route.timed_path(),
    })
}

/// The mission a validation was given, read.
enum Given {
    /// Points the autopilot flies to (a plan's items, a line's vertices).
    Points(Points),
    /// A flown path, as it is.
    Path(Vec<PathElement>),
}

/// The one mission of `request`, read (see [`validate`]'s errors).
fn read_mission(request: &ValidateRequest) -> Result<Given, PlanError> {
    match (&request.qgc_plan, &request.geojson, &request.path) {
        (Some(plan), None, None) => {
            if request.frame != Frame::Wgs84 {
                return Err(PlanError::invalid(
                    "qgc_plan",
                    "needs `frame: \"wgs84\"` (a QGroundControl plan is in latitude and longitude)",
                ));
            }
            qgc_points(plan).map(Given::Points)
        }
        (None, Some(geojson), None) => geojson_points(geojson).map(Given::Points),
        (None, None, Some(path)) => path_elements(path).map(Given::Path),
        _ => Err(PlanError::invalid(
            "qgc_plan",
            "give exactly one mission: `qgc_plan`, `geojson` or `path`",
        )),
    }
}

/// A `route.path` as JSON, read and checked.
fn path_elements(path: &[Value]) -> Result<Vec<PathElement>, PlanError> {
    if path.is_empty() || path.len() > MAX_MISSION_ITEMS {
        return Err(PlanError::invalid(
            "path",
            format!("must hold 1 to {MAX_MISSION_ITEMS} elements"),
        ));
    }
    path.iter()
        .enumerate()
        .map(|(i, e)| {
            let element = serde_json::from_value::<TimedPathElement>(e.clone())
                .map(|timed| timed.element)
                .map_err(|why| {
                    PlanError::invalid(
                        format!("path[{i}]"),
                        format!("must be a line or an arc as in `route.path`: {why}"),
                    )
                })?;
            let radius = match element {
                PathElement::Arc { radius_m, .. } => radius_m,
                PathElement::Line { .. } => 1.0,
            };
            let (lo, hi) = element.bounding_box();
            if [lo.x, lo.y, hi.x, hi.y, radius]
                .iter()
                .all(|v| v.is_finite())
                && radius > 0.0
            {
                Ok(element)
            } else {
                Err(PlanError::invalid(
                    format!("path[{i}]"),
                    "must have finite positions and a positive radius",
                ))
            }
        })
        .collect()
}

/// The plan request whose world the mission is judged in (its start the mission's first point:
/// only the world is built from it).
fn world_request(request: &ValidateRequest, first: Point) -> PlanRequest {
    PlanRequest {
        bounds: request.bounds,
        operating_area: request.operating_area.clone(),
        geofence: request.geofence.clone(),
        start: first,
        start_heading_deg: None,
        goal: first,
        vehicle: request.vehicle,
        threats: request.threats.clone(),
        no_fly_zones: request.no_fly_zones.clone(),
        algorithm: crate::search::problem::Algorithm::default(),
        exposure_weight: 0.0,
        limits: crate::search::bounded::SearchLimits::default(),
        apf: crate::dynamic::apf::ApfParams::default(),
        frame: request.frame,
        origin: request.origin,
        departure_time: request.departure_time.clone(),
    }
}

/// The points a QGroundControl plan's mission flies to, from its planned home.
fn qgc_points(plan: &Value) -> Result<Points, PlanError> {
    if plan["fileType"] != "Plan" {
        return Err(PlanError::invalid(
            "qgc_plan.fileType",
            "must be \"Plan\" (a QGroundControl plan file)",
        ));
    }
    let mission = &plan["mission"];
    if mission["version"] != 2 {
        return Err(PlanError::invalid(
            "qgc_plan.mission.version",
            "must be 2 (the version QGroundControl writes)",
        ));
    }
    let home = lat_lon(
        &mission["plannedHomePosition"],
        "qgc_plan.mission.plannedHomePosition",
    )?;
    let items = mission["items"]
        .as_array()
        .ok_or_else(|| PlanError::invalid("qgc_plan.mission.items", "must be an array"))?;
    if items.len() > MAX_MISSION_ITEMS {
        return Err(PlanError::invalid(
            "qgc_plan.mission.items",
            format!("must hold at most {MAX_MISSION_ITEMS} items"),
        ));
    }
    let mut points = vec![(home, None, None)];
    for (i, item) in items.iter().enumerate() {
        points.extend(qgc_item(i, item, home)?);
    }
    if points.len() < 2 {
        return Err(PlanError::invalid(
            "qgc_plan.mission.items",
            "must hold at least one item that goes somewhere",
        ));
    }
    Ok(Points { points })
}

/// The point mission item `i` flies to (with its loiter radius), `None` for one that goes
/// nowhere; `home` is where a return to launch goes.
fn qgc_item(i: usize, item: &Value, home: Point) -> Result<Option<Stop>, PlanError> {
    let field = |name: &str| format!("qgc_plan.mission.items[{i}].{name}");
    if item["type"] != "SimpleItem" {
        return Err(PlanError::invalid(
            field("type"),
            format!(
                "{} items are not judged: convert them to waypoints in QGroundControl first",
                item["complexItemType"].as_str().unwrap_or("complex")
            ),
        ));
    }
    let command = item["command"]
        .as_u64()
        .and_then(|c| u16::try_from(c).ok())
        .ok_or_else(|| PlanError::invalid(field("command"), "must be a MAVLink command number"))?;
    if !matches!(
        command,
        MAV_CMD_NAV_WAYPOINT
            | MAV_CMD_NAV_LOITER_UNLIM
            | MAV_CMD_NAV_LOITER_TURNS
            | MAV_CMD_NAV_LOITER_TIME
            | MAV_CMD_NAV_RETURN_TO_LAUNCH
            | MAV_CMD_NAV_LAND
            | MAV_CMD_NAV_TAKEOFF
            | MAV_CMD_NAV_LOITER_TO_ALT
    ) {
        // Commands that go nowhere (speed, camera, jumps' targets) leave the path as it is.
        return Ok(None);
    }
    if command == MAV_CMD_NAV_RETURN_TO_LAUNCH {
        return Ok(Some((home, Some(i), None)));
    }
    let params = item["params"]
        .as_array()
        .filter(|p| p.len() == 7)
        .ok_or_else(|| PlanError::invalid(field("params"), "must be the item's 7 parameters"))?;
    let param = |k: usize| params[k].as_f64();
    let (Some(lat), Some(lon)) = (param(4), param(5)) else {
        return Err(PlanError::invalid(
            field("params"),
            "must give the latitude and longitude as parameters 5 and 6",
        ));
    };
    // A takeoff at 0, 0 is at home (PX4 writes a fixed wing's that way).
    let at = if command == MAV_CMD_NAV_TAKEOFF && lat == 0.0 && lon == 0.0 {
        home
    } else {
        Point::new(lon, lat)
    };
    let loiter = match command {
        MAV_CMD_NAV_LOITER_UNLIM | MAV_CMD_NAV_LOITER_TURNS | MAV_CMD_NAV_LOITER_TIME => {
            Some(param(2).unwrap_or(0.0))
        }
        MAV_CMD_NAV_LOITER_TO_ALT => Some(param(1).unwrap_or(0.0)),
        _ => None,
    };
    if loiter.is_some_and(|r| !r.is_finite()) {
        return Err(PlanError::invalid(
            field("params"),
            "a loiter radius must be a number",
        ));
    }
    Ok(Some((at, Some(i), loiter)))
}

/// `[lat, lon, …]` read as a position.
fn lat_lon(value: &Value, field: &str) -> Result<Point, PlanError> {
    match value.as_array().map(Vec::as_slice) {
        Some([lat, lon, ..]) => match (lat.as_f64(), lon.as_f64()) {
            (Some(lat), Some(lon)) => Ok(Point::new(lon, lat)),
            _ => Err(PlanError::invalid(
                field,
                "must be [latitude, longitude, altitude]",
            )),
        },
        _ => Err(PlanError::invalid(
            field,
            "must be [latitude, longitude, altitude]",
        )),
    }
}

/// The vertices of a GeoJSON `LineString` (or a `Feature` holding one).
fn geojson_points(geojson: &Value) -> Result<Points, PlanError> {
    let (geometry, field) = if geojson["type"] == "Feature" {
        (&geojson["geometry"], "geojson.geometry")
    } else {
        (geojson, "geojson")
    };
    if geometry["type"] != "LineString" {
        return Err(PlanError::invalid(
            format!("{field}.type"),
            "must be \"LineString\" (or a Feature holding one)",
        ));
    }
    let coordinates = geometry["coordinates"]
        .as_array()
        .filter(|c| (2..=MAX_MISSION_ITEMS).contains(&c.len()))
        .ok_or_else(|| {
            PlanError::invalid(
                format!("{field}.coordinates"),
                format!("must hold 2 to {MAX_MISSION_ITEMS} positions"),
            )
        })?;
    let points = coordinates
        .iter()
        .enumerate()
        .map(|(i, c)| match c.as_array().map(Vec::as_slice) {
            Some([x, y, ..]) => match (x.as_f64(), y.as_f64()) {
                (Some(x), Some(y)) if x.is_finite() && y.is_finite() => {
                    Ok((Point::new(x, y), Some(i), None))
                }
                _ => Err(PlanError::invalid(
                    format!("{field}.coordinates[{i}]"),
                    "must be numbers",
                )),
            },
            _ => Err(PlanError::invalid(
                format!("{field}.coordinates[{i}]"),
                "must be a position",
            )),
        })
        .collect::<Result<_, _>>()?;
    Ok(Points { points })
}

/// The path the autopilot flies through `points` (local), each element with the item it
/// flies to, and whether a fixed wing's corner could not be rounded on its legs.
fn rebuilt(
    points: &[Stop],
    vehicle: VehicleType,
    radius: f64,
) -> (Vec<PathElement>, Vec<Option<usize>>, bool) {
    // Repeated points (a takeoff at home, a loiter at the waypoint before) add no leg.
    let mut kept: Vec<Stop> = Vec::new();
    for &(p, item, loiter) in points {
        match kept.last_mut() {
            Some(last) if (last.0 - p).norm() < 1e-6 => {
                last.1 = item.or(last.1);
                last.2 = loiter.or(last.2);
            }
            _ => kept.push((p, item, loiter)),
        }
    }
    let waypoints: Vec<Point> = kept.iter().map(|k| k.0).collect();
    let (mut path, mut items, mut kinked) = (Vec::new(), Vec::new(), false);
    let mut from = waypoints[0];
    let push =
        |path: &mut Vec<PathElement>, items: &mut Vec<Option<usize>>, e: PathElement, item| {
            let least = match e {
                PathElement::Line { .. } => FIT_ROUNDING_M,
                PathElement::Arc { .. } => 0.0,
            };
            if e.length() > least {
                path.push(e);
                items.push(item);
            }
        };
    for k in 1..waypoints.len() {
        let (corner, item, loiter) = kept[k];
        let arc = (vehicle == VehicleType::FixedWing)
            .then(|| corner_arc(&waypoints, k, radius))
            .flatten();
        // A fillet fits when its tangent points lie on its legs: on the incoming one after
        // the corner before's fillet ended (a corner whose fillet does not fit is flown as
        // a point turn, which no fixed wing flies).
        let fits = arc.as_ref().is_some_and(|a| {
            let tangent = (a.start() - corner).norm();
            tangent <= (corner - from).norm() + FIT_ROUNDING_M
                && tangent <= (waypoints[k + 1] - corner).norm() + FIT_ROUNDING_M
        });
        match arc {
            Some(arc) if fits => {
                push(
                    &mut path,
                    &mut items,
                    PathElement::Line {
                        start: from,
                        end: arc.start(),
                    },
                    item,
                );
                push(&mut path, &mut items, arc, item);
                from = arc.end();
            }
            _ => {
                kinked |=
                    vehicle == VehicleType::FixedWing && arc.is_some() && k + 1 < waypoints.len();
                push(
                    &mut path,
                    &mut items,
                    PathElement::Line {
                        start: from,
                        end: corner,
                    },
                    item,
                );
                from = corner;
            }
        }
        if let (Some(r), VehicleType::FixedWing) = (loiter, vehicle) {
            // The loiter circle round its point, of its radius (the vehicle's when none is
            // given), flown from the side the aircraft comes from, in its direction.
            let r_loiter = if r.abs() > 0.0 { r.abs() } else { radius };
            let direction = if r < 0.0 {
                TurnDirection::Left
            } else {
                TurnDirection::Right
            };
            let back = waypoints[k - 1] - corner;
            let towards = if back.norm() > 0.0 {
                back / back.norm()
            } else {
                nalgebra::Vector2::x()
            };
            let entry = corner + towards * r_loiter;
            let opposite = corner - towards * r_loiter;
            for (start, end) in [(entry, opposite), (opposite, entry)] {
                push(
                    &mut path,
                    &mut items,
                    PathElement::Arc {
                        start,
                        end,
                        center: corner,
                        radius_m: r_loiter,
                        direction,
                    },
                    item,
                );
            }
        }
    }
    (path, items, kinked)
}
