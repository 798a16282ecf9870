//! The WGS84 frame end to end through the library: plans and missions given in longitude and
//! latitude answer in longitude and latitude, with lengths that match the geodesic ones and
//! routes that keep the geodesic clearance from every threat.
// Drives the service (its router, binary or stores): needs the `service` feature.
#![cfg(feature = "service")]

mod common;

use common::{geographic_scenario, scenario};
use geographiclib_rs::{Geodesic, InverseGeodesic};
use uav_planner::dynamic::mission::MissionOutcome;
use uav_planner::{Mission, simulate};
use uav_planner::{PlanRequest, Point, plan};

fn geodesic_m(a: &Point, b: &Point) -> f64 {
    Geodesic::wgs84().inverse(a.y, a.x, b.y, b.x)
}

#[test]
fn a_300_km_mission_planned_in_wgs84_has_its_geodesic_length_and_clearance() {
    // Paper scenario 3 scaled to a 300 km square in the Alps.
    let mission = geographic_scenario(3, [8.5, 47.0], 300.0 / 130.0);
    let request: PlanRequest = serde_json::from_value(mission.clone()).unwrap();
    let planned = plan(&request).unwrap();
    let route = &planned.route.waypoints;
    assert!(geodesic_m(&route[0], &request.start) < 0.01);
    assert!(geodesic_m(route.last().unwrap(), &request.goal) < 0.01);
    let geodesic_length: f64 = route.windows(2).map(|w| geodesic_m(&w[0], &w[1])).sum();
    let relative = (planned.metrics.length_m - geodesic_length).abs() / geodesic_length;
    assert!(geodesic_length > 300_000.0, "{geodesic_length}");
    assert!(
        relative < 1e-3,
        "planned {} vs geodesic {geodesic_length}",
        planned.metrics.length_m
    );
    let radar = request.vehicle.radar_range_m;
    for w in route.windows(2) {
        assert!(request.bounds.contains(&w[0]), "{:?} leaves the area", w[0]);
        for i in 0..=10 {
            let p = w[0] + (w[1] - w[0]) * (f64::from(i) / 10.0);
            for t in &request.threats {
                let clearance = geodesic_m(&p, &t.center) - (radar + t.r_min_m);
                // 0.1% of the distance: the plane's scale error.
                assert!(
                    clearance > -1e-3 * geodesic_m(&p, &t.center),
                    "{p:?} in {}",
                    t.id
                );
            }
        }
    }
}

#[test]
fn paper_mission_1_in_wgs84_flies_as_in_the_local_frame() {
    let local: Mission = serde_json::from_value(scenario(1)).unwrap();
    let geographic: Mission =
        serde_json::from_value(geographic_scenario(1, [-122.3, 37.6], 1.0)).unwrap();
    let (flat, round) = (simulate(&local).unwrap(), simulate(&geographic).unwrap());
    assert_eq!(round.outcome, MissionOutcome::ReachesGoal);
    assert_eq!(round.detours, flat.detours);
    let end = round.flown_route.waypoints.last().unwrap();
    assert!(geodesic_m(end, &geographic.plan.goal) < 0.01);
    let relative = (round.metrics.length_m - flat.metrics.length_m).abs() / flat.metrics.length_m;
    assert!(
        relative < 0.02,
        "{} vs {}",
        round.metrics.length_m,
        flat.metrics.length_m
    );
}

#[test]
fn geographic_positions_out_of_range_name_their_field() {
    let mut mission = geographic_scenario(1, [10.0, 45.0], 1.0);
    mission["goal"] = serde_json::json!([10.0, 95.0]);
    let request: PlanRequest = serde_json::from_value(mission).unwrap();
    let refusal = plan(&request).unwrap_err();
    assert_eq!(refusal.code(), "invalid_input");
    assert!(refusal.to_string().contains("goal[1]"), "{refusal}");
    // Outside the operating area: named in the request's own frame.
    let mut mission = geographic_scenario(1, [10.0, 45.0], 1.0);
    let east = mission["bounds"]["max"][0].as_f64().unwrap() + 0.01;
    mission["goal"] = serde_json::json!([east, 45.0]);
    let request: PlanRequest = serde_json::from_value(mission).unwrap();
    let refusal = plan(&request).unwrap_err();
    assert_eq!(refusal.code(), "out_of_bounds");
    match refusal {
        uav_planner::PlanError::OutOfBounds { x, y, .. } => {
            assert!(
                (x - east).abs() < 1e-9 && (y - 45.0).abs() < 1e-9,
                "{x}, {y}"
            );
        }
        other => panic!("{other}"),
    }
    let mut local = scenario(1);
    local["origin"] = serde_json::json!([10.0, 45.0]);
    let request: PlanRequest = serde_json::from_value(local).unwrap();
    assert!(plan(&request).unwrap_err().to_string().contains("origin"));
}
