//! The tangent graph of the lethal circles and the polygon corners (circles of no radius):
//! tangent segments between circles, corners and endpoints, joined by arcs along the circles.
//! Its shortest path is the exact shortest lethal-free path (the test oracle for route
//! quality), and its distances to the goal give the improved A* an admissible heuristic.

use crate::model::geometry::{Point, circle_box, direction, segment_point_distance, wrap_angle};
use crate::model::path::{PathElement, TurnDirection};
use crate::model::world::{Checked, Clearance, World};
use ordered_float::OrderedFloat;
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::f64::consts::{PI, TAU};

/// Tolerance, metres, for a tangent that grazes the circles it is tangent to.
const GRAZE_EPS: f64 = 1e-6;

/// A circle the graph goes round.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Circle {
    pub(crate) center: Point,
    pub(crate) radius: f64,
}

/// A node: a point, on a circle (with its angle there) or free (an endpoint).
pub(crate) struct Node {
    pub(crate) point: Point,
    pub(crate) on: Option<(usize, f64)>,
}

/// Nodes and their edges: tangent segments, and arcs between nodes on one circle. Edges are
/// collected as a list while the graph is built, then laid out by node (compressed rows):
/// two allocations instead of one per node.
pub(crate) struct Graph {
    pub(crate) nodes: Vec<Node>,
    edges: Vec<(usize, usize, f64)>,
    /// Where each node's neighbours begin in `neighbours` (one more entry than nodes).
    offsets: Vec<usize>,
    neighbours: Vec<(usize, f64)>,
}

impl Graph {
    fn add_node(&mut self, point: Point, on: Option<(usize, f64)>) -> usize {
        self.nodes.push(Node { point, on });
        self.nodes.len() - 1
    }

    fn add_edge(&mut self, a: usize, b: usize, length: f64) {
        self.edges.push((a, b, length));
    }

    /// Lays the edges out by node, both ways.
    fn finish(&mut self) {
        let mut offsets = vec![0; self.nodes.len() + 1];
        for &(a, b, _) in &self.edges {
            offsets[a + 1] += 1;
            offsets[b + 1] += 1;
        }
        for k in 0..self.nodes.len() {
            offsets[k + 1] += offsets[k];
        }
        let mut filled = offsets.clone();
        let mut neighbours = vec![(0, 0.0); 2 * self.edges.len()];
        for &(a, b, length) in &self.edges {
            neighbours[filled[a]] = (b, length);
            filled[a] += 1;
            neighbours[filled[b]] = (a, length);
            filled[b] += 1;
        }
        self.offsets = offsets;
        self.neighbours = neighbours;
    }

    /// Shortest distances from `source` to every node.
    fn dijkstra(&self, source: usize) -> Vec<f64> {
        self.shortest_tree(source).0
    }

    /// Shortest distances from `source` to every node, and each node's next node on its
    /// shortest way to `source`.
    pub(crate) fn shortest_tree(&self, source: usize) -> (Vec<f64>, Vec<Option<usize>>) {
        let mut dist = vec![f64::INFINITY; self.nodes.len()];
        let mut next = vec![None; self.nodes.len()];
        let mut heap = BinaryHeap::new();
        dist[source] = 0.0;
        heap.push(Reverse((OrderedFloat(0.0), source)));
        while let Some(Reverse((OrderedFloat(d), u))) = heap.pop() {
            if d > dist[u] {
                continue;
            }
            for &(v, w) in &self.neighbours[self.offsets[u]..self.offsets[u + 1]] {
                let nd = d + w;
                if nd < dist[v] {
                    dist[v] = nd;
                    next[v] = Some(u);
                    heap.push(Reverse((OrderedFloat(nd), v)));
                }
            }
        }
        (dist, next)
    }
}

fn inside_any(circles: &[Circle], p: &Point) -> bool {
    circles.iter().any(|c| {
        let r = c.radius - GRAZE_EPS;
        (p.x - c.center.x).abs() < r && (p.y - c.center.y).abs() < r && (p - c.center).norm() < r
    })
}

