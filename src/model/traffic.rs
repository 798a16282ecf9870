//! Other aircraft in the same airspace, as one aircraft's planner sees them: their flown paths
//! in its plane and on its clock ([`Track`]), the separation they must keep ([`Separation`]),
//! the exact test of two tracks against it ([`first_encounter`]), and the windowed zones that
//! hold an aircraft's separation volume, so that the planner avoids it like any moving zone.

use crate::model::geometry::Point;
use crate::model::path::PathElement;
use crate::model::polygon::Polygon;
use crate::model::world::{Motion, Restriction, TimedLeg, for_each_timed_chord};

/// Separation minima: two aircraft are in conflict when, at some time `t`, one is nearer than
/// `distance_m` to where the other is at any time within `time_s` of `t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Separation {
    /// Horizontal distance, metres.
    pub distance_m: f64,
    /// Time buffer either way, seconds: how unsure each aircraft's timing is.
    pub time_s: f64,
}

impl Separation {
    /// The stricter of two minima (each aircraft keeps at least its own).
    #[must_use]
    pub fn stricter(self, other: Separation) -> Separation {
        Separation {
            distance_m: self.distance_m.max(other.distance_m),
            time_s: self.time_s.max(other.time_s),
        }
    }
}

/// Largest bulge of an arc over the chords a track keeps of it, metres: the encounter test
/// is exact on chords, so its answers are this close (twice: both tracks) to the arcs'.
pub const TRACK_TOLERANCE_M: f64 = 1.0;

/// Vertices on each half circle of a separation zone's polygon (which circumscribes it).
const CAP_VERTICES: usize = 8;

/// Most separation zones [`separation_zones`] makes beyond one per chord: past it pieces are
/// lengthened (more room kept, never less), so that any number of aircraft at any separation
/// (a zero one cut pieces of no length, without end) costs bounded memory.
pub const MAX_SEPARATION_ZONES: usize = 20_000;

/// Shortest piece of a track one separation zone covers, metres.
pub const MIN_ZONE_PIECE_M: f64 = 10.0;

/// The zones that hold the separation volumes of `tracks` (each with the separation kept
/// from it) at every time in `within_s` (when the planned aircraft may be flying; the
/// zones of pieces flown only outside it, buffer included, are left out): [`Track`]'s
/// pieces of at most a buffer's flight (or half the distance), but no shorter than
/// [`MIN_ZONE_PIECE_M`] nor than it takes to keep their number within
/// [`MAX_SEPARATION_ZONES`] and one per chord. A piece whose zone would hold `departure` (a
/// point at a time: where the planned aircraft begins) is cut finer (at most
/// [`MAX_REFINED_PIECES`] pieces), so that a start outside the true volumes is not held by
/// their over-approximation.
#[must_use]
pub fn separation_zones(
    tracks: &[(&Track, Separation)],
    departure: Option<(Point, f64)>,
    within_s: (f64, f64),
) -> Vec<Restriction> {
    let length: f64 = tracks
        .iter()
        .flat_map(|(t, separation)| {
            t.legs
                .iter()
                .filter(|leg| flown_within(leg, within_s, separation))
        })
        .map(|leg| (leg.b - leg.a).norm())
        .sum();
    #[allow(clippy::cast_precision_loss)]
    let shortest = MIN_ZONE_PIECE_M.max(length / MAX_SEPARATION_ZONES as f64);
    tracks
        .iter()
        .flat_map(|(track, separation)| {
            track.separation_zones(separation, shortest, departure, within_s)
        })
        .collect()
}

/// Whether `leg`, widened by the buffer of `separation`, is flown at some time in `within_s`.
fn flown_within(leg: &TimedLeg, within_s: (f64, f64), separation: &Separation) -> bool {
    leg.ta - separation.time_s <= within_s.1 && within_s.0 <= leg.tb + separation.time_s
}

/// Most pieces one piece holding the departure point is cut into.
pub const MAX_REFINED_PIECES: usize = 256;

/// Whether `departure` lies within the separation volume of `track` (it is there when, within
/// the buffer of its time, the other aircraft comes nearer than the distance): exactly, on
/// the chords.
#[must_use]
pub fn holds_departure(track: &Track, separation: &Separation, departure: (Point, f64)) -> bool {
    let (p, t) = departure;
    let point = Track {
        id: String::new(),
        legs: vec![TimedLeg {
            a: p,
            b: p,
            ta: t,
            tb: t,
            slack: 0.0,
        }],
    };
    first_encounter(&point, track, separation).is_some()
}

