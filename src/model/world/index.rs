//! Uniform-bucket spatial index over the boxes that hold the threats' circles, so that a
//! collision or cost query along a segment only looks at the threats whose box touches the
//! buckets the segment crosses: a world of 1000 threats costs about as much per query as one
//! of 10. It knows boxes, not shapes: the world decides what each box must hold.

use crate::model::geometry::Point;

/// Buckets per side are capped so the index stays small on huge maps with few threats.
const MAX_BUCKETS_PER_SIDE: usize = 256;

/// Threat ids bucketed on a uniform grid over the bounds (compressed-row storage).
#[derive(Debug, Clone)]
pub struct ThreatIndex {
    origin: Point,
    cell: f64,
    nx: usize,
    ny: usize,
    offsets: Vec<u32>,
    ids: Vec<u32>,
}

impl ThreatIndex {
    /// Buckets every box `(min, max)` (its index is its threat's) into each cell it touches,
    /// on a grid over the area from `area_min` to `area_max`; a box outside the area goes
    /// into the edge cells nearest it, so that a box query finds every threat whose box it meets.
    ///
    /// # Panics
    /// With 2³² boxes or more.
    #[must_use]
    pub fn new(area_min: Point, area_max: Point, boxes: &[(Point, Point)]) -> Self {
        let (width, height) = (area_max.x - area_min.x, area_max.y - area_min.y);
        let span = width.max(height);
        // About one box per bucket: a query then meets few buckets and each bucket few zones.
        #[allow(clippy::cast_precision_loss)]
        let mean_side = if boxes.is_empty() {
            span
        } else {
            boxes
                .iter()
                .map(|(lo, hi)| (hi.x - lo.x).max(hi.y - lo.y))
                .sum::<f64>()
                / boxes.len() as f64
        };
        #[allow(clippy::cast_precision_loss)]
        let min_cell = span / MAX_BUCKETS_PER_SIDE as f64;
        let cell = mean_side.clamp(min_cell, span);
        let nx = cells_for(width, cell);
        let ny = cells_for(height, cell);
        let origin = area_min;
        // Counting sort into compressed rows: one pass counts each bucket's boxes, a second
        // files them, with no per-bucket allocation (worlds are rebuilt on every replan).
        let covered = |lo: &Point, hi: &Point| {
            let (x0, y0) = clamp_cell(origin, cell, nx, ny, lo.x, lo.y);
            let (x1, y1) = clamp_cell(origin, cell, nx, ny, hi.x, hi.y);
            (y0..=y1).flat_map(move |cy| (x0..=x1).map(move |cx| cy * nx + cx))
        };
        let mut offsets = vec![0u32; nx * ny + 1];
        for (lo, hi) in boxes {
            for k in covered(lo, hi) {
                offsets[k + 1] += 1;
            }
        }
        for k in 0..nx * ny {
            offsets[k + 1] += offsets[k];
        }
        let mut filled = offsets.clone();
        let mut ids = vec![0u32; offsets[nx * ny] as usize];
        for (id, (lo, hi)) in boxes.iter().enumerate() {
            let id = u32::try_from(id).expect("fewer than 2^32 boxes");
            for k in covered(lo, hi) {
                ids[filled[k] as usize] = id;
                filled[k] += 1;
            }
        }
        ThreatIndex {
            origin,
            cell,
            nx,
            ny,
            offsets,
            ids,
        }
    }

    /// Calls `visit` with the id of every threat that may touch segment `a`–`b` (a threat may be
    /// offered more than once); stops early and returns `false` as soon as `visit` does.
    pub fn for_each_near(
        &self,
        a: &Point,
        b: &Point,
        mut visit: impl FnMut(usize) -> bool,
    ) -> bool {
        let mut visit_bucket = |cx: usize, cy: usize| {
            let k = cy * self.nx + cx;
            let (s, e) = (self.offsets[k] as usize, self.offsets[k + 1] as usize);
            self.ids[s..e].iter().all(|&id| visit(id as usize))
        };
        let (mut cx, mut cy) = clamp_cell(self.origin, self.cell, self.nx, self.ny, a.x, a.y);
        let (ex, ey) = clamp_cell(self.origin, self.cell, self.nx, self.ny, b.x, b.y);
        // Most queries are planning steps inside one bucket.
        if (cx, cy) == (ex, ey) {
            return visit_bucket(cx, cy);
        }
        // Amanatides–Woo traversal of the buckets the segment crosses.
        let d = b - a;
        let axis = |delta: f64, start: f64, origin: f64, c: usize| -> (isize, f64, f64) {
            if delta > 0.0 {
                #[allow(clippy::cast_precision_loss)]
                let boundary = origin + (c + 1) as f64 * self.cell;
                (1, (boundary - start) / delta, self.cell / delta)
            } else if delta < 0.0 {
                #[allow(clippy::cast_precision_loss)]
                let boundary = origin + c as f64 * self.cell;
                (-1, (boundary - start) / delta, -self.cell / delta)
            } else {
                (0, f64::INFINITY, f64::INFINITY)
            }
        };
        let (sx, mut tx, dtx) = axis(d.x, a.x, self.origin.x, cx);
        let (sy, mut ty, dty) = axis(d.y, a.y, self.origin.y, cy);
        loop {
            if !visit_bucket(cx, cy) {
                return false;
            }
            if cx == ex && cy == ey {
                return true;
            }
            if tx < ty {
                if tx > 1.0 {
                    return true;
                }
                tx += dtx;
                cx = cx.saturating_add_signed(sx).min(self.nx - 1);
            } else {
                if ty > 1.0 {
                    return true;
                }
                ty += dty;
                cy = cy.saturating_add_signed(sy).min(self.ny - 1);
            }
        }
    }

