//! Exports for ground stations: an RFC 7946 GeoJSON FeatureCollection of a mission (planning
//! area, lethal and exposure circles, routes, start, goal, detours) and a QGroundControl
//! `.plan` file of a route. Both need a geographic frame; drawings are made on the local
//! plane and placed with [`GeoFrame::to_geographic`].

use crate::dynamic::mission::{MissionEvent, MissionReport};
use crate::error::PlanError;
use crate::model::frame::GeoFrame;
use crate::model::geometry::Point;
use crate::model::path::densified;
use crate::model::polygon::doubled_area;
use crate::model::route::Route;
use crate::model::world::{Detection, NoFlyZone, Threat};
use crate::request::mission::MissionScenario;
use crate::request::validate::{
    MAV_CMD_NAV_LAND, MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV_CMD_NAV_TAKEOFF, MAV_CMD_NAV_WAYPOINT,
};
use crate::request::{PlanRequest, Scenario};
use geojson::{Feature, FeatureCollection, Geometry, JsonObject};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

/// Vertices of a circle's ring (every 5 degrees).
const CIRCLE_VERTICES: u32 = 72;
/// Vertices along each edge of the planning area.
const EDGE_VERTICES: u32 = 16;
/// Largest turn between exported points on an arc of the flown path, radians (5°): lines
/// drawn or flown between them stay within `R·(1 − cos 2.5°)`, under 0.1% of the radius,
/// of the arc.
pub const ARC_STEP: f64 = 0.0873;

fn feature(geometry: Geometry, properties: Value) -> Feature {
    let mut f = Feature::from(geometry);
    if let Value::Object(map) = properties {
        f.properties = Some(JsonObject::from_iter(map));
    }
    f
}

/// Decimal places of GeoJSON coordinates: 1e-7° is about 1 cm, more than enough and no
/// false precision (RFC 7946 §11.2).
const COORDINATE_SCALE: f64 = 1e7;

/// The `[lon, lat]` position of local `p`, rounded to [`COORDINATE_SCALE`].
fn position(geo: &GeoFrame, p: Point) -> [f64; 2] {
    let g = geo.to_geographic(p);
    [g.x, g.y].map(|d| (d * COORDINATE_SCALE).round() / COORDINATE_SCALE)
}

/// `[lon, lat]` positions of local `points`.
fn positions(geo: &GeoFrame, points: &[Point]) -> Vec<[f64; 2]> {
    points.iter().map(|p| position(geo, *p)).collect()
}

/// A closed ring, counter-clockwise (`ccw`) or clockwise, around `center` on the plane.
fn circle_ring(geo: &GeoFrame, center: Point, radius: f64, ccw: bool) -> Vec<[f64; 2]> {
    let sign = if ccw { 1.0 } else { -1.0 };
    let points: Vec<Point> = (0..CIRCLE_VERTICES)
        .map(|i| {
            let angle = sign * std::f64::consts::TAU * f64::from(i) / f64::from(CIRCLE_VERTICES);
            center + nalgebra::Vector2::new(angle.cos(), angle.sin()) * radius
        })
        .collect();
    close(positions(geo, &points))
}

fn close(mut ring: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    if let Some(&first) = ring.first() {
        ring.push(first);
    }
    ring
}

/// The ring of local `corners`, counter-clockwise, densified so its edges follow the plane.
fn plane_ring(geo: &GeoFrame, corners: &[Point]) -> Vec<[f64; 2]> {
    let mut points = Vec::new();
    for k in 0..corners.len() {
        let (a, b) = (corners[k], corners[(k + 1) % corners.len()]);
        points.extend(
            (0..EDGE_VERTICES).map(|i| a + (b - a) * (f64::from(i) / f64::from(EDGE_VERTICES))),
        );
    }
    if doubled_area(&points) < 0.0 {
        points.reverse();
    }
    close(positions(geo, &points))
}

/// The planning area: the true shape of a geographic box when the request has one, else
/// the rectangle `bounds`.
fn area_ring(geo: &GeoFrame, scenario: &Scenario) -> Vec<[f64; 2]> {
    let plan = &scenario.local;
    if let Some(shape) = &scenario.bounds_shape {
        return close(positions(geo, shape.vertices()));
    }
    let (min, max) = (plan.bounds.min, plan.bounds.max);
    plane_ring(
        geo,
        &[min, Point::new(max.x, min.y), max, Point::new(min.x, max.y)],
    )
}