fn segment_free(circles: &[Circle], a: &Point, b: &Point) -> bool {
    let (lo, hi) = (a.inf(b), a.sup(b));
    circles.iter().all(|c| {
        // A circle clear of the segment's box is clear of the segment: most are, cheaply.
        let r = c.radius - GRAZE_EPS;
        c.center.x + r <= lo.x
            || c.center.x - r >= hi.x
            || c.center.y + r <= lo.y
            || c.center.y - r >= hi.y
            || segment_point_distance(a, b, &c.center) >= r
    })
}

/// Into `out`, the circles but those in `skip` that reach into the box from `lo` to `hi`:
/// all that can block a tangent drawn inside that box, so that each of a pair's tangents is
/// tested against these few instead of every circle.
fn reaching(circles: &[Circle], lo: Point, hi: Point, skip: &[usize], out: &mut Vec<Circle>) {
    out.clear();
    out.extend(circles.iter().enumerate().filter_map(|(i, c)| {
        let reaches = c.center.x + c.radius > lo.x
            && c.center.x - c.radius < hi.x
            && c.center.y + c.radius > lo.y
            && c.center.y - c.radius < hi.y;
        (reaches && !skip.contains(&i)).then_some(*c)
    }));
}

/// The direction `along` turned by the angle whose cosine is `cos`, both ways: the unit
/// vectors at `θ + β` and `θ − β` for `along` at `θ`, without trigonometry.
fn turned_both_ways(along: nalgebra::Vector2<f64>, cos: f64) -> [nalgebra::Vector2<f64>; 2] {
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    let across = nalgebra::Vector2::new(-along.y, along.x);
    [along * cos + across * sin, along * cos - across * sin]
}

/// Tangent points on `c` seen from `p`, with their angles (none when `p` is inside it).
fn tangents_from_point(c: &Circle, p: &Point) -> Option<[(Point, f64); 2]> {
    let d = (p - c.center).norm();
    if d <= c.radius {
        return None;
    }
    let (base, alpha) = (direction(&c.center, p), (c.radius / d).acos());
    let [plus, minus] = turned_both_ways((p - c.center) / d, c.radius / d);
    Some([
        (c.center + plus * c.radius, base + alpha),
        (c.center + minus * c.radius, base - alpha),
    ])
}

/// The outer and inner common tangents of `a` and `b`: tangent points with their angles,
/// on `a` then on `b`.
fn bitangents(a: &Circle, b: &Circle) -> Vec<((Point, f64), (Point, f64))> {
    let d = (b.center - a.center).norm();
    let mut out = Vec::with_capacity(4);
    if d <= (a.radius - b.radius).abs() {
        return out;
    }
    let theta = direction(&a.center, &b.center);
    let along = (b.center - a.center) / d;
    // The tangents' directions from the centre line, with their angles on `a`.
    let both_ways = |cos: f64| {
        let beta = cos.acos();
        turned_both_ways(along, cos)
            .into_iter()
            .zip([theta + beta, theta - beta])
    };
    for (v, angle) in both_ways((a.radius - b.radius) / d) {
        out.push((
            (a.center + v * a.radius, angle),
            (b.center + v * b.radius, angle),
        ));
        // Between two corners both ways are the one segment joining them.
        if a.radius == 0.0 && b.radius == 0.0 {
            return out;
        }
    }
    // From a corner the inner tangents are the outer ones.
    if d > a.radius + b.radius && a.radius > 0.0 && b.radius > 0.0 {
        for (v, angle) in both_ways((a.radius + b.radius) / d) {
            out.push((
                (a.center + v * a.radius, angle),
                (b.center - v * b.radius, angle + PI),
            ));
        }
    }
    out
}

/// Angular intervals `(middle, half_width)` of circle `i` covered by the other circles.
fn blocked_arcs(circles: &[Circle], i: usize) -> Vec<(f64, f64)> {
    let c = circles[i];
    circles
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != i)
        .filter_map(|(_, o)| {
            let d = (o.center - c.center).norm();
            if d >= c.radius + o.radius || d + o.radius <= c.radius {
                return None;
            }
            if d + c.radius <= o.radius {
                return Some((0.0, PI));
            }
            let cos = (c.radius * c.radius + d * d - o.radius * o.radius) / (2.0 * c.radius * d);
            Some((direction(&c.center, &o.center), cos.clamp(-1.0, 1.0).acos()))
        })
        .collect()
}

