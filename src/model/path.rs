//! The flown path: the lines and arcs the aircraft really flies along a waypoint route (each
//! corner turned on a circle of the minimum turn radius), and the exact geometry the safety
//! gate, the simulator and the exports need from it: clearance from circles, first entry into
//! a circle, bounds, splitting, and the corners of its lines.

use crate::model::flyability::{Departure, FlyabilityViolation, check_flyable};
use crate::model::geometry::{
    ANGLE_ROUNDING_RAD, Point, direction, fillet_tangent, segment_circle_points,
    segment_point_distance, segment_segment_distance, turn_between, unit, wrap_angle,
};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Lines shorter than this are left out of a path, metres: they are rounding between two
/// arcs whose tangents exactly fill a leg.
const MIN_LINE_M: f64 = 1e-5;

/// Corners turning less than this get no arc, radians.
const MIN_ARC_TURN: f64 = 1e-9;

/// Which way an arc turns, seen from above with x east and y north.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum TurnDirection {
    /// Counter-clockwise.
    Left,
    /// Clockwise.
    Right,
}

impl TurnDirection {
    /// +1 for left (counter-clockwise), −1 for right.
    #[must_use]
    pub fn sign(self) -> f64 {
        match self {
            TurnDirection::Left => 1.0,
            TurnDirection::Right => -1.0,
        }
    }
}

/// One piece of a flown path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum PathElement {
    /// A straight line.
    Line {
        /// Where it starts: `[x, y]` metres, or `[lon, lat]` with `wgs84`.
        #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
        start: Point,
        /// Where it ends, in the same frame.
        #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
        end: Point,
    },
    /// An arc of a circle, turning less than a full turn.
    Arc {
        /// Where it starts.
        #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
        start: Point,
        /// Where it ends.
        #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
        end: Point,
        /// The circle's centre.
        #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
        center: Point,
        /// The circle's radius, metres (at least the vehicle's minimum turn radius).
        radius_m: f64,
        /// Which way it turns.
        direction: TurnDirection,
    },
}

impl PathElement {
    /// Where the element starts.
    #[must_use]
    pub fn start(&self) -> Point {
        match *self {
            PathElement::Line { start, .. } | PathElement::Arc { start, .. } => start,
        }
    }

    /// Where the element ends.
    #[must_use]
    pub fn end(&self) -> Point {
        match *self {
            PathElement::Line { end, .. } | PathElement::Arc { end, .. } => end,
        }
    }

    /// Angle turned by an arc, radians in `[0, 2π)`; 0 for a line.
    #[must_use]
    pub fn sweep(&self) -> f64 {
        let turned = self.turned_to(direction(&self.center_or_start(), &self.end()));
        // An arc turns less than a full turn: a hair below one is rounding of none.
        if turned > TAU - ANGLE_ROUNDING_RAD {
            0.0
        } else {
            turned
        }
    }

    /// How far an arc turns from its start until it points, seen from its centre, in
    /// direction `angle`: radians in `[0, 2π)`; 0 for a line.
    fn turned_to(&self, angle: f64) -> f64 {
        match *self {
            PathElement::Line { .. } => 0.0,
            PathElement::Arc {
                start,
                center,
                direction: way,
                ..
            } => (way.sign() * (angle - direction(&center, &start))).rem_euclid(TAU),
        }
    }

    /// An arc's centre; a line's start.
    fn center_or_start(&self) -> Point {
        match *self {
            PathElement::Line { start, .. } => start,
            PathElement::Arc { center, .. } => center,
        }
    }

    /// Length along the element, metres.
    #[must_use]
    pub fn length(&self) -> f64 {
        match *self {
            PathElement::Line { start, end } => (end - start).norm(),
            PathElement::Arc { radius_m, .. } => radius_m * self.sweep(),
        }
    }

