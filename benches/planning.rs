//! Planning speed and memory against the `pathfinding` crate's 8-neighbour A* (octile
//! heuristic, nodes in lethal circles blocked) on the same lattice: the four paper scenarios
//! and 20 seeded cluttered worlds (5–40 threats, R_min 0.5–2× the lethal radius) at 1000,
//! 250, 100 and 25 m steps, end to end (`plan`: validation, search, smoothing, the gate), with
//! exposure not costed and costed; two large worlds at 100 m; one replan. Prints, after the
//! timings, the ratio table, each planner's successes against `grid_astar`, and peak heap.
//! Time: the same 100 km corridor with 0, 10 and 100 threats crossing it at 5–20 m/s, and
//! with those threats frozen where they are at t = 0, at 1000 and 250 m steps.
//! Fleet: the corridor with 1, 10 and 100 aircraft already crossing it (their separation
//! zones planned around), and the exact separation test of a route against them.

use criterion::{BenchmarkId, Criterion};
use pathfinding::prelude::astar;
use std::alloc::{GlobalAlloc, Layout, System};
use std::hint::black_box;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;
use uav_planner::Motion;
use uav_planner::dynamic::hybrid::{Pose, ReplanSettings, replan_route};
use uav_planner::model::geometry::{direction, split_along};
use uav_planner::model::path::PathElement;
use uav_planner::model::traffic::{Separation, Track, airborne, first_encounter};
use uav_planner::model::world::Sighting;
use uav_planner::request::validate::{ValidateRequest, validate};
use uav_planner::search::grid_astar::NEIGHBOURS;
use uav_planner::{Algorithm, PlanRequest, Point, Scenario, Threat, World, plan};

/// The system allocator, counting the bytes live and their peak.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is passed on to the system allocator unchanged; only counters move.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let live = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
        PEAK.fetch_max(live, Ordering::Relaxed);
        // SAFETY: the caller's layout is passed on as it came.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        // SAFETY: `ptr` came from `alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Peak heap bytes above what was live before `f` ran.
fn peak_heap<T>(f: impl FnOnce() -> T) -> usize {
    let before = LIVE.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    drop(f());
    PEAK.load(Ordering::Relaxed) - before
}

const STEPS: [f64; 4] = [1000.0, 250.0, 100.0, 25.0];

fn scenario(n: u32) -> PlanRequest {
    let path = format!(
        "{}/examples/scenarios/paper-{n}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut request: PlanRequest =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    request.exposure_weight = 0.0;
    request
}

/// A fixed linear congruential generator's numbers in `[0, 1)`.
fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ 0x2545_f491_4f6c_dd1d;
    move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        #[allow(clippy::cast_precision_loss)]
        let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
        unit
    }
}

/// World `seed` of the cluttered set: 80 km square, corner to corner, 5–40 threats of 2–4 km
/// lethal radius (with the radar range), R_min from 0.5× to 2× the mean lethal radius.
fn cluttered(seed: u64) -> PlanRequest {
    let mut next = uniform(seed);
    let mut request = scenario(1);
    request.bounds.max = Point::new(80_000.0, 80_000.0);
    request.start = Point::new(3000.0, 3000.0);
    request.goal = Point::new(77_000.0, 77_000.0);
    request.vehicle.radar_range_m = 1000.0;
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let count = 5 + (next() * 36.0) as usize;
    let mut threats = Vec::new();
    while threats.len() < count {
        let r_min = 1000.0 + 2000.0 * next();
        let center = Point::new(80_000.0 * next(), 80_000.0 * next());
        let keep_clear = r_min + 1000.0 + 2000.0;
        if (center - request.start).norm() > keep_clear
            && (center - request.goal).norm() > keep_clear
        {
            threats.push(Threat {
                id: format!("t{}", threats.len()),
                center,
                r_min_m: r_min,
                r_max_m: r_min + 1000.0 + 2000.0 * next(),
                motion: Motion::default(),
            });
        }
    }
    request.threats = threats;
    // Mean lethal radius 3 km with the radar range.
    request.vehicle.min_turn_radius_m = 3000.0 * (0.5 + 1.5 * next());
    request
}

