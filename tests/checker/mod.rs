//! An independent checker of flown paths, written from the API contract and not from the
//! planner's code: it reads a route's `path` as JSON, checks that its lines and arcs join up
//! in position and heading, respect the turn radius, start and end where they must, stay in
//! bounds and in the operating area, and, sampled every metre or so, keep the margin from
//! every lethal circle, no-fly zone and the operating area's edges. Each sample has its time
//! (distance flown at the cruise speed from the route's start time): moving and windowed
//! threats and zones are judged where they are, and whether they exist, at that time.
#![allow(dead_code, reason = "each test binary uses the part it needs")]
#![allow(
    clippy::cast_precision_loss,
    reason = "sample counts are capped at 200 000, exact in f64"
)]

use serde_json::Value;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// A lethal circle: centre (at t = 0) and radius (radar range already added), metres; its
/// velocity, m/s, and the window it exists in, seconds.
#[derive(Debug, Clone, Copy)]
pub struct Circle {
    pub x: f64,
    pub y: f64,
    pub r: f64,
    pub motion: Motion,
}

/// How a threat or zone moves and when it exists, as the contract gives it.
#[derive(Debug, Clone, Copy)]
pub struct Motion {
    pub vx: f64,
    pub vy: f64,
    pub from: f64,
    pub until: f64,
}

impl Motion {
    /// Staying for ever.
    pub const STILL: Motion = Motion {
        vx: 0.0,
        vy: 0.0,
        from: f64::NEG_INFINITY,
        until: f64::INFINITY,
    };

    /// Read from an item's `velocity_mps`, `active_from_s`, `active_until_s`.
    #[must_use]
    pub fn of(item: &Value) -> Motion {
        let (vx, vy) = item.get("velocity_mps").map_or((0.0, 0.0), point);
        Motion {
            vx,
            vy,
            from: item["active_from_s"].as_f64().unwrap_or(f64::NEG_INFINITY),
            until: item["active_until_s"].as_f64().unwrap_or(f64::INFINITY),
        }
    }

    /// `p` as seen from the object at time `t` (where it was at t = 0 is its frame), or
    /// `None` when it does not exist then.
    fn seen(&self, p: (f64, f64), t: f64) -> Option<(f64, f64)> {
        (self.from <= t && t <= self.until).then_some((p.0 - self.vx * t, p.1 - self.vy * t))
    }
}

/// A no-fly zone's ring (where it is at t = 0) and motion.
#[derive(Debug, Clone)]
pub struct Zone {
    pub ring: Vec<(f64, f64)>,
    pub motion: Motion,
}

/// What a flown path must satisfy.
#[derive(Debug, Clone)]
pub struct Expect {
    pub start: (f64, f64),
    /// Aviation heading at the start, degrees, when the path must leave along it.
    pub start_heading_deg: Option<f64>,
    pub goal: (f64, f64),
    pub min_turn_radius: f64,
    pub bounds: ((f64, f64), (f64, f64)),
    pub lethal: Vec<Circle>,
    pub margin: f64,
    /// The operating area's vertices, when the path must stay inside it by the margin.
    pub area: Option<Vec<(f64, f64)>>,
    /// No-fly zones: the path stays out of each by the margin.
    pub zones: Vec<Zone>,
    /// Cruise speed, m/s.
    pub speed: f64,
    /// Mission time at the start, seconds.
    pub t0: f64,
}

/// Whether `p` is inside the polygon `ring` (crossing number; the ring open or closed).
pub fn inside_polygon(ring: &[(f64, f64)], p: (f64, f64)) -> bool {
    let mut inside = false;
    for k in 0..ring.len() {
        let (a, b) = (ring[k], ring[(k + 1) % ring.len()]);
        if (a.1 > p.1) != (b.1 > p.1) && p.0 < a.0 + (p.1 - a.1) * (b.0 - a.0) / (b.1 - a.1) {
            inside = !inside;
        }
    }
    inside
}

