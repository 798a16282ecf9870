//! The artificial potential field (paper eq. 1-6), scaled to map distances, and a flight that
//! follows it one step at a time within the vehicle's turn limit.
//!
//! Formulation: for a threat with lethal radius `r_l`, ρ is the distance to the lethal circle
//! and the influence band is `w = R − r_l` with `R = Ru + r_max + influence_margin_m`. With
//! ρ̂ = ρ / w, the repulsion is `K_r (1/ρ̂ − 1)(1/ρ̂²) ∇ρ` inside the band (ρ̂ < 1). The attraction
//! is `K_a (X_g − X) / d` capped at magnitude `K_a` beyond `d` (the widest band), so both
//! terms are O(K) at map scale and the paper's K_a = 5, K_r = 10 avoid threats. With
//! `goal_relief` (Ge & Cui), the repulsion is multiplied by ρ̂_g² (ρ̂_g = |X − X_g| / d capped
//! at 1) and gains the matching pull towards the goal, so it vanishes at the goal; with
//! `circulation` the push is turned 45° one way, to carry a flight round a threat head-on.
//! A no-fly zone pushes the same way from its nearest boundary point, over the influence
//! margin (ρ the distance to the polygon, `w` the margin).

use crate::error::{ApfFailure, NoRouteReason, PlanError, Unsafe};
use crate::model::flyability::Departure;
use crate::model::geometry::{
    NO_TURN_RAD, Point, direction, fillet_tangent, turn_onto, unit, wrap_angle,
};
use crate::model::path::PathElement;
use crate::model::route::{Route, RouteMetrics, SearchStats, measure};
use crate::model::world::{
    Checked, CircleReach, Clearance, Threat, ThreatCircles, Vehicle, World, non_negative, positive,
};
use crate::search::bounded::SearchLimits;
use crate::search::problem::{Algorithm, Plan, Problem};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;
use std::time::Instant;

/// A stall is judged over the last this many orbits flown, an orbit being the full circle
/// of the flight's tightest turn (`2π · L/φ`): a flight held in place by the field can do
/// no better than circle, so over two such circles it has made next to no progress, while
/// one that turns away from a threat and on has covered a good part of them.
const STALL_WINDOW_ORBITS: f64 = 2.0;

/// A flight whose net displacement over its stall window is less than this fraction of the
/// window has stalled.
const STALL_PROGRESS: f64 = 0.25;

/// How often (in steps) a flight reads the clock.
const CLOCK_EVERY: usize = 64;

/// Nearest a repulsion measures a threat, as a fraction of its band: the paper's `1/ρ`
/// stays finite on the band's inner edge.
const NEAREST_IN_BAND: f64 = 1e-3;

/// A force weaker than this has no direction: the flight keeps its heading.
const NO_FORCE: f64 = 1e-12;

/// The potential field's gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(default)]
pub struct ApfParams {
    /// Attraction gain `K_a`.
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0))]
    pub k_att: f64,
    /// Repulsion gain `K_r`.
    #[cfg_attr(feature = "service", schema(minimum = 0.0))]
    pub k_rep: f64,
    /// Influence distance beyond the exposure circle, metres; when absent, two of the
    /// vehicle's turn radii (`2·L/φ`, the room it needs to turn away), about the paper's
    /// 4 km at its 1 km steps and 2 km turn radius.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(minimum = 0.0))]
    pub influence_margin_m: Option<f64>,
}

impl Default for ApfParams {
    /// The paper's gains, K_a = 5 and K_r = 10, and a margin at the vehicle's scale.
    fn default() -> Self {
        ApfParams {
            k_att: 5.0,
            k_rep: 10.0,
            influence_margin_m: None,
        }
    }
}

impl ApfParams {
    /// Checks the gains: a field without attraction never reaches its goal, and a negative
    /// repulsion or margin would pull the aircraft into threats.
    ///
    /// # Errors
    /// `invalid_input` naming the `apf` field.
    pub fn validate(&self) -> Result<(), PlanError> {
        positive("apf.k_att", self.k_att)?;
        non_negative("apf.k_rep", self.k_rep)?;
        if let Some(margin) = self.influence_margin_m {
            non_negative("apf.influence_margin_m", margin)?;
        }
        Ok(())
    }

