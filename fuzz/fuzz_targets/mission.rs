//! Arbitrary small worlds for the APF and the hybrid: a mission built from the bytes (start,
//! goal, known and unknown threats on a 100 km map, some moving; a known and an unknown
//! no-fly zone, moving or windowed) must end with an outcome, never panic, and never report
//! reaching the goal through a lethal circle (a moving one's as it was when passed).
#![no_main]

use libfuzzer_sys::fuzz_target;
use uav_planner::dynamic::mission::MissionOutcome;
use uav_planner::{Mission, simulate};
use uav_planner::model::world::MOVING_ARC_TOLERANCE_M;
use uav_planner::{Algorithm, Detection, Motion, NoFlyZone, Point, Threat};

fn coordinate(b: &[u8]) -> f64 {
    f64::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0 * 100_000.0
}

fuzz_target!(|data: &[u8]| {
    if data.len() < 9 {
        return;
    }
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/scenarios/paper-1.json");
    let text = std::fs::read_to_string(path).expect("scenario");
    let mut mission: Mission = serde_json::from_str(&text).expect("scenario parses");
    mission.plan.bounds.max = Point::new(100_000.0, 100_000.0);
    mission.plan.start = Point::new(coordinate(&data[0..2]), coordinate(&data[2..4]));
    mission.plan.goal = Point::new(coordinate(&data[4..6]), coordinate(&data[6..8]));
    mission.plan.algorithm = if data[8] % 2 == 0 { Algorithm::Astar } else { Algorithm::Apf };
    mission.plan.limits.max_expansions = 20_000;
    mission.plan.limits.timeout_ms = 200;
    let threats: Vec<Threat> = data[9..]
        .chunks_exact(8)
        .take(8)
        .enumerate()
        .map(|(i, c)| Threat {
            id: format!("t{i}"),
            center: Point::new(coordinate(&c[0..2]), coordinate(&c[2..4])),
            r_min_m: 500.0 + f64::from(c[4]) * 30.0,
            r_max_m: 500.0 + f64::from(c[4]) * 30.0 + f64::from(c[5]) * 20.0,
            // Up to about 25 m/s each way; zero bytes keep it still.
            motion: Motion {
                velocity_mps: (c[6] != 0 || c[7] != 0).then(|| {
                    [f64::from(c[6] as i8) * 0.2, f64::from(c[7] as i8) * 0.2]
                }),
                ..Motion::default()
            },
        })
        .collect();
    let (known, unknown) = threats.split_at(threats.len() / 2);
    mission.plan.threats = known.to_vec();
    mission.unknown_threats = unknown.iter().cloned().map(Detection::from).collect();
    // Two squares after the threats' bytes: the first known, the second unknown.
    let zones: Vec<NoFlyZone> = data[9..]
        .chunks_exact(8)
        .skip(8)
        .take(2)
        .enumerate()
        .map(|(i, c)| {
            let (x, y) = (coordinate(&c[0..2]), coordinate(&c[2..4]));
            let half = 300.0 + f64::from(c[4]) * 20.0;
            NoFlyZone {
                id: format!("z{i}"),
                polygon: vec![
                    Point::new(x - half, y - half),
                    Point::new(x + half, y - half),
                    Point::new(x + half, y + half),
                    Point::new(x - half, y + half),
                ],
                floor_m: None,
                ceiling_m: None,
                // Up to about 25 m/s each way, and a ten-minute window from up to 42 min.
                motion: Motion {
                    velocity_mps: (c[5] != 0 || c[6] != 0).then(|| {
                        [f64::from(c[5] as i8) * 0.2, f64::from(c[6] as i8) * 0.2]
                    }),
                    active_from_s: (c[7] != 0).then(|| f64::from(c[7]) * 10.0),
                    active_until_s: (c[7] != 0).then(|| f64::from(c[7]) * 10.0 + 600.0),
                },
            }
        })
        .collect();
    if let Some((known, unknown)) = zones.split_first() {
        mission.plan.no_fly_zones = vec![known.clone()];
        mission.unknown_threats.extend(unknown.iter().cloned().map(Detection::Zone));
    }
    if let Ok(report) = simulate(&mission) {
        if report.outcome == MissionOutcome::ReachesGoal {
            let end = report.flown_route.waypoints.last().expect("a flight has a start");
            assert!((end - mission.plan.goal).norm() <= 1e-3, "ends off the goal");
            // A flight that entered a lethal circle is never reported as reaching the goal.
            let clearance = report.metrics.min_clearance_m;
            // Moving threats are measured on chords of the arcs, on the safe side by at most
            // the chords' bulge.
            let tolerance = 1e-6 + MOVING_ARC_TOLERANCE_M;
            assert!(clearance.is_none_or(|c| c >= -tolerance), "reached the goal through a threat");
        }
    }
});
