//! The planning core's acceptance tests: the paper scenarios, route quality against the
//! exact tangent-graph oracle, and properties over random worlds.

use proptest::prelude::*;
use uav_planner::Motion;
use uav_planner::dynamic::apf::ApfParams;
use uav_planner::model::frame::Frame;
use uav_planner::{
    Algorithm, Bounds, Detection, Plan, PlanError, PlanRequest, Point, Scenario, SearchLimits,
    Threat, Vehicle, plan, shortest_lethal_free_length,
};

mod checker;

/// The paper scenario `n`, with a time limit that an unoptimised test build on a busy
/// machine cannot hit (the deadline covers every search of a request): these tests judge
/// routes, not speed.
fn scenario(n: u32) -> PlanRequest {
    let path = format!(
        "{}/examples/scenarios/paper-{n}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut request: PlanRequest =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    request.limits.timeout_ms = 600_000;
    request
}

/// Every property a returned route must have, whatever the request, judged by the
/// independent checker on the flown path.
fn assert_valid_route(request: &PlanRequest, result: &Plan) {
    let wps = &result.route.waypoints;
    assert_eq!(
        wps.first(),
        Some(&request.start),
        "route starts at the start"
    );
    assert_eq!(wps.last(), Some(&request.goal), "route ends at the goal");
    let expect = checker::expect_for(&serde_json::to_value(request).unwrap());
    let route = serde_json::to_value(&result.route).unwrap();
    let clearance = checker::check_route(&route, &expect)
        .unwrap_or_else(|e| panic!("unsafe route: {e} in {route}"));
    if let Some(reported) = result.metrics.min_clearance_m {
        assert!(
            (reported - clearance).abs() < 0.05,
            "reported clearance {reported} vs measured {clearance}"
        );
    }
}

fn is_domain_refusal(e: &PlanError) -> bool {
    matches!(
        e.code(),
        "invalid_input"
            | "out_of_bounds"
            | "start_in_threat"
            | "goal_in_threat"
            | "no_route"
            | "search_budget_exceeded"
    )
}

#[test]
fn paper_scenarios_get_lethal_free_flyable_routes_from_both_planners() {
    for n in 1..=4 {
        for algorithm in [Algorithm::Astar, Algorithm::GridAstar] {
            let mut request = scenario(n);
            request.algorithm = algorithm;
            let result = plan(&request).unwrap_or_else(|e| panic!("paper-{n} {algorithm:?}: {e}"));
            assert_valid_route(&request, &result);
        }
    }
}

#[test]
fn paper_routes_are_near_the_exact_shortest_and_beat_the_grid() {
    for n in 1..=4 {
        let mut request = scenario(n);
        request.exposure_weight = 0.0;
        let (world, _) = request.validate().unwrap();
        let exact = shortest_lethal_free_length(&world, &request.start, &request.goal).unwrap();
        let ours = plan(&request).unwrap().metrics.length_m;
        request.algorithm = Algorithm::GridAstar;
        let grid = plan(&request).unwrap().metrics.length_m;
        assert!(ours <= exact * 1.01, "paper-{n}: {ours} vs exact {exact}");
        assert!(ours <= grid + 1e-6, "paper-{n}: {ours} vs grid {grid}");
    }
}

#[test]
fn with_exposure_costed_paper_routes_are_no_dearer_than_the_grid() {
    for n in 1..=4 {
        let mut request = scenario(n);
        let cost = |r: &PlanRequest| {
            let m = plan(r).unwrap().metrics;
            m.length_m + r.exposure_weight * m.exposure_m
        };
        let ours = cost(&request);
        request.algorithm = Algorithm::GridAstar;
        let grid = cost(&request);
        assert!(ours <= grid + 1e-6, "paper-{n}: cost {ours} vs grid {grid}");
    }
}

#[test]
fn exposure_weight_trades_length_for_less_exposure() {
    let mut request = scenario(1);
    request.exposure_weight = 0.0;
    let shortest = plan(&request).unwrap().metrics;
    request.exposure_weight = 5.0;
    let cautious = plan(&request).unwrap().metrics;
    assert!(cautious.exposure_m < shortest.exposure_m);
    assert!(cautious.length_m >= shortest.length_m);
}

#[test]
fn a_start_heading_is_honoured() {
    for heading in [0.0, 90.0, 180.0, 225.0] {
        let mut request = scenario(3);
        request.start = Point::new(20_000.0, 20_000.0);
        request.start_heading_deg = Some(heading);
        let result = plan(&request).unwrap();
        assert_valid_route(&request, &result);
    }
}

#[test]
fn a_walled_off_goal_is_refused_quickly_as_no_route() {
    // Twelve overlapping threats ring the goal.
    let mut request = scenario(2);
    request.goal = Point::new(65_000.0, 65_000.0);
    request.threats = (0..12)
        .map(|k| {
            let a = f64::from(k) * std::f64::consts::TAU / 12.0;
            Threat {
                id: format!("ring-{k}"),
                center: Point::new(65_000.0 + 20_000.0 * a.cos(), 65_000.0 + 20_000.0 * a.sin()),
                r_min_m: 4000.0,
                r_max_m: 7000.0,
                motion: Motion::default(),
            }
        })
        .collect();
    request.limits = SearchLimits::new(5_000_000, 60_000);
    let err = plan(&request).unwrap_err();
    assert_eq!(err.code(), "no_route", "{err}");
}

#[test]
fn a_tight_budget_is_reported_with_what_was_explored() {
    let mut request = scenario(3);
    // A threat just above the straight line near the southern edge: the guide's shorter way
    // round it, below, leaves the bounds, so the lattice searches the way above.
    request.start = Point::new(10_000.0, 3000.0);
    request.goal = Point::new(90_000.0, 3000.0);
    request.threats = vec![Threat {
        id: "edge".into(),
        center: Point::new(50_000.0, 4000.0),
        r_min_m: 4000.0,
        r_max_m: 7000.0,
        motion: Motion::default(),
    }];
    request.limits.max_expansions = 10;
    match plan(&request).unwrap_err() {
        PlanError::SearchBudgetExceeded { expanded_nodes, .. } => assert_eq!(expanded_nodes, 10),
        other => panic!("expected search_budget_exceeded, got {other}"),
    }
}

#[test]
fn endpoints_in_threats_or_out_of_bounds_are_refused_with_their_codes() {
    let mut request = scenario(1);
    request.goal = Point::new(96_000.0, 99_000.0);
    assert_eq!(plan(&request).unwrap_err().code(), "goal_in_threat");
    request.goal = Point::new(140_000.0, 1.0);
    assert_eq!(plan(&request).unwrap_err().code(), "out_of_bounds");
    let mut request = scenario(1);
    request.start = Point::new(11_000.0, 14_000.0);
    assert_eq!(plan(&request).unwrap_err().code(), "start_in_threat");
}

fn vehicle(step: f64, turn_radius: f64) -> Vehicle {
    Vehicle {
        speed_mps: 50.0,
        min_turn_radius_m: turn_radius,
        max_turn_angle_deg: 30.0,
        step_m: step,
        radar_range_m: 1000.0,
        safety_margin_m: 0.0,
        cruise_altitude_m: None,
    }
}

fn bounds() -> Bounds {
    Bounds {
        min: Point::new(0.0, 0.0),
        max: Point::new(100_000.0, 100_000.0),
    }
}

prop_compose! {
    fn threat()(x in 0.0..100_000.0f64, y in 0.0..100_000.0f64,
                r_min in 500.0..9000.0f64, extra in 0.0..5000.0f64) -> (f64, f64, f64, f64) {
        (x, y, r_min, r_min + extra)
    }
}

fn threats(raw: &[(f64, f64, f64, f64)]) -> Vec<Threat> {
    raw.iter()
        .enumerate()
        .map(|(i, &(x, y, r_min, r_max))| Threat {
            id: format!("t{i}"),
            center: Point::new(x, y),
            r_min_m: r_min,
            r_max_m: r_max,
            motion: Motion::default(),
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// Whatever the world, a plan is a valid route or a domain refusal.
    #[test]
    fn every_answer_is_a_valid_route_or_a_domain_error(
        raw in prop::collection::vec(threat(), 0..10),
        start in (0.0..100_000.0f64, 0.0..100_000.0f64),
        goal in (0.0..100_000.0f64, 0.0..100_000.0f64),
        heading in prop::option::of(0.0..360.0f64),
        step in 500.0..3000.0f64,
        turn_radius in 300.0..4000.0f64,
        weight in 0.0..3.0f64,
        grid in any::<bool>(),
    ) {
        let request = PlanRequest {
            bounds: bounds(),
            operating_area: None,
            no_fly_zones: Vec::new(),
            geofence: None,
            start: Point::new(start.0, start.1),
            start_heading_deg: heading,
            goal: Point::new(goal.0, goal.1),
            vehicle: vehicle(step, turn_radius),
            threats: threats(&raw),
            algorithm: if grid { Algorithm::GridAstar } else { Algorithm::Astar },
            exposure_weight: weight,
            limits: SearchLimits::new(200_000, 2_000),
            apf: ApfParams::default(),
            frame: Frame::Local,
            origin: None,
            departure_time: None,
        };
        match plan(&request) {
            Ok(result) => assert_valid_route(&request, &result),
            Err(e) => prop_assert!(is_domain_refusal(&e), "{e}"),
        }
    }
}

prop_compose! {
    /// Threats well inside the bounds (so the exact shortest path stays inside them), with
    /// lethal radii no smaller than the turn radius and gaps of a few steps between them.
    fn separated_threats()(raw in prop::collection::vec(
        (20_000.0..80_000.0f64, 20_000.0..80_000.0f64, 2000.0..9000.0f64), 1..6)
    ) -> Vec<(f64, f64, f64, f64)> {
        let mut kept: Vec<(f64, f64, f64, f64)> = Vec::new();
        for (x, y, r) in raw {
            let apart = kept.iter().all(|&(kx, ky, kr, _)| {
                ((kx - x).powi(2) + (ky - y).powi(2)).sqrt() > kr + r + 2000.0 + 3000.0
            });
            if apart {
                kept.push((x, y, r, r));
            }
        }
        kept
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// With exposure free and the heading free, routes are within 1% of the exact shortest
    /// lethal-free length and no longer than the grid baseline's (to 0.01%).
    #[test]
    fn shortest_routes_are_within_one_percent_of_the_exact_length(
        raw in separated_threats(),
        start in (0.0..100_000.0f64, 0.0..100_000.0f64),
        goal in (0.0..100_000.0f64, 0.0..100_000.0f64),
    ) {
        let mut request = PlanRequest {
            bounds: bounds(),
            operating_area: None,
            no_fly_zones: Vec::new(),
            geofence: None,
            start: Point::new(start.0, start.1),
            start_heading_deg: None,
            goal: Point::new(goal.0, goal.1),
            vehicle: vehicle(1000.0, 1000.0),
            threats: threats(&raw),
            algorithm: Algorithm::Astar,
            exposure_weight: 0.0,
            limits: SearchLimits::default(),
            apf: ApfParams::default(),
            frame: Frame::Local,
            origin: None,
            departure_time: None,
        };
        let Ok((world, _)) = request.validate() else {
            return Ok(());
        };
        // Keep the endpoints a step clear of every lethal circle.
        let near = |p: &Point| world.circles.iter().any(|z| (p - z.center).norm() < z.lethal_radius + 1000.0);
        prop_assume!(!near(&request.start) && !near(&request.goal));
        prop_assume!((request.goal - request.start).norm() > 5000.0);
        let exact = shortest_lethal_free_length(&world, &request.start, &request.goal).unwrap();
        let ours = plan(&request).unwrap();
        assert_valid_route(&request, &ours);
        prop_assert!(ours.metrics.length_m <= exact * 1.01,
            "{} vs exact {exact}", ours.metrics.length_m);
        request.algorithm = Algorithm::GridAstar;
        if let Ok(grid) = plan(&request) {
            // Both follow the same arcs with polygons; ours may trail by a rounding 0.01%.
            prop_assert!(ours.metrics.length_m <= grid.metrics.length_m * (1.0 + 1e-4),
                "{} vs grid {} (exact {exact})", ours.metrics.length_m, grid.metrics.length_m);
        }
    }
}

/// A world built to be feasible at any vehicle scale: `count` threats in a row across the
/// straight line from start to goal (each must be flown around), with room of several turn
/// diameters and steps beside, between and beyond them, and around the start for any heading.
fn feasible_world(
    lethal: (f64, f64, f64),
    turn_ratio: f64,
    step_ratio: f64,
    offsets: &[f64],
    heading: Option<f64>,
) -> PlanRequest {
    let (r_min, band, radar) = lethal;
    let d = radar + r_min;
    let turn = turn_ratio * d;
    let step = (step_ratio * turn).clamp(50.0, 5000.0);
    let room = 6.0 * turn + 6.0 * step;
    let height = 3.0 * d + 2.0 * (room + d);
    let y = height / 2.0;
    let start_x = 4.0 * turn + 4.0 * step;
    let mut x = start_x + d + room;
    let mut threats = Vec::new();
    for (i, offset) in offsets.iter().enumerate() {
        threats.push(Threat {
            id: format!("t{i}"),
            center: Point::new(x, y + offset * d),
            r_min_m: r_min,
            r_max_m: r_min + band,
            motion: Motion::default(),
        });
        x += 2.0 * d + room;
    }
    let goal_x = x - d;
    PlanRequest {
        bounds: Bounds {
            min: Point::new(0.0, 0.0),
            max: Point::new(goal_x + start_x, height),
        },
        operating_area: None,
        no_fly_zones: Vec::new(),
        geofence: None,
        start: Point::new(start_x, y),
        start_heading_deg: heading,
        goal: Point::new(goal_x, y),
        vehicle: Vehicle {
            speed_mps: 50.0,
            min_turn_radius_m: turn,
            max_turn_angle_deg: 30.0,
            step_m: step,
            radar_range_m: radar,
            safety_margin_m: 0.0,
            cruise_altitude_m: None,
        },
        threats,
        algorithm: Algorithm::Astar,
        exposure_weight: 0.0,
        limits: SearchLimits::new(5_000_000, 600_000),
        apf: ApfParams::default(),
        frame: Frame::Local,
        origin: None,
        departure_time: None,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// On worlds built to be feasible, with the turn radius from 0.1 to 4 times the lethal
    /// radius and steps from 50 m to 5 km, the improved A* must answer, and its flown path
    /// must pass the independent checker (arcs included), with or without a start heading,
    /// exposure costed or not, and a safety margin kept when one is asked for.
    #[test]
    fn feasible_worlds_get_routes_whose_flown_paths_are_clear(
        r_min in 500.0..5000.0f64,
        band in 0.0..3000.0f64,
        radar in 0.0..2000.0f64,
        turn_ratio in 0.1..4.0f64,
        step_ratio in 0.05..2.0f64,
        offsets in prop::collection::vec(-0.5..0.5f64, 1..4),
        heading in prop::option::of(0.0..360.0f64),
        costed in any::<bool>(),
        margin in prop::option::of(0.0..0.5f64),
    ) {
        let mut request = feasible_world((r_min, band, radar), turn_ratio, step_ratio, &offsets, heading);
        request.exposure_weight = if costed { 1.0 } else { 0.0 };
        if let Some(m) = margin {
            request.vehicle.safety_margin_m = m * request.vehicle.min_turn_radius_m;
        }
        let result = plan(&request).unwrap_or_else(|e| panic!("feasible world refused: {e}"));
        assert_valid_route(&request, &result);
    }

    /// Whatever the baseline planners answer on the same worlds passes the checker too.
    #[test]
    fn baseline_answers_on_feasible_worlds_are_clear_or_refused(
        r_min in 500.0..5000.0f64,
        turn_ratio in 0.1..4.0f64,
        step_ratio in 0.2..2.0f64,
        offsets in prop::collection::vec(-0.5..0.5f64, 1..3),
        heading in prop::option::of(0.0..360.0f64),
        apf in any::<bool>(),
    ) {
        let mut request = feasible_world((r_min, 2000.0, 1000.0), turn_ratio, step_ratio, &offsets, heading);
        request.algorithm = if apf { Algorithm::Apf } else { Algorithm::GridAstar };
        request.limits = SearchLimits::new(200_000, 60_000);
        match plan(&request) {
            Ok(result) => assert_valid_route(&request, &result),
            Err(e) => prop_assert!(is_domain_refusal(&e) || matches!(e, PlanError::Apf { .. }), "{e}"),
        }
    }
}

#[test]
fn a_turn_radius_larger_than_the_lethal_circle_keeps_the_arcs_out() {
    // Paper mission 1, shortest route, R_min 9 km: the corners' arcs used to cut 7.5 m into a
    // lethal circle while the polyline grazed it.
    let mut request = scenario(1);
    request.exposure_weight = 0.0;
    request.vehicle.min_turn_radius_m = 9000.0;
    let result = plan(&request).unwrap();
    assert_valid_route(&request, &result);
}

#[test]
fn a_start_at_the_goal_is_refused_naming_the_goal_for_every_algorithm() {
    for algorithm in [Algorithm::Astar, Algorithm::GridAstar, Algorithm::Apf] {
        let mut request = scenario(1);
        request.algorithm = algorithm;
        request.goal = request.start;
        match plan(&request).unwrap_err() {
            PlanError::InvalidInput { field, .. } => assert_eq!(field, "goal"),
            other => panic!("{algorithm:?}: {other}"),
        }
    }
}

#[test]
fn refusals_speak_words_not_rust() {
    // The grid baseline cannot leave a start heading pointing away from its lattice.
    let mut request = scenario(3);
    request.algorithm = Algorithm::GridAstar;
    request.start = Point::new(20_000.0, 20_000.0);
    request.start_heading_deg = Some(200.0);
    request.vehicle.min_turn_radius_m = 6000.0;
    if let Err(e) = plan(&request) {
        let detail = e.to_string();
        assert!(
            !detail.contains('{') && !detail.contains("Violation"),
            "{detail}"
        );
    }
}

/// A 100 km square with a notch 10 km wide cut from its north edge down to y = 30 km, across
/// the straight line from the start to the goal.
fn notched_area() -> Vec<Point> {
    [
        (0.0, 0.0),
        (100e3, 0.0),
        (100e3, 100e3),
        (55e3, 100e3),
        (55e3, 30e3),
        (45e3, 30e3),
        (45e3, 100e3),
        (0.0, 100e3),
    ]
    .into_iter()
    .map(|(x, y)| Point::new(x, y))
    .collect()
}

#[test]
fn routes_go_round_a_notch_in_the_operating_area_and_keep_the_margin() {
    for (algorithm, step, weight) in [
        (Algorithm::Astar, 1000.0, 0.0),
        (Algorithm::Astar, 1000.0, 1.0),
        (Algorithm::Astar, 250.0, 0.0),
        (Algorithm::GridAstar, 1000.0, 0.0),
    ] {
        let mut request = scenario(1);
        request.bounds = bounds();
        request.start = Point::new(10e3, 60e3);
        request.goal = Point::new(90e3, 60e3);
        request.threats.clear();
        request.vehicle.step_m = step;
        request.vehicle.safety_margin_m = 500.0;
        request.algorithm = algorithm;
        request.exposure_weight = weight;
        request.operating_area = Some(notched_area());
        let result = plan(&request).unwrap_or_else(|e| panic!("{algorithm:?} @ {step}: {e}"));
        assert_valid_route(&request, &result);
        // Round the notch's foot (its corners at 46 km as the crow flies each way), not
        // across it (80 km).
        assert!(
            result.metrics.length_m > 102e3,
            "{}",
            result.metrics.length_m
        );
    }
}

#[test]
fn endpoints_outside_the_operating_area_or_in_its_margin_are_refused() {
    let mut request = scenario(1);
    request.bounds = bounds();
    request.threats.clear();
    request.operating_area = Some(notched_area());
    request.vehicle.safety_margin_m = 500.0;
    request.start = Point::new(10e3, 60e3);
    request.goal = Point::new(50e3, 60e3);
    assert_eq!(plan(&request).unwrap_err().code(), "out_of_operating_area");
    request.goal = Point::new(44.8e3, 60e3);
    assert_eq!(plan(&request).unwrap_err().code(), "out_of_operating_area");
    request.goal = Point::new(44e3, 60e3);
    assert!(plan(&request).is_ok());
    // A bow tie is no polygon; an area reaching out of the bounds is refused too.
    request.operating_area = Some(vec![
        Point::new(0.0, 0.0),
        Point::new(1e3, 1e3),
        Point::new(1e3, 0.0),
        Point::new(0.0, 1e3),
    ]);
    let e = plan(&request).unwrap_err();
    assert!(
        matches!(&e, PlanError::InvalidInput { field, .. } if field == "operating_area"),
        "{e}"
    );
    request.operating_area = Some(vec![
        Point::new(0.0, 0.0),
        Point::new(200e3, 0.0),
        Point::new(0.0, 100e3),
    ]);
    assert_eq!(plan(&request).unwrap_err().code(), "invalid_input");
}

/// Paper mission 1 on the globe as a station gives it: a longitude-latitude box whose
/// south-west corner is the start (the paper's missions start on the map's corner).
fn paper_mission_on_its_box_corner() -> uav_planner::Mission {
    use uav_planner::model::frame::GeoFrame;
    let path = format!(
        "{}/examples/scenarios/paper-1.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut mission: uav_planner::Mission =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert_eq!(
        mission.plan.start,
        Point::origin(),
        "paper-1 starts on its corner"
    );
    let corner = Point::new(8.0, 46.0);
    let frame = GeoFrame::new("origin", corner).unwrap();
    let place = |p: Point| frame.to_geographic(p);
    mission.plan.frame = Frame::Wgs84;
    mission.plan.start = corner;
    mission.plan.goal = place(mission.plan.goal);
    for t in &mut mission.plan.threats {
        t.center = place(t.center);
    }
    for detection in &mut mission.unknown_threats {
        if let Detection::Threat(t) = detection {
            t.center = place(t.center);
        }
    }
    // The box reaches the local square's far corners.
    let far = [
        place(Point::new(130e3, 0.0)),
        place(Point::new(130e3, 130e3)),
        place(Point::new(0.0, 130e3)),
    ];
    mission.plan.bounds = Bounds {
        min: corner,
        max: Point::new(
            far.iter().map(|p| p.x).fold(f64::MIN, f64::max),
            far.iter().map(|p| p.y).fold(f64::MIN, f64::max),
        ),
    };
    mission.plan.limits.timeout_ms = 600_000;
    mission
}

#[test]
fn a_wgs84_mission_starting_on_its_box_corner_is_planned_inside_the_box() {
    use uav_planner::dynamic::mission::MissionOutcome;
    use uav_planner::model::frame::{GeoFrame, Positions};
    let mission = paper_mission_on_its_box_corner();
    let request = &mission.plan;
    let result = plan(request).unwrap_or_else(|e| panic!("{e}"));
    let first = result.route.waypoints[0];
    assert!(
        (first - request.start).norm() < 1e-9,
        "{first} is the corner"
    );
    // The flown path, sampled on the plane (1000 points per element) and placed back on the globe, stays
    // in the box the station gave (to 1e-6°, ~10 cm; the box's edges are followed to 5 cm).
    let frame = GeoFrame::new("origin", request.start).unwrap();
    let mut local = result.route.clone();
    local.map_positions(&|p| frame.project(p));
    let (min, max) = (request.bounds.min, request.bounds.max);
    for element in &local.path {
        let pieces = 1000;
        for i in 0..=pieces {
            let g = frame.to_geographic(
                element
                    .pose_at(element.length() * f64::from(i) / f64::from(pieces))
                    .0,
            );
            assert!(
                g.x >= min.x - 1e-6
                    && g.x <= max.x + 1e-6
                    && g.y >= min.y - 1e-6
                    && g.y <= max.y + 1e-6,
                "{g} leaves the box"
            );
        }
    }
    // The whole mission too, as the paper has it: round both unknown threats to the goal.
    let report = uav_planner::simulate(&mission).unwrap();
    assert_eq!(
        report.outcome,
        MissionOutcome::ReachesGoal,
        "{:?}",
        report.events
    );
}

/// A 100 km × 60 km corridor with `teeth` walls reaching in alternately from the south and
/// the north edge (each 2–6 km thick, leaving a gap of at least 10 km), 15 km or more apart:
/// a route must weave round every one.
fn comb(teeth: &[(f64, f64, f64)]) -> Vec<Point> {
    let (width, height) = (100e3, 60e3);
    let mut south = vec![Point::new(0.0, 0.0)];
    let mut north = vec![Point::new(width, height)];
    for (k, &(x, thickness, reach)) in teeth.iter().enumerate() {
        if k % 2 == 0 {
            south.extend([
                Point::new(x, 0.0),
                Point::new(x, reach),
                Point::new(x + thickness, reach),
                Point::new(x + thickness, 0.0),
            ]);
        } else {
            north.extend([
                Point::new(x + thickness, height),
                Point::new(x + thickness, height - reach),
                Point::new(x, height - reach),
                Point::new(x, height),
            ]);
        }
    }
    south.push(Point::new(width, 0.0));
    north.reverse();
    north.insert(0, Point::new(0.0, height));
    // South edge west to east, then the north edge east to west.
    south.extend(north.into_iter().rev());
    south
}

/// The comb request the property below plans, for `teeth` (thickness, reach).
fn comb_request(teeth: &[(f64, f64)], step: f64, margin: f64, heading: Option<f64>) -> PlanRequest {
    let placed: Vec<(f64, f64, f64)> = teeth
        .iter()
        .zip([20e3, 42e3, 64e3])
        .map(|(&(thickness, reach), x)| (x, thickness, reach))
        .collect();
    let mut request = zone_request(Vec::new());
    request.start_heading_deg = heading;
    request.vehicle.step_m = step;
    request.vehicle.safety_margin_m = margin;
    request.exposure_weight = 0.0;
    request.operating_area = Some(comb(&placed));
    request
}

/// Found by the property below in CI: leaving westward, away from the goal, the departure
/// turn ended past the guide's arc round the first tooth's corner, the guide went all the way
/// round that corner again (a sweep of 354°, into the tooth), gave up, and the lattice search
/// at 250 m ran out of its budget. Every heading from west to north-west is planned.
#[test]
fn a_departure_turn_ending_past_the_guides_first_arc_does_not_go_round_it_again() {
    let teeth = [(2000.0, 30000.0), (2000.0, 34885.6), (2000.0, 34604.1)];
    for heading in [269.5, 270.0, 280.0, 290.0, 300.0] {
        let request = comb_request(&teeth, 250.0, 402.2, Some(heading));
        let result = plan(&request).unwrap_or_else(|e| panic!("heading {heading}: {e}"));
        assert_valid_route(&request, &result);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    /// Routes through a comb-shaped operating area (built to be flyable: gaps far wider than
    /// the turns need) are found at every step, and the checker finds their flown paths
    /// inside the area with the margin kept.
    #[test]
    fn routes_weave_through_a_comb_shaped_operating_area(
        teeth in prop::collection::vec((2e3..6e3f64, 30e3..50e3f64), 1..4),
        step in prop::sample::select(vec![250.0, 500.0, 1000.0]),
        margin in 0.0..500.0f64,
        heading in prop::option::of(0.0..360.0f64),
    ) {
        let request = comb_request(&teeth, step, margin, heading);
        let result = plan(&request).map_err(|e| TestCaseError::fail(format!("{e}")))?;
        assert_valid_route(&request, &result);
    }
}

fn ring(v: &[(f64, f64)]) -> Vec<Point> {
    v.iter().map(|&(x, y)| Point::new(x, y)).collect()
}

/// The corridor world: 100 km × 60 km, start west and goal east at mid-height, no threats.
fn zone_request(zones: Vec<uav_planner::model::world::NoFlyZone>) -> PlanRequest {
    let mut request = scenario(1);
    request.bounds = Bounds {
        min: Point::origin(),
        max: Point::new(100e3, 60e3),
    };
    request.threats.clear();
    request.start = Point::new(5e3, 30e3);
    request.goal = Point::new(95e3, 30e3);
    request.vehicle.min_turn_radius_m = 1000.0;
    request.no_fly_zones = zones;
    request
}

fn zone(id: &str, polygon: Vec<Point>) -> uav_planner::model::world::NoFlyZone {
    uav_planner::model::world::NoFlyZone {
        id: id.into(),
        polygon,
        floor_m: None,
        ceiling_m: None,
        motion: Motion::default(),
    }
}

/// An airport-like L across the straight line: a 30 km runway block with a 10 km terminal
/// arm reaching north, its re-entrant corner facing the start.
fn airport() -> Vec<Point> {
    ring(&[
        (40e3, 20e3),
        (70e3, 20e3),
        (70e3, 32e3),
        (50e3, 32e3),
        (50e3, 45e3),
        (40e3, 45e3),
    ])
}

#[test]
fn routes_go_round_a_concave_no_fly_zone_with_every_planner() {
    for (algorithm, step, weight, margin) in [
        (Algorithm::Astar, 1000.0, 0.0, 0.0),
        (Algorithm::Astar, 1000.0, 1.0, 300.0),
        (Algorithm::Astar, 250.0, 0.0, 300.0),
        (Algorithm::Astar, 100.0, 0.0, 0.0),
        (Algorithm::GridAstar, 1000.0, 0.0, 300.0),
    ] {
        let mut request = zone_request(vec![zone("airport", airport())]);
        request.algorithm = algorithm;
        request.vehicle.step_m = step;
        request.vehicle.safety_margin_m = margin;
        request.exposure_weight = weight;
        let result = plan(&request).unwrap_or_else(|e| panic!("{algorithm:?} @ {step}: {e}"));
        assert_valid_route(&request, &result);
        // Under the airport: 93.3 km exactly with no margin and no turn limit.
        let (world, _) = request.validate().unwrap();
        let exact = shortest_lethal_free_length(&world, &request.start, &request.goal).unwrap();
        let length = result.metrics.length_m;
        assert!(
            length >= exact - 1e-6,
            "{length} shorter than the exact {exact}"
        );
        // The improved A*'s shortest routes are within 0.1% of it, or of it plus the margin
        // round the two corners.
        if algorithm == Algorithm::Astar && weight == 0.0 {
            let slack = 1e-3 * exact + 2.0 * margin;
            assert!(
                length <= exact + slack,
                "{algorithm:?} @ {step}: {length} vs exact {exact}"
            );
        }
    }
}

#[test]
fn a_straight_corridor_between_two_zones_is_flown_straight() {
    // Two blocks leave a 2 km corridor along the straight line: with a 500 m margin there is
    // 1 km to fly in, and no turn is needed.
    let south = ring(&[(30e3, 0.0), (70e3, 0.0), (70e3, 29e3), (30e3, 29e3)]);
    let north = ring(&[(30e3, 31e3), (70e3, 31e3), (70e3, 60e3), (30e3, 60e3)]);
    let mut request = zone_request(vec![zone("south", south), zone("north", north)]);
    request.vehicle.safety_margin_m = 500.0;
    request.exposure_weight = 0.0;
    let result = plan(&request).unwrap();
    assert_valid_route(&request, &result);
    assert!(
        (result.metrics.length_m - 90e3).abs() < 1.0,
        "{}",
        result.metrics.length_m
    );
    // Narrower than twice the margin, it is closed.
    request.vehicle.safety_margin_m = 1100.0;
    assert_eq!(plan(&request).unwrap_err().code(), "no_route");
}

#[test]
fn zones_apply_by_altitude_and_endpoints_in_them_are_refused() {
    let mut request = zone_request(vec![zone("airport", airport())]);
    request.exposure_weight = 0.0;
    let around = plan(&request).unwrap().metrics.length_m;
    assert!(around > 90e3 + 1.0);
    // Above the zone's ceiling the straight line is free.
    request.no_fly_zones[0].ceiling_m = Some(1500.0);
    request.vehicle.cruise_altitude_m = Some(2000.0);
    let over = plan(&request).unwrap();
    assert_valid_route(&request, &over);
    assert!((over.metrics.length_m - 90e3).abs() < 1.0);
    request.vehicle.cruise_altitude_m = Some(1000.0);
    assert!((plan(&request).unwrap().metrics.length_m - around).abs() < 1.0);
    request.goal = Point::new(45e3, 30e3);
    assert_eq!(plan(&request).unwrap_err().code(), "goal_in_zone");
    request.goal = Point::new(95e3, 30e3);
    request.vehicle.safety_margin_m = 600.0;
    request.start = Point::new(39.5e3, 30e3);
    assert_eq!(plan(&request).unwrap_err().code(), "start_in_zone");
}

#[test]
fn malformed_zones_are_refused_naming_their_field() {
    let field_of = |zones| match plan(&zone_request(zones)).unwrap_err() {
        PlanError::InvalidInput { field, .. } => field,
        other => panic!("{other}"),
    };
    let bow_tie = ring(&[(40e3, 10e3), (60e3, 50e3), (60e3, 10e3), (40e3, 40e3)]);
    assert_eq!(
        field_of(vec![zone("z", bow_tie)]),
        "no_fly_zones[0].polygon"
    );
    assert_eq!(
        field_of(vec![zone("z", airport()), zone("z", airport())]),
        "no_fly_zones[1].id"
    );
    let mut upside_down = zone("z", airport());
    upside_down.floor_m = Some(500.0);
    upside_down.ceiling_m = Some(100.0);
    assert_eq!(field_of(vec![upside_down]), "no_fly_zones[0].floor_m");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    /// One to three zones (boxes or Ls, either way up) across the straight line, each
    /// leaving 12 km or more free above or below and 15 km or more between them: built to be
    /// flyable, so a route is required, and the checker finds it clear of every zone.
    #[test]
    fn routes_are_found_round_random_zones_across_the_way(
        shapes in prop::collection::vec((3e3..10e3f64, 18e3..28e3f64, any::<bool>(), any::<bool>()), 1..4),
        step in prop::sample::select(vec![250.0, 500.0, 1000.0]),
        margin in 0.0..400.0f64,
    ) {
        let zones = shapes
            .iter()
            .zip([20e3, 45e3, 70e3])
            .enumerate()
            .map(|(k, (&(width, half, north, ell), x))| {
                // A box from 30 km − half to 30 km + half, moved up or down by 6 km.
                let shift = if north { 6e3 } else { -6e3 };
                let (y0, y1) = (30e3 - half + shift, 30e3 + half + shift);
                let polygon = if ell {
                    ring(&[(x, y0), (x + width, y0), (x + width, y1 - 8e3), (x + width + 5e3, y1 - 8e3), (x + width + 5e3, y1), (x, y1)])
                } else {
                    ring(&[(x, y0), (x + width, y0), (x + width, y1), (x, y1)])
                };
                zone(&format!("z{k}"), polygon)
            })
            .collect();
        let mut request = zone_request(zones);
        request.vehicle.step_m = step;
        request.vehicle.safety_margin_m = margin;
        request.exposure_weight = 0.0;
        let result = plan(&request).map_err(|e| TestCaseError::fail(format!("{e}")))?;
        assert_valid_route(&request, &result);
    }
}

#[test]
fn the_airport_and_corridor_examples_are_flown_clear() {
    for name in ["airport-mission", "corridor-mission"] {
        let path = format!("{}/examples/{name}.json", env!("CARGO_MANIFEST_DIR"));
        let request: PlanRequest =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let result = plan(&request).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_valid_route(&request, &result);
    }
}

/// An L-shaped corridor `width` wide as the operating area: east along the bottom, then north
/// up the east side; the start heads east in it, the goal is at the top of the north leg.
fn bend_request(width: f64) -> PlanRequest {
    let mut request = zone_request(Vec::new());
    request.bounds.max = Point::new(60e3, 60e3);
    request.operating_area = Some(ring(&[
        (0.0, 0.0),
        (60e3, 0.0),
        (60e3, 60e3),
        (60e3 - width, 60e3),
        (60e3 - width, width),
        (0.0, width),
    ]));
    request.start = Point::new(5e3, width / 2.0);
    request.start_heading_deg = Some(90.0);
    request.goal = Point::new(60e3 - width / 2.0, 55e3);
    request.vehicle.safety_margin_m = 200.0;
    request.exposure_weight = 0.0;
    request
}

#[test]
fn a_bend_the_turn_circle_fits_is_flown_and_one_it_does_not_is_refused() {
    // A quarter turn of radius R cut across the bend of a corridor w wide, keeping m from its
    // walls and its inner corner, fits when R ≤ ((w − m)·√2 − m) / (√2 − 1): with R_min 1 km
    // and m = 200 m, in 6 km and in 700 m (R up to 1224 m), not in 600 m (883 m).
    for (width, step) in [(6e3, 1000.0), (6e3, 250.0), (700.0, 1000.0), (700.0, 100.0)] {
        let mut request = bend_request(width);
        request.vehicle.step_m = step;
        let result = plan(&request).unwrap_or_else(|e| panic!("{width} m @ {step}: {e}"));
        assert_valid_route(&request, &result);
    }
    let mut request = bend_request(600.0);
    request.limits = SearchLimits::new(200_000, 60_000);
    let refusal = plan(&request).unwrap_err();
    assert!(
        matches!(refusal.code(), "no_route" | "search_budget_exceeded"),
        "{refusal}"
    );
}

/// The example wgs84 mission with a QGroundControl `geoFence` as a plan file holds it: an
/// inclusion polygon, an exclusion polygon and an exclusion circle across the straight line,
/// and keys this service does not read.
fn fenced_mission() -> serde_json::Value {
    let path = format!("{}/examples/wgs84-mission.json", env!("CARGO_MANIFEST_DIR"));
    let mut mission: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    mission["geofence"] = serde_json::json!({
        "version": 2,
        "breachReturn": [47.0, 8.5, 100],
        "polygons": [
            {"inclusion": true, "version": 1,
             "polygon": [[46.85, 8.05], [46.85, 9.35], [47.65, 9.35], [47.65, 8.05]]},
            {"inclusion": false, "version": 1,
             "polygon": [[47.25, 8.85], [47.25, 8.95], [47.5, 8.95], [47.5, 8.85]]}
        ],
        "circles": [{"inclusion": false, "version": 1, "circle": {"center": [47.5, 9.1], "radius": 4000}}]
    });
    mission
}

#[test]
fn a_qgroundcontrol_geofence_is_planned_around() {
    use uav_planner::model::frame::{GeoFrame, Positions};
    let mission = fenced_mission();
    let request: PlanRequest = serde_json::from_value(mission.clone()).unwrap();
    let result = plan(&request).unwrap_or_else(|e| panic!("{e}"));
    // The same mission on the plane, the fence's shapes projected, judged by the checker:
    // inside the inclusion polygon, out of the exclusion polygon and circle.
    let frame = GeoFrame::new("origin", request.start).unwrap();
    let local = |lat: f64, lon: f64| frame.project(Point::new(lon, lat));
    let fence = &mission["geofence"];
    let ring = |k: usize| -> Vec<serde_json::Value> {
        fence["polygons"][k]["polygon"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| {
                let p = local(v[0].as_f64().unwrap(), v[1].as_f64().unwrap());
                serde_json::json!([p.x, p.y])
            })
            .collect()
    };
    let localised = Scenario::new(&request).unwrap().local;
    let mut on_plane = serde_json::to_value(&localised).unwrap();
    on_plane["operating_area"] = serde_json::json!(ring(0));
    on_plane["no_fly_zones"] = serde_json::json!([{"id": "p", "polygon": ring(1)}]);
    let mut expect = checker::expect_for(&on_plane);
    let centre = local(47.5, 9.1);
    expect.lethal.push(checker::Circle {
        x: centre.x,
        y: centre.y,
        r: 4000.0,
        motion: checker::Motion::STILL,
    });
    let mut route = result.route.clone();
    route.map_positions(&|p| frame.project(p));
    checker::check_route(&serde_json::to_value(&route).unwrap(), &expect)
        .unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn geofences_are_refused_where_they_cannot_be_read() {
    let field = |mission: serde_json::Value| {
        let request: PlanRequest = serde_json::from_value(mission).unwrap();
        match plan(&request).unwrap_err() {
            PlanError::InvalidInput { field, .. } => field,
            other => panic!("{other}"),
        }
    };
    let mut local = fenced_mission();
    local["frame"] = serde_json::json!("local");
    assert_eq!(field(local), "geofence");
    let mut bow_tie = fenced_mission();
    bow_tie["geofence"]["polygons"][1]["polygon"] =
        serde_json::json!([[47.25, 8.85], [47.5, 8.95], [47.25, 8.95], [47.5, 8.85]]);
    assert_eq!(field(bow_tie), "geofence.polygons[1]");
    let mut flat = fenced_mission();
    flat["geofence"]["circles"][0]["circle"]["radius"] = serde_json::json!(0);
    assert_eq!(field(flat), "geofence.circles[0].circle.radius");
}

#[test]
fn the_pure_field_is_pushed_round_a_no_fly_zone() {
    // Zones 10 km long across or beside the straight line: the field's push from the nearest
    // edge carries the pure APF round the offset ones; the wide one dead ahead is its classic
    // local minimum.
    let square = |y0: f64, y1: f64| ring(&[(45e3, y0), (55e3, y0), (55e3, y1), (45e3, y1)]);
    for (y0, y1) in [(28e3, 36e3), (25e3, 33e3), (29e3, 31e3)] {
        let mut request = zone_request(vec![zone("z", square(y0, y1))]);
        request.algorithm = Algorithm::Apf;
        let result = plan(&request).unwrap_or_else(|e| panic!("{y0}-{y1}: {e}"));
        assert_valid_route(&request, &result);
    }
    let mut request = zone_request(vec![zone("z", square(20e3, 40e3))]);
    request.algorithm = Algorithm::Apf;
    assert_eq!(plan(&request).unwrap_err().code(), "local_minimum");
}

#[test]
fn a_geojson_polygon_is_a_zone_like_its_ring() {
    let path = format!("{}/examples/wgs84-mission.json", env!("CARGO_MANIFEST_DIR"));
    let mission: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    // A lake-shaped zone across the way, as a ring and as a closed GeoJSON ring with
    // altitudes.
    let ring = serde_json::json!([[8.9, 47.3], [9.05, 47.25], [9.1, 47.45], [8.95, 47.5]]);
    let geojson = serde_json::json!({"type": "Polygon", "coordinates": [[
        [8.9, 47.3, 400.0], [9.05, 47.25, 400.0], [9.1, 47.45, 400.0], [8.95, 47.5, 400.0], [8.9, 47.3, 400.0]
    ]]});
    let route_with = |polygon: serde_json::Value| {
        let mut request = mission.clone();
        request["no_fly_zones"] = serde_json::json!([{"id": "lake", "polygon": polygon}]);
        let request: PlanRequest = serde_json::from_value(request)?;
        Ok::<_, Box<dyn std::error::Error>>(plan(&request)?.route)
    };
    let as_ring = route_with(ring).unwrap();
    assert_eq!(route_with(geojson).unwrap(), as_ring);
    let straight = route_with(serde_json::json!([
        [8.2, 46.82],
        [8.3, 46.82],
        [8.25, 46.85]
    ]))
    .unwrap();
    assert_ne!(as_ring, straight, "the lake bends the route");
    // Holes are not taken, and a geometry must be a Polygon.
    let holed = serde_json::json!({"type": "Polygon", "coordinates": [
        [[8.9, 47.3], [9.1, 47.3], [9.1, 47.5], [8.9, 47.3]],
        [[8.95, 47.35], [9.0, 47.35], [9.0, 47.4], [8.95, 47.35]]
    ]});
    let refusal = route_with(holed).unwrap_err().to_string();
    assert!(refusal.contains("one ring"), "{refusal}");
    let line = serde_json::json!({"type": "LineString", "coordinates": [[8.9, 47.3], [9.1, 47.3]]});
    assert!(route_with(line).is_err());
}

#[test]
fn several_inclusion_fences_make_their_union_the_operating_area() {
    use uav_planner::model::frame::{GeoFrame, Positions};
    let path = format!("{}/examples/wgs84-mission.json", env!("CARGO_MANIFEST_DIR"));
    let mut mission: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    // A southern band and an eastern one make an L from the start (8.1°E 46.9°N) to the goal
    // (9.3°E 47.6°N); a third fence lies apart from both.
    let inclusion = |ring: serde_json::Value| serde_json::json!({"inclusion": true, "version": 1, "polygon": ring});
    mission["geofence"] = serde_json::json!({"version": 2, "circles": [], "polygons": [
        inclusion(serde_json::json!([[46.85, 8.05], [46.85, 9.35], [47.05, 9.35], [47.05, 8.05]])),
        inclusion(serde_json::json!([[46.85, 9.15], [46.85, 9.35], [47.65, 9.35], [47.65, 9.15]])),
        inclusion(serde_json::json!([[47.4, 8.1], [47.4, 8.3], [47.6, 8.3], [47.6, 8.1]])),
    ]});
    let request: PlanRequest = serde_json::from_value(mission.clone()).unwrap();
    let result = plan(&request).unwrap_or_else(|e| panic!("{e}"));
    // On the plane, the flown path sampled densely is inside one band or the other (the
    // fences' edges straight on the plane), and the checker finds it clear of the threat.
    let frame = GeoFrame::new("origin", request.start).unwrap();
    let band = |k: usize| -> Vec<Point> {
        mission["geofence"]["polygons"][k]["polygon"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| frame.project(Point::new(v[1].as_f64().unwrap(), v[0].as_f64().unwrap())))
            .collect()
    };
    let inside = |ring: &[Point], p: &Point| {
        let mut inside = false;
        for k in 0..ring.len() {
            let (a, b) = (ring[k], ring[(k + 1) % ring.len()]);
            if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y) {
                inside = !inside;
            }
        }
        inside
    };
    let (south, east) = (band(0), band(1));
    let mut route = result.route.clone();
    route.map_positions(&|p| frame.project(p));
    for element in &route.path {
        let samples = 1000;
        for i in 0..=samples {
            let p = element
                .pose_at(element.length() * f64::from(i) / f64::from(samples))
                .0;
            assert!(
                inside(&south, &p) || inside(&east, &p),
                "{p} leaves both bands"
            );
        }
    }
    let localised = Scenario::new(&request).unwrap().local;
    let mut on_plane = serde_json::to_value(&localised).unwrap();
    on_plane["operating_area"] = serde_json::Value::Null;
    on_plane["no_fly_zones"] = serde_json::json!([]);
    checker::check_route(
        &serde_json::to_value(&route).unwrap(),
        &checker::expect_for(&on_plane),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    // A goal in the fence apart cannot be reached inside the union.
    mission["goal"] = serde_json::json!([8.2, 47.5]);
    let request: PlanRequest = serde_json::from_value(mission).unwrap();
    assert_eq!(plan(&request).unwrap_err().code(), "out_of_operating_area");
}

#[test]
fn routes_carry_the_time_they_pass_each_waypoint() {
    // The improved A*'s routes, and the pure field's (hundreds of small corners) where it
    // arrives.
    for (n, algorithm) in (1..=4)
        .map(|n| (n, Algorithm::Astar))
        .chain([(1, Algorithm::Apf), (2, Algorithm::Apf)])
    {
        let mut request = scenario(n);
        request.algorithm = algorithm;
        let result = plan(&request).unwrap();
        let route = &result.route;
        let speed = request.vehicle.speed_mps;
        assert_eq!(route.eta_s.len(), route.waypoints.len(), "paper-{n}");
        assert!(route.eta_s[0].abs() < 1e-12);
        let arrival = result.metrics.length_m / speed;
        assert!(
            (route.eta_s.last().unwrap() - arrival).abs() < 1e-6,
            "paper-{n}"
        );
        assert!(
            route.eta_s.windows(2).all(|w| w[0] <= w[1]),
            "paper-{n}: {:?}",
            route.eta_s
        );
        // Sampled densely along the flown path, the sample nearest each corner is flown at
        // its ETA, to a sample's time.
        let (mut samples, mut along, mut gap) = (Vec::new(), 0.0, 0.0f64);
        for element in &route.path {
            let length = element.length();
            for i in 0..=2000 {
                let s = length * f64::from(i) / 2000.0;
                samples.push((element.pose_at(s).0, (along + s) / speed));
            }
            gap = gap.max(length / 2000.0);
            along += length;
        }
        for (w, eta) in route.waypoints.iter().zip(&route.eta_s) {
            let (_, at) = samples
                .iter()
                .min_by(|a, b| (a.0 - w).norm().total_cmp(&(b.0 - w).norm()))
                .unwrap();
            assert!(
                (at - eta).abs() <= gap / speed + 1e-6,
                "paper-{n}: {w} at {at} s, eta {eta} s"
            );
        }
    }
}
