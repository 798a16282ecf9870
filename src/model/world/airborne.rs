//! Other aircraft as the world holds them while one aircraft is planned among them: the
//! straight timed pieces of their flown paths at their separations, filed by place and time
//! once ([`FiledPieces`]) and seen by each plan on its clock at its separation
//! ([`Airborne`]); and the exact closest approach of two timed legs within a time buffer
//! ([`closest_approach`]).

use super::TimedLeg;
use super::space_time::{SpaceTimeIndex, Swept};
use crate::model::geometry::{Point, closest_on_segment};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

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

/// Separation minima, how far apart an aircraft keeps from the others of its airspace: two
/// aircraft are in conflict when, at some time `t`, one is nearer than `distance_m` to where
/// the other is at any time within `time_s` of `t` (the buffer: how unsure each aircraft's
/// timing is). On the wire and in the store `separation_m` and `separation_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[cfg_attr(
    feature = "service",
    schema(
        as = SeparationMinima,
        description = "How far apart an aircraft keeps from the others of its airspace."
    )
)]
pub struct Separation {
    /// Horizontal distance, metres.
    #[serde(rename = "separation_m", default = "default_distance_m")]
    pub distance_m: f64,
    /// Time buffer either way, seconds.
    #[serde(rename = "separation_s", default = "default_time_s")]
    pub time_s: f64,
}

/// The separation distance an aircraft keeps unless told otherwise, metres.
pub const DEFAULT_SEPARATION_M: f64 = 1000.0;

/// The separation buffer an aircraft keeps unless told otherwise, seconds.
pub const DEFAULT_SEPARATION_S: f64 = 30.0;

fn default_distance_m() -> f64 {
    DEFAULT_SEPARATION_M
}

fn default_time_s() -> f64 {
    DEFAULT_SEPARATION_S
}

impl Default for Separation {
    fn default() -> Self {
        Separation {
            distance_m: DEFAULT_SEPARATION_M,
            time_s: DEFAULT_SEPARATION_S,
        }
    }
}

impl Separation {
    /// None at all: what the planned aircraft adds when the pieces already hold it.
    pub const NONE: Separation = Separation {
        distance_m: 0.0,
        time_s: 0.0,
    };

    /// The stricter of two minima (each aircraft keeps at least its own).
    #[must_use]
    pub fn stricter(self, other: Separation) -> Separation {
        Separation {
            distance_m: self.distance_m.max(other.distance_m),
            time_s: self.time_s.max(other.time_s),
        }
    }
}

/// A straight timed piece of another aircraft's flown path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AircraftPiece {
    /// Which aircraft (its place in [`FiledPieces`]' ids).
    pub aircraft: usize,
    /// Where it is when.
    pub leg: TimedLeg,
    /// How near the planned aircraft may come to it at its aircraft's own separation, its own
    /// margins aside, metres (the separation distance and the chord's slack).
    pub reach_m: f64,
}

/// Other aircraft's pieces, each kept at its own aircraft's separation, on one clock, with
/// an index of the box each sweeps (its reach included) during its times widened by its
/// buffer: filed once, they serve every plan made among them
/// (through [`Airborne`] views, each with its own clock, separation and aircraft to avoid).
#[derive(Debug, Default)]
pub struct FiledPieces {
    ids: Vec<String>,
    separations: Vec<Separation>,
    /// Pieces per aircraft.
    counts: Vec<usize>,
    pieces: Vec<AircraftPiece>,
    index: SpaceTimeIndex,
}