/// Builds the tangent graph over `circles` with `endpoints` as free nodes (indices 0..).
pub(crate) fn build(circles: &[Circle], endpoints: &[Point]) -> Graph {
    build_within(circles, endpoints, None)
}

/// Whether a graph edge (a tangent line or an arc) may be flown: inside the areas a route
/// must keep to.
pub(crate) type Keep<'a> = &'a dyn Fn(&PathElement) -> bool;

/// [`build`], with only the edges that `keep` admits when it is given.
pub(crate) fn build_within(circles: &[Circle], endpoints: &[Point], keep: Option<Keep>) -> Graph {
    let kept = |a: &Point, b: &Point| {
        keep.is_none_or(|keep| keep(&PathElement::Line { start: *a, end: *b }))
    };
    let mut g = Graph {
        nodes: Vec::new(),
        edges: Vec::new(),
        offsets: Vec::new(),
        neighbours: Vec::new(),
    };
    for p in endpoints {
        g.add_node(*p, None);
    }
    let mut near = Vec::new();
    for (i, a) in endpoints.iter().enumerate() {
        for (j, b) in endpoints.iter().enumerate().skip(i + 1) {
            if segment_free(circles, a, b) && kept(a, b) {
                g.add_edge(i, j, (b - a).norm());
            }
        }
    }
    for (ci, c) in circles.iter().enumerate() {
        let (c_lo, c_hi) = circle_box(&c.center, c.radius);
        for (ei, p) in endpoints.iter().enumerate() {
            reaching(circles, c_lo.inf(p), c_hi.sup(p), &[ci], &mut near);
            let tangents = if c.radius > 0.0 { 2 } else { 1 };
            for (t, angle) in tangents_from_point(c, p)
                .into_iter()
                .flatten()
                .take(tangents)
            {
                if !inside_any(&near, &t) && segment_free(&near, p, &t) && kept(p, &t) {
                    let n = g.add_node(t, Some((ci, angle)));
                    g.add_edge(ei, n, (t - p).norm());
                }
            }
        }
        for (cj, d) in circles.iter().enumerate().skip(ci + 1) {
            let (d_lo, d_hi) = circle_box(&d.center, d.radius);
            reaching(
                circles,
                c_lo.inf(&d_lo),
                c_hi.sup(&d_hi),
                &[ci, cj],
                &mut near,
            );
            for ((ti, ai), (tj, aj)) in bitangents(c, d) {
                if !inside_any(&near, &ti)
                    && !inside_any(&near, &tj)
                    && segment_free(&near, &ti, &tj)
                    && kept(&ti, &tj)
                {
                    let ni = g.add_node(ti, Some((ci, ai)));
                    let nj = g.add_node(tj, Some((cj, aj)));
                    g.add_edge(ni, nj, (tj - ti).norm());
                }
            }
        }
    }
    add_arcs(&mut g, circles, keep);
    g.finish();
    g
}

/// Joins consecutive nodes on each circle by the arc between them, unless another circle
/// covers part of that arc or `keep` refuses it; the nodes at a corner are one point.
fn add_arcs(g: &mut Graph, circles: &[Circle], keep: Option<Keep>) {
    let mut on_circle: Vec<Vec<(f64, usize)>> = vec![Vec::new(); circles.len()];
    for (n, node) in g.nodes.iter().enumerate() {
        if let Some((c, angle)) = node.on {
            on_circle[c].push((angle.rem_euclid(TAU), n));
        }
    }
    for (ci, list) in on_circle.iter_mut().enumerate() {
        if list.len() < 2 {
            continue;
        }
        if circles[ci].radius == 0.0 {
            for pair in list.windows(2) {
                g.add_edge(pair[0].1, pair[1].1, 0.0);
            }
            continue;
        }
        list.sort_by(|a, b| a.0.total_cmp(&b.0));
        let blocked = blocked_arcs(circles, ci);
        for k in 0..list.len() {
            let (a0, n0) = list[k];
            let (a1, n1) = list[(k + 1) % list.len()];
            let sweep = (a1 - a0).rem_euclid(TAU);
            let covered = blocked.iter().any(|&(mid, half)| {
                let u = (mid - a0).rem_euclid(TAU);
                half >= PI || u < sweep + half || u > TAU - half
            });
            let kept = || {
                keep.is_none_or(|keep| {
                    keep(&PathElement::Arc {
                        start: g.nodes[n0].point,
                        end: g.nodes[n1].point,
                        center: circles[ci].center,
                        radius_m: circles[ci].radius,
                        direction: TurnDirection::Left,
                    })
                })
            };
            if !covered && n0 != n1 && kept() {
                g.add_edge(n0, n1, sweep * circles[ci].radius);
            }
        }
    }
}

