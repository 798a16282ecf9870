//! Routes as waypoint polylines, their metrics, and the flyability check every returned route
//! passes: at each corner the fillet of radius `R_min` must fit on the legs either side of it.

use crate::geometry::{Point, direction, polyline_length, turn_between};
use crate::world::World;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// A route from start to goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Route {
    /// Waypoints `[x, y]` in metres, start first, goal last.
    #[schema(value_type = Vec<Vec<f64>>)]
    pub waypoints: Vec<Point>,
}

/// Quality and cost figures of a route.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RouteMetrics {
    /// Flown length, metres.
    pub length_m: f64,
    /// Smallest distance from the route to any lethal circle, metres; `null` without threats.
    pub min_clearance_m: Option<f64>,
    /// Route length inside exposure bands, metres.
    pub exposure_m: f64,
    /// Largest heading change at a waypoint (including the start, when a start heading is
    /// given), degrees.
    pub max_turn_deg: f64,
    /// Search nodes expanded to find the route.
    pub expanded_nodes: usize,
    /// Wall time spent planning, milliseconds.
    pub planning_ms: f64,
}

/// How a route may leave its start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Departure {
    /// Heading at the start (math angle), when given; free when `None`.
    pub angle: Option<f64>,
    /// Largest heading change at the start when a heading is given, radians.
    pub max_turn: f64,
}

impl Departure {
    /// A start with a free heading.
    #[must_use]
    pub fn free() -> Self {
        Departure {
            angle: None,
            max_turn: std::f64::consts::PI,
        }
    }

    /// A start with `angle` (when given), turning at most `max_turn` onto the first leg.
    #[must_use]
    pub fn new(angle: Option<f64>, max_turn: f64) -> Self {
        Departure { angle, max_turn }
    }
}

/// Why a polyline cannot be flown.
#[derive(Debug, Clone, PartialEq)]
pub enum FlyabilityViolation {
    /// Fewer than two waypoints, or two consecutive identical ones.
    Degenerate {
        /// Index of the offending leg.
        leg: usize,
    },
    /// A corner reverses direction (a heading change of 180°).
    Reversal {
        /// Index of the waypoint.
        waypoint: usize,
    },
    /// The turn at the start exceeds what the departure allows.
    StartTurnTooSharp {
        /// The turn, radians.
        turn: f64,
        /// The limit, radians.
        limit: f64,
    },
    /// The fillets at both ends of a leg need more room than the leg has.
    FilletsDoNotFit {
        /// Index of the leg (from waypoint `leg` to `leg + 1`).
        leg: usize,
        /// Tangent lengths needed, metres.
        needed_m: f64,
        /// Leg length, metres.
        available_m: f64,
    },
}

/// Heading change (radians, `[0, π]`) at each waypoint: index 0 is the turn from the start
/// heading onto the first leg (0 when the heading is free), the last is 0 (the goal).
#[must_use]
pub fn corner_turns(waypoints: &[Point], start_angle: Option<f64>) -> Vec<f64> {
    (0..waypoints.len())
        .map(|k| turn_at(waypoints, start_angle, k))
        .collect()
}

/// Heading change (radians) at waypoint `k`, computed from its neighbours only.
fn turn_at(waypoints: &[Point], start_angle: Option<f64>, k: usize) -> f64 {
    if k + 1 >= waypoints.len() {
        return 0.0;
    }
    let outgoing = direction(&waypoints[k], &waypoints[k + 1]);
    if k == 0 {
        start_angle.map_or(0.0, |h| turn_between(h, outgoing))
    } else {
        turn_between(direction(&waypoints[k - 1], &waypoints[k]), outgoing)
    }
}

/// Checks one leg (from waypoint `leg` to `leg + 1`) of the fillet model; see
/// [`check_flyable`].
///
/// # Errors
/// The violation on this leg.
pub fn check_leg(
    waypoints: &[Point],
    departure: &Departure,
    min_turn_radius: f64,
    leg: usize,
) -> Result<(), FlyabilityViolation> {
    let available = (waypoints[leg + 1] - waypoints[leg]).norm();
    if available == 0.0 {
        return Err(FlyabilityViolation::Degenerate { leg });
    }
    let mut needed = 0.0;
    for k in [leg, leg + 1] {
        let turn = turn_at(waypoints, departure.angle, k);
        if k == 0 && departure.angle.is_some() && turn > departure.max_turn + 1e-9 {
            return Err(FlyabilityViolation::StartTurnTooSharp {
                turn,
                limit: departure.max_turn,
            });
        }
        if turn > std::f64::consts::PI - 1e-9 {
            return Err(FlyabilityViolation::Reversal { waypoint: k });
        }
        needed += min_turn_radius * (turn / 2.0).tan();
    }
    // A micrometre of slack absorbs rounding on legs that exactly fit.
    if needed > available + 1e-6 {
        return Err(FlyabilityViolation::FilletsDoNotFit {
            leg,
            needed_m: needed,
            available_m: available,
        });
    }
    Ok(())
}