/// A threat's lethal circle and exposure ring where it is at t = 0 (with its motion as
/// properties) and, when it moves, its track over `span` seconds (`threat_track`).
fn threat_features(
    geo: &GeoFrame,
    t: &Threat,
    radar: f64,
    known: bool,
    span: (f64, f64),
) -> Vec<Feature> {
    let (lethal, exposure) = (t.lethal_radius(radar), t.exposure_radius(radar));
    let lethal_ring = circle_ring(geo, t.center, lethal, true);
    let hole = circle_ring(geo, t.center, lethal, false);
    let motion = &t.motion;
    let with_motion = |mut properties: Value| {
        for (key, value) in [
            ("velocity_mps", json!(motion.velocity_mps)),
            ("active_from_s", json!(motion.active_from_s)),
            ("active_until_s", json!(motion.active_until_s)),
        ] {
            if !value.is_null() {
                properties[key] = value;
            }
        }
        properties
    };
    let mut features = vec![
        feature(
            Geometry::new_polygon([lethal_ring]),
            with_motion(
                json!({"kind": "lethal", "threat_id": t.id, "radius_m": lethal, "known": known}),
            ),
        ),
        feature(
            Geometry::new_polygon([circle_ring(geo, t.center, exposure, true), hole]),
            with_motion(
                json!({"kind": "exposure", "threat_id": t.id, "inner_radius_m": lethal, "radius_m": exposure, "known": known}),
            ),
        ),
    ];
    if motion
        .velocity_mps
        .is_some_and(|[x, y]| x != 0.0 || y != 0.0)
    {
        let (from, until) = span;
        features.push(feature(
            Geometry::new_line_string(positions(geo, &[t.center_at(from), t.center_at(until)])),
            json!({"kind": "threat_track", "threat_id": t.id, "from_s": from, "until_s": until}),
        ));
    }
    features
}

/// A route's line (with its times, and dates from `departure`) and its waypoints (each with
/// when it is passed).
fn route_features(
    geo: &GeoFrame,
    name: &str,
    route: &Route,
    departure: Option<time::OffsetDateTime>,
) -> Vec<Feature> {
    let (first, last) = (route.eta_s.first(), route.eta_s.last());
    let mut features = vec![feature(
        Geometry::new_line_string(positions(geo, &densified(&route.path, ARC_STEP))),
        json!({
            "kind": "route", "name": name, "eta_s": route.eta_s,
            "departure_s": first, "arrival_s": last,
            "departure_time": first.and_then(|t| date_at(departure, *t)),
            "arrival_time": last.and_then(|t| date_at(departure, *t)),
        }),
    )];
    for (k, (p, eta)) in route.waypoints.iter().zip(&route.eta_s).enumerate() {
        features.push(feature(
            Geometry::new_point(position(geo, *p)),
            json!({"kind": "waypoint", "route": name, "index": k, "eta_s": eta, "eta": date_at(departure, *eta)}),
        ));
    }
    features
}

/// Points of a flown path (densified) with the times they are flown, at `speed_mps` from
/// `t0` along the chords.
pub(crate) fn timed_points(points: &[Point], t0: f64, speed_mps: f64) -> Vec<(Point, f64)> {
    let mut t = t0;
    points
        .iter()
        .enumerate()
        .map(|(k, p)| {
            if k > 0 {
                t += (p - points[k - 1]).norm() / speed_mps;
            }
            (*p, t)
        })
        .collect()
}

/// `t` seconds after the departure time, RFC 3339.
fn date_at(departure: Option<time::OffsetDateTime>, t: f64) -> Option<String> {
    let at = departure? + time::Duration::seconds_f64(t);
    at.format(&time::format_description::well_known::Rfc3339)
        .ok()
}

