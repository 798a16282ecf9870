//! The paper's hybrid: keep the static route, and when the radar senses a new threat that
//! touches the rest of it, steer from the aircraft's pose A to a rejoin point B past the
//! threat with a goal-relieved potential field, splice that detour in, and fall back to the
//! improved A* where the field fails or its detour cannot be flown.

use crate::dynamic::apf::{ApfParams, Field, FieldFlight, FlightEnd};
use crate::error::{ApfFailure, NoRouteReason, PlanError};
use crate::model::flyability::{Departure, arc_corners, with_lead_in};
use crate::model::frame::Positions;
use crate::model::geometry::{
    COUNT_ROUNDING, Point, direction, polyline_length, split_along, wrap_angle,
};
use crate::model::path::{PathElement, corners, flown_path, rest_from};
use crate::model::route::Route;
use crate::model::world::{
    Checked, Clearance, MAX_LATTICE_CELLS, Sighting, Threat, Vehicle, Violation, World, Zone,
};
use crate::search::astar::{ImprovedAstar, turn_and_shoot};
use crate::search::bounded::SearchLimits;
use crate::search::plan::plan_route;
use crate::search::problem::{Plan, Problem};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::time::Instant;

/// The aircraft's state when it asks for a replan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position, metres.
    pub position: Point,
    /// Heading as a math angle (radians), when known.
    pub heading: Option<f64>,
    /// Arc at the minimum turn radius the aircraft will still fly before it can change its
    /// turn, metres (+ left, − right; 0 for none).
    pub turn_remaining_m: f64,
    /// Mission time at the pose, seconds: the new route's times count on from it.
    pub time_s: f64,
}

impl Pose {
    /// How a new route may leave this pose: the path begins here, its first step turning at
    /// most one step's worth.
    #[must_use]
    pub fn departure(&self, world: &World) -> Departure {
        Departure::at_start(self.heading, world.vehicle.max_turn_per_step())
    }

    /// The turn still being flown at `vehicle`'s minimum radius and speed, as corners after
    /// the position (arcs of more than a quarter turn as several), and the pose where it ends.
    #[must_use]
    pub fn after_turn(&self, vehicle: &Vehicle) -> (Vec<Point>, Pose) {
        let min_turn_radius = vehicle.min_turn_radius_m;
        let Some(heading) = self.heading.filter(|_| self.turn_remaining_m != 0.0) else {
            return (Vec::new(), *self);
        };
        let turn = self.turn_remaining_m / min_turn_radius;
        let (corners, at, heading) = arc_corners(self.position, heading, turn, min_turn_radius);
        let end = Pose {
            position: at,
            heading: Some(wrap_angle(heading)),
            turn_remaining_m: 0.0,
            time_s: self.time_s + self.turn_remaining_m.abs() / vehicle.speed_mps,
        };
        (corners, end)
    }
}

/// How a detour was made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Detour {
    /// Point A: where the detour leaves the old route (the pose), `[x, y]` metres.
    #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
    pub entry: Point,
    /// Point B: where it rejoins the old route (the goal for `astar_to_goal`).
    #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
    pub exit: Point,
    /// The detour's waypoints from A to B.
    #[cfg_attr(feature = "service", schema(value_type = Vec<Vec<f64>>))]
    pub waypoints: Vec<Point>,
    /// How it was made.
    pub method: DetourMethod,
    /// Why the field's detour was not used, when `method` is not `apf`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field_failure: Option<ApfFailure>,
    /// The new threats that caused it.
    pub threat_ids: Vec<String>,
}

/// The outcome of a replan.
#[derive(Debug, Clone)]
pub struct Replan {
    /// The world with the new threats added.
    pub world: World,
    /// The whole remaining route, from the pose to the goal, through the safety gate.
    pub route: Route,
    /// The detour, when new threats made one.
    pub detour: Option<Detour>,
    /// Whether the route differs from the old one's rest (a detour, a join from off the
    /// route, or a new plan), so that it needs a new version.
    pub changed: bool,
    /// Ids of the detected threats that were new (not known with the same geometry).
    pub new_threat_ids: Vec<String>,
    /// Search nodes expanded by a fallback, if any.
    pub expanded_nodes: usize,
}

