//! The paper's hybrid: keep the static route, and when the radar senses a new threat that
//! touches the rest of it, steer from the aircraft's pose A to a rejoin point B past the
//! threat with a goal-relieved potential field, splice that detour in, and fall back to the
//! improved A* where the field fails or its detour cannot be flown.

use crate::apf::{ApfParams, Field, Flight, FlightEnd};
use crate::astar::turn_and_shoot;
use crate::error::PlanError;
use crate::frame::Positions;
use crate::geometry::{
    Point, direction, heading_deg_to_angle, segment_point_distance, split_along,
};
use crate::planner::{PlanRequest, Problem, SearchAlgorithm, plan_in};
use crate::route::{Departure, Route, RouteMetrics, check_flyable, measure};
use crate::search::SearchLimits;
use crate::world::{Threat, World};
use serde::{Deserialize, Serialize};
use std::time::Instant;
use utoipa::ToSchema;

/// The aircraft's state when it asks for a replan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position, metres.
    pub position: Point,
    /// Heading as a math angle (radians), when known.
    pub heading: Option<f64>,
    /// Straight flight behind the aircraft since its last turn, metres, which a turn at the
    /// pose may use for its fillet; `None` when that is at least a full step's turn.
    pub straight_behind_m: Option<f64>,
}

impl Pose {
    /// How a new route may leave this pose: at most one step's turn, and no more than the
    /// straight flight behind the aircraft can hold the fillet of.
    #[must_use]
    pub fn departure(&self, world: &World) -> Departure {
        let step_turn = world.vehicle.max_turn_per_step();
        let max_turn = self.straight_behind_m.map_or(step_turn, |behind| {
            (2.0 * (behind.max(0.0) / world.vehicle.min_turn_radius_m).atan()).min(step_turn)
        });
        Departure::new(self.heading, max_turn)
    }
}

/// How a detour was made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum DetourMethod {
    /// The potential field from A to B.
    Apf,
    /// The improved A* from A to B, after the field failed or was not flyable.
    Astar,
    /// The improved A* from A to the goal, when no detour to B could be spliced flyably.
    AstarToGoal,
}

/// A detour spliced into a route.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Detour {
    /// Point A: where the detour leaves the old route (the pose), `[x, y]` metres.
    #[schema(value_type = Vec<f64>, min_items = 2, max_items = 2)]
    pub entry: Point,
    /// Point B: where it rejoins the old route (the goal for `astar_to_goal`).
    #[schema(value_type = Vec<f64>, min_items = 2, max_items = 2)]
    pub exit: Point,
    /// The detour's waypoints from A to B.
    #[schema(value_type = Vec<Vec<f64>>)]
    pub waypoints: Vec<Point>,
    /// How it was made.
    pub method: DetourMethod,
    /// The new threats that caused it.
    pub threat_ids: Vec<String>,
}

/// The outcome of a replan.
#[derive(Debug, Clone)]
pub struct Replan {
    /// The world with the new threats added.
    pub world: World,
    /// The whole remaining route, from the pose to the goal.
    pub route: Vec<Point>,
    /// The detour, when the route changed.
    pub detour: Option<Detour>,
    /// Ids of the detected threats that were new (not known with the same geometry).
    pub new_threat_ids: Vec<String>,
    /// Search nodes expanded by a fallback, if any.
    pub expanded_nodes: usize,
}

/// Steps along the old route past B over which a detour may rejoin it.
const REJOIN_STEPS: usize = 12;

/// Everything a replan needs besides the route and the detections.
#[derive(Debug, Clone, Copy)]
pub struct ReplanSettings {
    /// Field gains for the detour.
    pub apf: ApfParams,
    /// Exposure weight for a fallback search.
    pub exposure_weight: f64,
    /// Bounds of a fallback search.
    pub limits: SearchLimits,
}

