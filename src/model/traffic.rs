//! Other aircraft in the same airspace, as one aircraft's planner sees them: their flown paths
//! in its plane and on its clock ([`Track`]), the separation they must keep ([`Separation`]),
//! the exact test of two tracks against it ([`first_encounter`]), and their pieces as the
//! world holds them ([`airborne`]), so that the planner keeps its separation from each
//! exactly, as it flies.

use crate::model::geometry::Point;
use crate::model::path::PathElement;
pub use crate::model::world::Separation;
use crate::model::world::{
    Airborne, AircraftPiece, Encounter, FiledPieces, TimedLeg, View, apart, closest_approach,
    for_each_timed_chord,
};

/// Largest bulge of an arc over the chords a track keeps of it, metres: the encounter test
/// is exact on chords, so its answers are this close (twice: both tracks) to the arcs'.
pub const TRACK_TOLERANCE_M: f64 = 1.0;

/// Most pieces [`airborne`] cuts the tracks into beyond one per chord: past it pieces are
/// lengthened (each test stays exact; only the index holds them less tightly), so that any
/// number of aircraft at any separation costs bounded memory.
pub const MAX_AIRCRAFT_PIECES: usize = 200_000;

/// Shortest piece of a track [`airborne`] cuts, metres: a zero separation would cut pieces
/// of no length.
pub const MIN_AIRCRAFT_PIECE_M: f64 = 500.0;

/// Length of the pieces [`airborne`] cuts, in separation distances: a piece's box is then
/// about twice as long as wide. Measured among 1000 aircraft (`scripts/fleet_scale.py`), one
/// distance and four were no faster (more pieces to index; more of each box far from it).
const PIECE_SEPARATIONS: f64 = 2.0;

/// The other aircraft of `tracks` (each with its own separation) as filed for plans that may
/// fly within `within_s` (pieces flown only outside it, buffer included, are left out):
/// their chords cut into pieces of about twice the separation distance (at least
/// [`MIN_AIRCRAFT_PIECE_M`], longer past [`MAX_AIRCRAFT_PIECES`]), each kept at the distance
/// plus its chord's slack and twice [`TRACK_TOLERANCE_M`] (so that a path clear of them is
/// clear by [`first_encounter`] too), within the buffer.
#[must_use]
pub fn filed(tracks: &[(&Track, Separation)], within_s: (f64, f64)) -> FiledPieces {
    let length: f64 = tracks
        .iter()
        .flat_map(|&(track, separation)| flown(track, separation, within_s))
        .map(|leg| (leg.b - leg.a).norm())
        .sum();
    #[allow(clippy::cast_precision_loss)]
    let shortest = MIN_AIRCRAFT_PIECE_M.max(length / MAX_AIRCRAFT_PIECES as f64);
    let mut pieces = Vec::new();
    for (aircraft, &(track, separation)) in tracks.iter().enumerate() {
        for leg in flown(track, separation, within_s) {
            let reach_m = separation.distance_m + leg.slack + 2.0 * TRACK_TOLERANCE_M;
            let piece_m = (PIECE_SEPARATIONS * separation.distance_m).max(shortest);
            leg.for_each_stretch(piece_m, |stretch| {
                pieces.push(AircraftPiece {
                    aircraft,
                    leg: *stretch,
                    reach_m,
                });
                true
            });
        }
    }
    let ids = tracks.iter().map(|(t, _)| t.id.clone()).collect();
    let separations = tracks.iter().map(|&(_, s)| s).collect();
    FiledPieces::new(ids, separations, pieces)
}

/// The other aircraft of `tracks`, each kept at the separation given with it, as the world
/// holds them while the planned aircraft flies within `within_s` (see [`filed`]), on their
/// clock.
#[must_use]
pub fn airborne(tracks: &[(&Track, Separation)], within_s: (f64, f64)) -> Airborne {
    let filed = filed(tracks, within_s);
    let avoided = vec![true; filed.ids().len()];
    Airborne::new(vec![View {
        filed: std::sync::Arc::new(filed),
        offset_s: 0.0,
        own: Separation::NONE,
        avoided,
    }])
}

