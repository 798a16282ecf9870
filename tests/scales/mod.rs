//! Missions at a vehicle's scale for the detour tests and the `detour_scales` example: one
//! unknown threat across a straight static route, with room to turn away once it is sensed.
//! Sizes are in the vehicle's effective turn radius, so every setting meets the same problem.

use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::TestRunner;
use uav_planner::Motion;
use uav_planner::{Detection, Mission, Point, Threat};

/// The (step_m, min_turn_radius_m) settings the hybrid must detour with the field at.
pub const SETTINGS: [(f64, f64); 6] = [
    (1000.0, 2000.0),
    (250.0, 2000.0),
    (100.0, 2000.0),
    (1000.0, 6000.0),
    (3000.0, 2000.0),
    (100.0, 200.0),
];

/// The paper's per-step turn limit.
const MAX_TURN_ANGLE_DEG: f64 = 30.0;

/// The radius the discrete flight turns at: `R_min`, or wider when φmax binds.
#[must_use]
pub fn effective_turn_radius(step_m: f64, min_turn_radius_m: f64) -> f64 {
    let per_step = MAX_TURN_ANGLE_DEG
        .to_radians()
        .min(2.0 * (step_m / (2.0 * min_turn_radius_m)).atan());
    min_turn_radius_m.max(step_m / per_step)
}

/// Missions for `(step_m, min_turn_radius_m)`, in units `u` of the larger of the step and the
/// effective turn radius: a straight static route 40u long, an unknown threat with lethal
/// radius 1.5–3u (plus a radar range of u) centred on the route's middle fifth within half
/// its lethal radius of the line, sensed 2.5–4u before its lethal circle; and two known
/// threats of the same kind on one side, 1–6u clear of the route's exposure, that shape the
/// field, so that the other side is always open.
pub fn missions(step_m: f64, min_turn_radius_m: f64) -> impl Strategy<Value = Mission> {
    let u = effective_turn_radius(step_m, min_turn_radius_m).max(step_m);
    let known = (0.15..0.85f64, 1.0..6.0f64, 1.5..3.0f64, 2.5..4.0f64);
    (
        (
            -5.0..5.0f64,
            0.4..0.6f64,
            -0.5..0.5f64,
            1.5..3.0f64,
            2.5..4.0f64,
        ),
        [known.clone(), known],
        prop::bool::ANY,
    )
        .prop_map(
            move |((goal_y, along, across, lethal, band), known, left)| {
                let start = Point::new(0.0, 0.0);
                let goal = Point::new(40.0 * u, goal_y * u);
                let line = goal - start;
                let normal = nalgebra::Vector2::new(-line.y, line.x) / line.norm();
                let radar = u;
                let r_min_m = lethal * u;
                let center = start + line * along + normal * (across * (radar + r_min_m));
                let side = if left { 1.0 } else { -1.0 };
                let threats: Vec<Threat> = known
                    .iter()
                    .enumerate()
                    .map(|(i, &(along, clear, lethal, band))| {
                        let (r_min_m, r_max_m) = (lethal * u, (lethal + band) * u);
                        let offset = radar + r_max_m + clear * u;
                        Threat {
                            id: format!("known-{i}"),
                            center: start + line * along + normal * (side * offset),
                            r_min_m,
                            r_max_m,
                            motion: Motion::default(),
                        }
                    })
                    .collect();
                let request = serde_json::json!({
                    "bounds": { "min": [-10.0 * u, -25.0 * u], "max": [50.0 * u, 25.0 * u] },
                    "start": [start.x, start.y],
                    "start_heading_deg": 90.0 - line.y.atan2(line.x).to_degrees(),
                    "goal": [goal.x, goal.y],
                    "vehicle": {
                        "speed_mps": 50.0,
                        "min_turn_radius_m": min_turn_radius_m,
                        "max_turn_angle_deg": MAX_TURN_ANGLE_DEG,
                        "step_m": step_m,
                        "radar_range_m": radar,
                    },
                    "threats": threats,
                    "limits": { "timeout_ms": 600_000 },
                });
                let mut mission = Mission {
                    plan: serde_json::from_value(request).expect("a valid request"),
                    unknown_threats: Vec::new(),
                };
                mission.unknown_threats.push(Detection::Threat(Threat {
                    id: "across".into(),
                    center,
                    r_min_m,
                    r_max_m: r_min_m + band * u,
                    motion: Motion::default(),
                }));
                mission
            },
        )
}

/// `count` missions for a setting, the same on every run.
#[must_use]
pub fn sample(step_m: f64, min_turn_radius_m: f64, count: usize) -> Vec<Mission> {
    let strategy = missions(step_m, min_turn_radius_m);
    let mut runner = TestRunner::deterministic();
    (0..count)
        .map(|_| strategy.new_tree(&mut runner).expect("a mission").current())
        .collect()
}
