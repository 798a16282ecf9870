//! Simple polygons on the plane: areas a flown path stays inside (the operating area, a
//! `wgs84` box in its true shape) and no-fly zones it stays out of. Validated once (finite,
//! three distinct vertices, no crossing edges, made counter-clockwise); then inclusive
//! containment and exact tests of the path's lines and arcs against the edges.

use crate::error::PlanError;
use crate::model::geometry::{
    MAX_COORDINATE_M, Point, closest_on_segment, cross, is_placed, segment_point_distance,
    segments_meet,
};
use crate::model::path::PathElement;

/// Most vertices a polygon may have: validation compares every pair of edges.
pub const MAX_POLYGON_VERTICES: usize = 1000;

/// A point this close to the boundary is on it (inside), metres: rounding of positions
/// converted between frames, far below any margin.
const ON_BOUNDARY_M: f64 = 1e-6;

/// Most cells on a side of a polygon's edge grid.
const MAX_GRID_SIDE: usize = 64;

/// How near [`Polygon::first_within`] finds where an element first comes near, metres.
const FIRST_WITHIN_PRECISION_M: f64 = 1e-3;

/// The side of the boundary an element is to keep to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    Inside,
    Outside,
    OutsideOrOnBoundary,
}

/// A simple polygon, counter-clockwise, without a repeated closing vertex, with its edges
/// bucketed on a grid over its box: a query near a few edges reads only those.
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    vertices: Vec<Point>,
    lo: Point,
    hi: Point,
    /// Cells per side of the grid.
    side: usize,
    /// Where each cell's edges begin in `cell_edges` (one more entry than cells).
    cell_offsets: Vec<usize>,
    cell_edges: Vec<u32>,
    /// A box known to lie inside (corners lowest, highest), when one is: what lies in it
    /// needs no edge.
    inner: Option<(Point, Point)>,
}

/// Twice the signed area of a ring (positive when counter-clockwise).
pub(crate) fn doubled_area(ring: &[Point]) -> f64 {
    let origin = ring[0];
    ring.windows(2).map(|w| cross(&origin, &w[0], &w[1])).sum()
}

impl Polygon {
    /// The polygon with the vertices of `ring` (either orientation, closed or open), the
    /// request's `field`.
    ///
    /// # Errors
    /// `invalid_input` naming `field` (or the vertex) when a vertex is not finite or farther
    /// than [`MAX_COORDINATE_M`] from the origin on an axis, there are
    /// fewer than three distinct vertices or more than [`MAX_POLYGON_VERTICES`], the ring
    /// encloses no area, or two edges cross or fold back onto each other.
    pub fn new(field: &str, ring: &[Point]) -> Result<Self, PlanError> {
        if let Some(i) = ring.iter().position(|p| !is_placed(p)) {
            return Err(PlanError::invalid(
                format!("{field}[{i}]"),
                format!("must be finite numbers within {MAX_COORDINATE_M} m of the origin"),
            ));
        }
        let mut vertices = ring.to_vec();
        vertices.dedup();
        if vertices.len() > 1 && vertices.first() == vertices.last() {
            vertices.pop();
        }
        // Counted once closed: a closing repeat of the first vertex is not one more.
        if vertices.len() > MAX_POLYGON_VERTICES {
            return Err(PlanError::invalid(
                field,
                format!("has more than {MAX_POLYGON_VERTICES} vertices"),
            ));
        }
        if vertices.len() < 3 {
            return Err(PlanError::invalid(
                field,
                "needs at least 3 distinct vertices",
            ));
        }
        let area = doubled_area(&vertices);
        if area == 0.0 {
            return Err(PlanError::invalid(field, "encloses no area"));
        }
        let n = vertices.len();
        let edge = |k: usize| (vertices[k], vertices[(k + 1) % n]);
        // Adjacent edges share a vertex; going straight back along the first folds.
        for i in 0..n {
            let (j, (far, shared), near) = (i + 1, edge(i), vertices[(i + 2) % n]);
            if cross(&shared, &far, &near) == 0.0 && (far - shared).dot(&(near - shared)) > 0.0 {
                let (i, j) = if j == n { (0, n - 1) } else { (i, j) };
                return Err(PlanError::invalid(
                    field,
                    format!("edges {i} and {j} fold back onto each other"),
                ));
            }
        }
        // Edges apart in x never meet: swept in order of their west ends, each edge is
        // compared only with those that begin before it ends (the admitted 1000-vertex rings
        // are checked in far fewer than the n²/2 pairs).
        let west = |k: usize| {
            let (a, b) = edge(k);
            a.x.min(b.x)
        };
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_unstable_by(|&p, &q| west(p).total_cmp(&west(q)));
        for (rank, &i) in order.iter().enumerate() {
            let (a, b) = edge(i);
            let east = a.x.max(b.x);
            for &j in order[rank + 1..].iter().take_while(|&&j| west(j) <= east) {
                let adjacent = (i + 1) % n == j || (j + 1) % n == i;
                let (c, d) = edge(j);
                let apart = a.y.max(b.y) < c.y.min(d.y) || c.y.max(d.y) < a.y.min(b.y);
                if !adjacent && !apart && segments_meet(&a, &b, &c, &d) {
                    let (i, j) = (i.min(j), i.max(j));
                    return Err(PlanError::invalid(
                        field,
                        format!("edges {i} and {j} cross: the polygon must be simple"),
                    ));
                }
            }
        }
        if area < 0.0 {
            vertices.reverse();
        }
        Ok(Polygon::of_ring(vertices, None))
    }

