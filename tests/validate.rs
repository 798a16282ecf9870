//! `POST /v1/validate` tried as a station would, on the cases autopilots miss: a leg through a
//! zone between two waypoints outside it, a loiter circle entering an exclusion zone, a path
//! centimetres inside a fence, a star fence's corners, a return home through a zone; each
//! judged at the right item with the right depth. Bad files are 422 naming the item and field,
//! and a plan the service exported validates to the planner's own certificate.
#![cfg(feature = "service")]

use reqwest::StatusCode;
use serde_json::{Value, json};

mod common;

use common::{post, serve_memory};
use uav_planner::Point;
use uav_planner::model::frame::GeoFrame;

async fn base() -> String {
    serve_memory(100, uav_planner::service::ServiceConfig::default()).await
}

fn vehicle() -> Value {
    json!({"speed_mps": 25.0, "min_turn_radius_m": 200.0, "max_turn_angle_deg": 30.0,
           "step_m": 100.0, "radar_range_m": 0.0})
}

/// A local world 10 km square with `zones`.
fn local_world(zones: &Value) -> Value {
    json!({
        "bounds": {"min": [0.0, 0.0], "max": [10_000.0, 10_000.0]},
        "vehicle": vehicle(),
        "no_fly_zones": zones,
    })
}

fn square(id: &str, x0: f64, y0: f64, x1: f64, y1: f64) -> Value {
    json!({"id": id, "polygon": [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]})
}

async fn validate(base: &str, body: &Value) -> Value {
    let (status, answer) = post(base, "/v1/validate", body).await;
    assert_eq!(status, StatusCode::OK, "{answer}");
    answer
}

#[tokio::test]
async fn a_leg_through_a_zone_between_waypoints_outside_it_is_flagged_on_its_item() {
    let base = base().await;
    let mut body = local_world(&json!([square("depot", 4000.0, 4000.0, 6000.0, 6000.0)]));
    // Waypoints west and east of the zone, both outside it; the leg between crosses it 600 m
    // inside its south edge: 600 m deep at the most.
    body["geojson"] = json!({"type": "LineString", "coordinates": [[1000.0, 4600.0], [9000.0, 4600.0], [9000.0, 9000.0]]});
    let answer = validate(&base, &body).await;
    assert_eq!(answer["certificate"]["safe"], false, "{answer}");
    let violations = answer["violations"].as_array().unwrap();
    assert_eq!(violations.len(), 1, "{answer}");
    let v = &violations[0];
    assert_eq!(v["class"], "no_fly_zone");
    assert_eq!(v["object_id"], "depot");
    assert_eq!(v["item"], 1, "the leg flying to vertex 1");
    assert!((v["depth_m"].as_f64().unwrap() - 600.0).abs() <= 1.0, "{v}");
    let x = v["position"][0].as_f64().unwrap();
    assert!(
        (4600.0..=5400.0).contains(&x),
        "deepest under the zone's middle: {v}"
    );
    // Multirotors fly the same straight leg.
    body["vehicle_type"] = json!("multirotor");
    let answer = validate(&base, &body).await;
    assert_eq!(answer["violations"][0]["item"], 1);
}

/// A QGroundControl plan as QGroundControl writes it, at `home`, with `items`.
fn qgc(home: [f64; 2], items: &[Value]) -> Value {
    json!({
        "fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
        "mission": {"version": 2, "firmwareType": 12, "vehicleType": 1, "cruiseSpeed": 25,
                    "hoverSpeed": 5, "plannedHomePosition": [home[1], home[0], 400],
                    "items": items},
        "geoFence": {"version": 2, "polygons": [], "circles": []},
        "rallyPoints": {"version": 2, "points": []},
    })
}

fn item(command: u32, params: [f64; 7]) -> Value {
    json!({"type": "SimpleItem", "autoContinue": true, "command": command, "frame": 3,
           "params": params, "doJumpId": 1})
}