/// Checks the fillet model of flyability.
///
/// Each corner turning by θ is flown as an arc of radius `min_turn_radius`, which starts and
/// ends `R·tan(θ/2)` from the corner; every leg must hold the tangents of both its ends. The
/// departure's heading, when given, makes the start a corner too: it may turn at most the
/// departure's `max_turn` (the tangent of that fillet is taken from the straight flight
/// before the start), and its tangent must fit on the first leg.
///
/// # Errors
/// The first violation found, leg by leg from the start.
pub fn check_flyable(
    waypoints: &[Point],
    departure: &Departure,
    min_turn_radius: f64,
) -> Result<(), FlyabilityViolation> {
    if waypoints.len() < 2 {
        return Err(FlyabilityViolation::Degenerate { leg: 0 });
    }
    (0..waypoints.len() - 1)
        .try_for_each(|leg| check_leg(waypoints, departure, min_turn_radius, leg))
}

/// Computes the metrics of `route` in `world`; the search figures are passed through.
#[must_use]
pub fn measure(
    world: &World,
    route: &Route,
    start_angle: Option<f64>,
    expanded_nodes: usize,
    planning_ms: f64,
) -> RouteMetrics {
    let wps = &route.waypoints;
    let legs = wps.windows(2);
    let min_clearance = legs
        .clone()
        .map(|w| world.segment_clearance(&w[0], &w[1]))
        .fold(f64::INFINITY, f64::min);
    let exposure = legs.map(|w| world.exposure_length(&w[0], &w[1])).sum();
    let max_turn = corner_turns(wps, start_angle)
        .into_iter()
        .fold(0.0, f64::max);
    RouteMetrics {
        length_m: polyline_length(wps),
        min_clearance_m: min_clearance.is_finite().then_some(min_clearance),
        exposure_m: exposure,
        max_turn_deg: max_turn.to_degrees(),
        expanded_nodes,
        planning_ms,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn pts(v: &[(f64, f64)]) -> Vec<Point> {
        v.iter().map(|&(x, y)| Point::new(x, y)).collect()
    }

    #[test]
    fn a_gentle_corner_is_flyable_and_a_sharp_one_is_not() {
        // 90° corner needs R·tan(45°) = R on each adjacent leg.
        let route = pts(&[(0.0, 0.0), (1000.0, 0.0), (1000.0, 1000.0)]);
        assert!(check_flyable(&route, &Departure::free(), 1000.0).is_ok());
        assert!(matches!(
            check_flyable(&route, &Departure::free(), 1001.0),
            Err(FlyabilityViolation::FilletsDoNotFit { leg: 0, .. })
        ));
    }

    #[test]
    fn the_start_heading_is_a_corner() {
        let route = pts(&[(0.0, 0.0), (1000.0, 0.0)]);
        // Heading north (math angle π/2), first leg east: a 90° turn needing R on the leg.
        let north = std::f64::consts::FRAC_PI_2;
        assert!(check_flyable(&route, &Departure::new(Some(north), PI), 1000.0).is_ok());
        assert!(check_flyable(&route, &Departure::new(Some(north), PI), 1200.0).is_err());
        assert!(check_flyable(&route, &Departure::new(Some(0.0), PI), 1e9).is_ok());
    }

    #[test]
    fn a_departure_limits_the_turn_at_the_start() {
        let route = pts(&[(0.0, 0.0), (1000.0, 1000.0)]);
        // Heading east, first leg north-east: 45°.
        assert!(check_flyable(&route, &Departure::new(Some(0.0), 0.8), 10.0).is_ok());
        assert!(matches!(
            check_flyable(&route, &Departure::new(Some(0.0), 0.7), 10.0),
            Err(FlyabilityViolation::StartTurnTooSharp { .. })
        ));
    }

    #[test]
    fn reversals_and_repeated_points_are_rejected() {
        let back = pts(&[(0.0, 0.0), (1000.0, 0.0), (0.0, 0.0)]);
        assert_eq!(
            check_flyable(&back, &Departure::free(), 1.0),
            Err(FlyabilityViolation::Reversal { waypoint: 1 })
        );
        let repeated = pts(&[(0.0, 0.0), (0.0, 0.0), (5.0, 0.0)]);
        assert!(check_flyable(&repeated, &Departure::free(), 1.0).is_err());
    }
}
