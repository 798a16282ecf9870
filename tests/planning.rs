//! The planning core's acceptance tests: the paper scenarios, route quality against the
//! exact tangent-graph oracle, and properties over random worlds.

use proptest::prelude::*;
use uav_planner::dynamic::apf::ApfParams;
use uav_planner::model::frame::Frame;
use uav_planner::{
    Algorithm, Bounds, Plan, PlanError, PlanRequest, Point, SearchLimits, Threat, Vehicle, plan,
    shortest_lethal_free_length,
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
        };
        let Ok((world, _)) = request.validate() else {
            return Ok(());
        };
        // Keep the endpoints a step clear of every lethal circle.
        let near = |p: &Point| world.zones.iter().any(|z| (p - z.center).norm() < z.lethal_radius + 1000.0);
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
        });
        x += 2.0 * d + room;
    }
    let goal_x = x - d;
    PlanRequest {
        bounds: Bounds {
            min: Point::new(0.0, 0.0),
            max: Point::new(goal_x + start_x, height),
        },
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
        },
        threats,
        algorithm: Algorithm::Astar,
        exposure_weight: 0.0,
        limits: SearchLimits::new(5_000_000, 600_000),
        apf: ApfParams::default(),
        frame: Frame::Local,
        origin: None,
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