fn lethal_circles(world: &World, threats: impl IntoIterator<Item = usize>) -> Vec<Circle> {
    threats
        .into_iter()
        .map(|i| Circle {
            center: world.circles[i].center,
            radius: world.circles[i].lethal_radius,
        })
        .collect()
}

/// The exact shortest path's obstacles: the lethal circles, then the polygon corners it may
/// bend round as circles of no radius.
fn exact_obstacles(world: &World) -> Vec<Circle> {
    let mut circles = lethal_circles(world, 0..world.circles.len());
    circles.extend(world.polygon_corners().into_iter().map(|center| Circle {
        center,
        radius: 0.0,
    }));
    circles
}

/// The tangent graph round [`exact_obstacles`] from `endpoints`, with only the edges that
/// keep to the operating area and out of the no-fly zones.
fn exact_graph(world: &World, circles: &[Circle], endpoints: &[Point]) -> Graph {
    let keep = |element: &PathElement| {
        world
            .first_violation(Checked::Element(element), Clearance::EXACT_POLYGONS)
            .is_none()
    };
    let polygons = world.operating_area.is_some() || !world.no_fly.is_empty();
    build_within(circles, endpoints, polygons.then_some(&keep))
}

/// Length of the exact shortest path from `a` to `b` that never enters a lethal circle or a
/// no-fly zone and stays in the operating area (the bounds, their true shape, the safety
/// margin and turn limits ignored), or `None` when these separate them. Moving and windowed
/// threats and zones are left out: the length is a lower bound where they are.
///
/// ```
/// use uav_planner::{Bounds, Point, Threat, Vehicle, World, shortest_lethal_free_length};
/// let vehicle = Vehicle { speed_mps: 50.0, min_turn_radius_m: 500.0, max_turn_angle_deg: 30.0,
///                         step_m: 1.0, radar_range_m: 0.0, safety_margin_m: 0.0,
///                         cruise_altitude_m: None };
/// let bounds = Bounds { min: Point::new(-10.0, -10.0), max: Point::new(10.0, 10.0) };
/// let threat = Threat { id: "t".into(), center: Point::origin(), r_min_m: 1.0, r_max_m: 1.0,
///                       motion: Default::default() };
/// let world = World::new(bounds, vehicle, vec![threat]).unwrap();
/// // Straight through the centre is blocked: two tangents of length √3 and a 60° arc.
/// let len = shortest_lethal_free_length(&world, &Point::new(-2.0, 0.0), &Point::new(2.0, 0.0));
/// let expected = 2.0 * 3f64.sqrt() + std::f64::consts::PI / 3.0;
/// assert!((len.unwrap() - expected).abs() < 1e-9);
/// ```
#[must_use]
pub fn shortest_lethal_free_length(world: &World, a: &Point, b: &Point) -> Option<f64> {
    let d = exact_graph(world, &exact_obstacles(world), &[*a, *b]).dijkstra(0)[1];
    d.is_finite().then_some(d)
}

/// Length of the exact shortest path from `a` to `b` round the lethal circles of `threats`
/// only. With fewer obstacles in the way it is never longer than round all of them: a lower
/// bound on [`shortest_lethal_free_length`] that costs only as much as those few circles.
#[must_use]
pub fn shortest_round(
    world: &World,
    threats: impl IntoIterator<Item = usize>,
    a: &Point,
    b: &Point,
) -> Option<f64> {
    let g = build(&lethal_circles(world, threats), &[*a, *b]);
    let d = g.dijkstra(0)[1];
    d.is_finite().then_some(d)
}