    /// The influence margin for `vehicle`: as given, or two of its turn radii.
    #[must_use]
    pub fn influence_margin(&self, vehicle: &Vehicle) -> f64 {
        self.influence_margin_m
            .unwrap_or_else(|| 2.0 * vehicle.step_turn_radius())
    }

    /// How far from a threat's centre its field reaches for `vehicle`: its exposure circle
    /// (`Ru + r_max`) plus the influence margin.
    #[must_use]
    pub fn influence_radius(&self, threat: &Threat, vehicle: &Vehicle) -> f64 {
        threat.exposure_radius(vehicle.radar_range_m) + self.influence_margin(vehicle)
    }
}

/// A potential field towards `goal` over a world's threats.
#[derive(Debug, Clone)]
pub struct Field<'w> {
    /// The world whose threats the field repels from (and whose index clears its steps).
    world: &'w World,
    /// Where the field pulls.
    goal: Point,
    /// Gains.
    params: ApfParams,
    /// Influence distance beyond the exposure circles, metres.
    influence_margin_m: f64,
    /// Attraction normalisation length: the widest influence band.
    scale: f64,
    /// The threats whose influence may reach a point, so that a force sums only those.
    near: CircleReach,
    /// Whether the repulsion fades near the goal (Ge & Cui).
    pub goal_relief: bool,
    /// Sense of the circulation added to the repulsion: `+1` turns its push 45°
    /// anticlockwise, `−1` clockwise, `0` (the paper's field) not at all. A head-on threat
    /// balances a radial field's pull and push on the line to the goal (a local minimum);
    /// circulation in a chosen sense carries the flight round that threat on that side.
    pub circulation: f64,
}

impl<'w> Field<'w> {
    /// The field of `params` towards `goal` over `world`'s threats, at its vehicle's scale.
    #[must_use]
    pub fn new(world: &'w World, goal: Point, params: ApfParams, goal_relief: bool) -> Self {
        let influence_margin_m = params.influence_margin(&world.vehicle);
        let scale = world
            .circles
            .iter()
            .chain(world.moving.iter().map(|m| &m.circles))
            .map(|z| z.exposure_radius - z.lethal_radius + influence_margin_m)
            .fold(influence_margin_m, f64::max);
        Field {
            world,
            goal,
            params,
            influence_margin_m,
            scale,
            near: world.circle_reach(influence_margin_m),
            goal_relief,
            circulation: 0.0,
        }
    }

    fn band(&self, z: &ThreatCircles) -> f64 {
        z.exposure_radius - z.lethal_radius + self.influence_margin_m
    }

