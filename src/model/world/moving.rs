//! The world's checks of flown legs and paths against what moves or has a window (threats,
//! no-fly zones and other aircraft, each as it is when the aircraft passes): where and when
//! they are met ([`Meeting`]), how near they come, and the exposure to them.

use super::motion::{MOVING_ARC_TOLERANCE_M, Motion, RelativeLeg, TimedLeg, for_each_timed_piece};
use super::space_time::{SpaceTimeIndex, Swept};
use super::threat_times::{MovingThreat, ThreatTimes};
use super::{Encounter, Threat, ThreatCircles, World, Zone};
use crate::error::PlanError;
use crate::model::geometry::{Point, segment_disk_interval, segment_point_distance};
use crate::model::path::{PathElement, flown_path};
use crate::model::polygon::KeptTo;
use nalgebra::Vector2;

/// How long the moving threats' index covers, in crossings of the bounds' diagonal at the
/// vehicle's speed: a route flies few (the paper's about one); a query past it meets every
/// threat, as all did before the index.
const THREAT_HORIZON_CROSSINGS: f64 = 4.0;

/// What `zone` sweeps: its polygon's box moved along its velocity over its window (its own
/// box whatever the window when it stays).
fn zone_swept(zone: &Zone) -> Swept {
    let (from, until) = zone.motion.window();
    let (lo, hi) = zone.polygon.bounding_box();
    let (d1, d2) = if from.is_finite() && until.is_finite() {
        (zone.motion.offset_at(from), zone.motion.offset_at(until))
    } else {
        (Vector2::zeros(), Vector2::zeros())
    };
    let (lo, hi) = (lo + d1.inf(&d2), hi + d1.sup(&d2));
    Swept {
        lo,
        hi,
        from,
        until,
        speed_mps: zone.motion.velocity().norm(),
    }
}

/// Where and when a flown path comes nearest a moving threat ([`World::nearest_moving`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearestMoving<'w> {
    /// The threat's id.
    pub id: &'w str,
    /// The path's signed clearance from its circle then, metres (negative inside).
    pub clearance: f64,
    /// Where the aircraft is then.
    pub position: Point,
    /// When, seconds.
    pub time_s: f64,
}

/// Where and when a flown path meets a moving threat or zone.
#[derive(Debug, Clone, PartialEq)]
pub struct Meeting {
    /// The threat's or zone's id.
    pub id: String,
    /// When, seconds.
    pub time_s: f64,
    /// Where the aircraft is then.
    pub position: Point,
}

/// What a leg meets first, seen from it (with a zone, the margin it was met within; with an
/// aircraft, where they come closest); where and when are worked out only when asked for
/// ([`Hit::meeting`]).
enum Hit<'a> {
    Threat(&'a MovingThreat, RelativeLeg),
    Zone(&'a Zone, RelativeLeg, f64),
    Aircraft(&'a str, Encounter),
}

impl Hit<'_> {
    /// Where and when `leg` meets it first.
    fn meeting(&self, leg: &TimedLeg) -> Meeting {
        let (id, t) = match self {
            Hit::Aircraft(id, e) => {
                return Meeting {
                    id: (*id).to_owned(),
                    time_s: e.time_s,
                    position: e.position,
                };
            }
            Hit::Threat(moving, rel) => (
                &moving.threat.id,
                rel.time_at(rel.closest_fraction(&moving.circles.center)),
            ),
            Hit::Zone(zone, rel, margin) => {
                let line = rel.line();
                let length = line.length();
                let along = zone.polygon.first_within(&line, *margin).unwrap_or(0.0);
                (
                    &zone.id,
                    rel.time_at(if length > 0.0 { along / length } else { 0.0 }),
                )
            }
        };
        Meeting {
            id: id.clone(),
            time_s: t,
            position: leg.at(t),
        }
    }
}

/// Whether `leg` comes within `keep` (and the threat's drift over `lead` seconds) of
/// `moving`'s lethal circle as it is then.
fn threat_hit<'a>(
    moving: &'a MovingThreat,
    leg: &TimedLeg,
    keep: f64,
    lead: f64,
) -> Option<Hit<'a>> {
    let motion = &moving.threat.motion;
    let rel = motion.relative(leg, lead)?;
    let reach = moving.circles.lethal_radius + keep + motion.drift(lead);
    (segment_point_distance(&rel.start, &rel.end, &moving.circles.center) < reach)
        .then_some(Hit::Threat(moving, rel))
}

