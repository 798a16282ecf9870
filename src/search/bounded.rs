//! A bounded best-first A* shared by the improved A* and the grid baseline, shaped like
//! `pathfinding::astar`: the caller supplies successors, heuristic and goal test, plus a key
//! that merges nodes into closed-set cells (so continuous poses can share a cell and heading bin).

use crate::error::Budget;
use ordered_float::OrderedFloat;
use rustc_hash::FxHashMap;
use serde::{Deserialize, Serialize};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::collections::hash_map::Entry;
use std::hash::Hash;
use std::time::{Duration, Instant};

/// Bounds on one search.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(default)]
pub struct SearchLimits {
    /// Most nodes the search may expand.
    #[cfg_attr(feature = "service", schema(minimum = 1))]
    pub max_expansions: usize,
    /// Most wall time the search may take, milliseconds.
    #[cfg_attr(feature = "service", schema(minimum = 1))]
    pub timeout_ms: u64,
    /// The request's deadline, shared by every search it runs (set when a request is
    /// validated): a search stops at the earlier of it and its own `timeout_ms`.
    #[serde(skip)]
    pub deadline: Option<Instant>,
}

impl SearchLimits {
    /// At most `max_expansions` expansions and `timeout_ms` milliseconds, no deadline yet.
    #[must_use]
    pub fn new(max_expansions: usize, timeout_ms: u64) -> Self {
        SearchLimits {
            max_expansions,
            timeout_ms,
            deadline: None,
        }
    }

    /// These limits with the request's deadline fixed `timeout_ms` from now, unless one is
    /// already set.
    #[must_use]
    pub fn from_now(self) -> Self {
        SearchLimits {
            deadline: self
                .deadline
                .or_else(|| Some(Instant::now() + Duration::from_millis(self.timeout_ms))),
            ..self
        }
    }

    /// These limits with the request's deadline fixed `timeout_ms` after `received` (any
    /// deadline set before is replaced: a stored request is planned again on a new one).
    #[must_use]
    pub fn due_from(self, received: Instant) -> Self {
        SearchLimits {
            deadline: Some(received + Duration::from_millis(self.timeout_ms)),
            ..self
        }
    }

    /// The limits left after `expanded` expansions were spent.
    #[must_use]
    pub fn less(self, expanded: usize) -> Self {
        SearchLimits {
            max_expansions: self.max_expansions.saturating_sub(expanded),
            ..self
        }
    }

    /// Whether the request's deadline has passed.
    #[must_use]
    pub fn past_deadline(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
    }
}

impl Default for SearchLimits {
    /// 500 000 expansions or one second, whichever comes first.
    fn default() -> Self {
        SearchLimits {
            max_expansions: 500_000,
            timeout_ms: 1000,
            deadline: None,
        }
    }
}

/// A path found by [`astar`].
#[derive(Debug, Clone)]
pub struct Found<N> {
    /// Nodes from the start to the goal.
    pub path: Vec<N>,
    /// Total cost.
    pub cost: f64,
    /// Nodes expanded.
    pub expanded: usize,
}

/// Why [`astar`] returned without a path.
#[derive(Debug, Clone, PartialEq)]
pub enum SearchFailure {
    /// Every reachable node was expanded; the goal is not reachable.
    Exhausted {
        /// Nodes expanded.
        expanded: usize,
    },
    /// A limit stopped the search.
    OverBudget {
        /// Which limit.
        limit: Budget,
        /// Nodes expanded.
        expanded: usize,
        /// Time spent, milliseconds.
        elapsed_ms: f64,
    },
}

impl SearchFailure {
    /// Nodes expanded before the search gave up.
    #[must_use]
    pub fn expanded(&self) -> usize {
        match *self {
            SearchFailure::Exhausted { expanded } | SearchFailure::OverBudget { expanded, .. } => {
                expanded
            }
        }
    }
}