/// The remaining route from `position`: the position, then every waypoint after the leg
/// closest to it.
#[must_use]
pub fn remaining_route(route: &[Point], position: &Point) -> Vec<Point> {
    let leg = route
        .windows(2)
        .enumerate()
        .min_by(|(_, a), (_, b)| {
            segment_point_distance(&a[0], &a[1], position)
                .total_cmp(&segment_point_distance(&b[0], &b[1], position))
        })
        .map_or(0, |(i, _)| i);
    let mut rest = vec![*position];
    rest.extend(route.iter().skip(leg + 1).filter(|p| *p != position));
    rest
}

/// What the aircraft reports when it asks for a replan, in its mission's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseReport {
    /// Position, in the mission's frame.
    pub position: Point,
    /// True heading, degrees clockwise from north.
    pub heading_deg: Option<f64>,
    /// Straight flight since the last turn, metres (see [`Pose::straight_behind_m`]).
    pub straight_behind_m: Option<f64>,
}

/// A replan of a planned mission, in the mission's frame.
#[derive(Debug, Clone)]
pub struct MissionReplan {
    /// The whole remaining route, from the pose to the goal.
    pub route: Vec<Point>,
    /// The detour, when the route changed.
    pub detour: Option<Detour>,
    /// The mission's threats with the new detections merged in, as the request gave them.
    pub threats: Vec<Threat>,
    /// Ids of the detected threats that were new.
    pub new_threat_ids: Vec<String>,
    /// Metrics of the remaining route.
    pub metrics: RouteMetrics,
}

/// Replans `request`'s route `route` (both in the request's frame, local or `wgs84`) from
/// `pose` around `detected` threats.
///
/// # Errors
/// Positions that cannot be placed in the frame, and [`replan`]'s errors.
pub fn replan_mission(
    request: &PlanRequest,
    route: &[Point],
    pose: &PoseReport,
    detected: &[Threat],
) -> Result<MissionReplan, PlanError> {
    let (local, geo) = request.localised()?;
    let known = World::new(local.bounds, local.vehicle, local.threats.clone())?;
    let (position, local_route, local_detected) = match &geo {
        Some(geo) => (
            geo.to_local("pose.position", pose.position)?,
            route.iter().map(|p| geo.project(*p)).collect(),
            geo.local_threats("detected_threats", detected)?,
        ),
        None => (pose.position, route.to_vec(), detected.to_vec()),
    };
    let heading_deg = match &geo {
        Some(geo) => pose.heading_deg.map(|h| geo.heading_to_local(position, h)),
        None => pose.heading_deg,
    };
    let local_pose = Pose {
        position,
        heading: heading_deg.map(heading_deg_to_angle),
        straight_behind_m: pose.straight_behind_m,
    };
    let settings = ReplanSettings {
        apf: local.apf,
        exposure_weight: local.exposure_weight,
        limits: local.limits,
    };
    let r = replan(
        &known,
        &local_route,
        &local_pose,
        &local_detected,
        &settings,
    )?;
    let metrics = measure(
        &r.world,
        &Route {
            waypoints: r.route.clone(),
        },
        local_pose.heading,
        r.expanded_nodes,
        0.0,
    );
    // Threats are kept as the request gave them, so that a re-reported one compares equal.
    let mut threats: Vec<Threat> = request
        .threats
        .iter()
        .filter(|t| !r.new_threat_ids.contains(&t.id))
        .cloned()
        .collect();
    threats.extend(
        detected
            .iter()
            .filter(|t| r.new_threat_ids.contains(&t.id))
            .cloned(),
    );
    let (mut route, mut detour) = (r.route, r.detour);
    if let Some(geo) = &geo {
        let to_geographic = |p| geo.to_geographic(p);
        route.map_positions(&to_geographic);
        detour.map_positions(&to_geographic);
    }
    Ok(MissionReplan {
        route,
        detour,
        threats,
        new_threat_ids: r.new_threat_ids,
        metrics,
    })
}

