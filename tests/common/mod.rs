//! Helpers for the tests that run the real `uav-planner` binary as a separate process or
//! need a Redis server.
#![allow(
    dead_code,
    reason = "each test binary uses a different part of the helpers"
)]

use reqwest::{Client, StatusCode};
use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};

/// Starts `uav-planner serve` on a free loopback port with `args` (the store settings);
/// returns the process and its base URL, read from its JSON log.
pub fn start_server(args: &[&std::ffi::OsStr]) -> (Child, String) {
    start_server_capped(None, args)
}

/// The `uav-planner` binary as a command run under an address-space cap of `cap_kib`
/// (`ulimit -v`, RLIMIT_AS): memory it cannot get fails it, never the machine. Its own
/// arguments follow.
pub fn capped(cap_kib: u64) -> Command {
    let mut shell = Command::new("sh");
    shell
        .arg("-c")
        .arg(format!("ulimit -v {cap_kib} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_uav-planner"));
    shell
}

/// [`start_server`], under the address-space cap of [`capped`] when `cap_kib` is given.
pub fn start_server_capped(cap_kib: Option<u64>, args: &[&std::ffi::OsStr]) -> (Child, String) {
    let mut command = match cap_kib {
        Some(cap) => capped(cap),
        None => Command::new(env!("CARGO_BIN_EXE_uav-planner")),
    };
    let mut child = command
        .args(["serve", "--addr", "127.0.0.1:0", "--log-format", "json"])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let mut lines = BufReader::new(stdout).lines();
    let addr = loop {
        let line = lines.next().expect("the server logs its address").unwrap();
        let Ok(event) = serde_json::from_str::<Value>(&line) else {
            continue;
        };
        if event["fields"]["message"] == "uav-planner listening" {
            break event["fields"]["addr"].as_str().unwrap().to_owned();
        }
    };
    // Keep draining the log so the server never blocks on a full pipe.
    std::thread::spawn(move || lines.for_each(drop));
    (child, format!("http://{addr}"))
}

/// Server processes killed when the test ends, passed or not (a panicking test would leave
/// them running, holding the test harness's output open).
pub struct Servers(pub Vec<Child>);