/// An aircraft's flown path in space and time, as straight timed pieces (arcs as chords
/// within [`TRACK_TOLERANCE_M`], their slack).
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// The aircraft.
    pub id: String,
    /// Its pieces, in time order.
    pub legs: Vec<TimedLeg>,
}

impl Track {
    /// The track of `path` flown from `t0_s` at `speed_mps`.
    #[must_use]
    pub fn flown(id: &str, path: &[PathElement], t0_s: f64, speed_mps: f64) -> Track {
        let mut legs = Vec::new();
        for_each_timed_chord(path, t0_s, speed_mps, TRACK_TOLERANCE_M, |leg| {
            legs.push(*leg);
            true
        });
        Track {
            id: id.to_owned(),
            legs,
        }
    }

    /// The track with every position mapped by `f` (into another plane): chords stay chords,
    /// which holds to well under a millimetre between nearby tangent planes.
    #[must_use]
    pub fn mapped(mut self, f: impl Fn(Point) -> Point) -> Track {
        for leg in &mut self.legs {
            leg.a = f(leg.a);
            leg.b = f(leg.b);
        }
        self
    }

    /// The zones that hold this aircraft's separation volume at every time: one per piece of
    /// at most a buffer's flight (or half the distance; but at least `shortest_m`), the
    /// piece's stadium widened by the distance (and the chords' slack, twice
    /// [`TRACK_TOLERANCE_M`] on top so that a path clear of them is clear by
    /// [`first_encounter`] too), existing from the buffer before
    /// the piece is flown to the buffer after; only those of legs flown (buffer included)
    /// within `within_s`. Zone ids are the aircraft's id. They hold more than the volume (up
    /// to a piece's length along the track), never less; a piece whose zone holds
    /// `departure` is cut into pieces of [`MIN_ZONE_PIECE_M`] (at most [`MAX_REFINED_PIECES`]).
    fn separation_zones(
        &self,
        separation: &Separation,
        shortest_m: f64,
        departure: Option<(Point, f64)>,
        within_s: (f64, f64),
    ) -> Vec<Restriction> {
        let mut zones = Vec::new();
        for leg in self
            .legs
            .iter()
            .filter(|leg| flown_within(leg, within_s, separation))
        {
            let duration = leg.tb - leg.ta;
            let length = (leg.b - leg.a).norm();
            let speed = if duration > 0.0 {
                length / duration
            } else {
                0.0
            };
            let piece = (speed * separation.time_s)
                .max(separation.distance_m / 2.0)
                .max(shortest_m);
            let radius = separation.distance_m + leg.slack + 2.0 * TRACK_TOLERANCE_M;
            for (ta, tb) in cuts(leg.ta, duration, length, piece, usize::MAX) {
                let zone = self.zone(leg, (ta, tb), radius, separation);
                let holds = departure
                    .is_some_and(|(p, t)| zone.motion.active_at(t) && zone.polygon.contains(&p));
                if !holds {
                    zones.push(zone);
                    continue;
                }
                let within = length * (tb - ta) / duration.max(f64::MIN_POSITIVE);
                zones.extend(
                    cuts(ta, tb - ta, within, MIN_ZONE_PIECE_M, MAX_REFINED_PIECES)
                        .map(|times| self.zone(leg, times, radius, separation)),
                );
            }
        }
        zones
    }

    /// The zone of `leg`'s piece flown from `times.0` to `times.1`: its stadium of `radius`,
    /// existing from the buffer before to the buffer after.
    fn zone(
        &self,
        leg: &TimedLeg,
        (ta, tb): (f64, f64),
        radius: f64,
        separation: &Separation,
    ) -> Restriction {
        // A stadium's ring is convex and counter-clockwise.
        let polygon = Polygon::known_simple(stadium(leg.at(ta), leg.at(tb), radius), None);
        Restriction {
            id: self.id.clone(),
            polygon,
            motion: Motion {
                velocity_mps: None,
                active_from_s: Some(ta - separation.time_s),
                active_until_s: Some(tb + separation.time_s),
            },
        }
    }
}

