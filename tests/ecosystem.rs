//! Ground-station formats against a real server: a paper mission flown in WGS84 through
//! `/v1/plan` and `/v1/replan`, then exported as GeoJSON (checked against RFC 7946's rules),
//! as a QGroundControl plan (checked against the format's required fields) and as SVG;
//! `/v1/simulate` answering in each media type; local missions refusing geographic exports.
// Drives the service (its router, binary or stores): needs the `service` feature.
#![cfg(feature = "service")]

mod common;

use common::{geographic_scenario, get, post, scenario, serve_memory};
use reqwest::{Client, StatusCode};
use serde_json::{Value, json};
use uav_planner::service::ServiceConfig;

async fn start() -> String {
    serve_memory(100, ServiceConfig::default()).await
}

/// Sends `request`; the status, the media type and the body text.
async fn answer(request: reqwest::RequestBuilder) -> (StatusCode, String, String) {
    let response = request.send().await.unwrap();
    let media = response.headers()["content-type"]
        .to_str()
        .unwrap()
        .to_owned();
    (response.status(), media, response.text().await.unwrap())
}

async fn fetch(base: &str, path: &str) -> (StatusCode, String, String) {
    answer(Client::new().get(format!("{base}{path}"))).await
}

async fn simulate_as(base: &str, mission: &Value, accept: &str) -> (StatusCode, String, String) {
    let request = Client::new().post(format!("{base}/v1/simulate"));
    answer(request.header("accept", accept).json(mission)).await
}

fn position(v: &Value) -> [f64; 2] {
    let p = v.as_array().expect("a position is an array");
    assert!(p.len() >= 2, "a position has at least two numbers");
    let (lon, lat) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
    assert!((-180.0..=180.0).contains(&lon) && (-90.0..=90.0).contains(&lat));
    [lon, lat]
}

/// Twice the signed area of a ring, positive when counter-clockwise.
fn signed_area(ring: &[[f64; 2]]) -> f64 {
    ring.windows(2)
        .map(|w| w[0][0] * w[1][1] - w[1][0] * w[0][1])
        .sum()
}

/// Checks RFC 7946's rules on a FeatureCollection: types, `[lon, lat]` positions near
/// `near`, closed linear rings of four or more positions, exteriors counter-clockwise and
/// holes clockwise (§3.1.6), and a properties member on every feature; returns the features.
fn check_rfc7946(collection: &Value, near: [f64; 2]) -> Vec<Value> {
    assert_eq!(collection["type"], "FeatureCollection");
    let features = collection["features"].as_array().unwrap().clone();
    for f in &features {
        assert_eq!(f["type"], "Feature");
        assert!(f["properties"].is_object(), "{f}");
        let geometry = &f["geometry"];
        let coordinates = &geometry["coordinates"];
        let close_to_mission = |p: [f64; 2]| {
            assert!(
                (p[0] - near[0]).abs() < 3.0 && (p[1] - near[1]).abs() < 3.0,
                "{p:?} is not [lon, lat] near {near:?}"
            );
            for d in p {
                let decimals = d.to_string().split('.').nth(1).map_or(0, str::len);
                assert!(decimals <= 7, "{d} has more than 7 decimals");
            }
        };
        match geometry["type"].as_str().unwrap() {
            "Point" => close_to_mission(position(coordinates)),
            "LineString" => {
                let line: Vec<_> = coordinates
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(position)
                    .collect();
                assert!(line.len() >= 2);
                line.into_iter().for_each(close_to_mission);
            }
            "Polygon" => {
                for (k, ring) in coordinates.as_array().unwrap().iter().enumerate() {
                    let ring: Vec<_> = ring.as_array().unwrap().iter().map(position).collect();
                    assert!(ring.len() >= 4, "a linear ring has four or more positions");
                    assert_eq!(ring.first(), ring.last(), "a linear ring is closed");
                    let area = signed_area(&ring);
                    if k == 0 {
                        assert!(area > 0.0, "exterior rings are counter-clockwise");
                    } else {
                        assert!(area < 0.0, "holes are clockwise");
                    }
                    ring.into_iter().for_each(close_to_mission);
                }
            }
            other => panic!("unexpected geometry {other}"),
        }
    }
    features
}