/// A geographic world round Zürich with `zones` given in metres east and north of the origin.
fn geo_world(zones: &[(&str, [f64; 4])]) -> (Value, impl Fn(f64, f64) -> [f64; 2]) {
    let (lon0, lat0): (f64, f64) = (8.5, 47.4);
    // The service's own tangent plane at the origin, so that metres here are its metres.
    let plane = GeoFrame::new("origin", Point::new(lon0, lat0)).unwrap();
    let degrees = move |east: f64, north: f64| {
        let p = plane.to_geographic(Point::new(east, north));
        [p.x, p.y]
    };
    let ring = |[x0, y0, x1, y1]: [f64; 4]| {
        json!([
            degrees(x0, y0),
            degrees(x1, y0),
            degrees(x1, y1),
            degrees(x0, y1)
        ])
    };
    let body = json!({
        "frame": "wgs84",
        "origin": [lon0, lat0],
        "bounds": {"min": degrees(-20_000.0, -20_000.0), "max": degrees(20_000.0, 20_000.0)},
        "vehicle": vehicle(),
        "no_fly_zones": zones.iter().map(|(id, b)| json!({"id": id, "polygon": ring(*b)})).collect::<Vec<_>>(),
    });
    (body, degrees)
}

#[tokio::test]
async fn a_loiter_circle_entering_an_exclusion_zone_is_flagged_with_its_depth() {
    let base = base().await;
    // A loiter of 500 m radius 300 m from a zone's west edge: its circle goes 200 m in.
    let (mut body, at) = geo_world(&[("range", [3300.0, -2000.0, 6000.0, 2000.0])]);
    let loiter = at(3000.0, 0.0);
    let home = at(0.0, 0.0);
    body["qgc_plan"] = qgc(
        home,
        &[
            item(22, [0.0, 0.0, 0.0, f64::NAN, 0.0, 0.0, 100.0]),
            item(
                16,
                [
                    0.0,
                    0.0,
                    0.0,
                    f64::NAN,
                    at(1500.0, 0.0)[1],
                    at(1500.0, 0.0)[0],
                    100.0,
                ],
            ),
            item(17, [0.0, 0.0, 500.0, f64::NAN, loiter[1], loiter[0], 100.0]),
        ],
    );
    // NaN is not JSON: QGroundControl writes null for an unset yaw.
    let text = body.to_string().replace("NaN", "null");
    let body: Value = serde_json::from_str(&text).unwrap();
    let answer = validate(&base, &body).await;
    assert_eq!(answer["certificate"]["safe"], false, "{answer}");
    let v = answer["violations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|v| v["object_id"] == "range")
        .cloned()
        .unwrap_or_else(|| panic!("{answer}"));
    assert_eq!(v["item"], 2, "{v}");
    assert!((v["depth_m"].as_f64().unwrap() - 200.0).abs() <= 1.0, "{v}");
    // The deepest point is due east of the loiter's centre, in longitude and latitude.
    let (lon, lat) = (
        v["position"][0].as_f64().unwrap(),
        v["position"][1].as_f64().unwrap(),
    );
    assert!((lat - loiter[1]).abs() < 1e-4 && lon > loiter[0], "{v}");
}

#[tokio::test]
async fn a_return_home_through_a_zone_and_fence_margins_are_judged_as_flown() {
    let base = base().await;
    // Out round the zone's north, home by RTL straight through it.
    let (mut body, at) = geo_world(&[("park", [2000.0, -1000.0, 4000.0, 1000.0])]);
    let home = at(0.0, 0.0);
    let p1 = at(3000.0, 3000.0);
    let p2 = at(6000.0, 0.0);
    body["qgc_plan"] = qgc(
        home,
        &[
            item(22, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 100.0]),
            item(16, [0.0, 0.0, 0.0, 0.0, p1[1], p1[0], 100.0]),
            item(16, [0.0, 0.0, 0.0, 0.0, p2[1], p2[0], 100.0]),
            json!({"type": "SimpleItem", "command": 178, "frame": 2, "params": [1, 20, -1, 0, 0, 0, 0], "autoContinue": true, "doJumpId": 4}),
            json!({"type": "SimpleItem", "command": 20, "frame": 2, "params": [0, 0, 0, 0, 0, 0, 0], "autoContinue": true, "doJumpId": 5}),
        ],
    );
    let answer = validate(&base, &body).await;
    let violations = answer["violations"].as_array().unwrap();
    assert_eq!(violations.len(), 1, "{answer}");
    assert_eq!(violations[0]["item"], 4, "the RTL item");
    assert!(
        (violations[0]["depth_m"].as_f64().unwrap() - 1000.0).abs() <= 1.0,
        "{answer}"
    );
    // The same mission without its RTL keeps out of the zone: safe, its clearance the
    // certificate's.
    body["qgc_plan"]["mission"]["items"]
        .as_array_mut()
        .unwrap()
        .pop();
    let answer = validate(&base, &body).await;
    assert!(
        answer["violations"].as_array().unwrap().is_empty(),
        "{answer}"
    );
    assert_eq!(answer["certificate"]["safe"], true, "{answer}");
}