/// How far along the old route past a point a join onto it is sought, in turn radii (see
/// [`crate::model::world::Vehicle::step_turn_radius`]): turning onto a line from any heading,
/// reversal included, takes at most about three turn radii along it, and the rest leaves
/// room to pass obstacles on the way.
const REJOIN_REACH_TURN_RADII: f64 = 6.0;

/// The distances along the old route past a point at which a turn-limited join onto it is
/// tried, nearest first: every step or half turn radius (whichever is longer) up to
/// [`REJOIN_REACH_TURN_RADII`], so that at most a dozen are tried at any scale.
fn rejoin_distances(vehicle: &Vehicle) -> impl Iterator<Item = f64> + Clone {
    let radius = vehicle.step_turn_radius();
    let spacing = vehicle.step_m.max(radius / 2.0);
    let reach = REJOIN_REACH_TURN_RADII * radius;
    // Less a rounding error, so that exactly twelve half radii make twelve tries.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let count = (reach / spacing - COUNT_ROUNDING).ceil() as usize;
    #[allow(clippy::cast_precision_loss)]
    (1..=count).map(move |k| k as f64 * spacing)
}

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

/// The old `route` (flown as `path`, `None` when it cannot be) from the point of its path
/// closest to `position` on, as the corners of that rest of the path: that point first (see
/// [`corners`]), the goal last.
#[must_use]
pub fn rest_of_route(
    route: &[Point],
    path: Option<&[PathElement]>,
    position: &Point,
) -> Vec<Point> {
    let rest = path
        .map(|path| rest_from(path, position))
        .unwrap_or_default();
    if rest.is_empty() {
        return route.last().map(|goal| vec![*goal]).unwrap_or_default();
    }
    corners(&rest)
}

/// Points closer than this are one point, metres.
const SAME_POINT_M: f64 = 1e-6;

/// A new path that stays within this of the old one is the old route, metres.
const SAME_ROUTE_M: f64 = 1.0;

