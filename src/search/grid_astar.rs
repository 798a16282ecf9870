//! The paper's "traditional A*" baseline: 8-neighbour moves on a lattice of `step_m` spacing
//! with a Euclidean heuristic and no heading state, for comparison with the improved A*.
//! Its path gets line-of-sight shortcuts only; a result that is not flyable is refused.

use crate::model::geometry::Point;
use crate::model::world::World;
use crate::search::bounded::{Found, SearchFailure, astar};
use crate::search::problem::{Algorithm, Problem, RouteSearch};
use crate::search::smoothing::Smoother;

/// A lattice node, or one of the two off-lattice endpoints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum GridNode {
    Start,
    Cell(i64, i64),
    Goal,
}

/// The eight lattice moves.
pub const NEIGHBOURS: [(i64, i64); 8] = [
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
    (-1, 0),
    (-1, -1),
    (0, -1),
    (1, -1),
];

/// The grid baseline as a route search.
#[derive(Debug, Clone, Copy)]
pub struct GridAstar;

impl RouteSearch for GridAstar {
    fn algorithm(&self) -> Algorithm {
        Algorithm::GridAstar
    }

    fn search(
        &self,
        world: &World,
        problem: &Problem,
    ) -> Result<(Vec<Point>, usize), SearchFailure> {
        search_grid(world, problem)
    }
}

/// Runs the grid A* and shortcuts its path. Returns the waypoints (not yet checked for
/// flyability) and the nodes expanded.
///
/// # Errors
/// The search's failure (exhausted or over budget).
fn search_grid(world: &World, problem: &Problem) -> Result<(Vec<Point>, usize), SearchFailure> {
    let step = world.vehicle.step_m;
    let origin = world.bounds.min;
    let (width, height) = world.bounds.size();
    #[allow(clippy::cast_possible_truncation)]
    let (nx, ny) = (
        (width / step).floor() as i64,
        (height / step).floor() as i64,
    );
    #[allow(clippy::cast_precision_loss)]
    let point_of = |node: GridNode| match node {
        GridNode::Start => problem.start,
        GridNode::Goal => problem.goal,
        GridNode::Cell(i, j) => Point::new(origin.x + i as f64 * step, origin.y + j as f64 * step),
    };
    // The lattice corners of the cell holding `p`: where the endpoints join the lattice.
    let corners = |p: &Point| {
        #[allow(clippy::cast_possible_truncation)]
        let (i, j) = (
            ((p.x - origin.x) / step).floor() as i64,
            ((p.y - origin.y) / step).floor() as i64,
        );
        [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)]
            .into_iter()
            .filter(|&(a, b)| (0..=nx).contains(&a) && (0..=ny).contains(&b))
    };
    let goal_corners: Vec<(i64, i64)> = corners(&problem.goal).collect();
    let weight = problem.exposure_weight;
    let leg = |a: GridNode, b: GridNode| {
        let (pa, pb) = (point_of(a), point_of(b));
        world.segment_is_clear(&pa, &pb, 0.0).then(|| {
            (
                b,
                (pb - pa).norm() + weight * world.exposure_length(&pa, &pb),
            )
        })
    };
    let successors = |node: &GridNode| -> Vec<(GridNode, f64)> {
        let node = *node;
        let mut out = Vec::with_capacity(9);
        match node {
            GridNode::Start => {
                out.extend(leg(node, GridNode::Goal));
                out.extend(
                    corners(&problem.start).filter_map(|(i, j)| leg(node, GridNode::Cell(i, j))),
                );
            }
            GridNode::Cell(i, j) => {
                if goal_corners.contains(&(i, j)) {
                    out.extend(leg(node, GridNode::Goal));
                }
                out.extend(
                    NEIGHBOURS
                        .iter()
                        .map(|(di, dj)| (i + di, j + dj))
                        .filter(|(a, b)| (0..=nx).contains(a) && (0..=ny).contains(b))
                        .filter_map(|(a, b)| leg(node, GridNode::Cell(a, b))),
                );
            }
            GridNode::Goal => {}
        }
        out
    };
    let Found { path, expanded, .. } = astar(
        GridNode::Start,
        |n| *n,
        successors,
        |n| (problem.goal - point_of(*n)).norm(),
        |n| *n == GridNode::Goal,
        &problem.limits,
    )?;
    let raw: Vec<Point> = path.into_iter().map(point_of).collect();
    let mut smoother = Smoother::new(world, problem);
    smoother.exposure_weight = weight;
    let keep = smoother.shortcut_mask(&raw);
    let route = raw
        .into_iter()
        .zip(keep)
        .filter_map(|(p, k)| k.then_some(p))
        .collect();
    Ok((route, expanded))
}
