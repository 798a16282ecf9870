//! A hostile battery over the surfaces that carry time (moving and windowed threats, moving
//! and windowed no-fly zones, a mission's unknown threats and zones, a replan's detections)
//! and over every limit `docs/service.md` documents for one request (threats, vertices, ids,
//! separations, turn resolution, search budget, lattice, body). Each case changes one member
//! of a paper scenario and must get the documented answer: the refusal code naming its field
//! one past a bound, and no refusal of that field (nor any 5xx) at the bound.
// Drives the service (its router, binary or stores): needs the `service` feature.
#![cfg(feature = "service")]

mod common;

use common::{post, scenario, serve_memory};
use serde_json::{Value, json};
use uav_planner::service::ServiceConfig;

/// What a case must be answered with.
enum Expect {
    /// 422 `invalid_input` naming this field.
    Refused(String),
    /// Anything but a 5xx or a refusal naming this field.
    Admitted(String),
}

/// A no-fly zone far from paper mission 1's route (its north-east corner region).
fn quiet_zone(motion: &Value) -> Value {
    let mut zone = json!({
        "id": "z",
        "polygon": [[90_000.0, 5_000.0], [95_000.0, 5_000.0], [95_000.0, 10_000.0], [90_000.0, 10_000.0]],
    });
    for (k, v) in motion.as_object().unwrap() {
        zone[k] = v.clone();
    }
    zone
}

/// The members a moving object may carry past and at their bounds, each with what it
/// must be answered with (`at` is the object's field, e.g. `threats[0]`).
fn motions() -> Vec<(Value, &'static str, bool)> {
    // (members, the field named, refused?)
    vec![
        (json!({"velocity_mps": [1e308, 0.0]}), "velocity_mps", true),
        (json!({"velocity_mps": [-1e308, 0.0]}), "velocity_mps", true),
        (json!({"velocity_mps": [0.0, 1e200]}), "velocity_mps", true),
        (
            json!({"velocity_mps": [1e308, 1e308]}),
            "velocity_mps",
            true,
        ),
        (
            json!({"velocity_mps": [2000.001, 0.0]}),
            "velocity_mps",
            true,
        ),
        (
            json!({"velocity_mps": [1500.0, 1500.0]}),
            "velocity_mps",
            true,
        ),
        (
            json!({"velocity_mps": [2000.0, 0.0]}),
            "velocity_mps",
            false,
        ),
        (
            json!({"velocity_mps": [0.0, -2000.0]}),
            "velocity_mps",
            false,
        ),
        (
            json!({"velocity_mps": [1414.0, -1414.0]}),
            "velocity_mps",
            false,
        ),
        (json!({"active_from_s": 1e300}), "active_from_s", true),
        (
            json!({"active_from_s": 10_000_001.0}),
            "active_from_s",
            true,
        ),
        (
            json!({"active_from_s": -10_000_001.0}),
            "active_from_s",
            true,
        ),
        (
            json!({"active_from_s": 10_000_000.0}),
            "active_from_s",
            false,
        ),
        (
            json!({"active_from_s": -10_000_000.0}),
            "active_from_s",
            false,
        ),
        (json!({"active_until_s": 1e308}), "active_until_s", true),
        (
            json!({"active_until_s": 10_000_001.0}),
            "active_until_s",
            true,
        ),
        (
            json!({"active_until_s": 10_000_000.0}),
            "active_until_s",
            false,
        ),
        (
            json!({"active_from_s": 100.0, "active_until_s": 50.0}),
            "active_until_s",
            true,
        ),
        (
            json!({"active_from_s": 50.0, "active_until_s": 50.0}),
            "active_until_s",
            false,
        ),
        (
            json!({"velocity_mps": [2000.0, 0.0], "active_from_s": -10_000_000.0, "active_until_s": 10_000_000.0}),
            "velocity_mps",
            false,
        ),
    ]
}

