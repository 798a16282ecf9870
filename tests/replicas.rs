//! Two replicas of the service on one Redis: a session planned on one is replanned on the
//! other and read back on the first; 50 concurrent replans of one session at one version,
//! split across both, have exactly one winner.
// Drives the service (its router, binary or stores): needs the `service` feature.
#![cfg(feature = "service")]

mod common;

use common::{get, post, scenario, start_server, test_redis};
use reqwest::StatusCode;
use serde_json::json;

#[tokio::test]
async fn two_replicas_share_sessions_and_never_lose_an_update() {
    let Some(url) = test_redis(1) else { return };
    let store = ["--store".as_ref(), url.as_ref()];
    let (mut a, base_a) = start_server(&store);
    let (mut b, base_b) = start_server(&store);
    let mission = scenario(1);
    let mut plan = mission.clone();
    plan["uav_id"] = json!("shared-1");
    let (status, planned) = post(&base_a, "/v1/plan", &plan).await;
    assert_eq!(status, StatusCode::OK, "{planned}");
    let version = planned["route_version"].as_u64().unwrap();
    let replan = |threat: &serde_json::Value, version: u64| {
        json!({
            "uav_id": "shared-1", "route_version": version,
            "pose": {"position": [24000.0, 28000.0], "heading_deg": 40.0},
            "detected_threats": [threat],
        })
    };
    let (status, replanned) = post(
        &base_b,
        "/v1/replan",
        &replan(&mission["unknown_threats"][0], version),
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{replanned}");
    let version = replanned["route_version"].as_u64().unwrap();
    let (_, seen) = get(&base_a, "/v1/sessions/shared-1").await;
    assert_eq!(seen["route_version"], version, "replica A sees B's replan");

    // Fifty replans at one version, alternating replicas: each would make a detour.
    let threat =
        json!({"id": "late", "center": [40000.0, 47000.0], "r_min_m": 4000.0, "r_max_m": 7000.0});
    let body = replan(&threat, version);
    let racers: Vec<_> = (0..50)
        .map(|k| {
            let base = if k % 2 == 0 {
                base_a.clone()
            } else {
                base_b.clone()
            };
            let body = body.clone();
            tokio::spawn(async move { post(&base, "/v1/replan", &body).await })
        })
        .collect();
    let mut won = 0;
    for racer in racers {
        let (status, answer) = racer.await.unwrap();
        match status {
            StatusCode::OK => won += 1,
            StatusCode::CONFLICT => assert_eq!(answer["code"], "version_conflict"),
            other => panic!("unexpected {other}: {answer}"),
        }
    }
    assert_eq!(won, 1, "exactly one replan wins");
    let (_, final_a) = get(&base_a, "/v1/sessions/shared-1").await;
    let (_, final_b) = get(&base_b, "/v1/sessions/shared-1").await;
    assert_eq!(final_a, final_b);
    assert_eq!(final_a["route_version"], version + 1);
    a.kill().unwrap();
    b.kill().unwrap();
    a.wait().unwrap();
    b.wait().unwrap();
}

/// Starts a private `redis-server` on `port` (none: the test is skipped, except in CI).
fn private_redis(port: u16) -> Option<std::process::Child> {
    let spawned = std::process::Command::new("redis-server")
        .args([
            "--port",
            &port.to_string(),
            "--save",
            "",
            "--appendonly",
            "no",
        ])
        .stdout(std::process::Stdio::null())
        .spawn();
    match spawned {
        Ok(child) => {
            std::thread::sleep(std::time::Duration::from_millis(300));
            Some(child)
        }
        Err(e) => {
            assert!(
                std::env::var_os("CI").is_none(),
                "redis-server is needed in CI: {e}"
            );
            eprintln!("skipping: no redis-server ({e})");
            None
        }
    }
}

#[tokio::test]
async fn a_store_that_goes_away_is_503_and_comes_back() {
    let port = 6391;
    let Some(mut redis) = private_redis(port) else {
        return;
    };
    let url = format!("redis://127.0.0.1:{port}/0");
    let (mut server, base) = start_server(&["--store".as_ref(), url.as_ref()]);
    let mut plan = scenario(4);
    plan["uav_id"] = json!("flaky");
    assert_eq!(post(&base, "/v1/plan", &plan).await.0, StatusCode::OK);
    redis.kill().unwrap();
    redis.wait().unwrap();
    let (status, body) = get(&base, "/readyz").await;
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE, "{body}");
    assert_eq!(body["code"], "store_unavailable");
    let (status, body) = post(&base, "/v1/plan", &plan).await;
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE, "{body}");
    assert_eq!(body["code"], "store_unavailable");
    assert_eq!(
        get(&base, "/healthz").await.0,
        StatusCode::OK,
        "alive all along"
    );
    let mut redis = private_redis(port).expect("redis-server started before");
    assert_eq!(get(&base, "/readyz").await.0, StatusCode::OK, "recovered");
    assert_eq!(post(&base, "/v1/plan", &plan).await.0, StatusCode::OK);
    server.kill().unwrap();
    server.wait().unwrap();
    redis.kill().unwrap();
    redis.wait().unwrap();
}