/// The mission's map as GeoJSON: `mission` and `report` on the local plane of `geo`, the
/// flown (or current) route named `flown_name`. Features carry a `kind` property:
/// `planning_area`, `operating_area`, `no_fly_zone`, `lethal`, `exposure` (a ring around the
/// lethal circle; both where a moving threat is at t = 0), `threat_track`, `route` (with its
/// `eta_s`, and dates with a `departure_time`), `waypoint` (`eta_s`, `eta`), `start`, `goal`,
/// `threat_sensed`, `detour`, `detour_entry`, `detour_exit`.
#[must_use]
pub fn feature_collection(
    geo: &GeoFrame,
    mission: &MissionScenario,
    report: &MissionReport,
    flown_name: &str,
) -> FeatureCollection {
    let plan = &mission.scenario.local;
    let radar = plan.vehicle.radar_range_m;
    let mut features = vec![feature(
        Geometry::new_polygon([area_ring(geo, &mission.scenario)]),
        json!({"kind": "planning_area"}),
    )];
    if let Some(area) = &plan.operating_area {
        features.push(feature(
            Geometry::new_polygon([plane_ring(geo, area)]),
            json!({"kind": "operating_area"}),
        ));
    }
    let zone_feature = |zone: &NoFlyZone, known: bool| {
        feature(
            Geometry::new_polygon([plane_ring(geo, &zone.polygon)]),
            json!({"kind": "no_fly_zone", "zone_id": zone.id, "floor_m": zone.floor_m, "ceiling_m": zone.ceiling_m, "known": known}),
        )
    };
    features.extend(plan.no_fly_zones.iter().map(|z| zone_feature(z, true)));
    // Moving threats' tracks over the flight.
    let flown = &report.flown_route.eta_s;
    let span = (
        flown.first().copied().unwrap_or(0.0),
        flown.last().copied().unwrap_or(0.0),
    );
    for t in &plan.threats {
        features.extend(threat_features(geo, t, radar, true, span));
    }
    for detection in &mission.unknown_threats {
        match detection {
            Detection::Threat(t) => features.extend(threat_features(geo, t, radar, false, span)),
            Detection::Zone(z) => features.push(zone_feature(z, false)),
        }
    }
    let routes = [
        ("static_route", report.static_route.as_ref()),
        (flown_name, Some(&report.flown_route)),
    ];
    let departure = plan.departure().ok().flatten();
    for (name, route) in routes {
        if let Some(route) = route.filter(|r| !r.path.is_empty()) {
            features.extend(route_features(geo, name, route, departure));
        }
    }
    for (kind, p) in [("start", plan.start), ("goal", plan.goal)] {
        features.push(feature(
            Geometry::new_point(position(geo, p)),
            json!({"kind": kind}),
        ));
    }
    let mut detours = 0;
    for event in &report.events {
        match event {
            MissionEvent::ThreatSensed {
                threat_id,
                at,
                time_s,
            } => features.push(feature(
                Geometry::new_point(position(geo, *at)),
                json!({"kind": "threat_sensed", "threat_id": threat_id, "time_s": time_s}),
            )),
            MissionEvent::Detour { detour: d } => {
                detours += 1;
                let about =
                    json!({"index": detours, "method": d.method, "threat_ids": d.threat_ids});
                let with_kind = |kind: &str| {
                    let mut p = about.clone();
                    p["kind"] = json!(kind);
                    p
                };
                if d.waypoints.len() >= 2 {
                    features.push(feature(
                        Geometry::new_line_string(positions(geo, &d.waypoints)),
                        with_kind("detour"),
                    ));
                }
                features.push(feature(
                    Geometry::new_point(position(geo, d.entry)),
                    with_kind("detour_entry"),
                ));
                features.push(feature(
                    Geometry::new_point(position(geo, d.exit)),
                    with_kind("detour_exit"),
                ));
            }
            MissionEvent::ReplanFailed { code, at } => features.push(feature(
                Geometry::new_point(position(geo, *at)),
                json!({"kind": "replan_failed", "code": code}),
            )),
            MissionEvent::RouteKept { .. } => {}
        }
    }
    FeatureCollection::new(features)
}

/// MAVLink `MAV_FRAME_MISSION`: a command without a position.
const MAV_FRAME_MISSION: u8 = 2;
/// MAVLink `MAV_FRAME_GLOBAL_RELATIVE_ALT`: altitudes above home.
const MAV_FRAME_GLOBAL_RELATIVE_ALT: u8 = 3;
/// MAVLink `MAV_TYPE_FIXED_WING`.
const MAV_TYPE_FIXED_WING: u8 = 1;
/// How close the route's start must be to the launch point for a takeoff there, metres.
const LAUNCH_TOLERANCE_M: f64 = 0.01;
/// Climb-out pitch of a takeoff item, degrees: PX4's fixed-wing minimum pitch and
/// ArduPilot Plane's takeoff pitch are both its first parameter.
const TAKEOFF_PITCH_DEG: f64 = 15.0;

