//! The moving and windowed threats ([`MovingThreat`]) by place and time ([`ThreatTimes`]):
//! each threat cut into
//! slabs of time over a span, each slab filed by the box its circles sweep then,
//! so that a leg meets only the threats near it while it is flown; a query reaching outside
//! the slabs meets every threat. (Looked through one by one, 2000 threats that move for ever
//! made one search expansion cost 15 ms.)

use super::space_time::{SpaceTimeIndex, Swept};
use super::{Threat, ThreatCircles};
use crate::model::geometry::Point;
use nalgebra::Vector2;

/// A threat that moves or has a window, with its circles (centred where it is at t = 0).
#[derive(Debug, Clone, PartialEq)]
pub struct MovingThreat {
    /// The threat as given.
    pub threat: Threat,
    /// Its circles at t = 0.
    pub circles: ThreatCircles,
}

impl MovingThreat {
    /// Where its centre is at time `t`.
    #[must_use]
    pub fn center_at(&self, t: f64) -> Point {
        self.threat.center_at(t)
    }
}

/// Slabs of time a threat is cut into over the horizon: a slab's box holds the threat's
/// drift over it, so fewer slabs make larger boxes (more threats offered to each query), more
/// make more to file (2000 threats are 64 000 slices at 32).
const SLABS: usize = 32;

/// The moving threats by place and time: slice `s` of the index is the threat
/// `threat_of[s]` during slab `slab_of[s]`.
#[derive(Debug, Clone)]
pub(super) struct ThreatTimes {
    index: SpaceTimeIndex,
    threat_of: Vec<u32>,
    slab_of: Vec<u32>,
    slabs: Slabs,
    threats: usize,
}

/// Slabs of time: slab `k` from `origin_s + k·slab_s` for `slab_s` seconds, [`SLABS`] of them.
#[derive(Debug, Clone, Copy)]
struct Slabs {
    origin_s: f64,
    slab_s: f64,
}

impl Slabs {
    /// Slab `k`'s times.
    fn times(self, k: usize) -> (f64, f64) {
        #[allow(clippy::cast_precision_loss)]
        let k = k as f64;
        (
            self.origin_s + k * self.slab_s,
            self.origin_s + (k + 1.0) * self.slab_s,
        )
    }

    /// The slab holding `t`, when one does.
    fn of(self, t: f64) -> Option<usize> {
        let k = ((t - self.origin_s) / self.slab_s).floor();
        #[allow(clippy::cast_precision_loss)]
        let last = (SLABS - 1) as f64;
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        (0.0..=last).contains(&k).then_some(k as usize)
    }
}

impl ThreatTimes {
    /// `moving` cut into slabs over `span_s` seconds from a slab before `first_s` (the
    /// first query's time: a search's first legs reach back by their time slack).
    pub(super) fn new(moving: &[MovingThreat], first_s: f64, span_s: f64) -> Self {
        #[allow(clippy::cast_precision_loss)]
        let seconds = span_s / SLABS as f64;
        let slabs = Slabs {
            origin_s: first_s - seconds,
            slab_s: seconds,
        };
        let (mut swept, mut threat_of, mut slab_of) = (Vec::new(), Vec::new(), Vec::new());
        for (i, m) in moving.iter().enumerate() {
            for k in 0..SLABS {
                if let Some(s) = slab_box(m, slabs, k) {
                    swept.push(s);
                    threat_of.push(u32::try_from(i).expect("fewer than 2^32 threats"));
                    slab_of.push(u32::try_from(k).expect("32 slabs"));
                }
            }
        }
        ThreatTimes {
            index: SpaceTimeIndex::new(swept),
            threat_of,
            slab_of,
            slabs,
            threats: moving.len(),
        }
    }

    /// About how long a stretch of path one query should cover, metres.
    pub(super) fn cell_m(&self) -> f64 {
        self.index.cell_m()
    }

    /// Calls `visit` with each of `moving` (the threats this was built from) whose circles
    /// may come within `keep` of the box from `lo` to `hi` at some time in `[t1, t2]`
    /// widened by `lead` seconds each way, once, until it returns false.
    pub(super) fn for_each_near(
        &self,
        moving: &[MovingThreat],
        (lo, hi): (Point, Point),
        (t1, t2): (f64, f64),
        keep: f64,
        lead: f64,
        mut visit: impl FnMut(usize) -> bool,
    ) {
        let (from, until) = (t1 - lead, t2 + lead);
        let (Some(first_slab), Some(_)) = (self.slabs.of(from), self.slabs.of(until)) else {
            // Outside the slabs: every threat.
            (0..self.threats).all(&mut visit);
            return;
        };
        let widen = Vector2::repeat(keep);
        let (lo, hi) = (lo - widen, hi + widen);
        self.index.for_each_near(lo, hi, (from, until), 0.0, |s| {
            let (threat, slab) = (self.threat_of[s] as usize, self.slab_of[s] as usize);
            // A threat in several slabs of the span is offered from the first of them whose
            // box and times meet the query's (a slab ending where the span begins is one).
            let earlier = (first_slab.saturating_sub(1)..slab).any(|k| {
                slab_box(&moving[threat], self.slabs, k)
                    .is_some_and(|b| b.meets(lo, hi, (from, until)))
            });
            earlier || visit(threat)
        });
    }
}

