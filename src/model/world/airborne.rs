//! Other aircraft as the world holds them while one aircraft is planned among them: the
//! straight timed pieces of their flown paths, each with how near the planned aircraft may
//! come and the time buffer either way, filed by place and time ([`Airborne`]); and the exact
//! closest approach of two timed legs within a time buffer ([`closest_approach`]).

use super::TimedLeg;
use super::motion::{SpaceTimeIndex, Swept};
use crate::model::geometry::{Point, closest_on_segment};
use nalgebra::Vector2;

/// Where two aircraft come closest: this one at `time_s`, at `position`, and the other at
/// `other_time_s` (within the buffer), at `other_position`, `distance_m` apart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encounter {
    /// This aircraft's time, seconds.
    pub time_s: f64,
    /// Where this aircraft is then.
    pub position: Point,
    /// The other's time, seconds.
    pub other_time_s: f64,
    /// Where the other is then.
    pub other_position: Point,
    /// How far apart, metres (on the chords).
    pub distance_m: f64,
}

/// A straight timed piece of another aircraft's flown path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AircraftPiece {
    /// Which aircraft (its place in [`Airborne`]'s ids).
    pub aircraft: usize,
    /// Where it is when.
    pub leg: TimedLeg,
    /// How near the planned aircraft may come to it, its own margins aside, metres.
    pub reach_m: f64,
    /// Seconds either way: the planned aircraft keeps `reach_m` from where it is at any time
    /// within this of now.
    pub buffer_s: f64,
}

/// The other aircraft a route keeps its separation from, by the pieces of their paths, with
/// an index of the box each piece sweeps (its reach included) during its times widened by
/// its buffer, built when first asked for.
#[derive(Debug, Clone, Default)]
pub struct Airborne {
    ids: Vec<String>,
    pieces: Vec<AircraftPiece>,
    index: std::sync::OnceLock<SpaceTimeIndex>,
}

impl PartialEq for Airborne {
    fn eq(&self, other: &Self) -> bool {
        self.ids == other.ids && self.pieces == other.pieces
    }
}

impl Airborne {
    /// The aircraft `ids` flying `pieces` (each naming its aircraft by its place in `ids`).
    #[must_use]
    pub fn new(ids: Vec<String>, pieces: Vec<AircraftPiece>) -> Self {
        Airborne {
            ids,
            pieces,
            index: std::sync::OnceLock::new(),
        }
    }

