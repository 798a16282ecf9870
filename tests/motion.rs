//! Time and moving threats, judged from outside: routes among threats that cross the
//! aircraft's way head-on, from behind and at right angles, a corridor closed for a window,
//! replans and missions with moving detections — every route checked in space-time by the
//! independent checker (each sample against every threat where it is at that sample's time).

use proptest::prelude::*;
use serde_json::{Value, json};
use uav_planner::dynamic::mission::{MissionEvent, MissionOutcome};
use uav_planner::{Detection, Mission, PlanRequest, PoseReport, Scenario, plan, replan, simulate};

mod checker;

/// 100 km × 60 km, from the west edge to the east edge along y = 30 km at 50 m/s (about
/// 1800 s), radar range 1 km.
fn corridor_request(threats: &Value) -> Value {
    json!({
        "bounds": {"min": [0.0, 0.0], "max": [100_000.0, 60_000.0]},
        "start": [5000.0, 30_000.0],
        "goal": [95_000.0, 30_000.0],
        "vehicle": {
            "speed_mps": 50.0, "min_turn_radius_m": 1500.0, "max_turn_angle_deg": 30.0,
            "step_m": 1000.0, "radar_range_m": 1000.0, "safety_margin_m": 100.0
        },
        "threats": threats,
        "limits": {"max_expansions": 500_000, "timeout_ms": 600_000}
    })
}

fn request(value: &Value) -> PlanRequest {
    serde_json::from_value(value.clone()).unwrap()
}

/// Plans `value` and checks the answer in space-time; returns the route as JSON.
fn planned_and_checked(value: &Value) -> Value {
    let answer = plan(&request(value)).unwrap_or_else(|e| panic!("{e} for {value}"));
    let route = serde_json::to_value(&answer.route).unwrap();
    checker::check_route(&route, &checker::expect_for(value))
        .unwrap_or_else(|e| panic!("unsafe route: {e}\n{value}\n{route}"));
    route
}

/// The straight route from start to goal, as the contract writes routes.
fn straight_route(value: &Value) -> Value {
    let (start, goal) = (&value["start"], &value["goal"]);
    let length = (goal[0].as_f64().unwrap() - start[0].as_f64().unwrap())
        .hypot(goal[1].as_f64().unwrap() - start[1].as_f64().unwrap());
    json!({
        "waypoints": [start, goal],
        "path": [{"kind": "line", "start": start, "end": goal}],
        "eta_s": [0.0, length / value["vehicle"]["speed_mps"].as_f64().unwrap()],
    })
}

/// How a threat comes at the aircraft.
#[derive(Debug, Clone, Copy)]
enum Crossing {
    /// From ahead, towards it along the route.
    HeadOn,
    /// From behind it along the route, slower.
    Overtaken,
    /// Across the route at right angles.
    RightAngles,
}

/// A threat (lethal 2 km, detection 3 km, plus the radar range) that meets the straight
/// route's aircraft at `meet_s` seconds, coming as `crossing` at `speed` m/s, from `side`
/// (±1) for a crossing one.
fn crossing_threat(id: &str, crossing: Crossing, meet_s: f64, speed: f64, side: f64) -> Value {
    // The aircraft on the straight route at the meeting.
    let (x, y) = (5000.0 + 50.0 * meet_s, 30_000.0);
    let (vx, vy) = match crossing {
        Crossing::HeadOn => (-speed, 0.0),
        Crossing::Overtaken => (speed, 0.0),
        Crossing::RightAngles => (0.0, side * speed),
    };
    json!({
        "id": id, "center": [x - vx * meet_s, y - vy * meet_s],
        "r_min_m": 2000.0, "r_max_m": 3000.0, "velocity_mps": [vx, vy]
    })
}

