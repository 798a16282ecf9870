//! Route post-processing: line-of-sight shortcuts over a searched path, a repair that restores
//! flyability where a shortcut broke it, and a tightening pass that pulls each corner towards
//! the line between its neighbours while the route stays lethal-free and flyable.

use crate::geometry::{Point, polyline_length};
use crate::route::{FlyabilityViolation, check_flyable, check_leg};
use crate::world::World;

/// Stops tightening once a full pass shortens the route by less than this, metres.
const TIGHTEN_TOLERANCE_M: f64 = 0.01;
/// At most this many tightening passes.
const TIGHTEN_PASSES: usize = 60;
/// Bisection steps when looking for how far a corner can move.
const BISECTION_STEPS: usize = 10;

/// Greedy line-of-sight shortcut: from each kept waypoint, jump to the farthest later one
/// still in clear sight. Returns the mask of kept waypoints.
#[must_use]
pub fn shortcut_mask(world: &World, path: &[Point]) -> Vec<bool> {
    let n = path.len();
    let mut keep = vec![false; n];
    if n == 0 {
        return keep;
    }
    keep[0] = true;
    keep[n - 1] = true;
    let mut i = 0;
    while i + 1 < n {
        let mut j = i + 1;
        while j + 1 < n && world.segment_is_clear(&path[i], &path[j + 1], 0.0) {
            j += 1;
        }
        keep[j] = true;
        i = j;
    }
    keep
}

fn kept(path: &[Point], keep: &[bool]) -> (Vec<Point>, Vec<usize>) {
    path.iter()
        .zip(keep)
        .enumerate()
        .filter(|(_, (_, k))| **k)
        .map(|(i, (p, _))| (*p, i))
        .unzip()
}

/// Shortcuts a flyable `path` while keeping it flyable: where a shortcut leaves a leg whose
/// fillets do not fit, the original waypoints around that leg are restored. Converges, at
/// worst, back to `path` itself.
#[must_use]
pub fn shortcut_flyable(
    world: &World,
    path: &[Point],
    start_angle: Option<f64>,
    min_turn_radius: f64,
) -> Vec<Point> {
    let mut keep = shortcut_mask(world, path);
    loop {
        let (points, origin) = kept(path, &keep);
        let violation = match check_flyable(&points, start_angle, min_turn_radius) {
            Ok(()) => return points,
            Err(v) => v,
        };
        let at = match violation {
            FlyabilityViolation::FilletsDoNotFit { leg, .. }
            | FlyabilityViolation::Degenerate { leg } => leg,
            FlyabilityViolation::Reversal { waypoint } => waypoint.saturating_sub(1),
        };
        // Restore the original waypoints between the kept neighbours of the bad leg, widening
        // the window until something new is restored.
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

/// Whether the legs around waypoint `i` (those whose corner turns depend on it) are flyable.
fn flyable_around(points: &[Point], start_angle: Option<f64>, r: f64, i: usize) -> bool {
    let first = i.saturating_sub(2);
    let last = (i + 2).min(points.len() - 1);
    (first..last).all(|leg| check_leg(points, start_angle, r, leg).is_ok())
}

/// Pulls corners towards the chord between their neighbours, and drops those that end up on
/// it, while every leg stays lethal-free and flyable. The input must be lethal-free and
/// flyable; so is the output, and it is never longer.
#[must_use]
pub fn tighten(
    world: &World,
    mut points: Vec<Point>,
    start_angle: Option<f64>,
    min_turn_radius: f64,
) -> Vec<Point> {
    let r = min_turn_radius;
    for _ in 0..TIGHTEN_PASSES {
        let before = polyline_length(&points);
        let mut i = 1;
        while i + 1 < points.len() {
            let (a, b) = (points[i - 1], points[i + 1]);
            // The corner can be dropped outright when the chord is clear and stays flyable.
            if world.segment_is_clear(&a, &b, 0.0) {
                let mut without = points.clone();
                without.remove(i);
                if flyable_around(&without, start_angle, r, i.min(without.len() - 1)) {
                    points = without;
                    continue;
                }
            }
            let v = points[i];
            let target = closest_on_segment(&a, &b, &v);
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..BISECTION_STEPS {
                let mid = 0.5 * (lo + hi);
                let candidate = v + (target - v) * mid;
                points[i] = candidate;
                let ok = world.segment_is_clear(&a, &candidate, 0.0)
                    && world.segment_is_clear(&candidate, &b, 0.0)
                    && flyable_around(&points, start_angle, r, i);
                if ok { lo = mid } else { hi = mid }
            }
            points[i] = v + (target - v) * lo;
            i += 1;
        }
        if before - polyline_length(&points) < TIGHTEN_TOLERANCE_M {
            break;
        }
    }
    points
}

fn closest_on_segment(a: &Point, b: &Point, p: &Point) -> Point {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if len2 == 0.0 {
        return *a;
    }
    let t = ((p - a).dot(&ab) / len2).clamp(0.0, 1.0);
    a + ab * t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::route::{Route, measure};
    use crate::world::tests::paper_vehicle;
    use crate::world::{Bounds, Threat};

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
        };
        World::new(bounds, paper_vehicle(), vec![threat]).unwrap()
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
        assert!(check_flyable(&route, None, 2000.0).is_ok());
        let tight = tighten(&world, route.clone(), None, 2000.0);
        assert!(polyline_length(&tight) < polyline_length(&route) - 1000.0);
        let metrics = measure(
            &world,
            &Route {
                waypoints: tight.clone(),
            },
            None,
            0,
            0.0,
        );
        assert!(metrics.min_clearance_m.unwrap() >= 0.0);
        assert!(check_flyable(&tight, None, 2000.0).is_ok());
        assert_eq!(tight.first(), route.first());
        assert_eq!(tight.last(), route.last());
    }
}
