//! The HTTP service against a real server on 127.0.0.1:0, driven with reqwest: the paper's
//! missions through `/v1/simulate` and flown by a ground station through `/v1/plan` and
//! `/v1/replan`, the session endpoints, and every error code the service can answer with.
// Drives the service (its router, binary or stores): needs the `service` feature.
#![cfg(feature = "service")]

mod common;

use common::{delete, get, post, scenario, serve_memory};
use reqwest::{Client, StatusCode};
use serde_json::{Value, json};
use uav_planner::model::path::PathElement;
use uav_planner::service::ServiceConfig;
use uav_planner::{Point, Threat, Vehicle};

mod checker;

async fn start_with(config: ServiceConfig) -> String {
    serve_memory(1000, config).await
}

async fn start() -> String {
    start_with(ServiceConfig {
        max_body_bytes: 256 * 1024,
        max_planning_ms: common::TEST_PLANNING_MS,
        ..ServiceConfig::default()
    })
    .await
}

fn assert_problem(status: StatusCode, body: &Value, expected: StatusCode, code: &str) {
    assert_eq!(status, expected, "{body}");
    assert_eq!(body["code"], code, "{body}");
    assert_eq!(body["status"], expected.as_u16());
}

fn point(v: &Value) -> Point {
    Point::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap())
}

fn waypoints(route: &Value) -> Vec<Point> {
    route["waypoints"]
        .as_array()
        .unwrap()
        .iter()
        .map(point)
        .collect()
}

#[tokio::test]
async fn the_paper_missions_reproduce_their_outcomes_through_simulate() {
    let base = start().await;
    for n in 1..=4 {
        let (status, report) = post(&base, "/v1/simulate", &scenario(n)).await;
        assert_eq!(status, StatusCode::OK, "{report}");
        assert_eq!(report["outcome"], "reaches_goal", "mission {n}");
        let detours = report["detours"].as_u64().unwrap();
        match n {
            1 => assert!(detours >= 1),
            2 => {
                assert_eq!(detours, 0);
                let flown = waypoints(&report["flown_route"]);
                let planned = waypoints(&report["static_route"]);
                assert_eq!(flown.len(), planned.len());
                assert!(
                    flown
                        .iter()
                        .zip(&planned)
                        .all(|(f, p)| (f - p).norm() < 1e-6)
                );
            }
            _ => {}
        }
    }
    for (n, failure) in [(3, "local_minimum"), (4, "goal_unreachable")] {
        let mut mission = scenario(n);
        mission["algorithm"] = json!("apf");
        let (status, report) = post(&base, "/v1/simulate", &mission).await;
        assert_eq!(status, StatusCode::OK);
        assert_eq!(report["outcome"], failure);
    }
}

/// A ground station: plans, flies the route's path a step at a time, reports every unknown
/// threat its radar senses at a step through `/v1/replan` from wherever the aircraft is on
/// the path (mid-turn included), and flies the path it gets back. Returns the flown path.
async fn fly_as_a_station(base: &str, n: u32) -> (Vec<PathElement>, usize) {
    let mission = scenario(n);
    let uav_id = format!("station-{n}");
    let mut plan = mission.clone();
    plan["uav_id"] = json!(uav_id);
    let (status, planned) = post(base, "/v1/plan", &plan).await;
    assert_eq!(status, StatusCode::OK, "{planned}");
    let mut version = planned["route_version"].as_u64().unwrap();
    let mut ahead: Vec<PathElement> =
        serde_json::from_value(planned["route"]["path"].clone()).unwrap();
    let vehicle: Vehicle = serde_json::from_value(mission["vehicle"].clone()).unwrap();
    let mut unknown: Vec<Threat> =
        serde_json::from_value(mission["unknown_threats"].clone()).unwrap();
    let mut flown = Vec::new();
    let mut detours = 0;
    for _ in 0..10_000 {
        let mut left = vehicle.step_m;
        while left > 0.0 && !ahead.is_empty() {
            let (head, tail) = ahead[0].split_at(left);
            left -= head.length();
            flown.push(head);
            match tail {
                Some(t) => {
                    ahead[0] = t;
                    left = 0.0;
                }
                None => {
                    ahead.remove(0);
                }
            }
        }
        let Some(next) = ahead.first() else {
            return (flown, detours);
        };
        let (here, angle) = next.pose_at(0.0);
        let (sensed, rest): (Vec<Threat>, Vec<Threat>) = unknown
            .into_iter()
            .partition(|t| (here - t.center).norm() <= vehicle.radar_range_m + t.r_max_m);
        unknown = rest;
        if !sensed.is_empty() {
            let heading = (90.0 - angle.to_degrees()).rem_euclid(360.0);
            let body = json!({
                "uav_id": uav_id,
                "route_version": version,
                "pose": {"position": [here.x, here.y], "heading_deg": heading},
                "detected_threats": sensed,
            });
            let (status, replanned) = post(base, "/v1/replan", &body).await;
            assert_eq!(status, StatusCode::OK, "{replanned}");
            if !replanned["detour"].is_null() {
                detours += 1;
                assert_eq!(replanned["route_version"].as_u64().unwrap(), version + 1);
            }
            version = replanned["route_version"].as_u64().unwrap();
            ahead = serde_json::from_value(replanned["route"]["path"].clone()).unwrap();
        }
    }
    panic!("mission {n} did not end");
}

