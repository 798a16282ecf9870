//! Plane geometry in the local east-north frame: points, headings, and the segment-circle
//! queries (distance, overlap interval) that collision checks and exposure costs are built on.
//! Angles are radians measured counter-clockwise from east unless a name says `heading_deg`.

use nalgebra::{Point2, Vector2};
use std::f64::consts::{PI, TAU};

/// A position in metres, x east, y north.
pub type Point = Point2<f64>;

/// The farthest from the frame's origin an object (a threat's centre or radius, a polygon's
/// vertex) may be given, metres: a hundred thousand kilometres, eight Earth diameters, so that
/// the squares and products of the checks stay finite far from overflow.
pub const MAX_COORDINATE_M: f64 = 1e8;

/// Rounding allowed when angles worked out along different ways are compared, radians: a
/// hair below a full turn is none, a turn a hair over its limit is at it (a nanoradian moves
/// a point a micrometre at a thousand kilometres).
pub const ANGLE_ROUNDING_RAD: f64 = 1e-9;

/// A turn this small is none, and a limit passed by no more is kept, radians: what rounding
/// leaves of an angle taken straight from a heading.
pub const NO_TURN_RAD: f64 = 1e-12;

/// Rounding allowed when lengths or costs worked out along different ways are compared,
/// metres.
pub const LENGTH_ROUNDING_M: f64 = 1e-9;

/// Rounding allowed when a ratio is rounded to a whole count (how many steps fit): one a
/// hair off a whole number counts as it.
pub const COUNT_ROUNDING: f64 = 1e-9;

/// Whether `p` is finite and within [`MAX_COORDINATE_M`] of the origin on each axis.
#[must_use]
pub fn is_placed(p: &Point) -> bool {
    p.x.abs() <= MAX_COORDINATE_M && p.y.abs() <= MAX_COORDINATE_M
}

/// Converts an aviation heading (degrees clockwise from north) to a math angle in radians.
#[must_use]
pub fn heading_deg_to_angle(heading_deg: f64) -> f64 {
    wrap_angle((90.0 - heading_deg).to_radians())
}

/// Converts a math angle in radians to an aviation heading in degrees, in `[0, 360)`.
#[must_use]
pub fn angle_to_heading_deg(angle: f64) -> f64 {
    let heading = (90.0 - angle.to_degrees()).rem_euclid(360.0);
    // rem_euclid can round up to exactly 360.0 for tiny negative inputs.
    if heading >= 360.0 { 0.0 } else { heading }
}

/// Wraps an angle to `(-π, π]`.
#[must_use]
pub fn wrap_angle(angle: f64) -> f64 {
    // Planner angles are sums and differences of a few wrapped angles: avoid fmod for them.
    if angle > -PI && angle <= PI {
        return angle;
    }
    if angle > -3.0 * PI && angle <= 3.0 * PI {
        return if angle > PI { angle - TAU } else { angle + TAU };
    }
    let wrapped = (angle + PI).rem_euclid(TAU) - PI;
    if wrapped <= -PI {
        wrapped + TAU
    } else {
        wrapped
    }
}

/// Direction angle of the vector from `a` to `b`.
#[must_use]
pub fn direction(a: &Point, b: &Point) -> f64 {
    let d = b - a;
    d.y.atan2(d.x)
}

/// Unit vector at math angle `angle`.
#[must_use]
pub fn unit(angle: f64) -> Vector2<f64> {
    Vector2::new(angle.cos(), angle.sin())
}

/// Absolute heading change, in `[0, π]`, between two direction angles.
#[must_use]
pub fn turn_between(from: f64, to: f64) -> f64 {
    wrap_angle(to - from).abs()
}

/// The corners (lowest, highest) of the square holding the circle of `radius` round `center`.
#[must_use]
pub fn circle_box(center: &Point, radius: f64) -> (Point, Point) {
    let r = Vector2::new(radius, radius);
    (center - r, center + r)
}

/// Distance from `c` to the closest point of segment `a`–`b`.
#[must_use]
pub fn segment_point_distance(a: &Point, b: &Point, c: &Point) -> f64 {
    (c - closest_on_segment(a, b, c)).norm()
}

/// The point of segment `a`–`b` closest to `p` (`a` for a degenerate segment).
#[must_use]
pub fn closest_on_segment(a: &Point, b: &Point, p: &Point) -> Point {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if len2 == 0.0 {
        return *a;
    }
    let t = ((p - a).dot(&ab) / len2).clamp(0.0, 1.0);
    a + ab * t
}

/// Twice the signed area of the triangle `a`, `b`, `c`: positive when `c` lies left of the
/// line from `a` to `b`.
#[must_use]
pub fn cross(a: &Point, b: &Point, c: &Point) -> f64 {
    (b - a).perp(&(c - a))
}