    /// A polygon built by the caller from a ring it knows to be simple and counter-clockwise
    /// (a geographic box's edges), maybe with a box known to lie inside it: no validation
    /// (its cost grows with the square of the vertices).
    pub(crate) fn known_simple(vertices: Vec<Point>, inner: Option<(Point, Point)>) -> Self {
        Polygon::of_ring(vertices, inner)
    }

    fn of_ring(vertices: Vec<Point>, inner: Option<(Point, Point)>) -> Self {
        let lo = vertices.iter().fold(vertices[0], |m, p| m.inf(p));
        let hi = vertices.iter().fold(vertices[0], |m, p| m.sup(p));
        let side = vertices.len().isqrt().clamp(1, MAX_GRID_SIDE);
        let mut polygon = Polygon {
            vertices,
            lo,
            hi,
            side,
            cell_offsets: Vec::new(),
            cell_edges: Vec::new(),
            inner,
        };
        polygon.bucket_edges();
        polygon
    }

    /// Whether the box from `lo` to `hi` lies in the box known to be inside.
    fn inside_inner(&self, lo: &Point, hi: &Point) -> bool {
        self.inner
            .is_some_and(|(a, b)| lo.x >= a.x && lo.y >= a.y && hi.x <= b.x && hi.y <= b.y)
    }

    /// The cells (column and row ranges, inclusive) that the box from `lo` to `hi` covers.
    fn cells_of(&self, lo: &Point, hi: &Point) -> (usize, usize, usize, usize) {
        let span = self.hi - self.lo;
        #[allow(clippy::cast_precision_loss)]
        let n = self.side as f64;
        let cell = |v: f64, from: f64, width: f64| {
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let k = if width > 0.0 {
                ((v - from) / width * n).floor().clamp(0.0, n - 1.0) as usize
            } else {
                0
            };
            k
        };
        (
            cell(lo.x, self.lo.x, span.x),
            cell(hi.x, self.lo.x, span.x),
            cell(lo.y, self.lo.y, span.y),
            cell(hi.y, self.lo.y, span.y),
        )
    }