/// Replans `route` (from the pose onward) for `detected` threats.
///
/// # Errors
/// Validation of the new threats, or the fallback search's failure when neither the field
/// nor the search can get around them.
pub fn replan(
    known: &World,
    route: &[Point],
    pose: &Pose,
    detected: &[Threat],
    settings: &ReplanSettings,
) -> Result<Replan, PlanError> {
    let began = Instant::now();
    let (world, new) = merge_detections(known, detected)?;
    let remaining = remaining_route(route, &pose.position);
    let new_threat_ids: Vec<String> = new.iter().map(|t| t.id.clone()).collect();
    // A new threat matters when the rest of the route comes within its exposure circle.
    let radar = known.vehicle.radar_range_m;
    let affecting: Vec<&Threat> = new
        .iter()
        .copied()
        .filter(|t| {
            remaining
                .windows(2)
                .any(|w| segment_point_distance(&w[0], &w[1], &t.center) < radar + t.r_max_m)
        })
        .collect();
    if affecting.is_empty() {
        return Ok(Replan {
            world,
            route: remaining,
            detour: None,
            new_threat_ids,
            expanded_nodes: 0,
        });
    }
    let (route, detour, expanded_nodes) =
        detour_around(&world, &remaining, pose, &affecting, settings, began)?;
    Ok(Replan {
        world,
        route,
        detour: Some(detour),
        new_threat_ids,
        expanded_nodes,
    })
}

/// The new route around the `affecting` threats, its detour and the nodes a fallback search
/// expanded: the field's detour to B if it can be spliced in flyably, else the improved A*
/// to B, else the improved A* to the goal.
fn detour_around(
    world: &World,
    remaining: &[Point],
    pose: &Pose,
    affecting: &[&Threat],
    settings: &ReplanSettings,
    began: Instant,
) -> Result<(Vec<Point>, Detour, usize), PlanError> {
    let threat_ids: Vec<String> = affecting.iter().map(|t| t.id.clone()).collect();
    let (exit, exit_leg) = rejoin_point(remaining, world, affecting, &settings.apf);
    // The old route from B on.
    let mut tail = vec![exit];
    tail.extend(remaining.iter().skip(exit_leg + 1).filter(|p| **p != exit));
    let departure = pose.departure(world);
    let r_min = world.vehicle.min_turn_radius_m;
    let phi = world.vehicle.max_turn_per_step();
    let step = world.vehicle.step_m;
    let fits = |whole: &[Point]| {
        whole
            .windows(2)
            .all(|w| world.segment_is_clear(&w[0], &w[1], 0.0))
            && check_flyable(whole, &departure, r_min).is_ok()
    };
    // Splices a detour that ends at B: right there when the turn onto the old route fits,
    // else through a turn-and-shoot manoeuvre onto the old route a few steps further on.
    // Returns the whole new route and the detour up to where it rejoined.
    let splice = |detour: &[Point]| -> Option<(Vec<Point>, Vec<Point>)> {
        for k in 0..=REJOIN_STEPS {
            #[allow(clippy::cast_precision_loss)]
            let (join, onward) = split_along(&tail, k as f64 * step);
            let mut joined = detour.to_vec();
            if k > 0 {
                // The detour's last leg onto B may be short; manoeuvre from the point before.
                if joined.len() > 2 {
                    joined.pop();
                }
                let n = joined.len();
                let heading = (n >= 2).then(|| direction(&joined[n - 2], &joined[n - 1]));
                let Some((manoeuvre, _)) = turn_and_shoot(
                    world,
                    joined[n - 1],
                    Departure::new(heading, phi),
                    &join,
                    |a, b| world.segment_is_clear(a, b, 0.0).then_some(0.0),
                ) else {
                    continue;
                };
                joined.extend(manoeuvre);
            }
            let mut whole = joined.clone();
            whole.extend(onward.iter().skip(1));
            if fits(&whole) {
                return Some((whole, joined));
            }
        }
        None
    };
    let made = |waypoints: Vec<Point>, method| Detour {
        entry: pose.position,
        exit: *waypoints.last().unwrap_or(&exit),
        waypoints,
        method,
        threat_ids: threat_ids.clone(),
    };
    if let Some(flown) = fly_field(world, pose.position, departure, &exit, &settings.apf)
        && let Some((whole, detour)) = splice(&flown)
    {
        return Ok((whole, made(detour, DetourMethod::Apf), 0));
    }
    let search = |goal: Point| {
        let problem = Problem {
            start: pose.position,
            departure,
            goal,
            exposure_weight: settings.exposure_weight,
            limits: settings.limits,
        };
        plan_in(world, &problem, SearchAlgorithm::Astar, began)
    };
    let goal = *remaining.last().unwrap_or(&pose.position);
    if exit != goal
        && let Ok(plan) = search(exit)
        && let Some((whole, detour)) = splice(&plan.route.waypoints)
    {
        let expanded = plan.metrics.expanded_nodes;
        return Ok((whole, made(detour, DetourMethod::Astar), expanded));
    }
    let plan = search(goal)?;
    let route = plan.route.waypoints.clone();
    let method = if exit == goal {
        DetourMethod::Astar
    } else {
        DetourMethod::AstarToGoal
    };
    let expanded = plan.metrics.expanded_nodes;
    Ok((route, made(plan.route.waypoints, method), expanded))
}