/// Replans `route` (from the pose onward) for `detected` threats. The answer leaves the pose
/// along its heading (after the turn still being flown) and passes the safety gate: the old
/// route's rest when that is safe from the pose, else a turn-limited join onto it, a detour
/// around new threats that touch it, or a new plan to the goal.
///
/// # Errors
/// Validation of the new threats, `pose_in_threat`, and the fallback search's failure when
/// nothing safe can be flown from the pose.
pub fn replan_route(
    known: &World,
    route: &[Point],
    pose: &Pose,
    detected: &[Sighting],
    settings: &ReplanSettings,
) -> Result<Replan, PlanError> {
    let began = Instant::now();
    // One deadline for every field flight and search of this replan.
    let settings = &ReplanSettings {
        limits: settings.limits.from_now(),
        ..*settings
    };
    let (world, new) = merge_detections(known, detected)?;
    let (at, now) = (&pose.position, pose.time_s);
    if let Some(threat_id) = (world
        .lethal_circle_at(at)
        .map(|i| world.threats[i].id.as_str()))
    .or_else(|| world.moving_threat_at(at, now))
    {
        return Err(PlanError::PoseInThreat {
            threat_id: threat_id.to_owned(),
        });
    }
    let zone = match world.first_violation(Checked::Point(at), Clearance::NO_FLY) {
        Some(Violation::NoFly(k)) => Some(world.no_fly[k].id.as_str()),
        _ => None,
    };
    if let Some(zone_id) = zone.or_else(|| world.moving_zone_at(at, now)) {
        return Err(PlanError::PoseInZone {
            zone_id: zone_id.to_owned(),
        });
    }
    let goal = *route
        .last()
        .ok_or_else(|| PlanError::invalid("route", "is empty"))?;
    let r_min = world.vehicle.min_turn_radius_m;
    // At the goal nothing is left to fly, whatever turn the aircraft is in.
    let at_goal = (pose.position - goal).norm() <= SAME_POINT_M;
    let (turning, from) = if at_goal {
        (Vec::new(), *pose)
    } else {
        pose.after_turn(&world.vehicle)
    };
    // The old route as flown, read once for where the pose is on it and whether it changed.
    let old_path = flown_path(route, None, r_min).ok();
    let rest = rest_of_route(route, old_path.as_deref(), &from.position);
    let new_threat_ids: Vec<String> = new.iter().map(|s| s.id().to_owned()).collect();
    // A new threat matters when the rest of the route comes within its exposure circle, a
    // new zone when it comes within the safety margin of it, as they are when it is flown.
    let affecting: Vec<&Sighting> = new
        .iter()
        .copied()
        .filter(|s| s.touches_route(&rest, from.time_s, &known.vehicle))
        .collect();
    let (onward, detour, expanded_nodes) = if at_goal {
        (vec![goal], None, 0)
    } else {
        // The planning step is the lattice's resolution; a threat sensed closer than a few
        // steps can leave no room at that resolution although the aircraft can turn away, so
        // a refused replan is tried again at finer steps before it is given up.
        let mut fine = Cow::Borrowed(&world);
        let mut refinements = 0;
        loop {
            let tried = if affecting.is_empty() {
                keep_or_join(&fine, &rest, &from, settings, began).map(|(o, e)| (o, None, e))
            } else {
                detour_around(&fine, &rest, &from, &affecting, settings, began)
                    .map(|(o, d, e)| (o, Some(d), e))
            };
            match tried {
                Err(refusal @ PlanError::NoRoute { .. })
                    if refinements < STEP_REFINEMENTS && !settings.limits.past_deadline() =>
                {
                    fine = Cow::Owned(finer(&fine).ok_or(refusal)?);
                    refinements += 1;
                }
                other => break other?,
            }
        }
    };
    let mut whole = vec![pose.position];
    whole.extend(turning);
    whole.extend(onward.iter().skip(1));
    whole.dedup_by(|a, b| (*a - *b).norm() <= SAME_POINT_M);
    let gated = Route::gated(&world, whole, pose.heading, &goal, pose.time_s);
    let route_now = gated.map_err(|unsafe_route| PlanError::NoRoute {
        reason: NoRouteReason::NothingSafeFromPose(unsafe_route),
    })?;
    let changed = !old_path.is_some_and(|old| follows(&route_now.path, &old));
    Ok(Replan {
        world,
        route: route_now,
        detour,
        changed,
        new_threat_ids,
        expanded_nodes,
    })
}

/// Whether `path` runs along the `old` one (within [`SAME_ROUTE_M`]).
fn follows(path: &[PathElement], old: &[PathElement]) -> bool {
    const SAMPLES: usize = 8;
    path.iter().all(|e| {
        (0..=SAMPLES).all(|k| {
            #[allow(clippy::cast_precision_loss)]
            let (p, _) = e.pose_at(e.length() * k as f64 / SAMPLES as f64);
            old.iter().any(|o| o.distance_to(&p) <= SAME_ROUTE_M)
        })
    })
}

/// The rest of the old route from `from` when that is safe (with a lead-in when the pose
/// points elsewhere), else a turn-limited join onto it further on, else a new plan to the
/// goal; with the nodes a search expanded.
fn keep_or_join(
    world: &World,
    rest: &[Point],
    from: &Pose,
    settings: &ReplanSettings,
    began: Instant,
) -> Result<(Vec<Point>, usize), PlanError> {
    let departure = from.departure(world);
    let r_min = world.vehicle.min_turn_radius_m;
    let goal = *rest.last().expect("a rest of route has a point");
    let mut direct = vec![from.position];
    direct.extend(
        rest.iter()
            .skip(1)
            .filter(|p| (*p - from.position).norm() > SAME_POINT_M),
    );
    let direct = with_lead_in(&direct, &departure, r_min);
    if Route::gated(world, direct.clone(), departure.angle, &goal, from.time_s).is_ok() {
        return Ok((direct, 0));
    }
    // Join the old route a little further on: far enough to turn onto it.
    let distances = rejoin_distances(&world.vehicle);
    let leaving = (departure, from.time_s);
    if let Some((whole, _)) = splice(world, leaving, &[from.position], rest, distances) {
        return Ok((whole, 0));
    }
    let plan = search_from(world, from, goal, settings, began)?;
    let expanded = plan.metrics.expanded_nodes;
    Ok((plan.route.waypoints, expanded))
}