    /// Files each edge in every cell its box covers (counting sort: two passes).
    fn bucket_edges(&mut self) {
        let n = self.vertices.len();
        let boxes: Vec<_> = (0..n)
            .map(|k| {
                let (a, b) = (self.vertices[k], self.vertices[(k + 1) % n]);
                self.cells_of(&a.inf(&b), &a.sup(&b))
            })
            .collect();
        let mut offsets = vec![0; self.side * self.side + 1];
        for &(x0, x1, y0, y1) in &boxes {
            for y in y0..=y1 {
                for x in x0..=x1 {
                    offsets[y * self.side + x + 1] += 1;
                }
            }
        }
        for k in 0..self.side * self.side {
            offsets[k + 1] += offsets[k];
        }
        let mut filled = offsets.clone();
        let mut edges = vec![0; offsets[self.side * self.side]];
        for (k, &(x0, x1, y0, y1)) in boxes.iter().enumerate() {
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let cell = y * self.side + x;
                    #[allow(clippy::cast_possible_truncation)]
                    let edge = k as u32;
                    edges[filled[cell]] = edge;
                    filled[cell] += 1;
                }
            }
        }
        self.cell_offsets = offsets;
        self.cell_edges = edges;
    }

    /// Calls `visit` with every edge (perhaps more than once) whose cell meets the box from
    /// `lo` to `hi`, until it answers `false`; answers whether it never did.
    fn all_edges_near(
        &self,
        lo: &Point,
        hi: &Point,
        mut visit: impl FnMut(Point, Point) -> bool,
    ) -> bool {
        self.all_edge_indices_near(lo, hi, |k| {
            visit(
                self.vertices[k],
                self.vertices[(k + 1) % self.vertices.len()],
            )
        })
    }

    /// As [`Polygon::all_edges_near`], with each edge's index (edge `k` runs from vertex `k`).
    fn all_edge_indices_near(
        &self,
        lo: &Point,
        hi: &Point,
        mut visit: impl FnMut(usize) -> bool,
    ) -> bool {
        if hi.x < self.lo.x || hi.y < self.lo.y || lo.x > self.hi.x || lo.y > self.hi.y {
            return true;
        }
        let (x0, x1, y0, y1) = self.cells_of(lo, hi);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let cell = y * self.side + x;
                for &k in &self.cell_edges[self.cell_offsets[cell]..self.cell_offsets[cell + 1]] {
                    if !visit(k as usize) {
                        return false;
                    }
                }
            }
        }
        true
    }

    /// Whether vertex `k` juts into the polygon (its interior angle exceeds a half turn):
    /// the only corners a shortest path inside bends round.
    fn is_reflex(&self, k: usize) -> bool {
        let n = self.vertices.len();
        let (prev, here, next) = (
            self.vertices[(k + n - 1) % n],
            self.vertices[k],
            self.vertices[(k + 1) % n],
        );
        cross(&prev, &here, &next) < 0.0
    }

    /// Every reflex vertex.
    #[must_use]
    pub fn reflex_vertices(&self) -> Vec<Point> {
        (0..self.vertices.len())
            .filter(|&k| self.is_reflex(k))
            .map(|k| self.vertices[k])
            .collect()
    }

    /// Every convex vertex: the corners a shortest path outside bends round.
    #[must_use]
    pub fn convex_vertices(&self) -> Vec<Point> {
        (0..self.vertices.len())
            .filter(|&k| !self.is_reflex(k))
            .map(|k| self.vertices[k])
            .collect()
    }

    /// The reflex vertices a continuous `path` must go round where it leaves the polygon
    /// or comes within `margin` of an edge: for each stretch between two edges it meets,
    /// those on the shorter run of boundary between them, and the reflex ends of edges it
    /// comes too near.
    #[must_use]
    pub fn corners_in_the_way(&self, path: &[PathElement], margin: f64) -> Vec<Point> {
        let n = self.vertices.len();
        let mut met: Vec<(f64, usize)> = Vec::new();
        let mut corners: Vec<usize> = Vec::new();
        let mut along = 0.0;
        let reach = nalgebra::Vector2::repeat(margin.max(0.0) + ON_BOUNDARY_M);
        for element in path {
            let (lo, hi) = element.bounding_box();
            let mut meetings = Vec::new();
            self.all_edge_indices_near(&(lo - reach), &(hi + reach), |k| {
                let (a, b) = (self.vertices[k], self.vertices[(k + 1) % n]);
                meetings.clear();
                element.meetings_with_segment(&a, &b, &mut meetings);
                met.extend(meetings.iter().map(|s| (along + s, k)));
                if margin > 0.0 && element.distance_to_segment(&a, &b) < margin {
                    corners.extend([k, (k + 1) % n]);
                }
                true
            });
            along += element.length();
        }
        met.sort_by(|a, b| a.0.total_cmp(&b.0));
        met.dedup_by_key(|m| m.1);
        for pair in met.windows(2) {
            let (i, j) = (pair[0].1, pair[1].1);
            let forward = (j + n - i) % n;
            let run = if forward <= n - forward {
                (1..=forward).map(|d| (i + d) % n).collect::<Vec<_>>()
            } else {
                (1..=n - forward).map(|d| (j + d) % n).collect()
            };
            corners.extend(run);
        }
        corners.sort_unstable();
        corners.dedup();
        corners
            .into_iter()
            .filter(|&k| self.is_reflex(k))
            .map(|k| self.vertices[k])
            .collect()
    }

    /// The vertices, counter-clockwise.
    #[must_use]
    pub fn vertices(&self) -> &[Point] {
        &self.vertices
    }

    /// The corners (lowest, highest) of the box holding the polygon.
    #[must_use]
    pub fn bounding_box(&self) -> (Point, Point) {
        (self.lo, self.hi)
    }

    fn edges(&self) -> impl Iterator<Item = (Point, Point)> + '_ {
        let n = self.vertices.len();
        (0..n).map(move |k| (self.vertices[k], self.vertices[(k + 1) % n]))
    }

    /// Whether `p` is inside or on the boundary.
    #[must_use]
    pub fn contains(&self, p: &Point) -> bool {
        if self.inside_inner(p, p) {
            return true;
        }
        let slack = ON_BOUNDARY_M;
        if p.x < self.lo.x - slack
            || p.y < self.lo.y - slack
            || p.x > self.hi.x + slack
            || p.y > self.hi.y + slack
        {
            return false;
        }
        let reach = nalgebra::Vector2::repeat(slack);
        if !self.all_edges_near(&(p - reach), &(p + reach), |a, b| {
            segment_point_distance(&a, &b, p) > slack
        }) {
            return true;
        }
        // A ray east from `p` crosses the boundary an odd number of times from inside: the
        // edges crossing it are read from the cells of `p`'s row east of it, each counted in
        // the cell where it crosses (an edge is filed in every cell its box covers).
        let (column, _, row, _) = self.cells_of(p, p);
        let n = self.vertices.len();
        let mut inside = false;
        for x in column..self.side {
            let cell = row * self.side + x;
            for &k in &self.cell_edges[self.cell_offsets[cell]..self.cell_offsets[cell + 1]] {
                let (a, b) = (
                    self.vertices[k as usize],
                    self.vertices[(k as usize + 1) % n],
                );
                if (a.y > p.y) == (b.y > p.y) {
                    continue;
                }
                let crossing = Point::new(a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y), p.y);
                if p.x < crossing.x && self.cells_of(&crossing, &crossing).0 == x {
                    inside = !inside;
                }
            }
        }
        inside
    }

    /// Distance from `p` to the nearest edge.
    #[must_use]
    pub fn boundary_distance(&self, p: &Point) -> f64 {
        self.nearest_boundary_point(p).1
    }

    /// The boundary's point nearest to `p`, and its distance.
    #[must_use]
    pub fn nearest_boundary_point(&self, p: &Point) -> (Point, f64) {
        self.edges()
            .map(|(a, b)| {
                let q = closest_on_segment(&a, &b, p);
                (q, (p - q).norm())
            })
            .fold((self.vertices[0], f64::INFINITY), |best, here| {
                if here.1 < best.1 { here } else { best }
            })
    }

    /// Whether `p` is inside, at least `margin` from every edge when `margin` is positive.
    #[must_use]
    pub fn holds_point(&self, p: &Point, margin: f64) -> bool {
        self.contains(p) && (margin <= 0.0 || self.boundary_distance(p) >= margin)
    }

    /// Whether `p` is outside (the boundary counts as inside), at least `margin` from every
    /// edge when `margin` is positive.
    #[must_use]
    pub fn clear_of_point(&self, p: &Point, margin: f64) -> bool {
        !self.contains(p) && (margin <= 0.0 || self.boundary_distance(p) >= margin)
    }

    /// Whether the whole of a continuous `path` is inside (touching the boundary counts as
    /// inside) and, when `margin` is positive, at least `margin` from every edge: each
    /// element starts where the one before, held, ended.
    #[must_use]
    pub fn holds_path(&self, path: &[PathElement], margin: f64) -> bool {
        path.first()
            .is_none_or(|first| self.holds_point(&first.start(), margin))
            && path.iter().all(|e| self.keeps_inside(e, margin))
    }

    /// Whether `element`, starting inside (and `margin` from the edges, when positive), stays
    /// so all along.
    #[must_use]
    pub fn keeps_inside(&self, element: &PathElement, margin: f64) -> bool {
        self.keeps_to(element, margin, Side::Inside)
    }

    /// Whether `element`, starting outside (and `margin` from the edges, when positive),
    /// stays so all along (touching the boundary at a point is not entering).
    #[must_use]
    pub fn keeps_outside(&self, element: &PathElement, margin: f64) -> bool {
        self.keeps_to(element, margin, Side::Outside)
    }

    /// Whether `element` never enters the open interior: it may run along the boundary, as
    /// the exact shortest way round a polygon does.
    #[must_use]
    pub fn stays_out_of_interior(&self, element: &PathElement) -> bool {
        self.keeps_to(element, 0.0, Side::OutsideOrOnBoundary)
    }

    /// Whether `p` is inside or within `reach` of the boundary.
    #[must_use]
    pub fn within(&self, p: &Point, reach: f64) -> bool {
        self.contains(p) || self.boundary_distance(p) <= reach
    }

    /// How far along `element` it first comes within `reach` of the polygon, inside it
    /// included, to a millimetre; `None` when it never does.
    #[must_use]
    pub fn first_within(&self, element: &PathElement, reach: f64) -> Option<f64> {
        if self.within(&element.start(), reach) {
            return Some(0.0);
        }
        // Not starting near, it comes near only by nearing an edge: the prefix that does
        // grows with its length, so its shortest length is bisected.
        if !self.comes_within(element, reach) {
            return None;
        }
        let (mut short, mut long) = (0.0, element.length());
        while long - short > FIRST_WITHIN_PRECISION_M {
            let middle = f64::midpoint(short, long);
            if self.comes_within(&element.split_at(middle).0, reach) {
                long = middle;
            } else {
                short = middle;
            }
        }
        Some(long)
    }

    /// Whether `element` comes within `reach` of an edge.
    fn comes_within(&self, element: &PathElement, reach: f64) -> bool {
        let (lo, hi) = element.bounding_box();
        let slack = nalgebra::Vector2::repeat(reach.max(0.0) + ON_BOUNDARY_M);
        !self.all_edges_near(&(lo - slack), &(hi + slack), |a, b| {
            element.distance_to_segment(&a, &b) > reach
        })
    }

    /// Whether the whole of a continuous `path` stays outside, `margin` from the edges when
    /// positive.
    #[must_use]
    pub fn clear_of_path(&self, path: &[PathElement], margin: f64) -> bool {
        path.first()
            .is_none_or(|first| self.clear_of_point(&first.start(), margin))
            && path.iter().all(|e| self.keeps_outside(e, margin))
    }

    /// Whether `element`, starting on `side` (`margin` from the edges when positive), stays
    /// on it.
    fn keeps_to(&self, element: &PathElement, margin: f64, side: Side) -> bool {
        let inside = side == Side::Inside;
        let (lo, hi) = element.bounding_box();
        let reach = nalgebra::Vector2::repeat(margin.max(0.0) + ON_BOUNDARY_M);
        let (lo, hi) = (lo - reach, hi + reach);
        if inside && self.inside_inner(&lo, &hi) {
            return true;
        }
        let near_box = |a: &Point, b: &Point| {
            a.x.max(b.x) >= lo.x
                && a.x.min(b.x) <= hi.x
                && a.y.max(b.y) >= lo.y
                && a.y.min(b.y) <= hi.y
        };
        if margin > 0.0 {
            // Never nearer than the margin: never across, so on its start's side.
            return self.all_edges_near(&lo, &hi, |a, b| {
                !near_box(&a, &b) || element.distance_to_segment(&a, &b) >= margin
            });
        }
        // Between two points where it meets the boundary the element is wholly inside or
        // wholly outside: its middle there says which (on the boundary counts as inside,
        // but for a way along the boundary).
        let mut meetings = Vec::new();
        self.all_edges_near(&lo, &hi, |a, b| {
            if near_box(&a, &b) {
                element.meetings_with_segment(&a, &b, &mut meetings);
            }
            true
        });
        if meetings.is_empty() {
            return true;
        }
        meetings.sort_by(f64::total_cmp);
        let length = element.length();
        let mut from = 0.0;
        for to in meetings.into_iter().chain(std::iter::once(length)) {
            if to - from > ON_BOUNDARY_M {
                let middle = element.pose_at(f64::midpoint(from, to)).0;
                let on_its_side = match side {
                    Side::Inside => self.contains(&middle),
                    Side::Outside => !self.contains(&middle),
                    Side::OutsideOrOnBoundary => {
                        !self.contains(&middle) || self.boundary_distance(&middle) <= ON_BOUNDARY_M
                    }
                };
                if !on_its_side {
                    return false;
                }
            }
            from = to.max(from);
        }
        true
    }
}

