//! Time in the world: how threats and zones move in straight lines or exist only for a window
//! ([`Motion`]), and the aircraft's timed legs ([`TimedLeg`]) and how they look from a moving
//! object. The aircraft flies at constant speed, so its time anywhere on a path follows from
//! the distance flown; the checks against what moves are in `moving.rs`.

use super::finite;
use crate::error::PlanError;
use crate::model::geometry::Point;
use crate::model::path::PathElement;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// Fastest a threat or zone may move, metres per second: past anything a station tracks (six
/// times the speed of sound), and what keeps every position it is at within a window finite.
pub const MAX_OBJECT_SPEED_MPS: f64 = 2000.0;

/// Furthest a window may begin or end from t = 0, seconds (about 116 days).
pub const MAX_WINDOW_S: f64 = 1e7;

/// How a threat or zone changes with time; the default stays where it is for ever.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Motion {
    /// Velocity `[vx, vy]`, metres per second east and north: the `center` (or `polygon`)
    /// given is where it is at t = 0, and it moves in a straight line (absent: it stays). At
    /// most 2000 m/s in all.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = Option<Vec<f64>>, min_items = 2, max_items = 2))]
    pub velocity_mps: Option<[f64; 2]>,
    /// Mission time from which it exists, seconds (inclusive; always before when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(minimum = -1e7, maximum = 1e7))]
    pub active_from_s: Option<f64>,
    /// Mission time until which it exists, seconds (inclusive; for ever when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(minimum = -1e7, maximum = 1e7))]
    pub active_until_s: Option<f64>,
}

impl Motion {
    /// Whether it is the same at every time: no velocity (or a zero one) and no window.
    #[must_use]
    pub fn is_static(&self) -> bool {
        self.velocity() == Vector2::zeros()
            && self.active_from_s.is_none()
            && self.active_until_s.is_none()
    }

    /// Its velocity, metres per second.
    #[must_use]
    pub fn velocity(&self) -> Vector2<f64> {
        self.velocity_mps
            .map_or_else(Vector2::zeros, |[x, y]| Vector2::new(x, y))
    }

    /// How far it has moved from where it was at t = 0, at time `t`.
    #[must_use]
    pub fn offset_at(&self, t: f64) -> Vector2<f64> {
        self.velocity() * t
    }

    /// When it exists: `[from, until]`, unbounded ends infinite.
    #[must_use]
    pub fn window(&self) -> (f64, f64) {
        (
            self.active_from_s.unwrap_or(f64::NEG_INFINITY),
            self.active_until_s.unwrap_or(f64::INFINITY),
        )
    }

    /// Whether it exists at time `t`.
    #[must_use]
    pub fn active_at(&self, t: f64) -> bool {
        let (from, until) = self.window();
        from <= t && t <= until
    }

    /// Validates the fields of item `at` (e.g. `threats[2]`): finite numbers, a speed of at
    /// most [`MAX_OBJECT_SPEED_MPS`], a window within [`MAX_WINDOW_S`] of t = 0 that does not
    /// end before it starts.
    ///
    /// # Errors
    /// `invalid_input` naming `at.velocity_mps[0]`, `at.velocity_mps`, `at.active_from_s`, ….
    pub fn check(&self, at: &str) -> Result<(), PlanError> {
        if let Some([x, y]) = self.velocity_mps {
            finite(&format!("{at}.velocity_mps[0]"), x)?;
            finite(&format!("{at}.velocity_mps[1]"), y)?;
            // Compared per axis first: the norm of two huge components overflows.
            if x.abs() > MAX_OBJECT_SPEED_MPS
                || y.abs() > MAX_OBJECT_SPEED_MPS
                || x.hypot(y) > MAX_OBJECT_SPEED_MPS
            {
                return Err(PlanError::invalid(
                    format!("{at}.velocity_mps"),
                    format!("must be at most {MAX_OBJECT_SPEED_MPS} m/s"),
                ));
            }
        }
        for (name, time) in [
            ("active_from_s", self.active_from_s),
            ("active_until_s", self.active_until_s),
        ] {
            if let Some(t) = time {
                let field = format!("{at}.{name}");
                if finite(&field, t)?.abs() > MAX_WINDOW_S {
                    return Err(PlanError::invalid(
                        field,
                        format!("must be within {MAX_WINDOW_S} s of t = 0"),
                    ));
                }
            }
        }
        let (from, until) = self.window();
        if from > until {
            return Err(PlanError::invalid(
                format!("{at}.active_until_s"),
                "must not be before active_from_s",
            ));
        }
        Ok(())
    }

