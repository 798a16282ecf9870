//! The artificial potential field (paper eq. 1-6), scaled to map distances, and a flight that
//! follows it one step at a time within the vehicle's turn limit.
//!
//! Formulation: for a threat with lethal radius `r_l`, ρ is the distance to the lethal circle
//! and the influence band is `w = R − r_l` with `R = Ru + r_max + influence_margin_m`. With
//! ρ̂ = ρ / w, the repulsion is `K_r (1/ρ̂ − 1)(1/ρ̂²) ∇ρ` inside the band (ρ̂ < 1). The attraction
//! is `K_a (X_g − X) / d` capped at magnitude `K_a` beyond `d` (the widest band), so both
//! terms are O(K) at map scale and the paper's K_a = 5, K_r = 10 avoid threats. With
//! `goal_relief` (Ge & Cui), the repulsion is multiplied by ρ̂_g² (ρ̂_g = |X − X_g| / d capped
//! at 1) and gains the matching pull towards the goal, so it vanishes at the goal.

use crate::error::{ApfFailure, PlanError};
use crate::geometry::{Point, direction, turn_onto, unit, wrap_angle};
use crate::route::Departure;
use crate::search::SearchLimits;
use crate::world::{Bounds, Zone, non_negative, positive};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use std::time::Instant;
use utoipa::ToSchema;

/// Steps over which progress is measured to detect a stall (the scenario files' 40).
pub const STALL_WINDOW: usize = 40;

/// How often (in steps) a flight reads the clock.
const CLOCK_EVERY: usize = 64;

/// A flight that moved less than this fraction of its window's flown length has stalled.
const STALL_PROGRESS: f64 = 0.25;

/// The potential field's gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(default)]
pub struct ApfParams {
    /// Attraction gain `K_a`.
    #[schema(exclusive_minimum = 0.0)]
    pub k_att: f64,
    /// Repulsion gain `K_r`.
    #[schema(minimum = 0.0)]
    pub k_rep: f64,
    /// Influence distance beyond the exposure circle, metres.
    #[schema(minimum = 0.0)]
    pub influence_margin_m: f64,
}

impl Default for ApfParams {
    /// The paper's gains, K_a = 5 and K_r = 10, and a 4 km margin.
    fn default() -> Self {
        ApfParams {
            k_att: 5.0,
            k_rep: 10.0,
            influence_margin_m: 4000.0,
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
        non_negative("apf.influence_margin_m", self.influence_margin_m)?;
        Ok(())
    }
}

/// A potential field towards `goal` over a set of threat zones.
#[derive(Debug, Clone)]
pub struct Field {
    /// Zones the field repels from.
    pub zones: Vec<Zone>,
    /// Where the field pulls.
    pub goal: Point,
    /// Gains.
    pub params: ApfParams,
    /// Whether the repulsion fades near the goal (Ge & Cui).
    pub goal_relief: bool,
}

impl Field {
    fn band(&self, z: &Zone) -> f64 {
        z.exposure_radius - z.lethal_radius + self.params.influence_margin_m
    }

    /// Attraction normalisation length: the widest influence band.
    fn scale(&self) -> f64 {
        self.zones
            .iter()
            .map(|z| self.band(z))
            .fold(self.params.influence_margin_m, f64::max)
    }