    /// Whether there is no other aircraft to keep from.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.pieces.is_empty()
    }

    /// How many pieces stand for the aircraft.
    #[must_use]
    pub fn len(&self) -> usize {
        self.pieces.len()
    }

    fn index(&self) -> &SpaceTimeIndex {
        self.index.get_or_init(|| {
            SpaceTimeIndex::new(self.pieces.iter().map(|p| {
                let reach = Vector2::repeat(p.reach_m);
                Swept {
                    lo: p.leg.a.inf(&p.leg.b) - reach,
                    hi: p.leg.a.sup(&p.leg.b) + reach,
                    from: p.leg.ta - p.buffer_s,
                    until: p.leg.tb + p.buffer_s,
                    speed_mps: 0.0,
                }
            }))
        })
    }

    /// About how long a stretch of path one query should cover, metres.
    pub(super) fn cell_m(&self) -> f64 {
        self.index().cell_m()
    }

    /// The aircraft `piece` belongs to.
    pub(super) fn id_of(&self, piece: usize) -> &str {
        &self.ids[self.pieces[piece].aircraft]
    }

    /// The pieces that may come within `keep` (and their reach) of the box from `lo` to `hi`
    /// at some time in `span`.
    pub(super) fn near(&self, lo: Point, hi: Point, span: (f64, f64), keep: f64) -> Vec<usize> {
        let mut near = Vec::new();
        if self.is_empty() {
            return near;
        }
        let widen = Vector2::repeat(keep);
        self.index()
            .for_each_near(lo - widen, hi + widen, span, 0.0, |i| {
                near.push(i);
                true
            });
        near
    }

    /// Where `leg` (its times known to `lead` seconds) comes nearer than the reach of
    /// `piece` plus `keep` to it, at the closest.
    pub(super) fn piece_hit(
        &self,
        piece: usize,
        leg: &TimedLeg,
        keep: f64,
        lead: f64,
    ) -> Option<Encounter> {
        let p = &self.pieces[piece];
        let (buffer, reach) = (p.buffer_s + lead, p.reach_m + keep);
        if apart(leg, &p.leg, buffer, reach) {
            return None;
        }
        closest_approach(leg, &p.leg, buffer).filter(|e| e.distance_m < reach)
    }

    /// The first piece (by index order) `leg` comes within reach of (see
    /// [`Airborne::piece_hit`]), with where.
    pub(super) fn first_hit(
        &self,
        leg: &TimedLeg,
        keep: f64,
        lead: f64,
    ) -> Option<(usize, Encounter)> {
        if self.is_empty() {
            return None;
        }
        let widen = Vector2::repeat(keep);
        let mut found = None;
        // A long leg (the search's shot at the goal) is looked at a cell at a time, each
        // stretch meeting only the pieces near it then.
        leg.for_each_stretch(self.cell_m(), |stretch| {
            self.index().for_each_near(
                stretch.a.inf(&stretch.b) - widen,
                stretch.a.sup(&stretch.b) + widen,
                (stretch.ta, stretch.tb),
                lead,
                |i| {
                    found = self.piece_hit(i, stretch, keep, lead).map(|e| (i, e));
                    found.is_none()
                },
            );
            found.is_none()
        });
        found
    }

    /// Calls `visit` with, for each aircraft piece within `band` of its reach of `x` at time
    /// `t`, the point nearest `x` of where it is within its buffer of `t` and its reach.
    pub fn for_each_near_point(
        &self,
        x: &Point,
        t: f64,
        band: f64,
        mut visit: impl FnMut(Point, f64),
    ) {
        if self.is_empty() {
            return;
        }
        let widen = Vector2::repeat(band);
        self.index()
            .for_each_near(x - widen, x + widen, (t, t), 0.0, |i| {
                let p = &self.pieces[i];
                let (a, b) = (p.leg.at(t - p.buffer_s), p.leg.at(t + p.buffer_s));
                let nearest = closest_on_segment(&a, &b, x);
                if (x - nearest).norm() < p.reach_m + band {
                    visit(nearest, p.reach_m);
                }
                true
            });
    }
}

/// How much wider than asked the time band of [`closest_approach`] is, seconds: a zero
/// buffer makes the band a line, which clipping and rounding can lose or extend; a
/// nanosecond keeps it a region, and moves no aircraft by more than a micrometre.
const BAND_SLACK_S: f64 = 1e-9;

/// Whether the box of `mine` and that of where the other is within `buffer` of its times
/// are more than `distance_m` apart on an axis: then no two of their points are nearer
/// (the exact test is far dearer, and most pairs of an airspace's legs are that far apart).
#[must_use]
pub fn apart(mine: &TimedLeg, theirs: &TimedLeg, buffer: f64, distance_m: f64) -> bool {
    let band = buffer + BAND_SLACK_S;
    let (p, q) = (theirs.at(mine.ta - band), theirs.at(mine.tb + band));
    let gap = |a1: f64, a2: f64, b1: f64, b2: f64| {
        a1.max(a2) + distance_m < b1.min(b2) || b1.max(b2) + distance_m < a1.min(a2)
    };
    gap(mine.a.x, mine.b.x, p.x, q.x) || gap(mine.a.y, mine.b.y, p.y, q.y)
}