/// Whether `leg` comes within `keep` (and the zone's drift over `lead` seconds) of `zone` as
/// it is then.
fn zone_hit<'a>(zone: &'a Zone, leg: &TimedLeg, keep: f64, lead: f64) -> Option<Hit<'a>> {
    let rel = zone.motion.relative(leg, lead)?;
    let margin = keep + zone.motion.drift(lead);
    // Most zones are far from the leg: their bounding circle says so at once.
    let (lo, hi) = zone.polygon.bounding_box();
    let extent = (hi - lo).norm() / 2.0;
    if segment_point_distance(&rel.start, &rel.end, &nalgebra::center(&lo, &hi)) > extent + margin {
        return None;
    }
    (!zone
        .polygon
        .clear_of_path(std::slice::from_ref(&rel.line()), margin))
    .then_some(Hit::Zone(zone, rel, margin))
}

/// What may be met near a stretch of path (see [`World::near_element`]): moving threats,
/// moving zones and other aircraft's pieces (by their place in [`World::traffic`]).
struct Near<'a> {
    threats: Vec<&'a MovingThreat>,
    zones: Vec<&'a Zone>,
    aircraft: Vec<usize>,
}

impl World {
    /// Whether anything in this world changes with time (a moving or windowed threat or zone).
    #[must_use]
    pub fn has_time(&self) -> bool {
        !self.moving.is_empty() || !self.moving_no_fly.is_empty() || !self.traffic.is_empty()
    }

    /// Refuses a goal that a threat or zone holds from before the earliest arrival (at
    /// `earliest_s`, straight there) and for ever after: it does not move, its window opens
    /// by then and never closes, so no route can arrive.
    ///
    /// # Errors
    /// `goal_in_threat` or `goal_in_zone`.
    pub fn check_goal_held_from(&self, goal: &Point, earliest_s: f64) -> Result<(), PlanError> {
        let for_good = |m: &Motion| {
            m.velocity() == Vector2::zeros()
                && m.active_until_s.is_none()
                && m.active_from_s.is_none_or(|from| from <= earliest_s)
        };
        if let Some(m) = self.moving.iter().find(|m| {
            for_good(&m.threat.motion)
                && (goal - m.circles.center).norm() < m.circles.keep_out_radius
        }) {
            return Err(PlanError::GoalInThreat {
                threat_id: m.threat.id.clone(),
            });
        }
        let margin = self.vehicle.safety_margin_m;
        if let Some(z) = self
            .moving_no_fly
            .iter()
            .find(|z| for_good(&z.motion) && !z.polygon.clear_of_point(goal, margin))
        {
            return Err(PlanError::GoalInZone {
                zone_id: z.id.clone(),
            });
        }
        Ok(())
    }

    /// The index of the moving and windowed zones by place and time, built when first asked
    /// for.
    fn zone_times(&self) -> &SpaceTimeIndex {
        self.zone_times
            .get_or_init(|| SpaceTimeIndex::new(self.moving_no_fly.iter().map(zone_swept)))
    }

    /// The index of the moving and windowed threats by place and time, built when first asked
    /// for at time `t`: its slabs begin a slab before `t` and span
    /// [`THREAT_HORIZON_CROSSINGS`] crossings of the bounds (a query outside meets them all).
    fn threat_times(&self, t: f64) -> &ThreatTimes {
        self.threat_times.get_or_init(|| {
            let crossing_s = (self.bounds.max - self.bounds.min).norm() / self.vehicle.speed_mps;
            let span_s = THREAT_HORIZON_CROSSINGS * crossing_s;
            ThreatTimes::new(&self.moving, t, span_s)
        })
    }

