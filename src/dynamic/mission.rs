//! Mission simulation: plan the static route, fly it step by step, sense unknown threats
//! within `Ru + r_max_m`, replan with the hybrid, and report what was flown. With algorithm
//! `apf` the pure potential field is flown instead, sensing the same way, for comparison.

use crate::dynamic::apf::{ApfParams, Field, FieldFlight, FlightEnd};
use crate::dynamic::hybrid::{Detour, Pose, ReplanSettings, replan_route};
use crate::error::{ApfFailure, PlanError};
use crate::model::frame::Positions;
use crate::model::geometry::Point;
use crate::model::path::{PathElement, corners, flown_path};
use crate::model::route::{Route, RouteMetrics, SearchStats, measure};
use crate::model::world::{Checked, Clearance, MOVING_ARC_TOLERANCE_M, Sighting, World};
use crate::search::bounded::SearchLimits;
use crate::search::plan::{plan_route, route_search};
use crate::search::problem::{Algorithm, Problem};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Something that happened in flight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum MissionEvent {
    /// An unknown threat came within sensing range.
    ThreatSensed {
        /// The threat.
        threat_id: String,
        /// Where the aircraft was, `[x, y]` metres.
        #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
        at: Point,
        /// When, seconds from departure.
        #[serde(default)]
        time_s: f64,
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
    /// Nothing safe could be planned from where the threats were sensed; the aircraft flew
    /// on along its route.
    ReplanFailed {
        /// The replan's error code.
        code: String,
        /// Where the aircraft was, `[x, y]` metres.
        #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
        at: Point,
    },
}

/// What a simulated mission did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct MissionReport {
    /// `reaches_goal`, or how the flight failed.
    pub outcome: MissionOutcome,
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

/// How a simulated mission ended. The truth decides: a flight whose path entered a lethal
/// circle is `lethal_entry` whatever the planner believed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum MissionOutcome {
    /// The goal was reached on a path clear of every lethal circle, known and unknown.
    ReachesGoal,
    /// The flown path entered a lethal circle.
    LethalEntry,
    /// The pure field stalled far from the goal.
    LocalMinimum,
    /// The pure field hovered near a goal it could not settle on (GNRON).
    GoalUnreachable,
    /// The pure field's next step would have left the bounds.
    LeftBounds,
    /// A replan or the pure field ran out of the request's expansions or time.
    SearchBudgetExceeded,
    /// A sensing pose lay within the safety margin of a lethal circle.
    PoseInThreat,
    /// A sensing pose lay within the safety margin of a no-fly zone.
    PoseInZone,
    /// A replan found nothing safe to fly from the pose; the aircraft flew on along its route.
    NoRoute,
}

impl MissionOutcome {
    /// The outcome's name as it appears in reports.
    #[must_use]
    pub fn code(self) -> &'static str {
        match self {
            MissionOutcome::ReachesGoal => "reaches_goal",
            MissionOutcome::LethalEntry => ApfFailure::LethalEntry.code(),
            MissionOutcome::LocalMinimum => ApfFailure::LocalMinimum.code(),
            MissionOutcome::GoalUnreachable => ApfFailure::GoalUnreachable.code(),
            MissionOutcome::LeftBounds => ApfFailure::LeftBounds.code(),
            MissionOutcome::SearchBudgetExceeded => ApfFailure::OverBudget.code(),
            MissionOutcome::PoseInThreat => "pose_in_threat",
            MissionOutcome::PoseInZone => "pose_in_zone",
            MissionOutcome::NoRoute => "no_route",
        }
    }
}

impl std::fmt::Display for MissionOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.code())
    }
}

impl From<ApfFailure> for MissionOutcome {
    fn from(failure: ApfFailure) -> Self {
        match failure {
            ApfFailure::LocalMinimum => MissionOutcome::LocalMinimum,
            ApfFailure::GoalUnreachable => MissionOutcome::GoalUnreachable,
            ApfFailure::LethalEntry => MissionOutcome::LethalEntry,
            ApfFailure::LeftBounds => MissionOutcome::LeftBounds,
            ApfFailure::OverBudget => MissionOutcome::SearchBudgetExceeded,
            // Only a replan's detour fails this way, and a replan then falls back to A*.
            ApfFailure::NoRejoin => MissionOutcome::NoRoute,
        }
    }
}

