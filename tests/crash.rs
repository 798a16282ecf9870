//! Crash safety of the embedded store: a server killed with SIGKILL mid-mission comes back
//! with every session at its latest version, and the mission goes on with `/v1/replan`.
// Drives the service (its router, binary or stores): needs the `service` feature.
#![cfg(feature = "service")]

mod common;

use common::{get, post, scenario, start_server};
use reqwest::StatusCode;
use serde_json::json;
use std::path::Path;
use std::process::Child;

fn start(data_dir: &Path) -> (Child, String) {
    start_server(&["--data-dir".as_ref(), data_dir.as_os_str()])
}

#[tokio::test]
async fn sessions_survive_a_kill_9_and_the_mission_continues() {
    let dir = std::env::temp_dir().join(format!("uav-planner-crash-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mission = scenario(1);

    let (mut server, base) = start(&dir);
    let mut plan = mission.clone();
    plan["uav_id"] = json!("uav-1");
    let (status, planned) = post(&base, "/v1/plan", &plan).await;
    assert_eq!(status, StatusCode::OK, "{planned}");
    let first = json!({
        "uav_id": "uav-1", "route_version": planned["route_version"],
        "pose": {"position": [24000.0, 28000.0], "heading_deg": 40.0},
        "detected_threats": [mission["unknown_threats"][0]],
    });
    let (status, replanned) = post(&base, "/v1/replan", &first).await;
    assert_eq!(status, StatusCode::OK, "{replanned}");
    let version = replanned["route_version"].as_u64().unwrap();
    assert_eq!(version, 2);
    let mut fleet = mission.clone();
    fleet["threats"] = json!([]);
    for k in 0..100 {
        fleet["uav_id"] = json!(format!("fleet-{k}"));
        assert_eq!(post(&base, "/v1/plan", &fleet).await.0, StatusCode::OK);
    }
    server.kill().unwrap(); // SIGKILL: no shutdown, no flush.
    server.wait().unwrap();

    let (mut server, base) = start(&dir);
    let (status, list) = get(&base, "/v1/sessions").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(list.as_array().unwrap().len(), 101);
    let (_, session) = get(&base, "/v1/sessions/uav-1").await;
    assert_eq!(session["route_version"], version);
    assert!(
        session["request"]["threats"]
            .as_array()
            .unwrap()
            .iter()
            .any(|t| t["id"] == "unknown-1"),
        "the detected threat is remembered"
    );
    let next = json!({
        "uav_id": "uav-1", "route_version": version,
        "pose": {"position": [62000.0, 73000.0], "heading_deg": 40.0},
        "detected_threats": [mission["unknown_threats"][1]],
    });
    let (status, continued) = post(&base, "/v1/replan", &next).await;
    assert_eq!(status, StatusCode::OK, "{continued}");
    assert!(continued["route_version"].as_u64().unwrap() >= version);
    server.kill().unwrap();
    server.wait().unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}
