//! The turn rules a waypoint route must meet to be flown at the minimum turn radius: how it
//! may leave its start ([`Departure`]), the lead-in corner of a turn that begins at the start,
//! and the fillet check at every corner. Uses only geometry.

use crate::model::geometry::{
    ANGLE_ROUNDING_RAD, NO_TURN_RAD, Point, direction, fillet_tangent, turn_between, turn_onto,
    unit,
};
use std::f64::consts::{FRAC_PI_2, PI};

/// How a route may leave its start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Departure {
    /// Heading at the start (math angle), when given; free when `None`.
    pub angle: Option<f64>,
    /// Largest heading change of the first planning step, radians.
    pub max_turn: f64,
    /// Whether the flown path begins at the start: then a turn there cannot use flight behind
    /// it for its fillet and is flown from a corner ahead (see [`Departure::lead_in`]). False
    /// for a pose in the middle of a route, whose previous leg holds the fillet.
    pub path_begins: bool,
}

impl Departure {
    /// A start with a free heading.
    #[must_use]
    pub fn free() -> Self {
        Departure {
            angle: None,
            max_turn: PI,
            path_begins: true,
        }
    }

    /// A pose in the middle of a route, heading `angle`, turning at most `max_turn` onto the
    /// next leg.
    #[must_use]
    pub fn mid_route(angle: Option<f64>, max_turn: f64) -> Self {
        Departure {
            angle,
            max_turn,
            path_begins: false,
        }
    }

    /// Where the flown path begins: at `angle` (when given), the first step turning at most
    /// `max_turn`.
    #[must_use]
    pub fn at_start(angle: Option<f64>, max_turn: f64) -> Self {
        Departure {
            angle,
            max_turn,
            path_begins: true,
        }
    }

    /// The corner from which a path that begins at `from` turns by `turn` radians: ahead on
    /// the heading by the fillet's tangent `R·tan(turn/2)`, so that the arc starts exactly
    /// at `from`. `None` when the turn needs no such corner (no heading, no turn, or a pose
    /// mid-route).
    #[must_use]
    pub fn lead_in(&self, from: &Point, turn: f64, min_turn_radius: f64) -> Option<Point> {
        let angle = self
            .angle
            .filter(|_| self.path_begins && turn.abs() > NO_TURN_RAD)?;
        Some(from + unit(angle) * (fillet_tangent(min_turn_radius, turn)))
    }
}

/// How far from a reversal a first turn must be for a lead-in corner, radians: nearer, the
/// corner would lie far ahead (the fillet's tangent grows without bound).
const NEAR_REVERSAL_RAD: f64 = 1e-6;

/// Slack on the room for two fillets on one leg, metres: a micrometre absorbs rounding on
/// legs that exactly fit.
const FIT_ROUNDING_M: f64 = 1e-6;

/// `waypoints` made to leave their start along the departure's heading: when the first leg
/// turns off it, a lead-in corner is inserted where the turn onto the second waypoint (with
/// the arc starting at the start) meets the heading. Unchanged when no corner is needed or
/// the second waypoint lies inside the turning circle (the check then refuses the route).
#[must_use]
pub fn with_lead_in(
    waypoints: &[Point],
    departure: &Departure,
    min_turn_radius: f64,
) -> Vec<Point> {
    let mut out = waypoints.to_vec();
    if let (Some(angle), [start, next, ..]) = (departure.angle, waypoints)
        && let Some(turn) = turn_onto(start, angle, next, min_turn_radius)
        && turn.abs() < PI - NEAR_REVERSAL_RAD
        && let Some(corner) = departure.lead_in(start, turn, min_turn_radius)
    {
        out.insert(1, corner);
    }
    out
}

