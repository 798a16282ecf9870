//! Mission simulation: plan the static route, fly it step by step, sense unknown threats
//! within `Ru + r_max_m`, replan with the hybrid, and report what was flown. With algorithm
//! `apf` the pure potential field is flown instead, sensing the same way, for comparison.

use crate::apf::{Field, Flight, FlightEnd};
use crate::error::PlanError;
use crate::frame::GeoFrame;
use crate::geometry::{Point, direction, turn_between};
use crate::hybrid::{Detour, Pose, ReplanSettings, replan};
use crate::planner::{Algorithm, PlanRequest, plan};
use crate::route::{Departure, Route, RouteMetrics, measure};
use crate::world::{Threat, World};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::time::Instant;
use utoipa::ToSchema;

/// A mission: a plan request plus the threats the aircraft does not know about yet. The
/// scenario files' descriptive fields are ignored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Mission {
    /// The plan fields: bounds, start, goal, vehicle, known threats, algorithm, …
    #[serde(flatten)]
    pub plan: PlanRequest,
    /// Threats revealed only when the aircraft comes within `Ru + r_max_m` of them.
    #[serde(default)]
    pub unknown_threats: Vec<Threat>,
}

/// Something that happened in flight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum MissionEvent {
    /// An unknown threat came within sensing range.
    ThreatSensed {
        /// The threat.
        threat_id: String,
        /// Where the aircraft was, `[x, y]` metres.
        #[schema(value_type = Vec<f64>, min_items = 2, max_items = 2)]
        at: Point,
    },
    /// A detour was spliced in.
    Detour {
        /// The detour.
        detour: Detour,
    },
    /// Sensed threats did not touch the rest of the route, which was kept.
    RouteKept {
        /// The threats.
        threat_ids: Vec<String>,
    },
}

/// What a simulated mission did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct MissionReport {
    /// `reaches_goal`, or the code of the failure that ended the flight.
    pub outcome: String,
    /// The planner flown.
    pub algorithm: Algorithm,
    /// The static route planned before take-off (none for `apf`).
    pub static_route: Option<Route>,
    /// What was flown, start to end.
    pub flown_route: Route,
    /// Sensing and replanning events, in order.
    pub events: Vec<MissionEvent>,
    /// Detours made.
    pub detours: usize,
    /// Metrics of the flown route against every threat, known and unknown.
    pub metrics: RouteMetrics,
}

/// The outcome string of a mission that reached its goal.
pub const REACHES_GOAL: &str = "reaches_goal";

impl Mission {
    /// The mission on the local plane, with the geographic frame it was given in (`None`
    /// for `local`).
    ///
    /// # Errors
    /// As [`PlanRequest::localised`], naming unknown threats' centres too.
    pub fn localised(&self) -> Result<(Cow<'_, Mission>, Option<GeoFrame>), PlanError> {
        let (plan, Some(geo)) = self.plan.localised()? else {
            return Ok((Cow::Borrowed(self), None));
        };
        let local = Mission {
            plan: plan.into_owned(),
            unknown_threats: geo.local_threats("unknown_threats", &self.unknown_threats)?,
        };
        Ok((Cow::Owned(local), Some(geo)))
    }
}

/// Simulates a mission; a `wgs84` one answers in longitude and latitude.
///
/// # Errors
/// Validation errors of the request or of the unknown threats, and a static route that cannot
/// be planned. Failures in flight are reported in [`MissionReport::outcome`] instead.
pub fn simulate(mission: &Mission) -> Result<MissionReport, PlanError> {
    let (local, geo) = mission.localised()?;
    GeoFrame::answer(geo.as_ref(), simulate_local(&local))
}

fn simulate_local(mission: &Mission) -> Result<MissionReport, PlanError> {
    let began = Instant::now();
    let request = &mission.plan;
    let (known, problem) = request.validate()?;
    // Unknown threats are validated on their own so that errors name their own index.
    World::new(
        request.bounds,
        request.vehicle,
        mission.unknown_threats.clone(),
    )
    .map_err(|e| match e {
        PlanError::InvalidInput { field, reason } => PlanError::InvalidInput {
            field: format!("unknown_{field}"),
            reason,
        },
        other => other,
    })?;
    let mut all = request.threats.clone();
    all.extend(mission.unknown_threats.iter().cloned());
    let truth = World::new(request.bounds, request.vehicle, all)?;
    let mut flyer = Flyer {
        unknown: mission.unknown_threats.clone(),
        events: Vec::new(),
        sensing: request.vehicle.radar_range_m,
    };
    let (outcome, static_route, flown, expanded, detours) = if request.algorithm == Algorithm::Apf {
        let (outcome, flown) = flyer.fly_field(&known, request, problem.departure);
        (outcome, None, flown, 0, 0)
    } else {
        let first = plan(request)?;
        let (outcome, flown, expanded, detours) =
            flyer.fly_route(known, request, problem.departure, &first.route);
        (
            outcome,
            Some(first.route),
            flown,
            expanded + first.metrics.expanded_nodes,
            detours,
        )
    };
    let flown_route = Route { waypoints: flown };
    let planning_ms = began.elapsed().as_secs_f64() * 1000.0;
    let metrics = measure(
        &truth,
        &flown_route,
        problem.departure.angle,
        expanded,
        planning_ms,
    );
    Ok(MissionReport {
        outcome,
        algorithm: request.algorithm,
        static_route,
        flown_route,
        events: flyer.events,
        detours,
        metrics,
    })
}