/// What threat `m` sweeps during slab `k`: the box of its outer circle along its centre's way
/// over the part of the slab it exists in, or `None` when it does not exist then.
fn slab_box(m: &MovingThreat, slabs: Slabs, k: usize) -> Option<Swept> {
    let (begin, end) = slabs.times(k);
    let (from, until) = m.threat.motion.window();
    let (ta, tb) = (begin.max(from), end.min(until));
    if ta > tb {
        return None;
    }
    let (a, b) = (m.center_at(ta), m.center_at(tb));
    let radius = Vector2::repeat(m.circles.exposure_radius.max(m.circles.lethal_radius));
    Some(Swept {
        lo: a.inf(&b) - radius,
        hi: a.sup(&b) + radius,
        from: ta,
        until: tb,
        speed_mps: 0.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::world::tests::threat;
    use crate::model::world::{Motion, ThreatCircles};
    use proptest::prelude::*;

    /// A moving threat of the paper's size (radar range 0) at `(x, y)` at t = 0.
    fn moving(x: f64, y: f64, velocity: (f64, f64), window: Option<(f64, f64)>) -> MovingThreat {
        let mut threat = threat("m", x, y);
        threat.motion = Motion {
            velocity_mps: Some([velocity.0, velocity.1]),
            active_from_s: window.map(|(from, _)| from),
            active_until_s: window.map(|(from, span)| from + span),
        };
        MovingThreat {
            circles: ThreatCircles {
                center: threat.center,
                lethal_radius: threat.r_min_m,
                exposure_radius: threat.r_max_m,
                keep_out_radius: threat.r_min_m,
            },
            threat,
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// Every threat whose outer circle comes within `keep` of a query's box at some time
        /// of its span (widened by the lead) is offered, once: inside the slabs, across their
        /// edges, and past them (where every threat is).
        #[test]
        fn every_threat_that_can_be_near_then_is_offered_once(
            threats in prop::collection::vec(
                (
                    (-5e4..5e4f64, -5e4..5e4f64),
                    (-60.0..60.0f64, -60.0..60.0f64),
                    prop::option::of((-2e3..2e4f64, 0.0..5e3f64)),
                ),
                1..40,
            ),
            queries in prop::collection::vec(
                ((-6e4..6e4f64, -6e4..6e4f64, 0.0..2e4f64), (-1e3..3e4f64, 0.0..2e3f64), 0.0..30.0f64),
                20,
            ),
            keep in 0.0..500.0f64,
        ) {
            let moving: Vec<MovingThreat> = threats
                .iter()
                .map(|&((x, y), v, window)| moving(x, y, v, window))
                .collect();
            // Slabs from a slab before t = 0 over 20 000 s; some queries reach past them.
            let times = ThreatTimes::new(&moving, 0.0, 20_000.0);
            for &((x, y, side), (t, span), lead) in &queries {
                let (lo, hi) = (Point::new(x, y), Point::new(x + side, y + side));
                let mut offered = vec![0; moving.len()];
                times.for_each_near(&moving, (lo, hi), (t, t + span), keep, lead, |i| {
                    offered[i] += 1;
                    true
                });
                for (i, m) in moving.iter().enumerate() {
                    prop_assert!(offered[i] <= 1, "threat {} offered {} times", i, offered[i]);
                    let (from, until) = m.threat.motion.window();
                    let (t1, t2) = ((t - lead).max(from), (t + span + lead).min(until));
                    let reach = m.circles.exposure_radius + keep;
                    let near = t1 <= t2
                        && (0..=64).any(|k| {
                            let c = m.center_at(t1 + (t2 - t1) * f64::from(k) / 64.0);
                            let nearest = Point::new(c.x.clamp(lo.x, hi.x), c.y.clamp(lo.y, hi.y));
                            (c - nearest).norm() <= reach
                        });
                    prop_assert!(!near || offered[i] == 1, "threat {} missed", i);
                }
            }
        }
    }
}