    /// Calls `visit` with every threat bucketed in a cell that the box from `min` to `max`
    /// overlaps (a threat may come more than once), until it returns false; returns whether it
    /// never did.
    pub fn for_each_in_box(
        &self,
        min: &Point,
        max: &Point,
        mut visit: impl FnMut(usize) -> bool,
    ) -> bool {
        let ((x0, y0), (x1, y1)) = (self.cell_of(min), self.cell_of(max));
        (y0..=y1)
            .all(|cy| (x0..=x1).all(|cx| self.bucket(cx, cy).iter().all(|&id| visit(id as usize))))
    }

    /// The side of a cell, metres.
    #[must_use]
    pub fn cell_m(&self) -> f64 {
        self.cell
    }

    /// The cell holding `p` (the nearest edge cell for a point outside the grid).
    #[must_use]
    pub fn cell_of(&self, p: &Point) -> (usize, usize) {
        clamp_cell(self.origin, self.cell, self.nx, self.ny, p.x, p.y)
    }

    /// The ids bucketed in cell `(cx, cy)`, in increasing order.
    #[must_use]
    pub fn bucket(&self, cx: usize, cy: usize) -> &[u32] {
        &self.ids[self.bucket_span(cx, cy)]
    }

    /// Where cell `(cx, cy)`'s ids lie in [`ThreatIndex::entries`].
    #[must_use]
    pub fn bucket_span(&self, cx: usize, cy: usize) -> std::ops::Range<usize> {
        let k = cy * self.nx + cx;
        self.offsets[k] as usize..self.offsets[k + 1] as usize
    }

    /// Every bucket's ids, bucket after bucket.
    #[must_use]
    pub fn entries(&self) -> &[u32] {
        &self.ids
    }
}

fn cells_for(length: f64, cell: f64) -> usize {
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let n = (length / cell).ceil() as usize;
    n.clamp(1, MAX_BUCKETS_PER_SIDE)
}

fn clamp_cell(origin: Point, cell: f64, nx: usize, ny: usize, x: f64, y: f64) -> (usize, usize) {
    let to_index = |v: f64, o: f64, n: usize| {
        let i = (v - o) / cell;
        // Truncation is floor for the non-negative values that reach the cast.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let i = if i <= 0.0 { 0 } else { i as usize };
        i.min(n - 1)
    };
    (to_index(x, origin.x, nx), to_index(y, origin.y, ny))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::segment_point_distance;

    #[test]
    fn a_segment_meets_every_zone_it_crosses() {
        // Discs of radius 8 on a 10 × 10 grid.
        let centres: Vec<Point> = (0..100)
            .map(|i| {
                Point::new(
                    f64::from(i % 10) * 100.0 + 37.0,
                    f64::from(i / 10) * 100.0 + 11.0,
                )
            })
            .collect();
        let radius = 8.0;
        let reach = nalgebra::Vector2::new(radius, radius);
        let boxes: Vec<(Point, Point)> = centres.iter().map(|c| (c - reach, c + reach)).collect();
        let index = ThreatIndex::new(Point::new(0.0, 0.0), Point::new(1000.0, 1000.0), &boxes);
        for (a, b) in [
            (Point::new(1.0, 2.0), Point::new(998.0, 971.0)),
            (Point::new(900.0, 10.0), Point::new(20.0, 990.0)),
            (Point::new(500.0, 0.0), Point::new(500.0, 1000.0)),
            (Point::new(3.0, 3.0), Point::new(3.0, 3.0)),
        ] {
            let mut seen = vec![false; centres.len()];
            index.for_each_near(&a, &b, |i| {
                seen[i] = true;
                true
            });
            for (i, c) in centres.iter().enumerate() {
                if segment_point_distance(&a, &b, c) < radius {
                    assert!(seen[i], "zone {i} missed for {a} -> {b}");
                }
            }
        }
    }
}
