//! A fleet in one airspace, judged from outside: aircraft crossing head-on, at right angles
//! and overtaking are planned with deconfliction and their flown paths, sampled at their
//! times, keep the separation (this file's own sampler, not the service's test); conflicts
//! are flagged when not avoided, refused with 409 naming the right aircraft when they cannot
//! be, and replanned away from; fifty racing plans on two replicas sharing Redis never store two conflicting routes;
//! two event-stream subscribers see the same changes in the same order.
// Drives the service (its router, binary or stores): needs the `service` feature.
#![cfg(feature = "service")]

mod common;
mod traffic;

use common::{
    EventStream, Servers, delete, get, post, read_events, serve_memory, start_server, test_redis,
};
use reqwest::StatusCode;
use serde_json::{Value, json};
use traffic::{Flown, GEO_CENTRE, aircraft, judge, least_between};

/// Separation distance and buffer the tests plan with (the service's defaults).
const SEPARATION_M: f64 = 1000.0;
const SEPARATION_S: f64 = 30.0;

/// The service's configuration with room for debug builds: plans among other aircraft search
/// in space-time, tens of times slower unoptimised than the default 2 s deadline allows.
fn patient() -> uav_planner::service::ServiceConfig {
    uav_planner::service::ServiceConfig {
        max_planning_ms: 60_000,
        ..uav_planner::service::ServiceConfig::default()
    }
}

/// The least distance between two paths flown from the same t = 0, within the tests' buffer
/// (the judge's sampler every 0.2 s: 10 m at 50 m/s, so the true least distance is at most a
/// few metres less).
fn least_separation(a: &[Value], b: &[Value]) -> f64 {
    let flown = |path: &[Value]| Flown {
        id: String::new(),
        path: path.to_vec(),
        departs_s: 0.0,
        separation_m: SEPARATION_M,
        separation_s: SEPARATION_S,
    };
    least_between(&flown(a), &flown(b), SEPARATION_S, 0.2).0
}

fn path_of(answer: &Value) -> Vec<Value> {
    answer["route"]["path"].as_array().unwrap().clone()
}

/// Three encounters and all three at once: planned one after another with deconfliction,
/// every pair keeps the separation; planned without, the last one is flagged.
#[tokio::test]
async fn aircraft_crossing_head_on_at_right_angles_and_overtaking_keep_their_separation() {
    let base = serve_memory(1000, patient()).await;
    let east = ("east", [5000.0, 30000.0], [55000.0, 30000.0], 50.0);
    let west = ("west", [55000.0, 30000.0], [5000.0, 30000.0], 50.0);
    let north = ("north", [30000.0, 5000.0], [30000.0, 55000.0], 50.0);
    let fast = ("fast", [1000.0, 30000.0], [59000.0, 30000.0], 80.0);
    let slow = ("slow", [9000.0, 30000.0], [51000.0, 30000.0], 40.0);
    let cases = [
        ("head-on", vec![east, west]),
        ("crossing", vec![east, north]),
        ("overtaking", vec![slow, fast]),
        ("all", vec![east, west, north]),
    ];
    for (case, fleet) in cases {
        let mut paths = Vec::new();
        for (id, start, goal, speed) in &fleet {
            let body = aircraft(id, case, *start, *goal, *speed);
            let (status, answer) = post(&base, "/v1/plan", &body).await;
            assert_eq!(status, StatusCode::OK, "{case} {id}: {answer}");
            assert!(answer.get("conflicts").is_none(), "{case} {id}: {answer}");
            paths.push((id, path_of(&answer)));
            // The same aircraft without deconfliction, in an airspace of its own fleet flown
            // straight: flagged, so the encounter is real.
            let mut raw = body.clone();
            raw["uav_id"] = json!(format!("{id}-raw"));
            raw["airspace"] = json!(format!("{case}-raw"));
            raw["deconflict"] = json!(false);
            let (status, flagged) = post(&base, "/v1/plan", &raw).await;
            assert_eq!(status, StatusCode::OK, "{flagged}");
            if paths.len() > 1 {
                let named: Vec<&str> = flagged["conflicts"]
                    .as_array()
                    .unwrap_or_else(|| panic!("{case} {id} flies into the others: {flagged}"))
                    .iter()
                    .map(|c| c["uav_id"].as_str().unwrap())
                    .collect();
                assert!(
                    !named.is_empty() && !named.contains(&format!("{id}-raw").as_str()),
                    "{named:?}"
                );
            }
        }
        for (i, (a, pa)) in paths.iter().enumerate() {
            for (b, pb) in &paths[i + 1..] {
                let least = least_separation(pa, pb);
                assert!(
                    least >= SEPARATION_M - 10.0,
                    "{case}: {a} and {b} come within {least:.1} m"
                );
            }
        }
        // The flagged airspace holds the conflicts on both sides.
        let (_, raw) = get(&base, &format!("/v1/airspaces/{case}-raw")).await;
        let flagged: Vec<&String> = raw["aircraft"]
            .as_object()
            .unwrap()
            .iter()
            .filter(|(_, m)| m.get("conflicts").is_some())
            .map(|(id, _)| id)
            .collect();
        assert!(flagged.len() >= 2, "{raw}");
    }
}