/// The times of the pieces, each at most `piece_m` long (at most `most` of them), that a
/// stretch of `length_m` flown from `t0` for `duration_s` is cut into.
fn cuts(
    t0: f64,
    duration_s: f64,
    length_m: f64,
    piece_m: f64,
    most: usize,
) -> impl Iterator<Item = (f64, f64)> {
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let pieces = ((length_m / piece_m).ceil().max(1.0) as usize).min(most);
    (0..pieces).map(move |k| {
        #[allow(clippy::cast_precision_loss)]
        let (u0, u1) = (k as f64 / pieces as f64, (k + 1) as f64 / pieces as f64);
        (t0 + duration_s * u0, t0 + duration_s * u1)
    })
}

/// A convex polygon holding every point within `radius` of segment `a`–`b`: each half circle
/// by [`CAP_VERTICES`] vertices whose edges touch it, joined by the straight sides.
fn stadium(a: Point, b: Point, radius: f64) -> Vec<Point> {
    let d = b - a;
    let heading = if d.norm() > 0.0 { d.y.atan2(d.x) } else { 0.0 };
    #[allow(clippy::cast_precision_loss)]
    let step = std::f64::consts::PI / CAP_VERTICES as f64;
    let out = radius / (step / 2.0).cos();
    let mut ring = Vec::with_capacity(2 * CAP_VERTICES);
    for (center, from) in [
        (b, heading - std::f64::consts::FRAC_PI_2),
        (a, heading + std::f64::consts::FRAC_PI_2),
    ] {
        for i in 0..CAP_VERTICES {
            #[allow(clippy::cast_precision_loss)]
            let angle = from + (i as f64 + 0.5) * step;
            ring.push(center + nalgebra::Vector2::new(angle.cos(), angle.sin()) * out);
        }
    }
    ring
}

/// Where two aircraft come too close: this one at `time_s`, at `position`, and the other at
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

/// The first piece of `mine` that comes nearer than the separation to `other`, with the
/// closest approach there: for each pair of pieces whose times overlap within the buffer, the
/// least distance between `mine` at `t` and `other` at `u`, `|t − u| ≤ time_s`, exactly.
#[must_use]
pub fn first_encounter(mine: &Track, other: &Track, separation: &Separation) -> Option<Encounter> {
    let buffer = separation.time_s;
    let mut from = 0;
    for leg in &mine.legs {
        // Pieces of the other that end before this one's start less the buffer never meet it
        // nor any later one.
        while from < other.legs.len() && other.legs[from].tb < leg.ta - buffer {
            from += 1;
        }
        let mut nearest: Option<Encounter> = None;
        for theirs in other.legs[from..]
            .iter()
            .take_while(|o| o.ta <= leg.tb + buffer)
        {
            if apart(leg, theirs, buffer, separation.distance_m) {
                continue;
            }
            if let Some(e) = closest_approach(leg, theirs, buffer)
                && e.distance_m < separation.distance_m
                && nearest.is_none_or(|n| e.distance_m < n.distance_m)
            {
                nearest = Some(e);
            }
        }
        if nearest.is_some() {
            return nearest;
        }
    }
    None
}

/// How much wider than asked the time band of [`closest_approach`] is, seconds: a zero
/// buffer makes the band a line, which clipping and rounding can lose or extend; a
/// nanosecond keeps it a region, and moves no aircraft by more than a micrometre.
const BAND_SLACK_S: f64 = 1e-9;