/// The world at half the planning step, when that is still admitted work.
fn finer(world: &World) -> Option<World> {
    let mut vehicle = world.vehicle;
    vehicle.step_m /= 2.0;
    vehicle.check_work(&world.bounds, MAX_LATTICE_CELLS).ok()?;
    world
        .rebuilt(vehicle, world.all_threats().cloned().collect())
        .ok()
}

/// Times a refused replan is tried again with the planning step halved.
const STEP_REFINEMENTS: usize = 3;

/// The improved A* from the pose to `goal`.
fn search_from(
    world: &World,
    from: &Pose,
    goal: Point,
    settings: &ReplanSettings,
    began: Instant,
) -> Result<Plan, PlanError> {
    let problem = Problem {
        start: from.position,
        departure: from.departure(world),
        goal,
        exposure_weight: settings.exposure_weight,
        limits: settings.limits,
        start_time_s: from.time_s,
        time_slack_s: 0.0,
    };
    plan_route(world, &problem, &ImprovedAstar, began)
}

/// Splices `detour` (from the pose, leaving as `departure`) into the old route `tail`: right
/// at the tail's start when the whole passes the safety gate, else through a turn-and-shoot
/// manoeuvre onto the tail `distances` further on. Returns the whole new route and the
/// detour up to where it rejoined.
fn splice(
    world: &World,
    (departure, t0): (Departure, f64),
    detour: &[Point],
    tail: &[Point],
    distances: impl IntoIterator<Item = f64>,
) -> Option<(Vec<Point>, Vec<Point>)> {
    let phi = world.vehicle.max_turn_per_step();
    let allowance = world.vehicle.step_arc_allowance();
    let goal = *tail.last()?;
    let safe =
        |whole: &[Point]| Route::gated(world, whole.to_vec(), departure.angle, &goal, t0).is_ok();
    for distance in std::iter::once(0.0).chain(distances) {
        let (join, onward) = split_along(tail, distance);
        let mut joined = detour.to_vec();
        if distance > 0.0 {
            // The detour's last leg onto B may be short; manoeuvre from the point before.
            if joined.len() > 2 {
                joined.pop();
            }
            let n = joined.len();
            let leaving = if n >= 2 {
                Departure::mid_route(Some(direction(&joined[n - 2], &joined[n - 1])), phi)
            } else {
                departure
            };
            let Some((manoeuvre, _)) =
                turn_and_shoot(world, joined[n - 1], leaving, &join, |a, b| {
                    world.segment_is_clear(a, b, allowance).then_some(0.0)
                })
            else {
                continue;
            };
            joined.extend(manoeuvre);
        }
        let mut whole = joined.clone();
        whole.extend(onward.iter().skip(1));
        whole.dedup_by(|a, b| (*a - *b).norm() <= SAME_POINT_M);
        if safe(&whole) {
            return Some((whole, joined));
        }
    }
    None
}