/// The world with the detections merged in, and the detections that were new: a threat
/// known with the same id and geometry is not new; one with a known id and new geometry
/// replaces the old one.
fn merge_detections<'d>(
    known: &World,
    detected: &'d [Threat],
) -> Result<(World, Vec<&'d Threat>), PlanError> {
    let new: Vec<&Threat> = detected
        .iter()
        .filter(|t| !known.threats.contains(t))
        .collect();
    let mut threats: Vec<Threat> = known
        .threats
        .iter()
        .filter(|k| !new.iter().any(|n| n.id == k.id))
        .cloned()
        .collect();
    threats.extend(new.iter().map(|t| (*t).clone()));
    Ok((World::new(known.bounds, known.vehicle, threats)?, new))
}

/// Point B and the index of the remaining route's leg it lies on: walking the route in
/// steps, the first point past the last one inside an affecting threat's influence that is
/// outside every threat's influence; the goal when there is none.
fn rejoin_point(
    remaining: &[Point],
    world: &World,
    affecting: &[&Threat],
    apf: &ApfParams,
) -> (Point, usize) {
    let step = world.vehicle.step_m;
    let influence = |t: &Threat| world.vehicle.radar_range_m + t.r_max_m + apf.influence_margin_m;
    let mut samples: Vec<(Point, usize)> = Vec::new();
    for (leg, w) in remaining.windows(2).enumerate() {
        let length = (w[1] - w[0]).norm();
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = (length / step).ceil().max(1.0) as usize;
        for k in 0..n {
            #[allow(clippy::cast_precision_loss)]
            let t = k as f64 / n as f64;
            samples.push((w[0] + (w[1] - w[0]) * t, leg));
        }
    }
    let goal = *remaining.last().expect("a remaining route has the pose");
    samples.push((goal, remaining.len().saturating_sub(2)));
    let Some(last_inside) = samples.iter().rposition(|(p, _)| {
        affecting
            .iter()
            .any(|t| (p - t.center).norm() < influence(t))
    }) else {
        return (goal, remaining.len().saturating_sub(2));
    };
    let outside_all = |p: &Point| {
        world
            .threats
            .iter()
            .all(|t| (p - t.center).norm() >= influence(t))
    };
    samples[last_inside..]
        .iter()
        .find(|(p, _)| outside_all(p))
        .copied()
        .unwrap_or((goal, remaining.len().saturating_sub(2)))
}

/// The goal-relieved field flown from the pose to `exit`, or `None` when it fails.
fn fly_field(
    world: &World,
    from: Point,
    departure: Departure,
    exit: &Point,
    apf: &ApfParams,
) -> Option<Vec<Point>> {
    let field = Field {
        zones: world.zones.clone(),
        goal: *exit,
        params: *apf,
        goal_relief: true,
    };
    let departure = Departure {
        angle: departure.angle.or_else(|| Some(direction(&from, exit))),
        ..departure
    };
    let mut flight = Flight::new(
        from,
        departure,
        world.vehicle.step_m,
        world.vehicle.max_turn_per_step(),
        world.vehicle.min_turn_radius_m,
        world.bounds,
        exit,
    );
    match flight.run(&field) {
        FlightEnd::Arrived => Some(flight.trajectory),
        FlightEnd::Failed(_) => None,
    }
}
