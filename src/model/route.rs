//! Routes as the aircraft flies them: waypoints and their flown path, the safety gate every
//! answered route passes (flyable, clear of every lethal circle, in bounds, at the goal), and
//! the metrics measured on the flown path.

use crate::error::Unsafe;
use crate::model::certificate::{Certificate, certify};
use crate::model::flyability::corner_turns;
use crate::model::geometry::{LENGTH_ROUNDING_M, Point};
use crate::model::path::{PathElement, densified, flown_path, path_length};
use crate::model::world::{Checked, Clearance, Violation, World};
use serde::{Deserialize, Serialize, Serializer};

/// A route from start to goal: the path the aircraft flies, and the corners of its lines.
/// Each element of its `path` is written with the times it is flown (`t_start_s`,
/// `t_end_s`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(from = "WrittenRoute")]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Route {
    /// Waypoints `[x, y]` in metres (or `[lon, lat]` with `wgs84`), start first, goal last:
    /// the corners of `path`'s lines, where the tangents of each arc meet.
    #[cfg_attr(feature = "service", schema(value_type = Vec<Vec<f64>>))]
    pub waypoints: Vec<Point>,
    /// What the aircraft flies, in order: lines and arcs of at least the minimum turn
    /// radius, continuous and tangent-continuous, leaving the start along its heading (when
    /// one is given) and ending at the goal. Empty when the start is the goal. Each element
    /// also carries `t_start_s` and `t_end_s` (numbers): when the aircraft begins and ends
    /// it, seconds (as `eta_s`).
    #[serde(default)]
    pub path: Vec<PathElement>,
    /// Seconds from departure (a replan's from the pose's `time_s`) at which the flown path,
    /// at `vehicle.speed_mps`, passes closest to each waypoint.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub eta_s: Vec<f64>,
    /// When each element of `path` is begun and ended, seconds (written on the elements;
    /// timed on the plane, so they hold in every frame the route is written in).
    #[serde(skip)]
    pub path_times: Vec<[f64; 2]>,
    /// What the flown path keeps from everything in its world, measured as flown (on every
    /// answered route; absent on routes the service did not measure).
    #[serde(default)]
    pub certificate: Option<Certificate>,
}

/// A flown path element with the times it is flown, as routes are written (the OpenAPI
/// document describes the times in `Route.path`'s text: generators cannot extend the
/// element's `oneOf`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TimedPathElement {
    /// The line or arc.
    #[serde(flatten)]
    pub element: PathElement,
    /// When the aircraft begins it, seconds (as `eta_s`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t_start_s: Option<f64>,
    /// When it ends it, seconds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t_end_s: Option<f64>,
}

impl Serialize for Route {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Written<'r> {
            waypoints: &'r [Point],
            path: Vec<TimedPathElement>,
            #[serde(skip_serializing_if = "<[f64]>::is_empty")]
            eta_s: &'r [f64],
            #[serde(skip_serializing_if = "Option::is_none")]
            certificate: &'r Option<Certificate>,
        }
        Written {
            waypoints: &self.waypoints,
            path: self.timed_path(),
            eta_s: &self.eta_s,
            certificate: &self.certificate,
        }
        .serialize(serializer)
    }
}

/// A route as it is written, read back (a stored session's).
#[derive(Deserialize)]
struct WrittenRoute {
    waypoints: Vec<Point>,
    #[serde(default)]
    path: Vec<TimedPathElement>,
    #[serde(default)]
    eta_s: Vec<f64>,
    #[serde(default)]
    certificate: Option<Certificate>,
}

impl From<WrittenRoute> for Route {
    fn from(written: WrittenRoute) -> Self {
        let times: Option<Vec<[f64; 2]>> = written
            .path
            .iter()
            .map(|e| Some([e.t_start_s?, e.t_end_s?]))
            .collect();
        Route {
            waypoints: written.waypoints,
            path: written.path.iter().map(|e| e.element).collect(),
            eta_s: written.eta_s,
            path_times: times.unwrap_or_default(),
            certificate: written.certificate,
        }
    }
}

/// Elements of a flown path a waypoint's nearest point is looked for among, from the one
/// the waypoint before was passed on: its fillet and the line to it, with room to spare.
const ELEMENTS_PER_CORNER: usize = 6;

/// Distance within which a path's end counts as the goal, metres.
const GOAL_TOLERANCE_M: f64 = 1e-3;