impl Drop for Servers {
    fn drop(&mut self) {
        for child in &mut self.0 {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// Serves `state`'s app in this process on a free loopback port; returns the base URL.
pub async fn serve_state(state: uav_planner::service::AppState) -> String {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let app = uav_planner::service::app(state);
    tokio::spawn(uav_planner::service::server::serve(
        listener,
        app,
        uav_planner::service::server::ConnectionLimits::default(),
        std::future::pending(),
    ));
    format!("http://{addr}")
}

/// Serves, as [`serve_state`], a service with `config` over a memory store of
/// `max_sessions` sessions that expire after an hour.
pub async fn serve_memory(
    max_sessions: usize,
    config: uav_planner::service::ServiceConfig,
) -> String {
    use uav_planner::service::sessions::MemoryStore;
    let store = std::sync::Arc::new(MemoryStore::new(
        max_sessions,
        std::time::Duration::from_hours(1),
    ));
    serve_state(uav_planner::service::AppState::new(store, config)).await
}

/// POSTs JSON; returns the status and the JSON answer (null when there is none).
pub async fn post(base: &str, path: &str, body: &Value) -> (StatusCode, Value) {
    let response = Client::new()
        .post(format!("{base}{path}"))
        .json(body)
        .send()
        .await
        .unwrap();
    (
        response.status(),
        response.json().await.unwrap_or(Value::Null),
    )
}

/// GETs JSON; returns the status and the JSON answer (null when there is none).
pub async fn get(base: &str, path: &str) -> (StatusCode, Value) {
    let response = Client::new()
        .get(format!("{base}{path}"))
        .send()
        .await
        .unwrap();
    (
        response.status(),
        response.json().await.unwrap_or(Value::Null),
    )
}

/// DELETEs; returns the status.
pub async fn delete(base: &str, path: &str) -> StatusCode {
    Client::new()
        .delete(format!("{base}{path}"))
        .send()
        .await
        .unwrap()
        .status()
}

/// The paper scenario `n` as JSON, asking for the most planning time the test servers
/// allow (an unoptimised build on a busy machine; these tests judge answers, not speed).
pub fn scenario(n: u32) -> Value {
    let path = format!(
        "{}/examples/scenarios/paper-{n}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut mission: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    mission["limits"] = serde_json::json!({"timeout_ms": TEST_PLANNING_MS});
    mission
}

/// A plan that fills a cup of 60 threats between the start and the goal at 100 m steps until
/// its budget runs out (the worst search the service admits, at 500 000 expansions): a wall
/// of more threats than the guide goes round (`MAX_GUIDE_THREATS`), so the lattice searches.
pub fn cup_of_threats(max_expansions: usize, timeout_ms: u64) -> Value {
    use serde_json::json;
    let mut request = scenario(1);
    request["bounds"] = json!({"min": [0.0, 0.0], "max": [200_000.0, 200_000.0]});
    request["start"] = json!([100_000.0, 100_000.0]);
    request["goal"] = json!([100_000.0, 190_000.0]);
    request["vehicle"]["step_m"] = json!(100.0);
    request["exposure_weight"] = json!(0.0);
    request["limits"] = json!({"max_expansions": max_expansions, "timeout_ms": timeout_ms});
    request["threats"] = (0..60)
        .map(|k| {
            let a = f64::from(k * 3).to_radians();
            json!({"id": format!("c{k}"), "r_min_m": 2500.0, "r_max_m": 2600.0,
                   "center": [100_000.0 + 20_000.0 * a.cos(), 100_000.0 + 20_000.0 * a.sin()]})
        })
        .collect();
    request
}

/// [`cup_of_threats`] with no-fly zones for threats: 20 wavy rings of 1000 vertices each
/// (the most a service admits, 20 000) along the cup's arc, overlapping their neighbours.
#[must_use]
pub fn cup_of_zones(max_expansions: usize, timeout_ms: u64) -> Value {
    use serde_json::json;
    let mut request = cup_of_threats(max_expansions, timeout_ms);
    request["threats"] = json!([]);
    request["no_fly_zones"] = (0..20)
        .map(|k| {
            let a = f64::from(k * 9 + 4).to_radians();
            let (cx, cy) = (
                100_000.0 + 20_000.0 * a.cos(),
                100_000.0 + 20_000.0 * a.sin(),
            );
            let ring: Vec<Value> = (0..1000)
                .map(|i| {
                    let b = f64::from(i) * std::f64::consts::TAU / 1000.0;
                    let r = 2200.0 + 100.0 * (17.0 * b).sin();
                    json!([cx + r * b.cos(), cy + r * b.sin()])
                })
                .collect();
            json!({"id": format!("z{k}"), "polygon": ring})
        })
        .collect();
    request
}

/// The planning time test servers allow and test scenarios ask for, milliseconds.
pub const TEST_PLANNING_MS: u64 = 60_000;

/// The Redis server for tests, database `db`: `UAV_PLANNER_TEST_REDIS` (`.ci/run` starts
/// one). Without it Redis tests are skipped, except in CI.
///
/// # Panics
/// In CI (`CI` set) without `UAV_PLANNER_TEST_REDIS`: Redis tests must not be skipped there.
#[must_use]
pub fn test_redis(db: u8) -> Option<String> {
    if let Some(base) = std::env::var_os("UAV_PLANNER_TEST_REDIS") {
        let base = base.to_string_lossy();
        return Some(format!("{}/{db}", base.trim_end_matches('/')));
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "UAV_PLANNER_TEST_REDIS must name a Redis server in CI"
    );
    eprintln!("skipping: set UAV_PLANNER_TEST_REDIS=redis://127.0.0.1:PORT to run");
    None
}

/// Paper scenario `n` scaled by `scale` and placed on WGS84 with its centre at `centre`
/// `[lon, lat]`: positions become `[lon, lat]` (`frame: "wgs84"`, origin the centre) and the
/// bounds the longitude-latitude box around the scaled map, 2% wider on each side.
pub fn geographic_scenario(n: u32, centre: [f64; 2], scale: f64) -> Value {
    use uav_planner::Point;
    use uav_planner::model::frame::GeoFrame;
    let mut mission = scenario(n);
    let frame = GeoFrame::new("origin", Point::new(centre[0], centre[1])).unwrap();
    let min = &mission["bounds"]["min"];
    let max = &mission["bounds"]["max"];
    let (x0, y0) = (min[0].as_f64().unwrap(), min[1].as_f64().unwrap());
    let (x1, y1) = (max[0].as_f64().unwrap(), max[1].as_f64().unwrap());
    let middle = Point::new(f64::midpoint(x0, x1), f64::midpoint(y0, y1));
    let place = |p: &Value| {
        let local = Point::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
        let geo = frame.to_geographic(middle + (local - middle) * scale);
        serde_json::json!([geo.x, geo.y])
    };
    let corners: Vec<Point> = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        .iter()
        .map(|&(x, y)| frame.to_geographic(middle + (Point::new(x, y) - middle) * scale))
        .collect();
    let (mut lo, mut hi) = (corners[0], corners[0]);
    for c in &corners {
        lo = Point::new(lo.x.min(c.x), lo.y.min(c.y));
        hi = Point::new(hi.x.max(c.x), hi.y.max(c.y));
    }
    let margin = (hi - lo) * 0.02;
    mission["bounds"] = serde_json::json!({
        "min": [lo.x - margin.x, lo.y - margin.y],
        "max": [hi.x + margin.x, hi.y + margin.y],
    });
    for key in ["start", "goal"] {
        mission[key] = place(&mission[key]);
    }
    for list in ["threats", "unknown_threats"] {
        if let Some(threats) = mission[list].as_array_mut() {
            for t in threats {
                t["center"] = place(&t["center"]);
            }
        }
    }
    mission["frame"] = serde_json::json!("wgs84");
    mission["origin"] = serde_json::json!(centre);
    mission
}

/// Server-sent events as they arrive on one response.
pub struct EventStream {
    response: reqwest::Response,
    text: String,
}

impl EventStream {
    pub fn new(response: reqwest::Response) -> Self {
        EventStream {
            response,
            text: String::new(),
        }
    }

    /// The next `count` events: (event, id, data).
    pub async fn take(&mut self, count: usize) -> Vec<(String, u64, Value)> {
        let mut events = Vec::new();
        loop {
            self.parse(&mut events, count);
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

    /// Every event that arrives within `wait`.
    pub async fn within(&mut self, wait: std::time::Duration) -> Vec<(String, u64, Value)> {
        let mut events = Vec::new();
        let until = tokio::time::Instant::now() + wait;
        while let Ok(chunk) = tokio::time::timeout_at(until, self.response.chunk()).await {
            let Some(chunk) = chunk.unwrap() else { break };
            self.text.push_str(&String::from_utf8_lossy(&chunk));
        }
        self.parse(&mut events, usize::MAX);
        events
    }

    /// Moves the whole events received into `events`, up to `count` in all.
    fn parse(&mut self, events: &mut Vec<(String, u64, Value)>, count: usize) {
        while let Some(end) = self.text.find("\n\n") {
            if events.len() == count {
                return;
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
    }
}

/// The first `count` server-sent events of `response`: (event, id, data).
pub async fn read_events(response: reqwest::Response, count: usize) -> Vec<(String, u64, Value)> {
    EventStream::new(response).take(count).await
}

/// How many times any airspace of this process was filed all together, by `/metrics`.
pub async fn base_filings(base: &str) -> f64 {
    let text = reqwest::get(format!("{base}/metrics"))
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    text.lines()
        .filter(|l| l.starts_with("airspace_filings_total{") && l.contains("kind=\"base\""))
        .filter_map(|l| l.rsplit(' ').next()?.parse::<f64>().ok())
        .sum()
}

/// Waits (up to 10 s) until airspaces were filed all together `count` times in all.
pub async fn filed(base: &str, count: f64) {
    for _ in 0..200 {
        if base_filings(base).await >= count {
            return;
        }
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
    }
    panic!(
        "airspaces were filed {} times, not {count}",
        base_filings(base).await
    );
}
