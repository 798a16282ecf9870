//! The guide: the tangent graph of the keep-out circles on the way (and of circles round the
//! polygon corners in the way: the operating area's and the no-fly zones'), each grown as
//! much as the corners flown round it at the minimum turn radius need, and its shortest way
//! from the start to the goal, flown as straight legs and arcs (drawn as circumscribed
//! polygons whose fillets are the arcs). It is the improved A*'s analytic expansion at the root: when its
//! flown path is flyable and clear, the search ends after one expansion at any step length.

use crate::model::flyability::{Departure, arc_corners, check_flyable};
use crate::model::geometry::{
    ANGLE_ROUNDING_RAD, LENGTH_ROUNDING_M, Point, direction, segment_point_distance, turn_between,
    turn_onto, unit, wrap_angle,
};
use crate::model::path::PathElement;
use crate::model::path::flown_path;
use crate::model::world::{Checked, Clearance, World};
use crate::search::tangent::{Circle, Graph, Keep, build_within};
use rustc_hash::FxHashMap;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Most threats a guide goes round: its graph's construction is cubic in them.
pub const MAX_GUIDE_THREATS: usize = 48;

/// Rounds of adding (or growing) the threats a guide's route entered before it is given up.
const GUIDE_ROUNDS: usize = 16;

/// Largest turn of one corner of an arc's polygon, radians (5°).
const ARC_PIECE: f64 = 0.087;

/// Largest turn of one corner round a circle tighter than R_min, radians (171°): one fillet
/// at R_min flies such a turn in the least room (two corners would need their circle grown
/// to R_min for their fillets to fit between them).
const TIGHT_CORNER: f64 = 0.95 * PI;

/// A waypoint turning less than this is dropped, radians (as the flown path ignores it).
const STRAIGHT_ON: f64 = 1e-9;

/// A waypoint nearer than this to the line joining its neighbours is dropped, metres.
const OFF_LINE_M: f64 = 1e-6;

/// Growth of a keep-out circle beyond its radius, as a fraction of it: the guide's tangent
/// legs then pass the circle instead of grazing it at rounding distance.
const GROWTH: f64 = 1e-4;

/// Growth of every circle on top, metres: a corner that keeps nothing (the bounds') grows
/// too.
const GROWTH_M: f64 = 1e-3;

/// Points of a guide's polygon nearer than this are one, metres.
const SAME_POINT_M: f64 = 1e-6;

/// `radius` grown by [`GROWTH`] and [`GROWTH_M`].
fn grown(radius: f64) -> f64 {
    radius * (1.0 + GROWTH) + GROWTH_M
}

/// Each arc of a guide's route: its circle and its sweep, radians (+ anticlockwise).
type ArcSweeps = Vec<(usize, f64)>;

/// The shortest way round the grown circles from a start to a goal.
struct Guide {
    circles: Vec<Circle>,
    graph: Graph,
    /// Each node's next node towards the goal (node 0); the start is node 1.
    next: Vec<Option<usize>>,
    /// Each node's distance to the goal along the graph.
    to_goal: Vec<f64>,
}

/// A guide's route, and what shaped it.
pub struct Guided {
    /// The route's waypoints, from the start to the goal.
    pub waypoints: Vec<Point>,
    /// Indices into the world's threat circles the guide went round.
    pub circles: Vec<usize>,
    /// Whether it also bends round polygon corners (of the true shape of the bounds, the
    /// operating area or a no-fly zone): turns at R_min round them, whose length the
    /// turn-free exact length does not know.
    pub round_area_corners: bool,
}