/// Which side of a polygon's boundary a path is to keep to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KeptTo {
    /// Out of it (a no-fly zone).
    Outside,
    /// In it (an area, the bounds).
    Inside,
}

/// Longest step between the points a path is sampled at to find how deep it goes across a
/// boundary, metres: the depth is then exact to half of it.
const DEPTH_STEP_M: f64 = 0.5;

/// Most points one element is sampled at for a depth before the deepest is looked for again
/// at the step around the deepest (a 400 km leg at 0.5 m would be 800 000).
const MAX_DEPTH_SAMPLES: f64 = 2_000.0;

/// The gap between two boxes (0 when they overlap).
fn box_gap(alo: Point, ahi: Point, blo: Point, bhi: Point) -> f64 {
    nalgebra::Vector2::new(
        (blo.x - ahi.x).max(alo.x - bhi.x).max(0.0),
        (blo.y - ahi.y).max(alo.y - bhi.y).max(0.0),
    )
    .norm()
}

impl Polygon {
    /// The signed clearance of `path` from the boundary on side `kept` (negative: the depth on
    /// the wrong side, sampled every half metre), with the element and the distance along it
    /// where it is least; `None` for an empty path. The elements need not join (a moving
    /// zone's relative legs).
    #[must_use]
    pub fn nearest_on_path(&self, path: &[PathElement], kept: KeptTo) -> Option<(f64, usize, f64)> {
        let (lo, hi) = self.bounding_box();
        // The boxes' gap bounds the distance from below: elements are looked at nearest box
        // first, and once the nearest found is nearer than the next box, the rest are too far.
        // Inside an area the nearest edge may be across the box, so only a zone kept out of
        // is ordered and cut off so.
        let mut order: Vec<(f64, usize)> = path
            .iter()
            .enumerate()
            .map(|(k, e)| {
                let (elo, ehi) = e.bounding_box();
                let gap = match kept {
                    KeptTo::Outside => box_gap(elo, ehi, lo, hi),
                    KeptTo::Inside => 0.0,
                };
                (gap, k)
            })
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut best: Option<(f64, usize, f64)> = None;
        for (gap, k) in order {
            if best.is_some_and(|(d, _, _)| gap >= d) {
                break;
            }
            let element = &path[k];
            let (elo, ehi) = element.bounding_box();
            for (a, b) in self.edges() {
                if best.is_some_and(|(d, _, _)| box_gap(elo, ehi, a.inf(&b), a.sup(&b)) >= d) {
                    continue;
                }
                let (d, along) = element.closest_to_segment(&a, &b);
                if best.is_none_or(|(kept, _, _)| d < kept) {
                    best = Some((d, k, along));
                }
            }
        }
        let (distance, element, along) = best?;
        let wrong_side = |p: &Point| match kept {
            KeptTo::Outside => self.contains(p) && self.boundary_distance(p) > 0.0,
            KeptTo::Inside => !self.contains(p),
        };
        // Only an element that starts on the wrong side or crosses over is sampled for depth;
        // one whose box is apart from the polygon's does neither, nor is one inside the
        // polygon's known inner box outside it.
        let crossing: Vec<usize> = (0..path.len())
            .filter(|&k| {
                let e = &path[k];
                let (elo, ehi) = e.bounding_box();
                let settled = match kept {
                    KeptTo::Outside => box_gap(elo, ehi, lo, hi) > 0.0,
                    KeptTo::Inside => self.inside_inner(&elo, &ehi),
                };
                !settled
                    && (wrong_side(&e.start())
                        || match kept {
                            KeptTo::Outside => !self.stays_out_of_interior(e),
                            KeptTo::Inside => !self.keeps_inside(e, 0.0),
                        })
            })
            .collect();
        if crossing.is_empty() {
            return Some((distance, element, along));
        }
        self.deepest(path, &crossing, &wrong_side)
            .or(Some((0.0, element, along)))
    }

