//! An independent checker of flown paths, written from the API contract and not from the
//! planner's code: it reads a route's `path` as JSON, checks that its lines and arcs join up
//! in position and heading, respect the turn radius, start and end where they must, stay in
//! bounds and in the operating area, and, sampled every metre or so, keep the margin from
//! every lethal circle, no-fly zone and the operating area's edges.
#![allow(dead_code, reason = "each test binary uses the part it needs")]
#![allow(
    clippy::cast_precision_loss,
    reason = "sample counts are capped at 200 000, exact in f64"
)]

use serde_json::Value;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// A lethal circle: centre and radius (radar range already added), metres.
#[derive(Debug, Clone, Copy)]
pub struct Circle {
    pub x: f64,
    pub y: f64,
    pub r: f64,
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
    /// No-fly zones' vertices: the path stays out of each by the margin.
    pub zones: Vec<Vec<(f64, f64)>>,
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
    let ((x0, y0), (x1, y1)) = expect.bounds;
    let mut clearance = f64::INFINITY;
    for (k, e) in elements.iter().enumerate() {
        for &p in &e.points {
            if p.0 < x0 - 1e-3 || p.0 > x1 + 1e-3 || p.1 < y0 - 1e-3 || p.1 > y1 + 1e-3 {
                return Err(format!("element {k} leaves the bounds at {p:?}"));
            }
            for (z, ring) in expect.zones.iter().enumerate() {
                let edge = edge_distance(ring, p);
                if inside_polygon(ring, p) && edge > 1e-3 {
                    return Err(format!("element {k} enters no-fly zone {z} at {p:?}"));
                }
                if edge < expect.margin - SAMPLE_SLACK {
                    return Err(format!(
                        "element {k} passes {edge:.3} m from no-fly zone {z} at {p:?}"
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
                let d = dist(p, (c.x, c.y)) - c.r;
                clearance = clearance.min(d);
                if d < expect.margin - SAMPLE_SLACK {
                    return Err(format!(
                        "element {k} passes {d:.3} m from the lethal circle at ({}, {}) (margin {})",
                        c.x, c.y, expect.margin
                    ));
                }
            }
        }
    }
    Ok(clearance)
}

/// The lethal circles of threats given as JSON (`center`, `r_min_m`), with the radar range;
/// items without a centre (zones among detections) are not threats.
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
    }
}

/// The rings of the zones in a list (as JSON) that apply at `altitude`; items without a
/// polygon (threats among detections) are not zones.
fn zones(list: &Value, altitude: Option<f64>) -> Vec<Vec<(f64, f64)>> {
    list.as_array()
        .map(|items| {
            items
                .iter()
                .filter(|z| z.get("polygon").is_some() && applies(z, altitude))
                .map(|z| z["polygon"].as_array().unwrap().iter().map(point).collect())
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