/// Worlds with more threats than this use the Euclidean heuristic: the graph has O(n²)
/// nodes, and each heuristic evaluation scans them.
pub const MAX_HEURISTIC_THREATS: usize = 12;

/// Worlds whose polygons have more corners a shortest path may bend round than this use the
/// Euclidean heuristic, for the same reason.
pub const MAX_HEURISTIC_CORNERS: usize = 48;

/// A tangent-graph node on a lethal circle with its distance to the goal.
struct HeuristicNode {
    point: Point,
    circle: usize,
    /// Angle of `point` on its circle, in `(-π, π]`.
    angle: f64,
    /// Graph distance to the goal.
    to_goal: f64,
}

/// An admissible obstacle-aware estimate of the remaining lethal-free distance to the goal.
///
/// If the straight line to the goal is clear the estimate is that line. Otherwise the true
/// path first reaches some circle C and leaves it at a tangent-graph node `v` on C, so it is
/// at least the shortest way from `p` to `v` around C alone (straight, or tangent plus arc)
/// plus the graph distance `D(v)`; the minimum over all nodes never overestimates. A polygon
/// corner is a circle of no radius: the way to it is straight.
pub struct TangentHeuristic {
    goal: Point,
    circles: Vec<Circle>,
    nodes: Vec<HeuristicNode>,
    /// Each polygon corner the goal can be reached from, with its graph distance to it.
    corners: Vec<(Point, f64)>,
    shortest_from_start: Option<f64>,
}

impl TangentHeuristic {
    /// The exact shortest lethal-free length from the start (turn limits ignored), when the
    /// circles do not separate start and goal.
    #[must_use]
    pub fn shortest_from_start(&self) -> Option<f64> {
        self.shortest_from_start
    }

    /// Whether the heuristic (and with it the exact length) is built for `world`: it has
    /// threats or polygons, no more than [`MAX_HEURISTIC_THREATS`] threats and
    /// [`MAX_HEURISTIC_CORNERS`] polygon corners.
    #[must_use]
    pub fn applies(world: &World) -> bool {
        let polygons = world.operating_area.is_some() || !world.no_fly.is_empty();
        world.circles.len() <= MAX_HEURISTIC_THREATS
            && (!world.circles.is_empty() || polygons)
            && (!polygons || world.polygon_corners().len() <= MAX_HEURISTIC_CORNERS)
    }

    /// Builds the heuristic towards `goal` (also solving exactly from `start`), or `None`
    /// when it does not [apply](Self::applies).
    #[must_use]
    pub fn new(world: &World, start: &Point, goal: &Point) -> Option<Self> {
        if !Self::applies(world) {
            return None;
        }
        let mut circles = exact_obstacles(world);
        let g = exact_graph(world, &circles, &[*goal, *start]);
        let dist = g.dijkstra(0);
        let shortest_from_start = Some(dist[1]).filter(|d| d.is_finite());
        let threats = world.circles.len();
        let mut nodes = Vec::new();
        let mut corners = vec![(Point::origin(), f64::INFINITY); circles.len() - threats];
        for (n, d) in g.nodes.iter().zip(dist).filter(|(_, d)| d.is_finite()) {
            match n.on {
                Some((circle, angle)) if circle < threats => nodes.push(HeuristicNode {
                    point: n.point,
                    circle,
                    angle: wrap_angle(angle),
                    to_goal: d,
                }),
                Some((corner, _)) => {
                    let best = &mut corners[corner - threats];
                    *best = (n.point, best.1.min(d));
                }
                None => {}
            }
        }
        corners.retain(|(_, d)| d.is_finite());
        circles.truncate(threats);
        Some(TangentHeuristic {
            goal: *goal,
            circles,
            nodes,
            corners,
            shortest_from_start,
        })
    }