#[tokio::test]
async fn a_ground_station_flies_the_paper_missions_with_plan_and_replan() {
    let base = start().await;
    for n in 1..=4 {
        let (flown, detours) = fly_as_a_station(&base, n).await;
        let mission = scenario(n);
        // The independent checker judges the whole flight against every threat.
        let mut truth = checker::expect_for(&mission);
        truth.lethal.extend(checker::lethal_circles(
            &mission["unknown_threats"],
            mission["vehicle"]["radar_range_m"].as_f64().unwrap(),
        ));
        let clearance = checker::check_route(&json!({ "path": flown }), &truth)
            .unwrap_or_else(|e| panic!("mission {n}: {e}"));
        assert!(clearance >= 0.0, "mission {n}");
        if n == 1 {
            assert!(detours >= 1);
        }
        if n == 2 {
            assert_eq!(detours, 0);
        }
    }
}

#[tokio::test]
async fn sessions_are_listed_read_and_deleted_and_stale_versions_are_refused() {
    let base = start().await;
    let mut plan = scenario(1);
    plan["uav_id"] = json!("uav-7");
    let (status, first) = post(&base, "/v1/plan", &plan).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(first["route_version"], 1);
    let (_, second) = post(&base, "/v1/plan", &plan).await;
    assert_eq!(
        second["route_version"], 2,
        "replanning replaces with a new version"
    );
    let (status, list) = get(&base, "/v1/sessions").await;
    assert_eq!(status, StatusCode::OK);
    assert!(
        list.as_array()
            .unwrap()
            .iter()
            .any(|s| s["uav_id"] == "uav-7")
    );
    let (status, session) = get(&base, "/v1/sessions/uav-7").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(session["route_version"], 2);
    assert_eq!(session["history"].as_array().unwrap().len(), 2);
    // A stale version changes nothing.
    let stale = json!({
        "uav_id": "uav-7", "route_version": 1,
        "pose": {"position": [1000.0, 1000.0], "heading_deg": 45.0},
        "detected_threats": [{"id": "late", "center": [20000.0, 22000.0], "r_min_m": 4000.0, "r_max_m": 7000.0}],
    });
    let (status, body) = post(&base, "/v1/replan", &stale).await;
    assert_problem(status, &body, StatusCode::CONFLICT, "version_conflict");
    let mut backwards = stale.clone();
    backwards["route_version"] = json!(2);
    backwards["pose"]["turn_remaining_m"] = json!(1e9);
    let (status, body) = post(&base, "/v1/replan", &backwards).await;
    assert_problem(
        status,
        &body,
        StatusCode::UNPROCESSABLE_ENTITY,
        "invalid_input",
    );
    assert_eq!(body["field"], "pose.turn_remaining_m");
    let (_, unchanged) = get(&base, "/v1/sessions/uav-7").await;
    assert_eq!(unchanged, session);
    // A known threat reported again is not new, and a pose on the route flying it changes
    // nothing: no new version.
    let route = waypoints(&session["route"]);
    let on_route = route[0] + (route[1] - route[0]) * 0.1;
    let d = route[1] - route[0];
    let along = (90.0 - d.y.atan2(d.x).to_degrees()).rem_euclid(360.0);
    let again = json!({
        "uav_id": "uav-7", "route_version": 2,
        "pose": {"position": [on_route.x, on_route.y], "heading_deg": along},
        "detected_threats": [plan["threats"][0]],
    });
    let (status, body) = post(&base, "/v1/replan", &again).await;
    assert_eq!(status, StatusCode::OK, "{body}");
    assert_eq!(body["route_version"], 2);
    assert!(body["detour"].is_null());
    assert_eq!(
        delete(&base, "/v1/sessions/uav-7").await,
        StatusCode::NO_CONTENT
    );
    let (status, body) = get(&base, "/v1/sessions/uav-7").await;
    assert_problem(status, &body, StatusCode::NOT_FOUND, "session_not_found");
}

