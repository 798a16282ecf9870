//! Objects by where and when they can be ([`SpaceTimeIndex`]): each filed on a grid by the box
//! it sweeps while it exists, each bucket in the order they begin, so that a query of a box
//! and a span of time meets only those near it then. Moving and windowed zones, slabs of
//! moving threats and other aircraft's pieces are filed so.

use super::index::ThreatIndex;
use crate::model::geometry::Point;
use nalgebra::Vector2;

/// Moving and windowed zones, or other aircraft's pieces, by where and when they can be, so
/// that a check of a leg looks only at those near it that exist while it is flown (an
/// airspace's aircraft are a hundred thousand pieces, each a kilometre for a minute or two):
/// each with a bounded window filed on a spatial grid by the box it sweeps during its window,
/// each bucket in the order they begin, the others (moving for ever) in a list of their own,
/// looked at by every query.
#[derive(Debug, Clone, Default)]
pub struct SpaceTimeIndex {
    grid: Option<ThreatIndex>,
    /// Per filed item, in the order they begin: its place among the items, what it sweeps
    /// and the grid cell of its box's least corner.
    filed: Vec<Filed>,
    everywhere: Vec<usize>,
    /// Fastest filed zone, metres per second: how far past its box a zone can be when a
    /// query widens its window by some lead.
    pub(super) fastest_mps: f64,
    /// Longest window of a filed item, seconds (infinite when one has no bound).
    longest_s: f64,
    /// When the item of each of the grid's entries begins, entry by entry: a bucket's span
    /// of it is sorted, so a query finds the items of its span by bisection.
    begins: Vec<f64>,
}

/// What an index files: the box an object sweeps while it exists, when that is, and how fast
/// it moves (a moving object that exists for ever sweeps no bounded box: every query is
/// offered it).
#[derive(Debug, Clone, Copy)]
pub(super) struct Swept {
    pub lo: Point,
    pub hi: Point,
    pub from: f64,
    pub until: f64,
    pub speed_mps: f64,
}

impl Swept {
    /// Whether it meets the box from `lo` to `hi` at some time in `[t1, t2]` (by box and
    /// window).
    pub(super) fn meets(&self, lo: Point, hi: Point, (t1, t2): (f64, f64)) -> bool {
        self.from <= t2
            && t1 <= self.until
            && self.lo.x <= hi.x
            && lo.x <= self.hi.x
            && self.lo.y <= hi.y
            && lo.y <= self.hi.y
    }
}

#[derive(Debug, Clone)]
struct Filed {
    item: usize,
    swept: Swept,
    first_cell: (usize, usize),
}

impl SpaceTimeIndex {
    /// The index of `items`, each known by its place in the sequence.
    pub(super) fn new(items: impl IntoIterator<Item = Swept>) -> Self {
        let mut index = SpaceTimeIndex::default();
        let mut bounded = Vec::new();
        for (item, swept) in items.into_iter().enumerate() {
            if !(swept.from.is_finite() && swept.until.is_finite()) && swept.speed_mps > 0.0 {
                index.everywhere.push(item);
                continue;
            }
            index.fastest_mps = index.fastest_mps.max(swept.speed_mps);
            bounded.push((item, swept));
        }
        // Filed by when they begin, each bucket lists them so (its ids increase): a query
        // looks only at those that begin late enough to last into its span. (Sorted by key
        // and place, a tenth of the items' size: there are a hundred thousand of them.)
        let mut order: Vec<(f64, usize)> = bounded
            .iter()
            .enumerate()
            .map(|(k, (_, swept))| (swept.from, k))
            .collect();
        order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let mut filed: Vec<Filed> = order
            .into_iter()
            .map(|(_, k)| Filed {
                item: bounded[k].0,
                swept: bounded[k].1,
                first_cell: (0, 0),
            })
            .collect();
        index.longest_s = filed
            .iter()
            .map(|f| {
                let (from, until) = (f.swept.from, f.swept.until);
                if from.is_finite() && until.is_finite() {
                    until - from
                } else {
                    f64::INFINITY
                }
            })
            .fold(0.0, f64::max);
        if let Some(first) = filed.first() {
            let (mut lo, mut hi) = (first.swept.lo, first.swept.hi);
            for f in &filed {
                lo = lo.inf(&f.swept.lo);
                hi = hi.sup(&f.swept.hi);
            }
            let boxes: Vec<(Point, Point)> =
                filed.iter().map(|f| (f.swept.lo, f.swept.hi)).collect();
            let grid = ThreatIndex::new(lo, hi, &boxes);
            for f in &mut filed {
                f.first_cell = grid.cell_of(&f.swept.lo);
            }
            index.begins = grid
                .entries()
                .iter()
                .map(|&id| filed[id as usize].swept.from)
                .collect();
            index.grid = Some(grid);
        }
        index.filed = filed;
        index
    }

    /// About how long a stretch of path one query should cover, metres: a cell of the grid
    /// (unbounded without one).
    pub(super) fn cell_m(&self) -> f64 {
        self.grid
            .as_ref()
            .map_or(f64::INFINITY, ThreatIndex::cell_m)
    }

    /// Calls `visit` with each item that may come within the box from `lo` to `hi` at some
    /// time in `[t1, t2]` widened by `lead` seconds each way, once, until it returns false.
    pub(super) fn for_each_near(
        &self,
        lo: Point,
        hi: Point,
        (t1, t2): (f64, f64),
        lead: f64,
        mut visit: impl FnMut(usize) -> bool,
    ) {
        if !self.everywhere.iter().all(|&i| visit(i)) {
            return;
        }
        let Some(grid) = &self.grid else {
            return;
        };
        let drift = Vector2::repeat(self.fastest_mps * lead);
        let (lo, hi) = (lo - drift, hi + drift);
        let (t1, t2) = (t1 - lead, t2 + lead);
        let ((x0, y0), (x1, y1)) = (grid.cell_of(&lo), grid.cell_of(&hi));
        let earliest = t1 - self.longest_s;
        for cy in y0..=y1 {
            for cx in x0..=x1 {
                let span = grid.bucket_span(cx, cy);
                let begins = &self.begins[span.clone()];
                let begun = if earliest.is_finite() {
                    begins.partition_point(|&from| from < earliest)
                } else {
                    0
                };
                // Few of those begun by then begin before the span ends: a scan finds the
                // last sooner than a second bisection.
                let entries = &grid.entries()[span];
                for (&id, _) in entries[begun..]
                    .iter()
                    .zip(&begins[begun..])
                    .take_while(|&(_, &from)| from <= t2)
                {
                    let f = &self.filed[id as usize];
                    // An item in several cells is offered from the first of them the query
                    // holds.
                    let first = (f.first_cell.0.max(x0), f.first_cell.1.max(y0));
                    let offered = first == (cx, cy) && f.swept.meets(lo, hi, (t1, t2));
                    if offered && !visit(f.item) {
                        return;
                    }
                }
            }
        }
    }
}