/// Every case: a path, a body and what it must be answered with.
fn cases() -> Vec<(String, &'static str, Value, Expect)> {
    let mut cases = Vec::new();
    for (members, member, refused) in motions() {
        let expect = |at: &str| {
            let field = format!("{at}.{member}");
            if refused {
                Expect::Refused(field)
            } else {
                Expect::Admitted(field)
            }
        };
        let with = |object: &mut Value| {
            for (k, v) in members.as_object().unwrap() {
                object[k] = v.clone();
            }
        };
        // A known threat of a plan.
        let mut plan = scenario(1);
        with(&mut plan["threats"][0]);
        cases.push((
            format!("plan threat {members}"),
            "/v1/plan",
            plan,
            expect("threats[0]"),
        ));
        // A no-fly zone of a plan.
        let mut plan = scenario(1);
        plan["no_fly_zones"] = json!([quiet_zone(&members)]);
        cases.push((
            format!("plan zone {members}"),
            "/v1/plan",
            plan,
            expect("no_fly_zones[0]"),
        ));
        // A mission's unknown threat, and an unknown zone of it.
        let mut mission = scenario(1);
        with(&mut mission["unknown_threats"][0]);
        cases.push((
            format!("simulate unknown threat {members}"),
            "/v1/simulate",
            mission,
            expect("unknown_threats[0]"),
        ));
        let mut mission = scenario(1);
        let unknown = mission["unknown_threats"].as_array().unwrap().len();
        mission["unknown_threats"]
            .as_array_mut()
            .unwrap()
            .push(quiet_zone(&members));
        cases.push((
            format!("simulate unknown zone {members}"),
            "/v1/simulate",
            mission,
            expect(&format!("unknown_threats[{unknown}]")),
        ));
    }
    cases
}

/// Whether `answer` refuses `field` as invalid.
fn names(answer: &Value, field: &str) -> bool {
    answer["code"] == "invalid_input" && answer["field"] == field
}