fn of_kind<'a>(features: &'a [Value], kind: &str) -> Vec<&'a Value> {
    features
        .iter()
        .filter(|f| f["properties"]["kind"] == kind)
        .collect()
}

fn metres_apart(a: [f64; 2], b: [f64; 2]) -> f64 {
    use geographiclib_rs::{Geodesic, InverseGeodesic};
    Geodesic::wgs84().inverse(a[1], a[0], b[1], b[0])
}

/// Checks what QGroundControl's loader requires of a plan file (`_loadJsonMissionFileV2`,
/// `MissionItem::load`, `SimpleMissionItem::load`, the geofence and rally loaders): the file
/// and mission keys with their types, a planned home with an altitude, every item's type,
/// frame, command, seven parameters (the first four numbers or null) and `autoContinue`,
/// all three altitude keys or none, unique `doJumpId`s. Returns the mission's items.
fn check_qgc_loads(qgc: &Value) -> Vec<Value> {
    assert_eq!(qgc["fileType"], "Plan");
    assert_eq!(qgc["version"], 1);
    assert!(qgc["groundStation"].is_string());
    let m = &qgc["mission"];
    assert_eq!(m["version"], 2);
    for field in [
        "firmwareType",
        "vehicleType",
        "cruiseSpeed",
        "hoverSpeed",
        "globalPlanAltitudeMode",
    ] {
        assert!(m[field].is_number(), "mission.{field}");
    }
    let home = m["plannedHomePosition"].as_array().unwrap();
    assert_eq!(home.len(), 3, "the planned home carries an altitude");
    assert!(home.iter().all(Value::is_number));
    let items = m["items"].as_array().unwrap().clone();
    let mut jump_ids = std::collections::HashSet::new();
    for item in &items {
        assert_eq!(item["type"], "SimpleItem");
        assert!(item["frame"].is_u64() && item["command"].is_u64(), "{item}");
        assert!(item["autoContinue"].is_boolean());
        let params = item["params"].as_array().unwrap();
        assert_eq!(params.len(), 7);
        assert!(params[..4].iter().all(|p| p.is_number() || p.is_null()));
        assert!(params[4..].iter().all(Value::is_number));
        let altitude_keys = ["AltitudeMode", "Altitude", "AMSLAltAboveTerrain"];
        let present = altitude_keys
            .iter()
            .filter(|k| item.get(**k).is_some())
            .count();
        assert!(
            present == 0 || present == 3,
            "all altitude keys or none: {item}"
        );
        assert!(jump_ids.insert(item["doJumpId"].as_u64().unwrap()));
    }
    assert_eq!(qgc["geoFence"]["version"], 2);
    for circle in qgc["geoFence"]["circles"].as_array().unwrap() {
        assert!(circle["inclusion"].is_boolean() && circle["circle"]["radius"].is_number());
        assert_eq!(circle["circle"]["center"].as_array().unwrap().len(), 2);
    }
    for polygon in qgc["geoFence"]["polygons"].as_array().unwrap() {
        assert!(polygon["inclusion"].is_boolean());
        assert!(polygon["polygon"].as_array().unwrap().len() >= 3);
    }
    assert_eq!(qgc["rallyPoints"]["version"], 2);
    items
}

/// The `[lon, lat]` of an item (its params 6 and 5).
fn item_position(item: &Value) -> [f64; 2] {
    [
        item["params"][5].as_f64().unwrap(),
        item["params"][4].as_f64().unwrap(),
    ]
}

