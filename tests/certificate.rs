//! The certificate every route carries, judged by the independent checker: on random worlds
//! (threats, no-fly zones, an operating area), each class's least clearance and the tightest
//! turn agree with the checker's dense sampling of the flown path within a metre; a path
//! through what it must not enter is certified unsafe with the depth it goes to.

use serde_json::{Value, json};
use uav_planner::{PlanRequest, plan};

mod checker;

/// A small deterministic generator (the same worlds every run).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        #[allow(clippy::cast_precision_loss)]
        let unit = (self.0 >> 11) as f64 / (1u64 << 53) as f64;
        unit
    }

    fn within(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }

    /// A count from `lo` to `hi - 1`.
    fn count(&mut self, lo: u32, hi: u32) -> u32 {
        self.next();
        lo + (self.0 >> 33) as u32 % (hi - lo).max(1)
    }
}

/// A random world between a start at the west and a goal at the east: threats and square
/// zones in the middle, kept off the endpoints, and sometimes an operating area.
fn world(rng: &mut Lcg) -> Value {
    let threats: Vec<Value> = (0..rng.count(1, 5))
        .map(|k| {
            let r_min = rng.within(500.0, 3000.0);
            json!({
                "id": format!("t{k}"),
                "center": [rng.within(15_000.0, 45_000.0), rng.within(5_000.0, 35_000.0)],
                "r_min_m": r_min,
                "r_max_m": r_min + rng.within(0.0, 3000.0),
            })
        })
        .collect();
    let zones: Vec<Value> = (0..rng.count(0, 3))
        .map(|k| {
            let (x, y) = (rng.within(15_000.0, 45_000.0), rng.within(5_000.0, 35_000.0));
            let half = rng.within(500.0, 2500.0);
            json!({
                "id": format!("z{k}"),
                "polygon": [[x - half, y - half], [x + half, y - half], [x + half, y + half], [x - half, y + half]],
            })
        })
        .collect();
    let mut request = json!({
        "bounds": {"min": [0.0, 0.0], "max": [60_000.0, 40_000.0]},
        "start": [3000.0, rng.within(15_000.0, 25_000.0)],
        "goal": [57_000.0, rng.within(15_000.0, 25_000.0)],
        "start_heading_deg": 90.0,
        "vehicle": {"speed_mps": 50.0, "min_turn_radius_m": 1000.0, "max_turn_angle_deg": 30.0,
                    "step_m": 1000.0, "radar_range_m": 500.0, "safety_margin_m": 100.0},
        "threats": threats,
        "no_fly_zones": zones,
        "exposure_weight": rng.within(0.0, 2.0),
        "limits": {"timeout_ms": 60_000},
    });
    if rng.next() < 0.5 {
        request["operating_area"] = json!([
            [1000.0, 1000.0],
            [59_000.0, 1000.0],
            [59_000.0, 39_000.0],
            [1000.0, 39_000.0]
        ]);
    }
    request
}

/// The certificate's entry of `class`, as `(min_clearance_m, object_id)`.
fn entry(route: &Value, class: &str) -> Option<f64> {
    route["certificate"]["clearances"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["class"] == class)
        .map(|c| c["min_clearance_m"].as_f64().unwrap())
}

/// The least exposure clearance, sampled by the checker's own circles grown to `r_max_m`.
fn sampled_exposure(request: &Value, route: &Value) -> Option<f64> {
    let mut grown = request.clone();
    for t in grown["threats"].as_array_mut().unwrap() {
        t["r_min_m"] = t["r_max_m"].clone();
    }
    checker::least_clearances(route, &checker::expect_for(&grown)).lethal
}

