//! Requests that used to exhaust memory or run without end, planned by the real binary under
//! an address-space cap (`ulimit -v`, RLIMIT_AS): a regression fails here, never the machine.
//! Each must end with its own refusal code, or with the search budget, within the cap.
// Drives the service (its router, binary or stores): needs the `service` feature.
#![cfg(feature = "service")]

mod common;

use serde_json::{Value, json};
use std::time::{Duration, Instant};

/// The address-space cap, KiB: 1 GiB, several times the measured peak of the worst
/// admitted request (about 120 MB resident).
const CAP_KIB: u64 = 1 << 20;

/// Runs `uav-planner plan` on `request` under the cap; returns the exit code and stderr.
fn plan_capped(name: &str, request: &Value) -> (Option<i32>, String) {
    let dir = std::env::temp_dir().join(format!("uav-planner-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("{name}.json"));
    std::fs::write(&file, request.to_string()).unwrap();
    let out = common::capped(CAP_KIB)
        .arg("plan")
        .arg(&file)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn turn_parameters_that_exploded_the_lattice_are_refused_with_their_code() {
    let base = common::scenario(1);
    let cases = [
        (
            "turn-radius",
            "/vehicle/min_turn_radius_m",
            json!(1e12),
            "turn_resolution_too_fine",
        ),
        (
            "turn-angle",
            "/vehicle/max_turn_angle_deg",
            json!(1e-9),
            "turn_resolution_too_fine",
        ),
        (
            "tiny-step",
            "/vehicle/step_m",
            json!(1e-150),
            "turn_resolution_too_fine",
        ),
        (
            "huge-bounds",
            "/bounds/max",
            json!([1e308, 1e308]),
            "search_space_too_large",
        ),
    ];
    for (name, pointer, value, code) in cases {
        let mut request = base.clone();
        *request.pointer_mut(pointer).unwrap() = value;
        let (status, stderr) = plan_capped(name, &request);
        assert_eq!(status, Some(2), "{name}: {stderr}");
        assert!(stderr.contains(code), "{name}: {stderr}");
    }
}

/// Aircraft that keep no separation at all (0 m, 0 s) cut each other's tracks into pieces of
/// no length, without end, when they deconflicted: a server under the cap plans three of them
/// crossing, answers each, and lives.
#[tokio::test]
async fn aircraft_that_keep_no_separation_are_planned_within_the_cap() {
    let (child, base) =
        common::start_server_capped(Some(CAP_KIB), &["--store".as_ref(), "memory".as_ref()]);
    let _server = common::Servers(vec![child]);
    let flights = [
        ("a", [5000.0, 30000.0], [55000.0, 30000.0]),
        ("b", [55000.0, 30000.0], [5000.0, 30000.0]),
        ("c", [30000.0, 5000.0], [30000.0, 55000.0]),
    ];
    for (uav_id, start, goal) in flights {
        let body = json!({
            "uav_id": uav_id, "airspace": "none-kept", "deconflict": true,
            "separation_m": 0, "separation_s": 0,
            "bounds": {"min": [0, 0], "max": [60000, 60000]}, "start": start, "goal": goal,
            "vehicle": {"speed_mps": 50, "min_turn_radius_m": 1000, "max_turn_angle_deg": 30,
                        "step_m": 1000, "radar_range_m": 0},
        });
        let (status, answer) = common::post(&base, "/v1/plan", &body).await;
        assert_eq!(status, reqwest::StatusCode::OK, "{uav_id}: {answer}");
    }
    let (status, _) = common::get(&base, "/healthz").await;
    assert_eq!(status, reqwest::StatusCode::OK);
}

#[test]
fn the_worst_admitted_search_ends_on_its_budget_within_the_cap() {
    let request = common::cup_of_threats(500_000, 600_000);
    let (status, stderr) = plan_capped("cup", &request);
    assert_eq!(status, Some(1), "{stderr}");
    assert!(stderr.contains("search_budget_exceeded"), "{stderr}");
}

#[test]
fn the_worst_admitted_zones_end_within_the_cap() {
    // A cup of 20 zones of 1000 vertices round the start, open away from the goal, with the
    // service's 2 s cap: the guide cannot see over it, and the lattice search at 100 m must
    // go round or give up (measured with 5 s: 46 MB resident, 163 000 expansions).
    let request = common::cup_of_zones(500_000, 2000);
    let (status, stderr) = plan_capped("zones", &request);
    assert!(
        status == Some(0) || (status == Some(1) && stderr.contains("search_budget_exceeded")),
        "{status:?}: {stderr}"
    );
}

/// A comb zone of 753 vertices whose 188 teeth hang across the way from start to goal: every
/// lattice step and shot meets hundreds of its edges (about a millisecond an expansion).
fn comb(timeout_ms: u64) -> Value {
    let (x0, width) = (30_000.0, 40_000.0 / 188.0);
    let mut ring = Vec::new();
    for k in 0..188 {
        let a = x0 + f64::from(k) * width;
        ring.extend([
            [a, 30_000.0],
            [a + width / 2.0, 30_000.0],
            [a + width / 2.0, 62_000.0],
        ]);
        if k < 187 {
            ring.push([a + width, 62_000.0]);
        }
    }
    ring.extend([[x0 + 40_000.0, 63_000.0], [x0, 63_000.0]]);
    let mut request = common::scenario(1);
    request["bounds"] = json!({"min": [0.0, 0.0], "max": [100_000.0, 100_000.0]});
    request["start"] = json!([5000.0, 50_000.0]);
    request["goal"] = json!([95_000.0, 56_000.0]);
    request["threats"] = json!([]);
    request["no_fly_zones"] = json!([{"id": "comb", "polygon": ring}]);
    request["limits"] = json!({"timeout_ms": timeout_ms});
    request
}

/// The most threats a request holds (2000), each moving.
fn moving_threats(timeout_ms: u64) -> Value {
    let mut request = comb(timeout_ms);
    request["no_fly_zones"] = json!([]);
    request["start"] = json!([1000.0, 1000.0]);
    request["goal"] = json!([99_000.0, 99_000.0]);
    request["threats"] = (0..2000)
        .map(|i| {
            let a = f64::from(i);
            json!({"id": format!("t{i}"), "r_min_m": 300.0, "r_max_m": 400.0,
                   "center": [5000.0 + f64::from(i % 45) * 2100.0, 5000.0 + f64::from(i / 45) * 2100.0],
                   "velocity_mps": [10.0 * a.cos(), 10.0 * a.sin()]})
        })
        .collect();
    request
}

/// How late an answer may come in these tests, past the deadline asked: the bound
/// (+10% or +50 ms) is measured on the release build (docs/benchmarks.md); the tests run
/// the debug build, whose work outside the searches (reading, checking and indexing 20 000
/// vertices, the gate) is several times slower, beside the other tests on two cores.
const LATE_IN_TESTS: Duration = Duration::from_secs(3);

/// Every kind of heavy work (the largest admitted polygons, a comb, the most moving threats, a
/// deconflicted plan among many aircraft) answers by its deadline under the memory cap:
/// before the one deadline, 20 × 1000 vertices asked for 100 ms answered after 8.6 s.
#[tokio::test]
async fn every_kind_of_heavy_work_answers_by_its_deadline_within_the_cap() {
    let (child, base) =
        common::start_server_capped(Some(CAP_KIB), &["--store".as_ref(), "memory".as_ref()]);
    let _server = common::Servers(vec![child]);
    let timeout_ms = 300;
    let mut crossing = comb(timeout_ms);
    crossing["no_fly_zones"] = json!([]);
    for i in 0..60 {
        let x = 10_000.0 + f64::from(i) * 1300.0;
        let mut flight = crossing.clone();
        flight["uav_id"] = json!(format!("crossing-{i}"));
        flight["airspace"] = json!("heavy");
        flight["start"] = json!([x, 1000.0]);
        flight["goal"] = json!([x, 99_000.0]);
        flight["start_heading_deg"] = json!(0.0);
        let (status, answer) = common::post(&base, "/v1/plan", &flight).await;
        assert_eq!(status, reqwest::StatusCode::OK, "{answer}");
    }
    let mut among = crossing;
    among["uav_id"] = json!("among");
    among["airspace"] = json!("heavy");
    among["deconflict"] = json!(true);
    among["start"] = json!([1000.0, 50_000.0]);
    among["goal"] = json!([99_000.0, 50_000.0]);
    let mut zones = common::cup_of_zones(500_000, timeout_ms);
    zones["limits"] = json!({"timeout_ms": timeout_ms});
    let cases = [
        ("20 zones of 1000 vertices", zones),
        ("a comb", comb(timeout_ms)),
        ("2000 moving threats", moving_threats(timeout_ms)),
        ("among 60 aircraft", among),
    ];
    for (name, request) in cases {
        let began = Instant::now();
        let (status, answer) = common::post(&base, "/v1/plan", &request).await;
        let took = began.elapsed();
        assert!(
            !status.is_server_error(),
            "{name}: {status} {}",
            answer["detail"]
        );
        assert!(
            took <= Duration::from_millis(timeout_ms) + LATE_IN_TESTS,
            "{name}: answered after {took:?} ({status} {})",
            answer["code"]
        );
    }
    let (status, _) = common::get(&base, "/healthz").await;
    assert_eq!(status, reqwest::StatusCode::OK);
}