#[tokio::test]
async fn body_rejections_are_problem_documents() {
    let base = start().await;
    let huge = format!("{{\"pad\": \"{}\"}}", "x".repeat(300 * 1024));
    let cases = [
        (
            "application/json",
            "{\"bounds\": ".to_owned(),
            StatusCode::BAD_REQUEST,
            "malformed_json",
        ),
        (
            "text/plain",
            "{}".to_owned(),
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "unsupported_media_type",
        ),
        (
            "application/json",
            huge,
            StatusCode::PAYLOAD_TOO_LARGE,
            "payload_too_large",
        ),
    ];
    for (content_type, body, expected, code) in cases {
        let response = Client::new()
            .post(format!("{base}/v1/plan"))
            .header("content-type", content_type)
            .body(body)
            .send()
            .await
            .unwrap();
        assert_eq!(
            response.headers()["content-type"],
            "application/problem+json"
        );
        let status = response.status();
        let problem: Value = response.json().await.unwrap();
        assert_problem(status, &problem, expected, code);
    }
}

#[tokio::test]
async fn invalid_input_and_domain_refusals_name_their_field_and_code() {
    let base = start().await;
    // 422 invalid input names the field, for a wrong type and for a refused value.
    let cases = [
        (
            "/v1/plan",
            "/vehicle/step_m",
            json!("far"),
            "vehicle.step_m",
        ),
        (
            "/v1/plan",
            "/threats/1/r_min_m",
            json!(9000.0),
            "threats[1].r_min_m",
        ),
        ("/v1/plan", "/apf/k_att", json!(0.0), "apf.k_att"),
        ("/v1/plan", "/apf/k_rep", json!(-1.0), "apf.k_rep"),
        (
            "/v1/plan",
            "/exposure_weight",
            json!(-0.5),
            "exposure_weight",
        ),
        (
            "/v1/simulate",
            "/apf/influence_margin_m",
            json!(-1.0),
            "apf.influence_margin_m",
        ),
        (
            "/v1/simulate",
            "/unknown_threats/0/center",
            json!([1.0]),
            "unknown_threats[0].center",
        ),
        // One id for two threats in one list, or for a known threat and a different unknown.
        (
            "/v1/plan",
            "/threats/1/id",
            json!("known-1"),
            "threats[1].id",
        ),
        (
            "/v1/simulate",
            "/unknown_threats/1/id",
            json!("known-2"),
            "unknown_threats[1].id",
        ),
    ];
    for (path, pointer, value, field) in cases {
        let mut bad = scenario(1);
        let (parent, member) = pointer.rsplit_once('/').unwrap();
        match bad.pointer_mut(pointer) {
            Some(slot) => *slot = value,
            None => bad.pointer_mut(parent).unwrap()[member] = value,
        }
        let (status, body) = post(&base, path, &bad).await;
        assert_problem(
            status,
            &body,
            StatusCode::UNPROCESSABLE_ENTITY,
            "invalid_input",
        );
        assert_eq!(body["field"], field, "{body}");
    }
}

#[tokio::test]
async fn domain_refusals_and_unknown_sessions_carry_their_code() {
    let base = start().await;
    let cases: [(&str, Value); 3] = [
        ("out_of_bounds", json!([140_000.0, 1.0])),
        ("goal_in_threat", json!([96_000.0, 99_000.0])),
        ("start_in_threat", json!(null)),
    ];
    for (code, goal) in cases {
        let mut request = scenario(1);
        if goal.is_null() {
            request["start"] = json!([11_000.0, 14_000.0]);
        } else {
            request["goal"] = goal;
        }
        let (status, body) = post(&base, "/v1/plan", &request).await;
        assert_problem(status, &body, StatusCode::UNPROCESSABLE_ENTITY, code);
    }
    let mut walled = scenario(2);
    walled["goal"] = json!([65_000.0, 65_000.0]);
    walled["threats"] = json!((0..12).map(|k| {
        let a = f64::from(k) * std::f64::consts::TAU / 12.0;
        json!({"id": format!("ring-{k}"), "center": [65_000.0 + 20_000.0 * a.cos(), 65_000.0 + 20_000.0 * a.sin()], "r_min_m": 4000.0, "r_max_m": 7000.0})
    }).collect::<Vec<_>>());
    walled["limits"] = json!({"timeout_ms": common::TEST_PLANNING_MS});
    let (status, body) = post(&base, "/v1/plan", &walled).await;
    assert_problem(status, &body, StatusCode::UNPROCESSABLE_ENTITY, "no_route");
    let mut tight = scenario(3);
    // A threat just above the straight line near the southern edge: the guide's shorter way
    // round it, below, leaves the bounds, so the lattice searches the way above.
    tight["start"] = json!([10_000.0, 3000.0]);
    tight["goal"] = json!([90_000.0, 3000.0]);
    tight["threats"] =
        json!([{"id": "edge", "center": [50_000.0, 4000.0], "r_min_m": 4000.0, "r_max_m": 7000.0}]);
    tight["limits"] = json!({"max_expansions": 5, "timeout_ms": 1000});
    let (status, body) = post(&base, "/v1/plan", &tight).await;
    assert_problem(
        status,
        &body,
        StatusCode::UNPROCESSABLE_ENTITY,
        "search_budget_exceeded",
    );
    for (n, code) in [(3, "local_minimum"), (4, "goal_unreachable")] {
        let mut apf = scenario(n);
        apf["algorithm"] = json!("apf");
        let (status, body) = post(&base, "/v1/plan", &apf).await;
        assert_problem(status, &body, StatusCode::UNPROCESSABLE_ENTITY, code);
        assert!(body["partial_route"].as_array().unwrap().len() > 10);
    }
    // Sessions.
    let replan = json!({"uav_id": "nobody", "pose": {"position": [0.0, 0.0]}});
    let (status, body) = post(&base, "/v1/replan", &replan).await;
    assert_problem(status, &body, StatusCode::NOT_FOUND, "session_not_found");
    let (status, body) = get(&base, "/v1/no-such-thing").await;
    assert_problem(status, &body, StatusCode::NOT_FOUND, "not_found");
}