    /// Every threat, those that stay and those that move.
    pub fn all_threats(&self) -> impl Iterator<Item = &Threat> {
        self.threats
            .iter()
            .chain(self.moving.iter().map(|m| &m.threat))
    }

    /// Every applicable no-fly zone, those that stay and those that move.
    pub fn all_no_fly(&self) -> impl Iterator<Item = &Zone> {
        self.no_fly.iter().chain(&self.moving_no_fly)
    }

    /// The first moving threat or zone `leg` comes within reach of, by how near it may come:
    /// the safety margin plus `extra` metres from a lethal circle or zone, plus how far the
    /// object drifts in `lead` seconds (for legs whose times are only known to `lead`).
    #[must_use]
    pub fn moving_hit(&self, leg: &TimedLeg, extra: f64, lead: f64) -> Option<Meeting> {
        self.first_hit(leg, extra, lead).map(|hit| hit.meeting(leg))
    }

    /// Whether [`World::moving_hit`] finds anything (without working out where and when:
    /// the search only asks whether).
    #[must_use]
    pub fn moving_blocks(&self, leg: &TimedLeg, extra: f64, lead: f64) -> bool {
        self.first_hit(leg, extra, lead).is_some()
    }

    fn first_hit(&self, leg: &TimedLeg, extra: f64, lead: f64) -> Option<Hit<'_>> {
        let keep = self.vehicle.safety_margin_m + extra + leg.slack;
        if !self.moving.is_empty() {
            let times = self.threat_times(leg.ta - lead);
            let mut hit = None;
            leg.for_each_stretch(times.cell_m(), |stretch| {
                let span = (stretch.a.inf(&stretch.b), stretch.a.sup(&stretch.b));
                let (moving, when) = (&self.moving, (stretch.ta, stretch.tb));
                times.for_each_near(moving, span, when, keep, lead, |i| {
                    hit = threat_hit(&moving[i], stretch, keep, lead);
                    hit.is_none()
                });
                hit.is_none()
            });
            if hit.is_some() {
                return hit;
            }
        }
        // A zone is met within its margin, which grows by its drift over the lead; a long leg
        // is looked at a cell at a time.
        let index = self.zone_times();
        let reach = Vector2::repeat(keep + index.fastest_mps * lead);
        let mut found = None;
        leg.for_each_stretch(index.cell_m(), |stretch| {
            let (lo, hi) = (
                stretch.a.inf(&stretch.b) - reach,
                stretch.a.sup(&stretch.b) + reach,
            );
            index.for_each_near(lo, hi, (stretch.ta, stretch.tb), lead, |i| {
                found = zone_hit(&self.moving_no_fly[i], stretch, keep, lead);
                found.is_none()
            });
            found.is_none()
        });
        found.or_else(|| {
            self.traffic
                .first_hit(leg, keep, lead)
                .map(|(i, e)| Hit::Aircraft(self.traffic.id_of(i), e))
        })
    }

    /// The first of `near`'s threats, zones and aircraft that `leg` comes within reach of
    /// (see [`World::moving_hit`]).
    fn hit_among<'a>(&'a self, leg: &TimedLeg, near: &Near<'a>) -> Option<Hit<'a>> {
        let keep = self.vehicle.safety_margin_m + leg.slack;
        near.threats
            .iter()
            .find_map(|m| threat_hit(m, leg, keep, 0.0))
            .or_else(|| near.zones.iter().find_map(|z| zone_hit(z, leg, keep, 0.0)))
            .or_else(|| {
                near.aircraft.iter().find_map(|&i| {
                    self.traffic
                        .piece_hit(i, leg, keep, 0.0)
                        .map(|e| Hit::Aircraft(self.traffic.id_of(i), e))
                })
            })
    }

    /// The moving threats, zones and aircraft pieces that may come within `reach` of
    /// `element` (plus their lethal radius, extent or separation) while it is flown from `ts`
    /// to `te`: the element's bounding circle against the segment each threat's or zone's
    /// centre sweeps meanwhile, the aircraft by their index. The others need no closer look.
    fn near_element(&self, element: &PathElement, ts: f64, te: f64, reach: f64) -> Near<'_> {
        let (lo, hi) = element.bounding_box();
        let (center, radius) = (nalgebra::center(&lo, &hi), (hi - lo).norm() / 2.0);
        let swept_within = |motion: &Motion, from: Point, distance: f64| {
            let (start, until) = motion.window();
            let (t1, t2) = (ts.max(start), te.min(until));
            t1 <= t2
                && segment_point_distance(
                    &(from + motion.offset_at(t1)),
                    &(from + motion.offset_at(t2)),
                    &center,
                ) <= distance
        };
        let mut threats = Vec::new();
        if !self.moving.is_empty() {
            self.threat_times(ts).for_each_near(
                &self.moving,
                (lo, hi),
                (ts, te),
                reach,
                0.0,
                |i| {
                    let m = &self.moving[i];
                    let distance = radius + reach + m.circles.lethal_radius;
                    if swept_within(&m.threat.motion, m.circles.center, distance) {
                        threats.push(m);
                    }
                    true
                },
            );
        }
        let widen = Vector2::repeat(reach);
        let mut zones = Vec::new();
        self.zone_times()
            .for_each_near(lo - widen, hi + widen, (ts, te), 0.0, |i| {
                let z = &self.moving_no_fly[i];
                let (zlo, zhi) = z.polygon.bounding_box();
                let extent = (zhi - zlo).norm() / 2.0;
                if swept_within(
                    &z.motion,
                    nalgebra::center(&zlo, &zhi),
                    radius + reach + extent,
                ) {
                    zones.push(z);
                }
                true
            });
        Near {
            threats,
            zones,
            aircraft: self.traffic.near(lo, hi, (ts, te), reach),
        }
    }

    /// Length of `leg` inside the moving threats' exposure circles as they are while it is
    /// flown, metres (overlapping circles each counted).
    #[must_use]
    pub fn moving_exposure(&self, leg: &TimedLeg) -> f64 {
        let length = (leg.b - leg.a).norm();
        let duration = leg.tb - leg.ta;
        if duration <= 0.0 {
            return 0.0;
        }
        let mut exposure = 0.0;
        if self.moving.is_empty() {
            return exposure;
        }
        let span = (leg.a.inf(&leg.b), leg.a.sup(&leg.b));
        self.threat_times(leg.ta).for_each_near(
            &self.moving,
            span,
            (leg.ta, leg.tb),
            0.0,
            0.0,
            |i| {
                let moving = &self.moving[i];
                let inside = moving.threat.motion.relative(leg, 0.0).and_then(|rel| {
                    let (u0, u1) = segment_disk_interval(
                        &rel.start,
                        &rel.end,
                        &moving.circles.center,
                        moving.circles.exposure_radius,
                    )?;
                    Some(rel.time_at(u1) - rel.time_at(u0))
                });
                exposure += inside.map_or(0.0, |s| s / duration * length);
                true
            },
        );
        exposure
    }

    /// The first moving threat or zone a flown path from `t0` comes nearer than the safety
    /// margin to, at the time it is flown.
    #[must_use]
    pub fn path_meets_moving(&self, path: &[PathElement], t0: f64) -> Option<Meeting> {
        if !self.has_time() {
            return None;
        }
        let speed = self.vehicle.speed_mps;
        let reach = self.vehicle.safety_margin_m + MOVING_ARC_TOLERANCE_M;
        // A long line is looked at in pieces of about a cell of the zones' index, each
        // meeting only the zones near it while it is flown.
        let piece_m = self.zone_times().cell_m().min(self.traffic.cell_m());
        let mut t = t0;
        for element in path {
            let pieces = match *element {
                PathElement::Line { start, end } if element.length() > piece_m => {
                    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                    let n = (element.length() / piece_m).ceil() as usize;
                    #[allow(clippy::cast_precision_loss)]
                    let at = |k: usize| start + (end - start) * (k as f64 / n as f64);
                    (0..n)
                        .map(|k| PathElement::Line {
                            start: at(k),
                            end: at(k + 1),
                        })
                        .collect()
                }
                _ => vec![*element],
            };
            for piece in &pieces {
                let te = t + piece.length() / speed;
                if let Some(met) = self.piece_meets_moving(piece, t, te, reach) {
                    return Some(met);
                }
                t = te;
            }
        }
        None
    }

    /// The first moving threat or zone `element`, flown from `ts` to `te`, comes nearer
    /// than the safety margin to (`reach` covers it with the chords' bulge).
    fn piece_meets_moving(
        &self,
        element: &PathElement,
        ts: f64,
        te: f64,
        reach: f64,
    ) -> Option<Meeting> {
        let near = self.near_element(element, ts, te, reach);
        if near.threats.is_empty() && near.zones.is_empty() && near.aircraft.is_empty() {
            return None;
        }
        let mut met = None;
        let speed = self.vehicle.speed_mps;
        for_each_timed_piece(std::slice::from_ref(element), ts, speed, |piece| {
            met = self.hit_among(piece, &near).map(|hit| hit.meeting(piece));
            met.is_none()
        });
        met
    }

    /// [`World::path_meets_moving`] for `waypoints` flown from `t0` leaving along
    /// `start_angle` at the minimum turn radius; `None` too when they cannot be flown.
    #[must_use]
    pub fn waypoints_meet_moving(
        &self,
        waypoints: &[Point],
        start_angle: Option<f64>,
        t0: f64,
    ) -> Option<Meeting> {
        if !self.has_time() {
            return None;
        }
        let path = flown_path(waypoints, start_angle, self.vehicle.min_turn_radius_m).ok()?;
        self.path_meets_moving(&path, t0)
    }

    /// The smallest clearance of a flown path from `t0` from the moving threats' lethal
    /// circles as they are when it passes, metres (negative inside); `None` without any.
    #[must_use]
    pub fn moving_clearance(&self, path: &[PathElement], t0: f64) -> Option<f64> {
        self.nearest_moving(path, t0, |c| c.lethal_radius)
            .map(|n| n.clearance)
    }

    /// Where and when a flown path from `t0` comes nearest a moving threat's circle of the
    /// radius `radius` picks, as the threat is then (arcs as chords, their bulge taken off
    /// the clearance); `None` without moving threats or path.
    #[must_use]
    pub fn nearest_moving(
        &self,
        path: &[PathElement],
        t0: f64,
        radius: impl Fn(&ThreatCircles) -> f64,
    ) -> Option<NearestMoving<'_>> {
        if self.moving.is_empty() || path.is_empty() {
            return None;
        }
        let mut nearest: Option<NearestMoving<'_>> = None;
        for_each_timed_piece(path, t0, self.vehicle.speed_mps, |piece| {
            for moving in &self.moving {
                if let Some(rel) = moving.threat.motion.relative(piece, 0.0) {
                    let u = rel.closest_fraction(&moving.circles.center);
                    let d = (rel.start + (rel.end - rel.start) * u - moving.circles.center).norm();
                    let clearance = d - piece.slack - radius(&moving.circles);
                    if nearest.as_ref().is_none_or(|n| clearance < n.clearance) {
                        let time_s = rel.time_at(u);
                        nearest = Some(NearestMoving {
                            id: &moving.threat.id,
                            clearance,
                            position: piece.at(time_s),
                            time_s,
                        });
                    }
                }
            }
            true
        });
        nearest
    }

    /// Where and when a flown path from `t0` comes nearest moving `zone`'s boundary as the
    /// zone is then: its signed clearance (negative: the depth inside), the position and the
    /// time; `None` when the zone is never there while the path is flown.
    #[must_use]
    pub fn nearest_moving_zone(
        &self,
        zone: &Zone,
        path: &[PathElement],
        t0: f64,
    ) -> Option<(f64, Point, f64)> {
        let (mut pieces, mut lines) = (Vec::new(), Vec::new());
        for_each_timed_piece(path, t0, self.vehicle.speed_mps, |piece| {
            if let Some(rel) = zone.motion.relative(piece, 0.0) {
                lines.push(rel.line());
                pieces.push((*piece, rel));
            }
            true
        });
        let (clearance, k, along) = zone.polygon.nearest_on_path(&lines, KeptTo::Outside)?;
        let (piece, rel) = &pieces[k];
        let length = lines[k].length();
        let time_s = rel.time_at(if length > 0.0 { along / length } else { 0.0 });
        Some((clearance - piece.slack, piece.at(time_s), time_s))
    }

    /// The first moving zone whose interior a flown path from `t0` enters, margin aside, as
    /// it is when the path passes: the truth a simulation is judged by.
    #[must_use]
    pub fn moving_zone_crossed(&self, path: &[PathElement], t0: f64) -> Option<&str> {
        let mut crossed = None;
        for_each_timed_piece(path, t0, self.vehicle.speed_mps, |piece| {
            crossed = self.moving_no_fly.iter().find(|z| {
                z.motion
                    .relative(piece, 0.0)
                    .is_some_and(|rel| !z.polygon.stays_out_of_interior(&rel.line()))
            });
            crossed.is_none()
        });
        crossed.map(|z| z.id.as_str())
    }

    /// Exposure of a flown path from `t0` to the moving threats, metres.
    #[must_use]
    pub fn path_moving_exposure(&self, path: &[PathElement], t0: f64) -> f64 {
        let mut total = 0.0;
        if !self.moving.is_empty() {
            for_each_timed_piece(path, t0, self.vehicle.speed_mps, |piece| {
                total += self.moving_exposure(piece);
                true
            });
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::polygon::Polygon;
    use crate::model::world::tests::{bounds, paper_vehicle, threat};

    /// The space-time index offers every zone that can be in a box during a span, once:
    /// checked against every zone's swept box and window on random zones (some moving, some
    /// for ever) and random queries.
    #[test]
    fn the_space_time_index_offers_every_zone_that_can_be_there_then_once() {
        use proptest::prelude::*;
        use proptest::test_runner::{Config, TestRunner};
        let zone = (
            (-5e4..5e4f64, -5e4..5e4f64, 10.0..5e3f64),
            prop::option::of((-50.0..50.0f64, -50.0..50.0f64)),
            prop::option::of((-1e4..1e4f64, 0.0..2e3f64)),
        );
        let query = (
            -6e4..6e4f64,
            -6e4..6e4f64,
            0.0..2e4f64,
            -1e4..1e4f64,
            0.0..3e3f64,
        );
        let mut runner = TestRunner::new(Config::with_cases(64));
        runner
            .run(
                &(
                    prop::collection::vec(zone, 1..60),
                    prop::collection::vec(query, 20),
                ),
                |(zones, queries)| {
                    let zones: Vec<Zone> = zones
                        .iter()
                        .map(|&((x, y, side), velocity, window)| {
                            let ring = [
                                Point::new(x, y),
                                Point::new(x + side, y),
                                Point::new(x + side, y + side),
                                Point::new(x, y + side),
                            ];
                            Zone {
                                id: "z".into(),
                                polygon: Polygon::new("z", &ring).unwrap(),
                                motion: Motion {
                                    velocity_mps: velocity.map(|(vx, vy)| [vx, vy]),
                                    active_from_s: window.map(|(from, _)| from),
                                    active_until_s: window.map(|(from, span)| from + span),
                                },
                            }
                        })
                        .collect();
                    let index = SpaceTimeIndex::new(zones.iter().map(zone_swept));
                    for &(x, y, side, t, span) in &queries {
                        let (lo, hi) = (Point::new(x, y), Point::new(x + side, y + side));
                        let mut offered = vec![0; zones.len()];
                        index.for_each_near(lo, hi, (t, t + span), 0.0, |i| {
                            offered[i] += 1;
                            true
                        });
                        for (i, z) in zones.iter().enumerate() {
                            prop_assert!(
                                offered[i] <= 1,
                                "zone {} offered {} times",
                                i,
                                offered[i]
                            );
                            // Where the zone is at the times of the span it exists, sampled.
                            let (from, until) = z.motion.window();
                            let (t1, t2) = (t.max(from), (t + span).min(until));
                            let (zlo, zhi) = z.polygon.bounding_box();
                            let there = t1 <= t2
                                && (0..=16).any(|k| {
                                    let at = t1 + (t2 - t1) * f64::from(k) / 16.0;
                                    let d = z.motion.offset_at(at);
                                    zlo.x + d.x <= hi.x
                                        && lo.x <= zhi.x + d.x
                                        && zlo.y + d.y <= hi.y
                                        && lo.y <= zhi.y + d.y
                                });
                            prop_assert!(!there || offered[i] == 1, "zone {} missed", i);
                        }
                    }
                    Ok(())
                },
            )
            .unwrap();
    }

    fn moving(id: &str, x: f64, y: f64, velocity: [f64; 2]) -> Threat {
        Threat {
            motion: Motion {
                velocity_mps: Some(velocity),
                ..Motion::default()
            },
            ..threat(id, x, y)
        }
    }

    #[test]
    fn a_leg_is_judged_against_where_the_threat_is_when_it_passes() {
        // The paper's threat (lethal 4 km + Ru 5 km = 9 km) starts 30 km north of the leg
        // and comes south at 50 m/s: at the leg (y = 10 km) after 600 s.
        let mut vehicle = paper_vehicle();
        vehicle.speed_mps = 100.0;
        let world = World::new(
            bounds(),
            vehicle,
            vec![moving("m", 50_000.0, 40_000.0, [0.0, -50.0])],
        )
        .unwrap();
        assert!(world.has_time() && world.threats.is_empty());
        // Flown at 100 m/s from x = 0: at x = 50 km at 500 s, when the threat's centre is
        // at y = 15 km, 5 km from the leg: inside its lethal circle.
        let early = TimedLeg::flown(
            Point::new(0.0, 10_000.0),
            Point::new(100_000.0, 10_000.0),
            0.0,
            100.0,
        );
        let hit = world.moving_hit(&early, 0.0, 0.0).unwrap();
        assert_eq!(hit.id, "m");
        assert!((hit.position.y - 10_000.0).abs() < 1e-9);
        // Flown 1000 s later, the threat has passed south of the leg by 20 km.
        let late = TimedLeg {
            ta: 1000.0,
            tb: 2000.0,
            ..early
        };
        assert!(world.moving_hit(&late, 0.0, 0.0).is_none());
        // Its window closed before the leg: no hit whenever it flies.
        let gone = World::new(
            bounds(),
            vehicle,
            vec![Threat {
                motion: Motion {
                    velocity_mps: Some([0.0, -50.0]),
                    active_from_s: None,
                    active_until_s: Some(100.0),
                },
                ..threat("m", 50_000.0, 40_000.0)
            }],
        )
        .unwrap();
        assert!(gone.moving_hit(&early, 0.0, 0.0).is_none());
    }

    #[test]
    fn merging_sightings_keeps_what_moves() {
        let world = World::new(
            bounds(),
            paper_vehicle(),
            vec![moving("m", 50_000.0, 40_000.0, [0.0, -50.0])],
        )
        .unwrap();
        let sighted = crate::model::world::Sighting::Threat(threat("s", 20_000.0, 20_000.0));
        let merged = world.with_sightings([&sighted]).unwrap();
        assert_eq!(merged.moving.len(), 1, "the moving threat is still there");
        assert_eq!(merged.threats.len(), 1, "and the sighted one stays still");
        let finer = merged.rebuilt(merged.vehicle, merged.all_threats().cloned().collect());
        assert_eq!(finer.unwrap().moving.len(), 1);
    }
}