/// The legs of `track` flown, widened by the buffer of `separation`, at some time in
/// `within_s`.
fn flown(
    track: &Track,
    separation: Separation,
    within_s: (f64, f64),
) -> impl Iterator<Item = &TimedLeg> {
    track.legs.iter().filter(move |leg| {
        leg.ta - separation.time_s <= within_s.1 && within_s.0 <= leg.tb + separation.time_s
    })
}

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
    fn no_separation_and_many_aircraft_make_a_bounded_number_of_pieces() {
        let none = Separation {
            distance_m: 0.0,
            time_s: 0.0,
        };
        // A zero separation cut pieces of no length: the shortest piece bounds them.
        let b = line("b", [0.0, 0.0], [30_000.0, 0.0], 0.0, 50.0);
        assert_eq!(airborne(&[(&b, none)], ALWAYS).len(), 60);
        // Many long tracks: lengthened pieces keep the total within the bound.
        let fleet: Vec<Track> = (0..50)
            .map(|i| line("f", [0.0, f64::from(i)], [1e7, f64::from(i)], 0.0, 50.0))
            .collect();
        let avoided: Vec<(&Track, Separation)> = fleet.iter().map(|t| (t, none)).collect();
        let chords: usize = fleet.iter().map(|t| t.legs.len()).sum();
        let pieces = airborne(&avoided, ALWAYS).len();
        assert!(pieces <= MAX_AIRCRAFT_PIECES + chords, "{pieces}");
        // Only what is flown (buffer included) while the planned aircraft may fly.
        assert_eq!(airborne(&[(&b, SEP)], (1000.0, 2000.0)).len(), 0);
        assert_eq!(airborne(&[(&b, SEP)], (600.0, 2000.0)).len(), 15);
    }

    /// A leg is blocked by another aircraft exactly when, at some moment, it comes nearer
    /// than the separation to where the other is within the buffer: judged on random legs near
    /// them against the leg sampled every ~5 m (the other's place within the buffer of each sample
    /// as a segment), blocked whenever sampling finds them 1 m inside, free whenever it finds
    /// them 20 m outside the separation and the tracks' tolerance.
    #[test]
    fn a_leg_is_blocked_exactly_when_it_comes_within_the_separation() {
        use crate::model::world::World;
        use crate::model::world::tests::{bounds, paper_vehicle};
        use proptest::prelude::*;
        use proptest::test_runner::{Config, TestRunner};
        let others = [
            line("b", [0.0, 40_000.0], [90_000.0, 40_000.0], 0.0, 50.0),
            line("c", [50_000.0, 0.0], [50_000.0, 90_000.0], 300.0, 70.0),
        ];
        let avoided: Vec<(&Track, Separation)> = others.iter().map(|t| (t, SEP)).collect();
        let world = World::new(bounds(), paper_vehicle(), Vec::new())
            .unwrap()
            .with_traffic(std::sync::Arc::new(airborne(&avoided, ALWAYS)));
        // Legs passing near one of the others (within 1.6 km of where it is, within 60 s),
        // so that many come close to the separation either way.
        let leg = (
            0..2usize,
            0.0..1.0f64,
            (0.0..1600.0f64, 0.0..std::f64::consts::TAU),
            (-60.0..60.0f64, 0.0..std::f64::consts::TAU, 10.0..3000.0f64),
        );
        let mut runner = TestRunner::new(Config::with_cases(512));
        runner
            .run(&leg, |(k, along, (r, bearing), (dt, heading, length))| {
                let theirs = &others[k].legs[0];
                let u = theirs.ta + (theirs.tb - theirs.ta) * along;
                let mid = theirs.at(u) + nalgebra::Vector2::new(bearing.cos(), bearing.sin()) * r;
                let half = nalgebra::Vector2::new(heading.cos(), heading.sin()) * (length / 2.0);
                let (a, b) = (mid - half, mid + half);
                let ta = u + dt - length / 2.0 / 50.0;
                let mine = line("a", [a.x, a.y], [b.x, b.y], ta, 50.0);
                let leg = &mine.legs[0];
                let mut nearest = f64::INFINITY;
                for k in 0..=800 {
                    let t = leg.ta + (leg.tb - leg.ta) * f64::from(k) / 800.0;
                    let p = leg.at(t);
                    // Each other flies one straight leg: within the buffer of t it is on the
                    // segment between where it is at t ∓ the buffer (its ends clamped).
                    for other in others.iter().flat_map(|o| &o.legs) {
                        if other.ta - SEP.time_s > t || t > other.tb + SEP.time_s {
                            continue;
                        }
                        let (a, b) = (other.at(t - SEP.time_s), other.at(t + SEP.time_s));
                        let ab = b - a;
                        let u = if ab.norm_squared() > 0.0 {
                            ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
                        } else {
                            0.0
                        };
                        nearest = nearest.min((p - (a + ab * u)).norm());
                    }
                }
                let blocked = world.moving_blocks(&mine.legs[0], 0.0, 0.0);
                if nearest < SEP.distance_m - 1.0 {
                    prop_assert!(blocked, "{nearest} m apart, not blocked");
                }
                if nearest > SEP.distance_m + 2.0 * TRACK_TOLERANCE_M + 20.0 {
                    prop_assert!(!blocked, "{nearest} m apart, blocked");
                }
                Ok(())
            })
            .unwrap();
    }
}