/// The corners of an arc of `turn` radians (+ left, − right) at `radius` flown from `from`
/// heading `angle`: one corner per piece of at most a quarter turn, each corner's fillet being
/// that piece of the arc; with the point and heading where the arc ends.
#[must_use]
pub fn arc_corners(from: Point, angle: f64, turn: f64, radius: f64) -> (Vec<Point>, Point, f64) {
    if turn == 0.0 {
        return (Vec::new(), from, angle);
    }
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let pieces = (turn.abs() / FRAC_PI_2).ceil().max(1.0) as usize;
    #[allow(clippy::cast_precision_loss)]
    let piece = turn / pieces as f64;
    let tangent = fillet_tangent(radius, piece.abs());
    let (mut at, mut heading) = (from, angle);
    let mut corners = Vec::with_capacity(pieces);
    for _ in 0..pieces {
        let corner = at + unit(heading) * tangent;
        heading += piece;
        at = corner + unit(heading) * tangent;
        corners.push(corner);
    }
    (corners, at, heading)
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
    /// The first leg leaves a path that begins at the start off the start heading.
    LeavesOffHeading {
        /// The turn from the heading onto the first leg, radians.
        turn: f64,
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

impl std::fmt::Display for FlyabilityViolation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            FlyabilityViolation::Degenerate { leg } => {
                write!(
                    f,
                    "leg {leg} has no length (fewer than two distinct waypoints)"
                )
            }
            FlyabilityViolation::Reversal { waypoint } => {
                write!(f, "waypoint {waypoint} reverses the direction of flight")
            }
            FlyabilityViolation::StartTurnTooSharp { turn, limit } => write!(
                f,
                "the turn at the start ({:.1}°) exceeds the {:.1}° allowed",
                turn.to_degrees(),
                limit.to_degrees()
            ),
            FlyabilityViolation::LeavesOffHeading { turn } => write!(
                f,
                "the first leg leaves {:.1}° off the start heading",
                turn.to_degrees()
            ),
            FlyabilityViolation::FilletsDoNotFit {
                leg,
                needed_m,
                available_m,
            } => write!(
                f,
                "leg {leg} is {available_m:.1} m long but its turns need {needed_m:.1} m"
            ),
        }
    }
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
        if k == 0 && departure.angle.is_some() {
            if departure.path_begins && turn > ANGLE_ROUNDING_RAD {
                return Err(FlyabilityViolation::LeavesOffHeading { turn });
            }
            if turn > departure.max_turn + ANGLE_ROUNDING_RAD {
                return Err(FlyabilityViolation::StartTurnTooSharp {
                    turn,
                    limit: departure.max_turn,
                });
            }
        }
        if turn > std::f64::consts::PI - ANGLE_ROUNDING_RAD {
            return Err(FlyabilityViolation::Reversal { waypoint: k });
        }
        needed += fillet_tangent(min_turn_radius, turn);
    }
    if needed > available + FIT_ROUNDING_M {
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
    fn a_path_that_begins_at_the_start_leaves_along_its_heading() {
        let route = pts(&[(0.0, 0.0), (1000.0, 0.0)]);
        let north = std::f64::consts::FRAC_PI_2;
        assert!(matches!(
            check_flyable(&route, &Departure::at_start(Some(north), PI), 1000.0),
            Err(FlyabilityViolation::LeavesOffHeading { .. })
        ));
        assert!(check_flyable(&route, &Departure::at_start(Some(0.0), PI), 1e9).is_ok());
        // Mid-route the corner at the pose may use the leg behind it.
        assert!(check_flyable(&route, &Departure::mid_route(Some(north), PI), 1000.0).is_ok());
        assert!(check_flyable(&route, &Departure::mid_route(Some(north), PI), 1200.0).is_err());
    }

    #[test]
    fn a_departure_limits_the_turn_at_the_start() {
        let route = pts(&[(0.0, 0.0), (1000.0, 1000.0)]);
        // Heading east, first leg north-east: 45°.
        assert!(check_flyable(&route, &Departure::mid_route(Some(0.0), 0.8), 10.0).is_ok());
        assert!(matches!(
            check_flyable(&route, &Departure::mid_route(Some(0.0), 0.7), 10.0),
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