/// Checks an exported plan of a route flown from the launch point `launch` (home, at
/// `home_altitude` above sea level) to `goal` at 120 m with `fences` exclusion circles, for
/// `firmware`: every item a `MAV_CMD_NAV_WAYPOINT` unless `finish` (MAVLink command) ends it.
fn check_qgc_plan(qgc: &Value, launch: [f64; 2], goal: [f64; 2], fences: usize, expect: Export) {
    let items = check_qgc_loads(qgc);
    let m = &qgc["mission"];
    assert_eq!(m["firmwareType"], expect.firmware);
    let home = m["plannedHomePosition"].as_array().unwrap();
    let home_at = [home[1].as_f64().unwrap(), home[0].as_f64().unwrap()];
    assert!(
        metres_apart(home_at, launch) < 0.01,
        "home is the launch point"
    );
    assert_eq!(
        home[2], expect.home_altitude,
        "home carries the ground elevation"
    );
    assert!(items.len() >= 2);
    let (last, route) = items.split_last().unwrap();
    for item in route {
        assert_eq!(item["command"], 16, "MAV_CMD_NAV_WAYPOINT");
        assert_eq!(item["frame"], 3, "MAV_FRAME_GLOBAL_RELATIVE_ALT");
        assert_eq!(item["params"][6], 120.0);
        assert_eq!(item["Altitude"], 120.0);
    }
    assert_eq!(last["command"], expect.finish);
    match expect.finish {
        // Return to launch has no position; the goal is the waypoint before it.
        20 => {
            assert_eq!(last["frame"], 2, "MAV_FRAME_MISSION");
            assert!(metres_apart(item_position(route.last().unwrap()), goal) < 0.01);
        }
        // A landing is at the goal, on the ground.
        21 => {
            assert!(metres_apart(item_position(last), goal) < 0.01);
            assert_eq!(last["params"][6], 0.0);
        }
        _ => assert!(
            metres_apart(item_position(last), goal) < 0.01,
            "ends at the goal"
        ),
    }
    assert_eq!(qgc["geoFence"]["circles"].as_array().unwrap().len(), fences);
}

/// What an export was asked for: `firmwareType`, the home's altitude, the last command.
#[derive(Clone, Copy)]
struct Export {
    firmware: u64,
    home_altitude: f64,
    finish: u64,
}

const PX4_PLAIN: Export = Export {
    firmware: 12,
    home_altitude: 0.0,
    finish: 16,
};

/// The replanned session `geo-1`'s QGroundControl exports: home at the `launch` point, the
/// items flying on from the replan's `entry` to the `goal`, each option as asked, and a
/// takeoff refused now that the route starts in flight.
async fn check_qgc_exports(base: &str, launch: [f64; 2], entry: [f64; 2], goal: [f64; 2]) {
    let (status, media, text) = fetch(base, "/v1/sessions/geo-1/mission.plan?altitude_m=120").await;
    assert_eq!(status, StatusCode::OK, "{text}");
    assert_eq!(media, "application/json");
    let qgc: Value = serde_json::from_str(&text).unwrap();
    check_qgc_plan(&qgc, launch, goal, 3, PX4_PLAIN);
    let first = item_position(&qgc["mission"]["items"][0]);
    assert!(
        metres_apart(first, entry) < 2000.0,
        "after the replan the items fly on from the pose"
    );
    for (query, expect) in [
        (
            "firmware=ardupilot&finish=land&home_altitude_amsl_m=432.5",
            Export {
                firmware: 3,
                home_altitude: 432.5,
                finish: 21,
            },
        ),
        (
            "finish=rtl",
            Export {
                finish: 20,
                ..PX4_PLAIN
            },
        ),
    ] {
        let path = format!("/v1/sessions/geo-1/mission.plan?altitude_m=120&{query}");
        let (status, _, text) = fetch(base, &path).await;
        assert_eq!(status, StatusCode::OK, "{text}");
        check_qgc_plan(
            &serde_json::from_str(&text).unwrap(),
            launch,
            goal,
            3,
            expect,
        );
    }
    // A takeoff needs the route to start at the launch point: not after a replan in flight.
    let (status, _, text) = fetch(base, "/v1/sessions/geo-1/mission.plan?takeoff=true").await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(
        serde_json::from_str::<Value>(&text).unwrap()["field"],
        "takeoff"
    );
}

const CENTRE: [f64; 2] = [-122.3, 37.6];