    /// The total force at `x` at mission time `t` (dimensionless, O(gains)): moving threats
    /// and zones repel from where they are then.
    #[must_use]
    pub fn force_at(&self, x: &Point, t: f64) -> Vector2<f64> {
        let scale = self.scale;
        let to_goal = self.goal - x;
        let goal_distance = to_goal.norm();
        let toward_goal = if goal_distance > 0.0 {
            to_goal / goal_distance
        } else {
            Vector2::zeros()
        };
        let mut force = toward_goal * self.params.k_att * (goal_distance / scale).min(1.0);
        let rho_g = (goal_distance / scale).min(1.0);
        // The paper's push at distance `rho` inside a band `band` wide, away along `radial`.
        let mut repel = |radial: Vector2<f64>, rho: f64, band: f64| {
            let rho_hat = (rho / band).max(NEAREST_IN_BAND);
            let away_and_round = radial + Vector2::new(-radial.y, radial.x) * self.circulation;
            let push = self.params.k_rep * (1.0 / rho_hat - 1.0) / (rho_hat * rho_hat);
            if self.goal_relief {
                force += away_and_round * push * rho_g * rho_g;
                force += toward_goal * self.params.k_rep * (1.0 / rho_hat - 1.0).powi(2) * rho_g;
            } else {
                force += away_and_round * push;
            }
        };
        let mut circle = |z: &ThreatCircles, center: Point| {
            let band = self.band(z);
            let away = x - center;
            let rho = away.norm() - z.lethal_radius;
            if rho >= band {
                return;
            }
            let radial = if away.norm() > 0.0 {
                away / away.norm()
            } else {
                Vector2::x()
            };
            repel(radial, rho, band);
        };
        self.near.for_each_at(x, |i| {
            let z = &self.world.circles[i];
            circle(z, z.center);
        });
        for moving in &self.world.moving {
            if moving.threat.motion.active_at(t) {
                circle(&moving.circles, moving.center_at(t));
            }
        }
        // A no-fly zone repels from its nearest boundary point, over the influence margin; a
        // moving one from where it is at `t` (seen from it, `x` is offset the other way).
        let band = self.influence_margin_m;
        let still = Vector2::zeros();
        let zones = (self.world.no_fly.iter().map(|z| (z, still))).chain(
            self.world
                .moving_no_fly
                .iter()
                .filter(|z| z.motion.active_at(t))
                .map(|z| (z, z.motion.offset_at(t))),
        );
        for (zone, offset) in zones {
            let seen = x - offset;
            let (lo, hi) = zone.polygon.bounding_box();
            let reach = Vector2::repeat(band);
            let (lo, hi) = (lo - reach, hi + reach);
            if seen.x < lo.x
                || seen.y < lo.y
                || seen.x > hi.x
                || seen.y > hi.y
                || zone.polygon.contains(&seen)
            {
                continue;
            }
            let (nearest, rho) = zone.polygon.nearest_boundary_point(&seen);
            if rho < band && rho > 0.0 {
                repel((seen - nearest) / rho, rho, band);
            }
        }
        // Another aircraft repels from the nearest place it is within its time buffer, over
        // the same margin past its separation.
        self.world
            .traffic
            .for_each_near_point(x, t, band, |nearest, reach| {
                let away = x - nearest;
                let rho = away.norm() - reach;
                if rho < band && rho > 0.0 {
                    repel(away / away.norm(), rho, band);
                }
            });
        force
    }
}

/// Where a flight ended.
#[derive(Debug, Clone, PartialEq)]
pub enum FlightEnd {
    /// The goal was reached; the trajectory ends on it.
    Arrived,
    /// The flight failed; the trajectory is what was flown.
    Failed(ApfFailure),
}

/// A vehicle flying a [`Field`]: one step of `L` metres per call, turning at most `φ` per
/// step (the vehicle's per-step limit), so that it turns at [`Vehicle::step_turn_radius`]
/// at the tightest. Its rules are in metres and in that radius, never in steps, so that
/// they mean the same at every step length:
/// - it *arrives* when a turn-limited final approach reaches the goal (the turn onto it fits
///   in one step's limit, its fillet fits before it and the leg is clear) from within one
///   step, or from within one turn radius where the field pulls towards the goal;
/// - within two turn radii of a goal that lies inside its turning circle it holds its heading
///   (a go-around) instead of circling the goal for ever;
/// - it has *stalled* when it moved less than a quarter of the distance it flew over the
///   last two orbits, and has *wandered* after twenty times the straight
///   distance plus that window.
#[derive(Debug, Clone)]
pub struct FieldFlight {
    /// Positions flown, the start first.
    pub trajectory: Vec<Point>,
    /// Distance flown to each trajectory point, metres.
    flown_m: Vec<f64>,
    heading: Option<f64>,
    /// Largest turn of the next step: the departure's limit first, then `max_turn`.
    turn_limit: f64,
    /// Whether the next step starts the flown path (a turn then flies from a lead-in corner).
    path_begins: bool,
    step: f64,
    max_turn: f64,
    min_turn_radius: f64,
    /// The radius of the flight's tightest turn, `step / max_turn`.
    turn_radius: f64,
    /// Extra distance steps keep from the lethal circles for the arcs at their corners.
    arc_allowance: f64,
    /// Distance flown over which a stall is judged.
    stall_window_m: f64,
    /// Distance flown after which the flight is wandering.
    max_flown_m: f64,
    /// The request's limits on steps and time.
    budget_steps: usize,
    deadline: Option<Instant>,
    /// Mission time at the start, seconds.
    start_time_s: f64,
    speed_mps: f64,
}