/// The autopilot a QGroundControl plan is for: QGroundControl refuses to send a plan whose
/// firmware type is not the connected vehicle's.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "lowercase")]
pub enum Firmware {
    /// PX4 (`MAV_AUTOPILOT_PX4`, 12).
    #[default]
    Px4,
    /// ArduPilot (`MAV_AUTOPILOT_ARDUPILOTMEGA`, 3).
    Ardupilot,
}

impl Firmware {
    /// The `MAV_AUTOPILOT` value.
    #[must_use]
    pub fn mav_autopilot(self) -> u8 {
        match self {
            Firmware::Px4 => 12,
            Firmware::Ardupilot => 3,
        }
    }
}

/// What a QGroundControl plan does at the goal.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "lowercase")]
pub enum Finish {
    /// Nothing: the autopilot does what it does at a mission's end.
    #[default]
    None,
    /// The last waypoint becomes `MAV_CMD_NAV_LAND` at the goal, approached along the
    /// route's last leg.
    Land,
    /// `MAV_CMD_NAV_RETURN_TO_LAUNCH` after the goal: the autopilot's own way home, which
    /// the planner has not checked against the threats.
    Rtl,
}

/// How a route is written as a QGroundControl plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanFile {
    /// Flight altitude above home, metres.
    pub altitude_m: f64,
    /// Ground elevation of the launch point above mean sea level, metres: the planned home
    /// position's altitude (0 when unknown; the items' altitudes are relative to home).
    pub home_altitude_amsl_m: f64,
    /// The autopilot.
    pub firmware: Firmware,
    /// A `MAV_CMD_NAV_TAKEOFF` at the launch point first (the route must start there).
    pub takeoff: bool,
    /// What happens at the goal.
    pub finish: Finish,
}

/// A positioned item (`MAV_FRAME_GLOBAL_RELATIVE_ALT`) with its first parameter.
fn nav_item(command: u16, param1: f64, at: Point, altitude_m: f64) -> Value {
    json!({
        "type": "SimpleItem",
        "autoContinue": true,
        "command": command,
        "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT,
        "params": [param1, 0, 0, null, at.y, at.x, altitude_m],
        "Altitude": altitude_m,
        "AltitudeMode": 1,
        "AMSLAltAboveTerrain": null,
    })
}

/// The geofence of a plan file: the lethal circles and the no-fly zones as exclusions, the
/// operating area (or the bounds) as the inclusion, and the fence the request gave as it was.
fn geofence(request: &PlanRequest) -> Value {
    let radar = request.vehicle.radar_range_m;
    let mut circles: Vec<Value> = request
        .threats
        .iter()
        .map(|t| {
            json!({
                "circle": {"center": [t.center.y, t.center.x], "radius": radar + t.r_min_m},
                "inclusion": false,
                "version": 1,
            })
        })
        .collect();
    // A fence the request brought goes back out as it came.
    let given = request.geofence.as_ref();
    let given_inclusion = given.is_some_and(|g| {
        g.polygons.iter().any(|p| p.inclusion) || g.circles.iter().any(|c| c.inclusion)
    });
    circles.extend(given.into_iter().flat_map(|g| &g.circles).map(|c| {
        json!({"circle": {"center": c.circle.center, "radius": c.circle.radius}, "inclusion": c.inclusion, "version": 1})
    }));
    // A vehicle must be inside one of the inclusion fences: the operating area (which lies
    // in the bounds) when there is one, else the bounds. Fence polygons are open rings.
    let (min, max) = (request.bounds.min, request.bounds.max);
    let fence = |ring: &[Point]| {
        let open = match ring {
            [first, .., last] if first == last => &ring[..ring.len() - 1],
            _ => ring,
        };
        open.iter().map(|p| [p.y, p.x]).collect::<Vec<_>>()
    };
    let area: Option<Vec<[f64; 2]>> = match &request.operating_area {
        Some(ring) => Some(fence(ring)),
        None if given_inclusion => None,
        None => Some(vec![
            [min.y, min.x],
            [min.y, max.x],
            [max.y, max.x],
            [max.y, min.x],
        ]),
    };
    let mut polygons: Vec<Value> = area
        .into_iter()
        .map(|area| json!({"polygon": area, "inclusion": true, "version": 1}))
        .collect();
    polygons.extend(
        given
            .into_iter()
            .flat_map(|g| &g.polygons)
            .map(|p| json!({"polygon": p.polygon, "inclusion": p.inclusion, "version": 1})),
    );
    polygons.extend(
        request
            .no_fly_zones
            .iter()
            .map(|zone| json!({"polygon": fence(&zone.polygon), "inclusion": false, "version": 1})),
    );
    json!({"version": 2, "circles": circles, "polygons": polygons})
}