    /// The deepest point of elements `crossing` of `path` on the wrong side of the boundary,
    /// sampled, as a negative clearance with its element and distance along it.
    fn deepest(
        &self,
        path: &[PathElement],
        crossing: &[usize],
        wrong_side: &impl Fn(&Point) -> bool,
    ) -> Option<(f64, usize, f64)> {
        let mut deepest: Option<(f64, usize, f64)> = None;
        let sample = |deepest: &mut Option<(f64, usize, f64)>, k: usize, along: f64| {
            let p = path[k].pose_at(along).0;
            if wrong_side(&p) {
                let depth = self.boundary_distance(&p);
                if deepest.is_none_or(|(c, _, _)| -depth < c) {
                    *deepest = Some((-depth, k, along));
                }
            }
        };
        for &k in crossing {
            let length = path[k].length();
            let steps = (length / DEPTH_STEP_M).ceil().clamp(1.0, MAX_DEPTH_SAMPLES);
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            for j in 0..=steps as usize {
                #[allow(clippy::cast_precision_loss)]
                sample(&mut deepest, k, length * j as f64 / steps);
            }
        }
        // A long element's samples are further apart than the step: the deepest is looked
        // for again at the step around the deepest sample.
        if let Some((_, k, along)) = deepest {
            let length = path[k].length();
            let coarse = length / (length / DEPTH_STEP_M).ceil().clamp(1.0, MAX_DEPTH_SAMPLES);
            if coarse > DEPTH_STEP_M {
                let (from, to) = ((along - coarse).max(0.0), (along + coarse).min(length));
                let steps = ((to - from) / DEPTH_STEP_M).ceil().max(1.0);
                #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                for j in 0..=steps as usize {
                    #[allow(clippy::cast_precision_loss)]
                    sample(&mut deepest, k, from + (to - from) * j as f64 / steps);
                }
            }
        }
        deepest
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::path::TurnDirection;