/// The least distance between `mine` at `t` and `theirs` at `u` over their times with
/// `|t − u| ≤ buffer`: a convex quadratic over a convex polygon of `(t, u)` (the legs'
/// rectangle cut to the band), least at its stationary point when that is feasible, else on
/// an edge. Every answer's times lie within both legs' and the band, and its positions are
/// where each aircraft is then.
#[must_use]
pub fn closest_approach(mine: &TimedLeg, theirs: &TimedLeg, buffer: f64) -> Option<Encounter> {
    let band = buffer + BAND_SLACK_S;
    let ring = BandRing::clipped(
        [
            (mine.ta, theirs.ta),
            (mine.tb, theirs.ta),
            (mine.tb, theirs.tb),
            (mine.ta, theirs.tb),
        ],
        band,
    );
    let corners = ring.corners();
    if corners.is_empty() {
        return None;
    }
    let feasible = |(t, u): (f64, f64)| {
        (mine.ta..=mine.tb).contains(&t)
            && (theirs.ta..=theirs.tb).contains(&u)
            && (t - u).abs() <= band
    };
    let encounter = |(t, u): (f64, f64)| {
        // Clipping rounds: the times are brought back onto the legs.
        let (t, u) = (t.clamp(mine.ta, mine.tb), u.clamp(theirs.ta, theirs.tb));
        let (p, o) = (mine.at(t), theirs.at(u));
        Encounter {
            time_s: t,
            position: p,
            other_time_s: u,
            other_position: o,
            distance_m: (p - o).norm(),
        }
    };
    let velocity = |leg: &TimedLeg| {
        let duration = leg.tb - leg.ta;
        if duration > 0.0 {
            (leg.b - leg.a) / duration
        } else {
            Vector2::zeros()
        }
    };
    let (v, w) = (velocity(mine), velocity(theirs));
    // The gap at (t, u) is g0 + v·(t − ta) − w·(u − ua).
    let g0 = mine.a - theirs.a;
    let mut best: Option<Encounter> = None;
    let mut consider = |tu: (f64, f64)| {
        let e = encounter(tu);
        if best.is_none_or(|b| e.distance_m < b.distance_m) {
            best = Some(e);
        }
    };
    let (vv, vw, ww) = (v.dot(&v), v.dot(&w), w.dot(&w));
    let det = vv * ww - vw * vw;
    if det > 1e-12 * (vv * ww).max(f64::MIN_POSITIVE) {
        let (bv, bw) = (-v.dot(&g0), w.dot(&g0));
        let dt = (bv * ww + vw * bw) / det;
        let du = (vw * bv + vv * bw) / det;
        let tu = (mine.ta + dt, theirs.ta + du);
        if feasible(tu) {
            consider(tu);
        }
    }
    for i in 0..corners.len() {
        let (p, q) = (corners[i], corners[(i + 1) % corners.len()]);
        // Along the edge the gap is e0 + e1·λ, λ in [0, 1].
        let gap = |tu: (f64, f64)| g0 + v * (tu.0 - mine.ta) - w * (tu.1 - theirs.ta);
        let (e0, e1) = (gap(p), gap(q) - gap(p));
        let len2 = e1.dot(&e1);
        let lambda = if len2 > 0.0 {
            (-e0.dot(&e1) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        consider((p.0 + (q.0 - p.0) * lambda, p.1 + (q.1 - p.1) * lambda));
    }
    best
}

/// Most corners a rectangle of `(t, u)` keeps when cut by the two half-planes of a band: each
/// cut adds at most one.
const BAND_RING_CORNERS: usize = 6;

/// A rectangle of `(t, u)` cut to `|t − u| ≤ buffer`, held without allocating (the search
/// asks it for every leg near another aircraft).
struct BandRing {
    corners: [(f64, f64); BAND_RING_CORNERS],
    len: usize,
}

impl BandRing {
    /// `rectangle` (its corners in order) cut to the band.
    fn clipped(rectangle: [(f64, f64); 4], buffer: f64) -> Self {
        let mut ring = BandRing {
            corners: [(0.0, 0.0); BAND_RING_CORNERS],
            len: 4,
        };
        ring.corners[..4].copy_from_slice(&rectangle);
        // t − u ≤ buffer, then u − t ≤ buffer: one half-plane at a time.
        for sign in [1.0, -1.0] {
            let excess = |(t, u): (f64, f64)| sign * (t - u) - buffer;
            let mut kept = BandRing {
                corners: [(0.0, 0.0); BAND_RING_CORNERS],
                len: 0,
            };
            let ring_corners = ring.corners();
            for i in 0..ring_corners.len() {
                let (p, q) = (ring_corners[i], ring_corners[(i + 1) % ring_corners.len()]);
                let (ep, eq) = (excess(p), excess(q));
                if ep <= 0.0 {
                    kept.push(p);
                }
                if (ep < 0.0 && eq > 0.0) || (ep > 0.0 && eq < 0.0) {
                    let s = ep / (ep - eq);
                    kept.push((p.0 + (q.0 - p.0) * s, p.1 + (q.1 - p.1) * s));
                }
            }
            ring = kept;
            if ring.len == 0 {
                break;
            }
        }
        ring
    }

    fn push(&mut self, corner: (f64, f64)) {
        // Each cut of a convex ring adds at most one corner, so six always hold a cut
        // rectangle; the guard only keeps a rounding surprise from indexing past the end.
        if self.len < BAND_RING_CORNERS {
            self.corners[self.len] = corner;
            self.len += 1;
        }
    }

    fn corners(&self) -> &[(f64, f64)] {
        &self.corners[..self.len]
    }
}