impl FieldFlight {
    /// A flight of `vehicle` from `start` towards `goal` leaving as `departure` allows.
    #[must_use]
    pub fn new(start: Point, departure: Departure, vehicle: &Vehicle, goal: &Point) -> Self {
        let max_turn = vehicle.max_turn_per_step();
        let turn_radius = vehicle.step_turn_radius();
        let stall_window_m = STALL_WINDOW_ORBITS * TAU * turn_radius;
        FieldFlight {
            trajectory: vec![start],
            flown_m: vec![0.0],
            heading: departure.angle,
            turn_limit: departure.max_turn.min(max_turn),
            path_begins: departure.path_begins,
            step: vehicle.step_m,
            max_turn,
            min_turn_radius: vehicle.min_turn_radius_m,
            turn_radius,
            arc_allowance: vehicle.step_arc_allowance(),
            stall_window_m,
            max_flown_m: 20.0 * (goal - start).norm() + stall_window_m,
            budget_steps: usize::MAX,
            deadline: None,
            start_time_s: 0.0,
            speed_mps: vehicle.speed_mps,
        }
    }

    /// The flight leaving at mission time `t0_s`: moving threats and zones are met as they
    /// are when it gets to them.
    #[must_use]
    pub fn leaving_at(mut self, t0_s: f64) -> Self {
        self.start_time_s = t0_s;
        self
    }

    /// Mission time now.
    #[must_use]
    pub fn time_now(&self) -> f64 {
        self.time_at(self.flown())
    }

    /// Mission time when the flight has flown `flown_m` metres.
    fn time_at(&self, flown_m: f64) -> f64 {
        self.start_time_s + flown_m / self.speed_mps
    }

    /// The flight held to a request's limits: at most `max_expansions` steps, and none after
    /// its deadline (then it fails [`ApfFailure::OverBudget`]).
    #[must_use]
    pub fn within(mut self, limits: &SearchLimits) -> Self {
        self.budget_steps = limits.max_expansions;
        self.deadline = limits.deadline;
        self
    }

    /// Current position.
    ///
    /// # Panics
    /// Never: a flight always holds its start.
    #[must_use]
    pub fn position(&self) -> Point {
        *self
            .trajectory
            .last()
            .expect("a flight always has its start")
    }

    /// The departure of the next step.
    fn departure(&self) -> Departure {
        Departure {
            angle: self.heading,
            max_turn: self.turn_limit,
            path_begins: self.path_begins,
        }
    }

    /// Flies from the current position through a lead-in corner (when the path begins here
    /// and turns by `turn`) to `to`; `false` when a leg would come too close to a lethal circle.
    fn fly_to(&mut self, field: &Field, turn: f64, to: Point) -> bool {
        let mut from = self.position();
        let mut legs = Vec::with_capacity(2);
        if let Some(corner) = self.departure().lead_in(&from, turn, self.min_turn_radius) {
            legs.push((from, corner));
            from = corner;
        }
        legs.push((from, to));
        // Moving threats are met as they are when each leg is flown; the steps' times are
        // a step's time unsure of the arcs'.
        let slack = self.step / self.speed_mps;
        let mut flown = self.flown();
        let clear = legs.iter().all(|(a, b)| {
            let ta = self.time_at(flown);
            flown += (b - a).norm();
            field
                .world
                .timed_leg_cost(a, b, ta, self.arc_allowance, 0.0, slack)
                .is_some()
        });
        if !clear {
            return false;
        }
        for (a, b) in legs {
            let flown = self.flown() + (b - a).norm();
            self.trajectory.push(b);
            self.flown_m.push(flown);
        }
        self.path_begins = false;
        self.turn_limit = self.max_turn;
        true
    }

    /// The turn of a turn-limited final approach onto `goal` from here, if one exists: the
    /// turn fits in this step's limit and its fillet before the goal.
    fn approach_turn(&self, goal: &Point) -> Option<f64> {
        let here = self.position();
        let turn = match self.heading {
            // From a path's beginning the arc starts here.
            Some(h) if self.path_begins => turn_onto(&here, h, goal, self.min_turn_radius)?,
            Some(h) => wrap_angle(direction(&here, goal) - h),
            None => 0.0,
        };
        let fits =
            self.path_begins || fillet_tangent(self.min_turn_radius, turn) <= (goal - here).norm();
        (turn.abs() <= self.turn_limit + NO_TURN_RAD && fits).then_some(turn)
    }

