//! Arbitrary bytes as request bodies through the real router (decoding, field-naming
//! validation, planning, simulation and replanning): every answer is a success or a problem
//! document with a 4xx status and a code, never a panic or a 5xx.
#![no_main]

use axum::body::{Body, to_bytes};
use axum::http::{Request, StatusCode};
use libfuzzer_sys::fuzz_target;
use std::sync::{Arc, OnceLock};
use std::time::Duration;
use tower::ServiceExt;
use uav_planner::service::sessions::MemoryStore;
use uav_planner::service::{AppState, ServiceConfig, app};

struct Harness {
    runtime: tokio::runtime::Runtime,
    router: axum::Router,
}

fn harness() -> &'static Harness {
    static HARNESS: OnceLock<Harness> = OnceLock::new();
    HARNESS.get_or_init(|| {
        let config = ServiceConfig {
            // Keeps each run short: the service caps every search's time.
            max_planning_ms: 100,
            ..ServiceConfig::default()
        };
        let store = Arc::new(MemoryStore::new(64, Duration::from_secs(600)));
        Harness {
            runtime: tokio::runtime::Runtime::new().expect("runtime"),
            router: app(AppState::new(store, config)),
        }
    })
}

fuzz_target!(|data: &[u8]| {
    let harness = harness();
    harness.runtime.block_on(async {
        for path in ["/v1/plan", "/v1/simulate", "/v1/replan"] {
            let request = Request::post(path)
                .header("content-type", "application/json")
                .body(Body::from(data.to_vec()))
                .expect("request");
            let response = harness.router.clone().oneshot(request).await.expect("infallible");
            let status = response.status();
            let body = to_bytes(response.into_body(), usize::MAX).await.expect("body");
            let answer: serde_json::Value = serde_json::from_slice(&body).expect("JSON answer");
            assert!(!status.is_server_error(), "{path}: {status} {answer}");
            if status == StatusCode::OK {
                // A route answered must be clear; a simulated flight may honestly fail
                // through a threat sensed too late, and must then say so.
                let entered = answer["metrics"]["min_clearance_m"]
                    .as_f64()
                    .is_some_and(|clearance| clearance < -1e-6);
                if path == "/v1/simulate" {
                    assert!(
                        !entered || answer["outcome"] == "lethal_entry",
                        "{path}: a flight through a lethal circle reported as {}",
                        answer["outcome"]
                    );
                } else {
                    assert!(!entered, "{path}: route enters a lethal circle");
                }
            } else {
                assert!(answer["code"].is_string(), "{path}: {status} without a code");
            }
        }
    });
});