/// Whether segments `a`–`b` and `c`–`d` share a point (touching counts).
#[must_use]
pub fn segments_meet(a: &Point, b: &Point, c: &Point, d: &Point) -> bool {
    let (d1, d2) = (cross(c, d, a), cross(c, d, b));
    let (d3, d4) = (cross(a, b, c), cross(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    // Collinear or touching: an end lies on the other segment.
    let on = |p: &Point, q: &Point, r: &Point, side: f64| {
        side == 0.0 && segment_point_distance(p, q, r) == 0.0
    };
    on(c, d, a, d1) || on(c, d, b, d2) || on(a, b, c, d3) || on(a, b, d, d4)
}

/// Distance between segments `a`–`b` and `c`–`d` (0 when they meet).
#[must_use]
pub fn segment_segment_distance(a: &Point, b: &Point, c: &Point, d: &Point) -> f64 {
    if segments_meet(a, b, c, d) {
        return 0.0;
    }
    segment_point_distance(c, d, a)
        .min(segment_point_distance(c, d, b))
        .min(segment_point_distance(a, b, c))
        .min(segment_point_distance(a, b, d))
}

/// The points where segment `a`–`b` meets the circle of `radius` round `center` (none, one
/// when it touches or one end is inside, or two).
#[must_use]
pub fn segment_circle_points(a: &Point, b: &Point, center: &Point, radius: f64) -> Vec<Point> {
    let ab = b - a;
    let length = ab.norm();
    if length == 0.0 {
        return Vec::new();
    }
    let along = ab / length;
    let foot = (center - a).dot(&along);
    let off = along.perp(&(center - a));
    if off.abs() > radius {
        return Vec::new();
    }
    let half = (radius * radius - off * off).max(0.0).sqrt();
    [foot - half, foot + half]
        .into_iter()
        .filter(|t| (0.0..=length).contains(t))
        .map(|t| a + along * t)
        .collect()
}

/// How far before and after a corner turning by `turn` radians its fillet of `radius` starts
/// and ends on the legs: `radius · tan(|turn| / 2)`.
#[must_use]
pub fn fillet_tangent(radius: f64, turn: f64) -> f64 {
    radius * (turn.abs() / 2.0).tan()
}

/// How much shorter than its two legs a corner turning by `turn` radians is flown on its
/// fillet of `radius`: the arc replaces the two tangent lengths.
#[must_use]
pub fn fillet_shortening(radius: f64, turn: f64) -> f64 {
    2.0 * fillet_tangent(radius, turn) - radius * turn.abs()
}

/// The parameter interval `[t0, t1] ⊆ [0, 1]` of segment `a`–`b` that lies inside the open
/// disk of radius `r` around `c`, or `None` when the segment misses it.
#[must_use]
pub fn segment_disk_interval(a: &Point, b: &Point, c: &Point, r: f64) -> Option<(f64, f64)> {
    let d = b - a;
    let f = a - c;
    let qa = d.norm_squared();
    let qb = 2.0 * f.dot(&d);
    let qc = f.norm_squared() - r * r;
    if qa == 0.0 {
        return (qc < 0.0).then_some((0.0, 0.0));
    }
    let disc = qb * qb - 4.0 * qa * qc;
    if disc <= 0.0 {
        return None;
    }
    let sq = disc.sqrt();
    let t0 = ((-qb - sq) / (2.0 * qa)).max(0.0);
    let t1 = ((-qb + sq) / (2.0 * qa)).min(1.0);
    (t0 < t1).then_some((t0, t1))
}

/// The turn (radians, + left, − right) of the shortest path from the pose (`p`, heading
/// `angle`) to `target` whose curvature never exceeds `1 / radius`: an arc turning towards the
/// target until it points at it, then the tangent line. `None` when the target lies inside
/// that turning circle.
#[must_use]
pub fn turn_onto(p: &Point, angle: f64, target: &Point, radius: f64) -> Option<f64> {
    let (arc, _, side) = turn_and_tangent(p, angle, target, radius)?;
    Some(arc * side)
}

/// The arc (radians, unsigned), the tangent length and the side (+1 left, −1 right) of
/// [`turn_onto`]'s path.
fn turn_and_tangent(p: &Point, angle: f64, target: &Point, radius: f64) -> Option<(f64, f64, f64)> {
    let d = target - p;
    let (cos, sin) = (angle.cos(), angle.sin());
    // The target in the pose's frame, mirrored so that it lies to the left.
    let x = cos * d.x + sin * d.y;
    let lateral = cos * d.y - sin * d.x;
    let y = lateral.abs();
    // Measured from the centre of the left turning circle, (0, radius).
    let (dx, dy) = (x, y - radius);
    let centre_distance = dx.hypot(dy);
    if centre_distance <= radius {
        return None;
    }
    let tangent = (centre_distance * centre_distance - radius * radius).sqrt();
    let leave_at = dy.atan2(dx) - (radius / centre_distance).acos();
    let arc = (leave_at + std::f64::consts::FRAC_PI_2).rem_euclid(TAU);
    // Straight ahead rounds to just below a full turn.
    let arc = if arc > TAU - ANGLE_ROUNDING_RAD {
        0.0
    } else {
        arc
    };
    Some((arc, tangent, if lateral < 0.0 { -1.0 } else { 1.0 }))
}

/// Length of [`turn_onto`]'s path. Targets inside the turning circle get the straight
/// distance, which is shorter than any such path, so the result never overestimates.
#[must_use]
pub fn turn_then_straight_length(p: &Point, angle: f64, target: &Point, radius: f64) -> f64 {
    turn_and_tangent(p, angle, target, radius).map_or_else(
        || (target - p).norm(),
        |(arc, tangent, _)| radius * arc + tangent,
    )
}

/// Total length of a polyline.
#[must_use]
pub fn polyline_length(points: &[Point]) -> f64 {
    points.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

/// The point `distance` metres along `polyline`, and the polyline from there on (starting
/// with that point); the last point when the polyline is shorter.
///
/// # Panics
/// On an empty polyline.
#[must_use]
pub fn split_along(polyline: &[Point], distance: f64) -> (Point, Vec<Point>) {
    let mut left = distance;
    for (i, w) in polyline.windows(2).enumerate() {
        let leg = (w[1] - w[0]).norm();
        if leg > left {
            let at = w[0] + (w[1] - w[0]) * (left / leg);
            let mut onward = vec![at];
            onward.extend(&polyline[i + 1..]);
            return (at, onward);
        }
        left -= leg;
    }
    let last = *polyline.last().expect("a polyline has a point");
    (last, vec![last])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headings_round_trip_through_math_angles() {
        for heading in [0.0, 45.0, 90.0, 180.0, 270.0, 359.5] {
            let back = angle_to_heading_deg(heading_deg_to_angle(heading));
            assert!((back - heading).abs() < 1e-9, "{heading} -> {back}");
        }
        // North is +y, east is +x.
        let north = unit(heading_deg_to_angle(0.0));
        assert!((north.y - 1.0).abs() < 1e-12);
        let east = unit(heading_deg_to_angle(90.0));
        assert!((east.x - 1.0).abs() < 1e-12);
    }

    #[test]
    fn turning_towards_a_point_costs_an_arc_and_a_tangent() {
        let origin = Point::origin();
        // Straight ahead: the distance itself.
        let ahead = turn_then_straight_length(&origin, 0.0, &Point::new(10.0, 0.0), 1.0);
        assert!((ahead - 10.0).abs() < 1e-9);
        // Behind, on the axis, far away: half a turn then back past the start.
        let behind = turn_then_straight_length(&origin, 0.0, &Point::new(-100.0, 0.0), 1.0);
        assert!(behind > 100.0 && behind < 100.0 + std::f64::consts::PI + 1.0);
        // A quarter turn onto a target level with the circle's top.
        let side = turn_then_straight_length(&origin, 0.0, &Point::new(1.0, 5.0), 1.0);
        let expected = std::f64::consts::FRAC_PI_2 + 4.0;
        assert!((side - expected).abs() < 1e-9, "{side} vs {expected}");
        // Mirror symmetry.
        let right = turn_then_straight_length(&origin, 0.0, &Point::new(1.0, -5.0), 1.0);
        assert!((side - right).abs() < 1e-9);
    }

    #[test]
    fn a_fillet_shortens_a_corner_by_its_two_tangents_less_its_arc() {
        assert!(fillet_shortening(1000.0, 0.0).abs() < 1e-12);
        let quarter = fillet_shortening(1.0, std::f64::consts::FRAC_PI_2);
        assert!((quarter - (2.0 - std::f64::consts::FRAC_PI_2)).abs() < 1e-12);
        assert!((fillet_shortening(1.0, -0.3) - fillet_shortening(1.0, 0.3)).abs() < 1e-15);
    }

    #[test]
    fn disk_interval_matches_chord() {
        let a = Point::new(-10.0, 0.0);
        let b = Point::new(10.0, 0.0);
        let (t0, t1) = segment_disk_interval(&a, &b, &Point::new(0.0, 0.0), 5.0).unwrap();
        assert!(((t1 - t0) * 20.0 - 10.0).abs() < 1e-9);
        assert!(segment_disk_interval(&a, &b, &Point::new(0.0, 6.0), 5.0).is_none());
    }

    #[test]
    fn segment_distance_uses_the_closest_point() {
        let a = Point::new(0.0, 0.0);
        let b = Point::new(10.0, 0.0);
        assert!((segment_point_distance(&a, &b, &Point::new(5.0, 3.0)) - 3.0).abs() < 1e-12);
        assert!((segment_point_distance(&a, &b, &Point::new(13.0, 4.0)) - 5.0).abs() < 1e-12);
    }
}