    fn pts(v: &[(f64, f64)]) -> Vec<Point> {
        v.iter().map(|&(x, y)| Point::new(x, y)).collect()
    }

    /// Whether `polygon` holds the one `element` (as a path of it).
    fn held(polygon: &Polygon, element: &PathElement, margin: f64) -> bool {
        polygon.holds_path(std::slice::from_ref(element), margin)
    }

    /// An L: the unit square's quarter at the top right is cut out.
    fn ell() -> Polygon {
        Polygon::new(
            "p",
            &pts(&[
                (0.0, 0.0),
                (2.0, 0.0),
                (2.0, 1.0),
                (1.0, 1.0),
                (1.0, 2.0),
                (0.0, 2.0),
            ]),
        )
        .unwrap()
    }

    /// Whether `ring` (distinct, unclosed) is simple by its definition: every pair of edges
    /// looked at, those sharing a vertex only for going straight back.
    fn simple_by_every_pair(ring: &[Point]) -> bool {
        let n = ring.len();
        let edge = |k: usize| (ring[k], ring[(k + 1) % n]);
        (0..n).all(|i| {
            (i + 1..n).all(|j| {
                let ((a, b), (c, d)) = (edge(i), edge(j));
                if j == i + 1 || (i == 0 && j == n - 1) {
                    let (far, shared, near) = if j == i + 1 { (a, b, d) } else { (b, a, c) };
                    cross(&shared, &far, &near) != 0.0
                        || (far - shared).dot(&(near - shared)) <= 0.0
                } else {
                    !segments_meet(&a, &b, &c, &d)
                }
            })
        })
    }