/// The new route around the `affecting` threats and zones, its detour and the nodes a fallback search
/// expanded: the field's detour to B if it can be spliced in safely, else the improved A* to
/// B, else the improved A* to the goal.
fn detour_around(
    world: &World,
    rest: &[Point],
    pose: &Pose,
    affecting: &[&Sighting],
    settings: &ReplanSettings,
    began: Instant,
) -> Result<(Vec<Point>, Detour, usize), PlanError> {
    let threat_ids: Vec<String> = affecting.iter().map(|s| s.id().to_owned()).collect();
    let (exit, exit_leg) = rejoin_point(rest, pose.time_s, world, affecting, &settings.apf);
    // The old route from B on.
    let mut tail = vec![exit];
    tail.extend(rest.iter().skip(exit_leg + 1).filter(|p| **p != exit));
    let departure = pose.departure(world);
    let rejoin = rejoin_distances(&world.vehicle);
    let made = |waypoints: Vec<Point>, method, field_failure| Detour {
        entry: pose.position,
        exit: *waypoints.last().unwrap_or(&exit),
        waypoints,
        method,
        field_failure,
        threat_ids: threat_ids.clone(),
    };
    let leaving = (departure, pose.time_s);
    let field_failure = match field_detours(world, pose, &exit, settings) {
        Ok(flights) => {
            let spliced = flights
                .iter()
                .find_map(|flown| splice(world, leaving, flown, &tail, rejoin.clone()));
            if let Some((whole, detour)) = spliced {
                return Ok((whole, made(detour, DetourMethod::Apf, None), 0));
            }
            ApfFailure::NoRejoin
        }
        Err(failure) => failure,
    };
    let goal = *rest.last().unwrap_or(&pose.position);
    if exit != goal
        && let Ok(plan) = search_from(world, pose, exit, settings, began)
        && let Some((whole, detour)) =
            splice(world, leaving, &plan.route.waypoints, &tail, rejoin.clone())
    {
        let expanded = plan.metrics.expanded_nodes;
        let detour = made(detour, DetourMethod::Astar, Some(field_failure));
        return Ok((whole, detour, expanded));
    }
    let plan = search_from(world, pose, goal, settings, began)?;
    let route = plan.route.waypoints.clone();
    let method = if exit == goal {
        DetourMethod::Astar
    } else {
        DetourMethod::AstarToGoal
    };
    let expanded = plan.metrics.expanded_nodes;
    Ok((
        route,
        made(plan.route.waypoints, method, Some(field_failure)),
        expanded,
    ))
}

/// The world with the detections merged in, and the detections that were new: a threat
/// known with the same id and geometry is not new; one with a known id and new geometry
/// replaces the old one.
fn merge_detections<'d>(
    known: &World,
    detected: &'d [Sighting],
) -> Result<(World, Vec<&'d Sighting>), PlanError> {
    let new: Vec<&Sighting> = detected
        .iter()
        .filter(|s| match s {
            Sighting::Threat(t) => known.all_threats().all(|k| k != t),
            Sighting::Zone(z) => known.all_no_fly().all(|k| k != z),
        })
        .collect();
    let world = known.with_sightings(new.iter().copied())?;
    Ok((world, new))
}

/// Point B and the index of the remaining route's leg it lies on: walking the route in
/// steps, the first point past the last one inside an affecting threat's influence that is
/// outside every threat's influence; the goal when there is none. There the field pulls only
/// towards B, so the flight arrives by its final approach, and [`splice`] looks for the
/// turn-limited join onto the route up to [`REJOIN_REACH_TURN_RADII`] past it.
fn rejoin_point(
    rest: &[Point],
    t0: f64,
    world: &World,
    affecting: &[&Sighting],
    apf: &ApfParams,
) -> (Point, usize) {
    let step = world.vehicle.step_m;
    let speed = world.vehicle.speed_mps;
    // Moving threats and zones reach as they are when the route passes each sample.
    let threat_reaches = |t: &Threat, p: &Point, time: f64| {
        t.motion.active_at(time)
            && (p - t.center_at(time)).norm() < apf.influence_radius(t, &world.vehicle)
    };
    // A zone's field reaches over the influence margin from its edges.
    let margin = apf.influence_margin(&world.vehicle);
    let zone_reaches = |z: &Zone, p: &Point, time: f64| {
        let seen = p - z.motion.offset_at(time);
        z.motion.active_at(time)
            && (z.polygon.contains(&seen) || z.polygon.boundary_distance(&seen) < margin)
    };
    // (point, leg, time the route passes it)
    let mut samples: Vec<(Point, usize, f64)> = Vec::new();
    let mut along = 0.0;
    for (leg, w) in rest.windows(2).enumerate() {
        let length = (w[1] - w[0]).norm();
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = (length / step).ceil().max(1.0) as usize;
        for k in 0..n {
            #[allow(clippy::cast_precision_loss)]
            let u = k as f64 / n as f64;
            samples.push((
                w[0] + (w[1] - w[0]) * u,
                leg,
                t0 + (along + u * length) / speed,
            ));
        }
        along += length;
    }
    let goal = *rest.last().expect("a rest route has the pose");
    let last_leg = rest.len().saturating_sub(2);
    samples.push((goal, last_leg, t0 + along / speed));
    let Some(last_inside) = samples.iter().rposition(|(p, _, time)| {
        affecting.iter().any(|s| match s {
            Sighting::Threat(t) => threat_reaches(t, p, *time),
            Sighting::Zone(z) => zone_reaches(z, p, *time),
        })
    }) else {
        return (goal, last_leg);
    };
    let outside_all = |p: &Point, time: f64| {
        world.all_threats().all(|t| !threat_reaches(t, p, time))
            && world.all_no_fly().all(|z| !zone_reaches(z, p, time))
    };
    samples[last_inside..]
        .iter()
        .find(|(p, _, time)| outside_all(p, *time))
        .map_or((goal, last_leg), |&(p, leg, _)| (p, leg))
}