/// An aircraft departing where and when a higher-priority one does cannot avoid it: 409
/// `conflict` naming that one only; with the higher priority it keeps its route, stored, and
/// both sessions show the conflict.
#[tokio::test]
async fn an_unavoidable_aircraft_is_a_409_naming_it_and_priority_decides_who_keeps_the_route() {
    let base = serve_memory(1000, patient()).await;
    let mut first = aircraft(
        "first",
        "field",
        [5000.0, 30000.0],
        [55000.0, 30000.0],
        50.0,
    );
    first["priority"] = json!(5);
    let (status, answer) = post(&base, "/v1/plan", &first).await;
    assert_eq!(status, StatusCode::OK, "{answer}");
    let far = aircraft("far", "field", [5000.0, 50000.0], [55000.0, 50000.0], 50.0);
    assert_eq!(post(&base, "/v1/plan", &far).await.0, StatusCode::OK);
    // Same runway, same time, towards the north-east.
    let second = aircraft(
        "second",
        "field",
        [5000.0, 30000.0],
        [40000.0, 45000.0],
        50.0,
    );
    let (status, problem) = post(&base, "/v1/plan", &second).await;
    assert_eq!(status, StatusCode::CONFLICT, "{problem}");
    assert_eq!(problem["code"], "conflict");
    let conflicts = problem["conflicts"].as_array().unwrap();
    assert_eq!(conflicts.len(), 1, "{problem}");
    assert_eq!(conflicts[0]["uav_id"], "first");
    assert!(conflicts[0]["time_s"].as_f64().unwrap() < 60.0, "{problem}");
    let (status, _) = get(&base, "/v1/sessions/second").await;
    assert_eq!(
        status,
        StatusCode::NOT_FOUND,
        "a refused plan is not stored"
    );
    // With the higher priority the second keeps its route; the first is told.
    let mut boss = second.clone();
    boss["priority"] = json!(9);
    let (status, answer) = post(&base, "/v1/plan", &boss).await;
    assert_eq!(status, StatusCode::OK, "{answer}");
    assert_eq!(answer["conflicts"][0]["uav_id"], "first", "{answer}");
    let (_, session) = get(&base, "/v1/sessions/first").await;
    assert_eq!(session["conflicts"][0]["uav_id"], "second", "{session}");
    let (_, session) = get(&base, "/v1/sessions/far").await;
    assert!(session.get("conflicts").is_none(), "{session}");
    // Deleting the second clears the first's conflict.
    assert_eq!(
        delete(&base, "/v1/sessions/second").await,
        StatusCode::NO_CONTENT
    );
    let (_, session) = get(&base, "/v1/sessions/first").await;
    assert!(session.get("conflicts").is_none(), "{session}");
}

/// An aircraft flagged in conflict replans with deconfliction from where it is: the rest of
/// its route keeps the separation, and neither session shows the conflict any more.
#[tokio::test]
async fn a_flagged_aircraft_replans_clear_of_the_other() {
    let base = serve_memory(1000, patient()).await;
    let mut east = aircraft(
        "east",
        "replan",
        [5000.0, 30000.0],
        [55000.0, 30000.0],
        50.0,
    );
    east["deconflict"] = json!(false);
    let (_, first) = post(&base, "/v1/plan", &east).await;
    let mut north = aircraft(
        "north",
        "replan",
        [30000.0, 5000.0],
        [30000.0, 55000.0],
        50.0,
    );
    north["deconflict"] = json!(false);
    let (status, flagged) = post(&base, "/v1/plan", &north).await;
    assert_eq!(status, StatusCode::OK, "{flagged}");
    assert_eq!(flagged["conflicts"][0]["uav_id"], "east", "{flagged}");
    let (_, session) = get(&base, "/v1/sessions/east").await;
    assert_eq!(session["conflicts"][0]["uav_id"], "north", "{session}");
    let replan = json!({
        "uav_id": "north", "deconflict": true,
        "pose": {"position": [30000.0, 6000.0], "heading_deg": 0.0, "time_s": 20.0},
    });
    let (status, answer) = post(&base, "/v1/replan", &replan).await;
    assert_eq!(status, StatusCode::OK, "{answer}");
    assert!(answer.get("conflicts").is_none(), "{answer}");
    assert_eq!(answer["route_version"], 2, "{answer}");
    let least = least_separation(&path_of(&answer), &path_of(&first));
    assert!(least >= SEPARATION_M - 10.0, "{least}");
    for id in ["east", "north"] {
        let (_, session) = get(&base, &format!("/v1/sessions/{id}")).await;
        assert!(session.get("conflicts").is_none(), "{session}");
    }
}