/// The flying side of a simulation: the threats still unknown and the event log.
struct Flyer {
    unknown: Vec<Threat>,
    events: Vec<MissionEvent>,
    sensing: f64,
}

impl Flyer {
    /// Unknown threats sensed at `at` (removed from the unknown set, logged).
    fn sense(&mut self, at: &Point) -> Vec<Threat> {
        let sensing = self.sensing;
        let (sensed, still): (Vec<Threat>, Vec<Threat>) = self
            .unknown
            .drain(..)
            .partition(|t| (at - t.center).norm() <= sensing + t.r_max_m);
        self.unknown = still;
        for t in &sensed {
            self.events.push(MissionEvent::ThreatSensed {
                threat_id: t.id.clone(),
                at: *at,
            });
        }
        sensed
    }

    /// Flies the pure field, adding threats to it as they are sensed.
    fn fly_field(
        &mut self,
        known: &World,
        request: &PlanRequest,
        departure: Departure,
    ) -> (String, Vec<Point>) {
        let mut field = Field {
            zones: known.zones.clone(),
            goal: request.goal,
            params: request.apf,
            goal_relief: false,
        };
        let vehicle = &known.vehicle;
        let mut flight = Flight::new(
            request.start,
            departure,
            vehicle.step_m,
            vehicle.max_turn_per_step(),
            vehicle.min_turn_radius_m,
            known.bounds,
            &request.goal,
        );
        loop {
            for t in self.sense(&flight.position()) {
                if let Ok(w) = World::new(known.bounds, *vehicle, vec![t]) {
                    field.zones.extend(w.zones);
                }
            }
            match flight.step(&field) {
                None => {}
                Some(FlightEnd::Arrived) => return (REACHES_GOAL.to_owned(), flight.trajectory),
                Some(FlightEnd::Failed(f)) => return (f.code().to_owned(), flight.trajectory),
            }
        }
    }

    /// Flies `route` one step at a time, replanning on each sensing. Returns the outcome, the
    /// flown polyline, the nodes expanded by replans and the number of detours.
    fn fly_route(
        &mut self,
        mut world: World,
        request: &PlanRequest,
        departure: Departure,
        route: &Route,
    ) -> (String, Vec<Point>, usize, usize) {
        let settings = ReplanSettings {
            apf: request.apf,
            exposure_weight: request.exposure_weight,
            limits: request.limits,
        };
        let step = world.vehicle.step_m;
        let r = world.vehicle.min_turn_radius_m;
        let mut ahead: Vec<Point> = route.waypoints.clone();
        let mut flown = vec![request.start];
        let (mut expanded, mut detours) = (0, 0);
        let mut heading = departure.angle;
        // Straight flight since the last corner, less that corner's fillet tangent: what a
        // turn here may use. Unknown (a full step's turn allowed) before the first step.
        let mut straight: Option<f64> = None;
        loop {
            let here = ahead[0];
            let sensed = self.sense(&here);
            if !sensed.is_empty() {
                let pose = Pose {
                    position: here,
                    heading,
                    straight_behind_m: straight,
                };
                match replan(&world, &ahead, &pose, &sensed, &settings) {
                    Ok(r) => {
                        expanded += r.expanded_nodes;
                        world = r.world;
                        ahead = r.route;
                        if let Some(d) = r.detour {
                            // The detour starts mid-leg: the flown polyline bends there.
                            push_distinct(&mut flown, here);
                            detours += 1;
                            self.events.push(MissionEvent::Detour { detour: d });
                        } else {
                            self.events.push(MissionEvent::RouteKept {
                                threat_ids: r.new_threat_ids,
                            });
                        }
                    }
                    Err(e) => {
                        push_distinct(&mut flown, here);
                        return (e.code().to_owned(), flown, expanded, detours);
                    }
                }
            }
            if ahead.len() < 2 {
                push_distinct(&mut flown, here);
                return (REACHES_GOAL.to_owned(), flown, expanded, detours);
            }
            let mut run = straight.unwrap_or(0.0);
            // A corner's fillet starts the next straight run in debt by its tangent.
            let corner = |heading: Option<f64>, next: f64| {
                heading
                    .map(|h| turn_between(h, next))
                    .filter(|turn| *turn > 1e-9)
                    .map(|turn| -r * (turn / 2.0).tan())
            };
            // A corner right here: the start, or where a detour was spliced in.
            let next = direction(&ahead[0], &ahead[1]);
            run = corner(heading, next).unwrap_or(run);
            heading = Some(next);
            // Advance one step along the route; waypoints passed become flown vertices.
            let mut left = step;
            while ahead.len() >= 2 {
                let leg = (ahead[1] - ahead[0]).norm();
                if leg > left {
                    let advance = (ahead[1] - ahead[0]) * (left / leg);
                    ahead[0] += advance;
                    run += left;
                    break;
                }
                left -= leg;
                run += leg;
                ahead.remove(0);
                push_distinct(&mut flown, ahead[0]);
                if ahead.len() >= 2 {
                    let next = direction(&ahead[0], &ahead[1]);
                    run = corner(heading, next).unwrap_or(0.0);
                    heading = Some(next);
                }
            }
            straight = Some(run);
        }
    }
}

fn push_distinct(points: &mut Vec<Point>, p: Point) {
    if points.last() != Some(&p) {
        points.push(p);
    }
}