    /// The part of `leg` during which it exists (its window widened by `lead` seconds each
    /// way), seen from it: the aircraft's place then relative to where the object was at
    /// t = 0, at the part's start and end, with the part's times; `None` when it never exists
    /// during the leg.
    pub(super) fn relative(&self, leg: &TimedLeg, lead: f64) -> Option<RelativeLeg> {
        let (from, until) = self.window();
        let (t1, t2) = (leg.ta.max(from - lead), leg.tb.min(until + lead));
        if t1 > t2 {
            return None;
        }
        Some(RelativeLeg {
            start: leg.at(t1) - self.offset_at(t1),
            end: leg.at(t2) - self.offset_at(t2),
            t1,
            t2,
        })
    }

    /// How far it moves in `lead` seconds: what a check `lead` seconds unsure of the time
    /// adds to its reach.
    pub(super) fn drift(&self, lead: f64) -> f64 {
        self.velocity().norm() * lead
    }
}

/// A straight piece of a flown path in space and time: the aircraft goes from `a` at `ta` to
/// `b` at `tb` at constant speed, within `slack` metres of that line at every moment (0 on a
/// line; an arc's bulge when it stands for a piece of arc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedLeg {
    /// Where it starts.
    pub a: Point,
    /// Where it ends.
    pub b: Point,
    /// When it starts, seconds.
    pub ta: f64,
    /// When it ends, seconds.
    pub tb: f64,
    /// How far the aircraft may be from the line, metres.
    pub slack: f64,
}

impl TimedLeg {
    /// The leg from `a` at `ta` to `b`, flown at `speed_mps`.
    #[must_use]
    pub fn flown(a: Point, b: Point, ta: f64, speed_mps: f64) -> Self {
        TimedLeg {
            a,
            b,
            ta,
            tb: ta + (b - a).norm() / speed_mps,
            slack: 0.0,
        }
    }

    /// Calls `visit` with the leg cut into stretches of at most `stretch_m` (each with the
    /// leg's slack), in the order flown, until it returns false.
    pub fn for_each_stretch(&self, stretch_m: f64, mut visit: impl FnMut(&TimedLeg) -> bool) {
        let length = (self.b - self.a).norm();
        if length <= stretch_m {
            visit(self);
            return;
        }
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let count = (length / stretch_m).ceil() as usize;
        for k in 0..count {
            #[allow(clippy::cast_precision_loss)]
            let (ta, tb) = (
                self.ta + (self.tb - self.ta) * k as f64 / count as f64,
                self.ta + (self.tb - self.ta) * (k + 1) as f64 / count as f64,
            );
            let stretch = TimedLeg {
                a: self.at(ta),
                b: self.at(tb),
                ta,
                tb,
                slack: self.slack,
            };
            if !visit(&stretch) {
                return;
            }
        }
    }

    /// Where the aircraft is at time `t` (clamped to the leg).
    #[must_use]
    pub fn at(&self, t: f64) -> Point {
        if self.tb <= self.ta {
            return self.a;
        }
        let u = ((t - self.ta) / (self.tb - self.ta)).clamp(0.0, 1.0);
        self.a + (self.b - self.a) * u
    }
}

/// A leg as seen from a moving object (see [`Motion::relative`]).
pub(super) struct RelativeLeg {
    pub(super) start: Point,
    pub(super) end: Point,
    pub(super) t1: f64,
    pub(super) t2: f64,
}

impl RelativeLeg {
    /// The time at fraction `u` of it.
    pub(super) fn time_at(&self, u: f64) -> f64 {
        self.t1 + (self.t2 - self.t1) * u
    }

    /// The fraction of it closest to `c`.
    pub(super) fn closest_fraction(&self, c: &Point) -> f64 {
        let d = self.end - self.start;
        let len2 = d.norm_squared();
        if len2 == 0.0 {
            0.0
        } else {
            ((c - self.start).dot(&d) / len2).clamp(0.0, 1.0)
        }
    }

    pub(super) fn line(&self) -> PathElement {
        PathElement::Line {
            start: self.start,
            end: self.end,
        }
    }
}

/// Largest bulge of an arc over the chords that stand for its pieces in space-time tests,
/// metres: a piece turning α on radius R bulges at most R·α²/8 from its chord, uniformly
/// timed. Checks keep it as slack; measures of clearance are this much on the safe side.
pub const MOVING_ARC_TOLERANCE_M: f64 = 0.05;

