//! The hybrid's detours at every vehicle scale (issue 13): on generated missions with an
//! unknown threat across the route and room to go around, every mission reaches the goal on
//! a path the independent checker finds clear, at least 90% of the detours are the field's,
//! and a replan is refused only when the static planner from the same pose refuses too.

use proptest::prelude::*;
use uav_planner::dynamic::hybrid::{DetourMethod, Pose, ReplanSettings, replan_route};
use uav_planner::dynamic::mission::{MissionEvent, MissionOutcome};
use uav_planner::model::geometry::angle_to_heading_deg;
use uav_planner::model::world::Sighting;
use uav_planner::{Detection, Mission, simulate};
use uav_planner::{World, plan};

mod checker;
mod scales;

/// Missions drawn per setting: enough for a 90% share to mean something.
const MISSIONS_PER_SETTING: usize = 20;

/// What the flown path must satisfy: every lethal circle, known and unknown.
fn truth(mission: &Mission) -> checker::Expect {
    checker::expect_for_mission(&serde_json::to_value(mission).unwrap())
}

#[test]
fn the_field_makes_nine_in_ten_detours_at_every_scale() {
    for (step, r_min) in scales::SETTINGS {
        let (mut detours, mut by_field) = (0, 0);
        for (i, mission) in scales::sample(step, r_min, MISSIONS_PER_SETTING)
            .iter()
            .enumerate()
        {
            let report = simulate(mission).unwrap();
            let at = format!("step {step} m, R_min {r_min} m, mission {i}");
            assert_eq!(
                report.outcome,
                MissionOutcome::ReachesGoal,
                "{at}: {:?}",
                report.events
            );
            let flown = serde_json::to_value(&report.flown_route).unwrap();
            checker::check_route(&flown, &truth(mission))
                .unwrap_or_else(|e| panic!("{at}: unsafe flight: {e}"));
            let made: Vec<DetourMethod> = report
                .events
                .iter()
                .filter_map(|e| match e {
                    MissionEvent::Detour { detour } => Some(detour.method),
                    _ => None,
                })
                .collect();
            assert!(
                !made.is_empty(),
                "{at}: the threat across the route was not avoided"
            );
            detours += made.len();
            by_field += made.iter().filter(|m| **m == DetourMethod::Apf).count();
        }
        assert!(
            10 * by_field >= 9 * detours,
            "step {step} m, R_min {r_min} m: {by_field} of {detours} detours by the field"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// The threat is sensed late (0.1–1.5u before its lethal circle), so that some replans
    /// have no way out; each refusal must be one the static planner, asked from the same pose
    /// and heading with the same threats and limits, makes too. Both are held to 100 000
    /// expansions: a refusal spends all of them, several times over in the replan's
    /// fallbacks, which an unoptimised build takes minutes over at the default.
    #[test]
    fn a_replan_is_refused_only_when_the_static_planner_refuses(
        mission in (0..scales::SETTINGS.len()).prop_flat_map(|i| {
            let (step, r_min) = scales::SETTINGS[i];
            scales::missions(step, r_min)
        }),
        late in 0.1..1.5f64,
    ) {
        let mut mission = mission;
        mission.plan.limits.max_expansions = 100_000;
        let vehicle = mission.plan.vehicle;
        let u = scales::effective_turn_radius(vehicle.step_m, vehicle.min_turn_radius_m)
            .max(vehicle.step_m);
        let Detection::Threat(threat) = &mut mission.unknown_threats[0] else {
            unreachable!("the scale missions hide threats")
        };
        threat.r_max_m = threat.r_min_m + late * u;
        let threat = threat.clone();
        let planned = plan(&mission.plan).unwrap();
        let sensing = mission.plan.vehicle.radar_range_m + threat.r_max_m;
        let Some((element, s)) = planned
            .route
            .path
            .iter()
            .find_map(|e| e.first_entry(&threat.center, sensing).map(|s| (e, s)))
        else {
            return Ok(());
        };
        let (position, heading) = element.pose_at(s);
        let known =
            World::new(mission.plan.bounds, vehicle, mission.plan.threats.clone()).unwrap();
        let settings = ReplanSettings {
            apf: mission.plan.apf,
            exposure_weight: mission.plan.exposure_weight,
            limits: mission.plan.limits,
        };
        let pose = Pose {
            position,
            heading: Some(heading),
            turn_remaining_m: 0.0,
            time_s: 0.0,
        };
        let replanned = replan_route(
            &known,
            &planned.route.waypoints,
            &pose,
            &[Sighting::Threat(threat.clone())],
            &settings,
        );
        if let Err(refusal) = replanned {
            let mut from_pose = mission.plan.clone();
            from_pose.start = position;
            from_pose.start_heading_deg = Some(angle_to_heading_deg(heading));
            from_pose.threats.push(threat);
            prop_assert!(
                plan(&from_pose).is_err(),
                "replan refused ({refusal}) where the static planner finds a route"
            );
        }
    }
}