/// The goal-relieved field's flights from the pose to `exit`, in the order to try them, or
/// how the paper's field failed: that field's flight when it arrives; when it stalls (a
/// local minimum or GNRON), the flights that arrive with circulation in either sense, the
/// shorter first.
fn field_detours(
    world: &World,
    pose: &Pose,
    exit: &Point,
    settings: &ReplanSettings,
) -> Result<Vec<Vec<Point>>, ApfFailure> {
    let from = pose.position;
    let departure = pose.departure(world);
    let departure = Departure {
        angle: departure.angle.or_else(|| Some(direction(&from, exit))),
        ..departure
    };
    let fly = |circulation: f64| {
        let mut field = Field::new(world, *exit, settings.apf, true);
        field.circulation = circulation;
        let mut flight = FieldFlight::new(from, departure, &world.vehicle, exit)
            .within(&settings.limits)
            .leaving_at(pose.time_s);
        match flight.run(&field) {
            FlightEnd::Arrived => Ok(flight.trajectory),
            FlightEnd::Failed(failure) => Err(failure),
        }
    };
    let failure = match fly(0.0) {
        Ok(flown) => return Ok(vec![flown]),
        Err(failure @ (ApfFailure::LocalMinimum | ApfFailure::GoalUnreachable)) => failure,
        Err(other) => return Err(other),
    };
    let mut round: Vec<Vec<Point>> = [1.0, -1.0]
        .into_iter()
        .filter_map(|c| fly(c).ok())
        .collect();
    if round.is_empty() {
        return Err(failure);
    }
    round.sort_by(|a, b| polyline_length(a).total_cmp(&polyline_length(b)));
    Ok(round)
}