/// Two `wgs84` aircraft head-on, 40 km apart east and west of [`GEO_CENTRE`] (their common
/// origin: the paths are straight on its tangent plane, where the sampler measures them),
/// deconflicted; a local-frame aircraft in the same airspace is no one's
/// conflict (a local frame has no place on the Earth).
#[tokio::test]
async fn geographic_aircraft_are_separated_and_local_ones_left_apart() {
    let base = serve_memory(1000, patient()).await;
    let (lon, lat) = GEO_CENTRE;
    let geo = |id: &str, from: f64, to: f64| {
        let mut body = aircraft(id, "alps", [lon + from, lat], [lon + to, lat], 50.0);
        body["frame"] = json!("wgs84");
        body["origin"] = json!([lon, lat]);
        body["bounds"] = json!({"min": [lon - 0.4, lat - 0.2], "max": [lon + 0.4, lat + 0.2]});
        body.as_object_mut().unwrap().remove("start_heading_deg");
        body
    };
    let local = aircraft("local", "alps", [5000.0, 30000.0], [55000.0, 30000.0], 50.0);
    assert_eq!(post(&base, "/v1/plan", &local).await.0, StatusCode::OK);
    let (status, east) = post(&base, "/v1/plan", &geo("east", -0.27, 0.27)).await;
    assert_eq!(status, StatusCode::OK, "{east}");
    let mut flagged = geo("west-raw", 0.27, -0.27);
    flagged["deconflict"] = json!(false);
    let (_, raw) = post(&base, "/v1/plan", &flagged).await;
    assert_eq!(raw["conflicts"][0]["uav_id"], "east", "{raw}");
    let named: Vec<&Value> = raw["conflicts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| &c["uav_id"])
        .collect();
    assert!(!named.contains(&&json!("local")), "{raw}");
    assert_eq!(
        delete(&base, "/v1/sessions/west-raw").await,
        StatusCode::NO_CONTENT
    );
    let (status, west) = post(&base, "/v1/plan", &geo("west", 0.27, -0.27)).await;
    assert_eq!(status, StatusCode::OK, "{west}");
    assert!(west.get("conflicts").is_none(), "{west}");
    let least = least_separation(&path_of(&west), &path_of(&east));
    assert!(least >= SEPARATION_M - 10.0, "{least}");
}

/// Fifty plans in one airspace at once, split across two replicas on one Redis: ten
/// identical aircraft in each of five lanes. However the races go, at most one aircraft per
/// lane is stored, the others are refused (409), and no two stored routes break separation.
#[tokio::test]
async fn fifty_racing_plans_on_two_replicas_never_store_two_conflicting_routes() {
    let Some(url) = test_redis(2) else { return };
    {
        let client = redis::Client::open(url.as_str()).unwrap();
        let mut c = client.get_connection().unwrap();
        redis::cmd("FLUSHDB").query::<()>(&mut c).unwrap();
    }
    let store = ["--store".as_ref(), url.as_ref()];
    let (a, base_a) = start_server(&store);
    let (b, base_b) = start_server(&store);
    let _servers = Servers(vec![a, b]);
    let lanes = [10000.0, 20000.0, 30000.0, 40000.0, 50000.0];
    let racers: Vec<_> = (0..50)
        .map(|k| {
            let base = if k % 2 == 0 { &base_a } else { &base_b }.clone();
            let y = lanes[k % lanes.len()];
            let body = aircraft(
                &format!("racer-{k}"),
                "crowd",
                [5000.0, y],
                [55000.0, y],
                50.0,
            );
            tokio::spawn(async move { (k, post(&base, "/v1/plan", &body).await) })
        })
        .collect();
    let mut stored_per_lane = [0; 5];
    let mut lost = [0; 5];
    for racer in racers {
        let (k, (status, answer)) = racer.await.unwrap();
        match status {
            StatusCode::OK => stored_per_lane[k % 5] += 1,
            StatusCode::CONFLICT => {
                assert!(
                    answer["code"] == "conflict" || answer["code"] == "version_conflict",
                    "{answer}"
                );
                if answer["code"] == "version_conflict" {
                    lost[k % 5] += 1;
                }
            }
            other => panic!("{other}: {answer}"),
        }
    }
    for lane in 0..5 {
        assert!(
            stored_per_lane[lane] <= 1,
            "lane {lane}: {stored_per_lane:?}"
        );
        assert!(
            stored_per_lane[lane] == 1 || lost[lane] == 10,
            "lane {lane} stored nothing though not all its racers lost a race: {lost:?}"
        );
    }
    let (_, airspace) = get(&base_a, "/v1/airspaces/crowd").await;
    let ids: Vec<String> = airspace["aircraft"]
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    assert_eq!(
        ids.len(),
        stored_per_lane.iter().sum::<usize>(),
        "{airspace}"
    );
    let mut paths = Vec::new();
    for id in &ids {
        let (status, session) = get(&base_b, &format!("/v1/sessions/{id}")).await;
        assert_eq!(status, StatusCode::OK);
        assert!(session.get("conflicts").is_none(), "{session}");
        paths.push(session["route"]["path"].as_array().unwrap().clone());
    }
    for i in 0..paths.len() {
        for j in i + 1..paths.len() {
            let least = least_separation(&paths[i], &paths[j]);
            assert!(
                least >= SEPARATION_M - 10.0,
                "{} and {}: {least}",
                ids[i],
                ids[j]
            );
        }
    }
}

/// Separations out of range are refused naming the member: negative, or beyond what a
/// minimum between aircraft can mean (a buffer of days would compare every piece of two
/// tracks with every other).
#[tokio::test]
async fn separations_out_of_range_are_refused_naming_the_member() {
    let base = serve_memory(1000, patient()).await;
    for (member, value) in [
        ("separation_m", -1.0),
        ("separation_m", 100_001.0),
        ("separation_s", -0.5),
        ("separation_s", 86_400.0),
    ] {
        let mut body = aircraft("x", "ranges", [5000.0, 30000.0], [55000.0, 30000.0], 50.0);
        body[member] = json!(value);
        let (status, problem) = post(&base, "/v1/plan", &body).await;
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{member} {value}");
        assert_eq!(problem["code"], "invalid_input", "{problem}");
        assert_eq!(problem["field"], member, "{problem}");
    }
    let mut widest = aircraft("x", "ranges", [5000.0, 30000.0], [55000.0, 30000.0], 50.0);
    widest["separation_m"] = json!(100_000.0);
    widest["separation_s"] = json!(3600.0);
    assert_eq!(post(&base, "/v1/plan", &widest).await.0, StatusCode::OK);
}

/// An aircraft planned again into another airspace leaves the first at once, in the same
/// write: gone from it with its conflicts, and its stations told (`route`, version null).
#[tokio::test]
async fn an_aircraft_planned_into_another_airspace_leaves_the_first() {
    let base = serve_memory(1000, patient()).await;
    let west = aircraft("x", "one", [5000.0, 30000.0], [55000.0, 30000.0], 50.0);
    assert_eq!(post(&base, "/v1/plan", &west).await.0, StatusCode::OK);
    let mut east = aircraft("m", "one", [55000.0, 30000.0], [5000.0, 30000.0], 50.0);
    east["deconflict"] = json!(false);
    let (status, flagged) = post(&base, "/v1/plan", &east).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(flagged["conflicts"][0]["uav_id"], "x", "{flagged}");
    let (_, x) = get(&base, "/v1/sessions/x").await;
    assert_eq!(x["conflicts"][0]["uav_id"], "m", "{x}");
    let stream = reqwest::Client::new()
        .get(format!("{base}/v1/airspaces/one/events"))
        .send()
        .await
        .unwrap();
    east["airspace"] = json!("two");
    let (status, moved) = post(&base, "/v1/plan", &east).await;
    assert_eq!(status, StatusCode::OK, "{moved}");
    assert!(moved.get("conflicts").is_none(), "{moved}");
    let (_, one) = get(&base, "/v1/airspaces/one").await;
    let members: Vec<&String> = one["aircraft"].as_object().unwrap().keys().collect();
    assert_eq!(members, ["x"], "{one}");
    assert!(one["aircraft"]["x"].get("conflicts").is_none(), "{one}");
    let (_, x) = get(&base, "/v1/sessions/x").await;
    assert!(x.get("conflicts").is_none(), "{x}");
    let (_, two) = get(&base, "/v1/airspaces/two").await;
    assert_eq!(two["aircraft"]["m"]["route_version"], 2, "{two}");
    let left = read_events(stream, 1).await;
    assert_eq!(
        left[0].2,
        json!({"uav_id": "m", "route_version": null}),
        "{left:?}"
    );
}

/// Two stations subscribe to an airspace, then three aircraft are planned (two of them in
/// conflict, flagged) and one deleted: both get the same events, in order, each with its own
/// id; a station resuming after any of them gets exactly the ones after it.
#[tokio::test]
async fn two_subscribers_get_the_same_events_in_order() {
    let base = serve_memory(1000, patient()).await;
    let subscribe = || async {
        let response = reqwest::Client::new()
            .get(format!("{base}/v1/airspaces/live/events"))
            .send()
            .await
            .unwrap();
        assert_eq!(response.status(), StatusCode::OK);
        assert!(
            response.headers()["content-type"]
                .to_str()
                .unwrap()
                .starts_with("text/event-stream")
        );
        response
    };
    let (one, two) = (subscribe().await, subscribe().await);
    let mut head_on = aircraft("a", "live", [5000.0, 30000.0], [55000.0, 30000.0], 50.0);
    head_on["deconflict"] = json!(false);
    assert_eq!(post(&base, "/v1/plan", &head_on).await.0, StatusCode::OK);
    let mut other = aircraft("b", "live", [55000.0, 30000.0], [5000.0, 30000.0], 50.0);
    other["deconflict"] = json!(false);
    assert_eq!(post(&base, "/v1/plan", &other).await.0, StatusCode::OK);
    let apart = aircraft("c", "live", [5000.0, 55000.0], [55000.0, 55000.0], 50.0);
    assert_eq!(post(&base, "/v1/plan", &apart).await.0, StatusCode::OK);
    assert_eq!(
        delete(&base, "/v1/sessions/c").await,
        StatusCode::NO_CONTENT
    );
    // a's route, b's route and the conflicts of a and b, c's route, c's removal.
    let (first, second) = tokio::join!(read_events(one, 6), read_events(two, 6));
    assert_eq!(first, second);
    let names: Vec<&str> = first.iter().map(|(e, _, _)| e.as_str()).collect();
    assert_eq!(
        names,
        ["route", "route", "conflict", "conflict", "route", "route"]
    );
    // Every event its own id, each one more than the one before.
    assert!(first.windows(2).all(|w| w[1].1 == w[0].1 + 1), "{first:?}");
    assert_eq!(first[0].2, json!({"uav_id": "a", "route_version": 1}));
    assert_eq!(first[5].2, json!({"uav_id": "c", "route_version": null}));
    let conflicted: Vec<&Value> = first[2..4].iter().map(|(_, _, d)| &d["uav_id"]).collect();
    assert_eq!(conflicted, [&json!("a"), &json!("b")]);
    // A station reconnecting after the first event gets the five after it, the same.
    let resumed = reqwest::Client::new()
        .get(format!("{base}/v1/airspaces/live/events"))
        .header("last-event-id", first[0].1.to_string())
        .send()
        .await
        .unwrap();
    assert_eq!(read_events(resumed, 5).await, first[1..]);
    // From the middle of one write's events (b's route and both conflicts): the rest, once.
    for k in 1..5 {
        let resumed = reqwest::Client::new()
            .get(format!("{base}/v1/airspaces/live/events"))
            .header("last-event-id", first[k].1.to_string())
            .send()
            .await
            .unwrap();
        assert_eq!(
            read_events(resumed, 5 - k).await,
            first[k + 1..],
            "after {k}"
        );
    }
    // An id that is no event id is refused, and the airspace is as it was.
    for garbage in ["x", "-1", "1.5", "18446744073709551616", " "] {
        let refused = reqwest::Client::new()
            .get(format!("{base}/v1/airspaces/live/events"))
            .header("last-event-id", garbage)
            .send()
            .await
            .unwrap();
        assert_eq!(refused.status(), StatusCode::BAD_REQUEST, "{garbage:?}");
        let problem: Value = refused.json().await.unwrap();
        assert_eq!(problem["code"], "invalid_header", "{garbage:?}");
    }
    // An airspace with no aircraft streams nothing (but answers).
    let quiet = reqwest::Client::new()
        .get(format!("{base}/v1/airspaces/empty/events"))
        .send()
        .await
        .unwrap();
    assert_eq!(quiet.status(), StatusCode::OK);
}

/// A station that comes back after more changes than the airspace keeps events for is told
/// to read the airspace afresh (`resync`, with its version), then streamed what follows; so
/// is one whose last id the airspace never reached (it was streamed by a store since emptied).
#[tokio::test]
async fn a_station_too_far_behind_is_told_to_resync() {
    let base = serve_memory(1000, patient()).await;
    let short = aircraft("a", "busy", [5000.0, 30000.0], [9000.0, 30000.0], 50.0);
    // One route event per plan: more plans than the airspace keeps events.
    let plans = u64::try_from(uav_planner::service::airspace::MAX_EVENTS).unwrap() + 4;
    for _ in 0..plans {
        assert_eq!(post(&base, "/v1/plan", &short).await.0, StatusCode::OK);
    }
    let resume = |last: u64| {
        reqwest::Client::new()
            .get(format!("{base}/v1/airspaces/busy/events"))
            .header("last-event-id", last.to_string())
            .send()
    };
    let mut streams = Vec::new();
    for last in [1, plans + 100] {
        let mut stream = EventStream::new(resume(last).await.unwrap());
        let told = stream.take(1).await;
        assert_eq!(
            told,
            [("resync".to_owned(), plans, json!({"version": plans}))]
        );
        streams.push(stream);
    }
    assert_eq!(post(&base, "/v1/plan", &short).await.0, StatusCode::OK);
    let next = json!({"uav_id": "a", "route_version": plans + 1});
    for mut stream in streams {
        let events = stream.take(1).await;
        assert_eq!(events, [("route".to_owned(), plans + 1, next.clone())]);
    }
    // A station that kept up resumes without one.
    let caught_up = read_events(resume(plans).await.unwrap(), 1).await;
    assert_eq!(caught_up[0], ("route".to_owned(), plans + 1, next));
}

/// A small deterministic generator for the random fleets (no dependency, same fleets on every
/// run).
struct Lcg(u64);

impl Lcg {
    /// A number in `[0, 1)`.
    fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        #[allow(clippy::cast_precision_loss)]
        let high = (self.0 >> 11) as f64;
        high / 9_007_199_254_740_992.0
    }

    fn between(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    fn pick<T: Copy>(&mut self, options: &[T]) -> T {
        #[allow(
            clippy::cast_possible_truncation,
            clippy::cast_sign_loss,
            clippy::cast_precision_loss
        )]
        let i = (self.unit() * options.len() as f64) as usize;
        options[i.min(options.len() - 1)]
    }
}

