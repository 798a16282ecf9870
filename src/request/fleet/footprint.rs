//! Where and when an aircraft can be met ([`Footprint`]): the box and times an airspace's
//! reads and writes are keyed by, so that two aircraft whose footprints do not meet are
//! never read or written together.

use super::Flight;
use crate::error::PlanError;
use crate::model::geometry::Point;
use crate::model::traffic::{Separation, TRACK_TOLERANCE_M};
use crate::request::PlanRequest;
use serde::{Deserialize, Serialize};

/// Where and when an aircraft can be met: a box holding its flown path widened by its
/// separation distance (and the tracks' tolerance), in a frame all aircraft of an airspace
/// share — degrees `[lon, lat]` for `wgs84` flights, metres for `local` ones — and the times
/// on the airspace's clock it flies, widened by its buffer. Two aircraft whose footprints do
/// not meet cannot conflict: a conflict needs one within the larger of their separations of
/// the other, within the larger buffer, and each footprint holds its own.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Footprint {
    /// Whether the box is in degrees (`wgs84` flights) rather than local metres.
    pub geographic: bool,
    /// The box's least corner.
    #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
    pub min: Point,
    /// The box's greatest corner.
    #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
    pub max: Point,
    /// From when, seconds on the airspace's clock.
    pub from_s: f64,
    /// Until when, seconds on the airspace's clock.
    pub until_s: f64,
}

/// Longest piece of a track mapped to degrees as a straight line in a footprint, metres:
/// a straight line on a tangent plane bends in latitude and longitude (238 m over 107 km at
/// 47° N), so long chords are mapped at points this far apart.
const FOOTPRINT_STEP_M: f64 = 2_000.0;

/// Room a geographic footprint keeps beyond its points for the bend of a line between two of
/// them and for the projection's rounding, metres.
const FOOTPRINT_BEND_M: f64 = 50.0;

/// Least metres a degree of latitude spans on WGS84 (at the equator).
const METRES_PER_DEGREE_LAT: f64 = 110_574.0;

/// Metres a degree of longitude spans on the equator.
const METRES_PER_DEGREE_LON: f64 = 111_320.0;

impl Footprint {
    /// The footprint of `flight` (its t = 0 at `departs_s` on the airspace's clock) keeping
    /// `separation`; `None` for a route with no path (at its goal: it flies nowhere).
    ///
    /// # Errors
    /// An origin of the flight's that cannot be a tangent plane's.
    pub fn of(
        flight: &Flight,
        departs_s: f64,
        separation: Separation,
    ) -> Result<Option<Footprint>, PlanError> {
        let (own, track) = flight.own_track(departs_s, 0.0)?;
        let (Some(first), Some(last)) = (track.legs.first(), track.legs.last()) else {
            return Ok(None);
        };
        let slack = track.legs.iter().map(|l| l.slack).fold(0.0, f64::max);
        let widen = separation.distance_m + slack + 2.0 * TRACK_TOLERANCE_M;
        let mut points = Vec::new();
        for leg in &track.legs {
            let length = (leg.b - leg.a).norm();
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let pieces = (length / FOOTPRINT_STEP_M).ceil().max(1.0) as usize;
            for k in 0..=pieces {
                #[allow(clippy::cast_precision_loss)]
                let u = k as f64 / pieces as f64;
                let p = leg.a + (leg.b - leg.a) * u;
                points.push(own.in_frame(p));
            }
        }
        let (mut min, mut max) = (points[0], points[0]);
        for p in &points {
            min = Point::new(min.x.min(p.x), min.y.min(p.y));
            max = Point::new(max.x.max(p.x), max.y.max(p.y));
        }
        let (dx, dy) = widening(own.geo.is_some(), widen, min, max);
        Ok(Some(Footprint {
            geographic: own.geo.is_some(),
            min: Point::new(min.x - dx, min.y - dy),
            max: Point::new(max.x + dx, max.y + dy),
            from_s: first.ta - separation.time_s,
            until_s: last.tb + separation.time_s,
        }))
    }

    /// Where and when a route planned for `request` can be met at most: its bounds (which
    /// every route keeps inside) widened by `separation`, from `from_s` on the airspace's
    /// clock (less the buffer) on. An aircraft whose footprint this does not meet can neither
    /// be met by the route nor change how it is planned.
    #[must_use]
    pub fn reach(request: &PlanRequest, separation: Separation, from_s: f64) -> Footprint {
        let geographic = request.frame == crate::model::frame::Frame::Wgs84;
        let (min, max) = (request.bounds.min, request.bounds.max);
        let (dx, dy) = widening(geographic, separation.distance_m, min, max);
        Footprint {
            geographic,
            min: Point::new(min.x - dx, min.y - dy),
            max: Point::new(max.x + dx, max.y + dy),
            from_s: from_s - separation.time_s,
            until_s: f64::INFINITY,
        }
    }