    /// Flies one step in `field`; `Some` when the flight ended.
    pub fn step(&mut self, field: &Field) -> Option<FlightEnd> {
        let here = self.position();
        let goal = field.goal;
        let goal_distance = (goal - here).norm();
        let force = field.force_at(&here, self.time_at(self.flown()));
        // Within a step the goal is reached as in the paper; within a turn radius only where
        // the field leads to it, so that a goal the field holds the flight off (GNRON) stays
        // unreachable.
        let approach = goal_distance <= self.step
            || (goal_distance <= self.turn_radius && force.dot(&(goal - here)) > 0.0);
        if approach && let Some(turn) = self.approach_turn(&goal) {
            if self.fly_to(field, turn, goal) {
                self.heading = Some(direction(
                    &self.trajectory[self.trajectory.len() - 2],
                    &goal,
                ));
                return Some(FlightEnd::Arrived);
            }
            if goal_distance <= self.step {
                return Some(FlightEnd::Failed(ApfFailure::LethalEntry));
            }
        }
        let go_around = self.heading.is_some_and(|h| {
            goal_distance <= 2.0 * self.turn_radius
                && turn_onto(&here, h, &goal, self.turn_radius).is_none()
        });
        let desired = match self.heading {
            Some(h) if go_around => h,
            _ if force.norm() > NO_FORCE => force.y.atan2(force.x),
            heading => heading.unwrap_or_else(|| direction(&here, &goal)),
        };
        let turn = self.heading.map_or(0.0, |h| {
            wrap_angle(desired - h).clamp(-self.turn_limit, self.turn_limit)
        });
        let heading = self.heading.map_or(desired, |h| h + turn);
        let lead = self
            .departure()
            .lead_in(&here, turn, self.min_turn_radius)
            .unwrap_or(here);
        let next = lead + unit(heading) * self.step;
        let held = |a: &Point, b: &Point| {
            let leg = PathElement::Line { start: *a, end: *b };
            let clearance = Clearance {
                continuing: true,
                ..Clearance::HELD
            };
            field
                .world
                .first_violation(Checked::Element(&leg), clearance)
                .is_none()
        };
        if !held(&here, &lead) || !held(&lead, &next) {
            return Some(FlightEnd::Failed(ApfFailure::LeftBounds));
        }
        if !self.fly_to(field, turn, next) {
            return Some(FlightEnd::Failed(ApfFailure::LethalEntry));
        }
        self.heading = Some(wrap_angle(heading));
        if self.stalled() {
            return Some(FlightEnd::Failed(self.stall_kind(field)));
        }
        let steps = self.trajectory.len() - 1;
        if steps >= self.budget_steps
            || (steps.is_multiple_of(CLOCK_EVERY)
                && self.deadline.is_some_and(|d| Instant::now() >= d))
        {
            return Some(FlightEnd::Failed(ApfFailure::OverBudget));
        }
        // Twenty times the way without arriving is wandering, not a budget.
        (self.flown() >= self.max_flown_m).then_some(FlightEnd::Failed(ApfFailure::LocalMinimum))
    }

    /// Distance flown so far, metres.
    fn flown(&self) -> f64 {
        self.flown_m.last().copied().unwrap_or(0.0)
    }

    /// Whether the flight moved less than [`STALL_PROGRESS`] of its last stall window.
    fn stalled(&self) -> bool {
        let flown = self.flown();
        if flown < self.stall_window_m {
            return false;
        }
        // The last point at least a window back.
        let back = self
            .flown_m
            .partition_point(|&f| f <= flown - self.stall_window_m)
            .saturating_sub(1);
        let moved = (self.position() - self.trajectory[back]).norm();
        moved < STALL_PROGRESS * (flown - self.flown_m[back])
    }

    /// A stall near the goal is the goal being unreachable (GNRON); elsewhere it is a local
    /// minimum of the field.
    fn stall_kind(&self, field: &Field) -> ApfFailure {
        if (field.goal - self.position()).norm() <= 2.0 * field.scale {
            ApfFailure::GoalUnreachable
        } else {
            ApfFailure::LocalMinimum
        }
    }