/// Whether the box of `mine` and that of where the other is within `buffer` of its times
/// are more than `distance_m` apart on an axis: then no two of their points are nearer
/// (the exact test is far dearer, and most pairs of an airspace's legs are that far apart).
fn apart(mine: &TimedLeg, theirs: &TimedLeg, buffer: f64, distance_m: f64) -> bool {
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
fn closest_approach(mine: &TimedLeg, theirs: &TimedLeg, buffer: f64) -> Option<Encounter> {
    let band = buffer + BAND_SLACK_S;
    let corners = clip_band(
        [
            (mine.ta, theirs.ta),
            (mine.tb, theirs.ta),
            (mine.tb, theirs.tb),
            (mine.ta, theirs.tb),
        ],
        band,
    );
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
            nalgebra::Vector2::zeros()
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

/// The rectangle `corners` (of `(t, u)`, in order) cut to `|t − u| ≤ buffer`.
fn clip_band(corners: [(f64, f64); 4], buffer: f64) -> Vec<(f64, f64)> {
    let mut ring = corners.to_vec();
    // t − u ≤ buffer, then u − t ≤ buffer: one half-plane at a time.
    for sign in [1.0, -1.0] {
        let excess = |(t, u): (f64, f64)| sign * (t - u) - buffer;
        let mut kept = Vec::with_capacity(ring.len() + 1);
        for i in 0..ring.len() {
            let (p, q) = (ring[i], ring[(i + 1) % ring.len()]);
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
        if ring.is_empty() {
            break;
        }
    }
    ring
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(id: &str, a: [f64; 2], b: [f64; 2], t0: f64, speed: f64) -> Track {
        let path = [PathElement::Line {
            start: Point::new(a[0], a[1]),
            end: Point::new(b[0], b[1]),
        }];
        Track::flown(id, &path, t0, speed)
    }

    const SEP: Separation = Separation {
        distance_m: 1000.0,
        time_s: 30.0,
    };

    /// The brute-force least distance over sampled times, for comparison.
    fn sampled(mine: &Track, other: &Track, sep: &Separation) -> f64 {
        let mut best = f64::INFINITY;
        for m in &mine.legs {
            for k in 0..=400 {
                let t = m.ta + (m.tb - m.ta) * f64::from(k) / 400.0;
                for o in &other.legs {
                    for j in 0..=400 {
                        let u = o.ta + (o.tb - o.ta) * f64::from(j) / 400.0;
                        if (t - u).abs() <= sep.time_s {
                            best = best.min((m.at(t) - o.at(u)).norm());
                        }
                    }
                }
            }
        }
        best
    }

    #[test]
    fn head_on_aircraft_meet_where_and_when_they_pass() {
        let east = line("a", [0.0, 0.0], [20_000.0, 0.0], 0.0, 50.0);
        let west = line("b", [20_000.0, 0.0], [0.0, 0.0], 0.0, 50.0);
        let e = first_encounter(&east, &west, &SEP).expect("they collide");
        assert!(e.distance_m < 1e-6, "{e:?}");
        assert!((e.time_s - e.other_time_s).abs() <= 30.0 + 1e-9);
    }

    #[test]
    fn the_buffer_catches_an_aircraft_that_passed_a_little_earlier() {
        // b crosses a's line 20 s before a gets there: apart in time, not within the buffer.
        let a = line("a", [-10_000.0, 0.0], [10_000.0, 0.0], 0.0, 50.0);
        let b = line("b", [0.0, -10_000.0], [0.0, 10_000.0], -20.0, 50.0);
        let none = Separation { time_s: 0.0, ..SEP };
        let without = first_encounter(&a, &b, &none);
        let with = first_encounter(&a, &b, &SEP).expect("within the buffer");
        assert!(without.is_some_and(|e| e.distance_m > 600.0), "{without:?}");
        assert!(with.distance_m < 1e-6, "{with:?}");
    }

    #[test]
    fn without_a_buffer_aircraft_are_compared_at_the_same_times_only() {
        // b arrives where a ended 100 s after a has landed there: they never fly at once.
        let a = line("a", [0.0, 0.0], [10_000.0, 0.0], 0.0, 50.0);
        let b = line("b", [10_000.0, 500.0], [10_000.0, 10_000.0], 300.0, 50.0);
        let none = Separation { time_s: 0.0, ..SEP };
        assert_eq!(first_encounter(&a, &b, &none), None);
        assert_eq!(first_encounter(&b, &a, &none), None);
        // Crossing 100 s apart: 3.5 km at the nearest, but met within a 100 s buffer.
        let a = line("a", [0.0, 0.0], [20_000.0, 0.0], 0.0, 50.0);
        let b = line("b", [10_000.0, -15_000.0], [10_000.0, 15_000.0], 0.0, 50.0);
        assert_eq!(first_encounter(&a, &b, &none), None);
        let e = first_encounter(
            &a,
            &b,
            &Separation {
                time_s: 100.0,
                ..SEP
            },
        )
        .expect("met");
        assert!(e.distance_m < 1e-6, "{e:?}");
        // Whatever the buffer, an encounter's times are on the legs and within the buffer,
        // and its positions are where each aircraft is then.
        for buffer in [0.0, 10.0, 100.0] {
            let sep = Separation {
                distance_m: 1e9,
                time_s: buffer,
            };
            let e = first_encounter(&a, &b, &sep).expect("within 1e9");
            assert!((0.0..=400.0).contains(&e.time_s), "{e:?}");
            assert!((0.0..=600.0).contains(&e.other_time_s), "{e:?}");
            assert!((e.time_s - e.other_time_s).abs() <= buffer + 1e-6, "{e:?}");
            assert!((a.legs[0].at(e.time_s) - e.position).norm() < 1e-9, "{e:?}");
            assert!((b.legs[0].at(e.other_time_s) - e.other_position).norm() < 1e-9);
        }
    }

    #[test]
    fn parallel_tracks_beyond_the_distance_do_not_conflict() {
        let a = line("a", [0.0, 0.0], [20_000.0, 0.0], 0.0, 50.0);
        let b = line("b", [0.0, 1200.0], [20_000.0, 1200.0], 10.0, 60.0);
        assert_eq!(first_encounter(&a, &b, &SEP), None);
    }

    #[test]
    fn the_exact_distance_matches_dense_sampling() {
        let cases = [
            (
                line("a", [0.0, 0.0], [8_000.0, 3_000.0], 0.0, 50.0),
                line("b", [6_000.0, -2_000.0], [1_000.0, 4_000.0], 40.0, 35.0),
            ),
            (
                line("a", [0.0, 0.0], [8_000.0, 0.0], 0.0, 50.0),
                line("b", [9_000.0, 700.0], [0.0, 700.0], 100.0, 50.0),
            ),
        ];
        let wide = Separation {
            distance_m: 1e9,
            time_s: 25.0,
        };
        for (a, b) in cases {
            let exact = first_encounter(&a, &b, &wide)
                .expect("within 1e9")
                .distance_m;
            let dense = sampled(&a, &b, &wide);
            assert!(
                exact <= dense + 1e-9 && dense - exact < 5.0,
                "{exact} {dense}"
            );
        }
    }

    const ALWAYS: (f64, f64) = (f64::NEG_INFINITY, f64::INFINITY);

    #[test]
    fn no_separation_and_many_aircraft_make_a_bounded_number_of_zones_that_still_hold_them() {
        let none = Separation {
            distance_m: 0.0,
            time_s: 0.0,
        };
        // A zero separation cut pieces of no length: the shortest piece bounds them.
        let b = line("b", [0.0, 0.0], [30_000.0, 0.0], 0.0, 50.0);
        let zones = separation_zones(&[(&b, none)], None, ALWAYS);
        assert_eq!(zones.len(), 3000);
        for k in 0..=600 {
            let u = f64::from(k);
            let at = b.legs[0].at(u);
            assert!(
                zones
                    .iter()
                    .any(|z| z.motion.active_at(u) && z.polygon.contains(&at)),
                "b at {u} s"
            );
        }
        // Many long tracks: lengthened pieces keep the total within the bound.
        let fleet: Vec<Track> = (0..50)
            .map(|i| line("f", [0.0, f64::from(i)], [1e6, f64::from(i)], 0.0, 50.0))
            .collect();
        let avoided: Vec<(&Track, Separation)> = fleet.iter().map(|t| (t, none)).collect();
        let zones = separation_zones(&avoided, None, ALWAYS);
        let chords: usize = fleet.iter().map(|t| t.legs.len()).sum();
        assert!(
            zones.len() <= MAX_SEPARATION_ZONES + chords,
            "{}",
            zones.len()
        );
        let last = &fleet[49].legs[0];
        for k in 0..=200 {
            let u = f64::from(k) * 100.0;
            let at = last.at(u);
            assert!(
                zones
                    .iter()
                    .any(|z| z.motion.active_at(u) && z.polygon.contains(&at)),
                "at {u} s"
            );
        }
    }

    #[test]
    fn separation_zones_hold_the_other_aircraft_with_its_buffer() {
        let b = line("b", [0.0, 0.0], [30_000.0, 0.0], 0.0, 50.0);
        let zones = separation_zones(&[(&b, SEP)], None, ALWAYS);
        assert!(zones.iter().all(|z| z.id == "b"));
        // Wherever b is at u, every point within the distance of it is in a zone existing at
        // every t within the buffer of u.
        for k in 0..=60 {
            let u = f64::from(k) * 10.0;
            let at = b.legs[0].at(u);
            for t in [u - 30.0, u, u + 30.0] {
                for angle in 0..16 {
                    let a = f64::from(angle) * std::f64::consts::TAU / 16.0;
                    let p = at + nalgebra::Vector2::new(a.cos(), a.sin()) * 999.0;
                    let held = zones
                        .iter()
                        .any(|z| z.motion.active_at(t) && z.polygon.contains(&p));
                    assert!(held, "u {u} t {t} angle {angle}");
                }
            }
        }
    }
}
