//! Unknown members: a member no schema names, in any object of any request body, is 422
//! `unknown_field` naming its path; the members of formats of their own (a QGroundControl
//! `geofence`, a GeoJSON polygon) and what a scenario file carries for people (a free-form
//! `paper_outcome`) are accepted.
//! Each case adds one member to a body the service answers 200 and must get that answer.
// Drives the service (its router, binary or stores): needs the `service` feature.
#![cfg(feature = "service")]

mod common;

use common::{get, post, scenario, serve_memory};
use reqwest::StatusCode;
use serde_json::{Value, json};
use uav_planner::service::ServiceConfig;

/// The member no schema names.
const STRANGER: &str = "zz_not_a_member";

/// A seed body of the fuzz corpus (a scenario with moving threats and zones, a fleet plan,
/// a geofence).
fn seed(name: &str) -> Value {
    let path = format!("{}/fuzz/seeds/{name}.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The path of every object in `value` (`""` for the whole body), as the service names
/// fields: `vehicle`, `threats[0]`, `no_fly_zones[1].polygon`.
fn object_paths(value: &Value, at: &str, out: &mut Vec<String>) {
    match value {
        Value::Object(members) => {
            out.push(at.to_owned());
            for (key, member) in members {
                let inner = if at.is_empty() {
                    key.clone()
                } else {
                    format!("{at}.{key}")
                };
                object_paths(member, &inner, out);
            }
        }
        Value::Array(items) => {
            for (k, item) in items.iter().enumerate() {
                object_paths(item, &format!("{at}[{k}]"), out);
            }
        }
        _ => {}
    }
}

/// `body` with the stranger added to the object at `path`.
fn with_stranger(body: &Value, path: &str) -> Value {
    let mut changed = body.clone();
    let mut at = &mut changed;
    for part in path.split('.').filter(|p| !p.is_empty()) {
        let (key, indices) = part.split_once('[').map_or((part, ""), |(k, i)| (k, i));
        at = &mut at[key];
        for index in indices.split('[').filter(|i| !i.is_empty()) {
            at = &mut at[index.trim_end_matches(']').parse::<usize>().unwrap()];
        }
    }
    at[STRANGER] = json!(1);
    changed
}

/// Posts `body` with the stranger in each of its objects: refused naming it, but inside the
/// objects under one of `open` (formats of their own), where it is as good as without it.
async fn strangers_everywhere(base: &str, route: &str, body: &Value, open: &[&str]) {
    let (status, answer) = post(base, route, body).await;
    assert_eq!(
        status,
        StatusCode::OK,
        "{route} without strangers: {answer}"
    );
    let mut paths = Vec::new();
    object_paths(body, "", &mut paths);
    assert!(paths.len() >= 4, "{route}: only {} objects", paths.len());
    for path in paths {
        let (status, answer) = post(base, route, &with_stranger(body, &path)).await;
        let named = if path.is_empty() {
            STRANGER.to_owned()
        } else {
            format!("{path}.{STRANGER}")
        };
        if open.iter().any(|o| path.starts_with(o)) {
            assert_eq!(
                status,
                StatusCode::OK,
                "{route} {named}: {}",
                answer["detail"]
            );
        } else {
            assert_eq!(
                (status, answer["code"].as_str(), answer["field"].as_str()),
                (
                    StatusCode::UNPROCESSABLE_ENTITY,
                    Some("unknown_field"),
                    Some(named.as_str())
                ),
                "{route} {named}: {}",
                answer["detail"]
            );
        }
    }
}

#[tokio::test]
async fn every_object_of_a_plan_refuses_a_member_it_does_not_know() {
    let base = serve_memory(100, ServiceConfig::default()).await;
    let mut body = seed("plan-time-and-polygons");
    body["no_fly_zones"][0]["polygon"] = json!({
        "type": "Polygon",
        "coordinates": [[[60_000, 20_000], [64_000, 20_000], [64_000, 24_000], [60_000, 24_000], [60_000, 20_000]]],
    });
    body["limits"] = json!({"max_expansions": 500_000, "timeout_ms": 2000});
    body["uav_id"] = json!("members-1");
    body["airspace"] = json!("members");
    body["deconflict"] = json!(true);
    strangers_everywhere(
        &base,
        "/v1/plan",
        &body,
        &["no_fly_zones[0].polygon", "paper_outcome"],
    )
    .await;
    strangers_everywhere(&base, "/v1/plan", &seed("plan-geofence"), &["geofence"]).await;
}

#[tokio::test]
async fn every_object_of_a_mission_refuses_a_member_it_does_not_know() {
    let base = serve_memory(100, ServiceConfig::default()).await;
    strangers_everywhere(
        &base,
        "/v1/simulate",
        &seed("plan-time-and-polygons"),
        &["paper_outcome"],
    )
    .await;
}

#[tokio::test]
async fn every_object_of_a_replan_refuses_a_member_it_does_not_know() {
    let base = serve_memory(100, ServiceConfig::default()).await;
    let mut plan = scenario(1);
    plan["uav_id"] = json!("members-2");
    let (status, answer) = post(&base, "/v1/plan", &plan).await;
    assert_eq!(status, StatusCode::OK, "{answer}");
    // Each replan stores a new version: the body names none, so that every one is fresh.
    let body = json!({
        "uav_id": "members-2",
        "pose": {"position": [24000.0, 28000.0], "heading_deg": 40.0, "time_s": 800.0},
        "detected_threats": [
            {"id": "unknown-1", "center": [30000.0, 35000.0], "r_min_m": 4000.0, "r_max_m": 7000.0},
            {"id": "far-zone", "polygon": [[100_000, 5000], [104_000, 5000], [104_000, 9000]],
             "velocity_mps": [1.0, 0.0]},
        ],
    });
    strangers_everywhere(&base, "/v1/replan", &body, &[]).await;
}

#[tokio::test]
async fn a_typo_is_named_with_the_member_meant() {
    let base = serve_memory(100, ServiceConfig::default()).await;
    let mut body = scenario(1);
    body["vehicle"]["safety_margn_m"] = json!(500.0);
    body["no_fly_zone"] = json!([]);
    let (status, answer) = post(&base, "/v1/plan", &body).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{answer}");
    assert_eq!(answer["code"], "unknown_field");
    assert_eq!(answer["field"], "no_fly_zone");
    let detail = answer["detail"].as_str().unwrap();
    assert!(detail.contains("did you mean `no_fly_zones`"), "{detail}");
    assert!(detail.contains("vehicle.safety_margn_m"), "{detail}");
}

#[tokio::test]
async fn scenario_files_and_examples_are_bodies_as_they_are() {
    let base = serve_memory(100, ServiceConfig::default()).await;
    let examples = format!("{}/examples", env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<_> = ["scenarios", ""]
        .iter()
        .flat_map(|dir| std::fs::read_dir(format!("{examples}/{dir}")).unwrap())
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    assert!(files.len() >= 7, "{files:?}");
    for file in files {
        let body: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
        for route in ["/v1/plan", "/v1/simulate"] {
            let (status, answer) = post(&base, route, &body).await;
            assert_eq!(
                status,
                StatusCode::OK,
                "{} {route}: {answer}",
                file.display()
            );
        }
    }
}

#[tokio::test]
async fn the_published_request_schemas_are_closed_but_for_formats_of_their_own() {
    let base = serve_memory(100, ServiceConfig::default()).await;
    let (status, doc) = get(&base, "/openapi.json").await;
    assert_eq!(status, StatusCode::OK);
    let schemas = &doc["components"]["schemas"];
    for name in [
        "PlanBody",
        "SimulateBody",
        "ReplanBody",
        "Vehicle",
        "Threat",
        "NoFlyZone",
        "PoseReport",
        "Bounds",
        "SearchLimits",
        "ApfParams",
    ] {
        assert_eq!(
            schemas[name]["additionalProperties"],
            json!(false),
            "{name}: {}",
            schemas[name]
        );
        assert!(schemas[name].get("allOf").is_none(), "{name} is one object");
    }
    for name in ["GeoFence", "FencePolygon", "FenceCircle", "GeoJsonPolygon"] {
        assert!(
            schemas[name].get("additionalProperties").is_none(),
            "{name} is open"
        );
    }
    for body in ["PlanBody", "SimulateBody"] {
        for member in ["name", "description", "paper_outcome", "unknown_threats"] {
            assert!(
                schemas[body]["properties"].get(member).is_some(),
                "{body}.{member}"
            );
        }
    }
}
