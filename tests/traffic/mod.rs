//! An independent space-time judge of a fleet's stored routes: where each aircraft is at any
//! time (from the JSON path elements and their own `t_start_s`/`t_end_s`, arcs as arcs), how
//! close two aircraft come within a time buffer (sampled), and whether the conflicts the
//! service reports are real and the real ones reported. Shares no code with the service.
#![allow(
    dead_code,
    reason = "each test binary uses a different part of the helpers"
)]

use serde_json::{Value, json};

/// Where the geographic tests fly: `[lon, lat]` of their centre.
pub const GEO_CENTRE: (f64, f64) = (8.5, 47.4);

/// A plan body for `uav_id` from `start` to `goal` at `speed` in airspace `airspace`.
pub fn aircraft(
    uav_id: &str,
    airspace: &str,
    start: [f64; 2],
    goal: [f64; 2],
    speed: f64,
) -> Value {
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
pub fn position_at(path: &[Value], t: f64) -> Option<(f64, f64)> {
    let p = |v: &Value| metres((v[0].as_f64().unwrap(), v[1].as_f64().unwrap()));
    for e in path {
        let (ts, te) = (e["t_start_s"].as_f64()?, e["t_end_s"].as_f64()?);
        // A microsecond either way absorbs the rounding of times shifted between clocks.
        if t < ts - 1e-6 || t > te + 1e-6 {
            continue;
        }
        let f = if te > ts {
            ((t - ts) / (te - ts)).clamp(0.0, 1.0)
        } else {
            0.0
        };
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

/// A position in metres: local ones as they are, `[lon, lat]` ones (told apart by their size)
/// on the tangent plane at [`GEO_CENTRE`] (east, north of its orthographic projection on the
/// WGS84 ellipsoid) — the geographic tests' `origin`, so their paths are straight there.
pub fn metres(p: (f64, f64)) -> (f64, f64) {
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
pub fn span(path: &[Value]) -> (f64, f64) {
    (
        path[0]["t_start_s"].as_f64().unwrap(),
        path[path.len() - 1]["t_end_s"].as_f64().unwrap(),
    )
}

fn distance(p: (f64, f64), q: (f64, f64)) -> f64 {
    ((p.0 - q.0).powi(2) + (p.1 - q.1).powi(2)).sqrt()
}

/// Times from `from` to `to` every `step` (both ends included).
fn samples(from: f64, to: f64, step: f64) -> impl Iterator<Item = f64> {
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let n = ((to - from) / step).ceil().max(0.0) as u32;
    (0..=n).map(move |k| (from + step * f64::from(k)).min(to))
}

/// An aircraft as the judge sees it: its flown path, where its t = 0 falls on the shared
/// clock, and the separation it keeps.
#[derive(Debug, Clone)]
pub struct Flown {
    /// The aircraft.
    pub id: String,
    /// Its `route.path`.
    pub path: Vec<Value>,
    /// Its t = 0 on the shared clock, seconds.
    pub departs_s: f64,
    /// Separation distance, metres.
    pub separation_m: f64,
    /// Separation buffer, seconds.
    pub separation_s: f64,
}

impl Flown {
    /// Where it is at `clock` on the shared clock (`None` on the ground).
    pub fn at_clock(&self, clock: f64) -> Option<(f64, f64)> {
        position_at(&self.path, clock - self.departs_s)
    }

    /// Its flying times on the shared clock.
    pub fn clock_span(&self) -> (f64, f64) {
        let (a, b) = span(&self.path);
        (a + self.departs_s, b + self.departs_s)
    }
}

/// The least distance between `a` at `T` and `b` at `U` (shared clock, both flying) with
/// `|T − U| ≤ buffer`, sampling `a` every `step` seconds and `b` every `step` within the
/// buffer: an upper bound on the true least (sampled points are points flown), with the time
/// of `a` where it is reached.
pub fn least_between(a: &Flown, b: &Flown, buffer: f64, step: f64) -> (f64, f64) {
    let (a0, a1) = a.clock_span();
    let (b0, b1) = b.clock_span();
    let (from, to) = (a0.max(b0 - buffer), a1.min(b1 + buffer));
    let mut least = (f64::INFINITY, f64::NAN);
    if from > to {
        return least;
    }
    let theirs: Vec<(f64, (f64, f64))> = samples(b0, b1, step)
        .map(|u| (u, b.at_clock(u).expect("flying")))
        .collect();
    for t in samples(from, to, step) {
        let p = a.at_clock(t).expect("flying");
        let lo = theirs.partition_point(|(u, _)| *u < t - buffer);
        for (u, q) in &theirs[lo..] {
            if *u > t + buffer {
                break;
            }
            let d = distance(p, *q);
            if d < least.0 {
                least = (d, t);
            }
        }
    }
    least
}

/// Slack the judge gives the service's track geometry, metres: its tracks keep arcs as
/// chords within a metre, on both aircraft.
pub const CHORD_SLACK_M: f64 = 3.0;

/// Judges a fleet: every conflict reported on `reported` (per aircraft id: the other's id,
/// this aircraft's position and `time_s` on its own clock) must be real — this aircraft is
/// flying there then, and the other comes within the pair's separation of it within the
/// buffer — and named the other way round too; every pair that really comes closer than its
/// separation (by more than [`CHORD_SLACK_M`]) must be reported on both sides. Returns every
/// failure found, described.
pub fn judge(fleet: &[Flown], reported: &[(String, Vec<Value>)]) -> Vec<String> {
    let mut failures = Vec::new();
    let find = |id: &str| fleet.iter().find(|f| f.id == id);
    let named = |me: &str, other: &str| {
        reported
            .iter()
            .find(|(id, _)| id == me)
            .is_some_and(|(_, list)| list.iter().any(|c| c["uav_id"] == other))
    };
    for (me, list) in reported {
        let Some(a) = find(me) else {
            failures.push(format!("conflicts reported on {me}, which is not flying"));
            continue;
        };
        for c in list {
            let other = c["uav_id"].as_str().unwrap_or_default();
            let Some(b) = find(other) else {
                failures.push(format!(
                    "{me} names {other}, which is not in the airspace: {c}"
                ));
                continue;
            };
            let t = c["time_s"].as_f64().unwrap_or(f64::NAN);
            let at = c["position"]
                .as_array()
                .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()));
            let Some(here) = position_at(&a.path, t) else {
                failures.push(format!(
                    "{me}–{other} at t = {t} s: {me} is not flying then"
                ));
                continue;
            };
            if at.is_none_or(|p| distance(metres(p), here) > CHORD_SLACK_M) {
                failures.push(format!(
                    "{me}–{other} at t = {t} s: {me} is at {here:?}, not at {at:?}"
                ));
            }
            let buffer = a.separation_s.max(b.separation_s);
            let separation = a.separation_m.max(b.separation_m);
            let clock = t + a.departs_s;
            let (b0, b1) = b.clock_span();
            let nearest = samples((clock - buffer).max(b0), (clock + buffer).min(b1), 0.02)
                .filter_map(|u| b.at_clock(u))
                .map(|q| distance(here, q))
                .fold(f64::INFINITY, f64::min);
            if nearest > separation + CHORD_SLACK_M {
                failures.push(format!(
                    "{me}–{other} at t = {t} s is not real: {other} comes no nearer than {nearest:.1} m within {buffer} s (separation {separation} m)"
                ));
            }
            if !named(other, me) {
                failures.push(format!(
                    "{me} names {other}, but {other} does not name {me}"
                ));
            }
        }
    }
    for (i, a) in fleet.iter().enumerate() {
        for b in &fleet[i + 1..] {
            let buffer = a.separation_s.max(b.separation_s);
            let separation = a.separation_m.max(b.separation_m);
            let (least, when) = least_between(a, b, buffer, 0.5);
            if least < separation - CHORD_SLACK_M {
                for (x, y) in [(a, b), (b, a)] {
                    if !named(&x.id, &y.id) {
                        failures.push(format!(
                            "{} and {} come within {least:.1} m (separation {separation} m, clock {when:.1} s), not reported on {}",
                            a.id, b.id, x.id
                        ));
                    }
                }
            }
        }
    }
    failures
}
