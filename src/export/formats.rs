//! Exports for ground stations: an RFC 7946 GeoJSON FeatureCollection of a mission (planning
//! area, lethal and exposure circles, routes, start, goal, detours) and a QGroundControl
//! `.plan` file of a route. Both need a geographic frame; drawings are made on the local
//! plane and placed with [`GeoFrame::to_geographic`].

use crate::dynamic::mission::{MissionEvent, MissionReport};
use crate::model::frame::GeoFrame;
use crate::model::geometry::Point;
use crate::model::path::densified;
use crate::model::route::Route;
use crate::model::world::{Bounds, Threat};
use crate::request::PlanRequest;
use crate::request::mission::Mission;
use geojson::{Feature, FeatureCollection, Geometry, JsonObject};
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

/// The `[lon, lat]` position of local `p`.
fn position(geo: &GeoFrame, p: Point) -> [f64; 2] {
    let g = geo.to_geographic(p);
    [g.x, g.y]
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

/// The rectangle `bounds`, counter-clockwise, densified so its edges follow the plane.
fn area_ring(geo: &GeoFrame, bounds: &Bounds) -> Vec<[f64; 2]> {
    let (min, max) = (bounds.min, bounds.max);
    let corners = [min, Point::new(max.x, min.y), max, Point::new(min.x, max.y)];
    let mut points = Vec::new();
    for k in 0..4 {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        points.extend(
            (0..EDGE_VERTICES).map(|i| a + (b - a) * (f64::from(i) / f64::from(EDGE_VERTICES))),
        );
    }
    close(positions(geo, &points))
}

fn threat_features(geo: &GeoFrame, t: &Threat, radar: f64, known: bool) -> [Feature; 2] {
    let (lethal, exposure) = (t.lethal_radius(radar), t.exposure_radius(radar));
    let lethal_ring = circle_ring(geo, t.center, lethal, true);
    let hole = circle_ring(geo, t.center, lethal, false);
    [
        feature(
            Geometry::new_polygon([lethal_ring]),
            json!({"kind": "lethal", "threat_id": t.id, "radius_m": lethal, "known": known}),
        ),
        feature(
            Geometry::new_polygon([circle_ring(geo, t.center, exposure, true), hole]),
            json!({"kind": "exposure", "threat_id": t.id, "inner_radius_m": lethal, "radius_m": exposure, "known": known}),
        ),
    ]
}

/// The mission's map as GeoJSON: `mission` and `report` on the local plane of `geo`, the
/// flown (or current) route named `flown_name`. Features carry a `kind` property:
/// `planning_area`, `lethal`, `exposure` (a ring around the lethal circle), `route`, `start`,
/// `goal`, `threat_sensed`, `detour`, `detour_entry`, `detour_exit`.
#[must_use]
pub fn feature_collection(
    geo: &GeoFrame,
    mission: &Mission,
    report: &MissionReport,
    flown_name: &str,
) -> FeatureCollection {
    let plan = &mission.plan;
    let radar = plan.vehicle.radar_range_m;
    let mut features = vec![feature(
        Geometry::new_polygon([area_ring(geo, &plan.bounds)]),
        json!({"kind": "planning_area"}),
    )];
    for t in &plan.threats {
        features.extend(threat_features(geo, t, radar, true));
    }
    for t in &mission.unknown_threats {
        features.extend(threat_features(geo, t, radar, false));
    }
    let routes = [
        ("static_route", report.static_route.as_ref()),
        (flown_name, Some(&report.flown_route)),
    ];
    for (name, route) in routes {
        if let Some(route) = route.filter(|r| !r.path.is_empty()) {
            features.push(feature(
                Geometry::new_line_string(positions(geo, &densified(&route.path, ARC_STEP))),
                json!({"kind": "route", "name": name}),
            ));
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
            MissionEvent::ThreatSensed { threat_id, at } => features.push(feature(
                Geometry::new_point(position(geo, *at)),
                json!({"kind": "threat_sensed", "threat_id": threat_id}),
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

/// MAVLink `MAV_CMD_NAV_WAYPOINT`.
const MAV_CMD_NAV_WAYPOINT: u16 = 16;
/// MAVLink `MAV_FRAME_GLOBAL_RELATIVE_ALT`: altitudes above home.
const MAV_FRAME_GLOBAL_RELATIVE_ALT: u8 = 3;
/// MAVLink `MAV_TYPE_FIXED_WING`.
const MAV_TYPE_FIXED_WING: u8 = 1;
/// MAVLink `MAV_AUTOPILOT_PX4`.
const MAV_AUTOPILOT_PX4: u8 = 12;

/// A QGroundControl plan (`fileType: Plan`) flying `route` (on the local plane of `geo`) at
/// `altitude_m` above home: home is the route's start, and its flown path follows as
/// `MAV_CMD_NAV_WAYPOINT`s, every line's end and points at most 5° apart on every arc. Dense
/// arc points rather than corner waypoints because an autopilot turns at a corner with its
/// own radius and acceptance logic, which need not keep the planned clearance; flying
/// short legs along the planned arcs does. The threats' lethal circles are exclusion
/// geofences and the operating area an inclusion one; `request` is in `wgs84`.
#[must_use]
pub fn qgc_plan(geo: &GeoFrame, request: &PlanRequest, route: &Route, altitude_m: f64) -> Value {
    let points: Vec<Point> = densified(&route.path, ARC_STEP)
        .into_iter()
        .map(|p| geo.to_geographic(p))
        .collect();
    let home = points.first().copied().unwrap_or(request.start);
    let items: Vec<Value> = points
        .iter()
        .skip(1)
        .enumerate()
        .map(|(i, p)| {
            json!({
                "type": "SimpleItem",
                "autoContinue": true,
                "command": MAV_CMD_NAV_WAYPOINT,
                "doJumpId": i + 1,
                "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT,
                "params": [0, 0, 0, null, p.y, p.x, altitude_m],
                "Altitude": altitude_m,
                "AltitudeMode": 1,
                "AMSLAltAboveTerrain": null,
            })
        })
        .collect();
    let radar = request.vehicle.radar_range_m;
    let circles: Vec<Value> = request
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
    let (min, max) = (request.bounds.min, request.bounds.max);
    let area = [
        [min.y, min.x],
        [min.y, max.x],
        [max.y, max.x],
        [max.y, min.x],
    ];
    json!({
        "fileType": "Plan",
        "version": 1,
        "groundStation": "QGroundControl",
        "mission": {
            "version": 2,
            "firmwareType": MAV_AUTOPILOT_PX4,
            "vehicleType": MAV_TYPE_FIXED_WING,
            "cruiseSpeed": request.vehicle.speed_mps,
            "hoverSpeed": request.vehicle.speed_mps,
            "globalPlanAltitudeMode": 1,
            "plannedHomePosition": [home.y, home.x, altitude_m],
            "items": items,
        },
        "geoFence": {
            "version": 2,
            "circles": circles,
            "polygons": [{"polygon": area, "inclusion": true, "version": 1}],
        },
        "rallyPoints": {"version": 2, "points": []},
    })
}