    /// The position and heading (math angle) `s` metres along the element.
    #[must_use]
    pub fn pose_at(&self, s: f64) -> (Point, f64) {
        match *self {
            PathElement::Line { start, end } => {
                let length = (end - start).norm();
                let heading = direction(&start, &end);
                let t = if length > 0.0 {
                    (s / length).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (start + (end - start) * t, heading)
            }
            PathElement::Arc {
                start,
                center,
                radius_m,
                direction: way,
                ..
            } => {
                let turned = (s / radius_m).clamp(0.0, self.sweep());
                let at = direction(&center, &start) + way.sign() * turned;
                (
                    center + unit(at) * radius_m,
                    wrap_angle(at + way.sign() * FRAC_PI_2),
                )
            }
        }
    }

    /// The element's first `s` metres, and the rest (`None` when nothing is left).
    #[must_use]
    pub fn split_at(&self, s: f64) -> (PathElement, Option<PathElement>) {
        let (at, _) = self.pose_at(s);
        if s >= self.length() {
            return (*self, None);
        }
        let (mut head, mut tail) = (*self, *self);
        match (&mut head, &mut tail) {
            (PathElement::Line { end, .. }, PathElement::Line { start, .. })
            | (PathElement::Arc { end, .. }, PathElement::Arc { start, .. }) => {
                *end = at;
                *start = at;
            }
            _ => unreachable!("both halves are copies of one element"),
        }
        (head, Some(tail))
    }

    /// Distance from `c` to the closest point of the element.
    #[must_use]
    pub fn distance_to(&self, c: &Point) -> f64 {
        match *self {
            PathElement::Line { start, end } => segment_point_distance(&start, &end, c),
            PathElement::Arc {
                start,
                end,
                center,
                radius_m,
                ..
            } => {
                let offset = c - center;
                let from_center = offset.norm();
                // The circle's closest point to `c` lies on the ray towards it; when that point
                // is on the arc it is the closest, else one of the ends is.
                if from_center > 0.0 && self.covers_angle(offset.y.atan2(offset.x)) {
                    (from_center - radius_m).abs()
                } else {
                    (c - start).norm().min((c - end).norm())
                }
            }
        }
    }

    /// Distance from the element to the closest point of segment `a`–`b` (0 when they meet).
    #[must_use]
    pub fn distance_to_segment(&self, a: &Point, b: &Point) -> f64 {
        match *self {
            PathElement::Line { start, end } => segment_segment_distance(&start, &end, a, b),
            PathElement::Arc { .. } => self.closest_to_segment(a, b).0,
        }
    }

    /// The distance from the element to segment `a`–`b` (0 when they meet) and how far along
    /// the element its point nearest the segment is.
    #[must_use]
    pub fn closest_to_segment(&self, a: &Point, b: &Point) -> (f64, f64) {
        let mut meetings = Vec::new();
        self.meetings_with_segment(a, b, &mut meetings);
        if let Some(&along) = meetings.first() {
            return (0.0, along);
        }
        // Apart, the closest pair has an end of one of them or, on an arc, the point nearest
        // the segment's line (where its normal is the line's) over the segment.
        let (start, end, length) = (self.start(), self.end(), self.length());
        let mut best = (segment_point_distance(a, b, &start), 0.0);
        let mut offer = |candidate: (f64, f64)| {
            if candidate.0 < best.0 {
                best = candidate;
            }
        };
        offer((segment_point_distance(a, b, &end), length));
        offer((self.distance_to(a), self.closest_along(a)));
        offer((self.distance_to(b), self.closest_along(b)));
        if let PathElement::Arc {
            center, radius_m, ..
        } = *self
        {
            let ab = b - a;
            let span = ab.norm();
            if span > 0.0 {
                let along = ab / span;
                let normal = Vector2::new(-along.y, along.x);
                for n in [normal, -normal] {
                    let q = center + n * radius_m;
                    let t = (q - a).dot(&along);
                    if (0.0..=span).contains(&t) && self.covers_angle(n.y.atan2(n.x)) {
                        offer((along.perp(&(q - a)).abs(), self.closest_along(&q)));
                    }
                }
            }
        }
        best
    }

    /// Pushes onto `out` the distances along the element of the points where it meets
    /// segment `a`–`b` (both ends of an overlap when a line runs along it).
    pub fn meetings_with_segment(&self, a: &Point, b: &Point, out: &mut Vec<f64>) {
        match *self {
            PathElement::Line { start, end } => {
                let (d, e) = (end - start, b - a);
                let length = d.norm();
                let denominator = d.perp(&e);
                if denominator == 0.0 {
                    // Parallel: only a collinear overlap meets.
                    if length > 0.0 && d.perp(&(a - start)) == 0.0 {
                        let along = |p: &Point| ((p - start).dot(&d) / length).clamp(0.0, length);
                        let (s0, s1) = (along(a), along(b));
                        if s0 < s1 || segment_point_distance(a, b, &start) == 0.0 {
                            out.extend([s0, s1]);
                        }
                    }
                    return;
                }
                let t = (a - start).perp(&e) / denominator;
                let u = (a - start).perp(&d) / denominator;
                if (0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u) {
                    out.push(t * length);
                }
            }
            PathElement::Arc {
                center, radius_m, ..
            } => {
                for p in segment_circle_points(a, b, &center, radius_m) {
                    let turned = self.turned_to(direction(&center, &p));
                    if turned <= self.sweep() {
                        out.push(turned * radius_m);
                    }
                }
            }
        }
    }

    /// Whether the arc passes through the direction `angle` seen from its centre.
    pub(crate) fn covers_angle(&self, angle: f64) -> bool {
        match *self {
            PathElement::Line { .. } => false,
            PathElement::Arc { .. } => self.turned_to(angle) <= self.sweep(),
        }
    }

    /// Distance along the element to its point closest to `p`.
    #[must_use]
    pub fn closest_along(&self, p: &Point) -> f64 {
        match *self {
            PathElement::Line { start, end } => {
                let d = end - start;
                let length = d.norm();
                if length == 0.0 {
                    return 0.0;
                }
                ((p - start).dot(&d) / length).clamp(0.0, length)
            }
            PathElement::Arc {
                start,
                end,
                center,
                radius_m,
                ..
            } => {
                let turned = self.turned_to(direction(&center, p));
                if turned <= self.sweep() {
                    turned * radius_m
                } else if (p - start).norm() <= (p - end).norm() {
                    0.0
                } else {
                    self.length()
                }
            }
        }
    }

    /// Distance along the element to the first point inside the open disk of radius `r` around
    /// `c`; 0 when it starts inside, `None` when it never enters.
    #[must_use]
    pub fn first_entry(&self, c: &Point, r: f64) -> Option<f64> {
        if (self.start() - c).norm() < r {
            return Some(0.0);
        }
        match *self {
            PathElement::Line { start, end } => {
                crate::model::geometry::segment_disk_interval(&start, &end, c, r)
                    .map(|(t0, _)| t0 * (end - start).norm())
            }
            PathElement::Arc {
                center, radius_m, ..
            } => {
                // Where the turning circle crosses the disk's boundary (circle-circle
                // intersection), the first crossing along the arc.
                let d = (c - center).norm();
                if d >= radius_m + r || d <= (radius_m - r).abs() || d == 0.0 {
                    return None;
                }
                let towards = direction(&center, c);
                let half = ((radius_m * radius_m + d * d - r * r) / (2.0 * radius_m * d))
                    .clamp(-1.0, 1.0)
                    .acos();
                [towards - half, towards + half]
                    .into_iter()
                    .map(|a| self.turned_to(a))
                    .filter(|turned| *turned <= self.sweep())
                    .map(|turned| turned * radius_m)
                    .reduce(f64::min)
            }
        }
    }

    /// Corners of the box holding the element (for spatial queries).
    #[must_use]
    pub fn bounding_box(&self) -> (Point, Point) {
        let (start, end) = (self.start(), self.end());
        let mut min = Point::new(start.x.min(end.x), start.y.min(end.y));
        let mut max = Point::new(start.x.max(end.x), start.y.max(end.y));
        if let PathElement::Arc {
            center,
            radius_m,
            direction: way,
            ..
        } = *self
        {
            // The circle's extreme points the arc passes through (start angle and sweep read
            // once: this runs for every element of every gated path).
            let (from, sweep) = (direction(&center, &start), self.sweep());
            for angle in [0.0, FRAC_PI_2, PI, -FRAC_PI_2] {
                if (way.sign() * (angle - from)).rem_euclid(TAU) <= sweep {
                    let p = center + unit(angle) * radius_m;
                    min = Point::new(min.x.min(p.x), min.y.min(p.y));
                    max = Point::new(max.x.max(p.x), max.y.max(p.y));
                }
            }
        }
        (min, max)
    }

    /// The element's positions mapped by `f`; an arc's radius stays as it is.
    #[must_use]
    pub fn mapped(&self, f: &impl Fn(Point) -> Point) -> PathElement {
        match *self {
            PathElement::Line { start, end } => PathElement::Line {
                start: f(start),
                end: f(end),
            },
            PathElement::Arc {
                start,
                end,
                center,
                radius_m,
                direction,
            } => PathElement::Arc {
                start: f(start),
                end: f(end),
                center: f(center),
                radius_m,
                direction,
            },
        }
    }
}

/// The flown path of `waypoints` leaving the first one along `start_angle` (free when
/// `None`): at each corner an arc of `radius` tangent to both legs, straight lines between.
///
/// # Errors
/// The route's first flyability violation (see [`check_flyable`]): a corner at the start
/// when a heading is given, fillets that do not fit, reversals, repeated points.
pub fn flown_path(
    waypoints: &[Point],
    start_angle: Option<f64>,
    radius: f64,
) -> Result<Vec<PathElement>, FlyabilityViolation> {
    check_flyable(waypoints, &Departure::at_start(start_angle, PI), radius)?;
    let mut path = Vec::with_capacity(2 * waypoints.len());
    let mut from = waypoints[0];
    for k in 1..waypoints.len() - 1 {
        if let Some(arc) = corner_arc(waypoints, k, radius) {
            push_line(&mut path, from, arc.start());
            from = arc.end();
            path.push(arc);
        }
    }
    let goal = waypoints[waypoints.len() - 1];
    push_line(&mut path, from, goal);
    // An arc that starts on the start, or ends on the goal, does so exactly, not a rounding
    // away (the fillets there fill their legs).
    if let Some(PathElement::Arc { end, .. }) = path.last_mut() {
        *end = goal;
    }
    if let Some(PathElement::Arc { start, .. }) = path.first_mut() {
        *start = waypoints[0];
    }
    Ok(path)
}

/// The arc flown at interior waypoint `k` of `waypoints` (the fillet of `radius` tangent to
/// both legs); `None` at the ends and where the route runs straight on.
#[must_use]
pub fn corner_arc(waypoints: &[Point], k: usize, radius: f64) -> Option<PathElement> {
    if k == 0 || k + 1 >= waypoints.len() {
        return None;
    }
    let (a, v, b) = (waypoints[k - 1], waypoints[k], waypoints[k + 1]);
    let (incoming, outgoing) = (direction(&a, &v), direction(&v, &b));
    let turn = turn_between(incoming, outgoing);
    if turn < MIN_ARC_TURN {
        return None;
    }
    let tangent = fillet_tangent(radius, turn);
    let start = v - unit(incoming) * tangent;
    let way = if wrap_angle(outgoing - incoming) > 0.0 {
        TurnDirection::Left
    } else {
        TurnDirection::Right
    };
    Some(PathElement::Arc {
        start,
        end: v + unit(outgoing) * tangent,
        center: start + unit(incoming + way.sign() * FRAC_PI_2) * radius,
        radius_m: radius,
        direction: way,
    })
}

fn push_line(path: &mut Vec<PathElement>, start: Point, end: Point) {
    if (end - start).norm() > MIN_LINE_M {
        path.push(PathElement::Line { start, end });
    }
}

/// Total length of a path, metres.
#[must_use]
pub fn path_length(path: &[PathElement]) -> f64 {
    path.iter().map(PathElement::length).sum()
}

/// The corners of a path's lines: its start, where the tangents at the ends of each arc meet
/// (arcs of more than a quarter turn get several corners), and its end. Flown with the fillet
/// model at the arcs' radius, these waypoints give the path back.
#[must_use]
pub fn corners(path: &[PathElement]) -> Vec<Point> {
    let mut points: Vec<Point> = Vec::with_capacity(path.len() + 1);
    let Some(first) = path.first() else {
        return points;
    };
    points.push(first.start());
    for element in path {
        if let PathElement::Arc {
            start,
            center,
            radius_m,
            direction: way,
            ..
        } = *element
        {
            let sweep = element.sweep();
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let pieces = (sweep / FRAC_PI_2).ceil().max(1.0) as usize;
            #[allow(clippy::cast_precision_loss)]
            let piece = sweep / pieces as f64;
            let from = direction(&center, &start);
            for i in 0..pieces {
                #[allow(clippy::cast_precision_loss)]
                let middle = from + way.sign() * piece * (i as f64 + 0.5);
                points.push(center + unit(middle) * (radius_m / (piece / 2.0).cos()));
            }
        }
    }
    if let Some(last) = path.last() {
        points.push(last.end());
    }
    points.dedup_by(|a, b| (*a - *b).norm() <= MIN_LINE_M);
    points
}

/// The part of `path` from its point closest to `p` on.
#[must_use]
pub fn rest_from(path: &[PathElement], p: &Point) -> Vec<PathElement> {
    let Some((k, element)) = path
        .iter()
        .enumerate()
        .min_by(|(_, a), (_, b)| a.distance_to(p).total_cmp(&b.distance_to(p)))
    else {
        return Vec::new();
    };
    let (_, tail) = element.split_at(element.closest_along(p));
    tail.into_iter()
        .chain(path[k + 1..].iter().copied())
        .collect()
}

/// Points along `path` no more than `max_turn` radians of arc apart (lines by their ends),
/// for consumers that draw or fly polylines.
#[must_use]
pub fn densified(path: &[PathElement], max_turn: f64) -> Vec<Point> {
    let mut points = Vec::new();
    if let Some(first) = path.first() {
        points.push(first.start());
    }
    for element in path {
        if let PathElement::Arc { radius_m, .. } = *element {
            let sweep = element.sweep();
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let pieces = (sweep / max_turn).ceil().max(1.0) as usize;
            for i in 1..pieces {
                #[allow(clippy::cast_precision_loss)]
                let s = radius_m * sweep * i as f64 / pieces as f64;
                points.push(element.pose_at(s).0);
            }
        }
        points.push(element.end());
    }
    points
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A quarter circle round the origin from (100, 0) to (0, 100), anticlockwise.
    pub(crate) fn quarter_arc() -> PathElement {
        PathElement::Arc {
            start: Point::new(100.0, 0.0),
            end: Point::new(0.0, 100.0),
            center: Point::origin(),
            radius_m: 100.0,
            direction: TurnDirection::Left,
        }
    }

    fn pts(v: &[(f64, f64)]) -> Vec<Point> {
        v.iter().map(|&(x, y)| Point::new(x, y)).collect()
    }

    /// The arc round `center` from angle `from` sweeping `sweep` radians (anticlockwise when
    /// `left`), or the chord between its ends: the property tests' elements.
    pub(crate) fn on_circle(
        center: Point,
        radius: f64,
        (from, sweep, left): (f64, f64, bool),
        as_line: bool,
    ) -> PathElement {
        let sense = if left { 1.0 } else { -1.0 };
        let at = |angle: f64| center + unit(angle) * radius;
        if as_line {
            PathElement::Line {
                start: at(from),
                end: at(from + sense * sweep),
            }
        } else {
            PathElement::Arc {
                start: at(from),
                end: at(from + sense * sweep),
                center,
                radius_m: radius,
                direction: if left {
                    TurnDirection::Left
                } else {
                    TurnDirection::Right
                },
            }
        }
    }

    proptest::proptest! {
        /// An element's exact distance to a segment agrees with both sampled densely (a
        /// sampled minimum is never below it, and above it by at most the sampling gap), and
        /// it is 0 exactly when meeting points are reported.
        #[test]
        fn distance_to_a_segment_is_the_sampled_minimum(
            (cx, cy, radius) in (-50.0..50.0f64, -50.0..50.0f64, 5.0..60.0f64),
            (from, sweep, left) in (-3.2..3.2f64, 0.05..6.2f64, proptest::bool::ANY),
            (ax, ay, bx, by) in (-100.0..100.0f64, -100.0..100.0f64, -100.0..100.0f64, -100.0..100.0f64),
            as_line in proptest::bool::ANY,
        ) {
            let element = on_circle(Point::new(cx, cy), radius, (from, sweep, left), as_line);
            let (a, b) = (Point::new(ax, ay), Point::new(bx, by));
            let exact = element.distance_to_segment(&a, &b);
            let samples = 2000;
            let mut sampled = f64::INFINITY;
            for i in 0..=samples {
                let s = element.length() * f64::from(i) / f64::from(samples);
                let p = element.pose_at(s).0;
                sampled = sampled.min(segment_point_distance(&a, &b, &p));
            }
            let gap = element.length() / f64::from(samples);
            proptest::prop_assert!(exact <= sampled + 1e-9, "{exact} > sampled {sampled}");
            proptest::prop_assert!(sampled <= exact + gap, "{sampled} vs {exact} (gap {gap})");
            let mut meetings = Vec::new();
            element.meetings_with_segment(&a, &b, &mut meetings);
            proptest::prop_assert_eq!(meetings.is_empty(), exact > 0.0, "{:?} at {}", meetings, exact);
            for s in meetings {
                let p = element.pose_at(s).0;
                proptest::prop_assert!(segment_point_distance(&a, &b, &p) < 1e-6, "{s}");
            }
        }
    }

    #[test]
    fn a_corner_becomes_a_tangent_arc() {
        let path = flown_path(
            &pts(&[(0.0, 0.0), (1000.0, 0.0), (1000.0, 1000.0)]),
            None,
            500.0,
        )
        .unwrap();
        assert_eq!(path.len(), 3);
        let PathElement::Arc {
            start,
            end,
            center,
            direction,
            ..
        } = path[1]
        else {
            panic!("{path:?}")
        };
        assert!((start - Point::new(500.0, 0.0)).norm() < 1e-9);
        assert!((end - Point::new(1000.0, 500.0)).norm() < 1e-9);
        assert!((center - Point::new(500.0, 500.0)).norm() < 1e-9);
        assert_eq!(direction, TurnDirection::Left);
        assert!((path[1].sweep() - FRAC_PI_2).abs() < 1e-12);
        let expected = 500.0 + 500.0 + 250.0 * PI;
        assert!((path_length(&path) - expected).abs() < 1e-9);
        // The arc's closest point to the corner is its middle, R(√2 − 1) from it.
        let d = path[1].distance_to(&Point::new(1000.0, 0.0));
        assert!((d - 500.0 * (2f64.sqrt() - 1.0)).abs() < 1e-9);
    }

    #[test]
    fn corners_give_the_path_back() {
        let wps = pts(&[(0.0, 0.0), (3000.0, 0.0), (3000.0, 4000.0), (0.0, 6000.0)]);
        let path = flown_path(&wps, Some(0.0), 1000.0).unwrap();
        let again = flown_path(&corners(&path), Some(0.0), 1000.0).unwrap();
        assert!((path_length(&path) - path_length(&again)).abs() < 1e-6);
        // Split in the middle of the first arc: the head's corners still rebuild it.
        let (head, _) = path[1].split_at(path[1].length() / 2.0);
        let piece = [path[0], head];
        let rebuilt = flown_path(&corners(&piece), Some(0.0), 1000.0).unwrap();
        assert!((path_length(&rebuilt) - path_length(&piece)).abs() < 1e-6);
    }

    #[test]
    fn entry_into_a_disk_is_found_on_lines_and_arcs() {
        let line = PathElement::Line {
            start: Point::new(0.0, 0.0),
            end: Point::new(100.0, 0.0),
        };
        let s = line.first_entry(&Point::new(50.0, 0.0), 10.0).unwrap();
        assert!((s - 40.0).abs() < 1e-9);
        let arc = quarter_arc();
        let probe = Point::new(0.0, 100.0);
        let s = arc
            .first_entry(&probe, 100.0 * 2f64.sqrt() * (PI / 8.0).sin() * 2.0 * 0.5)
            .unwrap();
        assert!(s > 0.0 && s < arc.length());
        let (at, _) = arc.pose_at(s);
        assert!(((at - probe).norm() - 100.0 * 2f64.sqrt() * (PI / 8.0).sin()).abs() < 1e-6);
        assert!(arc.first_entry(&Point::new(0.0, -100.0), 50.0).is_none());
    }

    #[test]
    fn a_start_heading_must_be_the_first_legs() {
        let wps = pts(&[(0.0, 0.0), (1000.0, 1000.0)]);
        assert!(flown_path(&wps, Some(0.0), 10.0).is_err());
        assert!(flown_path(&wps, Some(PI / 4.0), 10.0).is_ok());
    }
}