impl Route {
    /// The safety gate every answered route passes: `waypoints` flown from their first point
    /// (along `start_angle` when given) at the world's minimum turn radius, every line and arc
    /// of the path kept the safety margin from every lethal circle and inside the bounds, and
    /// the path ending at `goal`; flown from time `t0_s` at the vehicle's speed, it keeps the
    /// margin from every moving threat and zone as they are when it passes. A single waypoint
    /// at the goal is the empty route. The route comes with its times ([`Route::timed`]).
    ///
    /// # Errors
    /// The first reason the route is unsafe.
    pub fn gated(
        world: &World,
        waypoints: Vec<Point>,
        start_angle: Option<f64>,
        goal: &Point,
        t0_s: f64,
    ) -> Result<Route, Unsafe> {
        let ends_at_goal = waypoints
            .last()
            .is_some_and(|p| (p - goal).norm() <= GOAL_TOLERANCE_M);
        if !ends_at_goal {
            return Err(Unsafe::MissesGoal);
        }
        let speed = world.vehicle.speed_mps;
        if waypoints.len() == 1 {
            return Ok(Route {
                waypoints,
                path: Vec::new(),
                eta_s: Vec::new(),
                path_times: Vec::new(),
                certificate: None,
            }
            .timed(speed, t0_s));
        }
        let path = flown_path(&waypoints, start_angle, world.vehicle.min_turn_radius_m)
            .map_err(Unsafe::Unflyable)?;
        if let Some(violation) = world.first_violation(Checked::Path(&path, t0_s), Clearance::FLOWN)
        {
            return Err(match violation {
                Violation::OutOfBounds | Violation::OutOfShape | Violation::OutOfOperatingArea => {
                    Unsafe::LeavesBounds
                }
                Violation::NoFly(k) => Unsafe::EntersZone {
                    zone_id: world.no_fly[k].id.clone(),
                },
                Violation::Lethal {
                    threat,
                    clearance_m,
                } => Unsafe::EntersThreat {
                    threat_id: world.threats[threat].id.clone(),
                    clearance_m,
                },
                Violation::Meets(meeting) => Unsafe::MeetsInTime {
                    id: meeting.id,
                    time_s: meeting.time_s,
                    position: meeting.position,
                },
            });
        }
        Ok(Route {
            waypoints,
            path,
            eta_s: Vec::new(),
            path_times: Vec::new(),
            certificate: None,
        }
        .timed(speed, t0_s))
    }

    /// This route with its certificate in `world` ([`certify`]): what every answer carries.
    #[must_use]
    pub fn certified(mut self, world: &World) -> Route {
        let t0 = self.eta_s.first().copied().unwrap_or(0.0);
        // The route passed the gate: it enters no zone, so nothing is sampled for a depth
        // and no deadline is needed.
        self.certificate = certify(world, &self.path, &self.path_times, t0, None);
        self
    }

    /// The path with the times each element is flown (none for a route not timed).
    #[must_use]
    pub fn timed_path(&self) -> Vec<TimedPathElement> {
        let timed = self.path_times.len() == self.path.len();
        self.path
            .iter()
            .enumerate()
            .map(|(k, &element)| TimedPathElement {
                element,
                t_start_s: timed.then(|| self.path_times[k][0]),
                t_end_s: timed.then(|| self.path_times[k][1]),
            })
            .collect()
    }

    /// This route with its `eta_s`: flying at `speed_mps` from `t0_s` at its start, when the
    /// path passes closest to each waypoint (the middle of a corner's fillet; at a corner it
    /// flies through, that corner). Each waypoint is looked for from where the one before
    /// was passed, so the times never go back, and among the next few elements only: a flown
    /// path has a line and an arc per corner, so the work is linear in the route.
    #[must_use]
    pub fn timed(mut self, speed_mps: f64, t0_s: f64) -> Route {
        let mut starts = Vec::with_capacity(self.path.len());
        let mut total = 0.0;
        for element in &self.path {
            starts.push(total);
            total += element.length();
        }
        self.path_times = starts
            .iter()
            .zip(&self.path)
            .map(|(s, e)| [t0_s + s / speed_mps, t0_s + (s + e.length()) / speed_mps])
            .collect();
        let last = self.waypoints.len().saturating_sub(1);
        let (mut element, mut along) = (0, 0.0);
        self.eta_s = self
            .waypoints
            .iter()
            .enumerate()
            .map(|(k, w)| {
                if k == 0 || self.path.is_empty() {
                    return t0_s;
                }
                if k == last {
                    return t0_s + total / speed_mps;
                }
                let mut nearest = f64::INFINITY;
                for (i, e) in self
                    .path
                    .iter()
                    .enumerate()
                    .skip(element)
                    .take(ELEMENTS_PER_CORNER)
                {
                    let s = (starts[i] + e.closest_along(w)).max(along);
                    let d = (e.pose_at(s - starts[i]).0 - w).norm();
                    if d < nearest - LENGTH_ROUNDING_M {
                        (nearest, element) = (d, i);
                        along = s;
                    }
                }
                t0_s + along / speed_mps
            })
            .collect();
        self
    }
}

/// Quality and cost figures of a route.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct RouteMetrics {
    /// Length of the flown path, metres.
    pub length_m: f64,
    /// Smallest distance from the flown path to any lethal circle, metres (negative inside
    /// one), a moving threat's as it is when the path passes; `null` without threats.
    pub min_clearance_m: Option<f64>,
    /// Route length inside exposure bands, metres (a moving threat's as it is then, each
    /// moving band counted on its own).
    pub exposure_m: f64,
    /// Largest heading change at a waypoint (including the start, when a start heading is
    /// given), degrees.
    pub max_turn_deg: f64,
    /// Search nodes expanded to find the route.
    pub expanded_nodes: usize,
    /// Wall time spent planning, milliseconds.
    pub planning_ms: f64,
}