/// `count` threats scattered over a `side` metre square, corner to corner.
fn large(side: f64, count: usize) -> PlanRequest {
    let mut next = uniform(7);
    let mut request = scenario(1);
    request.bounds.max = Point::new(side, side);
    request.start = Point::new(10_000.0, 10_000.0);
    request.goal = Point::new(side - 10_000.0, side - 10_000.0);
    request.threats = (0..count)
        .map(|i| {
            let r_min = 2000.0 + 6000.0 * next();
            Threat {
                id: format!("t{i}"),
                center: Point::new(
                    40_000.0 + (side - 80_000.0) * next(),
                    40_000.0 + (side - 80_000.0) * next(),
                ),
                r_min_m: r_min,
                r_max_m: r_min + 3000.0,
                motion: Motion::default(),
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
        world.lethal_circle_at(&p).is_none()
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

/// The paper scenarios and the cluttered worlds, as planned at 1 km.
fn worlds() -> Vec<(String, PlanRequest)> {
    let mut out: Vec<(String, PlanRequest)> = (1..=4)
        .map(|n| (format!("paper-{n}"), scenario(n)))
        .collect();
    out.extend((0..20).map(|seed| (format!("clutter-{seed:02}"), cluttered(seed))));
    out
}

fn at_step(request: &PlanRequest, step: f64, exposure_weight: f64) -> PlanRequest {
    let mut request = request.clone();
    request.vehicle.step_m = step;
    request.exposure_weight = exposure_weight;
    request
}

/// The cases every planner finds a route for, by name.
fn benched(name: &str, request: &PlanRequest) -> bool {
    let ok = plan(request).is_ok();
    if !ok {
        println!("{name}: no route from the improved A*; not timed");
    }
    ok
}

fn bench_static(c: &mut Criterion) {
    let mut group = c.benchmark_group("plan");
    for step in STEPS {
        for (name, base) in worlds() {
            let request = at_step(&base, step, 0.0);
            let id = format!("{name}@{step}m");
            if !benched(&id, &request) {
                continue;
            }
            let (world, _) = request.validate().unwrap();
            group.bench_with_input(BenchmarkId::new("astar", &id), &request, |b, r| {
                b.iter(|| plan(black_box(r)));
            });
            if peer(&world, &request).is_some() {
                group.bench_with_input(BenchmarkId::new("pathfinding", &id), &request, |b, r| {
                    b.iter(|| peer(&world, black_box(r)));
                });
            }
            let costed = at_step(&base, step, 1.0);
            group.bench_with_input(BenchmarkId::new("astar-costed", &id), &costed, |b, r| {
                b.iter(|| plan(black_box(r)));
            });
        }
    }
    group.finish();
}

/// A 100 km × 60 km corridor flown west to east at 50 m/s with `count` threats (lethal
/// 1.5–2 km with the radar range) scattered over its middle, moving at 5–20 m/s in random
/// directions, or `frozen` where they are at t = 0; those near the start or the goal over the
/// flight are left out, so that every case has a route.
fn traffic(count: usize, frozen: bool, step: f64) -> PlanRequest {
    let mut next = uniform(11);
    let mut request = scenario(1);
    request.bounds.max = Point::new(100_000.0, 60_000.0);
    request.start = Point::new(5000.0, 30_000.0);
    request.goal = Point::new(95_000.0, 30_000.0);
    request.start_heading_deg = None;
    request.vehicle.speed_mps = 50.0;
    request.vehicle.radar_range_m = 1000.0;
    request.vehicle.min_turn_radius_m = 1500.0;
    request.vehicle.step_m = step;
    request.threats = Vec::new();
    while request.threats.len() < count {
        let r_min = 500.0 + 500.0 * next();
        let center = Point::new(20_000.0 + 60_000.0 * next(), 5000.0 + 50_000.0 * next());
        let heading = std::f64::consts::TAU * next();
        let speed = 5.0 + 15.0 * next();
        let velocity = [speed * heading.cos(), speed * heading.sin()];
        // Clear of the start and the goal by 5 km over the first hour.
        let clear = |p: &Point| {
            (0..=36).all(|k| {
                let t = f64::from(k) * 100.0;
                let at = center + nalgebra::Vector2::new(velocity[0], velocity[1]) * t;
                (at - p).norm() > 5000.0
            })
        };
        if clear(&request.start) && clear(&request.goal) {
            request.threats.push(Threat {
                id: format!("m{}", request.threats.len()),
                center,
                r_min_m: r_min,
                r_max_m: r_min + 1000.0,
                motion: Motion {
                    velocity_mps: (!frozen).then_some(velocity),
                    ..Motion::default()
                },
            });
        }
    }
    request
}

/// Threat counts and steps of the time benchmark.
const TRAFFIC: [usize; 3] = [0, 10, 100];
const TRAFFIC_STEPS: [f64; 2] = [1000.0, 250.0];

fn bench_traffic(c: &mut Criterion) {
    let mut group = c.benchmark_group("traffic");
    for step in TRAFFIC_STEPS {
        for count in TRAFFIC {
            for (planner, frozen) in [("moving", false), ("frozen", true)] {
                if count == 0 && !frozen {
                    continue;
                }
                let request = traffic(count, frozen, step);
                let id = format!("{count}@{step}m");
                group.bench_with_input(BenchmarkId::new(planner, &id), &request, |b, r| {
                    b.iter(|| plan(black_box(r)));
                });
            }
        }
    }
    group.finish();
}

/// The time benchmark's table: each case's plan time moving and frozen, whether it found a
/// route, and its expansions.
fn traffic_report() {
    println!(
        "\n{:<12} {:>11} {:>8} {:>11} {:>8}",
        "traffic", "frozen", "nodes", "moving", "nodes"
    );
    for step in TRAFFIC_STEPS {
        for count in TRAFFIC {
            let id = format!("{count}@{step}m");
            let cell = |planner: &str, frozen: bool| {
                let time = mean_ns("traffic", planner, &id)
                    .map_or("-".to_owned(), |t| format!("{:.2}ms", t / 1e6));
                let nodes = plan(&traffic(count, frozen, step)).map_or("failed".to_owned(), |p| {
                    p.metrics.expanded_nodes.to_string()
                });
                (time, nodes)
            };
            let (frozen_ms, frozen_nodes) = cell("frozen", true);
            let (moving_ms, moving_nodes) = if count == 0 {
                ("-".to_owned(), "-".to_owned())
            } else {
                cell("moving", false)
            };
            println!(
                "{id:<12} {frozen_ms:>11} {frozen_nodes:>8} {moving_ms:>11} {moving_nodes:>8}"
            );
        }
    }
}

fn bench_large(c: &mut Criterion) {
    let mut group = c.benchmark_group("large");
    for (name, request) in [
        (
            "1000km-300@100m",
            at_step(&large(1_000_000.0, 300), 100.0, 0.0),
        ),
        (
            "2000km-1000@100m",
            at_step(&large(2_000_000.0, 1000), 100.0, 0.0),
        ),
    ] {
        match plan(&request) {
            Ok(_) => group.bench_with_input(BenchmarkId::new("astar", name), &request, |b, r| {
                b.iter(|| plan(black_box(r)));
            }),
            Err(e) => {
                println!("large {name}: {} ({e})", e.code());
                continue;
            }
        };
    }
    group.finish();
}

/// A replan as in flight: the aircraft a third of the way along its static route senses a
/// new threat centred on the route 8.5 km ahead.
fn sensing_event(request: &PlanRequest) -> (World, Vec<Point>, Pose, Vec<Sighting>) {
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
        time_s: 0.0,
    };
    let threat = Threat {
        id: "sensed".into(),
        center,
        r_min_m: 4000.0,
        r_max_m: 7000.0,
        motion: Motion::default(),
    };
    (world, route, pose, vec![Sighting::Threat(threat)])
}

fn bench_replan(c: &mut Criterion) {
    let mut group = c.benchmark_group("replan");
    let cases = (1..=4)
        .map(|n| (format!("paper-{n}@1000m"), scenario(n)))
        .chain([("large-300@1000m".to_owned(), large(1_000_000.0, 300))]);
    for (name, request) in cases {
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
fn mean_ns(group: &str, planner: &str, case: &str) -> Option<f64> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target/criterion")
        .join(group)
        .join(planner)
        .join(case);
    let text = std::fs::read_to_string(dir.join("new/estimates.json")).ok()?;
    let json: serde_json::Value = serde_json::from_str(&text).ok()?;
    json["mean"]["point_estimate"].as_f64()
}

fn report() {
    println!(
        "\n{:<24} {:>11} {:>11} {:>8} {:>11} {:>8}",
        "case", "astar", "pathfinding", "ratio", "costed", "c/w0"
    );
    for step in STEPS {
        for (name, _) in worlds() {
            let id = format!("{name}@{step}m");
            let ours = mean_ns("plan", "astar", &id);
            let theirs = mean_ns("plan", "pathfinding", &id);
            let costed = mean_ns("plan", "astar-costed", &id);
            let ms = |t: Option<f64>| t.map_or("-".to_owned(), |t| format!("{:.3}ms", t / 1e6));
            let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
                (Some(a), Some(b)) => format!("{:.1}x", a / b),
                _ => "-".to_owned(),
            };
            println!(
                "{id:<24} {:>11} {:>11} {:>8} {:>11} {:>8}",
                ms(ours),
                ms(theirs),
                ratio(theirs, ours),
                ms(costed),
                ratio(costed, ours)
            );
        }
    }
    for name in ["1000km-300@100m", "2000km-1000@100m"] {
        if let Some(t) = mean_ns("large", "astar", name) {
            println!("{name:<24} {:>9.3}ms", t / 1e6);
        }
    }
}

/// Routes found by the improved A* and by the grid baseline over every world and step (a
/// world where the grid's route passes the gate and ours fails is named), and the peak heap
/// of one plan at 100 m against the peer's.
fn successes_and_memory() {
    let (mut ours, mut grid, mut missed) = (0, 0, Vec::new());
    let mut heap = Vec::new();
    for step in STEPS {
        for (name, base) in worlds() {
            let request = at_step(&base, step, 0.0);
            let mine = plan(&request).is_ok();
            let baseline = plan(&PlanRequest {
                algorithm: Algorithm::GridAstar,
                ..request.clone()
            })
            .is_ok();
            ours += usize::from(mine);
            grid += usize::from(baseline);
            if baseline && !mine {
                missed.push(format!("{name}@{step}m"));
            }
            if (step - 100.0).abs() < 1e-9 {
                let (world, _) = request.validate().unwrap();
                let mine = peak_heap(|| plan(&request));
                let theirs = peak_heap(|| peer(&world, &request));
                heap.push((name, mine, theirs));
            }
        }
    }
    println!("\nroutes: improved A* {ours}, grid_astar {grid}; grid only: {missed:?}");
    println!("\npeak heap per plan at 100 m (KiB): case, improved A*, pathfinding");
    for (name, mine, theirs) in heap {
        println!("{name:<24} {:>9} {:>9}", mine / 1024, theirs / 1024);
    }
}

/// Aircraft counts of the fleet benchmark.
const FLEET: [usize; 3] = [1, 10, 100];

/// The separation the fleet benchmark keeps (the service's defaults).
const SEPARATION: Separation = Separation {
    distance_m: 1000.0,
    time_s: 30.0,
};

/// `count` aircraft flying straight across the time benchmark's corridor, north or south at
/// 40–80 m/s, departing over the half hour around the corridor's own departure, crossing it
/// 15–85 km along (clear of its start and goal).
fn fleet(count: usize) -> Vec<Track> {
    let mut next = uniform(23);
    (0..count)
        .map(|k| {
            let (x0, x1) = (15_000.0 + 70_000.0 * next(), 15_000.0 + 70_000.0 * next());
            let (y0, y1) = if next() < 0.5 {
                (0.0, 60_000.0)
            } else {
                (60_000.0, 0.0)
            };
            let path = [PathElement::Line {
                start: Point::new(x0, y0),
                end: Point::new(x1, y1),
            }];
            Track::flown(
                &format!("uav{k}"),
                &path,
                -600.0 + 1800.0 * next(),
                40.0 + 40.0 * next(),
            )
        })
        .collect()
}

/// The corridor, planned among `tracks`.
fn among(tracks: &[Track]) -> Scenario {
    let request = traffic(0, true, 1000.0);
    let avoided: Vec<(&Track, Separation)> = tracks.iter().map(|t| (t, SEPARATION)).collect();
    let others = std::sync::Arc::new(airborne(&avoided, (0.0, f64::INFINITY)));
    Scenario::new(&request)
        .unwrap()
        .with_traffic(&others)
        .into_owned()
}

fn bench_fleet(c: &mut Criterion) {
    let mut group = c.benchmark_group("fleet");
    for count in FLEET {
        let tracks = fleet(count);
        let scenario = among(&tracks);
        group.bench_with_input(BenchmarkId::new("plan", count), &scenario, |b, s| {
            b.iter(|| black_box(s).plan());
        });
        let Ok(planned) = scenario.plan() else {
            continue;
        };
        let mine = Track::flown("me", &planned.route.path, 0.0, 50.0);
        group.bench_with_input(
            BenchmarkId::new("conflicts", count),
            &tracks,
            |b, tracks| {
                b.iter(|| {
                    tracks
                        .iter()
                        .filter(|t| first_encounter(&mine, t, &SEPARATION).is_some())
                        .count()
                });
            },
        );
    }
    group.finish();
}

/// The fleet table: plan time, nodes, the others' pieces and the separation test's time per
/// count.
fn fleet_report() {
    println!(
        "\n{:<10} {:>7} {:>11} {:>8} {:>11} {:>10}",
        "aircraft", "pieces", "plan", "nodes", "conflicts", "detour"
    );
    let direct = traffic(0, true, 1000.0);
    let straight = plan(&direct).map_or(f64::NAN, |p| p.metrics.length_m);
    for count in FLEET {
        let scenario = among(&fleet(count));
        let ms = |planner: &str| {
            mean_ns("fleet", planner, &count.to_string())
                .map_or("-".to_owned(), |t| format!("{:.2}ms", t / 1e6))
        };
        let (nodes, detour) = scenario
            .plan()
            .map_or(("failed".to_owned(), "-".to_owned()), |p| {
                (
                    p.metrics.expanded_nodes.to_string(),
                    format!("{:.0}m", p.metrics.length_m - straight),
                )
            });
        println!(
            "{count:<10} {:>7} {:>11} {nodes:>8} {:>11} {detour:>10}",
            scenario.world.traffic.len(),
            ms("plan"),
            ms("conflicts")
        );
    }
}

/// What the certificate costs: each paper scenario's route certified (against planning it),
/// and a 500-item mission among 50 zones validated.
fn bench_certificate(c: &mut Criterion) {
    let mut group = c.benchmark_group("certificate");
    for n in 1..=4 {
        let request = scenario(n);
        let Ok(planned) = plan(&request) else {
            continue;
        };
        let (world, _) = request.validate().unwrap();
        let route = planned.route;
        group.bench_with_input(
            BenchmarkId::new("certify", format!("paper-{n}")),
            &route,
            |b, r| {
                b.iter(|| black_box(r.clone()).certified(&world));
            },
        );
        group.bench_with_input(
            BenchmarkId::new("plan", format!("paper-{n}")),
            &request,
            |b, r| {
                b.iter(|| plan(black_box(r)));
            },
        );
    }
    let mission = validation_mission();
    group.bench_with_input(
        BenchmarkId::new("validate", "500-items-50-zones"),
        &mission,
        |b, m| {
            b.iter(|| validate(black_box(m)));
        },
    );
    group.finish();
}

/// A 500-item fixed-wing mission zig-zagging across a 100 km square among 50 square zones
/// (a few of which it crosses).
fn validation_mission() -> ValidateRequest {
    let mut next = uniform(30);
    let zones: Vec<serde_json::Value> = (0..50)
        .map(|k| {
            let (x, y) = (5_000.0 + 90_000.0 * next(), 5_000.0 + 90_000.0 * next());
            let half = 300.0 + 1500.0 * next();
            serde_json::json!({"id": format!("z{k}"), "polygon": [[x - half, y - half], [x + half, y - half], [x + half, y + half], [x - half, y + half]]})
        })
        .collect();
    let line: Vec<[f64; 2]> = (0..500)
        .map(|k| {
            let row = f64::from(k / 10);
            let across = f64::from(k % 10) * 9_000.0 + 5_000.0;
            let x = if (k / 10) % 2 == 0 {
                across
            } else {
                100_000.0 - across
            };
            [x, 2_000.0 + row * 1_900.0]
        })
        .collect();
    serde_json::from_value(serde_json::json!({
        "bounds": {"min": [0.0, 0.0], "max": [100_000.0, 100_000.0]},
        "vehicle": {"speed_mps": 25.0, "min_turn_radius_m": 300.0, "max_turn_angle_deg": 30.0,
                    "step_m": 100.0, "radar_range_m": 0.0},
        "no_fly_zones": zones,
        "geojson": {"type": "LineString", "coordinates": line},
    }))
    .unwrap()
}

fn main() {
    let mut criterion = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .configure_from_args();
    bench_static(&mut criterion);
    bench_large(&mut criterion);
    bench_replan(&mut criterion);
    bench_traffic(&mut criterion);
    bench_fleet(&mut criterion);
    bench_certificate(&mut criterion);
    criterion.final_summary();
    report();
    traffic_report();
    fleet_report();
    successes_and_memory();
}