/// Distance from `p` to the nearest edge of `ring`.
pub fn edge_distance(ring: &[(f64, f64)], p: (f64, f64)) -> f64 {
    (0..ring.len())
        .map(|k| {
            let (a, b) = (ring[k], ring[(k + 1) % ring.len()]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let len2 = dx * dx + dy * dy;
            let t = if len2 == 0.0 {
                0.0
            } else {
                (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
            };
            dist(p, (a.0 + t * dx, a.1 + t * dy))
        })
        .fold(f64::INFINITY, f64::min)
}

/// Sampling tolerance on clearance, metres (samples at most ~1 m apart on circles of
/// hundreds of metres miss the true minimum by far less).
const SAMPLE_SLACK: f64 = 0.01;

fn point(v: &Value) -> (f64, f64) {
    let a = v.as_array().expect("a position is an array");
    (a[0].as_f64().unwrap(), a[1].as_f64().unwrap())
}

fn dist(a: (f64, f64), b: (f64, f64)) -> f64 {
    (a.0 - b.0).hypot(a.1 - b.1)
}

fn wrap(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// One element, sampled: points along it, and its headings (math angles) at both ends.
struct Sampled {
    points: Vec<(f64, f64)>,
    start: (f64, f64),
    end: (f64, f64),
    heading_in: f64,
    heading_out: f64,
}

fn sample(e: &Value, min_turn_radius: f64) -> Result<Sampled, String> {
    let start = point(&e["start"]);
    let end = point(&e["end"]);
    match e["kind"].as_str() {
        Some("line") => {
            let length = dist(start, end);
            let heading = (end.1 - start.1).atan2(end.0 - start.0);
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let n = (length.ceil() as usize).clamp(1, 200_000);
            let points = (0..=n)
                .map(|k| {
                    let t = k as f64 / n as f64;
                    (
                        start.0 + (end.0 - start.0) * t,
                        start.1 + (end.1 - start.1) * t,
                    )
                })
                .collect();
            Ok(Sampled {
                points,
                start,
                end,
                heading_in: heading,
                heading_out: heading,
            })
        }
        Some("arc") => {
            let c = point(&e["center"]);
            let r = e["radius_m"].as_f64().ok_or("arc without radius")?;
            if r < min_turn_radius * (1.0 - 1e-9) {
                return Err(format!(
                    "arc radius {r} below the minimum {min_turn_radius}"
                ));
            }
            for (name, p) in [("start", start), ("end", end)] {
                if (dist(p, c) - r).abs() > 1e-3 {
                    return Err(format!(
                        "arc {name} is {} m from its centre, radius {r}",
                        dist(p, c)
                    ));
                }
            }
            let sign = match e["direction"].as_str() {
                Some("left") => 1.0,
                Some("right") => -1.0,
                other => return Err(format!("arc direction {other:?}")),
            };
            let a0 = (start.1 - c.1).atan2(start.0 - c.0);
            let a1 = (end.1 - c.1).atan2(end.0 - c.0);
            let mut sweep = (sign * (a1 - a0)).rem_euclid(TAU);
            if sweep > TAU - 1e-9 {
                sweep = 0.0;
            }
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let n = ((r * sweep).ceil() as usize).clamp(8, 200_000);
            let points = (0..=n)
                .map(|k| {
                    let a = a0 + sign * sweep * k as f64 / n as f64;
                    (c.0 + r * a.cos(), c.1 + r * a.sin())
                })
                .collect();
            Ok(Sampled {
                points,
                start,
                end,
                heading_in: a0 + sign * FRAC_PI_2,
                heading_out: a1 + sign * FRAC_PI_2,
            })
        }
        other => Err(format!("unknown element kind {other:?}")),
    }
}

/// Checks a route's flown path; returns its smallest clearance from a lethal circle
/// (infinite without threats).
///
/// # Errors
/// What is wrong with the path, in words.
pub fn check_route(route: &Value, expect: &Expect) -> Result<f64, String> {
    let path = route["path"].as_array().ok_or("the route has no path")?;
    if path.is_empty() {
        return if dist(expect.start, expect.goal) <= 1e-3 {
            Ok(f64::INFINITY)
        } else {
            Err("empty path away from the goal".into())
        };
    }
    let elements: Vec<Sampled> = path
        .iter()
        .map(|e| sample(e, expect.min_turn_radius))
        .collect::<Result<_, _>>()?;
    let first = &elements[0];
    if dist(first.start, expect.start) > 1e-3 {
        return Err(format!(
            "path starts at {:?}, not at {:?}",
            first.start, expect.start
        ));
    }
    if let Some(h) = expect.start_heading_deg {
        let angle = (90.0 - h).to_radians();
        let off = wrap(first.heading_in - angle).abs().to_degrees();
        if off > 0.01 {
            return Err(format!("path leaves the start {off}° off its heading"));
        }
    }
    let last = elements.last().unwrap();
    if dist(last.end, expect.goal) > 1e-3 {
        return Err(format!(
            "path ends at {:?}, not at the goal {:?}",
            last.end, expect.goal
        ));
    }
    for (k, w) in elements.windows(2).enumerate() {
        let gap = dist(w[0].end, w[1].start);
        if gap > 1e-3 {
            return Err(format!("elements {k} and {} are {gap} m apart", k + 1));
        }
        let kink = wrap(w[1].heading_in - w[0].heading_out).abs().to_degrees();
        if kink > 0.01 {
            return Err(format!("a {kink}° kink between elements {k} and {}", k + 1));
        }
    }
    check_times(route, path, &elements, expect)?;
    let ((x0, y0), (x1, y1)) = expect.bounds;
    let mut clearance = f64::INFINITY;
    let mut flown = 0.0;
    for (k, e) in elements.iter().enumerate() {
        let mut previous = e.points[0];
        for &p in &e.points {
            flown += dist(previous, p);
            previous = p;
            let t = expect.t0 + flown / expect.speed;
            if p.0 < x0 - 1e-3 || p.0 > x1 + 1e-3 || p.1 < y0 - 1e-3 || p.1 > y1 + 1e-3 {
                return Err(format!("element {k} leaves the bounds at {p:?}"));
            }
            for (z, zone) in expect.zones.iter().enumerate() {
                let Some(q) = zone.motion.seen(p, t) else {
                    continue;
                };
                let edge = edge_distance(&zone.ring, q);
                if inside_polygon(&zone.ring, q) && edge > 1e-3 {
                    return Err(format!(
                        "element {k} enters no-fly zone {z} at {p:?} at t = {t:.2} s"
                    ));
                }
                if edge < expect.margin - SAMPLE_SLACK {
                    return Err(format!(
                        "element {k} passes {edge:.3} m from no-fly zone {z} at {p:?} at t = {t:.2} s"
                    ));
                }
            }
            if let Some(ring) = &expect.area {
                let edge = edge_distance(ring, p);
                if !inside_polygon(ring, p) && edge > 1e-3 {
                    return Err(format!("element {k} leaves the operating area at {p:?}"));
                }
                if edge < expect.margin - SAMPLE_SLACK {
                    return Err(format!(
                        "element {k} passes {edge:.3} m from the operating area's edge at {p:?}"
                    ));
                }
            }
            for c in &expect.lethal {
                let Some(q) = c.motion.seen(p, t) else {
                    continue;
                };
                let d = dist(q, (c.x, c.y)) - c.r;
                clearance = clearance.min(d);
                if d < expect.margin - SAMPLE_SLACK {
                    return Err(format!(
                        "element {k} passes {d:.3} m from the lethal circle from ({}, {}) at {p:?} at t = {t:.2} s (margin {})",
                        c.x, c.y, expect.margin
                    ));
                }
            }
        }
    }
    Ok(clearance)
}

/// Checks the route's times: `eta_s` starts at the start time and ends at arrival (length
/// over speed); each element's `t_start_s`/`t_end_s`, when given, are those the sampled
/// lengths give (to a millisecond per kilometre), end to end.
fn check_times(
    route: &Value,
    path: &[Value],
    elements: &[Sampled],
    expect: &Expect,
) -> Result<(), String> {
    let length = |e: &Sampled| e.points.windows(2).map(|w| dist(w[0], w[1])).sum::<f64>();
    let total: f64 = elements.iter().map(length).sum();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-3 * (1.0 + b.abs() / 1000.0) + total * 1e-6;
    if let Some(eta) = route["eta_s"].as_array() {
        let first = eta.first().and_then(Value::as_f64).ok_or("empty eta_s")?;
        let last = eta.last().and_then(Value::as_f64).ok_or("empty eta_s")?;
        if !close(first, expect.t0) || !close(last, expect.t0 + total / expect.speed) {
            return Err(format!(
                "eta_s runs {first}..{last}, not {}..{}",
                expect.t0,
                expect.t0 + total / expect.speed
            ));
        }
    }
    let mut t = expect.t0;
    for (k, (json, e)) in path.iter().zip(elements).enumerate() {
        let end = t + length(e) / expect.speed;
        if let (Some(a), Some(b)) = (json["t_start_s"].as_f64(), json["t_end_s"].as_f64())
            && (!close(a, t) || !close(b, end))
        {
            return Err(format!("element {k} is timed {a}..{b}, flown {t}..{end}"));
        }
        t = end;
    }
    Ok(())
}

/// The lethal circles of threats given as JSON (`center`, `r_min_m`, motion), with the radar
/// range; items without a centre (zones among detections) are not threats.
#[must_use]
pub fn lethal_circles(threats: &Value, radar_range_m: f64) -> Vec<Circle> {
    threats
        .as_array()
        .map(|ts| {
            ts.iter()
                .filter(|t| t.get("center").is_some())
                .map(|t| {
                    let (x, y) = point(&t["center"]);
                    Circle {
                        x,
                        y,
                        r: radar_range_m + t["r_min_m"].as_f64().unwrap(),
                        motion: Motion::of(t),
                    }
                })
                .collect()
        })
        .unwrap_or_default()
}

/// Whether a no-fly zone (as JSON) applies at the cruise altitude: its band holds it, or
/// there is no cruise altitude.
fn applies(zone: &Value, altitude: Option<f64>) -> bool {
    altitude.is_none_or(|a| {
        zone["floor_m"].as_f64().is_none_or(|f| f <= a)
            && zone["ceiling_m"].as_f64().is_none_or(|c| a <= c)
    })
}

/// What a plan request (as JSON) asks of its route's flown path.
#[must_use]
pub fn expect_for(request: &Value) -> Expect {
    let v = &request["vehicle"];
    let radar = v["radar_range_m"].as_f64().unwrap();
    Expect {
        start: point(&request["start"]),
        start_heading_deg: request["start_heading_deg"].as_f64(),
        goal: point(&request["goal"]),
        min_turn_radius: v["min_turn_radius_m"].as_f64().unwrap(),
        bounds: (
            point(&request["bounds"]["min"]),
            point(&request["bounds"]["max"]),
        ),
        lethal: lethal_circles(&request["threats"], radar),
        margin: v["safety_margin_m"].as_f64().unwrap_or(0.0),
        area: request["operating_area"]
            .as_array()
            .map(|ring| ring.iter().map(point).collect()),
        zones: zones(&request["no_fly_zones"], v["cruise_altitude_m"].as_f64()),
        speed: v["speed_mps"].as_f64().unwrap(),
        t0: 0.0,
    }
}

/// The rings of the zones in a list (as JSON) that apply at `altitude`; items without a
/// polygon (threats among detections) are not zones.
fn zones(list: &Value, altitude: Option<f64>) -> Vec<Zone> {
    list.as_array()
        .map(|items| {
            items
                .iter()
                .filter(|z| z.get("polygon").is_some() && applies(z, altitude))
                .map(|z| Zone {
                    ring: z["polygon"].as_array().unwrap().iter().map(point).collect(),
                    motion: Motion::of(z),
                })
                .collect()
        })
        .unwrap_or_default()
}

/// What a mission's flown path must satisfy: the request's bounds, lethal circles and zones,
/// and those of its unknown threats and zones too. `mission` is the mission as JSON.
pub fn expect_for_mission(mission: &Value) -> Expect {
    let mut expect = expect_for(mission);
    let unknown = &mission["unknown_threats"];
    let vehicle = &mission["vehicle"];
    expect.lethal.extend(lethal_circles(
        unknown,
        vehicle["radar_range_m"].as_f64().unwrap(),
    ));
    expect
        .zones
        .extend(zones(unknown, vehicle["cruise_altitude_m"].as_f64()));
    expect
}

/// The least signed clearances of a route's flown path, sampled about every metre at its
/// times: from the lethal circles (negative inside), the no-fly zones (negative inside), the
/// operating area's edge and the bounds' edges (negative outside); `None` for a class the
/// world does not have.
#[derive(Debug, Clone, Copy, Default)]
pub struct Least {
    pub lethal: Option<f64>,
    pub no_fly: Option<f64>,
    pub area: Option<f64>,
    pub bounds: Option<f64>,
}

/// [`Least`] of `route` (as JSON) in the world of `expect`.
///
/// # Panics
/// On a path that is not lines and arcs.
#[must_use]
pub fn least_clearances(route: &Value, expect: &Expect) -> Least {
    let path = route["path"].as_array().expect("a route has a path");
    let mut least = Least::default();
    let lower = |kept: &mut Option<f64>, value: f64| {
        *kept = Some(kept.map_or(value, |k| k.min(value)));
    };
    let ((x0, y0), (x1, y1)) = expect.bounds;
    let mut flown = 0.0;
    let mut previous: Option<(f64, f64)> = None;
    for e in path {
        let sampled = sample(e, expect.min_turn_radius).expect("lines and arcs");
        for &p in &sampled.points {
            flown += previous.map_or(0.0, |q| dist(q, p));
            previous = Some(p);
            let t = expect.t0 + flown / expect.speed;
            lower(
                &mut least.bounds,
                (p.0 - x0).min(x1 - p.0).min(p.1 - y0).min(y1 - p.1),
            );
            for zone in &expect.zones {
                if let Some(q) = zone.motion.seen(p, t) {
                    let edge = edge_distance(&zone.ring, q);
                    let inside = inside_polygon(&zone.ring, q);
                    lower(&mut least.no_fly, if inside { -edge } else { edge });
                }
            }
            if let Some(ring) = &expect.area {
                let edge = edge_distance(ring, p);
                lower(
                    &mut least.area,
                    if inside_polygon(ring, p) { edge } else { -edge },
                );
            }
            for c in &expect.lethal {
                if let Some(q) = c.motion.seen(p, t) {
                    lower(&mut least.lethal, dist(q, (c.x, c.y)) - c.r);
                }
            }
        }
    }
    least
}