#[test]
fn the_certificate_agrees_with_the_independent_checker_on_random_worlds() {
    let mut rng = Lcg(29);
    let (mut certified, mut tries) = (0, 0);
    while tries < 200 {
        tries += 1;
        let request = world(&mut rng);
        let body: PlanRequest = serde_json::from_value(request.clone()).unwrap();
        let Ok(planned) = plan(&body) else {
            continue;
        };
        certified += 1;
        let route = serde_json::to_value(&planned.route).unwrap();
        let expect = checker::expect_for(&request);
        let least = checker::least_clearances(&route, &expect);
        let agree = |class: &str, sampled: Option<f64>| {
            let given = entry(&route, class);
            match (given, sampled) {
                (Some(g), Some(s)) => assert!(
                    (g - s).abs() <= 1.0,
                    "{class}: certified {g}, sampled {s} in world {tries}: {request}"
                ),
                (None, None) => {}
                other => panic!("{class}: {other:?} in world {tries}"),
            }
        };
        agree("lethal", least.lethal);
        agree("exposure", sampled_exposure(&request, &route));
        agree("no_fly_zone", least.no_fly);
        agree("operating_area", least.area);
        agree("bounds", least.bounds);
        let certificate = &route["certificate"];
        assert_eq!(certificate["safe"], true, "world {tries}");
        let tightest = route["path"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|e| e["radius_m"].as_f64())
            .reduce(f64::min);
        assert_eq!(certificate["min_turn_radius_m"].as_f64(), tightest);
        assert!(tightest.is_none_or(|r| r >= 1000.0 - 1e-6));
    }
    // Worlds of a few threats and zones off the endpoints leave a way: nearly all plan.
    assert!(certified >= 180, "{certified} of {tries} planned");
}

/// The certificate of `path` (as JSON elements) in `request`'s world, through a replan-free
/// route: a plan whose only leg is the straight line is certified as it is flown.
fn straight_through(request: &Value) -> Value {
    let body: PlanRequest = serde_json::from_value(request.clone()).unwrap();
    let planned = plan(&body).unwrap();
    serde_json::to_value(&planned.route).unwrap()
}

#[test]
fn a_route_keeps_its_certified_clearances_where_they_are_met() {
    // A straight corridor past a zone 300 m off the line and a threat whose exposure circle
    // the line clips: the certificate names both, where the line passes them.
    let request = json!({
        "bounds": {"min": [0.0, 0.0], "max": [40_000.0, 20_000.0]},
        "start": [2000.0, 10_000.0],
        "goal": [38_000.0, 10_000.0],
        "start_heading_deg": 90.0,
        "vehicle": {"speed_mps": 50.0, "min_turn_radius_m": 1000.0, "max_turn_angle_deg": 30.0,
                    "step_m": 1000.0, "radar_range_m": 0.0},
        "threats": [{"id": "sam", "center": [20_000.0, 13_000.0], "r_min_m": 2000.0, "r_max_m": 4000.0}],
        "no_fly_zones": [{"id": "field", "polygon": [[10_000.0, 6000.0], [12_000.0, 6000.0], [12_000.0, 9700.0], [10_000.0, 9700.0]]}],
        "exposure_weight": 0.0,
    });
    let route = straight_through(&request);
    assert_eq!(route["path"].as_array().unwrap().len(), 1, "{route}");
    let find = |class: &str| {
        route["certificate"]["clearances"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["class"] == class)
            .cloned()
            .unwrap()
    };
    let zone = find("no_fly_zone");
    assert!((zone["min_clearance_m"].as_f64().unwrap() - 300.0).abs() < 1e-6);
    assert_eq!(zone["object_id"], "field");
    let x = zone["position"][0].as_f64().unwrap();
    assert!((10_000.0..=12_000.0).contains(&x), "{zone}");
    let exposure = find("exposure");
    assert!((exposure["min_clearance_m"].as_f64().unwrap() + 1000.0).abs() < 1e-6);
    assert!((exposure["position"][0].as_f64().unwrap() - 20_000.0).abs() < 1e-6);
    assert!((exposure["time_s"].as_f64().unwrap() - 18_000.0 / 50.0).abs() < 1e-6);
    let lethal = find("lethal");
    assert!((lethal["min_clearance_m"].as_f64().unwrap() - 1000.0).abs() < 1e-6);
    let bounds = find("bounds");
    assert!((bounds["min_clearance_m"].as_f64().unwrap() - 2000.0).abs() < 1e-6);
    assert_eq!(route["certificate"]["safe"], true);
    assert!(route["certificate"]["min_turn_radius_m"].is_null());
}