/// The random fleets' shared clock: t = 0 is 10:00 on this date; an aircraft departs
/// `offset` seconds later.
fn departure_time(offset: u32) -> String {
    format!("2026-12-23T10:{:02}:{:02}Z", offset / 60, offset % 60)
}

/// Seconds after 10:00 of an RFC 3339 time on the random fleets' day, in UTC (a
/// [`departure_time`], or a conflict's `time`, fractions included).
fn clock_of(time: &str) -> f64 {
    assert!(
        time.starts_with("2026-12-23T") && time.ends_with('Z'),
        "{time}"
    );
    let hours: f64 = time[11..13].parse().unwrap();
    let minutes: f64 = time[14..16].parse().unwrap();
    let seconds: f64 = time[17..time.len() - 1].parse().unwrap();
    (hours - 10.0) * 3600.0 + minutes * 60.0 + seconds
}

/// An aircraft crossing the middle of the map in some direction, at some speed, departing
/// at some time (or, one in five, at the airspace's epoch), with its own separation and
/// priority.
fn random_aircraft(rng: &mut Lcg, uav_id: &str, airspace: &str, deconflict: bool) -> Value {
    let centre = [
        rng.between(25_000.0, 35_000.0),
        rng.between(25_000.0, 35_000.0),
    ];
    let (from, to) = (
        rng.between(0.0, std::f64::consts::TAU),
        rng.between(-0.4, 0.4),
    );
    let (out, back) = (
        rng.between(14_000.0, 22_000.0),
        rng.between(14_000.0, 22_000.0),
    );
    let start = [centre[0] + out * from.cos(), centre[1] + out * from.sin()];
    let away = from + std::f64::consts::PI + to;
    let goal = [centre[0] + back * away.cos(), centre[1] + back * away.sin()];
    let mut body = aircraft(uav_id, airspace, start, goal, rng.between(30.0, 70.0));
    body["deconflict"] = json!(deconflict);
    body["separation_m"] = json!(rng.pick(&[500.0, 1000.0, 1500.0]));
    body["separation_s"] = json!(rng.pick(&[0.0, 10.0, 30.0]));
    body["priority"] = json!(rng.pick(&[0, 1, 2]));
    if rng.unit() < 0.8 {
        body["departure_time"] = json!(departure_time(rng.pick(&[0, 45, 120, 200, 330, 400])));
    }
    body
}