impl From<&PlanError> for MissionOutcome {
    /// A replan refused in flight. The world and the pose were validated before take-off,
    /// so any refusal other than a budget, a pose in a margin or the field's own failure
    /// means that nothing safe could be planned from the pose.
    fn from(refusal: &PlanError) -> Self {
        match refusal {
            PlanError::SearchBudgetExceeded { .. } => MissionOutcome::SearchBudgetExceeded,
            PlanError::PoseInThreat { .. } => MissionOutcome::PoseInThreat,
            PlanError::PoseInZone { .. } => MissionOutcome::PoseInZone,
            PlanError::Apf { failure, .. } => (*failure).into(),
            _ => MissionOutcome::NoRoute,
        }
    }
}

/// What a simulation flies: the known world and the problem in it, the threats the aircraft
/// does not know yet (each revealed within `Ru + r_max_m`), and the planner.
#[derive(Debug, Clone)]
pub struct Sortie {
    /// The world of the known threats.
    pub known: World,
    /// Where from, where to, and the search bounds.
    pub problem: Problem,
    /// Threats and no-fly zones revealed only in flight (validated like the known ones).
    pub unknown: Vec<Sighting>,
    /// The static planner, or `apf` to fly the pure field instead of the hybrid.
    pub algorithm: Algorithm,
    /// The field's gains, for detours and for the pure field.
    pub apf: ApfParams,
}

/// Flies a sortie: plans the static route, flies its path, senses unknown threats at the
/// exact point their sensing circle is entered, replans with the hybrid from there, and judges
/// the flown path against every threat, known and unknown. `began` is when the caller's clock
/// started.
///
/// # Errors
/// A static route that cannot be planned. Failures in flight are reported in
/// [`MissionReport::outcome`] instead.
pub fn fly(sortie: &Sortie, began: Instant) -> Result<MissionReport, PlanError> {
    let Sortie {
        known,
        problem,
        unknown,
        algorithm,
        apf,
    } = sortie;
    let truth = known.with_sightings(unknown)?;
    let mut flyer = Flyer {
        unknown: unknown.clone(),
        events: Vec::new(),
        sensing: known.vehicle.radar_range_m,
        speed_mps: known.vehicle.speed_mps,
    };
    let (outcome, static_route, flown, expanded, detours) = match route_search(*algorithm) {
        None => {
            let (outcome, trajectory) = flyer.fly_field(known, problem, apf);
            // The field's steps as flown: their corners turned at the minimum turn radius.
            let r_min = known.vehicle.min_turn_radius_m;
            let flown =
                flown_path(&trajectory, problem.departure.angle, r_min).unwrap_or_else(|_| {
                    trajectory
                        .windows(2)
                        .map(|w| PathElement::Line {
                            start: w[0],
                            end: w[1],
                        })
                        .collect()
                });
            (outcome, None, flown, 0, 0)
        }
        Some(search) => {
            let first = plan_route(known, problem, search, began)?;
            let settings = ReplanSettings {
                apf: *apf,
                exposure_weight: problem.exposure_weight,
                // Each replan in flight gets the request's budget afresh, as a replan
                // request would.
                limits: SearchLimits {
                    deadline: None,
                    ..problem.limits
                },
            };
            let (outcome, flown, expanded, detours) =
                flyer.fly_route(known.clone(), &settings, &first.route);
            (
                outcome,
                Some(first.route),
                flown,
                expanded + first.metrics.expanded_nodes,
                detours,
            )
        }
    };
    let flown_route = Route {
        waypoints: if flown.is_empty() {
            vec![problem.start]
        } else {
            corners(&flown)
        },
        path: flown,
        eta_s: Vec::new(),
        path_times: Vec::new(),
        certificate: None,
    }
    .timed(known.vehicle.speed_mps, problem.start_time_s);
    // The outcome is the truth's: whatever the planner believed, a flight that entered a
    // lethal circle or a no-fly zone, as they were when it passed, failed.
    let path = &flown_route.path;
    let entered = truth
        .first_violation(
            Checked::Path(path, problem.start_time_s),
            Clearance::ENTERED,
        )
        .is_some()
        || truth
            .moving_clearance(path, problem.start_time_s)
            .is_some_and(|clearance| clearance < -MOVING_TOLERANCE_M)
        || truth
            .moving_zone_crossed(path, problem.start_time_s)
            .is_some();
    let outcome = if entered {
        MissionOutcome::LethalEntry
    } else {
        outcome
    };
    let metrics = RouteMetrics::new(
        measure(&truth, &flown_route, problem.departure.angle),
        SearchStats::since(began, expanded),
    );
    Ok(MissionReport {
        outcome,
        algorithm: *algorithm,
        static_route: static_route.map(|r| r.certified(&truth)),
        flown_route: flown_route.certified(&truth),
        events: flyer.events,
        detours,
        metrics,
    })
}

