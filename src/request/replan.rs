//! A replan as a station asks for it: the aircraft's reported pose and the threats its radar
//! detected, in the frame of the request that planned the route; converted here into the
//! hybrid's local problem, and its answer mapped back.

use crate::dynamic::hybrid::{self, Detour, Pose, ReplanSettings};
use crate::error::PlanError;
use crate::model::frame::Positions;
use crate::model::geometry::{Point, heading_deg_to_angle};
use crate::model::route::{Route, RouteMetrics, SearchStats, measure};
use crate::model::world::{Detection, NoFlyZone, Sighting, Threat};
use crate::request::{PlanRequest, Scenario};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The aircraft's pose as it reports it with a replan (and as a session keeps it), in its
/// mission's frame: the one wire pose (the core replans from its local form, `Pose`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct PoseReport {
    /// Position: `[x, y]` metres, or `[lon, lat]` degrees in a `wgs84` mission.
    #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
    pub position: Point,
    /// True heading, degrees clockwise from north.
    #[serde(default)]
    pub heading_deg: Option<f64>,
    /// Mission time of the pose, seconds from departure: the new route's times go on from it,
    /// and moving threats and zones are placed by it (required when one moves or has a
    /// window; default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_s: Option<f64>,
    /// Arc at `min_turn_radius_m` the aircraft will still fly before it can change its turn,
    /// metres, signed (+ left, − right; needs `heading_deg`, less than a full turn). Absent:
    /// the path may begin a new turn at once.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turn_remaining_m: Option<f64>,
}

impl PoseReport {
    /// Checks the pose against the request whose route it flies (in its frame): a finite
    /// position inside the bounds, a finite heading, a finite time not before departure, and
    /// a turn still to fly of less than a full circle, only with a heading.
    ///
    /// # Errors
    /// `invalid_input` naming the member (`pose.position[0]`, `pose.turn_remaining_m`, …);
    /// `out_of_bounds` for a position outside the bounds.
    pub fn check(&self, request: &PlanRequest) -> Result<(), PlanError> {
        for (i, value) in [self.position.x, self.position.y].into_iter().enumerate() {
            if !value.is_finite() {
                return Err(PlanError::invalid(
                    format!("pose.position[{i}]"),
                    "must be a finite number",
                ));
            }
        }
        if !request.bounds.contains(&self.position) {
            return Err(PlanError::OutOfBounds {
                field: "pose.position",
                x: self.position.x,
                y: self.position.y,
            });
        }
        if self.heading_deg.is_some_and(|h| !h.is_finite()) {
            return Err(PlanError::invalid(
                "pose.heading_deg",
                "must be a finite number",
            ));
        }
        if self.time_s.is_some_and(|t| !t.is_finite() || t < 0.0) {
            return Err(PlanError::invalid(
                "pose.time_s",
                "must be a finite number of seconds, not negative",
            ));
        }
        if let Some(turn) = self.turn_remaining_m {
            let full_turn = std::f64::consts::TAU * request.vehicle.min_turn_radius_m;
            if !turn.is_finite() || turn.abs() >= full_turn {
                return Err(PlanError::invalid(
                    "pose.turn_remaining_m",
                    format!(
                        "must be a finite number of metres, less than a full turn ({full_turn:.1} m)"
                    ),
                ));
            }
            if self.heading_deg.is_none() && turn != 0.0 {
                return Err(PlanError::invalid(
                    "pose.turn_remaining_m",
                    "needs pose.heading_deg",
                ));
            }
        }
        Ok(())
    }
}

/// A replan's answer, in the frame of the request it replans.
#[derive(Debug, Clone)]
pub struct ReplanAnswer {
    /// The whole remaining route, from the pose to the goal.
    pub route: Route,
    /// The detour, when new threats made one.
    pub detour: Option<Detour>,
    /// Whether the route changed (see [`hybrid::Replan::changed`]).
    pub changed: bool,
    /// The mission's threats with the new detections merged in, as the request gave them.
    pub threats: Vec<Threat>,
    /// The mission's no-fly zones with the new detections merged in, as given.
    pub no_fly_zones: Vec<NoFlyZone>,
    /// Ids of the detected threats and zones that were new.
    pub new_threat_ids: Vec<String>,
    /// Metrics of the remaining route.
    pub metrics: RouteMetrics,
}

