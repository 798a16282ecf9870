//! A fleet in one airspace, judged from outside: aircraft crossing head-on, at right angles
//! and overtaking are planned with deconfliction and their flown paths, sampled at their
//! times, keep the separation (this file's own sampler, not the service's test); conflicts
//! are flagged when not avoided, refused with 409 naming the right aircraft when they cannot
//! be, and replanned away from; fifty racing plans on two replicas sharing Redis never store two conflicting routes;
//! two event-stream subscribers see the same changes in the same order.
// Drives the service (its router, binary or stores): needs the `service` feature.
#![cfg(feature = "service")]

mod common;

use common::{Servers, delete, get, post, serve_memory, start_server, test_redis};
use reqwest::StatusCode;
use serde_json::{Value, json};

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

/// A plan body for `uav_id` from `start` to `goal` at `speed` in airspace `airspace`.
fn aircraft(uav_id: &str, airspace: &str, start: [f64; 2], goal: [f64; 2], speed: f64) -> Value {
    let heading = (goal[0] - start[0]).atan2(goal[1] - start[1]).to_degrees();
    json!({
        "uav_id": uav_id, "airspace": airspace, "deconflict": true,
        "bounds": {"min": [0.0, 0.0], "max": [60000.0, 60000.0]},
        "start": start, "start_heading_deg": heading.rem_euclid(360.0), "goal": goal,
        "vehicle": {"speed_mps": speed, "min_turn_radius_m": 1000.0, "max_turn_angle_deg": 30.0,
                    "step_m": 1000.0, "radar_range_m": 0.0},
        "threats": [],
        "limits": {"timeout_ms": 20000},
    })
}

/// Where a flown path is at time `t` (`None` outside its times): from the JSON elements'
/// geometry and `t_start_s`/`t_end_s`, uniformly along each element.
fn position_at(path: &[Value], t: f64) -> Option<(f64, f64)> {
    let p = |v: &Value| metres((v[0].as_f64().unwrap(), v[1].as_f64().unwrap()));
    for e in path {
        let (ts, te) = (e["t_start_s"].as_f64()?, e["t_end_s"].as_f64()?);
        if t < ts || t > te {
            continue;
        }
        let f = if te > ts { (t - ts) / (te - ts) } else { 0.0 };
        let (a, b) = (p(&e["start"]), p(&e["end"]));
        if e["kind"] == "line" {
            return Some((a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f));
        }
        let c = p(&e["center"]);
        let r = e["radius_m"].as_f64().unwrap();
        let (a0, a1) = ((a.1 - c.1).atan2(a.0 - c.0), (b.1 - c.1).atan2(b.0 - c.0));
        let tau = std::f64::consts::TAU;
        let sweep = if e["direction"] == "left" {
            (a1 - a0).rem_euclid(tau)
        } else {
            -(a0 - a1).rem_euclid(tau)
        };
        let angle = a0 + sweep * f;
        return Some((c.0 + r * angle.cos(), c.1 + r * angle.sin()));
    }
    None
}

/// Where the geographic tests fly: `[lon, lat]` of their centre.
const GEO_CENTRE: (f64, f64) = (8.5, 47.4);

/// A position in metres: local ones as they are, `[lon, lat]` ones (told apart by their size)
/// on the tangent plane at [`GEO_CENTRE`] (east, north of its orthographic projection on the
/// WGS84 ellipsoid) — the geographic tests' `origin`, so their paths are straight there.
fn metres(p: (f64, f64)) -> (f64, f64) {
    if p.0.abs() > 180.0 || p.1.abs() > 90.0 {
        return p;
    }
    let ecef = |lon: f64, lat: f64| {
        let (a, e2) = (6_378_137.0_f64, 6.694_379_990_14e-3_f64);
        let (lon, lat) = (lon.to_radians(), lat.to_radians());
        let n = a / (1.0 - e2 * lat.sin().powi(2)).sqrt();
        [
            n * lat.cos() * lon.cos(),
            n * lat.cos() * lon.sin(),
            n * (1.0 - e2) * lat.sin(),
        ]
    };
    let (o, q) = (ecef(GEO_CENTRE.0, GEO_CENTRE.1), ecef(p.0, p.1));
    let d = [q[0] - o[0], q[1] - o[1], q[2] - o[2]];
    let (lon0, lat0) = (GEO_CENTRE.0.to_radians(), GEO_CENTRE.1.to_radians());
    let east = -lon0.sin() * d[0] + lon0.cos() * d[1];
    let north =
        -lat0.sin() * lon0.cos() * d[0] - lat0.sin() * lon0.sin() * d[1] + lat0.cos() * d[2];
    (east, north)
}