#[tokio::test]
async fn a_full_queue_sheds_load_with_retry_after_and_health_stays_prompt() {
    let base = start_with(ServiceConfig {
        planning_workers: 1,
        max_queued_plans: 1,
        max_planning_ms: 60_000,
        ..ServiceConfig::default()
    })
    .await;
    // The grid baseline at 200 m steps takes about 0.3 s a plan (the improved A* flies
    // paper mission 1's guide in a fraction of a millisecond): eight at once overflow a
    // queue of one.
    let mut slow = scenario(1);
    slow["vehicle"]["step_m"] = json!(200.0);
    slow["exposure_weight"] = json!(0.0);
    slow["algorithm"] = json!("grid_astar");
    slow["limits"] = json!({"max_expansions": 5_000_000, "timeout_ms": 60_000});
    let client = Client::new();
    let requests: Vec<_> = (0..8)
        .map(|_| {
            let client = client.clone();
            let url = format!("{base}/v1/plan");
            let body = slow.clone();
            tokio::spawn(async move { client.post(url).json(&body).send().await.unwrap() })
        })
        .collect();
    // While the planner is busy the runtime still answers health checks.
    let (status, health) = get(&base, "/healthz").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(health["status"], "ok");
    let mut shed = 0;
    for r in requests {
        let response = r.await.unwrap();
        if response.status() == StatusCode::SERVICE_UNAVAILABLE {
            assert!(response.headers().contains_key("retry-after"));
            let body: Value = response.json().await.unwrap();
            assert_eq!(body["code"], "overloaded");
            shed += 1;
        } else {
            assert_eq!(response.status(), StatusCode::OK);
        }
    }
    assert!(shed >= 1, "no request was shed");
}

#[tokio::test]
async fn requests_beyond_the_service_limits_are_refused_with_the_limit() {
    let base = start_with(ServiceConfig {
        max_threats: 3,
        max_search_cells: 50_000.0,
        ..ServiceConfig::default()
    })
    .await;
    // Paper mission 1 has 2 known and 2 unknown threats: fine to plan, too many to simulate.
    assert_eq!(
        post(&base, "/v1/plan", &scenario(1)).await.0,
        StatusCode::OK
    );
    let (status, body) = post(&base, "/v1/simulate", &scenario(1)).await;
    assert_problem(
        status,
        &body,
        StatusCode::UNPROCESSABLE_ENTITY,
        "too_many_threats",
    );
    assert!(
        body["detail"].as_str().unwrap().contains("at most 3"),
        "{body}"
    );
    let short = start_with(ServiceConfig {
        max_route_waypoints: 10,
        ..ServiceConfig::default()
    })
    .await;
    let mut apf = scenario(1);
    apf["algorithm"] = json!("apf");
    let (status, body) = post(&short, "/v1/plan", &apf).await;
    assert_problem(
        status,
        &body,
        StatusCode::UNPROCESSABLE_ENTITY,
        "route_too_long",
    );
    assert!(
        body["detail"].as_str().unwrap().contains("at most 10"),
        "{body}"
    );
    let mut fine = scenario(1);
    fine["vehicle"]["step_m"] = json!(100.0);
    let (status, body) = post(&base, "/v1/plan", &fine).await;
    assert_problem(
        status,
        &body,
        StatusCode::UNPROCESSABLE_ENTITY,
        "search_space_too_large",
    );
    assert!(body["detail"].as_str().unwrap().contains("50000"), "{body}");
    // Polygon vertices are counted over the zones and the detected zones together.
    let few = start_with(ServiceConfig {
        max_polygon_vertices: 8,
        ..ServiceConfig::default()
    })
    .await;
    let square = |x: f64| json!([[x, 1e3], [x + 1e3, 1e3], [x + 1e3, 2e3], [x, 2e3]]);
    let mut zoned = scenario(1);
    zoned["uav_id"] = json!("few");
    zoned["no_fly_zones"] =
        json!([{"id": "a", "polygon": square(90e3)}, {"id": "b", "polygon": square(95e3)}]);
    assert_eq!(post(&few, "/v1/plan", &zoned).await.0, StatusCode::OK);
    let body = json!({"uav_id": "few", "pose": {"position": [10e3, 10e3]},
                      "detected_threats": [{"id": "c", "polygon": square(80e3)}]});
    let (status, body) = post(&few, "/v1/replan", &body).await;
    assert_problem(
        status,
        &body,
        StatusCode::UNPROCESSABLE_ENTITY,
        "too_many_vertices",
    );
    assert!(
        body["detail"]
            .as_str()
            .unwrap()
            .contains("12 polygon vertices"),
        "{body}"
    );
}