/// The flying side of a simulation: the threats and zones still unknown and the event log.
struct Flyer {
    unknown: Vec<Sighting>,
    events: Vec<MissionEvent>,
    sensing: f64,
    speed_mps: f64,
}

impl Flyer {
    /// Unknown threats and zones sensed at `at` at time `t` (removed from the unknown set,
    /// logged).
    fn sense(&mut self, at: &Point, t: f64) -> Vec<Sighting> {
        let sensing = self.sensing;
        self.take(at, t, |s| s.sensed_at(at, t, sensing))
    }

    /// The unknown threats and zones `which` picks, removed from the unknown set and logged
    /// as sensed at `at` at time `t`.
    fn take(&mut self, at: &Point, t: f64, which: impl Fn(&Sighting) -> bool) -> Vec<Sighting> {
        let (sensed, still): (Vec<Sighting>, Vec<Sighting>) =
            self.unknown.drain(..).partition(|s| which(s));
        self.unknown = still;
        for s in &sensed {
            self.events.push(MissionEvent::ThreatSensed {
                threat_id: s.id().to_owned(),
                at: *at,
                time_s: t,
            });
        }
        sensed
    }

    /// How far along `element`, begun at time `t`, the first unknown threat or zone comes
    /// into sensing range (a threat's `Ru + r_max_m` circle, `Ru` from a zone), if one does.
    fn first_sensing(&self, element: &PathElement, t: f64) -> Option<f64> {
        self.unknown
            .iter()
            .filter_map(|s| s.first_sensed(element, t, self.speed_mps, self.sensing))
            .reduce(f64::min)
    }

    /// Flies the pure field, adding threats to it as they are sensed.
    fn fly_field(
        &mut self,
        known: &World,
        problem: &Problem,
        apf: &ApfParams,
    ) -> (MissionOutcome, Vec<Point>) {
        let vehicle = &known.vehicle;
        let mut flight = FieldFlight::new(problem.start, problem.departure, vehicle, &problem.goal)
            .within(&problem.limits)
            .leaving_at(problem.start_time_s);
        // The field's world: the known threats and those sensed so far.
        let mut sensed = known.clone();
        let mut field = Field::new(&sensed, problem.goal, *apf, false);
        loop {
            let now_sensed = self.sense(&flight.position(), flight.time_now());
            if !now_sensed.is_empty()
                && let Ok(w) = sensed.with_sightings(&now_sensed)
            {
                sensed = w;
                field = Field::new(&sensed, problem.goal, *apf, false);
            }
            match flight.step(&field) {
                None => {}
                Some(FlightEnd::Arrived) => {
                    return (MissionOutcome::ReachesGoal, flight.trajectory);
                }
                Some(FlightEnd::Failed(f)) => return (f.into(), flight.trajectory),
            }
        }
    }