    /// Flies until the flight ends.
    pub fn run(&mut self, field: &Field) -> FlightEnd {
        loop {
            if let Some(end) = self.step(field) {
                return end;
            }
        }
    }
}

/// Flies the pure potential field from start to goal over the known threats: the paper's
/// pure APF, for comparison with the hybrid.
///
/// # Errors
/// [`PlanError::Apf`] with the trajectory flown when the field fails.
pub fn plan_field(
    world: &World,
    problem: &Problem,
    params: &ApfParams,
    began: Instant,
) -> Result<Plan, PlanError> {
    let field = Field::new(world, problem.goal, *params, false);
    let mut flight = FieldFlight::new(
        problem.start,
        problem.departure,
        &world.vehicle,
        &problem.goal,
    )
    .within(&problem.limits)
    .leaving_at(problem.start_time_s);
    match flight.run(&field) {
        FlightEnd::Arrived => {
            let steps = flight.trajectory.len() - 1;
            let route = Route::gated(
                world,
                flight.trajectory.clone(),
                problem.departure.angle,
                &problem.goal,
                problem.start_time_s,
            )
            .map_err(|unsafe_route| match unsafe_route {
                Unsafe::EntersThreat { .. }
                | Unsafe::EntersZone { .. }
                | Unsafe::MeetsInTime { .. } => PlanError::Apf {
                    failure: ApfFailure::LethalEntry,
                    partial_route: flight.trajectory.clone(),
                },
                Unsafe::LeavesBounds => PlanError::Apf {
                    failure: ApfFailure::LeftBounds,
                    partial_route: flight.trajectory.clone(),
                },
                why => PlanError::NoRoute {
                    reason: NoRouteReason::Refused {
                        planner: Algorithm::Apf.name(),
                        why,
                    },
                },
            })?;
            let metrics = RouteMetrics::new(
                measure(world, &route, problem.departure.angle),
                SearchStats::since(began, steps),
            );
            Ok(Plan {
                algorithm: Algorithm::Apf,
                route,
                metrics,
            })
        }
        FlightEnd::Failed(failure) => Err(PlanError::Apf {
            failure,
            partial_route: flight.trajectory,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::world::Bounds;
    use crate::model::world::tests::{paper_vehicle, threat};

    /// One paper-sized threat (lethal 6 km, exposure 9 km with the radar range) at `(x, y)`.
    fn world_with_threat_at(x: f64, y: f64) -> World {
        let bounds = Bounds {
            min: Point::new(-100_000.0, -100_000.0),
            max: Point::new(200_000.0, 100_000.0),
        };
        World::new(bounds, paper_vehicle(), vec![threat("t", x, y)]).unwrap()
    }

    fn field(world: &World, goal: Point) -> Field<'_> {
        let params = ApfParams {
            influence_margin_m: Some(4000.0),
            ..ApfParams::default()
        };
        Field::new(world, goal, params, false)
    }

    #[test]
    fn repulsion_is_comparable_to_attraction_at_map_scale() {
        let world = world_with_threat_at(50_000.0, 0.0);
        let field = field(&world, Point::new(100_000.0, 0.0));
        // Halfway into the influence band in front of the threat the push outweighs the pull.
        let f = field.force_at(&Point::new(50_000.0 - 6000.0 - 3500.0, 0.0), 0.0);
        assert!(f.x < 0.0, "{f}");
        // Outside the band only the capped attraction remains.
        let f = field.force_at(&Point::new(10_000.0, 0.0), 0.0);
        assert!((f.norm() - 5.0).abs() < 1e-9);
    }

    #[test]
    fn goal_relief_silences_repulsion_at_the_goal() {
        let world = world_with_threat_at(0.0, 9000.0);
        let mut field = field(&world, Point::new(0.0, 0.0));
        let near = Point::new(0.0, -10.0);
        assert!(field.force_at(&near, 0.0).y < 0.0, "pushed off the goal");
        field.goal_relief = true;
        assert!(field.force_at(&near, 0.0).y > 0.0, "pulled onto the goal");
    }
}
