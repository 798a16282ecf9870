//! The exact shortest length with polygons against a brute-force visibility graph written
//! here: every vertex of every polygon and both endpoints as nodes, an edge wherever the
//! segment stays out of every zone's interior and inside the operating area, Dijkstra.

use proptest::prelude::*;
use serde_json::json;
use uav_planner::search::tangent::TangentHeuristic;
use uav_planner::{PlanRequest, Point, World, shortest_lethal_free_length};

type Ring = Vec<(f64, f64)>;

const EPS: f64 = 1e-6;

mod checker;
use checker::{edge_distance as boundary_distance, inside_polygon as inside};

/// Where, as fractions of `a`–`b`, the segment meets an edge of `ring` (both ends of a
/// stretch it shares with one).
fn meetings(ring: &[(f64, f64)], a: (f64, f64), b: (f64, f64), out: &mut Vec<f64>) {
    let (ux, uy) = (b.0 - a.0, b.1 - a.1);
    let length2 = ux * ux + uy * uy;
    for k in 0..ring.len() {
        let (c, d) = (ring[k], ring[(k + 1) % ring.len()]);
        let (vx, vy) = (d.0 - c.0, d.1 - c.1);
        let denominator = ux * vy - uy * vx;
        let (wx, wy) = (c.0 - a.0, c.1 - a.1);
        if denominator.abs() < 1e-12 * length2.sqrt() * vx.hypot(vy) {
            // Parallel: on one line, the shared stretch's ends.
            if (wx * uy - wy * ux).abs() < EPS * length2.sqrt() {
                for q in [c, d] {
                    out.push((((q.0 - a.0) * ux + (q.1 - a.1) * uy) / length2).clamp(0.0, 1.0));
                }
            }
            continue;
        }
        let t = (wx * vy - wy * vx) / denominator;
        let s = (wx * uy - wy * ux) / denominator;
        if (-1e-9..=1.0 + 1e-9).contains(&t) && (-1e-9..=1.0 + 1e-9).contains(&s) {
            out.push(t.clamp(0.0, 1.0));
        }
    }
}

/// Whether the segment `a`–`b` stays out of every zone's interior and inside the area
/// (touching or running along an edge allowed): between two meetings with the edges it is
/// wholly on one side, which its middle there shows.
fn visible(zones: &[Ring], area: Option<&Ring>, a: (f64, f64), b: (f64, f64)) -> bool {
    let mut cuts = vec![0.0, 1.0];
    for ring in zones.iter().chain(area) {
        meetings(ring, a, b, &mut cuts);
    }
    cuts.sort_by(f64::total_cmp);
    let length = (b.0 - a.0).hypot(b.1 - a.1);
    cuts.windows(2)
        .filter(|w| (w[1] - w[0]) * length > EPS)
        .all(|w| {
            let t = f64::midpoint(w[0], w[1]);
            let m = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            let in_zone = zones
                .iter()
                .any(|z| inside(z, m) && boundary_distance(z, m) > EPS);
            let out_of_area = area.is_some_and(|r| !inside(r, m) && boundary_distance(r, m) > EPS);
            !in_zone && !out_of_area
        })
}

fn brute_force(zones: &[Ring], area: Option<&Ring>, a: (f64, f64), b: (f64, f64)) -> Option<f64> {
    let mut nodes = vec![a, b];
    nodes.extend(zones.iter().chain(area).flatten().copied());
    let n = nodes.len();
    let mut dist = vec![f64::INFINITY; n];
    let mut done = vec![false; n];
    dist[0] = 0.0;
    while let Some(u) = (0..n)
        .filter(|&u| !done[u] && dist[u].is_finite())
        .min_by(|&u, &v| dist[u].total_cmp(&dist[v]))
    {
        done[u] = true;
        for v in 0..n {
            if !done[v] && visible(zones, area, nodes[u], nodes[v]) {
                let d = dist[u] + (nodes[v].0 - nodes[u].0).hypot(nodes[v].1 - nodes[u].1);
                dist[v] = dist[v].min(d);
            }
        }
    }
    dist[1].is_finite().then_some(dist[1])
}

/// A star-shaped ring round `center`: one vertex per sector at its own angle and radius.
fn star(center: (f64, f64), spokes: &[(f64, f64)]) -> Ring {
    #[allow(clippy::cast_precision_loss)]
    let sector = std::f64::consts::TAU / spokes.len() as f64;
    spokes
        .iter()
        .enumerate()
        .map(|(k, &(jitter, radius))| {
            #[allow(clippy::cast_precision_loss)]
            let angle = (k as f64 + jitter) * sector;
            (
                center.0 + radius * angle.cos(),
                center.1 + radius * angle.sin(),
            )
        })
        .collect()
}

/// The 100 km × 60 km world of `zones` and `area` with no threats, margin 0.
fn world(zones: &[Ring], area: Option<&Ring>, a: (f64, f64), b: (f64, f64)) -> World {
    let request: PlanRequest = serde_json::from_value(json!({
        "start": [a.0, a.1], "goal": [b.0, b.1],
        "bounds": {"min": [0.0, 0.0], "max": [100e3, 60e3]},
        "threats": [],
        "no_fly_zones": zones.iter().enumerate()
            .map(|(k, z)| json!({"id": format!("z{k}"), "polygon": z})).collect::<Vec<_>>(),
        "operating_area": area,
        "vehicle": {"speed_mps": 50.0, "min_turn_radius_m": 1000.0, "max_turn_angle_deg": 30.0,
                    "step_m": 1000.0, "radar_range_m": 0.0, "safety_margin_m": 0.0}
    }))
    .unwrap();
    request.validate().unwrap().0
}