impl Positions for Detour {
    fn map_positions(&mut self, f: &impl Fn(Point) -> Point) {
        self.entry.map_positions(f);
        self.exit.map_positions(f);
        self.waypoints.map_positions(f);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::world::tests::{bounds, paper_vehicle, threat};

    /// A 100 km square, the paper's vehicle, and `threats`.
    fn world(threats: Vec<Threat>) -> World {
        World::new(bounds(), paper_vehicle(), threats).unwrap()
    }

    fn settings(apf: ApfParams) -> ReplanSettings {
        ReplanSettings {
            apf,
            exposure_weight: 1.0,
            limits: SearchLimits {
                timeout_ms: 600_000,
                ..SearchLimits::default()
            },
        }
    }

    /// [`splice`] from t = 0 with the joins a replan tries.
    fn spliced(
        w: &World,
        departure: Departure,
        detour: &[Point],
        tail: &[Point],
    ) -> Option<(Vec<Point>, Vec<Point>)> {
        splice(
            w,
            (departure, 0.0),
            detour,
            tail,
            rejoin_distances(&w.vehicle),
        )
    }

    fn east(from: f64) -> Pose {
        Pose {
            position: Point::new(from, 50_000.0),
            heading: Some(0.0),
            turn_remaining_m: 0.0,
            time_s: 0.0,
        }
    }

    const ROUTE: [Point; 2] = [Point::new(5000.0, 50_000.0), Point::new(95_000.0, 50_000.0)];

    #[test]
    fn rejoin_distances_reach_six_turn_radii_in_at_most_a_dozen_tries_at_any_scale() {
        for (step, r_min) in [
            (1000.0, 2000.0),
            (100.0, 2000.0),
            (3000.0, 2000.0),
            (100.0, 200.0),
        ] {
            let v = Vehicle {
                step_m: step,
                min_turn_radius_m: r_min,
                ..paper_vehicle()
            };
            let distances: Vec<f64> = rejoin_distances(&v).collect();
            assert!(distances.len() <= 12, "{step}/{r_min}: {distances:?}");
            assert!(distances[0] >= step);
            let reach = *distances.last().unwrap();
            assert!(reach >= REJOIN_REACH_TURN_RADII * v.step_turn_radius() - 1e-6);
        }
    }

    #[test]
    fn the_rejoin_point_is_the_first_point_past_the_threat_outside_every_influence() {
        let w = world(vec![threat("new", 50_000.0, 50_000.0)]);
        let apf = ApfParams::default();
        let sighted = Sighting::Threat(w.threats[0].clone());
        let (b, leg) = rejoin_point(&ROUTE, 0.0, &w, &[&sighted], &apf);
        assert_eq!(leg, 0);
        let influence = apf.influence_radius(&w.threats[0], &w.vehicle);
        let past = (b - w.threats[0].center).norm();
        assert!(b.x > 50_000.0 && (b.y - 50_000.0).abs() < 1e-9, "{b}");
        assert!(
            past >= influence && past < influence + w.vehicle.step_m,
            "{past}"
        );
    }

    #[test]
    fn a_threat_whose_influence_covers_the_goal_makes_the_goal_the_rejoin_point() {
        let w = world(vec![threat("new", 88_000.0, 50_000.0)]);
        let sighted = Sighting::Threat(w.threats[0].clone());
        let (b, _) = rejoin_point(&ROUTE, 0.0, &w, &[&sighted], &ApfParams::default());
        assert_eq!(b, ROUTE[1]);
    }

    #[test]
    fn a_detour_ending_on_the_route_is_spliced_in_where_it_ends() {
        let w = world(Vec::new());
        let departure = east(5000.0).departure(&w);
        // A dog-leg that comes back onto the route's line at x = 40 km, heading along it.
        let detour = [
            Point::new(5000.0, 50_000.0),
            Point::new(15_000.0, 50_000.0),
            Point::new(22_000.0, 53_000.0),
            Point::new(30_000.0, 53_000.0),
            Point::new(37_000.0, 50_000.0),
            Point::new(40_000.0, 50_000.0),
        ];
        let tail = [Point::new(40_000.0, 50_000.0), ROUTE[1]];
        let (whole, joined) = spliced(&w, departure, &detour, &tail).expect("a flyable splice");
        assert_eq!(joined, detour);
        assert_eq!(whole.last(), Some(&ROUTE[1]));
        assert_eq!(whole.len(), detour.len() + 1);
    }

    #[test]
    fn a_detour_arriving_across_the_route_joins_it_further_on_with_a_turn_limited_manoeuvre() {
        let w = world(Vec::new());
        let departure = east(5000.0).departure(&w);
        // Arrives at B = (40 km, 50 km) heading due south, a right angle to the route, 1 km
        // after its last corner: too short for the 2 km a right-angle fillet needs.
        let detour = [
            Point::new(5000.0, 50_000.0),
            Point::new(20_000.0, 50_000.0),
            Point::new(40_000.0, 60_000.0),
            Point::new(40_000.0, 51_000.0),
            Point::new(40_000.0, 50_000.0),
        ];
        let tail = [Point::new(40_000.0, 50_000.0), ROUTE[1]];
        assert!(
            splice(&w, (departure, 0.0), &detour, &tail, std::iter::empty()).is_none(),
            "a right angle at B cannot be flown without room to turn"
        );
        let (whole, joined) = spliced(&w, departure, &detour, &tail).expect("a join further on");
        let join = *joined.last().unwrap();
        assert!(
            join.x > 40_000.0 && (join.y - 50_000.0).abs() < 1e-6,
            "{join}"
        );
        assert!(Route::gated(&w, whole, Some(0.0), &ROUTE[1], 0.0).is_ok());
    }

    #[test]
    fn a_field_that_fails_is_replaced_by_the_search_and_the_detour_says_why() {
        let w = world(Vec::new());
        let new = [Sighting::Threat(threat("new", 50_000.0, 50_000.0))];
        // Without repulsion the field flies straight into the threat.
        let no_push = ApfParams {
            k_rep: 0.0,
            ..ApfParams::default()
        };
        let r = replan_route(&w, &ROUTE, &east(30_000.0), &new, &settings(no_push)).unwrap();
        let detour = r.detour.expect("a detour");
        assert_eq!(detour.method, DetourMethod::Astar);
        assert_eq!(detour.field_failure, Some(ApfFailure::LethalEntry));
        assert!(r.expanded_nodes > 0);
        assert!(r.changed);
        // With the paper's gains the field itself goes round.
        let r = replan_route(
            &w,
            &ROUTE,
            &east(30_000.0),
            &new,
            &settings(ApfParams::default()),
        )
        .unwrap();
        let detour = r.detour.expect("a detour");
        assert_eq!(detour.method, DetourMethod::Apf);
        assert_eq!(detour.field_failure, None);
        assert_eq!(r.expanded_nodes, 0);
    }

    #[test]
    fn a_threat_head_on_is_passed_by_the_field_with_circulation() {
        let w = world(vec![threat("new", 50_000.0, 50_000.0)]);
        let pose = east(30_000.0);
        let exit = Point::new(70_000.0, 50_000.0);
        let s = settings(ApfParams::default());
        let flights = field_detours(&w, &pose, &exit, &s).unwrap();
        let lethal = &w.circles[0];
        for flown in &flights {
            assert_eq!(flown.last(), Some(&exit));
            let nearest = flown
                .windows(2)
                .map(|l| {
                    crate::model::geometry::segment_point_distance(&l[0], &l[1], &lethal.center)
                })
                .fold(f64::INFINITY, f64::min);
            assert!(nearest > lethal.keep_out_radius, "{nearest}");
        }
    }

    #[test]
    fn a_threat_away_from_the_route_keeps_it() {
        let w = world(Vec::new());
        let far = [Sighting::Threat(threat("far", 50_000.0, 90_000.0))];
        let r = replan_route(
            &w,
            &ROUTE,
            &east(30_000.0),
            &far,
            &settings(ApfParams::default()),
        )
        .unwrap();
        assert!(r.detour.is_none());
        assert!(!r.changed);
        assert_eq!(r.new_threat_ids, ["far"]);
    }

    #[test]
    fn a_turn_still_being_flown_is_flown_first() {
        let pose = Pose {
            position: Point::new(0.0, 0.0),
            heading: Some(0.0),
            turn_remaining_m: std::f64::consts::FRAC_PI_2 * 2000.0,
            time_s: 0.0,
        };
        let vehicle = Vehicle {
            min_turn_radius_m: 2000.0,
            ..crate::model::world::tests::paper_vehicle()
        };
        let (corners, end) = pose.after_turn(&vehicle);
        assert_eq!(corners.len(), 1);
        assert!(
            (end.position - Point::new(2000.0, 2000.0)).norm() < 1e-6,
            "{}",
            end.position
        );
        assert!((end.heading.unwrap() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }
}