    proptest::proptest! {
        /// The sweep refuses a ring exactly when some pair of its edges crosses or folds: on
        /// small grids, where crossings, touchings and collinear edges are common.
        #[test]
        fn a_ring_is_refused_exactly_when_two_edges_meet(
            raw in proptest::collection::vec((0..6i32, 0..6i32), 3..11),
        ) {
            let mut ring: Vec<Point> =
                raw.iter().map(|&(x, y)| Point::new(f64::from(x), f64::from(y))).collect();
            ring.dedup();
            if ring.len() > 1 && ring.first() == ring.last() {
                ring.pop();
            }
            let expected = ring.len() >= 3
                && doubled_area(&ring) != 0.0
                && simple_by_every_pair(&ring);
            proptest::prop_assert_eq!(Polygon::new("p", &ring).is_ok(), expected, "{:?}", ring);
        }
    }

    proptest::proptest! {
        /// Where an element first comes within reach of the L agrees with sampling it every
        /// thousandth of its length: the first sample within reach is at or just past it, and
        /// no sample before it is within reach.
        #[test]
        fn first_within_reach_is_the_first_sample_within_it(
            (cx, cy, radius) in (-2.0..4.0f64, -2.0..4.0f64, 0.5..4.0f64),
            (from, sweep, left) in (-3.2..3.2f64, 0.05..6.2f64, proptest::bool::ANY),
            reach in 0.0..0.8f64,
            as_line in proptest::bool::ANY,
        ) {
            let element = crate::model::path::tests::on_circle(
                Point::new(cx, cy), radius, (from, sweep, left), as_line,
            );
            let l = ell();
            let within = |p: &Point| l.contains(p) || l.boundary_distance(p) <= reach;
            let samples = 1000;
            let gap = element.length() / f64::from(samples);
            let sampled = (0..=samples)
                .map(|i| element.length() * f64::from(i) / f64::from(samples))
                .find(|s| within(&element.pose_at(*s).0));
            match (l.first_within(&element, reach), sampled) {
                (Some(first), Some(s)) => {
                    proptest::prop_assert!(first <= s + 1e-3, "{first} after the sample {s}");
                    proptest::prop_assert!(s <= first + gap + 1e-3, "{first} long before {s}");
                }
                // A brush shorter than the samples' gap may fall between two of them.
                (Some(first), None) => {
                    let p = element.pose_at(first).0;
                    proptest::prop_assert!(l.boundary_distance(&p) <= reach + 1e-3, "{first}");
                }
                (None, s) => proptest::prop_assert!(s.is_none(), "missed the sample {s:?}"),
            }
        }
    }