impl RouteMetrics {
    /// The metrics of a route whose flown path measures `flown`, found by `search`: the two
    /// are kept apart in the code and side by side on the wire.
    #[must_use]
    pub fn new(flown: FlownMeasures, search: SearchStats) -> Self {
        Self {
            length_m: flown.length_m,
            min_clearance_m: flown.min_clearance_m,
            exposure_m: flown.exposure_m,
            max_turn_deg: flown.max_turn_deg,
            expanded_nodes: search.expanded_nodes,
            planning_ms: search.planning_ms,
        }
    }
}

/// What a route's flown path measures in its world (the geometric half of [`RouteMetrics`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlownMeasures {
    /// As [`RouteMetrics::length_m`].
    pub length_m: f64,
    /// As [`RouteMetrics::min_clearance_m`].
    pub min_clearance_m: Option<f64>,
    /// As [`RouteMetrics::exposure_m`].
    pub exposure_m: f64,
    /// As [`RouteMetrics::max_turn_deg`].
    pub max_turn_deg: f64,
}

/// What a search spent finding a route (the other half of [`RouteMetrics`]); a route that
/// was not searched for (a session's map) spent nothing.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SearchStats {
    /// Search nodes expanded (lattice nodes, field steps, summed over a mission's replans).
    pub expanded_nodes: usize,
    /// Wall time from the request's start, milliseconds.
    pub planning_ms: f64,
}

impl SearchStats {
    /// `expanded_nodes` expansions in the time since `began`.
    #[must_use]
    pub fn since(began: std::time::Instant, expanded_nodes: usize) -> Self {
        Self {
            expanded_nodes,
            planning_ms: began.elapsed().as_secs_f64() * 1000.0,
        }
    }
}

/// Largest angle between points of a densified arc for exposure measures, radians (2°).
const EXPOSURE_ARC_STEP: f64 = 0.035;

/// Measures `route` in `world` on its flown path; `start_angle` is the heading it starts
/// on, when one is given.
#[must_use]
pub fn measure(world: &World, route: &Route, start_angle: Option<f64>) -> FlownMeasures {
    let samples = densified(&route.path, EXPOSURE_ARC_STEP);
    let exposure: f64 = samples
        .windows(2)
        .map(|w| world.exposure_length(&w[0], &w[1]))
        .sum();
    let max_turn = corner_turns(&route.waypoints, start_angle)
        .into_iter()
        .fold(0.0, f64::max);
    // Moving threats are measured as they are when the route passes them.
    let t0 = route.eta_s.first().copied().unwrap_or(0.0);
    let clearance = [
        world.nearest_lethal(&route.path).map(|(_, c)| c),
        world.moving_clearance(&route.path, t0),
    ]
    .into_iter()
    .flatten()
    .reduce(f64::min);
    FlownMeasures {
        length_m: path_length(&route.path),
        min_clearance_m: clearance,
        exposure_m: exposure + world.path_moving_exposure(&route.path, t0),
        max_turn_deg: max_turn.to_degrees(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::flyability::{Departure, with_lead_in};
    use crate::model::path::PathElement;
    use std::f64::consts::PI;

    fn pts(v: &[(f64, f64)]) -> Vec<Point> {
        v.iter().map(|&(x, y)| Point::new(x, y)).collect()
    }

    #[test]
    fn a_corner_is_passed_in_the_middle_of_its_fillet() {
        // A quarter turn at 500 m: 500 m of line, a 785 m arc, 500 m of line, at 10 m/s
        // from t = 100 s; the corner is nearest the arc's middle.
        let waypoints = pts(&[(0.0, 0.0), (1000.0, 0.0), (1000.0, 1000.0)]);
        let path = flown_path(&waypoints, None, 500.0).unwrap();
        let route = Route {
            waypoints,
            path,
            eta_s: Vec::new(),
            path_times: Vec::new(),
            certificate: None,
        }
        .timed(10.0, 100.0);
        let arc = PI * 500.0 / 2.0;
        let expected = [
            100.0,
            100.0 + (500.0 + arc / 2.0) / 10.0,
            100.0 + (1000.0 + arc) / 10.0,
        ];
        for (eta, want) in route.eta_s.iter().zip(expected) {
            assert!((eta - want).abs() < 1e-6, "{eta} vs {want}");
        }
    }

    #[test]
    fn a_lead_in_corner_turns_from_the_start_itself() {
        // Heading north, the next waypoint due east far away: the lead-in corner lies north
        // of the start, and the arc from the start onto the line to the waypoint fits.
        let north = std::f64::consts::FRAC_PI_2;
        let departure = Departure::at_start(Some(north), PI);
        let wps = with_lead_in(&pts(&[(0.0, 0.0), (10_000.0, 0.0)]), &departure, 1000.0);
        assert_eq!(wps.len(), 3);
        assert!(wps[1].x.abs() < 1e-9 && wps[1].y > 0.0);
        let path = flown_path(&wps, Some(north), 1000.0).unwrap();
        assert!((path[0].start() - Point::origin()).norm() < 1e-9);
        assert!(matches!(path[0], PathElement::Arc { .. }));
    }
}