#[tokio::test]
async fn out_of_bounds_motion_is_refused_by_name_and_bounds_are_admitted() {
    let base = serve_memory(100, ServiceConfig::default()).await;
    let cases = cases();
    assert!(cases.len() >= 80, "{} cases", cases.len());
    let mut failures = Vec::new();
    for (name, path, body, expect) in &cases {
        let (status, answer) = post(&base, path, body).await;
        let ok = match expect {
            Expect::Refused(field) => status == 422 && names(&answer, field),
            Expect::Admitted(field) => status.as_u16() < 500 && !names(&answer, field),
        };
        if !ok {
            failures.push(format!("{name}: {status} {answer}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A replan's detections carry the same bounds, named in its own list.
#[tokio::test]
async fn a_replan_refuses_a_detection_past_the_bounds_by_name() {
    let base = serve_memory(100, ServiceConfig::default()).await;
    let mut plan = scenario(1);
    plan["uav_id"] = json!("hostile-1");
    let (status, answer) = post(&base, "/v1/plan", &plan).await;
    assert_eq!(status, 200, "{answer}");
    for (members, member, refused) in motions() {
        let mut detection = json!({"id": "d", "center": [60_000.0, 20_000.0], "r_min_m": 1000.0, "r_max_m": 2000.0});
        for (k, v) in members.as_object().unwrap() {
            detection[k] = v.clone();
        }
        let body = json!({
            "uav_id": "hostile-1",
            "pose": {"position": [10_000.0, 10_000.0], "heading_deg": 45.0, "time_s": 200.0},
            "detected_threats": [detection],
        });
        let (status, answer) = post(&base, "/v1/replan", &body).await;
        let field = format!("detected_threats[0].{member}");
        if refused {
            assert!(
                status == 422 && names(&answer, &field),
                "{members}: {status} {answer}"
            );
        } else {
            assert!(
                status.as_u16() < 500 && !names(&answer, &field),
                "{members}: {status} {answer}"
            );
        }
    }
}

/// `n` points evenly round the circle of `radius` about `center`, counter-clockwise.
fn ring(center: [f64; 2], radius: f64, n: usize) -> Vec<[f64; 2]> {
    (0..n)
        .map(|k| {
            #[allow(clippy::cast_precision_loss)]
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            [center[0] + radius * a.cos(), center[1] + radius * a.sin()]
        })
        .collect()
}

/// `n` points evenly along the perimeter of the square from the origin to `[side, side]`,
/// counter-clockwise from the origin.
fn perimeter(side: f64, n: usize) -> Vec<[f64; 2]> {
    (0..n)
        .map(|k| {
            #[allow(clippy::cast_precision_loss)]
            let s = 4.0 * side * k as f64 / n as f64;
            match 4 * k / n {
                0 => [s, 0.0],
                1 => [side, s - side],
                2 => [3.0 * side - s, side],
                _ => [0.0, 4.0 * side - s],
            }
        })
        .collect()
}

/// Polygons are at most 1000 vertices, counted once closed: 1000 (open or closed by
/// repeating the first) are admitted, 1001 refused by name, for the operating area and a
/// no-fly zone.
#[tokio::test]
async fn polygons_hold_at_most_a_thousand_vertices_counted_once_closed() {
    let base = serve_memory(100, ServiceConfig::default()).await;
    let closed = |mut points: Vec<[f64; 2]>| {
        points.push(points[0]);
        points
    };
    let area = |n| perimeter(130_000.0, n);
    let zone = |n| ring([100_000.0, 20_000.0], 3_000.0, n);
    let cases = [
        ("operating_area", json!(area(1000)), false),
        ("operating_area", json!(closed(area(1000))), false),
        ("operating_area", json!(area(1001)), true),
        ("operating_area", json!(closed(area(1001))), true),
        ("no_fly_zones[0].polygon", json!(zone(1000)), false),
        ("no_fly_zones[0].polygon", json!(closed(zone(1000))), false),
        ("no_fly_zones[0].polygon", json!(zone(1001)), true),
    ];
    for (field, polygon, refused) in cases {
        let mut plan = scenario(1);
        if field == "operating_area" {
            plan["operating_area"] = polygon;
        } else {
            plan["no_fly_zones"] = json!([{"id": "z", "polygon": polygon}]);
        }
        let (status, answer) = post(&base, "/v1/plan", &plan).await;
        let named = names(&answer, field);
        if refused {
            assert!(status == 422 && named, "{field}: {status} {answer}");
        } else {
            assert!(
                status.as_u16() < 500 && !named,
                "{field}: {status} {answer}"
            );
        }
    }
}

/// `count` disjoint rings of `vertices` vertices each, in paper mission 1's south-east
/// corner, well off its route.
fn corner_rings(count: usize, vertices: usize) -> Vec<Value> {
    (0..count)
        .map(|k| {
            #[allow(clippy::cast_precision_loss)]
            let (cx, cy) = (
                102_000.0 + (k % 5) as f64 * 5000.0,
                3000.0 + (k / 5) as f64 * 5000.0,
            );
            (0..vertices)
                .map(|i| {
                    #[allow(clippy::cast_precision_loss)]
                    let a = i as f64 * std::f64::consts::TAU / vertices as f64;
                    json!([cx + 2000.0 * a.cos(), cy + 2000.0 * a.sin()])
                })
                .collect()
        })
        .collect()
}

/// Paper mission 1 with `count` small threats in its south-east corner, off its route.
fn with_corner_threats(count: usize) -> Value {
    let mut body = scenario(1);
    body["threats"] = (0..count)
        .map(|k| {
            #[allow(clippy::cast_precision_loss)]
            let (x, y) = (
                100_000.0 + (k % 50) as f64 * 600.0,
                500.0 + (k / 50) as f64 * 500.0,
            );
            json!({"id": format!("c{k}"), "center": [x, y], "r_min_m": 50.0, "r_max_m": 60.0})
        })
        .collect();
    body["unknown_threats"] = json!([]);
    body
}

/// What a documented limit's case must get: admitted (any answer but a 5xx or a refusal
/// naming the limit) or refused with this code naming this field (`None`: a limit of the
/// whole request).
struct Limit {
    name: &'static str,
    at: Value,
    past: Value,
    code: &'static str,
    field: Option<&'static str>,
}

/// Every limit `docs/service.md` documents for one request, at the limit and one past it.
fn documented_limits() -> Vec<Limit> {
    let changed = |pointer: &str, value: Value| {
        let mut body = scenario(1);
        if let Some(slot) = body.pointer_mut(pointer) {
            *slot = value;
        } else {
            body[pointer.trim_start_matches('/')] = value;
        }
        body
    };
    let zones = |rings: Vec<Value>| {
        let mut body = scenario(1);
        body["no_fly_zones"] = rings
            .into_iter()
            .enumerate()
            .map(|(k, ring)| json!({"id": format!("z{k}"), "polygon": ring}))
            .collect();
        body
    };
    let mut most_vertices = corner_rings(19, 1000);
    most_vertices.extend(corner_rings(2, 3).into_iter().take(1));
    most_vertices.push(corner_rings(21, 997).pop().unwrap());
    let mut past_vertices = most_vertices.clone();
    past_vertices[20] = corner_rings(21, 998).pop().unwrap();
    let id = |n: usize| "u".repeat(n);
    vec![
        Limit {
            name: "threats",
            at: with_corner_threats(2000),
            past: with_corner_threats(2001),
            code: "too_many_threats",
            field: None,
        },
        Limit {
            name: "polygon vertices per request",
            at: zones(most_vertices),
            past: zones(past_vertices),
            code: "too_many_vertices",
            field: None,
        },
        Limit {
            name: "aircraft id",
            at: changed("/uav_id", json!(id(128))),
            past: changed("/uav_id", json!(id(129))),
            code: "invalid_input",
            field: Some("uav_id"),
        },
        Limit {
            name: "airspace name",
            at: changed("/airspace", json!(id(128))),
            past: changed("/airspace", json!(id(129))),
            code: "invalid_input",
            field: Some("airspace"),
        },
        Limit {
            name: "separation distance",
            at: changed("/separation_m", json!(100_000.0)),
            past: changed("/separation_m", json!(100_000.001)),
            code: "invalid_input",
            field: Some("separation_m"),
        },
        Limit {
            name: "separation buffer",
            at: changed("/separation_s", json!(3600.0)),
            past: changed("/separation_s", json!(3600.001)),
            code: "invalid_input",
            field: Some("separation_s"),
        },
        Limit {
            name: "turn per step",
            at: changed("/vehicle/max_turn_angle_deg", json!(0.05)),
            past: changed("/vehicle/max_turn_angle_deg", json!(0.0499)),
            code: "turn_resolution_too_fine",
            field: None,
        },
        Limit {
            name: "search time",
            at: changed("/limits", json!({"timeout_ms": 1})),
            past: changed("/limits", json!({"timeout_ms": 0})),
            code: "invalid_input",
            field: Some("limits.timeout_ms"),
        },
        Limit {
            name: "search expansions",
            at: changed("/limits", json!({"max_expansions": 1})),
            past: changed("/limits", json!({"max_expansions": 0})),
            code: "invalid_input",
            field: Some("limits.max_expansions"),
        },
    ]
}

#[tokio::test]
async fn every_documented_limit_admits_its_bound_and_refuses_one_past_it() {
    let base = serve_memory(100, ServiceConfig::default()).await;
    for limit in documented_limits() {
        let (status, answer) = post(&base, "/v1/plan", &limit.at).await;
        let refused_for_it = answer["code"] == limit.code
            && limit.field.is_none_or(|field| answer["field"] == field);
        assert!(
            !status.is_server_error() && !refused_for_it,
            "{} at its limit: {status} {}",
            limit.name,
            answer["detail"]
        );
        let (status, answer) = post(&base, "/v1/plan", &limit.past).await;
        assert_eq!(
            (status.as_u16(), answer["code"].as_str()),
            (422, Some(limit.code)),
            "{} one past its limit: {}",
            limit.name,
            answer["detail"]
        );
        if let Some(field) = limit.field {
            assert_eq!(answer["field"], field, "{}", limit.name);
        }
    }
}

#[tokio::test]
async fn the_lattice_and_the_body_admit_their_bound_and_refuse_one_past_it() {
    // The lattice: bounds' area over the step squared, at most `max_search_cells` (here a
    // small one, so that the case at the limit plans at once).
    let base = serve_memory(
        100,
        ServiceConfig {
            max_search_cells: 500_000.0,
            ..ServiceConfig::default()
        },
    )
    .await;
    let lattice = |east: f64| {
        json!({"bounds": {"min": [0.0, 0.0], "max": [east, 500.0]},
               "start": [10.0, 250.0], "goal": [990.0, 250.0],
               "vehicle": {"speed_mps": 10.0, "min_turn_radius_m": 5.0, "max_turn_angle_deg": 30.0,
                           "step_m": 1.0, "radar_range_m": 0.0},
               "threats": []})
    };
    let (status, answer) = post(&base, "/v1/plan", &lattice(1000.0)).await;
    assert_eq!(status.as_u16(), 200, "{}", answer["detail"]);
    let (status, answer) = post(&base, "/v1/plan", &lattice(1000.01)).await;
    assert_eq!(
        (status.as_u16(), answer["code"].as_str()),
        (422, Some("search_space_too_large")),
        "{}",
        answer["detail"]
    );
    // The body: at most `max_body_bytes` (1 MiB), whitespace included.
    let sized = |bytes: usize| {
        let mut text = scenario(1).to_string();
        text.push_str(&" ".repeat(bytes - text.len()));
        text
    };
    let client = reqwest::Client::new();
    for (bytes, expected) in [(1 << 20, 200), ((1 << 20) + 1, 413)] {
        let response = client
            .post(format!("{base}/v1/plan"))
            .header("content-type", "application/json")
            .body(sized(bytes))
            .send()
            .await
            .unwrap();
        assert_eq!(response.status().as_u16(), expected, "{bytes} bytes");
    }
}

#[tokio::test]
async fn coordinates_and_radii_past_a_hundred_thousand_kilometres_are_refused_by_name() {
    let base = serve_memory(100, ServiceConfig::default()).await;
    let far = 1e8;
    let ring = |x: f64| json!([[x, 0.0], [x + 1e4, 0.0], [x + 1e4, 1e4]]);
    let cases = [
        (
            "/no_fly_zones",
            json!([{"id": "z", "polygon": ring(far - 1e4)}]),
            None,
        ),
        (
            "/no_fly_zones",
            json!([{"id": "z", "polygon": ring(far)}]),
            Some("no_fly_zones[0].polygon[1]"),
        ),
        ("/threats/0/center", json!([-far, 5e3]), None),
        (
            "/threats/0/center",
            json!([-far * 1.000_001, 5e3]),
            Some("threats[0].center"),
        ),
        ("/threats/0/r_max_m", json!(far), None),
        (
            "/threats/0/r_max_m",
            json!(far * 1.000_001),
            Some("threats[0].r_max_m"),
        ),
    ];
    for (pointer, value, refused) in cases {
        let mut body = scenario(1);
        match body.pointer_mut(pointer) {
            Some(slot) => *slot = value.clone(),
            None => body[pointer.trim_start_matches('/')] = value.clone(),
        }
        let (status, answer) = post(&base, "/v1/plan", &body).await;
        assert!(!status.is_server_error(), "{pointer} {value}: {status}");
        match refused {
            Some(field) => assert_eq!(
                (answer["code"].as_str(), answer["field"].as_str()),
                (Some("invalid_input"), Some(field)),
                "{pointer} {value}: {}",
                answer["detail"]
            ),
            None => assert_ne!(
                answer["code"], "invalid_input",
                "{pointer} {value}: {}",
                answer["detail"]
            ),
        }
    }
}