/// The aircraft `ids` of `airspace` as stored: each flown path on the shared clock and the
/// conflicts its session reports.
async fn stored_fleet(
    base: &str,
    airspace: &str,
    ids: &[String],
) -> (Vec<Flown>, Vec<(String, Vec<Value>)>) {
    let (_, record) = get(base, &format!("/v1/airspaces/{airspace}")).await;
    let epoch = record["epoch"].as_str().map_or(0.0, clock_of);
    let (mut fleet, mut reported) = (Vec::new(), Vec::new());
    for id in ids {
        let (status, session) = get(base, &format!("/v1/sessions/{id}")).await;
        assert_eq!(status, StatusCode::OK, "{session}");
        fleet.push(Flown {
            id: id.clone(),
            path: path_of(&session),
            departs_s: session["request"]["departure_time"]
                .as_str()
                .map_or(epoch, clock_of),
            separation_m: session["separation"]["separation_m"].as_f64().unwrap(),
            separation_s: session["separation"]["separation_s"].as_f64().unwrap(),
        });
        let conflicts = session["conflicts"].as_array().cloned().unwrap_or_default();
        // A conflict's date (given once the airspace had one when it was found) is its time
        // on this aircraft's clock, from its departure.
        let departs = fleet.last().map_or(0.0, |f: &Flown| f.departs_s);
        for c in &conflicts {
            if let Some(time) = c["time"].as_str() {
                let expected = departs + c["time_s"].as_f64().unwrap();
                assert!((clock_of(time) - expected).abs() < 1e-3, "{id}: {c}");
            }
        }
        reported.push((id.clone(), conflicts));
    }
    (fleet, reported)
}