/// How late an aircraft at `pose` is against `route` (the route it was flying; both in the
/// frame of `scenario`'s request): the pose's `time_s` less the time the route planned for the
/// point of its waypoints' polyline nearest the pose (read between the waypoints' `eta_s`);
/// `None` when the pose has no time or the route no times.
#[must_use]
pub fn lateness_s(scenario: &Scenario, route: &Route, pose: &PoseReport) -> Option<f64> {
    let (Some(now), true) = (pose.time_s, route.eta_s.len() == route.waypoints.len()) else {
        return None;
    };
    let local = |p: Point| scenario.geo.as_ref().map_or(p, |g| g.project(p));
    let at = local(pose.position);
    let waypoints: Vec<Point> = route.waypoints.iter().map(|p| local(*p)).collect();
    let planned = waypoints
        .windows(2)
        .zip(route.eta_s.windows(2))
        .map(|(w, eta)| {
            let leg = w[1] - w[0];
            let u = if leg.norm_squared() > 0.0 {
                ((at - w[0]).dot(&leg) / leg.norm_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            ((w[0] + leg * u - at).norm(), eta[0] + (eta[1] - eta[0]) * u)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map_or(route.eta_s.first().copied().unwrap_or(0.0), |(_, t)| t);
    Some(now - planned)
}

/// Replans `scenario`'s route `route` (both in the request's frame, local or `wgs84`) from
/// `pose` around `detected` threats and zones.
///
/// # Errors
/// [`PoseReport::check`]'s, positions that cannot be placed in the frame, and
/// [`hybrid::replan_route`]'s errors.
pub fn replan(
    scenario: &Scenario,
    route: &[Point],
    pose: &PoseReport,
    detected: &[Detection],
) -> Result<ReplanAnswer, PlanError> {
    let began = Instant::now();
    pose.check(&scenario.given)?;
    let (request, local, geo) = (&scenario.given, &scenario.local, &scenario.geo);
    let known = &scenario.world;
    let (position, local_route, local_detected) = match &geo {
        Some(geo) => (
            geo.to_local("pose.position", pose.position)?,
            route.iter().map(|p| geo.project(*p)).collect(),
            geo.local_detections("detected_threats", detected)?,
        ),
        None => (pose.position, route.to_vec(), detected.to_vec()),
    };
    // Detections are checked as a list of their own, so that errors name their index; an id
    // may repeat a known threat's or zone's (a re-report, or it seen elsewhere).
    let sightings = known.sightings("detected_threats", &local_detected)?;
    // Where things move, where they are depends on when the aircraft is where it is.
    let moves = known.has_time()
        || sightings.iter().any(|s| match s {
            Sighting::Threat(t) => !t.motion.is_static(),
            Sighting::Zone(z) => !z.motion.is_static(),
        });
    let time_s = match pose.time_s {
        Some(t) => t,
        None if moves => {
            return Err(PlanError::invalid(
                "pose.time_s",
                "is required when a threat or zone moves or has an active window",
            ));
        }
        None => 0.0,
    };
    let heading_deg = match &geo {
        Some(geo) => pose.heading_deg.map(|h| geo.heading_to_local(position, h)),
        None => pose.heading_deg,
    };
    let local_pose = Pose {
        position,
        heading: heading_deg.map(heading_deg_to_angle),
        turn_remaining_m: pose.turn_remaining_m.unwrap_or(0.0),
        time_s,
    };
    let settings = ReplanSettings {
        apf: local.apf,
        exposure_weight: local.exposure_weight,
        limits: local.limits,
    };
    let r = hybrid::replan_route(known, &local_route, &local_pose, &sightings, &settings).map_err(
        |e| match &geo {
            Some(g) => g.error_in_frame(e),
            None => e,
        },
    )?;
    let metrics = RouteMetrics::new(
        measure(&r.world, &r.route, local_pose.heading),
        SearchStats::since(began, r.expanded_nodes),
    );
    // Threats are kept as the request gave them, so that a re-reported one compares equal.
    let mut threats: Vec<Threat> = request
        .threats
        .iter()
        .filter(|t| !r.new_threat_ids.contains(&t.id))
        .cloned()
        .collect();
    let mut no_fly_zones: Vec<NoFlyZone> = request
        .no_fly_zones
        .iter()
        .filter(|z| !r.new_threat_ids.contains(&z.id))
        .cloned()
        .collect();
    for detection in detected
        .iter()
        .filter(|d| r.new_threat_ids.iter().any(|id| id == d.id()))
    {
        match detection {
            Detection::Threat(t) => threats.push(t.clone()),
            Detection::Zone(z) => no_fly_zones.push(z.clone()),
        }
    }
    let (mut route, mut detour) = (r.route.certified(&r.world), r.detour);
    if let Some(geo) = &geo {
        let to_geographic = |p| geo.to_geographic(p);
        route.map_positions(&to_geographic);
        detour.map_positions(&to_geographic);
    }
    Ok(ReplanAnswer {
        route,
        detour,
        changed: r.changed,
        threats,
        no_fly_zones,
        new_threat_ids: r.new_threat_ids,
        metrics,
    })
}
