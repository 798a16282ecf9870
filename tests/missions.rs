//! The dynamic stage's acceptance tests: the paper's four missions reproduce their
//! `paper_outcome`, each APF failure mode appears on a small hand-made world where the hybrid
//! succeeds, and random missions either reach the goal safely or fail with a code.

use proptest::prelude::*;
use uav_planner::Motion;
use uav_planner::dynamic::mission::{MissionEvent, MissionOutcome, MissionReport};
use uav_planner::{
    Algorithm, Detection, Mission, Point, PoseReport, Scenario, Threat, plan, replan, simulate,
};

mod checker;

/// The paper scenario `n`, with a time limit that an unoptimised test build on a busy
/// machine cannot hit (the deadline covers every search of a request): these tests judge
/// routes, not speed.
fn scenario(n: u32) -> Mission {
    let path = format!(
        "{}/examples/scenarios/paper-{n}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut request: Mission =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    request.plan.limits.timeout_ms = 600_000;
    request
}

fn with_algorithm(mission: &Mission, algorithm: Algorithm) -> Mission {
    let mut m = mission.clone();
    m.plan.algorithm = algorithm;
    m
}

/// A mission that reached its goal flew a path that the independent checker finds clear of
/// every lethal circle, known and unknown, from the start to the goal.
fn assert_safe_arrival(mission: &Mission, report: &MissionReport) {
    assert_eq!(report.outcome, MissionOutcome::ReachesGoal);
    let flown = &report.flown_route.waypoints;
    assert_eq!(flown.first(), Some(&mission.plan.start));
    assert!((flown.last().unwrap() - mission.plan.goal).norm() < 1e-3);
    let clearance = checker::check_route(
        &serde_json::to_value(&report.flown_route).unwrap(),
        &truth(mission),
    )
    .unwrap_or_else(|e| panic!("unsafe flight: {e}"));
    assert!(clearance >= 0.0);
}

/// What the flown path must satisfy against every threat, known and unknown.
fn truth(mission: &Mission) -> checker::Expect {
    checker::expect_for_mission(&serde_json::to_value(mission).unwrap())
}

fn threat(id: &str, x: f64, y: f64) -> Threat {
    Threat {
        id: id.into(),
        center: Point::new(x, y),
        r_min_m: 4000.0,
        r_max_m: 7000.0,
        motion: Motion::default(),
    }
}

#[test]
fn the_hybrid_reaches_the_goal_safely_on_every_paper_mission() {
    for n in 1..=4 {
        let mission = scenario(n);
        let report = simulate(&mission).unwrap();
        assert_safe_arrival(&mission, &report);
    }
}

#[test]
fn mission_1_detours_around_the_unknown_threats_and_rejoins() {
    let report = simulate(&scenario(1)).unwrap();
    assert!(report.detours >= 1, "{:?}", report.events);
    let sensed = report
        .events
        .iter()
        .filter(|e| matches!(e, MissionEvent::ThreatSensed { .. }))
        .count();
    assert_eq!(sensed, 2);
    // The detours are spliced in: the flown route leaves the static one and is longer.
    let static_route = report.static_route.unwrap().waypoints;
    assert_ne!(report.flown_route.waypoints, static_route);
    let static_length: f64 = static_route.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    assert!(report.metrics.length_m > static_length);
}

#[test]
fn mission_2_flies_the_static_route_unchanged() {
    let report = simulate(&scenario(2)).unwrap();
    assert_eq!(report.detours, 0);
    assert!(report.events.is_empty(), "{:?}", report.events);
    let flown = &report.flown_route.waypoints;
    let planned = report.static_route.unwrap().waypoints;
    assert_eq!(flown.len(), planned.len());
    for (f, p) in flown.iter().zip(&planned) {
        assert!((f - p).norm() < 1e-6, "flew {f}, planned {p}");
    }
}

#[test]
fn pure_apf_fails_on_missions_3_and_4_as_in_the_paper_and_reaches_1_and_2() {
    let outcome = |n| {
        simulate(&with_algorithm(&scenario(n), Algorithm::Apf))
            .unwrap()
            .outcome
    };
    assert_eq!(outcome(1), MissionOutcome::ReachesGoal);
    assert_eq!(outcome(2), MissionOutcome::ReachesGoal);
    assert_eq!(outcome(3), MissionOutcome::LocalMinimum);
    assert_eq!(outcome(4), MissionOutcome::GoalUnreachable);
}

fn small_world(start: Point, goal: Point, threats: Vec<Threat>) -> Mission {
    let mut mission = scenario(2);
    mission.plan.bounds.max = Point::new(100_000.0, 100_000.0);
    mission.plan.start = start;
    mission.plan.goal = goal;
    mission.plan.threats = threats;
    mission.unknown_threats = Vec::new();
    mission
}

#[test]
fn a_trap_of_two_threats_is_a_local_minimum_for_apf_but_not_for_the_hybrid() {
    // Two touching threats straight across the way: a wall 24 km wide.
    let trap = vec![
        threat("left", 50_000.0, 44_000.0),
        threat("right", 50_000.0, 56_000.0),
    ];
    let mission = small_world(
        Point::new(5000.0, 50_000.0),
        Point::new(95_000.0, 50_000.0),
        trap,
    );
    let err = plan(&with_algorithm(&mission, Algorithm::Apf).plan).unwrap_err();
    assert_eq!(err.code(), "local_minimum");
    let report = simulate(&mission).unwrap();
    assert_safe_arrival(&mission, &report);
    // Met in flight instead, sensed early enough to turn: the hybrid gets around the pair.
    let mut hidden = mission.clone();
    for mut t in std::mem::take(&mut hidden.plan.threats) {
        t.r_max_m = 10_000.0;
        hidden.unknown_threats.push(t.into());
    }
    let report = simulate(&hidden).unwrap();
    assert_safe_arrival(&hidden, &report);
    assert!(report.detours >= 1);
}

#[test]
fn a_wall_sensed_too_late_to_turn_away_is_not_reported_as_reached() {
    // Sensed 3 km short of the lethal circles, a 2 km turn radius cannot turn away from a
    // 24 km wall: no replan is safe, the aircraft flies on, and the truth says so.
    let mut mission = small_world(
        Point::new(5000.0, 50_000.0),
        Point::new(95_000.0, 50_000.0),
        Vec::new(),
    );
    mission.unknown_threats = vec![
        threat("left", 50_000.0, 44_500.0).into(),
        threat("right", 50_000.0, 55_500.0).into(),
    ];
    let report = simulate(&mission).unwrap();
    assert_eq!(report.outcome, MissionOutcome::LethalEntry);
    assert!(report.metrics.min_clearance_m.unwrap() < 0.0);
    assert!(
        report
            .events
            .iter()
            .any(|e| matches!(e, MissionEvent::ReplanFailed { .. }))
    );
    // The independent checker agrees that the flown path enters a lethal circle.
    assert!(
        checker::check_route(
            &serde_json::to_value(&report.flown_route).unwrap(),
            &truth(&mission)
        )
        .is_err()
    );
}

#[test]
fn a_goal_between_two_threats_is_unreachable_for_apf_but_not_for_the_hybrid() {
    // The goal sits 10.5 km from two threats, well inside both influence distances (13 km).
    let pair = vec![
        threat("north", 90_000.0, 60_500.0),
        threat("south", 90_000.0, 39_500.0),
    ];
    let mission = small_world(
        Point::new(5000.0, 50_000.0),
        Point::new(90_000.0, 50_000.0),
        pair,
    );
    let err = plan(&with_algorithm(&mission, Algorithm::Apf).plan).unwrap_err();
    assert_eq!(err.code(), "goal_unreachable");
    let report = simulate(&mission).unwrap();
    assert_safe_arrival(&mission, &report);
}

#[test]
fn a_known_threat_reported_again_is_not_new() {
    let mut mission = scenario(1);
    // The "unknown" threat is already known with the same geometry: nothing to replan.
    mission.unknown_threats = vec![mission.plan.threats[0].clone().into()];
    let report = simulate(&mission).unwrap();
    assert_eq!(report.detours, 0);
}

prop_compose! {
    fn random_threat()(x in 0.0..100_000.0f64, y in 0.0..100_000.0f64,
                       r_min in 500.0..6000.0f64, extra in 0.0..4000.0f64) -> (f64, f64, f64, f64) {
        (x, y, r_min, r_min + extra)
    }
}

fn threats(prefix: &str, raw: &[(f64, f64, f64, f64)]) -> Vec<Threat> {
    raw.iter()
        .enumerate()
        .map(|(i, &(x, y, r_min, r_max))| Threat {
            id: format!("{prefix}{i}"),
            center: Point::new(x, y),
            r_min_m: r_min,
            r_max_m: r_max,
            motion: Motion::default(),
        })
        .collect()
}

/// Failure codes a mission may end with.
const FAILURES: [&str; 6] = [
    "local_minimum",
    "goal_unreachable",
    "lethal_entry",
    "left_bounds",
    "no_route",
    "search_budget_exceeded",
];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Random missions with unknown threats reach the goal safely or end with a failure code.
    #[test]
    fn random_missions_arrive_safely_or_fail_with_a_code(
        known in prop::collection::vec(random_threat(), 0..5),
        unknown in prop::collection::vec(random_threat(), 0..5),
        start in (0.0..100_000.0f64, 0.0..100_000.0f64),
        goal in (0.0..100_000.0f64, 0.0..100_000.0f64),
        pure_apf in any::<bool>(),
    ) {
        let mut mission = small_world(
            Point::new(start.0, start.1),
            Point::new(goal.0, goal.1),
            threats("k", &known),
        );
        let unknown = threats("u", &unknown);
        mission.unknown_threats = unknown.iter().cloned().map(Detection::from).collect();
        if pure_apf {
            mission.plan.algorithm = Algorithm::Apf;
        }
        // Unknown threats may sit on the start or goal; such missions are refused up front.
        let all: Vec<Threat> = mission.plan.threats.iter().chain(&unknown).cloned().collect();
        let radar = mission.plan.vehicle.radar_range_m;
        let inside = |p: &Point| all.iter().any(|t| (p - t.center).norm() < radar + t.r_min_m + 1.0);
        prop_assume!(!inside(&mission.plan.start) && !inside(&mission.plan.goal));
        match simulate(&mission) {
            Ok(report) if report.outcome == MissionOutcome::ReachesGoal => assert_safe_arrival(&mission, &report),
            Ok(report) => prop_assert!(FAILURES.contains(&report.outcome.code()), "{}", report.outcome),
            Err(e) => prop_assert!(FAILURES.contains(&e.code()), "{e}"),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// A replan from any pose with room to turn (two turn diameters and a step from every
    /// lethal circle and edge), any heading, with or without a turn still being flown, must
    /// answer with a path that leaves the pose along its heading and reaches the goal clear.
    #[test]
    fn replans_from_random_poses_fly_clear_paths(
        x in 0.0..1.0f64,
        y in 0.0..1.0f64,
        heading in 0.0..360.0f64,
        turn in prop::option::of(-1.5..1.5f64),
    ) {
        let mission = scenario(1);
        let plan = &mission.plan;
        let v = &plan.vehicle;
        let room = 4.0 * v.min_turn_radius_m + v.step_m;
        let (b0, b1) = (plan.bounds.min, plan.bounds.max);
        let position = Point::new(
            b0.x + room + x * (b1.x - b0.x - 2.0 * room),
            b0.y + room + y * (b1.y - b0.y - 2.0 * room),
        );
        let clear = plan.threats.iter().all(|t| {
            (position - t.center).norm() > v.radar_range_m + t.r_min_m + room
        });
        prop_assume!(clear && (position - plan.goal).norm() > room);
        let planned = uav_planner::plan(plan).unwrap();
        let pose = PoseReport {
            position,
            heading_deg: Some(heading),
            turn_remaining_m: turn.map(|t| t * std::f64::consts::PI * v.min_turn_radius_m),
            time_s: None,
        };
        let answer = replan(&Scenario::new(plan).unwrap(), &planned.route.waypoints, &pose, &[])
            .unwrap_or_else(|e| panic!("replan from {position} heading {heading}: {e}"));
        let mut expect = truth(&mission);
        expect.lethal.truncate(plan.threats.len());
        expect.start = (position.x, position.y);
        expect.start_heading_deg = Some(heading);
        checker::check_route(&serde_json::to_value(&answer.route).unwrap(), &expect)
            .unwrap_or_else(|e| panic!("replan from {position} heading {heading}: {e}"));
    }
}

#[test]
fn sensing_is_continuous_even_when_steps_are_longer_than_the_sensing_band() {
    // 5 km steps, a threat whose sensing circle is only 3 km wider than its lethal one, right
    // across the route: sampled every step the aircraft could fly past the band unwarned.
    // Sensed the moment the path enters the band, a 1 km turn radius gets around it.
    let mut mission = small_world(
        Point::new(5000.0, 50_000.0),
        Point::new(95_000.0, 50_000.0),
        Vec::new(),
    );
    mission.plan.vehicle.step_m = 5000.0;
    mission.plan.vehicle.min_turn_radius_m = 1000.0;
    mission.unknown_threats = vec![Detection::Threat(Threat {
        id: "thin".into(),
        center: Point::new(52_300.0, 50_500.0),
        r_min_m: 4000.0,
        r_max_m: 7000.0,
        motion: Motion::default(),
    })];
    let report = simulate(&mission).unwrap();
    let sensed_at = report.events.iter().find_map(|e| match e {
        MissionEvent::ThreatSensed { at, .. } => Some(*at),
        _ => None,
    });
    let at = sensed_at.expect("the threat is sensed");
    let sensing = mission.plan.vehicle.radar_range_m + 7000.0;
    assert!(
        ((at - Point::new(52_300.0, 50_500.0)).norm() - sensing).abs() < 1e-3,
        "sensed at {at}"
    );
    assert_safe_arrival(&mission, &report);
}

/// A hangar-shaped zone (an L) across the way from (5, 50) km to (95, 50) km, unknown.
fn hidden_zone() -> Detection {
    serde_json::from_value(serde_json::json!({
        "id": "hangar",
        "polygon": [[45e3, 38e3], [60e3, 38e3], [60e3, 52e3], [52e3, 52e3], [52e3, 64e3], [45e3, 64e3]]
    }))
    .unwrap()
}

#[test]
fn a_zone_met_in_flight_is_sensed_at_the_radar_range_and_gone_round() {
    let mut mission = small_world(
        Point::new(5000.0, 50_000.0),
        Point::new(95_000.0, 50_000.0),
        Vec::new(),
    );
    mission.plan.vehicle.radar_range_m = 8000.0;
    mission.unknown_threats = vec![hidden_zone()];
    let report = simulate(&mission).unwrap();
    assert_safe_arrival(&mission, &report);
    assert!(report.detours >= 1, "{:?}", report.events);
    let sensed_at = report
        .events
        .iter()
        .find_map(|e| match e {
            MissionEvent::ThreatSensed { threat_id, at, .. } if threat_id == "hangar" => Some(*at),
            _ => None,
        })
        .expect("the zone is sensed");
    // Flying east at y = 50 km, 8 km short of the zone's west edge.
    assert!(
        (sensed_at.x - 37_000.0).abs() < 0.01 && (sensed_at.y - 50_000.0).abs() < 1e-6,
        "{sensed_at}"
    );
    // The pure field, told of the zone when it senses it, stalls before it (the paper's
    // local minimum): it does not fly in.
    let report = simulate(&with_algorithm(&mission, Algorithm::Apf)).unwrap();
    assert_eq!(report.outcome, MissionOutcome::LocalMinimum);
}

#[test]
fn a_zone_sensed_too_late_to_turn_away_is_not_reported_as_reached() {
    // 100 m of radar range and a 2 km turn radius cannot turn away from a 26 km wide zone.
    let mut mission = small_world(
        Point::new(5000.0, 50_000.0),
        Point::new(95_000.0, 50_000.0),
        Vec::new(),
    );
    mission.plan.vehicle.radar_range_m = 100.0;
    mission.unknown_threats = vec![hidden_zone()];
    let report = simulate(&mission).unwrap();
    assert_ne!(
        report.outcome,
        MissionOutcome::ReachesGoal,
        "{:?}",
        report.events
    );
    assert!(
        checker::check_route(
            &serde_json::to_value(&report.flown_route).unwrap(),
            &truth(&mission)
        )
        .is_err(),
        "the checker finds the flight in the zone"
    );
}

#[test]
fn a_replan_goes_round_a_detected_zone_and_keeps_it() {
    let mut mission = small_world(
        Point::new(5000.0, 50_000.0),
        Point::new(95_000.0, 50_000.0),
        Vec::new(),
    );
    mission.plan.exposure_weight = 0.0;
    let planned = plan(&mission.plan).unwrap();
    let pose = PoseReport {
        position: Point::new(30_000.0, 50_000.0),
        heading_deg: Some(90.0),
        turn_remaining_m: None,
        time_s: None,
    };
    let zone = hidden_zone();
    let pose = PoseReport {
        time_s: Some(500.0),
        ..pose
    };
    let answer = replan(
        &Scenario::new(&mission.plan).unwrap(),
        &planned.route.waypoints,
        &pose,
        std::slice::from_ref(&zone),
    )
    .unwrap();
    // The times go on from the pose's.
    let arrival = 500.0 + answer.metrics.length_m / mission.plan.vehicle.speed_mps;
    assert!((answer.route.eta_s[0] - 500.0).abs() < 1e-12);
    assert!((answer.route.eta_s.last().unwrap() - arrival).abs() < 1e-6);
    let late = PoseReport {
        time_s: Some(-1.0),
        ..pose
    };
    let scenario = Scenario::new(&mission.plan).unwrap();
    // The library checks a pose as the service does, naming the member.
    let refused = |pose: &PoseReport| match replan(&scenario, &planned.route.waypoints, pose, &[]) {
        Err(uav_planner::PlanError::InvalidInput { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    assert_eq!(refused(&late), "pose.time_s");
    let spinning = PoseReport {
        heading_deg: Some(f64::NAN),
        ..pose
    };
    assert_eq!(refused(&spinning), "pose.heading_deg");
    for turn in [f64::INFINITY, 2.0 * std::f64::consts::TAU * 2000.0] {
        let turning = PoseReport {
            turn_remaining_m: Some(turn),
            ..pose
        };
        assert_eq!(refused(&turning), "pose.turn_remaining_m");
    }
    let headless = PoseReport {
        heading_deg: None,
        turn_remaining_m: Some(100.0),
        ..pose
    };
    assert_eq!(refused(&headless), "pose.turn_remaining_m");
    assert!(answer.changed);
    assert_eq!(answer.new_threat_ids, ["hangar"]);
    assert_eq!(answer.detour.as_ref().unwrap().threat_ids, ["hangar"]);
    let Detection::Zone(given) = &zone else {
        unreachable!()
    };
    assert_eq!(answer.no_fly_zones, std::slice::from_ref(given));
    // The remaining route from the pose, judged with the zone known.
    let mut now = mission.plan.clone();
    now.start = pose.position;
    now.start_heading_deg = pose.heading_deg;
    now.no_fly_zones = answer.no_fly_zones.clone();
    let expect = checker::Expect {
        t0: 500.0,
        ..checker::expect_for(&serde_json::to_value(&now).unwrap())
    };
    checker::check_route(&serde_json::to_value(&answer.route).unwrap(), &expect)
        .unwrap_or_else(|e| panic!("unsafe replan: {e}"));
    // Reported again, it is known: nothing new, the route kept.
    now.start = mission.plan.start;
    let again = replan(
        &Scenario::new(&now).unwrap(),
        &answer.route.waypoints,
        &pose,
        &[zone],
    )
    .unwrap();
    assert!(again.new_threat_ids.is_empty() && !again.changed);
}
