//! Route post-processing: line-of-sight shortcuts over a searched path, a repair that restores
//! flyability where a shortcut broke it, and a tightening pass that pulls and cuts corners
//! while the route stays lethal-free and flyable and its cost (length plus exposure) falls.

use crate::model::flyability::{Departure, FlyabilityViolation, check_flyable, check_leg};
use crate::model::geometry::{
    LENGTH_ROUNDING_M, Point, closest_on_segment, segment_point_distance,
};
use crate::model::path::corner_arc;
use crate::model::world::World;
use crate::search::problem::Problem;
use std::cell::Cell;
use std::time::Instant;

/// Stops tightening once a full pass lowers the cost by less than this, metres.
const TIGHTEN_TOLERANCE_M: f64 = 0.1;
/// At most this many tightening passes.
const TIGHTEN_PASSES: usize = 60;
/// Corners turning less than this are not cut, radians (one degree).
const MIN_CUT_TURN: f64 = 0.0175;
/// Depths tried for a corner cut, as fractions of the shorter adjacent leg.
const CUT_FRACTIONS: [f64; 4] = [0.25, 0.1, 0.04, 0.016];
/// Corner cutting stops at this many waypoints.
const MAX_WAYPOINTS: usize = 512;
/// Bisection steps when looking for how far a corner can move.
const BISECTION_STEPS: usize = 8;
/// Most space-time checks of the whole path tightening makes: a route among moving threats,
/// zones or aircraft is kept as tight as it got by then. Measured on 20 routes of 340–430 km
/// among 1000 aircraft (`scripts/fleet_scale.py`): 16 checks instead of 64 left them 0.04%
/// longer (146 m each on average) and took a fifth off the request's p50, two fifths off p95;
/// on 80 such routes among them (with the aircraft filed once), 6 instead of 16 took the
/// planning time's p50 from 23.5 to 19 ms and its p95 from 70–92 to 67 ms, and left them 55 m
/// (0.016%) longer on average.
const MAX_MOVING_CHECKS: usize = 6;

/// Post-processing of one route: the world, the cost of exposure and the flyability limits.
pub struct Smoother<'w> {
    /// The world the route must stay lethal-free in.
    pub world: &'w World,
    /// Extra cost per metre of exposure: no change may raise `length + weight · exposure`.
    pub exposure_weight: f64,
    /// How the route leaves its start.
    pub departure: Departure,
    /// Minimum turn radius, metres.
    pub min_turn_radius: f64,
    /// Mission time at the route's start, seconds: moving threats are met as they are when
    /// the flown path passes.
    pub start_time: f64,
    /// The request's deadline: tightening, which only shortens a route already clear and
    /// flyable, stops there with the route as far as it got (each check of a change flies
    /// the whole path in space-time, so among thousands of moving zones it is the costliest
    /// part of a plan).
    pub deadline: Option<Instant>,
    /// How far the shortcuts' times may be from the flown path's, seconds: a shortcut is
    /// clear of what moves this much earlier or later ([`Problem::time_slack_s`]).
    pub time_slack: f64,
    /// Space-time checks of the whole path tightening has made.
    moving_checks: Cell<usize>,
}

impl<'w> Smoother<'w> {
    /// The smoother of a route planned for `problem` in `world`.
    #[must_use]
    pub fn new(world: &'w World, problem: &Problem) -> Self {
        Smoother {
            world,
            exposure_weight: problem.exposure_weight,
            departure: problem.departure,
            min_turn_radius: world.vehicle.min_turn_radius_m,
            start_time: problem.start_time_s,
            deadline: problem.limits.deadline,
            time_slack: problem.time_slack_s,
            moving_checks: Cell::new(0),
        }
    }
}