    proptest::proptest! {
        /// Containment read from the edge grid agrees with a ray crossing every edge, on a
        /// wavy ring of hundreds of vertices.
        #[test]
        fn containment_from_the_grid_is_the_plain_ray_count(
            waves in 3.0..40.0f64,
            depth in 0.0..0.4f64,
            vertices in 3usize..600,
            points in proptest::collection::vec((-1.6..1.6f64, -1.6..1.6f64), 50),
        ) {
            #[allow(clippy::cast_precision_loss)]
            let ring: Vec<Point> = (0..vertices)
                .map(|i| {
                    let b = std::f64::consts::TAU * i as f64 / vertices as f64;
                    let r = 1.0 + depth * (waves * b).sin();
                    Point::new(r * b.cos(), r * b.sin())
                })
                .collect();
            let Ok(polygon) = Polygon::new("p", &ring) else { return Ok(()) };
            for (x, y) in points {
                let p = Point::new(x, y);
                let mut crossings = false;
                for k in 0..ring.len() {
                    let (a, b) = (ring[k], ring[(k + 1) % ring.len()]);
                    if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y) {
                        crossings = !crossings;
                    }
                }
                let on_edge = polygon.boundary_distance(&p) <= ON_BOUNDARY_M;
                proptest::prop_assert_eq!(polygon.contains(&p), crossings || on_edge, "{}", p);
            }
            for v in &ring {
                proptest::prop_assert!(polygon.contains(v));
            }
        }
    }

    #[test]
    fn rings_are_validated_and_made_counter_clockwise() {
        let clockwise = pts(&[(0.0, 0.0), (0.0, 1.0), (1.0, 1.0), (1.0, 0.0), (0.0, 0.0)]);
        let p = Polygon::new("zone", &clockwise).unwrap();
        assert_eq!(p.vertices().len(), 4, "the closing vertex is dropped");
        assert!(doubled_area(p.vertices()) > 0.0);
        let refusal = |ring: &[(f64, f64)]| Polygon::new("zone", &pts(ring)).unwrap_err();
        let field = |e: PlanError| match e {
            PlanError::InvalidInput { field, .. } => field,
            other => panic!("{other:?}"),
        };
        assert_eq!(
            field(refusal(&[(0.0, 0.0), (1.0, 0.0), (0.0, 0.0)])),
            "zone"
        );
        assert_eq!(
            field(refusal(&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)])),
            "zone"
        );
        assert_eq!(
            field(refusal(&[(0.0, 0.0), (f64::NAN, 0.0), (0.0, 1.0)])),
            "zone[1]"
        );
        // A bow tie crosses itself; a spike folds back along an edge.
        let bow_tie = refusal(&[(0.0, 0.0), (2.0, 2.0), (2.0, 0.0), (0.0, 1.0)]);
        assert!(bow_tie.to_string().contains("simple"), "{bow_tie}");
        let spike = refusal(&[(0.0, 0.0), (2.0, 0.0), (1.0, 0.0), (1.0, 1.0)]);
        assert_eq!(field(spike), "zone");
    }

    #[test]
    fn containment_is_inclusive_and_sees_the_notch() {
        let p = ell();
        for (x, y) in [(0.5, 0.5), (0.0, 0.0), (2.0, 1.0), (1.0, 1.5), (0.5, 2.0)] {
            assert!(p.contains(&Point::new(x, y)), "({x}, {y})");
        }
        for (x, y) in [
            (1.5, 1.5),
            (-0.1, 0.5),
            (2.5, 0.5),
            (1.0 + 1e-3, 1.0 + 1e-3),
        ] {
            assert!(!p.contains(&Point::new(x, y)), "({x}, {y})");
        }
    }

    #[test]
    fn lines_and_arcs_are_held_unless_they_cut_the_notch() {
        let p = ell();
        let line = |a: (f64, f64), b: (f64, f64)| PathElement::Line {
            start: Point::new(a.0, a.1),
            end: Point::new(b.0, b.1),
        };
        assert!(
            held(&p, &line((0.0, 0.0), (2.0, 0.0)), 0.0),
            "along an edge"
        );
        assert!(held(&p, &line((0.5, 0.5), (1.5, 0.5)), 0.0));
        // Both ends inside, the middle across the notch.
        assert!(!held(&p, &line((1.5, 0.9), (0.9, 1.5)), 0.0));
        assert!(
            !held(&p, &line((0.5, 0.5), (1.5, 0.5)), 0.6),
            "within the margin"
        );
        assert!(held(&p, &line((0.5, 0.5), (0.5, 0.6)), 0.4));
        // A quarter arc round (1, 1) from (1.8, 1) to (1, 1.8) lies in the notch; the
        // three-quarter arc the other way round stays in the L.
        let arc = |direction| PathElement::Arc {
            start: Point::new(1.8, 1.0),
            end: Point::new(1.0, 1.8),
            center: Point::new(1.0, 1.0),
            radius_m: 0.8,
            direction,
        };
        assert!(!held(&p, &arc(TurnDirection::Left), 0.0));
        // Clockwise it goes round through the L (down to y = 0.2): inside, its ends touching
        // the notch's edges, so never a margin away from them.
        assert!(held(&p, &arc(TurnDirection::Right), 0.0));
        assert!(!held(&p, &arc(TurnDirection::Right), 0.1));
    }
}