#[tokio::test]
async fn a_wgs84_mission_flown_by_a_station_exports_as_geojson_qgc_and_svg() {
    let base = start().await;
    let mission = geographic_scenario(1, CENTRE, 1.0);
    // Where the aircraft senses its first unknown threat, from the simulated mission.
    let (status, report) = post(&base, "/v1/simulate", &mission).await;
    assert_eq!(status, StatusCode::OK, "{report}");
    assert_eq!(report["outcome"], "reaches_goal");
    let sensed = report["events"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["kind"] == "threat_sensed")
        .unwrap()
        .clone();
    let mut plan = mission.clone();
    plan["uav_id"] = json!("geo-1");
    let (status, planned) = post(&base, "/v1/plan", &plan).await;
    assert_eq!(status, StatusCode::OK, "{planned}");
    let route = planned["route"]["waypoints"].as_array().unwrap();
    assert!(metres_apart(position(&route[0]), position(&mission["start"])) < 0.01);
    let goal = position(&mission["goal"]);
    assert!(metres_apart(position(route.last().unwrap()), goal) < 0.01);
    // Before any replan the route starts at the launch point: a takeoff there may lead it.
    let (status, _, text) = fetch(
        &base,
        "/v1/sessions/geo-1/mission.plan?altitude_m=120&takeoff=true",
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{text}");
    let qgc: Value = serde_json::from_str(&text).unwrap();
    let items = check_qgc_loads(&qgc);
    assert_eq!(items[0]["command"], 22, "MAV_CMD_NAV_TAKEOFF");
    assert_eq!(items[0]["params"][6], 120.0);
    assert!(metres_apart(item_position(&items[0]), position(&mission["start"])) < 0.01);
    assert!(items[1..].iter().all(|item| item["command"] == 16));
    let threat = mission["unknown_threats"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["id"] == sensed["threat_id"])
        .unwrap()
        .clone();
    let replan = json!({
        "uav_id": "geo-1",
        "route_version": 1,
        "pose": {"position": sensed["at"]},
        "detected_threats": [threat],
    });
    let (status, replanned) = post(&base, "/v1/replan", &replan).await;
    assert_eq!(status, StatusCode::OK, "{replanned}");
    assert!(!replanned["detour"].is_null(), "{replanned}");
    let entry = position(&replanned["detour"]["entry"]);
    assert!(metres_apart(entry, position(&sensed["at"])) < 0.01);
    // The same report again is not new: the stored threat compares equal.
    let again = json!({"uav_id": "geo-1", "pose": {"position": sensed["at"]}, "detected_threats": [replan["detected_threats"][0]]});
    let (status, unchanged) = post(&base, "/v1/replan", &again).await;
    assert_eq!(status, StatusCode::OK, "{unchanged}");
    assert!(unchanged["detour"].is_null());
    let (_, session) = get(&base, "/v1/sessions/geo-1").await;
    assert_eq!(session["request"]["frame"], "wgs84");
    assert_eq!(session["route_version"], 2);

    let (status, media, text) = fetch(&base, "/v1/sessions/geo-1/route.geojson").await;
    assert_eq!(status, StatusCode::OK, "{text}");
    assert_eq!(media, "application/geo+json");
    let features = check_rfc7946(&serde_json::from_str(&text).unwrap(), CENTRE);
    assert_eq!(of_kind(&features, "planning_area").len(), 1);
    assert_eq!(
        of_kind(&features, "lethal").len(),
        3,
        "two known threats and the sensed one"
    );
    assert_eq!(of_kind(&features, "exposure").len(), 3);
    assert_eq!(of_kind(&features, "route").len(), 1);
    for kind in ["start", "goal", "detour", "detour_entry", "detour_exit"] {
        assert_eq!(of_kind(&features, kind).len(), 1, "{kind}");
    }
    let lethal = of_kind(&features, "lethal");
    assert!(
        lethal
            .iter()
            .any(|f| f["properties"]["threat_id"] == sensed["threat_id"])
    );

    check_qgc_exports(&base, position(&mission["start"]), entry, goal).await;

    let (status, media, text) = fetch(&base, "/v1/sessions/geo-1/map.svg").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(media, "image/svg+xml");
    assert!(text.starts_with("<svg") && text.contains("<polyline") && text.contains("A1"));

    let (status, _, text) = fetch(&base, "/v1/sessions/geo-1/mission.plan?altitude_m=-5").await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    let problem: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(problem["field"], "altitude_m");
}

#[tokio::test]
async fn simulate_answers_in_the_media_type_asked_for() {
    let base = start().await;
    let mission = geographic_scenario(1, CENTRE, 1.0);
    let (status, media, text) = simulate_as(&base, &mission, "application/geo+json").await;
    assert_eq!(status, StatusCode::OK, "{text}");
    assert_eq!(media, "application/geo+json");
    let features = check_rfc7946(&serde_json::from_str(&text).unwrap(), CENTRE);
    assert_eq!(
        of_kind(&features, "detour_entry").len(),
        2,
        "mission 1 makes two detours"
    );
    assert_eq!(of_kind(&features, "detour_exit").len(), 2);
    assert_eq!(
        of_kind(&features, "lethal").len(),
        4,
        "known and unknown threats"
    );
    let names: Vec<_> = of_kind(&features, "route")
        .iter()
        .map(|f| f["properties"]["name"].clone())
        .collect();
    assert_eq!(names, [json!("static_route"), json!("flown_route")]);

    let (status, media, text) = simulate_as(&base, &scenario(1), "image/svg+xml").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(media, "image/svg+xml");
    assert!(text.contains("B2") && text.contains("pure APF"));
    let (status, media, _) = simulate_as(&base, &scenario(1), "text/html, */*;q=0.8").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(media, "application/json");
}

#[tokio::test]
async fn local_missions_refuse_geographic_exports() {
    let base = start().await;
    let (status, _, text) = simulate_as(&base, &scenario(1), "application/geo+json").await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(text.contains("no_geographic_frame"));
    let mut plan = scenario(2);
    plan["uav_id"] = json!("flat-2");
    let (status, _) = post(&base, "/v1/plan", &plan).await;
    assert_eq!(status, StatusCode::OK);
    for path in ["route.geojson", "mission.plan"] {
        let (status, media, text) = fetch(&base, &format!("/v1/sessions/flat-2/{path}")).await;
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{path}");
        assert_eq!(media, "application/problem+json");
        let problem: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(problem["code"], "no_geographic_frame");
    }
    let (status, media, _) = fetch(&base, "/v1/sessions/flat-2/map.svg").await;
    assert_eq!((status, media.as_str()), (StatusCode::OK, "image/svg+xml"));
    let (status, _, _) = fetch(&base, "/v1/sessions/nobody/route.geojson").await;
    assert_eq!(status, StatusCode::NOT_FOUND);
}

#[tokio::test]
async fn the_viewer_is_served_from_the_binary_with_its_samples() {
    let base = start().await;
    let response = Client::new().get(format!("{base}/")).send().await.unwrap();
    assert_eq!(response.status(), StatusCode::OK);
    let policy = response.headers()["content-security-policy"]
        .to_str()
        .unwrap()
        .to_owned();
    assert!(policy.contains("default-src 'self'"), "{policy}");
    let page = response.text().await.unwrap();
    assert!(page.contains(r#"<script src="/viewer/viewer.js">"#));
    for other_origin in [r#"src="http"#, r#"href="http"#, "//cdn"] {
        assert!(
            !page.contains(other_origin),
            "the page loads {other_origin}…"
        );
    }
    for asset in ["/viewer/viewer.js", "/viewer/viewer.css"] {
        let (status, _, text) = fetch(&base, asset).await;
        assert_eq!(status, StatusCode::OK, "{asset}");
        assert!(
            !text.contains("https://"),
            "{asset} loads nothing from elsewhere"
        );
    }
    for n in 1..=4 {
        let (status, media, text) = fetch(&base, &format!("/viewer/samples/paper-{n}.json")).await;
        assert_eq!(
            (status, media.as_str()),
            (StatusCode::OK, "application/json")
        );
        let file = format!(
            "{}/examples/scenarios/paper-{n}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        let unchanged: Value =
            serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
        assert_eq!(serde_json::from_str::<Value>(&text).unwrap(), unchanged);
    }
    let (status, _, _) = fetch(&base, "/viewer/samples/paper-5.json").await;
    assert_eq!(status, StatusCode::NOT_FOUND);
}

#[tokio::test]
async fn zones_and_the_operating_area_go_out_to_geojson_qgc_and_svg() {
    let base = start().await;
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/wgs84-mission.json");
    let mut plan: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    plan["uav_id"] = json!("zoned");
    plan["operating_area"] = json!([
        [8.02, 46.82],
        [9.38, 46.82],
        [9.38, 47.68],
        [8.02, 47.68],
        [8.02, 46.82]
    ]);
    let zone = json!([[8.9, 47.0], [9.1, 47.0], [9.1, 47.3], [8.9, 47.3]]);
    plan["no_fly_zones"] = json!([{"id": "tfr-1", "polygon": zone, "ceiling_m": 3000}]);
    let (status, planned) = post(&base, "/v1/plan", &plan).await;
    assert_eq!(status, StatusCode::OK, "{planned}");

    let (status, _, text) = fetch(&base, "/v1/sessions/zoned/route.geojson").await;
    assert_eq!(status, StatusCode::OK, "{text}");
    let features = check_rfc7946(&serde_json::from_str(&text).unwrap(), [8.7, 47.25]);
    let zones = of_kind(&features, "no_fly_zone");
    assert_eq!(zones.len(), 1);
    assert_eq!(zones[0]["properties"]["zone_id"], "tfr-1");
    assert_eq!(zones[0]["properties"]["ceiling_m"], 3000.0);
    assert_eq!(of_kind(&features, "operating_area").len(), 1);

    let (status, _, text) = fetch(&base, "/v1/sessions/zoned/mission.plan").await;
    assert_eq!(status, StatusCode::OK, "{text}");
    let qgc: Value = serde_json::from_str(&text).unwrap();
    check_qgc_loads(&qgc);
    let polygons = qgc["geoFence"]["polygons"].as_array().unwrap();
    let inclusion: Vec<_> = polygons.iter().filter(|p| p["inclusion"] == true).collect();
    let exclusion: Vec<_> = polygons
        .iter()
        .filter(|p| p["inclusion"] == false)
        .collect();
    assert_eq!(
        inclusion.len(),
        1,
        "the operating area alone, not also the bounds"
    );
    assert_eq!(
        inclusion[0]["polygon"].as_array().unwrap().len(),
        4,
        "an open ring"
    );
    assert_eq!(
        inclusion[0]["polygon"][0],
        json!([46.82, 8.02]),
        "[lat, lon]"
    );
    assert_eq!(exclusion.len(), 1);
    assert_eq!(exclusion[0]["polygon"].as_array().unwrap().len(), 4);

    let (status, _, text) = fetch(&base, "/v1/sessions/zoned/map.svg").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(text.matches("<polygon").count(), 2, "the area and the zone");
}

#[tokio::test]
async fn times_go_out_to_geojson_qgc_svg_and_the_session() {
    let base = start().await;
    let mut mission = geographic_scenario(1, CENTRE, 1.0);
    mission["departure_time"] = json!("2026-12-15T09:30:00Z");
    // The first known threat drifts east at 10 m/s.
    mission["threats"][0]["velocity_mps"] = json!([10.0, 0.0]);
    let mut plan = mission.clone();
    plan["uav_id"] = json!("timed");
    let (status, planned) = post(&base, "/v1/plan", &plan).await;
    assert_eq!(status, StatusCode::OK, "{planned}");
    let eta: Vec<f64> = planned["route"]["eta_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_f64().unwrap())
        .collect();
    assert!(eta[0].abs() < 1e-12, "departure at t = 0");
    // Each element is timed end to end, a line's time its length in metres at 50 m/s (to
    // the tangent plane's 0.1% from the geodesic at 100 km).
    let path = planned["route"]["path"].as_array().unwrap();
    for (k, e) in path.iter().enumerate() {
        let (start, end) = (
            e["t_start_s"].as_f64().unwrap(),
            e["t_end_s"].as_f64().unwrap(),
        );
        if k > 0 {
            assert!((start - path[k - 1]["t_end_s"].as_f64().unwrap()).abs() < 1e-6);
        }
        if e["kind"] == "line" {
            let metres = metres_apart(position(&e["start"]), position(&e["end"]));
            assert!(
                ((end - start) * 50.0 - metres).abs() < 1e-3 * metres + 1.0,
                "line {k}: {e}"
            );
        }
    }
    let last = path.last().unwrap()["t_end_s"].as_f64().unwrap();
    assert!((last - eta.last().unwrap()).abs() < 1e-6);
    let (status, _, text) = fetch(&base, "/v1/sessions/timed/route.geojson").await;
    assert_eq!(status, StatusCode::OK, "{text}");
    let features = check_rfc7946(&serde_json::from_str(&text).unwrap(), CENTRE);
    let route = of_kind(&features, "route")[0];
    assert_eq!(
        route["properties"]["departure_time"],
        "2026-12-15T09:30:00Z"
    );
    let arrival = route["properties"]["arrival_s"].as_f64().unwrap();
    assert!((arrival - eta.last().unwrap()).abs() < 1e-9);
    let waypoints = of_kind(&features, "waypoint");
    assert_eq!(waypoints.len(), eta.len());
    // The second waypoint's date is the departure plus its eta_s, to the second.
    let second = waypoints[1]["properties"]["eta"].as_str().unwrap();
    let seconds = eta[1].floor();
    #[allow(clippy::cast_possible_truncation)]
    let expected = format!(
        "2026-12-15T{:02}:{:02}:{:02}",
        9 + (30 * 60 + seconds as i64) / 3600,
        ((30 * 60 + seconds as i64) / 60) % 60,
        (seconds as i64) % 60
    );
    assert!(second.starts_with(&expected), "{second} vs {expected}");
    let tracks = of_kind(&features, "threat_track");
    assert_eq!(tracks.len(), 1, "the drifting threat's track");
    assert_eq!(
        tracks[0]["properties"]["threat_id"],
        mission["threats"][0]["id"]
    );
    // The QGC items carry when each is passed, in order, up to the arrival.
    let (status, _, text) = fetch(&base, "/v1/sessions/timed/mission.plan").await;
    assert_eq!(status, StatusCode::OK, "{text}");
    let items = check_qgc_loads(&serde_json::from_str(&text).unwrap());
    let times: Vec<f64> = items
        .iter()
        .filter_map(|i| i["uav_planner_eta_s"].as_f64())
        .collect();
    assert_eq!(times.len(), items.len());
    assert!(times.windows(2).all(|w| w[0] < w[1]));
    assert!((times.last().unwrap() - arrival).abs() < arrival * 1e-3);
    // A replan at the second waypoint, 30 s behind its time: the session knows.
    let at = planned["route"]["waypoints"][1].clone();
    let replan = json!({
        "uav_id": "timed",
        "pose": {"position": at, "time_s": eta[1] + 30.0},
        "detected_threats": [],
    });
    let (status, replanned) = post(&base, "/v1/replan", &replan).await;
    assert_eq!(status, StatusCode::OK, "{replanned}");
    let late = replanned["lateness_s"].as_f64().unwrap();
    assert!((late - 30.0).abs() < 1.0, "{late}");
    let (_, session) = get(&base, "/v1/sessions/timed").await;
    assert_eq!(session["lateness_s"], replanned["lateness_s"]);
    // The stored route keeps its times as they were answered.
    assert_eq!(session["route"]["path"], replanned["route"]["path"]);
    let first = replanned["route"]["path"][0]["t_start_s"].as_f64().unwrap();
    assert!((first - (eta[1] + 30.0)).abs() < 1e-6);
    // The mission's figure shows the track and where the threat was at closest approach.
    let (status, _, text) = fetch(&base, "/v1/sessions/timed/map.svg").await;
    assert_eq!(status, StatusCode::OK);
    assert!(text.contains("closest"), "{text}");
    // A departure time that is not RFC 3339 is refused, naming it.
    let mut bad = mission.clone();
    bad["departure_time"] = json!("tomorrow at nine");
    let (status, problem) = post(&base, "/v1/plan", &bad).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(problem["field"], "departure_time");
}