    /// Flies `route`'s path, sensing continuously: at the exact point where the path first
    /// comes within sensing range of an unknown threat, the aircraft replans from its pose
    /// there and flies the new path on. Returns the outcome, the flown path, the nodes
    /// expanded by replans and the number of detours.
    fn fly_route(
        &mut self,
        mut world: World,
        settings: &ReplanSettings,
        route: &Route,
    ) -> (MissionOutcome, Vec<PathElement>, usize, usize) {
        let mut ahead: Vec<PathElement> = route.path.clone();
        let mut flown = Vec::new();
        let (mut expanded, mut detours) = (0, 0);
        let mut failure: Option<MissionOutcome> = None;
        let mut next = 0;
        // Mission time at the start of the element being flown.
        let mut now = route.eta_s.first().copied().unwrap_or(0.0);
        let speed = self.speed_mps;
        while let Some(&element) = ahead.get(next) {
            let Some(s) = self.first_sensing(&element, now) else {
                flown.push(element);
                now += element.length() / speed;
                next += 1;
                continue;
            };
            let (head, tail) = element.split_at(s);
            if s > 0.0 {
                flown.push(head);
            }
            let (at, heading) = element.pose_at(s);
            let (sensing, began) = (self.sensing, now);
            now += s / speed;
            let sensed = self.take(&at, now, |sighting| {
                sighting
                    .first_sensed(&element, began, speed, sensing)
                    .is_some_and(|entry| entry <= s + LETHAL_TOLERANCE_M)
            });
            let mut rest: Vec<PathElement> = tail.into_iter().collect();
            rest.extend_from_slice(&ahead[next + 1..]);
            let remaining = if rest.is_empty() {
                vec![at]
            } else {
                corners(&rest)
            };
            let pose = Pose {
                position: at,
                heading: Some(heading),
                turn_remaining_m: 0.0,
                time_s: now,
            };
            match replan_route(&world, &remaining, &pose, &sensed, settings) {
                Ok(r) => {
                    expanded += r.expanded_nodes;
                    world = r.world;
                    ahead = r.route.path;
                    next = 0;
                    if let Some(d) = r.detour {
                        detours += 1;
                        self.events.push(MissionEvent::Detour { detour: d });
                    } else {
                        self.events.push(MissionEvent::RouteKept {
                            threat_ids: r.new_threat_ids,
                        });
                    }
                }
                Err(e) => {
                    // The aircraft has nothing else to fly: it goes on, and the truth check
                    // tells whether that was fatal.
                    failure.get_or_insert_with(|| MissionOutcome::from(&e));
                    self.events.push(MissionEvent::ReplanFailed {
                        code: e.code().to_owned(),
                        at,
                    });
                    ahead = rest;
                    next = 0;
                }
            }
        }
        let outcome = failure.unwrap_or(MissionOutcome::ReachesGoal);
        (outcome, flown, expanded, detours)
    }
}

/// Rounding allowed in the truth and sensing checks, metres.
const LETHAL_TOLERANCE_M: f64 = 1e-6;

/// What the truth check allows against moving threats, metres: it measures arcs by chords
/// that stand within [`MOVING_ARC_TOLERANCE_M`] of them, the clearance on the safe side.
const MOVING_TOLERANCE_M: f64 = LETHAL_TOLERANCE_M + MOVING_ARC_TOLERANCE_M;

impl Positions for MissionEvent {
    fn map_positions(&mut self, f: &impl Fn(Point) -> Point) {
        match self {
            MissionEvent::ThreatSensed { at, .. } | MissionEvent::ReplanFailed { at, .. } => {
                at.map_positions(f);
            }
            MissionEvent::Detour { detour } => detour.map_positions(f),
            MissionEvent::RouteKept { .. } => {}
        }
    }
}

impl Positions for MissionReport {
    fn map_positions(&mut self, f: &impl Fn(Point) -> Point) {
        self.static_route.map_positions(f);
        self.flown_route.map_positions(f);
        self.events.map_positions(f);
    }
}