#[tokio::test]
async fn a_path_centimetres_inside_a_fence_and_a_star_fences_corners_are_inside() {
    let base = base().await;
    let mut body = local_world(&json!([]));
    body["operating_area"] = json!([
        [1000.0, 1000.0],
        [9000.0, 1000.0],
        [9000.0, 9000.0],
        [1000.0, 9000.0]
    ]);
    body["vehicle_type"] = json!("multirotor");
    body["geojson"] = json!({"type": "Feature", "properties": {}, "geometry": {"type": "LineString", "coordinates": [[2000.0, 1000.05], [8000.0, 1000.05]]}});
    let answer = validate(&base, &body).await;
    assert!(
        answer["violations"].as_array().unwrap().is_empty(),
        "{answer}"
    );
    let area = answer["certificate"]["clearances"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["class"] == "operating_area")
        .cloned()
        .unwrap();
    assert!(
        (area["min_clearance_m"].as_f64().unwrap() - 0.05).abs() < 1e-6,
        "{area}"
    );
    // 5 cm outside instead: a violation 5 cm deep.
    body["geojson"]["geometry"]["coordinates"] = json!([[2000.0, 999.95], [8000.0, 999.95]]);
    let answer = validate(&base, &body).await;
    let v = &answer["violations"][0];
    assert_eq!(v["class"], "operating_area", "{answer}");
    assert!((v["depth_m"].as_f64().unwrap() - 0.05).abs() < 0.01, "{v}");
    // A star-shaped fence: a multirotor flying from the centre to each tip and back stays in.
    let star: Vec<Value> = (0..10)
        .map(|k| {
            let angle = std::f64::consts::PI * f64::from(k) / 5.0;
            let r = if k % 2 == 0 { 4000.0 } else { 1500.0 };
            json!([5000.0 + r * angle.cos(), 5000.0 + r * angle.sin()])
        })
        .collect();
    body["operating_area"] = json!(star);
    let mut line = vec![json!([5000.0, 5000.0])];
    for k in 0..5 {
        let angle = std::f64::consts::PI * f64::from(2 * k) / 5.0;
        line.push(json!([
            5000.0 + 3990.0 * angle.cos(),
            5000.0 + 3990.0 * angle.sin()
        ]));
        line.push(json!([5000.0, 5000.0]));
    }
    body["geojson"] = json!({"type": "LineString", "coordinates": line});
    let answer = validate(&base, &body).await;
    assert!(
        answer["violations"].as_array().unwrap().is_empty(),
        "{answer}"
    );
    assert_eq!(answer["certificate"]["safe"], true, "{answer}");
}

