//! Tenants kept apart, tried as three stations with their own tokens would, on every route
//! that names an aircraft or an airspace: ids are per token (both may fly `uav-1`, and no
//! answer tells one whether another's id exists), an airspace nobody declared shared is the
//! token's own by every name, and in the shared one each sees the others only by opaque ids,
//! cannot touch them, and streams only its own aircraft's events.
// Drives the service (its router, binary or stores): needs the `service` feature.
#![cfg(feature = "service")]

mod common;
mod traffic;

use common::EventStream;
use reqwest::{Client, Method, StatusCode};
use serde_json::{Value, json};
use std::sync::Arc;
use std::time::Duration;
use traffic::{CHORD_SLACK_M, Flown, aircraft, least_between};
use uav_planner::service::auth::Tokens;
use uav_planner::service::sessions::MemoryStore;
use uav_planner::service::{AppState, ServiceConfig};

const ALPHA: &str = "secret-alpha";
const BRAVO: &str = "secret-bravo";
const CHARLIE: &str = "secret-charlie";

/// A service with three tokens and the shared airspace `city`.
async fn start() -> String {
    let dir = std::env::temp_dir().join(format!("uav-planner-tenancy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("tokens");
    std::fs::write(
        &file,
        format!("alpha {ALPHA}\nbravo {BRAVO}\ncharlie {CHARLIE}\n"),
    )
    .unwrap();
    let config = ServiceConfig {
        max_planning_ms: 60_000,
        shared_airspaces: vec!["city".to_owned()],
        ..ServiceConfig::default()
    };
    let store = Arc::new(MemoryStore::new(1000, Duration::from_hours(1)));
    let state = AppState::new(store, config).with_tokens(Tokens::load(&file, false).unwrap());
    common::serve_state(state).await
}

/// Calls `path` with `token`; the status and the JSON answer (null when none).
async fn call(
    base: &str,
    method: Method,
    path: &str,
    token: &str,
    body: Option<&Value>,
) -> (StatusCode, Value) {
    let mut request = Client::new()
        .request(method, format!("{base}{path}"))
        .bearer_auth(token);
    if let Some(b) = body {
        request = request.json(b);
    }
    let response = request.send().await.unwrap();
    (
        response.status(),
        response.json().await.unwrap_or(Value::Null),
    )
}

async fn plan(base: &str, token: &str, body: &Value) -> (StatusCode, Value) {
    call(base, Method::POST, "/v1/plan", token, Some(body)).await
}

/// `uav_id`'s session as `token` reads it.
async fn session_of(base: &str, uav_id: &str, token: &str) -> (StatusCode, Value) {
    call(
        base,
        Method::GET,
        &format!("/v1/sessions/{uav_id}"),
        token,
        None,
    )
    .await
}

/// An aircraft flying east (or west) across the middle of the map, flagging conflicts.
fn across(uav_id: &str, airspace: &str, westward: bool) -> Value {
    let (start, goal) = if westward {
        ([55000.0, 30000.0], [5000.0, 30000.0])
    } else {
        ([5000.0, 30000.0], [55000.0, 30000.0])
    };
    let mut body = aircraft(uav_id, airspace, start, goal, 50.0);
    body["deconflict"] = json!(false);
    body
}

/// Every id the conflicts of `answer` name.
fn named(answer: &Value) -> Vec<String> {
    answer["conflicts"]
        .as_array()
        .map(|list| {
            list.iter()
                .map(|c| c["uav_id"].as_str().unwrap().to_owned())
                .collect()
        })
        .unwrap_or_default()
}

/// Two tenants both fly `uav-1`: each reads, lists, replans and deletes its own, and what
/// another tenant's id answers is what an unused id answers.
#[tokio::test]
async fn aircraft_ids_are_per_token() {
    let base = start().await;
    let (status, a) = plan(&base, ALPHA, &across("uav-1", "ops", false)).await;
    assert_eq!(status, StatusCode::OK, "{a}");
    let (status, b) = plan(&base, BRAVO, &across("uav-1", "ops", true)).await;
    assert_eq!(status, StatusCode::OK, "{b}");
    assert_eq!(b["route_version"], 1, "bravo's is a new aircraft: {b}");
    assert!(
        b.get("conflicts").is_none(),
        "alpha's ops is not bravo's: {b}"
    );
    let (_, mine) = call(&base, Method::GET, "/v1/sessions/uav-1", ALPHA, None).await;
    let (_, theirs) = call(&base, Method::GET, "/v1/sessions/uav-1", BRAVO, None).await;
    assert_eq!(mine["uav_id"], "uav-1");
    assert_eq!(theirs["uav_id"], "uav-1");
    assert_eq!(mine["request"]["goal"], json!([55000.0, 30000.0]));
    assert_eq!(theirs["request"]["goal"], json!([5000.0, 30000.0]));
    assert_eq!(mine["airspace"], "ops");
    let (_, listed) = call(&base, Method::GET, "/v1/sessions", BRAVO, None).await;
    let ids: Vec<&Value> = listed
        .as_array()
        .unwrap()
        .iter()
        .map(|s| &s["uav_id"])
        .collect();
    assert_eq!(ids, [&json!("uav-1")], "{listed}");
    let (_, listed) = call(&base, Method::GET, "/v1/sessions", CHARLIE, None).await;
    assert_eq!(listed, json!([]));
    // Charlie asking for alpha's id hears what it hears for an id nobody has.
    for method in [Method::GET, Method::DELETE] {
        let (used, used_body) =
            call(&base, method.clone(), "/v1/sessions/uav-1", CHARLIE, None).await;
        let (unused, unused_body) = call(&base, method, "/v1/sessions/uav-9", CHARLIE, None).await;
        assert_eq!(
            (used, unused),
            (StatusCode::NOT_FOUND, StatusCode::NOT_FOUND)
        );
        assert_eq!(used_body["code"], unused_body["code"]);
        assert_eq!(
            used_body["detail"].as_str().unwrap().replace("uav-1", "X"),
            unused_body["detail"]
                .as_str()
                .unwrap()
                .replace("uav-9", "X")
        );
    }
    for (id, expected) in [
        ("uav-1", StatusCode::NOT_FOUND),
        ("uav-9", StatusCode::NOT_FOUND),
    ] {
        let replan = json!({"uav_id": id, "pose": {"position": [6000.0, 30000.0], "time_s": 20.0}});
        let (status, _) = call(&base, Method::POST, "/v1/replan", CHARLIE, Some(&replan)).await;
        assert_eq!(status, expected, "{id}");
    }
    for export in ["route.geojson", "mission.plan", "map.svg"] {
        let path = format!("/v1/sessions/uav-1/{export}");
        let (status, _) = call(&base, Method::GET, &path, CHARLIE, None).await;
        assert_eq!(status, StatusCode::NOT_FOUND, "{export}");
    }
    // Bravo replans and deletes its own; alpha's is as it was.
    let replan = json!({"uav_id": "uav-1", "pose": {"position": [54000.0, 30000.0], "heading_deg": 270.0, "time_s": 20.0}});
    let (status, answer) = call(&base, Method::POST, "/v1/replan", BRAVO, Some(&replan)).await;
    assert_eq!(status, StatusCode::OK, "{answer}");
    assert_eq!(answer["uav_id"], "uav-1");
    let (status, _) = call(&base, Method::DELETE, "/v1/sessions/uav-1", BRAVO, None).await;
    assert_eq!(status, StatusCode::NO_CONTENT);
    let (status, again) = call(&base, Method::GET, "/v1/sessions/uav-1", ALPHA, None).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(again, mine, "alpha's aircraft is untouched");
}

/// Alpha's airspaces — its default and one it names — are out of bravo's reach by every
/// name, the old token-named default included: bravo reads them empty, plans head-on into
/// them without a conflict on either side, and streams nothing of alpha's.
#[tokio::test]
async fn an_airspace_not_declared_shared_is_the_tokens_own() {
    let base = start().await;
    let mut unnamed = across("a-default", "unused", false);
    unnamed.as_object_mut().unwrap().remove("airspace");
    assert_eq!(plan(&base, ALPHA, &unnamed).await.0, StatusCode::OK);
    assert_eq!(
        plan(&base, ALPHA, &across("a-ops", "ops", false)).await.0,
        StatusCode::OK
    );
    for name in ["default", "ops", "alpha", "alpha:default"] {
        let (status, seen) = call(
            &base,
            Method::GET,
            &format!("/v1/airspaces/{name}"),
            BRAVO,
            None,
        )
        .await;
        assert_eq!(status, StatusCode::OK, "{name}");
        assert_eq!(seen["version"], 0, "{name}: {seen}");
        assert_eq!(seen["aircraft"], json!({}), "{name}: {seen}");
    }
    let (_, own) = call(&base, Method::GET, "/v1/airspaces/ops", ALPHA, None).await;
    assert!(own["aircraft"].get("a-ops").is_some(), "{own}");
    let stream = Client::new()
        .get(format!("{base}/v1/airspaces/ops/events"))
        .bearer_auth(BRAVO)
        .header("last-event-id", "0")
        .send()
        .await
        .unwrap();
    let mut stream = EventStream::new(stream);
    let mut head_on = across("b-ops", "ops", true);
    let (status, answer) = plan(&base, BRAVO, &head_on).await;
    assert_eq!(status, StatusCode::OK, "{answer}");
    assert!(answer.get("conflicts").is_none(), "{answer}");
    head_on.as_object_mut().unwrap().remove("airspace");
    head_on["uav_id"] = json!("b-default");
    head_on["deconflict"] = json!(true);
    let (status, answer) = plan(&base, BRAVO, &head_on).await;
    assert_eq!(status, StatusCode::OK, "{answer}");
    assert!(answer.get("conflicts").is_none(), "{answer}");
    for id in ["a-default", "a-ops"] {
        let (_, session) = session_of(&base, id, ALPHA).await;
        assert!(session.get("conflicts").is_none(), "{session}");
        assert_eq!(session["route_version"], 1);
    }
    let events = stream.within(Duration::from_secs(2)).await;
    let about: Vec<&Value> = events.iter().map(|(_, _, d)| &d["uav_id"]).collect();
    assert_eq!(about, [&json!("b-ops")], "{events:?}");
}

/// In the shared airspace `city`: alpha and bravo fly head-on and both are told of the
/// conflict, each naming the other by an opaque id that says nothing of its tenant or id;
/// the airspace shows each its own aircraft whole and the other's opaquely; bravo can neither
/// read, replan nor delete alpha's aircraft; a deconflicting charlie is kept clear of both;
/// each stream carries only its own tenant's aircraft.
#[tokio::test]
async fn a_shared_airspace_shows_other_tenants_only_as_deconfliction_needs() {
    let base = start().await;
    let subscribe = |token: &'static str| {
        let base = base.clone();
        async move {
            let response = Client::new()
                .get(format!("{base}/v1/airspaces/city/events"))
                .bearer_auth(token)
                .header("last-event-id", "0")
                .send()
                .await
                .unwrap();
            assert_eq!(response.status(), StatusCode::OK);
            EventStream::new(response)
        }
    };
    let (mut alpha_events, mut charlie_events) = (subscribe(ALPHA).await, subscribe(CHARLIE).await);
    assert_eq!(
        plan(&base, ALPHA, &across("a1", "city", false)).await.0,
        StatusCode::OK
    );
    let (status, answer) = plan(&base, BRAVO, &across("b1", "city", true)).await;
    assert_eq!(status, StatusCode::OK, "{answer}");
    let bravo_sees = named(&answer);
    assert_eq!(bravo_sees.len(), 1, "{answer}");
    let opaque_alpha = &bravo_sees[0];
    assert!(opaque_alpha.starts_with("aircraft-"), "{opaque_alpha}");
    assert!(!opaque_alpha.contains("a1") && !opaque_alpha.contains("alpha"));
    let (_, a1) = call(&base, Method::GET, "/v1/sessions/a1", ALPHA, None).await;
    let alpha_sees = named(&a1);
    assert_eq!(alpha_sees.len(), 1, "{a1}");
    assert!(alpha_sees[0].starts_with("aircraft-") && alpha_sees[0] != *opaque_alpha);
    // The airspace as each sees it.
    let (_, seen) = call(&base, Method::GET, "/v1/airspaces/city", BRAVO, None).await;
    let members = seen["aircraft"].as_object().unwrap();
    assert_eq!(members.len(), 2, "{seen}");
    assert_eq!(members["b1"]["route_version"], 1, "{seen}");
    assert_eq!(members[opaque_alpha.as_str()]["route_version"], 0, "{seen}");
    assert_eq!(
        members[opaque_alpha.as_str()]["conflicts"][0]["uav_id"],
        "b1"
    );
    let text = seen.to_string();
    assert!(!text.contains("a1") && !text.contains("alpha"), "{text}");
    let (_, seen) = call(&base, Method::GET, "/v1/airspaces/city", CHARLIE, None).await;
    assert!(
        seen["aircraft"]
            .as_object()
            .unwrap()
            .values()
            .all(|m| m.get("conflicts").is_none()),
        "charlie sees no conflict between others: {seen}"
    );
    assert!(seen["events"].as_array().unwrap().is_empty(), "{seen}");
    // Bravo cannot reach alpha's aircraft, by its id or by the opaque one.
    for id in ["a1", opaque_alpha.as_str()] {
        for method in [Method::GET, Method::DELETE] {
            let path = format!("/v1/sessions/{id}");
            assert_eq!(
                call(&base, method, &path, BRAVO, None).await.0,
                StatusCode::NOT_FOUND
            );
        }
        let replan = json!({"uav_id": id, "pose": {"position": [6000.0, 30000.0], "time_s": 20.0}});
        let (status, _) = call(&base, Method::POST, "/v1/replan", BRAVO, Some(&replan)).await;
        assert_eq!(status, StatusCode::NOT_FOUND, "{id}");
    }
    let (status, _) = call(&base, Method::GET, "/v1/sessions/a1", ALPHA, None).await;
    assert_eq!(status, StatusCode::OK);
    // Charlie crosses both with deconfliction: planned clear of them, or refused naming them
    // opaquely; either way no conflict on anyone.
    let mut crossing = aircraft("c1", "city", [30000.0, 5000.0], [30000.0, 55000.0], 50.0);
    crossing["deconflict"] = json!(true);
    let (status, answer) = plan(&base, CHARLIE, &crossing).await;
    assert_eq!(status, StatusCode::OK, "{answer}");
    assert!(answer.get("conflicts").is_none(), "{answer}");
    // Each stream: its own tenant's aircraft only.
    let alpha_got = alpha_events.within(Duration::from_secs(2)).await;
    let about: Vec<&str> = alpha_got
        .iter()
        .map(|(_, _, d)| d["uav_id"].as_str().unwrap())
        .collect();
    assert_eq!(
        about,
        ["a1", "a1"],
        "a1's route and its conflict: {alpha_got:?}"
    );
    assert!(
        alpha_got[1].2["conflicts"][0]["uav_id"]
            .as_str()
            .unwrap()
            .starts_with("aircraft-")
    );
    let charlie_got = charlie_events.within(Duration::from_secs(1)).await;
    let about: Vec<&str> = charlie_got
        .iter()
        .map(|(_, _, d)| d["uav_id"].as_str().unwrap())
        .collect();
    assert_eq!(about, ["c1"], "{charlie_got:?}");
}

/// An airspace's aircraft filed once for the plans among them (after 16 routes stored there)
/// are filed by the tenant's airspace: alpha flies the same 18 aircraft north across its own
/// `ops` and across the shared `city`; bravo's deconflicted plan east across its own `ops`
/// flies straight through where alpha's fly, and across `city` goes round them, keeping its
/// separation from every one (judged from outside on the stored paths) and naming none.
#[tokio::test]
async fn airspaces_filed_for_many_plans_are_shared_only_where_the_airspace_is() {
    let base = start().await;
    let before = common::base_filings(&base).await;
    for name in ["ops", "city"] {
        for k in 0..18 {
            let x = 8000.0 + 2500.0 * f64::from(k);
            let id = format!("{name}-a{k}");
            let mut body = aircraft(&id, name, [x, 5000.0], [x, 55000.0], 50.0);
            body["deconflict"] = json!(false);
            let (status, answer) = plan(&base, ALPHA, &body).await;
            assert_eq!(status, StatusCode::OK, "{id}: {answer}");
        }
    }
    common::filed(&base, before + 2.0).await;
    let east = |name: &str| {
        let mut body = aircraft("b1", name, [5000.0, 30000.0], [55000.0, 30000.0], 50.0);
        body["deconflict"] = json!(true);
        body
    };
    let (status, own) = plan(&base, BRAVO, &east("ops")).await;
    assert_eq!(status, StatusCode::OK, "{own}");
    assert!(own.get("conflicts").is_none(), "{own}");
    let straight = own["metrics"]["length_m"].as_f64().unwrap();
    assert!((straight - 50_000.0).abs() < 1.0, "{own}");
    let (status, shared) = plan(&base, BRAVO, &east("city")).await;
    assert_eq!(status, StatusCode::OK, "{shared}");
    assert!(shared.get("conflicts").is_none(), "{shared}");
    let length = shared["metrics"]["length_m"].as_f64().unwrap();
    assert!(
        length > straight + 1.0,
        "goes round alpha's aircraft: {shared}"
    );
    let flown = |id: &str, session: &Value| Flown {
        id: id.to_owned(),
        path: session["route"]["path"].as_array().unwrap().clone(),
        departs_s: 0.0,
        separation_m: session["separation"]["separation_m"].as_f64().unwrap(),
        separation_s: session["separation"]["separation_s"].as_f64().unwrap(),
    };
    let (_, session) = call(&base, Method::GET, "/v1/sessions/b1", BRAVO, None).await;
    assert_eq!(session["airspace"], "city", "{session}");
    // The certificate names the nearest of alpha's aircraft only by an opaque id, in the
    // answer and in the stored session alike.
    for route in [&shared["route"], &session["route"]] {
        let near = route["certificate"]["clearances"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["class"] == "aircraft")
            .cloned()
            .unwrap_or_else(|| panic!("{route}"));
        let id = near["object_id"].as_str().unwrap();
        assert!(!id.contains("city-a") && !id.contains("alpha"), "{near}");
        assert!(
            near["min_clearance_m"].as_f64().unwrap() >= -CHORD_SLACK_M,
            "{near}"
        );
    }
    let mine = flown("b1", &session);
    for k in 0..18 {
        let id = format!("city-a{k}");
        let (status, session) = session_of(&base, &id, ALPHA).await;
        assert_eq!(status, StatusCode::OK, "{session}");
        assert!(session.get("conflicts").is_none(), "{session}");
        let theirs = flown(&id, &session);
        let (distance, buffer) = (
            mine.separation_m.max(theirs.separation_m),
            mine.separation_s.max(theirs.separation_s),
        );
        let (least, at) = least_between(&mine, &theirs, buffer, 0.2);
        assert!(
            least >= distance - CHORD_SLACK_M,
            "b1 comes {least:.1} m from {id} at {at:.1} s (separation {distance} m)"
        );
    }
}
