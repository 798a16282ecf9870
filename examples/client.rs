//! A Rust client of the service: starts it in process on a free port, plans paper mission 1
//! for an aircraft, reports a threat and prints the detour. Run with
//! `cargo run --example client`.

use serde_json::{Value, json};
use std::sync::Arc;
use std::time::Duration;
use uav_planner::service::sessions::MemoryStore;
use uav_planner::service::{self, AppState, ServiceConfig};

#[tokio::main]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    let store = Arc::new(MemoryStore::new(100, Duration::from_hours(1)));
    let app = service::app(AppState::new(store, ServiceConfig::default()));
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await?;
    let base = format!("http://{}", listener.local_addr()?);
    tokio::spawn(async move { axum::serve(listener, app).await });

    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/scenarios/paper-1.json"
    );
    let mut plan: Value = serde_json::from_str(&std::fs::read_to_string(path)?)?;
    plan["uav_id"] = json!("uav-1");
    let client = reqwest::Client::new();
    let planned: Value = client
        .post(format!("{base}/v1/plan"))
        .json(&plan)
        .send()
        .await?
        .json()
        .await?;
    println!(
        "planned version {} of {:.0} m",
        planned["route_version"], planned["metrics"]["length_m"]
    );
    let replanned: Value = client
        .post(format!("{base}/v1/replan"))
        .json(&json!({
            "uav_id": "uav-1",
            "route_version": planned["route_version"],
            "pose": {"position": [24000.0, 28000.0], "heading_deg": 40.0},
            "detected_threats": [plan["unknown_threats"][0]],
        }))
        .send()
        .await?
        .json()
        .await?;
    println!(
        "version {}: detour by {} from {} to {}",
        replanned["route_version"],
        replanned["detour"]["method"],
        replanned["detour"]["entry"],
        replanned["detour"]["exit"]
    );
    Ok(())
}