    /// The total force at `x` (dimensionless, O(gains)).
    #[must_use]
    pub fn force(&self, x: &Point) -> Vector2<f64> {
        let scale = self.scale();
        let to_goal = self.goal - x;
        let goal_distance = to_goal.norm();
        let toward_goal = if goal_distance > 0.0 {
            to_goal / goal_distance
        } else {
            Vector2::zeros()
        };
        let mut force = toward_goal * self.params.k_att * (goal_distance / scale).min(1.0);
        let rho_g = (goal_distance / scale).min(1.0);
        for z in &self.zones {
            let band = self.band(z);
            let away = x - z.center;
            let rho = away.norm() - z.lethal_radius;
            if rho >= band {
                continue;
            }
            let rho_hat = (rho / band).max(1e-3);
            let gradient = if away.norm() > 0.0 {
                away / away.norm()
            } else {
                Vector2::x()
            };
            let push = self.params.k_rep * (1.0 / rho_hat - 1.0) / (rho_hat * rho_hat);
            if self.goal_relief {
                force += gradient * push * rho_g * rho_g;
                force += toward_goal * self.params.k_rep * (1.0 / rho_hat - 1.0).powi(2) * rho_g;
            } else {
                force += gradient * push;
            }
        }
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

/// A vehicle flying a [`Field`]: one step of `step` metres per call, turning at most
/// `max_turn` radians per step.
#[derive(Debug, Clone)]
pub struct Flight {
    /// Positions flown, the start first.
    pub trajectory: Vec<Point>,
    heading: Option<f64>,
    /// Largest turn of the next step: the departure's limit first, then `max_turn`.
    turn_limit: f64,
    /// Whether the next step starts the flown path (a turn then flies from a lead-in corner).
    path_begins: bool,
    step: f64,
    max_turn: f64,
    min_turn_radius: f64,
    /// Extra distance steps keep from the lethal circles for the arcs at their corners.
    arc_allowance: f64,
    bounds: Bounds,
    max_steps: usize,
    /// The request's limits on steps and time.
    budget_steps: usize,
    deadline: Option<Instant>,
}

impl Flight {
    /// A flight from `start` leaving as `departure` allows.
    #[must_use]
    pub fn new(
        start: Point,
        departure: Departure,
        step: f64,
        max_turn: f64,
        min_turn_radius: f64,
        bounds: Bounds,
        goal: &Point,
    ) -> Self {
        // Generous: twenty times the straight distance in steps, plus room to go around.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let max_steps = (20.0 * (goal - start).norm() / step) as usize + 200;
        Flight {
            trajectory: vec![start],
            heading: departure.angle,
            turn_limit: departure.max_turn.min(max_turn),
            path_begins: departure.path_begins,
            step,
            max_turn,
            min_turn_radius,
            arc_allowance: min_turn_radius * (1.0 - (max_turn / 2.0).cos()),
            bounds,
            max_steps,
            budget_steps: usize::MAX,
            deadline: None,
        }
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

    /// Current heading (math angle), once known.
    #[must_use]
    pub fn heading(&self) -> Option<f64> {
        self.heading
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
        if !legs
            .iter()
            .all(|(a, b)| clear(&field.zones, a, b, self.arc_allowance))
        {
            return false;
        }
        self.trajectory.extend(legs.into_iter().map(|(_, b)| b));
        self.path_begins = false;
        self.turn_limit = self.max_turn;
        true
    }

    /// Flies one step in `field`; `Some` when the flight ended.
    pub fn step(&mut self, field: &Field) -> Option<FlightEnd> {
        let here = self.position();
        let goal = field.goal;
        let to_goal = direction(&here, &goal);
        // The turn onto the goal: from a path's beginning the arc starts here.
        let goal_turn = match self.heading {
            Some(h) if self.path_begins => turn_onto(&here, h, &goal, self.min_turn_radius),
            Some(h) => Some(wrap_angle(to_goal - h)),
            None => Some(0.0),
        };
        let goal_distance = (goal - here).norm();
        if goal_distance <= self.step
            && let Some(turn) = goal_turn
            && turn.abs() <= self.turn_limit + 1e-12
            && (self.path_begins
                || self.min_turn_radius * (turn.abs() / 2.0).tan() <= goal_distance)
        {
            if self.fly_to(field, turn, goal) {
                self.heading = Some(direction(
                    &self.trajectory[self.trajectory.len() - 2],
                    &goal,
                ));
                return Some(FlightEnd::Arrived);
            }
            return Some(FlightEnd::Failed(ApfFailure::LethalEntry));
        }
        let force = field.force(&here);
        let desired = if force.norm() > 1e-12 {
            force.y.atan2(force.x)
        } else {
            self.heading.unwrap_or(to_goal)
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
        if !self.bounds.contains(&lead) || !self.bounds.contains(&next) {
            return Some(FlightEnd::Failed(ApfFailure::LeftBounds));
        }
        if !self.fly_to(field, turn, next) {
            return Some(FlightEnd::Failed(ApfFailure::LethalEntry));
        }
        self.heading = Some(wrap_angle(heading));
        let steps = self.trajectory.len() - 1;
        if steps >= STALL_WINDOW {
            let back = self.trajectory[self.trajectory.len() - 1 - STALL_WINDOW];
            #[allow(clippy::cast_precision_loss)]
            let window = STALL_WINDOW as f64 * self.step;
            if (next - back).norm() < STALL_PROGRESS * window {
                return Some(FlightEnd::Failed(self.stall_kind(field)));
            }
        }
        if steps >= self.budget_steps
            || (steps.is_multiple_of(CLOCK_EVERY)
                && self.deadline.is_some_and(|d| Instant::now() >= d))
        {
            return Some(FlightEnd::Failed(ApfFailure::OverBudget));
        }
        // Twenty times the way without arriving is wandering, not a budget.
        (steps >= self.max_steps).then_some(FlightEnd::Failed(ApfFailure::LocalMinimum))
    }

    /// A stall near the goal is the goal being unreachable (GNRON); elsewhere it is a local
    /// minimum of the field.
    fn stall_kind(&self, field: &Field) -> ApfFailure {
        if (field.goal - self.position()).norm() <= 2.0 * field.scale() {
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

/// Whether segment `a`–`b` keeps `extra` metres beyond every zone's keep-out circle.
fn clear(zones: &[Zone], a: &Point, b: &Point, extra: f64) -> bool {
    zones.iter().all(|z| {
        crate::geometry::segment_point_distance(a, b, &z.center) >= z.keep_out_radius + extra
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zone(x: f64, y: f64) -> Zone {
        Zone {
            center: Point::new(x, y),
            lethal_radius: 6000.0,
            exposure_radius: 9000.0,
            keep_out_radius: 6000.0,
        }
    }

    #[test]
    fn repulsion_is_comparable_to_attraction_at_map_scale() {
        let field = Field {
            zones: vec![zone(50_000.0, 0.0)],
            goal: Point::new(100_000.0, 0.0),
            params: ApfParams::default(),
            goal_relief: false,
        };
        // Halfway into the influence band in front of the threat the push outweighs the pull.
        let f = field.force(&Point::new(50_000.0 - 6000.0 - 3500.0, 0.0));
        assert!(f.x < 0.0, "{f}");
        // Outside the band only the capped attraction remains.
        let f = field.force(&Point::new(10_000.0, 0.0));
        assert!((f.norm() - 5.0).abs() < 1e-9);
    }

    #[test]
    fn goal_relief_silences_repulsion_at_the_goal() {
        let mut field = Field {
            zones: vec![zone(0.0, 9000.0)],
            goal: Point::new(0.0, 0.0),
            params: ApfParams::default(),
            goal_relief: false,
        };
        let near = Point::new(0.0, -10.0);
        assert!(field.force(&near).y < 0.0, "pushed off the goal");
        field.goal_relief = true;
        assert!(field.force(&near).y > 0.0, "pulled onto the goal");
    }
}