    /// Whether the two may hold a conflict: same kind of frame, boxes and times overlapping.
    #[must_use]
    pub fn meets(&self, other: &Footprint) -> bool {
        self.geographic == other.geographic
            && self.min.x <= other.max.x
            && other.min.x <= self.max.x
            && self.min.y <= other.max.y
            && other.min.y <= self.max.y
            && self.from_s <= other.until_s
            && other.from_s <= self.until_s
    }
}

/// How far a box from `min` to `max` is widened to hold everything within `metres` of it:
/// in metres, or (`geographic`) in degrees, with room for the bend of lines between points
/// (a degree of longitude is shortest at the box's highest latitude).
fn widening(geographic: bool, metres: f64, min: Point, max: Point) -> (f64, f64) {
    if geographic {
        let metres = metres + FOOTPRINT_BEND_M;
        let highest = min.y.abs().max(max.y.abs()).min(89.0).to_radians();
        (
            metres / (METRES_PER_DEGREE_LON * highest.cos()),
            metres / METRES_PER_DEGREE_LAT,
        )
    } else {
        (metres, metres)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::request::fleet::tests::{SEPARATION, request};

    #[test]
    fn a_footprint_holds_the_route_widened_by_its_separation_and_buffer() {
        let r = request(
            "local",
            [0.0, 0.0],
            [10_000.0, 0.0],
            [[-5e4, -5e4], [5e4, 5e4]],
        );
        let route = crate::request::plan(&r).unwrap().route;
        let flight = Flight {
            uav_id: "a",
            request: &r,
            route: &route,
        };
        let f = Footprint::of(&flight, 100.0, SEPARATION)
            .unwrap()
            .expect("it flies");
        assert!(
            f.min.x <= -1000.0 && f.max.x >= 11_000.0 && f.min.y <= -1000.0,
            "{f:?}"
        );
        assert!(f.max.y >= 1000.0 && f.max.y < 1100.0, "{f:?}");
        assert!(
            (f.from_s - 70.0).abs() < 1e-9 && (f.until_s - 330.0).abs() < 1e-6,
            "{f:?}"
        );
        let apart = Footprint {
            min: Point::new(0.0, 1100.0),
            max: Point::new(1.0, 1200.0),
            ..f
        };
        assert!(!f.meets(&apart) && !apart.meets(&f));
        let later = Footprint {
            from_s: 331.0,
            until_s: 400.0,
            ..f
        };
        assert!(!f.meets(&later));
        assert!(f.meets(&Footprint {
            from_s: 300.0,
            ..later
        }));
        let geographic = Footprint {
            geographic: true,
            ..f
        };
        assert!(!f.meets(&geographic), "local and wgs84 aircraft never meet");
        // The reach of a request holds its footprint.
        let reach = Footprint::reach(&r, SEPARATION, 100.0);
        assert!(reach.meets(&f) && reach.min.x <= f.min.x && reach.max.y >= f.max.y);
    }

    #[test]
    fn a_geographic_footprint_holds_every_point_within_the_separation_of_the_route() {
        let r = request(
            "wgs84",
            [8.0, 47.0],
            [9.4, 47.3],
            [[7.5, 46.5], [10.0, 48.0]],
        );
        let route = crate::request::plan(&r).unwrap().route;
        let flight = Flight {
            uav_id: "a",
            request: &r,
            route: &route,
        };
        let f = Footprint::of(&flight, 0.0, SEPARATION)
            .unwrap()
            .expect("it flies");
        let frame = r.geo_frame().unwrap().expect("wgs84");
        for element in route.path.iter().map(|e| e.mapped(&|p| frame.project(p))) {
            for k in 0..=20 {
                let (at, _) = element.pose_at(element.length() * f64::from(k) / 20.0);
                for angle in 0..8 {
                    let a = f64::from(angle) * std::f64::consts::FRAC_PI_4;
                    let near = at + nalgebra::Vector2::new(a.cos(), a.sin()) * 999.0;
                    let p = frame.to_geographic(near);
                    assert!(
                        (f.min.x..=f.max.x).contains(&p.x) && (f.min.y..=f.max.y).contains(&p.y),
                        "{p:?} outside {f:?}"
                    );
                }
            }
        }
    }
}