/// The guide's route from `start` to `goal` leaving along `departure`, if one is flyable, in
/// the bounds and clear of every keep-out circle. The guide goes round only the threats that
/// matter: those on the straight line first, then, round by round, those its route entered.
/// A route clear of every threat that is shortest round a subset of them is shortest round
/// all, so the answer does not depend on how many threats lie elsewhere.
#[must_use]
pub fn guided_route(
    world: &World,
    start: &Point,
    goal: &Point,
    departure: &Departure,
) -> Option<Guided> {
    let r_min = world.vehicle.min_turn_radius_m;
    let base = |i: usize| grown(world.circles[i].keep_out_radius);
    // The threats gone round, each with the radius its circle has grown to.
    let mut round: Vec<(usize, f64)> = Vec::new();
    let add = |round: &mut Vec<(usize, f64)>, i: usize| {
        if !round.iter().any(|(j, _)| *j == i) {
            round.push((i, base(i)));
        }
    };
    world.for_each_circle_entered(start, goal, |i| add(&mut round, i));
    // Corners of the areas and zones in the way, each with its circle's radius; with
    // any, the graph keeps only lines and arcs inside the areas and out of the zones.
    let mut corners: Vec<(Point, f64)> = Vec::new();
    let mut every_corner = false;
    for _ in 0..GUIDE_ROUNDS {
        if round.len() + corners.len() > MAX_GUIDE_THREATS {
            return None;
        }
        let Some(guide) = Guide::new(world, &round, &corners, start, goal) else {
            // The corners in the way of one route may not be enough to get round: then
            // every corner of the areas and zones, once.
            if corners.is_empty() || every_corner {
                return None;
            }
            every_corner = true;
            for (corner, keep) in world.area_corners(None) {
                if !corners
                    .iter()
                    .any(|(c, _)| (*c - corner).norm() < LENGTH_ROUNDING_M)
                {
                    corners.push((corner, grown(keep)));
                }
            }
            continue;
        };
        let (waypoints, sweeps) = guide.waypoints(departure, r_min)?;
        let grown_before: Vec<f64> = round.iter().map(|(_, r)| *r).collect();
        let flown = check_flyable(&waypoints, departure, r_min)
            .ok()
            .and_then(|()| flown_path(&waypoints, departure.angle, r_min).ok());
        let Some(path) = flown else {
            // Corners round a circle tighter than R_min do not fit: those circles grow to it
            // (an area corner's whatever the turn: its circle is the margin, far tighter).
            let corners_before = corners.clone();
            for (k, sweep) in sweeps {
                match k.checked_sub(round.len()) {
                    None if sweep.abs() > FRAC_PI_2 => round[k].1 = round[k].1.max(r_min),
                    None => {}
                    Some(c) => corners[c].1 = corners[c].1.max(r_min),
                }
            }
            if round.iter().map(|(_, r)| *r).eq(grown_before) && corners == corners_before {
                return None;
            }
            continue;
        };
        if world
            .first_violation(Checked::Path(&path, 0.0), Clearance::ADMITTED)
            .is_some()
        {
            if !round_corners_in_the_way(world, &path, &mut corners, &sweeps, round.len()) {
                return None;
            }
            continue;
        }
        let mut entered = Vec::new();
        for element in &path {
            world.for_each_circle_entered_by(element, |i| entered.push(i));
        }
        if entered.is_empty() {
            return Some(Guided {
                waypoints,
                circles: round.iter().map(|(i, _)| *i).collect(),
                round_area_corners: !corners.is_empty(),
            });
        }
        let known = round.len();
        let largest = largest_sweeps(&sweeps);
        for i in entered {
            match round.iter().position(|(j, _)| *j == i) {
                None => add(&mut round, i),
                // A corner at R_min turning θ round a circle stays outside its keep-out
                // radius ρ when its legs touch the circle of ρ·cos(θ/2) + R_min·(1 − cos(θ/2)).
                Some(k) => {
                    let theta = largest.get(&k).copied().unwrap_or(0.0);
                    let fitted =
                        fitted_radius(world.circles[i].keep_out_radius, theta, round[k].1, r_min);
                    round[k].1 = fitted.min(r_min.max(base(i)));
                }
            }
        }
        if round.len() == known && round.iter().map(|(_, r)| *r).eq(grown_before) {
            return None;
        }
    }
    None
}