    /// The estimate from `p`, known not to see the goal.
    #[must_use]
    pub fn estimate_hidden(&self, p: &Point) -> f64 {
        let direct = (self.goal - p).norm();
        // Per circle, once: the direction of `p`, the half-angle it sees, the tangent length.
        let mut views = [(0.0, 0.0, 0.0); MAX_HEURISTIC_THREATS];
        for (view, c) in views.iter_mut().zip(&self.circles) {
            let d = (p - c.center).norm().max(c.radius);
            *view = (
                direction(&c.center, p),
                (c.radius / d).acos(),
                (d * d - c.radius * c.radius).sqrt(),
            );
        }
        let around = self
            .nodes
            .iter()
            .map(|node| {
                let (toward, visible, tangent) = views[node.circle];
                let gap = wrap_angle(node.angle - toward).abs();
                let reach = if gap <= visible {
                    (node.point - p).norm()
                } else {
                    tangent + self.circles[node.circle].radius * (gap - visible)
                };
                reach + node.to_goal
            })
            .chain(self.corners.iter().map(|(q, d)| (q - p).norm() + d))
            .fold(f64::INFINITY, f64::min);
        if around.is_finite() {
            direct.max(around)
        } else {
            direct
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circles(v: &[(f64, f64, f64)]) -> Vec<Circle> {
        v.iter()
            .map(|&(x, y, r)| Circle {
                center: Point::new(x, y),
                radius: r,
            })
            .collect()
    }

    fn shortest(cs: &[Circle], a: Point, b: Point) -> Option<f64> {
        let d = build(cs, &[a, b]).dijkstra(0)[1];
        d.is_finite().then_some(d)
    }

    #[test]
    fn a_single_circle_is_rounded_by_tangents_and_an_arc() {
        // From (-2,0) to (2,0) around the unit circle: two tangents of length √3, each
        // touching 60° from the axis, joined by a 60° arc.
        let cs = circles(&[(0.0, 0.0, 1.0)]);
        let len = shortest(&cs, Point::new(-2.0, 0.0), Point::new(2.0, 0.0)).unwrap();
        let expected = 2.0 * 3f64.sqrt() + PI / 3.0;
        assert!((len - expected).abs() < 1e-9, "{len} vs {expected}");
    }

    #[test]
    fn a_clear_line_is_straight_and_a_closed_ring_separates() {
        let cs = circles(&[(0.0, 5.0, 1.0)]);
        let len = shortest(&cs, Point::new(-2.0, 0.0), Point::new(2.0, 0.0)).unwrap();
        assert!((len - 4.0).abs() < 1e-12);
        // Eight overlapping circles ring the origin.
        let ring: Vec<(f64, f64, f64)> = (0..8)
            .map(|k| {
                let a = f64::from(k) * TAU / 8.0;
                (10.0 * a.cos(), 10.0 * a.sin(), 5.0)
            })
            .collect();
        let cs = circles(&ring);
        assert!(shortest(&cs, Point::origin(), Point::new(30.0, 0.0)).is_none());
    }

    #[test]
    fn overlapping_circles_are_rounded_as_one_obstacle() {
        // Two unit circles overlapping at x = 0; the path from below to above must go around
        // the pair, so it is longer than around either circle alone.
        let cs = circles(&[(-0.5, 0.0, 1.0), (0.5, 0.0, 1.0)]);
        let len = shortest(&cs, Point::new(0.0, -3.0), Point::new(0.0, 3.0)).unwrap();
        let single = shortest(&cs[..1], Point::new(-0.5, -3.0), Point::new(-0.5, 3.0)).unwrap();
        assert!(len > single, "{len} <= {single}");
    }

    #[test]
    fn the_way_round_some_circles_bounds_the_way_round_all() {
        use crate::model::world::tests::{bounds, paper_vehicle, threat};
        // Three lethal circles of 6 km across the line, one on it and two beside it.
        let threats = vec![
            threat("a", 30_000.0, 53_000.0),
            threat("b", 55_000.0, 50_000.0),
            threat("c", 80_000.0, 47_000.0),
        ];
        let world = World::new(bounds(), paper_vehicle(), threats).unwrap();
        let (a, b) = (
            Point::new(5_000.0, 50_000.0),
            Point::new(95_000.0, 50_000.0),
        );
        let all = shortest_lethal_free_length(&world, &a, &b).unwrap();
        assert_eq!(shortest_round(&world, 0..3, &a, &b), Some(all));
        let middle = shortest_round(&world, [1], &a, &b).unwrap();
        let none = shortest_round(&world, [], &a, &b).unwrap();
        assert!((none - 90_000.0).abs() < 1e-9);
        assert!(none < middle && middle < all, "{none} < {middle} < {all}");
    }
}