impl Smoother<'_> {
    /// Whether tightening must stop: the request's deadline has passed, or it has made
    /// [`MAX_MOVING_CHECKS`] space-time checks (each flies the whole path, so among thousands
    /// of other aircraft's zones they would take the request's whole time for metres).
    fn out_of_time(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
            || self.moving_checks.get() >= MAX_MOVING_CHECKS
    }

    /// Cost of a lethal-free leg, `None` for a lethal one.
    fn leg_cost(&self, a: &Point, b: &Point) -> Option<f64> {
        self.world.leg_cost(a, b, 0.0, self.exposure_weight)
    }

    /// Cost of the legs from waypoint `first` to waypoint `last`, `None` if one is lethal.
    fn span_cost(&self, points: &[Point], first: usize, last: usize) -> Option<f64> {
        (first..last).try_fold(0.0, |total, k| {
            self.leg_cost(&points[k], &points[k + 1]).map(|c| total + c)
        })
    }

    /// Cost (length plus weighted exposure) of a whole route, `None` if a leg is lethal.
    #[must_use]
    pub fn route_cost(&self, points: &[Point]) -> Option<f64> {
        self.span_cost(points, 0, points.len().saturating_sub(1))
    }

    /// Whether the legs around waypoint `i` (those whose corner turns depend on it) are
    /// flyable and the arcs flown at its corner and its neighbours' keep clear.
    fn flyable_around(&self, points: &[Point], i: usize) -> bool {
        let first = i.saturating_sub(2);
        let last = (i + 2).min(points.len() - 1);
        (first..last)
            .all(|leg| check_leg(points, &self.departure, self.min_turn_radius, leg).is_ok())
            && (i.saturating_sub(1)..=i + 1).all(|k| self.arc_is_clear(points, k))
            && self.moving_meeting(points).is_none()
    }

    /// Where the route's flown path meets a moving threat or zone, if it does: a change
    /// anywhere moves the times of everything after it, so the whole path is checked.
    fn moving_meeting(&self, points: &[Point]) -> Option<Point> {
        if self.world.has_time() {
            self.moving_checks.set(self.moving_checks.get() + 1);
        }
        self.world
            .waypoints_meet_moving(points, self.departure.angle, self.start_time)
            .map(|meeting| meeting.position)
    }

    /// Whether the arc flown at corner `k` keeps clear of the lethal circles.
    fn arc_is_clear(&self, points: &[Point], k: usize) -> bool {
        corner_arc(points, k, self.min_turn_radius)
            .is_none_or(|arc| self.world.element_is_clear(&arc))
    }

    /// The first leg of `points` that cannot be flown or whose corner's arc is not clear.
    fn first_bad_leg(&self, points: &[Point]) -> Option<usize> {
        match check_flyable(points, &self.departure, self.min_turn_radius) {
            Err(
                FlyabilityViolation::FilletsDoNotFit { leg, .. }
                | FlyabilityViolation::Degenerate { leg },
            ) => Some(leg),
            Err(FlyabilityViolation::Reversal { waypoint }) => Some(waypoint.saturating_sub(1)),
            Err(
                FlyabilityViolation::StartTurnTooSharp { .. }
                | FlyabilityViolation::LeavesOffHeading { .. },
            ) => Some(0),
            Ok(()) => (1..points.len().saturating_sub(1))
                .find(|&k| !self.arc_is_clear(points, k))
                .map(|k| k - 1)
                .or_else(|| {
                    // The leg nearest where a moving threat is met.
                    let at = self.moving_meeting(points)?;
                    (0..points.len() - 1).min_by(|&j, &k| {
                        let d = |l: usize| segment_point_distance(&points[l], &points[l + 1], &at);
                        d(j).total_cmp(&d(k))
                    })
                }),
        }
    }

    /// Greedy line-of-sight shortcut: from each kept waypoint, jump to a far later one in
    /// clear sight (also of what moves, as it is when the kept route gets there) whose direct
    /// leg costs no more than the path it replaces: galloping out while the jumps stay so, then
    /// bisecting back to the last that does (a check costs the leg's length, so stepping out
    /// one waypoint at a time costs the square of a long straight path's). Returns the mask
    /// of kept waypoints.
    #[must_use]
    pub fn shortcut_mask(&self, path: &[Point]) -> Vec<bool> {
        let n = path.len();
        let mut keep = vec![false; n];
        if n == 0 {
            return keep;
        }
        // Cost of the path up to each waypoint; a leg that is lethal cannot be in a searched
        // path, so treat it as free rather than fail.
        let mut along = Vec::with_capacity(n);
        along.push(0.0);
        for w in path.windows(2) {
            let before = along.last().copied().unwrap_or(0.0);
            along.push(before + self.leg_cost(&w[0], &w[1]).unwrap_or(0.0));
        }
        keep[0] = true;
        keep[n - 1] = true;
        let speed = self.world.vehicle.speed_mps;
        // The kept route's length to the waypoint the shortcuts leave from: the time it is
        // flown there (within the slack: arcs cut the corners).
        let mut flown = 0.0;
        let mut i = 0;
        while i + 1 < n {
            let in_sight = |j: usize| {
                self.world
                    .timed_leg_cost(
                        &path[i],
                        &path[j],
                        self.start_time + flown / speed,
                        0.0,
                        self.exposure_weight,
                        self.time_slack,
                    )
                    .is_some_and(|c| c <= along[j] - along[i] + LENGTH_ROUNDING_M)
            };
            let (mut j, mut stride) = (i + 1, 1);
            let mut beyond = n;
            while j + 1 < n {
                let next = (j + stride).min(n - 1);
                if !in_sight(next) {
                    beyond = next;
                    break;
                }
                j = next;
                stride *= 2;
            }
            while beyond - j > 1 && beyond < n {
                let middle = j + (beyond - j) / 2;
                if in_sight(middle) {
                    j = middle;
                } else {
                    beyond = middle;
                }
            }
            keep[j] = true;
            flown += (path[j] - path[i]).norm();
            i = j;
        }
        keep
    }

    /// Shortcuts a flyable `path` while keeping it flyable and its arcs clear: where a
    /// shortcut leaves a leg whose fillets do not fit or whose corner's arc is not clear, the
    /// original waypoints around that leg are restored. Converges, at worst, back to `path`.
    #[must_use]
    pub fn shortcut_flyable(&self, path: &[Point]) -> Vec<Point> {
        let mut keep = self.shortcut_mask(path);
        loop {
            let (points, origin) = kept(path, &keep);
            let Some(at) = self.first_bad_leg(&points) else {
                return points;
            };
            // Restore the original waypoints between the kept neighbours of the bad leg,
            // widening the window until something new is restored.
            let mut reach = 1;
            loop {
                let lo = origin[at.saturating_sub(reach)];
                let hi = origin[(at + 1 + reach).min(origin.len() - 1)];
                if keep[lo..=hi].iter().any(|k| !k) {
                    keep[lo..=hi].iter_mut().for_each(|k| *k = true);
                    break;
                }
                if lo == 0 && hi == path.len() - 1 {
                    return path.to_vec();
                }
                reach += 1;
            }
        }
    }

    /// Pulls corners towards the chord between their neighbours, drops those that end up on
    /// it, and cuts corners to follow arcs closely, while every leg stays lethal-free and
    /// flyable and the cost never rises. The input must be lethal-free and flyable; so is the
    /// output, also when the deadline stops it early.
    #[must_use]
    pub fn tighten(&self, mut points: Vec<Point>) -> Vec<Point> {
        for _ in 0..TIGHTEN_PASSES {
            let before = self.span_cost(&points, 0, points.len() - 1).unwrap_or(0.0);
            let mut i = 1;
            while i + 1 < points.len() {
                if self.out_of_time() {
                    return points;
                }
                if self.try_drop(&mut points, i) {
                    continue;
                }
                self.pull(&mut points, i);
                i += 1;
            }
            self.cut_corners(&mut points);
            let after = self.span_cost(&points, 0, points.len() - 1).unwrap_or(0.0);
            if before - after < TIGHTEN_TOLERANCE_M {
                break;
            }
        }
        points
    }

    /// Removes corner `i` when the chord of its neighbours is clear, flyable and no dearer.
    fn try_drop(&self, points: &mut Vec<Point>, i: usize) -> bool {
        let Some(chord) = self.leg_cost(&points[i - 1], &points[i + 1]) else {
            return false;
        };
        let Some(legs) = self.span_cost(points, i - 1, i + 1) else {
            return false;
        };
        if chord > legs {
            return false;
        }
        let v = points.remove(i);
        if self.flyable_around(points, i.min(points.len() - 1)) {
            return true;
        }
        points.insert(i, v);
        false
    }

    /// Moves corner `i` as far towards its neighbours' chord as stays clear and flyable,
    /// backing off while that would raise the cost.
    fn pull(&self, points: &mut [Point], i: usize) {
        let (a, v, b) = (points[i - 1], points[i], points[i + 1]);
        let Some(old_cost) = self.span_cost(points, i - 1, i + 1) else {
            return;
        };
        let target = closest_on_segment(&a, &b, &v);
        let feasible = |points: &mut [Point], fraction: f64| {
            points[i] = v + (target - v) * fraction;
            self.world.segment_is_clear(&a, &points[i], 0.0)
                && self.world.segment_is_clear(&points[i], &b, 0.0)
                && self.flyable_around(points, i)
        };
        let (mut lo, mut hi) = (0.0, 1.0);
        if feasible(points, 1.0) {
            lo = 1.0;
        } else {
            for _ in 0..BISECTION_STEPS {
                let mid = 0.5 * (lo + hi);
                if feasible(points, mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
        }
        let mut reach = lo;
        for _ in 0..BISECTION_STEPS {
            points[i] = v + (target - v) * reach;
            if self
                .span_cost(points, i - 1, i + 1)
                .is_some_and(|c| c <= old_cost)
            {
                return;
            }
            reach *= 0.5;
        }
        points[i] = v;
    }

    /// Replaces each corner `v` by two points back along each leg, as deep as the cut is
    /// clear, flyable and no dearer. Pulled tight afterwards, the corners of a detour then
    /// multiply and close in on the circle's arc, as the exact shortest path does.
    fn cut_corners(&self, points: &mut Vec<Point>) {
        let mut i = 1;
        while i + 1 < points.len() && points.len() < MAX_WAYPOINTS && !self.out_of_time() {
            let (a, v, b) = (points[i - 1], points[i], points[i + 1]);
            let (to_a, to_b) = (a - v, b - v);
            let turn = std::f64::consts::PI - to_a.angle(&to_b);
            let Some(old_cost) = self.span_cost(points, i - 1, i + 1) else {
                i += 1;
                continue;
            };
            if turn < MIN_CUT_TURN {
                i += 1;
                continue;
            }
            // The deepest cut that stays clear: a corner next to a grazed circle allows only
            // a shallow one.
            let shorter = to_a.norm().min(to_b.norm());
            let mut cut = false;
            for fraction in CUT_FRACTIONS {
                let depth = fraction * shorter;
                points[i] = v + to_a.normalize() * depth;
                points.insert(i + 1, v + to_b.normalize() * depth);
                if self
                    .span_cost(points, i - 1, i + 2)
                    .is_some_and(|c| c < old_cost)
                    && self.flyable_around(points, i)
                    && self.flyable_around(points, i + 1)
                {
                    cut = true;
                    break;
                }
                points.remove(i + 1);
                points[i] = v;
            }
            i += if cut { 2 } else { 1 };
        }
    }
}

fn kept(path: &[Point], keep: &[bool]) -> (Vec<Point>, Vec<usize>) {
    path.iter()
        .zip(keep)
        .enumerate()
        .filter(|(_, (_, k))| **k)
        .map(|(i, (p, _))| (*p, i))
        .unzip()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::polyline_length;
    use crate::model::route::{Route, measure};
    use crate::model::world::tests::paper_vehicle;
    use crate::model::world::{Bounds, Motion, Threat};

    fn world_with_one_threat() -> World {
        let bounds = Bounds {
            min: Point::new(0.0, 0.0),
            max: Point::new(40_000.0, 40_000.0),
        };
        let threat = Threat {
            id: "t".into(),
            center: Point::new(20_000.0, 20_000.0),
            r_min_m: 4000.0,
            r_max_m: 7000.0,
            motion: Motion::default(),
        };
        World::new(bounds, paper_vehicle(), vec![threat]).unwrap()
    }

    /// The smoother of a 2 km turn radius, free departure and no deadline in `world`.
    fn smoother_of(world: &World) -> Smoother<'_> {
        Smoother {
            world,
            exposure_weight: 0.0,
            departure: Departure::free(),
            min_turn_radius: 2000.0,
            start_time: 0.0,
            deadline: None,
            time_slack: 0.0,
            moving_checks: Cell::new(0),
        }
    }

    #[test]
    fn shortcuts_jump_as_far_as_stays_clear_of_the_threat() {
        let world = world_with_one_threat();
        // The wide box round the threat, a waypoint every 500 m.
        let corners = [
            Point::new(2000.0, 20_000.0),
            Point::new(8000.0, 34_000.0),
            Point::new(32_000.0, 34_000.0),
            Point::new(38_000.0, 20_000.0),
        ];
        let mut path = vec![corners[0]];
        for pair in corners.windows(2) {
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let n = ((pair[1] - pair[0]).norm() / 500.0).ceil() as usize;
            #[allow(clippy::cast_precision_loss)]
            path.extend((1..=n).map(|k| pair[0] + (pair[1] - pair[0]) * (k as f64 / n as f64)));
        }
        let smoother = smoother_of(&world);
        let keep = smoother.shortcut_mask(&path);
        let (kept, _) = kept(&path, &keep);
        let (center, lethal) = (world.circles[0].center, world.circles[0].lethal_radius);
        for leg in kept.windows(2) {
            let nearest = segment_point_distance(&leg[0], &leg[1], &center);
            assert!(
                nearest >= lethal,
                "{leg:?} passes {nearest:.1} m from the centre"
            );
        }
        assert_eq!((kept.first(), kept.last()), (path.first(), path.last()));
        assert!(kept.len() <= 6, "{} of {} kept", kept.len(), path.len());
        // A straight clear path keeps its two ends.
        let straight: Vec<Point> = (0..80)
            .map(|k| Point::new(1000.0 + 400.0 * f64::from(k), 2000.0))
            .collect();
        let keep = smoother.shortcut_mask(&straight);
        assert_eq!(keep.iter().filter(|&&k| k).count(), 2);
    }

    #[test]
    fn tightening_shortens_a_detour_and_keeps_it_clear_and_flyable() {
        let world = world_with_one_threat();
        // A wide box around the threat: start, up far, across, down to the goal.
        let route: Vec<Point> = [
            (2000.0, 20_000.0),
            (8000.0, 34_000.0),
            (32_000.0, 34_000.0),
            (38_000.0, 20_000.0),
        ]
        .iter()
        .map(|&(x, y)| Point::new(x, y))
        .collect();
        assert!(check_flyable(&route, &Departure::free(), 2000.0).is_ok());
        let smoother = smoother_of(&world);
        let tight = smoother.tighten(route.clone());
        assert!(polyline_length(&tight) < polyline_length(&route) - 1000.0);
        // Past the request's deadline the route is handed back as it came: still flyable.
        let late = Smoother {
            deadline: Some(Instant::now()),
            ..smoother
        };
        assert_eq!(late.tighten(route.clone()), route);
        let gated = Route::gated(&world, tight.clone(), None, route.last().unwrap(), 0.0).unwrap();
        let measures = measure(&world, &gated, None);
        assert!(measures.min_clearance_m.unwrap() >= 0.0);
        assert!(check_flyable(&tight, &Departure::free(), 2000.0).is_ok());
        assert_eq!(tight.first(), route.first());
        assert_eq!(tight.last(), route.last());
    }
}