#[tokio::test]
async fn files_that_cannot_be_read_are_refused_naming_the_item_and_field() {
    let base = base().await;
    let (world, at) = geo_world(&[]);
    let refused = |plan: Value| {
        let mut body = world.clone();
        body["qgc_plan"] = plan;
        body
    };
    let home = at(0.0, 0.0);
    let good = || {
        qgc(
            home,
            &[item(
                16,
                [
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    at(1000.0, 0.0)[1],
                    at(1000.0, 0.0)[0],
                    100.0,
                ],
            )],
        )
    };
    let mut wrong_type = good();
    wrong_type["fileType"] = json!("Mission");
    let mut wrong_version = good();
    wrong_version["mission"]["version"] = json!(7);
    let mut no_params = good();
    no_params["mission"]["items"][0]
        .as_object_mut()
        .unwrap()
        .remove("params");
    let mut complex = good();
    complex["mission"]["items"] =
        json!([{"type": "ComplexItem", "complexItemType": "survey", "version": 5}]);
    let mut many = good();
    many["mission"]["items"] = json!(vec![
        item(16, [0.0, 0.0, 0.0, 0.0, home[1], home[0], 100.0]);
        100_000
    ]);
    for (plan, field) in [
        (wrong_type, "qgc_plan.fileType"),
        (wrong_version, "qgc_plan.mission.version"),
        (no_params, "qgc_plan.mission.items[0].params"),
        (complex, "qgc_plan.mission.items[0].type"),
        (many, "qgc_plan.mission.items"),
    ] {
        let (status, answer) = post(&base, "/v1/validate", &refused(plan)).await;
        assert!(status.is_client_error(), "{field}: {status} {answer}");
        if status == StatusCode::UNPROCESSABLE_ENTITY {
            assert_eq!(answer["code"], "invalid_input", "{answer}");
            assert_eq!(answer["field"], field, "{answer}");
        }
    }
    // Two missions, or none, is not one.
    let mut both = refused(good());
    both["geojson"] = json!({"type": "LineString", "coordinates": [[0, 0], [1, 1]]});
    let (status, answer) = post(&base, "/v1/validate", &both).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{answer}");
    // Not JSON at all.
    let response = reqwest::Client::new()
        .post(format!("{base}/v1/validate"))
        .header("content-type", "application/json")
        .body("{\"fileType\": ")
        .send()
        .await
        .unwrap();
    assert!(response.status().is_client_error());
    let problem: Value = response.json().await.unwrap();
    assert!(problem["code"].is_string(), "{problem}");
}

#[tokio::test]
async fn a_plan_the_service_exported_validates_to_its_own_certificate() {
    let base = base().await;
    let (mut world, at) = geo_world(&[("field", [8000.0, -3000.0, 11_000.0, 1500.0])]);
    let mut plan = world.clone();
    plan["uav_id"] = json!("export-1");
    plan["start"] = json!(at(0.0, 0.0));
    plan["goal"] = json!(at(18_000.0, 0.0));
    plan["vehicle"]["safety_margin_m"] = json!(100.0);
    world["vehicle"]["safety_margin_m"] = json!(100.0);
    let (status, planned) = post(&base, "/v1/plan", &plan).await;
    assert_eq!(status, StatusCode::OK, "{planned}");
    let text = reqwest::get(format!("{base}/v1/sessions/export-1/mission.plan"))
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    world["qgc_plan"] = serde_json::from_str(&text).unwrap();
    let answer = validate(&base, &world).await;
    assert!(
        answer["violations"].as_array().unwrap().is_empty(),
        "{answer}"
    );
    let mine = &planned["route"]["certificate"];
    let theirs = &answer["certificate"];
    assert_eq!(theirs["safe"], true, "{answer}");
    for class in ["no_fly_zone", "bounds"] {
        let of = |c: &Value| {
            c["clearances"]
                .as_array()
                .unwrap()
                .iter()
                .find(|e| e["class"] == class)
                .map(|e| e["min_clearance_m"].as_f64().unwrap())
                .unwrap()
        };
        assert!(
            (of(mine) - of(theirs)).abs() <= 1.0,
            "{class}: {} against {}",
            of(mine),
            of(theirs)
        );
    }
}