impl FiledPieces {
    /// The aircraft `ids`, keeping `separations` (one each), flying `pieces` (each naming its
    /// aircraft by its place in `ids`).
    ///
    /// # Panics
    /// When `ids` and `separations` differ in length or a piece names no aircraft of them.
    #[must_use]
    pub fn new(ids: Vec<String>, separations: Vec<Separation>, pieces: Vec<AircraftPiece>) -> Self {
        assert_eq!(ids.len(), separations.len(), "one separation per aircraft");
        let mut counts = vec![0; ids.len()];
        for p in &pieces {
            counts[p.aircraft] += 1;
        }
        let index = SpaceTimeIndex::new(pieces.iter().map(|p| {
            let reach = Vector2::repeat(p.reach_m);
            let buffer = separations[p.aircraft].time_s;
            Swept {
                lo: p.leg.a.inf(&p.leg.b) - reach,
                hi: p.leg.a.sup(&p.leg.b) + reach,
                from: p.leg.ta - buffer,
                until: p.leg.tb + buffer,
                speed_mps: 0.0,
            }
        }));
        FiledPieces {
            ids,
            separations,
            counts,
            pieces,
            index,
        }
    }

    /// The aircraft, by their places.
    #[must_use]
    pub fn ids(&self) -> &[String] {
        &self.ids
    }
}

impl PartialEq for FiledPieces {
    fn eq(&self, other: &Self) -> bool {
        self.ids == other.ids
            && self.separations == other.separations
            && self.pieces == other.pieces
    }
}

/// How one plan sees some filed pieces ([`Airborne::new`]).
#[derive(Debug, Clone)]
pub struct View {
    /// The pieces.
    pub filed: std::sync::Arc<FiledPieces>,
    /// Where the plan's t = 0 falls on the pieces' clock, seconds.
    pub offset_s: f64,
    /// The separation the planned aircraft keeps itself: each aircraft is kept from at the
    /// stricter of its own and this.
    pub own: Separation,
    /// Which of the filed aircraft (by place) the plan keeps from; the others are not there
    /// for it.
    pub avoided: Vec<bool>,
}

/// How a view keeps from one aircraft: whether it does, how much farther than the piece's
/// own reach and the buffer either way.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Kept {
    avoided: bool,
    extra_m: f64,
    buffer_s: f64,
}

#[derive(Debug, Clone)]
struct Layer {
    filed: std::sync::Arc<FiledPieces>,
    offset_s: f64,
    kept: Vec<Kept>,
    /// The most any avoided aircraft's reach and buffer grow past what the index holds.
    widen_m: f64,
    widen_s: f64,
    /// The number of this layer's first piece among all the view's.
    first: usize,
    /// Whether it has pieces of an aircraft to keep from.
    live: bool,
}

impl Layer {
    fn shifted(&self, leg: &TimedLeg) -> TimedLeg {
        TimedLeg {
            ta: leg.ta + self.offset_s,
            tb: leg.tb + self.offset_s,
            ..*leg
        }
    }

    fn back(&self, e: Encounter) -> Encounter {
        Encounter {
            time_s: e.time_s - self.offset_s,
            other_time_s: e.other_time_s - self.offset_s,
            ..e
        }
    }

    /// Calls `visit` with each piece (by its place in the layer) of an avoided aircraft that
    /// may come within `keep` (and its reach) of the box from `lo` to `hi` at some time in
    /// `span` (on the layer's clock) widened by `lead`, until it returns false.
    fn for_each_near(
        &self,
        (lo, hi): (Point, Point),
        span: (f64, f64),
        (keep, lead): (f64, f64),
        mut visit: impl FnMut(usize) -> bool,
    ) -> bool {
        let widen = Vector2::repeat(keep + self.widen_m);
        let mut going = true;
        self.filed
            .index
            .for_each_near(lo - widen, hi + widen, span, lead + self.widen_s, |i| {
                if self.kept[self.filed.pieces[i].aircraft].avoided {
                    going = visit(i);
                }
                going
            });
        going
    }

    /// [`Airborne::piece_hit`] for the layer's piece `piece`, `leg` on the layer's clock.
    fn piece_hit(&self, piece: usize, leg: &TimedLeg, keep: f64, lead: f64) -> Option<Encounter> {
        let p = &self.filed.pieces[piece];
        let k = self.kept[p.aircraft];
        if !k.avoided {
            return None;
        }
        let (buffer, reach) = (k.buffer_s + lead, p.reach_m + k.extra_m + keep);
        if apart(leg, &p.leg, buffer, reach) {
            return None;
        }
        closest_approach(leg, &p.leg, buffer).filter(|e| e.distance_m < reach)
    }
}

