//! Planning speed. Static: the improved A* against the `pathfinding` crate's 8-neighbour A*
//! on the same world and resolution, on the paper scenarios at 1 km and 100 m steps and on a
//! 1000 km world with 300 threats; prints the peer/ours time ratio per case at the end.
//! Dynamic: one replan (new threat sensed 8.5 km ahead, detour, splice) on the same worlds.

use criterion::{BenchmarkId, Criterion};
use pathfinding::prelude::astar;
use std::hint::black_box;
use std::path::Path;
use uav_planner::dynamic::hybrid::{Pose, ReplanSettings, replan_route};
use uav_planner::model::geometry::{direction, split_along};
use uav_planner::search::grid_astar::NEIGHBOURS;
use uav_planner::{PlanRequest, Point, Threat, World, plan};

fn scenario(n: u32, step: f64) -> PlanRequest {
    let path = format!(
        "{}/examples/scenarios/paper-{n}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut request: PlanRequest =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    request.vehicle.step_m = step;
    request.exposure_weight = 0.0;
    request
}

/// 300 threats scattered by a fixed linear congruential generator over 1000 km × 1000 km.
fn large_world() -> PlanRequest {
    let mut request = scenario(1, 1000.0);
    request.bounds.max = Point::new(1_000_000.0, 1_000_000.0);
    request.start = Point::new(10_000.0, 10_000.0);
    request.goal = Point::new(990_000.0, 990_000.0);
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1);
        #[allow(clippy::cast_precision_loss)]
        let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
        unit
    };
    request.threats = (0..300)
        .map(|i| {
            let r_min = 2000.0 + 6000.0 * next();
            Threat {
                id: format!("t{i}"),
                center: Point::new(40_000.0 + 920_000.0 * next(), 40_000.0 + 920_000.0 * next()),
                r_min_m: r_min,
                r_max_m: r_min + 3000.0,
            }
        })
        .collect();
    request
}

/// The peer: `pathfinding::astar` over the lattice of `step_m` spacing, nodes inside a lethal
/// circle blocked, integer costs in millimetres, octile heuristic.
fn peer(world: &World, request: &PlanRequest) -> Option<u64> {
    let step = world.vehicle.step_m;
    let (w, h) = world.bounds.size();
    #[allow(clippy::cast_possible_truncation)]
    let (nx, ny) = ((w / step) as i64, (h / step) as i64);
    let cell = |p: &Point| {
        #[allow(clippy::cast_possible_truncation)]
        let c = (
            ((p.x - world.bounds.min.x) / step).round() as i64,
            ((p.y - world.bounds.min.y) / step).round() as i64,
        );
        c
    };
    #[allow(clippy::cast_precision_loss)]
    let free = |(i, j): (i64, i64)| {
        let p = Point::new(
            world.bounds.min.x + i as f64 * step,
            world.bounds.min.y + j as f64 * step,
        );
        world.lethal_zone_at(&p).is_none()
    };
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let (straight, diagonal) = ((step * 1000.0) as u64, (step * 1414.2136) as u64);
    let goal = cell(&request.goal);
    let result = astar(
        &cell(&request.start),
        |&(i, j)| {
            let mut out = Vec::with_capacity(8);
            for (di, dj) in NEIGHBOURS {
                let n = (i + di, j + dj);
                if (0..=nx).contains(&n.0) && (0..=ny).contains(&n.1) && free(n) {
                    out.push((
                        n,
                        if di != 0 && dj != 0 {
                            diagonal
                        } else {
                            straight
                        },
                    ));
                }
            }
            out
        },
        |&(i, j)| {
            let (dx, dy) = ((i - goal.0).unsigned_abs(), (j - goal.1).unsigned_abs());
            let (lo, hi) = (dx.min(dy), dx.max(dy));
            lo * diagonal + (hi - lo) * straight
        },
        |&n| n == goal,
    );
    result.map(|(_, cost)| cost)
}

fn cases() -> Vec<(String, PlanRequest)> {
    let mut out = Vec::new();
    for step in [1000.0, 100.0] {
        for n in 1..=4 {
            out.push((format!("paper-{n}@{step}m"), scenario(n, step)));
        }
    }
    out.push(("large-300@1000m".to_owned(), large_world()));
    out
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("plan");
    group.sample_size(20);
    for (name, request) in cases() {
        let (world, _) = request.validate().unwrap();
        assert!(plan(&request).is_ok(), "{name}: our planner fails");
        assert!(peer(&world, &request).is_some(), "{name}: the peer fails");
        group.bench_with_input(BenchmarkId::new("astar", &name), &request, |b, r| {
            b.iter(|| plan(black_box(r)).unwrap());
        });
        group.bench_with_input(BenchmarkId::new("pathfinding", &name), &request, |b, r| {
            b.iter(|| peer(&world, black_box(r)).unwrap());
        });
    }
    group.finish();
}

/// A replan as in flight: the aircraft a third of the way along its static route senses a
/// new threat centred on the route 8.5 km ahead.
fn sensing_event(request: &PlanRequest) -> (World, Vec<Point>, Pose, Vec<Threat>) {
    let (world, _) = request.validate().unwrap();
    let route = plan(request).unwrap().route.waypoints;
    let total: f64 = route.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    let (position, onward) = split_along(&route, total / 3.0);
    let heading = direction(&onward[0], &onward[1]);
    let (center, _) = split_along(&route, total / 3.0 + 8500.0);
    let pose = Pose {
        position,
        heading: Some(heading),
        turn_remaining_m: 0.0,
    };
    let threat = Threat {
        id: "sensed".into(),
        center,
        r_min_m: 4000.0,
        r_max_m: 7000.0,
    };
    (world, route, pose, vec![threat])
}

fn bench_replan(c: &mut Criterion) {
    let mut group = c.benchmark_group("replan");
    group.sample_size(30);
    for (name, request) in cases().into_iter().filter(|(n, _)| n.ends_with("@1000m")) {
        let (world, route, pose, sensed) = sensing_event(&request);
        let settings = ReplanSettings {
            apf: request.apf,
            exposure_weight: request.exposure_weight,
            limits: request.limits,
        };
        let once = replan_route(&world, &route, &pose, &sensed, &settings).unwrap();
        let method = once.detour.map(|d| format!("{:?}", d.method));
        println!("replan {name}: detour {method:?}");
        group.bench_function(BenchmarkId::new("hybrid", &name), |b| {
            b.iter(|| replan_route(&world, &route, black_box(&pose), &sensed, &settings).unwrap());
        });
    }
    group.finish();
}

/// Mean time of a finished benchmark, nanoseconds, from criterion's saved estimates.
fn mean_ns(dir: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(dir.join("new/estimates.json")).ok()?;
    let json: serde_json::Value = serde_json::from_str(&text).ok()?;
    json["mean"]["point_estimate"].as_f64()
}

fn report() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/criterion/plan");
    println!(
        "\n{:<20} {:>12} {:>14} {:>8}",
        "case", "astar", "pathfinding", "ratio"
    );
    for (name, _) in cases() {
        if let (Some(ours), Some(theirs)) = (
            mean_ns(&root.join("astar").join(&name)),
            mean_ns(&root.join("pathfinding").join(&name)),
        ) {
            println!(
                "{name:<20} {:>10.3}ms {:>12.3}ms {:>7.1}x",
                ours / 1e6,
                theirs / 1e6,
                theirs / ours
            );
        }
    }
}

fn main() {
    let mut criterion = Criterion::default().configure_from_args();
    bench(&mut criterion);
    bench_replan(&mut criterion);
    criterion.final_summary();
    report();
}