impl Guide {
    /// The guide round the threat circles `circles` of `world` (each with its circle's radius) and the
    /// area corners `corners` (with theirs) from `start` to `goal`, or `None` when those
    /// circles (and, with corners, the areas) separate the two.
    fn new(
        world: &World,
        circles: &[(usize, f64)],
        corners: &[(Point, f64)],
        start: &Point,
        goal: &Point,
    ) -> Option<Self> {
        let circles: Vec<Circle> = circles
            .iter()
            .map(|&(i, radius)| (world.circles[i].center, radius))
            .chain(corners.iter().copied())
            .map(|(center, radius)| Circle { center, radius })
            .collect();
        let inside = |element: &PathElement| {
            world
                .first_violation(Checked::Element(element), Clearance::ADMITTED)
                .is_none()
        };
        let keep: Option<Keep> = (!corners.is_empty()).then_some(&inside);
        let graph = build_within(&circles, &[*goal, *start], keep);
        let (to_goal, next) = graph.shortest_tree(0);
        to_goal[1].is_finite().then_some(Guide {
            circles,
            graph,
            next,
            to_goal,
        })
    }

    /// The nodes from the start (1) to the goal (0).
    fn nodes_to_goal(&self) -> Vec<usize> {
        let mut nodes = vec![1];
        while let Some(n) = nodes.last().and_then(|&n| self.next[n]) {
            nodes.push(n);
        }
        nodes
    }

    /// The waypoints, and the sweep of the arc round each circle they go round.
    fn waypoints(&self, departure: &Departure, r_min: f64) -> Option<(Vec<Point>, ArcSweeps)> {
        let nodes = self.nodes_to_goal();
        let point = |n: usize| self.graph.nodes[n].point;
        let start = point(1);
        let mut out = vec![start];
        let mut sweeps = Vec::new();
        // Where the way reaches its first node: that node, or, after a turn off the start's
        // heading, the tangent point from the end of that turn in the same sense round the
        // node's circle.
        let mut first = point(nodes[1]);
        if let (Some(angle), true) = (departure.angle, departure.path_begins) {
            let arc_sense = self
                .arc(&nodes, 1)
                .map(|(circle, _, sense)| (circle, sense));
            let mut corners = Vec::new();
            for _ in 0..3 {
                let turn = turn_onto(&start, angle, &first, r_min)?;
                let (turned, end, _) = arc_corners(start, angle, turn, r_min);
                corners = turned;
                match arc_sense {
                    Some((circle, sense)) => first = self.tangent_point(&end, circle, sense)?,
                    None => break,
                }
            }
            out.extend(corners);
        }
        let mut k = 1;
        while k < nodes.len() {
            let at = if k == 1 { first } else { point(nodes[k]) };
            out.push(at);
            let node = point(nodes[k]);
            let Some((circle, mut end_angle, sense)) = self.arc(&nodes, k) else {
                k += 1;
                continue;
            };
            // Consecutive arcs round one circle, past the nodes of other tangents, are one.
            k += 1;
            while let Some((next_circle, next_end, next_sense)) = self.arc(&nodes, k) {
                if next_circle != circle || (next_sense > 0.0) != (sense > 0.0) {
                    break;
                }
                end_angle = next_end;
                k += 1;
            }
            let c = self.circles[circle];
            let swept = |from: f64| {
                if sense > 0.0 {
                    (end_angle - from).rem_euclid(TAU)
                } else {
                    -(from - end_angle).rem_euclid(TAU)
                }
            };
            let from_angle = direction(&c.center, &at);
            let sweep = swept(from_angle);
            // A departure turn can end past the arc's end: the way then leaves the circle
            // where the turn reaches it, not after going all the way round it again.
            if sweep.abs() - swept(direction(&c.center, &node)).abs() > PI {
                continue;
            }
            out.extend(polygon(c, from_angle, sweep, r_min));
            sweeps.push((circle, sweep));
        }
        out.dedup_by(|a, b| (*a - *b).norm() < SAME_POINT_M);
        // A tangent point between a line and its arc's polygon is no corner of the path (on
        // a corner's tiny circle rounding leaves it off the line by more than an angle).
        let mut k = 1;
        while k + 1 < out.len() {
            if turn_between(
                direction(&out[k - 1], &out[k]),
                direction(&out[k], &out[k + 1]),
            ) < STRAIGHT_ON
                || segment_point_distance(&out[k - 1], &out[k + 1], &out[k]) < OFF_LINE_M
            {
                out.remove(k);
            } else {
                k += 1;
            }
        }
        Some((out, sweeps))
    }