fn exact(zones: &[Ring], area: Option<&Ring>, a: (f64, f64), b: (f64, f64)) -> Option<f64> {
    let world = world(zones, area, a, b);
    shortest_lethal_free_length(&world, &Point::new(a.0, a.1), &Point::new(b.0, b.1))
}

/// An operating area: the world's box with a notch `depth` deep and `width` wide cut down
/// from the top at `x`, and one cut up from the bottom further east.
fn notched(x: f64, width: f64, depth: f64) -> Ring {
    vec![
        (0.0, 0.0),
        (x + 20e3, 0.0),
        (x + 20e3 + width / 2.0, depth / 2.0),
        (x + 20e3 + width, 0.0),
        (100e3, 0.0),
        (100e3, 60e3),
        (x + width, 60e3),
        (x + width, 60e3 - depth),
        (x, 60e3 - depth),
        (x, 60e3),
        (0.0, 60e3),
    ]
}

fn point_in(zones: &[Ring], area: Option<&Ring>, p: (f64, f64)) -> bool {
    zones
        .iter()
        .all(|z| !inside(z, p) && boundary_distance(z, p) > 1.0)
        && area.is_none_or(|r| inside(r, p) && boundary_distance(r, p) > 1.0)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// Zero to three star-shaped zones (convex or not, overlapping or not) and perhaps a
    /// notched operating area: the exact length is the brute-force one, to a micrometre per
    /// kilometre, and both agree when nothing joins the endpoints.
    #[test]
    fn the_exact_length_round_polygons_is_the_visibility_graph_s(
        stars in prop::collection::vec(
            ((15e3..85e3f64, 10e3..50e3f64), prop::collection::vec((0.1..0.9f64, 2e3..14e3f64), 3..9)),
            0..4),
        notch in prop::option::of((15e3..50e3f64, 3e3..15e3f64, 10e3..50e3f64)),
        a in (1e3..30e3f64, 1e3..59e3f64),
        b in (70e3..99e3f64, 1e3..59e3f64),
    ) {
        let zones: Vec<Ring> = stars.iter().map(|(c, spokes)| star(*c, spokes)).collect();
        let area = notch.map(|(x, width, depth)| notched(x, width, depth));
        prop_assume!(point_in(&zones, area.as_ref(), a) && point_in(&zones, area.as_ref(), b));
        prop_assume!(!zones.is_empty() || area.is_some());
        let ours = exact(&zones, area.as_ref(), a, b);
        let brute = brute_force(&zones, area.as_ref(), a, b);
        match (ours, brute) {
            (Some(x), Some(y)) => prop_assert!((x - y).abs() <= 1e-9 * y, "exact {x} vs brute force {y}"),
            (x, y) => prop_assert_eq!(x, y),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// The improved A*'s heuristic round polygons never overestimates: from points scattered
    /// over the world, it is at most the exact length to the goal, and it is exact at the start.
    #[test]
    fn the_heuristic_round_polygons_is_admissible(
        stars in prop::collection::vec(
            ((15e3..85e3f64, 10e3..50e3f64), prop::collection::vec((0.1..0.9f64, 2e3..14e3f64), 3..9)),
            1..4),
        notch in prop::option::of((15e3..50e3f64, 3e3..15e3f64, 10e3..50e3f64)),
        probes in prop::collection::vec((1e3..99e3f64, 1e3..59e3f64), 20),
    ) {
        let zones: Vec<Ring> = stars.iter().map(|(c, spokes)| star(*c, spokes)).collect();
        let area = notch.map(|(x, width, depth)| notched(x, width, depth));
        let (a, b) = ((2e3, 30e3), (98e3, 30e3));
        prop_assume!(point_in(&zones, area.as_ref(), a) && point_in(&zones, area.as_ref(), b));
        let world = world(&zones, area.as_ref(), a, b);
        let (start, goal) = (Point::new(a.0, a.1), Point::new(b.0, b.1));
        let heuristic = TangentHeuristic::new(&world, &start, &goal).unwrap();
        match (heuristic.shortest_from_start(), brute_force(&zones, area.as_ref(), a, b)) {
            (Some(x), Some(y)) => prop_assert!((x - y).abs() <= 1e-9 * y, "{x} vs {y}"),
            (x, y) => prop_assert_eq!(x, y),
        }
        for p in probes.into_iter().filter(|p| point_in(&zones, area.as_ref(), *p)) {
            let Some(exact) = brute_force(&zones, area.as_ref(), p, b) else { continue };
            if visible(&zones, area.as_ref(), p, b) {
                continue;
            }
            let estimate = heuristic.estimate_hidden(&Point::new(p.0, p.1));
            prop_assert!(estimate <= exact + 1e-6, "{estimate} over the exact {exact} from {p:?}");
        }
    }
}

#[test]
fn the_exact_length_round_the_airport_bends_at_its_convex_corners() {
    // An L across the line from (5, 30) km to (95, 30) km: over its top-left corner, along
    // its top, down the far side.
    let airport = vec![
        (40e3, 20e3),
        (70e3, 20e3),
        (70e3, 32e3),
        (50e3, 32e3),
        (50e3, 45e3),
        (40e3, 45e3),
    ];
    let length = exact(
        std::slice::from_ref(&airport),
        None,
        (5e3, 30e3),
        (95e3, 30e3),
    )
    .unwrap();
    let below = 35e3f64.hypot(10e3) + 30e3 + 25e3f64.hypot(10e3);
    assert!((length - below).abs() < 1e-6, "{length} vs {below}");
}