/// Calls `visit` with the timed pieces of `path` flown from `t0` at `speed_mps`: each line
/// whole, each arc as chords bulging at most [`MOVING_ARC_TOLERANCE_M`] (their slack).
pub fn for_each_timed_piece(
    path: &[PathElement],
    t0: f64,
    speed_mps: f64,
    visit: impl FnMut(&TimedLeg) -> bool,
) -> bool {
    for_each_timed_chord(path, t0, speed_mps, MOVING_ARC_TOLERANCE_M, visit)
}

/// [`for_each_timed_piece`] with arcs as chords bulging at most `tolerance_m`; `false` when
/// `visit` stopped it.
pub fn for_each_timed_chord(
    path: &[PathElement],
    t0: f64,
    speed_mps: f64,
    tolerance_m: f64,
    mut visit: impl FnMut(&TimedLeg) -> bool,
) -> bool {
    let mut t = t0;
    for element in path {
        let length = element.length();
        match *element {
            PathElement::Line { start, end } => {
                if !visit(&TimedLeg::flown(start, end, t, speed_mps)) {
                    return false;
                }
            }
            PathElement::Arc { radius_m, .. } => {
                let sweep = element.sweep();
                let piece_turn = (8.0 * tolerance_m / radius_m).sqrt();
                #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                let pieces = (sweep / piece_turn).ceil().max(1.0) as usize;
                #[allow(clippy::cast_precision_loss)]
                let (each, turn) = (length / pieces as f64, sweep / pieces as f64);
                let slack = radius_m * turn * turn / 8.0;
                let mut from = element.start();
                for k in 1..=pieces {
                    #[allow(clippy::cast_precision_loss)]
                    let to = element.pose_at(each * k as f64).0;
                    #[allow(clippy::cast_precision_loss)]
                    let ta = t + each * (k - 1) as f64 / speed_mps;
                    let piece = TimedLeg {
                        a: from,
                        b: to,
                        ta,
                        tb: ta + each / speed_mps,
                        slack,
                    };
                    if !visit(&piece) {
                        return false;
                    }
                    from = to;
                }
            }
        }
        t += length / speed_mps;
    }
    true
}

/// How far along `element`, flown from `t_start` at `speed_mps`, it first comes near a
/// shape moving as `motion`, where `first` says how far along a straight line (as seen from
/// the shape) that line first comes near it; `None` when it never does.
pub(super) fn first_reached(
    element: &PathElement,
    t_start: f64,
    speed_mps: f64,
    motion: &Motion,
    first: impl Fn(&PathElement) -> Option<f64>,
) -> Option<f64> {
    let mut found = None;
    for_each_timed_piece(std::slice::from_ref(element), t_start, speed_mps, |piece| {
        let Some(rel) = motion.relative(piece, 0.0) else {
            return true;
        };
        let line = rel.line();
        let length = line.length();
        match first(&line) {
            Some(d) => {
                let t = rel.time_at(if length > 0.0 { d / length } else { 0.0 });
                found = Some((t - t_start) * speed_mps);
                false
            }
            None => true,
        }
    });
    found
}

/// Whether the polyline `route` flown from `t0` at `speed_mps` comes within `reach` of a
/// shape moving as `motion`, by `near(line, reach)` for a straight line seen from the shape.
pub(super) fn route_reaches(
    route: &[Point],
    t0: f64,
    speed_mps: f64,
    motion: &Motion,
    near: impl Fn(&Point, &Point) -> bool,
) -> bool {
    let mut t = t0;
    route.windows(2).any(|w| {
        let leg = TimedLeg::flown(w[0], w[1], t, speed_mps);
        t = leg.tb;
        motion
            .relative(&leg, 0.0)
            .is_some_and(|rel| near(&rel.start, &rel.end))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_window_must_not_end_before_it_starts() {
        let motion = Motion {
            velocity_mps: None,
            active_from_s: Some(10.0),
            active_until_s: Some(5.0),
        };
        let err = motion.check("threats[0]").unwrap_err();
        assert!(err.to_string().contains("threats[0].active_until_s"));
        assert!(
            Motion {
                velocity_mps: Some([f64::NAN, 0.0]),
                ..Motion::default()
            }
            .check("threats[1]")
            .unwrap_err()
            .to_string()
            .contains("threats[1].velocity_mps[0]")
        );
    }
}