    /// The arc leaving the `k`-th node of `nodes` when the way goes round a circle there:
    /// the circle, the angle where the arc ends, and its sense (+1 anticlockwise).
    fn arc(&self, nodes: &[usize], k: usize) -> Option<(usize, f64, f64)> {
        let (u, v) = (nodes[k], *nodes.get(k + 1)?);
        let ((cu, au), (cv, av)) = (self.graph.nodes[u].on?, self.graph.nodes[v].on?);
        if cu != cv {
            return None;
        }
        let radius = self.circles[cu].radius;
        let length = self.to_goal[u] - self.to_goal[v];
        let anticlockwise = (av - au).rem_euclid(TAU);
        let sense = if (anticlockwise * radius - length).abs()
            <= ((TAU - anticlockwise) * radius - length).abs()
        {
            1.0
        } else {
            -1.0
        };
        Some((cu, av, sense))
    }

    /// The point where a line from `from` touches `circle` so that it goes on round it in
    /// `sense`.
    fn tangent_point(&self, from: &Point, circle: usize, sense: f64) -> Option<Point> {
        let c = self.circles[circle];
        let d = (from - c.center).norm();
        if d <= c.radius {
            return None;
        }
        let base = direction(&c.center, from);
        let alpha = (c.radius / d).acos();
        [base + alpha, base - alpha]
            .into_iter()
            .map(|a| (a, c.center + unit(a) * c.radius))
            .find(|(a, t)| (t - from).dot(&unit(a + sense * FRAC_PI_2)) > 0.0)
            .map(|(_, t)| t)
    }
}

/// Adds to `corners` (circles `first..` of the guide) the areas' and zones' corners in the way
/// of `path`, at the margin they keep, and grows those already gone round (whose fillets cut
/// in) as much as their corners need, or to R_min, which the path flies, when the route did
/// not turn round them. Whether anything changed.
fn round_corners_in_the_way(
    world: &World,
    path: &[PathElement],
    corners: &mut Vec<(Point, f64)>,
    sweeps: &ArcSweeps,
    first: usize,
) -> bool {
    let r_min = world.vehicle.min_turn_radius_m;
    let known = corners.clone();
    // Corners are the zones' own vertices, met again exactly: found by their bits (a
    // thousand-vertex zone has as many corners, and each round looks up every one in the way).
    let key = |p: &Point| (p.x.to_bits(), p.y.to_bits());
    let mut index: FxHashMap<(u64, u64), usize> = corners
        .iter()
        .enumerate()
        .map(|(c, (p, _))| (key(p), c))
        .collect();
    let largest = largest_sweeps(sweeps);
    for (corner, keep) in world.area_corners(Some(path)) {
        let radius = grown(keep);
        if let Some(&c) = index.get(&key(&corner)) {
            let sweep = largest.get(&(first + c)).copied().unwrap_or(0.0);
            let pieces = (sweep / TIGHT_CORNER).ceil().max(1.0);
            corners[c].1 = if sweep > 0.0 {
                fitted_radius(keep, sweep / pieces, corners[c].1, r_min)
            } else {
                corners[c].1.max(r_min.max(radius))
            };
        } else {
            index.insert(key(&corner), corners.len());
            corners.push((corner, radius));
        }
    }
    *corners != known
}

/// The largest turn a guide's route makes round each circle it turns round, radians.
fn largest_sweeps(sweeps: &ArcSweeps) -> FxHashMap<usize, f64> {
    let mut largest: FxHashMap<usize, f64> = FxHashMap::default();
    for &(circle, sweep) in sweeps {
        let most = largest.entry(circle).or_insert(0.0);
        *most = most.max(sweep.abs());
    }
    largest
}

/// The radius a circle of `radius` grows to so that a corner at `r_min` turning `theta` round
/// it keeps `keep` from its centre: the corner's legs touch the circle of
/// `keep·cos(θ/2) + r_min·(1 − cos(θ/2))`. It grows by a little at least, so that rounds end.
fn fitted_radius(keep: f64, theta: f64, radius: f64, r_min: f64) -> f64 {
    let half = (theta / 2.0).cos();
    let needed = keep * half + r_min * (1.0 - half);
    grown(needed).max(radius * (1.0 + GROWTH))
}