/// A QGroundControl plan (`fileType: Plan`) flying `route` (on the local plane of `geo`) as
/// `file` says. The planned home is the launch point (`request.start`, also after replans
/// have moved the route's start to the aircraft's pose); the flown path follows as
/// `MAV_CMD_NAV_WAYPOINT`s, every line's end and points at most 5° apart on every arc.
/// Dense arc points rather than corner waypoints because an autopilot turns at a corner with
/// its own radius and acceptance logic, which need not keep the planned clearance; flying
/// short legs along the planned arcs does. The threats' lethal circles and the no-fly zones
/// are exclusion geofences and the operating area (or the bounds) the inclusion one;
/// `request` is in `wgs84`.
///
/// # Errors
/// `invalid_input` naming `takeoff` when a takeoff is asked for but the route no longer
/// starts at the launch point (it was replanned in flight).
pub fn qgc_plan(
    geo: &GeoFrame,
    request: &PlanRequest,
    route: &Route,
    file: &PlanFile,
) -> Result<Value, PlanError> {
    let launch = request.start;
    let starts_at_launch = route
        .path
        .first()
        .is_some_and(|e| (e.start() - geo.project(launch)).norm() < LAUNCH_TOLERANCE_M);
    if file.takeoff && !starts_at_launch {
        return Err(PlanError::invalid(
            "takeoff",
            "the route was replanned in flight and starts at the aircraft's pose, not at the launch point",
        ));
    }
    let timed = timed_points(
        &densified(&route.path, ARC_STEP),
        route.eta_s.first().copied().unwrap_or(0.0),
        request.vehicle.speed_mps,
    );
    let etas: Vec<f64> = timed.iter().map(|(_, t)| *t).collect();
    let points: Vec<Point> = timed.iter().map(|(p, _)| geo.to_geographic(*p)).collect();
    let altitude = file.altitude_m;
    let mut items = Vec::new();
    if file.takeoff {
        items.push(nav_item(
            MAV_CMD_NAV_TAKEOFF,
            TAKEOFF_PITCH_DEG,
            launch,
            altitude,
        ));
    }
    // The aircraft is at the route's first point: the items fly from there.
    // Each waypoint says when it is planned to be passed (ground stations ignore the key).
    items.extend(points.iter().zip(&etas).skip(1).map(|(p, eta)| {
        let mut item = nav_item(MAV_CMD_NAV_WAYPOINT, 0.0, *p, altitude);
        item["uav_planner_eta_s"] = json!(eta);
        item
    }));
    match file.finish {
        Finish::None => {}
        Finish::Land => {
            if let (Some(last), Some(goal)) = (items.last_mut(), points.last()) {
                *last = nav_item(MAV_CMD_NAV_LAND, 0.0, *goal, 0.0);
            }
        }
        Finish::Rtl => items.push(json!({
            "type": "SimpleItem",
            "autoContinue": true,
            "command": MAV_CMD_NAV_RETURN_TO_LAUNCH,
            "frame": MAV_FRAME_MISSION,
            "params": [0, 0, 0, 0, 0, 0, 0],
        })),
    }
    for (i, item) in items.iter_mut().enumerate() {
        item["doJumpId"] = json!(i + 1);
    }
    Ok(json!({
        "fileType": "Plan",
        "version": 1,
        "groundStation": "QGroundControl",
        "mission": {
            "version": 2,
            "firmwareType": file.firmware.mav_autopilot(),
            "vehicleType": MAV_TYPE_FIXED_WING,
            "cruiseSpeed": request.vehicle.speed_mps,
            "hoverSpeed": request.vehicle.speed_mps,
            "globalPlanAltitudeMode": 1,
            "plannedHomePosition": [launch.y, launch.x, file.home_altitude_amsl_m],
            "items": items,
        },
        "geoFence": geofence(request),
        "rallyPoints": {"version": 2, "points": []},
    }))
}