fn crossing() -> impl Strategy<Value = Crossing> {
    prop_oneof![
        Just(Crossing::HeadOn),
        Just(Crossing::Overtaken),
        Just(Crossing::RightAngles)
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// One to three threats built to meet the straight route's aircraft: the straight route
    /// is lethal in space-time (the checker says so), and the plan, required to succeed
    /// (the map leaves 20 km of room either side), is clear of each where it is when passed.
    #[test]
    fn routes_miss_threats_that_cross_them_head_on_from_behind_and_at_right_angles(
        threats in prop::collection::vec(
            (crossing(), 300.0..1200.0f64, 5.0..25.0f64, prop::bool::ANY),
            1..=3,
        )
    ) {
        // Meetings at least 400 s apart, so that each threat crosses the route on its own.
        let mut meetings: Vec<f64> = Vec::new();
        let list: Vec<Value> = threats
            .iter()
            .enumerate()
            .filter(|(_, (_, meet, _, _))| {
                let apart = meetings.iter().all(|m| (m - meet).abs() >= 400.0);
                if apart {
                    meetings.push(*meet);
                }
                apart
            })
            .map(|(i, &(kind, meet, speed, left))| {
                let side = if left { 1.0 } else { -1.0 };
                crossing_threat(&format!("m{i}"), kind, meet, speed, side)
            })
            .collect();
        let value = corridor_request(&json!(list));
        let expect = checker::expect_for(&value);
        prop_assert!(checker::check_route(&straight_route(&value), &expect).is_err());
        planned_and_checked(&value);
    }
}

#[test]
fn a_threat_that_a_static_plan_would_meet_is_avoided_by_the_time_aware_plan() {
    // A threat 20 km north of the route's middle comes south at 20 m/s: it reaches the
    // route at 1000 s, as the aircraft gets there. Where it is at t = 0 the route is clear.
    let moving = crossing_threat("convoy", Crossing::RightAngles, 1000.0, 20.0, -1.0);
    let value = corridor_request(&json!([moving]));
    let mut frozen = value.clone();
    frozen["threats"][0]
        .as_object_mut()
        .unwrap()
        .remove("velocity_mps");
    let frozen_route = planned_and_checked(&frozen);
    let expect = checker::expect_for(&value);
    let met = checker::check_route(&frozen_route, &expect).unwrap_err();
    assert!(met.contains("t = "), "{met}");
    planned_and_checked(&value);
    // The grid baseline plans as if nothing moved; the safety gate refuses its route,
    // saying which threat it meets, when and where.
    let mut grid = value.clone();
    grid["algorithm"] = json!("grid_astar");
    let refusal = plan(&request(&grid)).unwrap_err();
    assert_eq!(refusal.code(), "no_route", "{refusal}");
    let said = refusal.to_string();
    assert!(said.contains("meets convoy at t = "), "{said}");
    // A threat that sits on the goal from before the aircraft can get there and stays
    // makes the goal unreachable, refused at once.
    let mut on_goal = value.clone();
    on_goal["threats"][0] = json!({
        "id": "blocker", "center": [95_000.0, 30_000.0], "r_min_m": 2000.0,
        "r_max_m": 3000.0, "active_from_s": 1500.0
    });
    let refusal = plan(&request(&on_goal)).unwrap_err();
    assert_eq!(refusal.code(), "goal_in_threat", "{refusal}");
}

/// A wall of static threats and zones across the map with a 6 km gap at the route's line
/// and gaps at the map's edges, and a zone plugging the middle gap from t = 0 until
/// `until_s` (`None`: for ever).
fn gap_plugged_until(until_s: Option<f64>) -> Value {
    let mut threats = Vec::new();
    for (i, y) in [8000.0, 16_000.0, 44_000.0, 52_000.0].iter().enumerate() {
        threats.push(json!({
            "id": format!("wall{i}"), "center": [50_000.0, y], "r_min_m": 4500.0, "r_max_m": 4500.0
        }));
    }
    let mut value = corridor_request(&json!(threats));
    value["vehicle"]["radar_range_m"] = json!(0.0);
    value["vehicle"]["safety_margin_m"] = json!(0.0);
    // The walls (overlapping circles) leave gaps at y 20.5–39.5 km (the way through) and
    // 3.5 km wide at the map's edges; zones close the way through except its middle 6 km,
    // and the plug fills that.
    value["no_fly_zones"] = json!([
        {"id": "south", "polygon": [[49_000.0, 20_000.0], [51_000.0, 20_000.0], [51_000.0, 27_000.0], [49_000.0, 27_000.0]]},
        {"id": "north", "polygon": [[49_000.0, 33_000.0], [51_000.0, 33_000.0], [51_000.0, 40_000.0], [49_000.0, 40_000.0]]}
    ]);
    let mut plug = json!({
        "id": "plug", "polygon": [[49_000.0, 26_900.0], [51_000.0, 26_900.0], [51_000.0, 33_100.0], [49_000.0, 33_100.0]]
    });
    if let Some(until) = until_s {
        plug["active_until_s"] = json!(until);
    }
    value["no_fly_zones"].as_array_mut().unwrap().push(plug);
    value
}

/// A route's flown length, from its times at 50 m/s.
fn length(route: &Value) -> f64 {
    let eta = route["eta_s"].as_array().unwrap();
    (eta.last().unwrap().as_f64().unwrap() - eta[0].as_f64().unwrap()) * 50.0
}

/// Whether a route goes round the walls (through a gap at a map edge).
fn round_the_walls(route: &Value) -> bool {
    route["waypoints"].as_array().unwrap().iter().any(|p| {
        let y = p[1].as_f64().unwrap();
        !(3500.0..=56_500.0).contains(&y)
    })
}

#[test]
fn a_corridor_closed_for_a_window_is_waited_out_or_gone_round_whichever_is_shorter() {
    // The aircraft reaches the gap (x = 49 km) after 880 s on the straight line; the way
    // round, through a gap at a map edge, is about 16 km longer.
    let direct = 90_000.0;
    // Closed until 600 s: open when the aircraft gets there, straight through.
    let open = planned_and_checked(&gap_plugged_until(Some(600.0)));
    assert!(length(&open) < direct * 1.001, "{}", length(&open));
    // Closed until 940 s: a minute late on the straight line; flying 3 km further before
    // the gap waits that minute out, far less than the way round.
    let waited = planned_and_checked(&gap_plugged_until(Some(940.0)));
    let waited_length = length(&waited);
    assert!(
        waited_length > direct + 2900.0 && waited_length < direct + 10_000.0,
        "{waited_length}"
    );
    assert!(!round_the_walls(&waited));
    // Closed until 1500 s: waiting would cost 31 km, the way round is shorter.
    for until in [Some(1500.0), None] {
        let round = planned_and_checked(&gap_plugged_until(until));
        assert!(round_the_walls(&round), "{until:?}: {}", length(&round));
        assert!(length(&round) < direct + 25_000.0, "{}", length(&round));
    }
}

/// A 100 km × 40 km corridor flown west to east along its middle at 50 m/s, with a wall
/// 2 km thick and `height` long across it (centred `offset` off the route's line, so that one
/// side leaves at least 5 km of room), at `x`, closed from `from_s` for `for_s` seconds.
fn windowed_wall(x: f64, height: f64, offset: f64, from_s: f64, for_s: f64) -> Value {
    let (low, high) = (
        20_000.0 + offset - height / 2.0,
        20_000.0 + offset + height / 2.0,
    );
    json!({
        "bounds": {"min": [0.0, 0.0], "max": [100_000.0, 40_000.0]},
        "start": [1000.0, 20_000.0], "start_heading_deg": 90.0, "goal": [99_000.0, 20_000.0],
        "vehicle": {"speed_mps": 50.0, "min_turn_radius_m": 2000.0, "max_turn_angle_deg": 30.0,
                    "step_m": 1000.0, "radar_range_m": 0.0},
        "threats": [],
        "no_fly_zones": [{"id": "wall", "active_from_s": from_s, "active_until_s": from_s + for_s,
                          "polygon": [[x, low], [x + 2000.0, low], [x + 2000.0, high], [x, high]]}],
        // The default expansion budget; the time is the debug build's, not the service's.
        "limits": {"max_expansions": 500_000, "timeout_ms": 600_000},
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// A wall across a wide corridor, closed for a window around when the aircraft gets
    /// there, is gone round or waited out: the plan must succeed within the default
    /// expansion budget, and the independent checker finds it clear of the wall whenever
    /// the wall is there. (Before, a 9 km wall closed from 375 s to 834 s with 15 km of
    /// room each side was refused with `search_budget_exceeded`.)
    #[test]
    fn a_wall_closed_for_a_window_is_gone_round_or_waited_out(
        x in 10_000.0..85_000.0f64,
        height in 4000.0..30_000.0f64,
        offset in -5000.0..5000.0f64,
        early in -400.0..200.0f64,
        for_s in 100.0..2000.0f64,
    ) {
        // Room: at least 5 km on one side of the wall.
        let height = height.min(35_000.0 - 2.0 * offset.abs());
        let arrival = (x - 1000.0) / 50.0;
        let value = windowed_wall(x, height, offset, (arrival + early).max(0.0), for_s);
        let expect = checker::expect_for(&value);
        let answer = plan(&request(&value)).unwrap_or_else(|e| panic!("{e} for {value}"));
        prop_assert!(answer.metrics.expanded_nodes <= 500_000);
        let route = serde_json::to_value(&answer.route).unwrap();
        prop_assert!(checker::check_route(&route, &expect).is_ok(), "{route}");
    }
}

/// The straight mission with a route planned before take-off, the pose a third of the way.
fn pose_at(x: f64, time_s: f64) -> PoseReport {
    serde_json::from_value(
        json!({"position": [x, 30_000.0], "heading_deg": 90.0, "time_s": time_s}),
    )
    .unwrap()
}

#[test]
fn replans_predict_moving_detections_and_keep_routes_they_never_meet() {
    let value = corridor_request(&json!([]));
    let mission = request(&value);
    let planned = plan(&mission).unwrap();
    // At x = 35 km at 600 s, a threat detected 25 km ahead coming west at 30 m/s: they
    // would meet 312 s later, about x = 50.6 km.
    let coming = crossing_threat("coming", Crossing::HeadOn, 912.0, 30.0, 1.0);
    let detected: Detection = serde_json::from_value(coming.clone()).unwrap();
    let pose = pose_at(35_000.0, 600.0);
    let answer = replan(
        &Scenario::new(&mission).unwrap(),
        &planned.route.waypoints,
        &pose,
        &[detected],
    )
    .unwrap();
    assert!(answer.changed && answer.detour.is_some());
    let mut now = value.clone();
    now["start"] = json!([35_000.0, 30_000.0]);
    now["start_heading_deg"] = json!(90.0);
    now["threats"] = json!([coming]);
    let expect = checker::Expect {
        t0: 600.0,
        ..checker::expect_for(&now)
    };
    checker::check_route(&serde_json::to_value(&answer.route).unwrap(), &expect)
        .unwrap_or_else(|e| panic!("unsafe replan: {e}"));
    // The same threat going north at 30 m/s has left the route's line by the time the
    // aircraft passes (it touches the line only where it is at t = 0... long before):
    // nothing to go round, the route is kept.
    let leaving = json!({
        "id": "leaving", "center": [60_000.0, 30_000.0], "r_min_m": 2000.0, "r_max_m": 3000.0,
        "velocity_mps": [0.0, 30.0], "active_until_s": 400.0
    });
    let gone: Detection = serde_json::from_value(leaving).unwrap();
    let kept = replan(
        &Scenario::new(&mission).unwrap(),
        &planned.route.waypoints,
        &pose,
        &[gone],
    )
    .unwrap();
    assert!(!kept.changed && kept.detour.is_none());
    // A moving detection needs the pose's time.
    let timeless: PoseReport =
        serde_json::from_value(json!({"position": [35_000.0, 30_000.0], "heading_deg": 90.0}))
            .unwrap();
    let coming: Detection = serde_json::from_value(coming).unwrap();
    match replan(
        &Scenario::new(&mission).unwrap(),
        &planned.route.waypoints,
        &timeless,
        &[coming],
    ) {
        Err(uav_planner::PlanError::InvalidInput { field, .. }) => assert_eq!(field, "pose.time_s"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_mission_senses_a_moving_threat_where_it_is_and_flies_clear_of_it() {
    // Unknown: a threat crossing from the south that would meet the straight route at
    // 1000 s. It is sensed when the aircraft comes within 1 km + 8 km of where it is then.
    let mut unknown = crossing_threat("raider", Crossing::RightAngles, 1000.0, 25.0, 1.0);
    unknown["r_max_m"] = json!(8000.0);
    let mut value = corridor_request(&json!([]));
    value["unknown_threats"] = json!([unknown]);
    let mission: Mission = serde_json::from_value(value.clone()).unwrap();
    let report = simulate(&mission).unwrap();
    assert_eq!(
        report.outcome,
        MissionOutcome::ReachesGoal,
        "{:?}",
        report.events
    );
    let sensed = report
        .events
        .iter()
        .find_map(|e| match e {
            MissionEvent::ThreatSensed { at, time_s, .. } => Some((*at, *time_s)),
            _ => None,
        })
        .expect("the raider is sensed");
    // Where it was sensed, it was 9 km from the aircraft at that time.
    let (at, t) = sensed;
    let centre = (55_000.0, 30_000.0 - 25.0 * (1000.0 - t));
    let distance = (at.x - centre.0).hypot(at.y - centre.1);
    assert!(
        (distance - 9000.0).abs() < 0.1,
        "sensed {distance} m away at {t} s"
    );
    let expect = checker::expect_for_mission(&value);
    checker::check_route(&serde_json::to_value(&report.flown_route).unwrap(), &expect)
        .unwrap_or_else(|e| panic!("unsafe flight: {e}"));
}

#[test]
fn a_known_moving_threat_stays_known_through_a_replan_round_a_new_one() {
    // The convoy crosses the straight route at 1000 s; planned round it. At 200 s a threat
    // is detected ahead on the planned route: the replan goes round it and still misses
    // the convoy where it is then.
    let convoy = crossing_threat("convoy", Crossing::RightAngles, 1000.0, 20.0, -1.0);
    let value = corridor_request(&json!([convoy]));
    let mission = request(&value);
    let planned = plan(&mission).unwrap();
    let pose = pose_at(15_000.0, 200.0);
    let ahead = json!({"id": "ahead", "center": [30_000.0, 30_000.0], "r_min_m": 2000.0, "r_max_m": 3000.0});
    let detected: Detection = serde_json::from_value(ahead.clone()).unwrap();
    let answer = replan(
        &Scenario::new(&mission).unwrap(),
        &planned.route.waypoints,
        &pose,
        &[detected],
    )
    .unwrap();
    assert!(answer.changed, "the new threat is gone round");
    let mut now = value.clone();
    now["start"] = json!([15_000.0, 30_000.0]);
    now["start_heading_deg"] = json!(90.0);
    now["threats"] = json!([convoy, ahead]);
    let expect = checker::Expect {
        t0: 200.0,
        ..checker::expect_for(&now)
    };
    checker::check_route(&serde_json::to_value(&answer.route).unwrap(), &expect)
        .unwrap_or_else(|e| panic!("unsafe replan: {e}"));
}