/// Random fleets of 2 to 50 aircraft crossing the middle of one map from every direction, at
/// different speeds, departure times, separations and priorities, with and without
/// deconfliction, some replanning from the middle of their routes: judged from outside by
/// the space-time judge (`tests/traffic`), every conflict the sessions report is real (the
/// aircraft is where and when it says, the other within the separation of it within the
/// buffer) and named on both sessions, and every pair that really breaks separation is.
#[tokio::test]
async fn every_reported_conflict_is_real_and_every_real_one_is_on_both_sessions() {
    let base = serve_memory(10_000, patient()).await;
    let mut rng = Lcg(0x00c0_ffee);
    let fleets = [
        (2, true),
        (3, false),
        (5, true),
        (8, false),
        (12, true),
        (20, false),
        (20, true),
        (50, false),
    ];
    let mut failures = Vec::new();
    for (n, (size, deconflict)) in fleets.into_iter().enumerate() {
        let airspace = format!("random-{n}");
        let mut ids = Vec::new();
        for k in 0..size {
            let id = format!("r{n}-{k}");
            let body = random_aircraft(&mut rng, &id, &airspace, deconflict);
            let (status, answer) = post(&base, "/v1/plan", &body).await;
            match status {
                StatusCode::OK => ids.push(id),
                StatusCode::CONFLICT if deconflict => {}
                _ => panic!("{airspace} {id}: {status} {answer}"),
            }
        }
        // A quarter of them report from the middle of their routes and are replanned there.
        for id in ids.iter().step_by(4) {
            let (_, session) = get(&base, &format!("/v1/sessions/{id}")).await;
            let path = path_of(&session);
            let (t0, t1) = traffic::span(&path);
            let t = t0 + (t1 - t0) * rng.between(0.2, 0.6);
            let (here, ahead) = (
                traffic::position_at(&path, t).unwrap(),
                traffic::position_at(&path, t + 1.0).unwrap(),
            );
            let heading = (ahead.0 - here.0).atan2(ahead.1 - here.1).to_degrees();
            let replan = json!({
                "uav_id": id,
                "pose": {"position": [here.0, here.1], "heading_deg": heading.rem_euclid(360.0), "time_s": t},
            });
            let (status, answer) = post(&base, "/v1/replan", &replan).await;
            assert!(
                status == StatusCode::OK || (deconflict && status == StatusCode::CONFLICT),
                "{airspace} {id}: {status} {answer}"
            );
        }
        let (fleet, reported) = stored_fleet(&base, &airspace, &ids).await;
        failures.extend(
            judge(&fleet, &reported)
                .into_iter()
                .map(|f| format!("{airspace}: {f}")),
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The separation volume decides a start, not the zones the search uses for it: a start
/// outside another aircraft's volume at departure (3162 m from it under 3000 m, though within
/// 3000 m of where it flies a few seconds later), flying beside it and bound across its track,
/// where the shortest way would cut in ahead of it, is planned round it and keeps the
/// separation; one inside (2693 m) is
/// 409 `conflict` naming it, never a no-fly zone.
#[tokio::test]
async fn a_start_is_refused_only_inside_another_aircrafts_separation_volume() {
    let base = serve_memory(1000, patient()).await;
    let separated = |mut body: Value| {
        body["separation_m"] = json!(3000.0);
        body["separation_s"] = json!(0.0);
        body
    };
    let mut other = separated(aircraft(
        "other",
        "volume",
        [20000.0, 30000.0],
        [55000.0, 30000.0],
        50.0,
    ));
    other["deconflict"] = json!(false);
    let (status, first) = post(&base, "/v1/plan", &other).await;
    assert_eq!(status, StatusCode::OK, "{first}");
    let mut outside = separated(aircraft(
        "outside",
        "volume",
        [21000.0, 33000.0],
        [21000.0, 5000.0],
        50.0,
    ));
    // Flying beside it at first: the shortest turn south would cut in ahead of it.
    outside["start_heading_deg"] = json!(90.0);
    let (status, answer) = post(&base, "/v1/plan", &outside).await;
    assert_eq!(status, StatusCode::OK, "{answer}");
    assert!(answer.get("conflicts").is_none(), "{answer}");
    let flown = |id: &str, path: Vec<Value>| Flown {
        id: id.to_owned(),
        path,
        departs_s: 0.0,
        separation_m: 3000.0,
        separation_s: 0.0,
    };
    let (least, _) = least_between(
        &flown("outside", path_of(&answer)),
        &flown("other", path_of(&first)),
        0.0,
        0.1,
    );
    assert!(least >= 3000.0 - traffic::CHORD_SLACK_M, "{least}");
    // Its certificate names the aircraft it kept from, as near as the samples found it (the
    // certificate's chords and the filed track's tolerance err on the near side).
    let near = answer["route"]["certificate"]["clearances"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["class"] == "aircraft")
        .cloned()
        .unwrap_or_else(|| panic!("{answer}"));
    let certified = near["min_clearance_m"].as_f64().unwrap();
    assert!(
        certified <= least - 3000.0 + 0.5 && certified >= least - 3000.0 - traffic::CHORD_SLACK_M,
        "certified {certified}, sampled {}",
        least - 3000.0
    );
    assert!(near["object_id"].is_string(), "{near}");
    assert_eq!(answer["route"]["certificate"]["safe"], true);
    let inside = separated(aircraft(
        "inside",
        "volume",
        [21000.0, 32500.0],
        [21000.0, 58000.0],
        50.0,
    ));
    let (status, problem) = post(&base, "/v1/plan", &inside).await;
    assert_eq!(status, StatusCode::CONFLICT, "{problem}");
    assert_eq!(problem["code"], "conflict", "{problem}");
    assert_eq!(problem["conflicts"][0]["uav_id"], "other", "{problem}");
}

/// Open event streams are capped below the connection cap: past it a new stream is 503
/// `overloaded` with `Retry-After`, while health checks and plans are answered; a stream
/// that ends gives its place back, and once all have ended no watcher is left.
#[tokio::test]
async fn streams_are_capped_and_give_their_place_back() {
    use std::sync::Arc;
    use uav_planner::service::AppState;
    use uav_planner::service::sessions::MemoryStore;
    let config = uav_planner::service::ServiceConfig {
        max_event_streams: 3,
        ..patient()
    };
    let store = Arc::new(MemoryStore::new(1000, std::time::Duration::from_hours(1)));
    let state = AppState::new(store, config);
    let base = common::serve_state(state.clone()).await;
    let subscribe = || {
        reqwest::Client::new()
            .get(format!("{base}/v1/airspaces/capped/events"))
            .send()
    };
    let mut open = Vec::new();
    for _ in 0..3 {
        let response = subscribe().await.unwrap();
        assert_eq!(response.status(), StatusCode::OK);
        open.push(response);
    }
    let refused = subscribe().await.unwrap();
    assert_eq!(refused.status(), StatusCode::SERVICE_UNAVAILABLE);
    assert_eq!(refused.headers()["retry-after"], "1");
    let problem: Value = refused.json().await.unwrap();
    assert_eq!(problem["code"], "overloaded");
    assert_eq!(get(&base, "/healthz").await.0, StatusCode::OK);
    let body = aircraft("p", "capped", [5000.0, 30000.0], [15000.0, 30000.0], 50.0);
    assert_eq!(post(&base, "/v1/plan", &body).await.0, StatusCode::OK);
    // One station leaves; the next write finds its connection closed and frees its place.
    drop(open.pop());
    let mut admitted = None;
    for _ in 0..50 {
        assert_eq!(post(&base, "/v1/plan", &body).await.0, StatusCode::OK);
        let response = subscribe().await.unwrap();
        if response.status() == StatusCode::OK {
            admitted = Some(response);
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    }
    assert!(admitted.is_some(), "a place was given back");
    assert_eq!(state.streams.watched(), 1);
    drop(open);
    drop(admitted);
    for _ in 0..50 {
        assert_eq!(post(&base, "/v1/plan", &body).await.0, StatusCode::OK);
        if state.streams.watched() == 0 {
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    }
    assert_eq!(
        state.streams.watched(),
        0,
        "the watcher ended with its last subscriber"
    );
}

/// Eight stations plan at once, three times each, every one its own aircraft on a lane of its
/// own in one airspace (lanes 6 km apart: no two can meet), half of them deconflicting: no
/// plan is refused `version_conflict` — a write waits only on writes that change what it was
/// planned against — on the memory, embedded and Redis stores.
#[tokio::test]
async fn writers_of_disjoint_routes_in_one_airspace_never_refuse_each_other() {
    use std::sync::Arc;
    use uav_planner::service::AppState;
    use uav_planner::service::sessions::embedded::EmbeddedStore;
    use uav_planner::service::sessions::redis::RedisStore;
    use uav_planner::service::sessions::{MemoryStore, SessionStore};
    let idle = std::time::Duration::from_hours(1);
    let dir = std::env::temp_dir().join(format!("uav-planner-lanes-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut stores: Vec<(&str, Arc<dyn SessionStore>)> = vec![
        ("memory", Arc::new(MemoryStore::new(1000, idle))),
        (
            "embedded",
            Arc::new(EmbeddedStore::open(&dir, 1000, idle).unwrap()),
        ),
    ];
    if let Some(url) = test_redis(3) {
        let client = redis::Client::open(url.as_str()).unwrap();
        let mut c = client.get_connection().unwrap();
        redis::cmd("FLUSHDB").query::<()>(&mut c).unwrap();
        stores.push((
            "redis",
            Arc::new(RedisStore::open(&url, 1000, idle).unwrap()),
        ));
    }
    for (kind, store) in stores {
        let base = common::serve_state(AppState::new(store, patient())).await;
        let writers: Vec<_> = (0..8_u32)
            .map(|lane| {
                let base = base.clone();
                tokio::spawn(async move {
                    let y = 5000.0 + 6000.0 * f64::from(lane);
                    let mut body = aircraft(
                        &format!("lane-{lane}"),
                        "lanes",
                        [5000.0, y],
                        [55000.0, y],
                        50.0,
                    );
                    body["deconflict"] = json!(lane % 2 == 0);
                    let mut answers = Vec::new();
                    for _ in 0..3 {
                        answers.push(post(&base, "/v1/plan", &body).await);
                    }
                    answers
                })
            })
            .collect();
        for (lane, writer) in writers.into_iter().enumerate() {
            for (status, answer) in writer.await.unwrap() {
                assert_eq!(status, StatusCode::OK, "{kind}, lane {lane}: {answer}");
                assert!(answer.get("conflicts").is_none(), "{kind}: {answer}");
            }
        }
        let (_, airspace) = get(&base, "/v1/airspaces/lanes").await;
        assert_eq!(airspace["version"], 24, "{kind}: every write stored once");
    }
}

/// Eight stations plan the same route at the same time at once, three times each, naming no
/// airspace and not deconflicting: each aircraft flies alone, so every write is stored, none
/// waits on another (no `version_conflict`) and none is told of conflicts; `default` holds
/// none of them. Named into one airspace, the same aircraft are told of their conflicts.
#[tokio::test]
async fn aircraft_that_name_no_airspace_and_do_not_deconflict_fly_alone() {
    let base = serve_memory(100, patient()).await;
    let body = |uav: &str| {
        let mut body = aircraft(uav, "unused", [5000.0, 30000.0], [55000.0, 30000.0], 50.0);
        let fields = body.as_object_mut().unwrap();
        fields.remove("airspace");
        fields.remove("deconflict");
        body
    };
    let writers: Vec<_> = (0..8)
        .map(|k| {
            let (base, body) = (base.clone(), body(&format!("alone-{k}")));
            tokio::spawn(async move {
                let mut answers = Vec::new();
                for _ in 0..3 {
                    answers.push(post(&base, "/v1/plan", &body).await);
                }
                answers
            })
        })
        .collect();
    for writer in writers {
        for (status, answer) in writer.await.unwrap() {
            assert_eq!(status, StatusCode::OK, "{answer}");
            assert!(answer.get("conflicts").is_none(), "{answer}");
        }
    }
    let (_, session) = get(&base, "/v1/sessions/alone-0").await;
    assert_eq!(session["airspace"], "~alone-0", "{session}");
    assert!(
        session.get("conflicts").is_none_or(|c| c == &json!([])),
        "{session}"
    );
    let (_, default) = get(&base, "/v1/airspaces/default").await;
    assert_eq!(default["aircraft"], json!({}), "{default}");
    // The airspace of one's own is read as any other (it holds that aircraft only), but no
    // plan can name it.
    let (status, own) = get(&base, "/v1/airspaces/~alone-0").await;
    assert_eq!(status, StatusCode::OK);
    let members: Vec<&String> = own["aircraft"].as_object().unwrap().keys().collect();
    assert_eq!(members, ["alone-0"], "{own}");
    let mut into = body("alone-2");
    into["airspace"] = json!("~alone-0");
    let (status, answer) = post(&base, "/v1/plan", &into).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{answer}");
    let mut named = body("alone-0");
    named["airspace"] = json!("together");
    assert_eq!(post(&base, "/v1/plan", &named).await.0, StatusCode::OK);
    named["uav_id"] = json!("alone-1");
    let (status, answer) = post(&base, "/v1/plan", &named).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(answer["conflicts"][0]["uav_id"], "alone-0", "{answer}");
}

/// Deconflicted plans among an airspace's aircraft filed once (the service files them once 16
/// routes were stored there since it last did, or after a plan that had to file as many for
/// itself, and the plans see them there, filing only those stored since): 18 aircraft flown
/// east or west without deconfliction, then 20 deconflicted ones flying north or south across
/// them, all of one priority and departing within seven minutes, each planned around every
/// one before it; judged from outside, no deconflicted aircraft comes within the separation
/// of any other, and every reported conflict is real and every real one reported.
#[tokio::test]
async fn plans_among_an_airspace_filed_once_keep_their_separation() {
    let base = serve_memory(10_000, patient()).await;
    let mut rng = Lcg(0x0f11_ed00);
    let airspace = "filed-once";
    let mut ids = Vec::new();
    let flight = |rng: &mut Lcg, id: &str, across: f64, north: bool, deconflict: bool| {
        let (a, b) = (rng.between(3000.0, 8000.0), rng.between(52_000.0, 57_000.0));
        let (start, goal) = if north {
            ([across, a], [across, b])
        } else {
            ([a, across], [b, across])
        };
        let (start, goal) = if rng.unit() < 0.5 {
            (goal, start)
        } else {
            (start, goal)
        };
        let mut body = aircraft(id, airspace, start, goal, rng.between(40.0, 70.0));
        body["deconflict"] = json!(deconflict);
        body["departure_time"] = json!(departure_time(rng.pick(&[0, 60, 120, 240, 420])));
        body
    };
    let before = common::base_filings(&base).await;
    for k in 0..18 {
        let id = format!("seeded-{k}");
        let body = flight(&mut rng, &id, 4000.0 + 2900.0 * f64::from(k), false, false);
        let (status, answer) = post(&base, "/v1/plan", &body).await;
        assert_eq!(status, StatusCode::OK, "{id}: {answer}");
        ids.push(id);
    }
    // The sixteenth route stored filed the airspace, before any deconflicted plan asked.
    common::filed(&base, before + 1.0).await;
    let mut deconflicted = Vec::new();
    for k in 0..20 {
        let id = format!("deconflicted-{k}");
        let body = flight(&mut rng, &id, 3000.0 + 2700.0 * f64::from(k), true, true);
        let (status, answer) = post(&base, "/v1/plan", &body).await;
        match status {
            StatusCode::OK => {
                ids.push(id.clone());
                deconflicted.push(id);
            }
            StatusCode::CONFLICT => {}
            _ => panic!("{id}: {status} {answer}"),
        }
    }
    assert!(deconflicted.len() >= 15, "{} planned", deconflicted.len());
    let (fleet, reported) = stored_fleet(&base, airspace, &ids).await;
    let failures = judge(&fleet, &reported);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    for id in &deconflicted {
        let mine = fleet.iter().find(|f| f.id == *id).unwrap();
        for other in fleet.iter().filter(|f| f.id != *id) {
            let (distance, buffer) = (
                mine.separation_m.max(other.separation_m),
                mine.separation_s.max(other.separation_s),
            );
            let (least, at) = least_between(mine, other, buffer, 0.2);
            assert!(
                least >= distance - traffic::CHORD_SLACK_M,
                "{id} comes {least:.1} m from {} at {at:.1} s (separation {distance} m)",
                other.id
            );
        }
    }
}
