//! A coarse reachability check run before any search: a flood fill over cells that no lethal
//! circle covers entirely. It only ever says "unreachable" when that is certain, so a goal
//! walled off by threats is refused in well under a millisecond instead of by a full search.

use crate::model::geometry::Point;
use crate::model::world::World;

/// Cells per side of the coarse grid, at most.
const CELLS_PER_SIDE: usize = 128;

/// Whether `goal` is reachable from `start` without crossing a lethal circle, as far as a
/// glance tells: no circle stands, or none is on the straight line. `false` says nothing.
#[must_use]
pub fn surely_reaches(world: &World, start: &Point, goal: &Point) -> bool {
    world.circles.is_empty() || world.segment_is_clear(start, goal, 0.0)
}

/// Whether `goal` may be reachable from `start` without crossing a lethal circle. `false` is
/// certain: the cells a lethal-free path passes through are never fully covered, and
/// consecutive ones touch, so an 8-connected fill over uncovered cells finds every such path.
#[must_use]
pub fn may_reach(world: &World, start: &Point, goal: &Point) -> bool {
    if surely_reaches(world, start, goal) {
        return true;
    }
    let (width, height) = world.bounds.size();
    #[allow(clippy::cast_precision_loss)]
    let cell = width.max(height) / CELLS_PER_SIDE as f64;
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let count = |len: f64| ((len / cell).ceil() as usize).clamp(1, CELLS_PER_SIDE);
    let (nx, ny) = (count(width), count(height));
    let origin = world.bounds.min;
    let index = |p: &Point| {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let i = (((p.x - origin.x) / cell).floor().max(0.0) as usize).min(nx - 1);
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let j = (((p.y - origin.y) / cell).floor().max(0.0) as usize).min(ny - 1);
        (i, j)
    };
    let mut covered = vec![false; nx * ny];
    for z in &world.circles {
        // A cell is covered when its four corners are inside one circle (disks are convex).
        let lo = index(&Point::new(
            z.center.x - z.lethal_radius,
            z.center.y - z.lethal_radius,
        ));
        let hi = index(&Point::new(
            z.center.x + z.lethal_radius,
            z.center.y + z.lethal_radius,
        ));
        for j in lo.1..=hi.1 {
            for i in lo.0..=hi.0 {
                #[allow(clippy::cast_precision_loss)]
                let (x0, y0) = (origin.x + i as f64 * cell, origin.y + j as f64 * cell);
                let inside = [
                    (x0, y0),
                    (x0 + cell, y0),
                    (x0, y0 + cell),
                    (x0 + cell, y0 + cell),
                ]
                .iter()
                .all(|&(x, y)| (Point::new(x, y) - z.center).norm() < z.lethal_radius);
                if inside {
                    covered[j * nx + i] = true;
                }
            }
        }
    }
    let (si, sj) = index(start);
    let target = index(goal);
    let mut seen = covered;
    let mut stack = vec![(si, sj)];
    seen[sj * nx + si] = true;
    while let Some((i, j)) = stack.pop() {
        if (i, j) == target {
            return true;
        }
        for dj in -1isize..=1 {
            for di in -1isize..=1 {
                let (Some(a), Some(b)) = (i.checked_add_signed(di), j.checked_add_signed(dj))
                else {
                    continue;
                };
                if a < nx && b < ny && !seen[b * nx + a] {
                    seen[b * nx + a] = true;
                    stack.push((a, b));
                }
            }
        }
    }
    false
}