#[tokio::test]
async fn a_full_session_store_refuses_new_aircraft() {
    let base = serve_memory(1, ServiceConfig::default()).await;
    let mut plan = scenario(4);
    plan["uav_id"] = json!("first");
    assert_eq!(post(&base, "/v1/plan", &plan).await.0, StatusCode::OK);
    // Replacing the one session is fine; a second aircraft is not.
    assert_eq!(post(&base, "/v1/plan", &plan).await.0, StatusCode::OK);
    plan["uav_id"] = json!("second");
    let (status, body) = post(&base, "/v1/plan", &plan).await;
    assert_problem(
        status,
        &body,
        StatusCode::UNPROCESSABLE_ENTITY,
        "session_limit_reached",
    );
    assert!(body["detail"].as_str().unwrap().contains('1'), "{body}");
}

#[tokio::test]
async fn operations_endpoints_answer() {
    let base = start().await;
    assert_eq!(get(&base, "/readyz").await.0, StatusCode::OK);
    post(&base, "/v1/plan", &scenario(3)).await;
    let text = Client::new()
        .get(format!("{base}/metrics"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(text.contains("http_requests_total"), "{text}");
    assert!(text.contains("plans_total"), "{text}");
    let (status, spec) = get(&base, "/openapi.json").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(spec["openapi"], "3.1.0");
    let docs = Client::new()
        .get(format!("{base}/docs/"))
        .send()
        .await
        .unwrap();
    assert_eq!(docs.status(), StatusCode::OK);
    let page = docs.text().await.unwrap();
    assert!(!page.contains("cdn"), "the docs page must work offline");
}

#[tokio::test]
async fn hostile_bodies_get_documented_answers() {
    let base = start().await;
    let deep = format!("{}{}", "[".repeat(10_000), "]".repeat(10_000));
    let cases: Vec<(String, StatusCode, &str)> = vec![
        (deep, StatusCode::BAD_REQUEST, "malformed_json"),
        (
            "{\"bounds\": {\"min\": [0, 0], \"max\": [1e400, 1]}}".to_owned(),
            StatusCode::BAD_REQUEST,
            "malformed_json",
        ),
        (
            "{\"bounds\": {\"min\": [NaN, 0], \"max\": [1, 1]}}".to_owned(),
            StatusCode::BAD_REQUEST,
            "malformed_json",
        ),
        (
            "[1, 2, 3]".to_owned(),
            StatusCode::UNPROCESSABLE_ENTITY,
            "invalid_input",
        ),
        (
            format!("{{\"pad\": \"{}\"}}", "x".repeat(10 * 1024 * 1024)),
            StatusCode::PAYLOAD_TOO_LARGE,
            "payload_too_large",
        ),
    ];
    for (body, expected, code) in cases {
        for path in ["/v1/plan", "/v1/simulate", "/v1/replan"] {
            let response = Client::new()
                .post(format!("{base}{path}"))
                .header("content-type", "application/json")
                .body(body.clone())
                .send()
                .await
                .unwrap();
            let status = response.status();
            let problem: Value = response.json().await.unwrap();
            assert_problem(status, &problem, expected, code);
        }
    }
    // A key given twice is refused, naming it: RFC 8259 leaves such a document's meaning to
    // the receiver, and a guess could plan to a goal the station did not mean.
    let body = serde_json::to_string(&scenario(1)).unwrap();
    let top = body.replacen('{', "{\"goal\": [1.0, 1.0], ", 1);
    let nested = body.replacen("\"step_m\"", "\"step_m\": 1.0, \"step_m\"", 1);
    let in_array = body.replacen("\"r_min_m\"", "\"r_min_m\": 1.0, \"r_min_m\"", 1);
    for (duplicated, field) in [
        (top, "goal"),
        (nested, "vehicle.step_m"),
        (in_array, "threats[0].r_min_m"),
    ] {
        let response = Client::new()
            .post(format!("{base}/v1/plan"))
            .header("content-type", "application/json")
            .body(duplicated)
            .send()
            .await
            .unwrap();
        let status = response.status();
        let problem: Value = response.json().await.unwrap();
        assert_problem(status, &problem, StatusCode::BAD_REQUEST, "duplicate_key");
        assert_eq!(problem["field"], field);
    }
}

/// What a replan's answer must satisfy: its flown path leaves the pose along its heading and
/// reaches the goal clear of every lethal circle the session knows.
fn expect_from_pose(mission: &Value, pose: &Value, detected: &Value) -> checker::Expect {
    let mut expect = checker::expect_for(mission);
    expect.start = (
        pose["position"][0].as_f64().unwrap(),
        pose["position"][1].as_f64().unwrap(),
    );
    expect.start_heading_deg = pose["heading_deg"].as_f64();
    expect.lethal.extend(checker::lethal_circles(
        detected,
        mission["vehicle"]["radar_range_m"].as_f64().unwrap(),
    ));
    expect
}

#[tokio::test]
async fn replans_from_off_route_poses_and_any_heading_are_safe_and_versioned() {
    let base = start().await;
    let mut plan = scenario(1);
    plan["uav_id"] = json!("uav-off");
    let (status, planned) = post(&base, "/v1/plan", &plan).await;
    assert_eq!(status, StatusCode::OK, "{planned}");
    let mut version = planned["route_version"].as_u64().unwrap();
    // The poses the bug report used: at a threat's centre (the old answer was a route from
    // inside its lethal circle), heading back at 180°, and off the route beside a lethal
    // circle; then poses with a turn still being flown.
    let poses = [
        json!({"position": [11000.0, 15000.0], "heading_deg": 40.0}),
        json!({"position": [60000.0, 20000.0], "heading_deg": 180.0}),
        json!({"position": [6500.0, 20500.0], "heading_deg": 90.0}),
        json!({"position": [30000.0, 60000.0], "heading_deg": 300.0, "turn_remaining_m": -5000.0}),
        json!({"position": [30000.0, 60000.0], "heading_deg": 300.0, "turn_remaining_m": 9000.0}),
    ];
    let mut answered = 0;
    for pose in poses {
        let body = json!({"uav_id": "uav-off", "route_version": version, "pose": pose, "detected_threats": []});
        let (status, answer) = post(&base, "/v1/replan", &body).await;
        if status == StatusCode::UNPROCESSABLE_ENTITY {
            assert_eq!(answer["code"], "pose_in_threat", "{pose}: {answer}");
            continue;
        }
        assert_eq!(status, StatusCode::OK, "{pose}: {answer}");
        let expect = expect_from_pose(&plan, &pose, &json!([]));
        let clearance = checker::check_route(&answer["route"], &expect)
            .unwrap_or_else(|e| panic!("{pose}: {e}"));
        let reported = answer["metrics"]["min_clearance_m"].as_f64().unwrap();
        assert!(
            (reported - clearance).abs() < 0.05,
            "{pose}: {reported} vs {clearance}"
        );
        // The replan's own time, not a placeholder.
        let planning_ms = answer["metrics"]["planning_ms"].as_f64().unwrap();
        assert!(planning_ms > 0.0, "{pose}: planning_ms {planning_ms}");
        if let Some(turn) = pose["turn_remaining_m"].as_f64() {
            // The turn still being flown comes first, in its direction.
            let way = if turn > 0.0 { "left" } else { "right" };
            let flown: f64 = answer["route"]["path"]
                .as_array()
                .unwrap()
                .iter()
                .take_while(|e| e["kind"] == "arc" && e["direction"] == way)
                .map(|e| {
                    let c = point(&e["center"]);
                    let (s, t) = (point(&e["start"]) - c, point(&e["end"]) - c);
                    let sign = if way == "left" { 1.0 } else { -1.0 };
                    e["radius_m"].as_f64().unwrap()
                        * (sign * (t.y.atan2(t.x) - s.y.atan2(s.x)))
                            .rem_euclid(std::f64::consts::TAU)
                })
                .sum();
            assert!(
                flown >= turn.abs() - 1e-3,
                "{pose}: {flown} m of the turn flown"
            );
        }
        // Every one of these poses is off the route or pointing elsewhere: a new version.
        let now = answer["route_version"].as_u64().unwrap();
        assert_eq!(now, version + 1, "{pose}");
        version = now;
        let (_, session) = get(&base, "/v1/sessions/uav-off").await;
        assert_eq!(session["route"], answer["route"]);
        assert_eq!(session["route_version"], now);
        answered += 1;
    }
    assert_eq!(answered, 4, "only the pose inside a threat is refused");
    // At the goal nothing is left to fly.
    let at_goal = json!({"uav_id": "uav-off", "pose": {"position": plan["goal"], "heading_deg": 10.0, "turn_remaining_m": 500.0}});
    let (status, body) = post(&base, "/v1/replan", &at_goal).await;
    assert_eq!(status, StatusCode::OK, "{body}");
    assert_eq!(body["route"]["path"], json!([]));
    assert_eq!(body["route"]["waypoints"], json!([plan["goal"]]));
    // Inside a lethal circle: refused with its own code.
    let inside = json!({"uav_id": "uav-off", "pose": {"position": plan["threats"][0]["center"], "heading_deg": 0.0}});
    let (status, body) = post(&base, "/v1/replan", &inside).await;
    assert_problem(
        status,
        &body,
        StatusCode::UNPROCESSABLE_ENTITY,
        "pose_in_threat",
    );
}

#[tokio::test]
async fn requests_that_would_explode_the_lattice_are_refused_before_planning() {
    let base = start().await;
    let body = json!({"bounds": {"min": [0, 0], "max": [130_000, 130_000]}, "start": [0, 0],
        "goal": [113_000, 128_000], "vehicle": {"speed_mps": 50, "min_turn_radius_m": 1e12,
        "max_turn_angle_deg": 30, "step_m": 1000, "radar_range_m": 2000}});
    for path in ["/v1/plan", "/v1/simulate"] {
        let (status, answer) = post(&base, path, &body).await;
        assert_problem(
            status,
            &answer,
            StatusCode::UNPROCESSABLE_ENTITY,
            "turn_resolution_too_fine",
        );
    }
    let mut huge = body.clone();
    huge["vehicle"]["min_turn_radius_m"] = json!(2000);
    huge["bounds"]["max"] = json!([1e308, 1e308]);
    let (status, answer) = post(&base, "/v1/plan", &huge).await;
    assert_problem(
        status,
        &answer,
        StatusCode::UNPROCESSABLE_ENTITY,
        "search_space_too_large",
    );
    // The service keeps answering.
    let (status, _) = get(&base, "/healthz").await;
    assert_eq!(status, StatusCode::OK);
}

#[tokio::test]
async fn undecodable_paths_get_problem_documents() {
    let base = start().await;
    for path in [
        "/v1/sessions/%FF",
        "/v1/sessions/%FF/map.svg",
        "/v1/sessions/%FF/route.geojson",
    ] {
        for method in [reqwest::Method::GET, reqwest::Method::DELETE] {
            if method == reqwest::Method::DELETE && path != "/v1/sessions/%FF" {
                continue;
            }
            let response = Client::new()
                .request(method.clone(), format!("{base}{path}"))
                .send()
                .await
                .unwrap();
            assert_eq!(
                response.status(),
                StatusCode::BAD_REQUEST,
                "{method} {path}"
            );
            assert_eq!(
                response.headers()["content-type"],
                "application/problem+json",
                "{method} {path}"
            );
            let body: Value = response.json().await.unwrap();
            assert_eq!(body["code"], "invalid_path", "{method} {path}");
        }
    }
}

#[tokio::test]
async fn the_session_listing_comes_in_linked_pages() {
    let base = start().await;
    let mut plan = scenario(4);
    for k in 0..5 {
        plan["uav_id"] = json!(format!("page-{k}"));
        let (status, _) = post(&base, "/v1/plan", &plan).await;
        assert_eq!(status, StatusCode::OK);
    }
    let mut seen = Vec::new();
    let mut next = Some(format!("{base}/v1/sessions?limit=2"));
    for _ in 0..10 {
        let Some(url) = next.take() else { break };
        let response = Client::new().get(url).send().await.unwrap();
        assert_eq!(response.status(), StatusCode::OK);
        next = response.headers().get("link").map(|link| {
            let link = link.to_str().unwrap();
            let path = link.trim_start_matches('<').split('>').next().unwrap();
            assert!(link.ends_with("rel=\"next\""), "{link}");
            format!("{base}{path}")
        });
        let page: Vec<Value> = response.json().await.unwrap();
        assert!(page.len() <= 2);
        seen.extend(
            page.into_iter()
                .map(|s| s["uav_id"].as_str().unwrap().to_owned()),
        );
    }
    let expected: Vec<String> = (0..5).map(|k| format!("page-{k}")).collect();
    assert_eq!(seen, expected);
    let (status, body) = get(&base, "/v1/sessions?limit=0").await;
    assert_problem(status, &body, StatusCode::BAD_REQUEST, "invalid_query");
}

#[tokio::test]
async fn a_replan_goes_round_a_detected_zone_and_the_session_keeps_it() {
    let base = start().await;
    let mut plan = scenario(2);
    plan["uav_id"] = json!("zoned");
    plan["threats"] = json!([]);
    plan["bounds"] = json!({"min": [0.0, 0.0], "max": [100e3, 100e3]});
    plan["start"] = json!([5e3, 50e3]);
    plan["goal"] = json!([95e3, 50e3]);
    let (status, planned) = post(&base, "/v1/plan", &plan).await;
    assert_eq!(status, StatusCode::OK, "{planned}");
    let hangar = json!({"id": "hangar", "polygon": [[45e3, 38e3], [60e3, 38e3], [60e3, 52e3], [52e3, 52e3], [52e3, 64e3], [45e3, 64e3]]});
    let pose = json!({"position": [30e3, 50e3], "heading_deg": 90.0});
    let body = json!({"uav_id": "zoned", "pose": pose, "detected_threats": [hangar]});
    let (status, replanned) = post(&base, "/v1/replan", &body).await;
    assert_eq!(status, StatusCode::OK, "{replanned}");
    assert_eq!(replanned["detour"]["threat_ids"], json!(["hangar"]));
    assert_eq!(replanned["route_version"], 2);
    let mut now = plan.clone();
    now["start"] = json!([30e3, 50e3]);
    now["start_heading_deg"] = json!(90.0);
    now["no_fly_zones"] = json!([hangar]);
    checker::check_route(&replanned["route"], &checker::expect_for(&now))
        .unwrap_or_else(|e| panic!("unsafe replan: {e}"));
    let (_, session) = get(&base, "/v1/sessions/zoned").await;
    assert_eq!(
        session["request"]["no_fly_zones"],
        json!([hangar]),
        "{session}"
    );
    // A zone that crosses itself is refused naming it.
    let bow_tie =
        json!({"id": "bad", "polygon": [[40e3, 40e3], [60e3, 60e3], [60e3, 40e3], [40e3, 60e3]]});
    let body = json!({"uav_id": "zoned", "pose": pose, "detected_threats": [hangar, bow_tie]});
    let (status, refused) = post(&base, "/v1/replan", &body).await;
    assert_problem(
        status,
        &refused,
        StatusCode::UNPROCESSABLE_ENTITY,
        "invalid_input",
    );
    assert_eq!(refused["field"], "detected_threats[1].polygon");
}

#[tokio::test]
async fn a_refusal_names_the_moving_threat_it_met_when_and_where() {
    let base = start().await;
    // A convoy 20 km north of the route's middle comes south at 20 m/s and reaches the route
    // at 1000 s, when the aircraft does; the grid baseline plans as if nothing moved.
    let request = json!({
        "bounds": {"min": [0.0, 0.0], "max": [100_000.0, 60_000.0]},
        "start": [5000.0, 30_000.0], "goal": [95_000.0, 30_000.0],
        "vehicle": {"speed_mps": 50.0, "min_turn_radius_m": 1500.0, "max_turn_angle_deg": 30.0,
                    "step_m": 1000.0, "radar_range_m": 1000.0},
        "threats": [{"id": "convoy", "center": [55_000.0, 50_000.0], "r_min_m": 2000.0,
                     "r_max_m": 3000.0, "velocity_mps": [0.0, -20.0]}],
        "algorithm": "grid_astar"
    });
    let (status, problem) = post(&base, "/v1/plan", &request).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{problem}");
    assert_eq!(problem["code"], "no_route");
    let blocked = &problem["blocked_by"];
    assert_eq!(blocked["id"], "convoy", "{problem}");
    let t = blocked["time_s"].as_f64().unwrap();
    let x = blocked["position"][0].as_f64().unwrap();
    assert!((900.0..1100.0).contains(&t), "{problem}");
    assert!((x - (5000.0 + 50.0 * t)).abs() < 10.0, "{problem}");
    // The improved A* plans in space-time and goes round it.
    let mut timed = request.clone();
    timed["algorithm"] = json!("astar");
    let (status, planned) = post(&base, "/v1/plan", &timed).await;
    assert_eq!(status, StatusCode::OK, "{planned}");
}