/// Finds a least-cost path from `start` to a node satisfying `success`.
///
/// Contracts: edge costs are non-negative and `heuristic` never overestimates the remaining
/// cost, so the first goal popped is optimal among the nodes the closed-set `key` keeps (two
/// nodes with one key are one node: the cheaper one is kept).
///
/// ```
/// use uav_planner::search::bounded::{SearchLimits, astar};
/// // Walk the integers from 1 to 10 in steps of +1 or +3.
/// let found = astar(
///     1i32,
///     |n| *n,
///     |n| vec![(n + 1, 1.0), (n + 3, 1.0)],
///     |n| f64::from((10 - n).max(0)) / 3.0,
///     |n| *n == 10,
///     &SearchLimits::default(),
/// )
/// .unwrap();
/// assert_eq!(found.cost, 3.0);
/// assert_eq!(found.path.first(), Some(&1));
/// ```
///
/// # Errors
/// [`SearchFailure::Exhausted`] when the goal is unreachable, [`SearchFailure::OverBudget`]
/// when a limit is hit first.
pub fn astar<N, K, IN>(
    start: N,
    mut key: impl FnMut(&N) -> K,
    mut successors: impl FnMut(&N) -> IN,
    mut heuristic: impl FnMut(&N) -> f64,
    mut success: impl FnMut(&N) -> bool,
    limits: &SearchLimits,
) -> Result<Found<N>, SearchFailure>
where
    K: Hash + Eq,
    IN: IntoIterator<Item = (N, f64)>,
{
    let began = Instant::now();
    let own = began + Duration::from_millis(limits.timeout_ms);
    let deadline = limits.deadline.map_or(own, |d| d.min(own));
    // Arena of (node, parent, g); the heap holds (f, -g, arena index) so ties prefer depth.
    let mut arena: Vec<(N, usize, f64)> = Vec::new();
    let mut best: FxHashMap<K, f64> = FxHashMap::default();
    let mut open = BinaryHeap::new();
    let h0 = heuristic(&start);
    best.insert(key(&start), 0.0);
    arena.push((start, usize::MAX, 0.0));
    open.push(Reverse((OrderedFloat(h0), OrderedFloat(0.0), 0usize)));
    let mut expanded = 0usize;
    while let Some(Reverse((_, OrderedFloat(neg_g), idx))) = open.pop() {
        let g = -neg_g;
        if success(&arena[idx].0) {
            return Ok(Found {
                path: unwind(arena, idx),
                cost: g,
                expanded,
            });
        }
        if best.get(&key(&arena[idx].0)).is_some_and(|&b| b < g) {
            continue;
        }
        expanded += 1;
        if expanded > limits.max_expansions {
            return Err(over_budget(Budget::Expansions, expanded - 1, began));
        }
        // The clock is read at every expansion (~25 ns against a microsecond for the cheapest
        // one): among 2000 moving threats one expansion takes 15 ms, and checking every 256th
        // overran a 100 ms deadline by seconds.
        if Instant::now() >= deadline {
            return Err(over_budget(Budget::Time, expanded, began));
        }
        for (next, cost) in successors(&arena[idx].0) {
            let ng = g + cost;
            match best.entry(key(&next)) {
                Entry::Occupied(mut e) => {
                    if *e.get() <= ng {
                        continue;
                    }
                    e.insert(ng);
                }
                Entry::Vacant(e) => {
                    e.insert(ng);
                }
            }
            let f = ng + heuristic(&next);
            arena.push((next, idx, ng));
            open.push(Reverse((
                OrderedFloat(f),
                OrderedFloat(-ng),
                arena.len() - 1,
            )));
        }
    }
    Err(SearchFailure::Exhausted { expanded })
}

fn over_budget(limit: Budget, expanded: usize, began: Instant) -> SearchFailure {
    SearchFailure::OverBudget {
        limit,
        expanded,
        elapsed_ms: began.elapsed().as_secs_f64() * 1000.0,
    }
}

fn unwind<N>(mut arena: Vec<(N, usize, f64)>, mut idx: usize) -> Vec<N> {
    let mut order = Vec::new();
    while idx != usize::MAX {
        order.push(idx);
        idx = arena[idx].1;
    }
    let mut slots: Vec<Option<N>> = arena.drain(..).map(|(n, _, _)| Some(n)).collect();
    order
        .into_iter()
        .rev()
        .map(|i| slots[i].take().expect("each node appears once on a path"))
        .collect()
}