/// The corners of a circumscribed polygon that flies `sweep` radians round `c` from the point
/// at `from_angle`: each leg is tangent to the circle, so at a radius of at least `r_min`
/// each corner's fillet stays outside it (5° corners). Round a tighter circle the fillets
/// would not fit on such short legs: one corner for the whole turn (up to [`TIGHT_CORNER`]),
/// whose fillet cuts inside by `(r_min − radius)(1/cos(θ/2) − 1)` until the circle grows
/// enough.
fn polygon(c: Circle, from_angle: f64, sweep: f64, r_min: f64) -> Vec<Point> {
    if sweep.abs() < ANGLE_ROUNDING_RAD {
        return Vec::new();
    }
    let most = if c.radius >= r_min {
        ARC_PIECE
    } else {
        TIGHT_CORNER
    };
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let pieces = (sweep.abs() / most).ceil().max(1.0) as usize;
    #[allow(clippy::cast_precision_loss)]
    let piece = sweep / pieces as f64;
    let reach = c.radius / (piece / 2.0).cos();
    (0..pieces)
        .map(|k| {
            #[allow(clippy::cast_precision_loss)]
            let a = from_angle + (k as f64 + 0.5) * piece;
            c.center + unit(wrap_angle(a)) * reach
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::path::path_length;
    use crate::model::world::tests::{bounds, paper_vehicle, threat};
    use crate::search::tangent::shortest_lethal_free_length;

    #[test]
    fn the_guide_flies_round_a_threat_close_to_the_exact_length() {
        let world = World::new(
            bounds(),
            paper_vehicle(),
            vec![threat("t", 50_000.0, 50_000.0)],
        )
        .unwrap();
        let (start, goal) = (
            Point::new(10_000.0, 50_000.0),
            Point::new(90_000.0, 50_000.0),
        );
        let exact = shortest_lethal_free_length(&world, &start, &goal).unwrap();
        let phi = world.vehicle.max_turn_per_step();
        // Heading along the way; then 30° off it, whose turn costs a little more.
        for (heading, within) in [(0.0, 1.001), (0.5, 1.01)] {
            let departure = Departure::at_start(Some(heading), phi);
            let guided =
                guided_route(&world, &start, &goal, &departure).expect("a flyable, clear guide");
            assert_eq!(guided.circles, [0]);
            let route = guided.waypoints;
            let flown = flown_path(&route, departure.angle, 2000.0).unwrap();
            let length = path_length(&flown);
            assert!(length < exact * within, "{length} vs {exact}");
            assert!(world.nearest_lethal(&flown).unwrap().1 >= 0.0);
            assert!((route.last().unwrap() - goal).norm() < 1e-6);
        }
    }

    #[test]
    fn threats_off_the_way_do_not_count_against_the_guide() {
        // Two hundred threats far from the way, one on it: the guide goes round that one.
        let mut threats = vec![threat("on", 50_000.0, 50_000.0)];
        threats.extend((0..200).map(|k| {
            let (x, y) = (f64::from(k % 20), f64::from(k / 20));
            threat(
                &format!("off-{k}"),
                5000.0 + 4500.0 * x,
                85_000.0 + 1000.0 * y,
            )
        }));
        let world = World::new(bounds(), paper_vehicle(), threats).unwrap();
        let (start, goal) = (
            Point::new(10_000.0, 50_000.0),
            Point::new(90_000.0, 50_000.0),
        );
        let departure = Departure::at_start(Some(0.0), world.vehicle.max_turn_per_step());
        let guided = guided_route(&world, &start, &goal, &departure).expect("a guide");
        assert_eq!(
            guided.circles,
            [0],
            "only the threat on the way is gone round"
        );
        let flown = flown_path(&guided.waypoints, departure.angle, 2000.0).unwrap();
        assert!(world.nearest_lethal(&flown).unwrap().1 >= 0.0);
        let one = World::new(
            bounds(),
            paper_vehicle(),
            vec![threat("on", 50_000.0, 50_000.0)],
        );
        let exact = shortest_lethal_free_length(&one.unwrap(), &start, &goal).unwrap();
        assert!(path_length(&flown) < exact * 1.001);
    }
}