/// The other aircraft a route keeps its separation from, as one plan sees them: views of
/// filed pieces (those filed once for an airspace and those filed for this plan alone), on
/// the plan's clock, each aircraft at the stricter of its separation and the plan's.
#[derive(Debug, Clone, Default)]
pub struct Airborne {
    layers: Vec<Layer>,
    /// Pieces of the avoided aircraft.
    len: usize,
}

impl PartialEq for Airborne {
    fn eq(&self, other: &Self) -> bool {
        self.layers.len() == other.layers.len()
            && self
                .layers
                .iter()
                .zip(&other.layers)
                .all(|(a, b)| a.filed == b.filed && a.offset_s == b.offset_s && a.kept == b.kept)
    }
}

impl Airborne {
    /// What `views` show, together.
    ///
    /// # Panics
    /// When a view's `avoided` does not name each of its aircraft once.
    #[must_use]
    pub fn new(views: Vec<View>) -> Self {
        let mut layers = Vec::with_capacity(views.len());
        let (mut first, mut len) = (0, 0);
        for view in views {
            let filed = view.filed;
            assert_eq!(view.avoided.len(), filed.ids.len(), "one flag per aircraft");
            let kept: Vec<Kept> = filed
                .separations
                .iter()
                .zip(&view.avoided)
                .map(|(theirs, &avoided)| {
                    let kept = theirs.stricter(view.own);
                    Kept {
                        avoided,
                        extra_m: kept.distance_m - theirs.distance_m,
                        buffer_s: kept.time_s,
                    }
                })
                .collect();
            let widened = |grow: &dyn Fn(usize, &Kept) -> f64| {
                kept.iter()
                    .enumerate()
                    .filter(|(_, k)| k.avoided)
                    .map(|(a, k)| grow(a, k))
                    .fold(0.0, f64::max)
            };
            let widen_m = widened(&|_, k| k.extra_m);
            let widen_s = widened(&|a, k| k.buffer_s - filed.separations[a].time_s);
            let avoided_pieces: usize = kept
                .iter()
                .zip(&filed.counts)
                .filter(|(k, _)| k.avoided)
                .map(|(_, n)| n)
                .sum();
            len += avoided_pieces;
            let pieces = filed.pieces.len();
            layers.push(Layer {
                filed,
                offset_s: view.offset_s,
                kept,
                widen_m,
                widen_s,
                first,
                live: avoided_pieces > 0,
            });
            first += pieces;
        }
        Airborne { layers, len }
    }

    /// Whether there is no other aircraft to keep from.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// How many pieces stand for the aircraft kept from.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// The layer holding piece `piece` of the view's numbering, with its place there.
    fn layer_of(&self, piece: usize) -> (&Layer, usize) {
        let layer = self
            .layers
            .iter()
            .rev()
            .find(|l| l.first <= piece)
            .expect("a piece of some layer");
        (layer, piece - layer.first)
    }

    /// The layers that hold aircraft to keep from.
    fn live(&self) -> impl Iterator<Item = &Layer> {
        self.layers.iter().filter(|l| l.live)
    }

    /// About how long a stretch of path one query should cover, metres.
    pub(super) fn cell_m(&self) -> f64 {
        self.live()
            .map(|l| l.filed.index.cell_m())
            .fold(f64::INFINITY, f64::min)
    }

    /// The aircraft `piece` (of [`Airborne::near`]'s numbering) belongs to.
    #[must_use]
    pub fn id_of(&self, piece: usize) -> &str {
        let (layer, i) = self.layer_of(piece);
        &layer.filed.ids[layer.filed.pieces[i].aircraft]
    }

    /// The pieces that may come within `keep` (and their reach) of the box from `lo` to `hi`
    /// at some time in `span`.
    #[must_use]
    pub fn near(&self, lo: Point, hi: Point, span: (f64, f64), keep: f64) -> Vec<usize> {
        let mut near = Vec::new();
        for layer in self.live() {
            let span = (span.0 + layer.offset_s, span.1 + layer.offset_s);
            layer.for_each_near((lo, hi), span, (keep, 0.0), |i| {
                near.push(layer.first + i);
                true
            });
        }
        near
    }