/// The times a path is flown: its first start and last end.
fn span(path: &[Value]) -> (f64, f64) {
    (
        path[0]["t_start_s"].as_f64().unwrap(),
        path[path.len() - 1]["t_end_s"].as_f64().unwrap(),
    )
}

/// The least distance between `a` at `t` and `b` at `u` with `|t − u|` within the buffer,
/// sampled every 0.2 s (10 m at 50 m/s: the true least distance is at most a few metres
/// less).
fn least_separation(a: &[Value], b: &[Value]) -> f64 {
    let step = 0.2;
    let (a0, a1) = span(a);
    let (b0, b1) = span(b);
    let samples = |from: f64, to: f64| {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = ((to - from) / step).ceil() as u32;
        (0..=n).map(move |k| (from + step * f64::from(k)).min(to))
    };
    let theirs: Vec<(f64, (f64, f64))> = samples(b0, b1)
        .map(|u| (u, position_at(b, u).unwrap()))
        .collect();
    let mut least = f64::INFINITY;
    for t in samples(a0, a1) {
        let p = position_at(a, t).unwrap();
        let lo = theirs.partition_point(|(u, _)| *u < t - SEPARATION_S);
        for (u, q) in &theirs[lo..] {
            if *u > t + SEPARATION_S {
                break;
            }
            least = least.min(((p.0 - q.0).powi(2) + (p.1 - q.1).powi(2)).sqrt());
        }
    }
    least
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

/// Server-sent events as they arrive on one response.
struct EventStream {
    response: reqwest::Response,
    text: String,
}

impl EventStream {
    fn new(response: reqwest::Response) -> Self {
        EventStream {
            response,
            text: String::new(),
        }
    }

    /// The next `count` events: (event, id, data).
    async fn take(&mut self, count: usize) -> Vec<(String, u64, Value)> {
        let mut events = Vec::new();
        loop {
            while let Some(end) = self.text.find("\n\n") {
                if events.len() == count {
                    return events;
                }
                let block: String = self.text.drain(..end + 2).collect();
                let field = |name: &str| {
                    block
                        .lines()
                        .find_map(|l| l.strip_prefix(name).map(str::trim).map(str::to_owned))
                };
                if let (Some(event), Some(id), Some(data)) =
                    (field("event:"), field("id:"), field("data:"))
                {
                    events.push((
                        event,
                        id.parse().unwrap(),
                        serde_json::from_str(&data).unwrap(),
                    ));
                }
            }
            if events.len() == count {
                return events;
            }
            let chunk =
                tokio::time::timeout(std::time::Duration::from_secs(30), self.response.chunk())
                    .await
                    .expect("events arrive")
                    .unwrap()
                    .expect("the stream stays open");
            self.text.push_str(&String::from_utf8_lossy(&chunk));
        }
    }
}

/// The first `count` server-sent events of `response`: (event, id, data).
async fn read_events(response: reqwest::Response, count: usize) -> Vec<(String, u64, Value)> {
    EventStream::new(response).take(count).await
}

/// Two stations subscribe to an airspace, then three aircraft are planned (two of them in
/// conflict, flagged) and one deleted: both get the same events, in order, numbered by the
/// airspace's version; a third resuming after the first event gets the rest.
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
    assert!(first.windows(2).all(|w| w[0].1 <= w[1].1), "{first:?}");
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