    /// Where `leg` (its times known to `lead` seconds) comes nearer than the reach of
    /// `piece` plus `keep` to it, at the closest.
    #[must_use]
    pub fn piece_hit(
        &self,
        piece: usize,
        leg: &TimedLeg,
        keep: f64,
        lead: f64,
    ) -> Option<Encounter> {
        let (layer, i) = self.layer_of(piece);
        layer
            .piece_hit(i, &layer.shifted(leg), keep, lead)
            .map(|e| layer.back(e))
    }

    /// The avoided aircraft piece `leg` comes nearest, of those within `keep` beyond their
    /// reach: the piece, the encounter, and the clearance (the distance less the reach and
    /// the leg's slack; negative inside the separation).
    #[must_use]
    pub fn nearest(&self, leg: &TimedLeg, keep: f64) -> Option<(usize, Encounter, f64)> {
        let (lo, hi) = (leg.a.inf(&leg.b), leg.a.sup(&leg.b));
        self.near(lo, hi, (leg.ta, leg.tb), keep + leg.slack)
            .into_iter()
            .filter_map(|piece| {
                let (layer, i) = self.layer_of(piece);
                let p = &layer.filed.pieces[i];
                let reach = p.reach_m + layer.kept[p.aircraft].extra_m;
                layer
                    .piece_hit(i, &layer.shifted(leg), keep + leg.slack, 0.0)
                    .map(|e| (piece, layer.back(e), e.distance_m - reach - leg.slack))
            })
            .min_by(|a, b| a.2.total_cmp(&b.2))
    }

    /// The first piece (by layer, then index order) `leg` comes within reach of (see
    /// [`Airborne::piece_hit`]), with where.
    #[must_use]
    pub fn first_hit(&self, leg: &TimedLeg, keep: f64, lead: f64) -> Option<(usize, Encounter)> {
        self.live().find_map(|layer| {
            let mut found = None;
            // A long leg (the search's shot at the goal) is looked at a cell at a time, each
            // stretch meeting only the pieces near it then.
            layer
                .shifted(leg)
                .for_each_stretch(layer.filed.index.cell_m(), |stretch| {
                    layer.for_each_near(
                        (stretch.a.inf(&stretch.b), stretch.a.sup(&stretch.b)),
                        (stretch.ta, stretch.tb),
                        (keep, lead),
                        |i| {
                            found = layer
                                .piece_hit(i, stretch, keep, lead)
                                .map(|e| (layer.first + i, layer.back(e)));
                            found.is_none()
                        },
                    )
                });
            found
        })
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
        for layer in self.live() {
            let t = t + layer.offset_s;
            layer.for_each_near((*x, *x), (t, t), (band, 0.0), |i| {
                let p = &layer.filed.pieces[i];
                let k = layer.kept[p.aircraft];
                // Not flown within the buffer of `t`: it is not there then (past its ends
                // `at` would hold the aircraft at them).
                if p.leg.tb < t - k.buffer_s || t + k.buffer_s < p.leg.ta {
                    return true;
                }
                let (a, b) = (p.leg.at(t - k.buffer_s), p.leg.at(t + k.buffer_s));
                let nearest = closest_on_segment(&a, &b, x);
                let reach = p.reach_m + k.extra_m;
                if (x - nearest).norm() < reach + band {
                    visit(nearest, reach);
                }
                true
            });
        }
    }
}

/// How much wider than asked the time band of [`closest_approach`] is, seconds: a zero
/// buffer makes the band a line, which clipping and rounding can lose or extend; a
/// nanosecond keeps it a region, and moves no aircraft by more than a micrometre.
const BAND_SLACK_S: f64 = 1e-9;

/// Two relative motions whose directions' sine squared is below this are parallel: the
/// closest approach is then looked for on the band's edges only.
const PARALLEL_SINE_SQUARED: f64 = 1e-12;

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
    if det > PARALLEL_SINE_SQUARED * (vv * ww).max(f64::MIN_POSITIVE) {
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
