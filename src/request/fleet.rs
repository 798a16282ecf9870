//! Deconfliction among the other aircraft of an airspace, without the service: their stored
//! routes placed on one request's plane and clock ([`Plane`], [`Flight`]), planning around
//! them and finding the conflicts of what was planned ([`plan_among`]), and where and when
//! each can be met ([`Footprint`]); the geometry is the core's [`crate::model::traffic`].

use super::PlanRequest;
use crate::error::PlanError;
use crate::model::frame::GeoFrame;
use crate::model::geometry::Point;
use crate::model::path::PathElement;
use crate::model::route::Route;
use crate::model::traffic::{
    Separation, TRACK_TOLERANCE_M, Track, airborne, first_encounter, holds_departure,
};
use crate::model::world::Airborne;
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;

/// A flight as answered: the aircraft, its request (frame, speed, departure) and its route in
/// that frame.
#[derive(Debug, Clone, Copy)]
pub struct Flight<'a> {
    /// The aircraft.
    pub uav_id: &'a str,
    /// Its request.
    pub request: &'a PlanRequest,
    /// Its route, as answered.
    pub route: &'a Route,
}

impl Flight<'_> {
    /// The flight's plane and its track there, when its t = 0 falls at `departs_s` on the
    /// airspace's clock, timed on the clock of a flight whose t = 0 falls at `clock_s`.
    fn own_track(&self, departs_s: f64, clock_s: f64) -> Result<(Plane, Track), PlanError> {
        let own = Plane::of(self.request)?;
        let path: Vec<PathElement> = match &own.geo {
            Some(g) => self
                .route
                .path
                .iter()
                .map(|e| e.mapped(&|p| g.project(p)))
                .collect(),
            None => self.route.path.clone(),
        };
        let t0 = self.route.path_times.first().map_or(0.0, |t| t[0]);
        let track = Track::flown(
            self.uav_id,
            &path,
            t0 + departs_s - clock_s,
            self.request.vehicle.speed_mps,
        );
        Ok((own, track))
    }
}

/// The plane a request plans on, where other flights are placed.
pub struct Plane {
    geo: Option<GeoFrame>,
}

impl Plane {
    /// The plane of `request`.
    ///
    /// # Errors
    /// An origin that cannot be a tangent plane's.
    pub fn of(request: &PlanRequest) -> Result<Plane, PlanError> {
        Ok(Plane {
            geo: request.geo_frame()?,
        })
    }

    /// `flight`'s track on this plane (its t = 0 at `departs_s` on the airspace's clock),
    /// timed on the clock of a flight whose t = 0 falls at `clock_s` on the airspace's;
    /// `None` when one of the two is `local` and the other `wgs84`: a local frame has no place
    /// on the Earth, so such routes never meet.
    ///
    /// # Errors
    /// An origin of `flight`'s that cannot be a tangent plane's.
    pub fn track(
        &self,
        flight: &Flight,
        departs_s: f64,
        clock_s: f64,
    ) -> Result<Option<Track>, PlanError> {
        let (theirs, track) = flight.own_track(departs_s, clock_s)?;
        if self.geo.is_some() != theirs.geo.is_some() {
            return Ok(None);
        }
        Ok(Some(match (&self.geo, &theirs.geo) {
            (Some(mine), Some(g)) => track.mapped(|p| mine.project(g.to_geographic(p))),
            _ => track,
        }))
    }

    /// A point of the request's frame on this plane.
    #[must_use]
    pub fn local(&self, p: Point) -> Point {
        self.geo.as_ref().map_or(p, |g| g.project(p))
    }

    /// A point of this plane in the request's frame.
    #[must_use]
    pub fn in_frame(&self, p: Point) -> Point {
        self.geo.as_ref().map_or(p, |g| g.to_geographic(p))
    }
}

/// Where and when one aircraft's route breaks separation with another's, from the first
/// aircraft's view.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Conflict {
    /// The other aircraft.
    pub uav_id: String,
    /// Where this aircraft is then, in its request's frame.
    #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
    pub position: Point,
    /// When, seconds on this aircraft's clock (as its route's times: t = 0 at its own
    /// departure).
    pub time_s: f64,
    /// When, as an RFC 3339 date and time, when the airspace has a date (an aircraft in it
    /// gave a `departure_time`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<String>,
}

/// Both views of a conflict between the aircraft planning and another.
#[derive(Debug, Clone, PartialEq)]
pub struct ConflictPair {
    /// The planning aircraft's view (naming the other).
    pub mine: Conflict,
    /// The other's view (naming the planning aircraft).
    pub theirs: Conflict,
}

/// Another aircraft of the airspace, as deconfliction needs it: its flight, the separation
/// it keeps and its priority.
#[derive(Debug, Clone, Copy)]
pub struct Aircraft<'a> {
    /// Its request and route.
    pub flight: Flight<'a>,
    /// The separation it keeps.
    pub separation: Separation,
    /// Its priority: aircraft of a lower one avoid it.
    pub priority: i64,
}

/// The aircraft planning among the others.
#[derive(Debug, Clone)]
pub struct Own {
    /// Its id (as the others' conflicts name it).
    pub id: String,
    /// Its priority: it avoids aircraft of its own priority and higher.
    pub priority: i64,
    /// The separation it keeps.
    pub separation: Separation,
    /// Whether it plans around the others (else it plans alone and its conflicts are told).
    pub deconflict: bool,
}

/// Why a plan among other aircraft was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FleetError {
    /// The plan itself failed.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// No route keeps separation from these aircraft it must avoid (where and when, from
    /// the planning aircraft's view).
    #[error("no route keeps separation from {} aircraft of the airspace", .0.len())]
    Conflict(Vec<Conflict>),
}

/// Seconds from `epoch` to `departure` (0 when either is missing).
fn clock_s(epoch: Option<OffsetDateTime>, departure: Option<OffsetDateTime>) -> f64 {
    match (epoch, departure) {
        (Some(e), Some(d)) => (d - e).as_seconds_f64(),
        _ => 0.0,
    }
}

/// The airspace's t = 0 — its `epoch`, or (none yet) `request`'s departure — and where the
/// request's own t = 0 falls on it, seconds.
///
/// # Errors
/// A `departure_time` that is no RFC 3339 date and time.
pub fn on_clock(
    epoch: Option<OffsetDateTime>,
    request: &PlanRequest,
) -> Result<(Option<OffsetDateTime>, f64), PlanError> {
    let departure = request.departure()?;
    let epoch = epoch.or(departure);
    Ok((epoch, clock_s(epoch, departure)))
}

/// A plan made among an airspace's aircraft, with the conflicts it has.
#[derive(Debug)]
pub struct Among<T> {
    /// The answer.
    pub answer: T,
    /// Its conflicts with the other aircraft (with deconfliction, only lower-priority ones).
    pub pairs: Vec<ConflictPair>,
    /// Where and when its route can be met.
    pub footprint: Option<Footprint>,
}

/// The other aircraft placed on one request's plane and clock.
struct Traffic<'a> {
    plane: Plane,
    epoch: Option<OffsetDateTime>,
    clock_s: f64,
    tracks: Vec<(Track, Separation, &'a Aircraft<'a>, f64)>,
}

impl<'a> Traffic<'a> {
    fn new(
        others: &'a [Aircraft<'a>],
        own: &Own,
        epoch: Option<OffsetDateTime>,
        request: &PlanRequest,
    ) -> Result<Self, PlanError> {
        let (epoch, clock) = on_clock(epoch, request)?;
        let plane = Plane::of(request)?;
        let mut tracks = Vec::with_capacity(others.len());
        for other in others {
            let their_clock = clock_s(epoch, other.flight.request.departure()?);
            let separation = own.separation.stricter(other.separation);
            if let Some(track) = plane.track(&other.flight, their_clock, clock)? {
                tracks.push((track, separation, other, their_clock));
            }
        }
        Ok(Traffic {
            plane,
            epoch,
            clock_s: clock,
            tracks,
        })
    }

    /// The date and time of `t_s` on the request's clock, when the airspace has a date.
    fn dated(&self, t_s: f64) -> Option<String> {
        let since = time::Duration::checked_seconds_f64(self.clock_s + t_s)?;
        self.epoch?.checked_add(since)?.format(&Rfc3339).ok()
    }

    /// The aircraft `own` must avoid: its priority and higher.
    fn avoided<'t>(
        &'t self,
        own: &'t Own,
    ) -> impl Iterator<Item = &'t (Track, Separation, &'a Aircraft<'a>, f64)> {
        self.tracks
            .iter()
            .filter(|(_, _, s, _)| s.priority >= own.priority)
    }

    /// The aircraft `own` must avoid, as the world holds them while it flies from
    /// `departure_s` until `until_s`.
    fn airborne(&self, own: &Own, departure_s: f64, until_s: f64) -> Airborne {
        let avoided: Vec<(&Track, Separation)> = self
            .avoided(own)
            .map(|(track, separation, _, _)| (track, *separation))
            .collect();
        airborne(&avoided, (departure_s, until_s))
    }

    /// The aircraft `own` must avoid whose separation volume holds `departure` (on this
    /// plane), each with where and when (in the request's frame, on its clock).
    fn holding(&self, own: &Own, departure: (Point, f64)) -> Vec<Conflict> {
        self.avoided(own)
            .filter(|(track, separation, _, _)| holds_departure(track, separation, departure))
            .map(|(_, _, other, _)| Conflict {
                uav_id: other.flight.uav_id.to_owned(),
                position: self.plane.in_frame(departure.0),
                time_s: departure.1,
                time: self.dated(departure.1),
            })
            .collect()
    }

    /// `answer` (for `request`) with its conflicts and footprint.
    fn among<T>(
        &self,
        own: &Own,
        request: &PlanRequest,
        answer: T,
        route_of: impl Fn(&T) -> &Route,
    ) -> Result<Among<T>, PlanError> {
        let route = route_of(&answer);
        let pairs = self.conflicts(own, request, route)?;
        let flight = Flight {
            uav_id: &own.id,
            request,
            route,
        };
        let footprint = Footprint::of(&flight, self.clock_s, own.separation)?;
        Ok(Among {
            answer,
            pairs,
            footprint,
        })
    }

    /// The conflicts of `route` (answered for `request`) with every other aircraft.
    fn conflicts(
        &self,
        own: &Own,
        request: &PlanRequest,
        route: &Route,
    ) -> Result<Vec<ConflictPair>, PlanError> {
        let flight = Flight {
            uav_id: &own.id,
            request,
            route,
        };
        let Some(mine) = self.plane.track(&flight, self.clock_s, self.clock_s)? else {
            return Ok(Vec::new());
        };
        Ok(self
            .tracks
            .iter()
            .filter_map(|(theirs, separation, other, their_clock)| {
                let e = first_encounter(&mine, theirs, separation)?;
                Some(ConflictPair {
                    mine: Conflict {
                        uav_id: other.flight.uav_id.to_owned(),
                        position: self.plane.in_frame(e.position),
                        time_s: e.time_s,
                        time: self.dated(e.time_s),
                    },
                    theirs: Conflict {
                        uav_id: own.id.clone(),
                        position: self.plane.in_frame(e.other_position),
                        time_s: e.other_time_s + self.clock_s - their_clock,
                        time: self.dated(e.other_time_s),
                    },
                })
            })
            .collect())
    }
}

/// Plans `request` with `job` (a plan or a replan) as `own` among `others`, on the clock
/// whose t = 0 is `epoch` (the request's departure when `None`), beginning at `departure` (a
/// point of the request's frame, at a time on its clock: the start at 0, or a replan's pose
/// at its time). With deconfliction: a departure inside the separation volume of an
/// aircraft it must avoid (its priority and higher) is [`FleetError::Conflict`] naming them;
/// else it plans around them. When that fails but the plan without them succeeds, the route
/// without them is the answer if it keeps separation from them all (the search keeps its
/// safety margin and the tracks' tolerance on top of the separation), and otherwise they are what it cannot avoid:
/// [`FleetError::Conflict`] listing them. An error never names another aircraft but in that
/// list. Without deconfliction it plans as if alone. Either way the answer comes with its
/// conflicts with every other aircraft and its footprint.
///
/// # Errors
/// `job`'s errors; [`FleetError::Conflict`].
pub fn plan_among<T>(
    others: &[Aircraft],
    own: &Own,
    epoch: Option<OffsetDateTime>,
    request: &PlanRequest,
    departure: (Point, f64),
    job: impl Fn(&PlanRequest) -> Result<T, PlanError>,
    route_of: impl Fn(&T) -> &Route,
) -> Result<Among<T>, FleetError> {
    let traffic = Traffic::new(others, own, epoch, request)?;
    if !own.deconflict {
        let answer = job(request)?;
        return Ok(traffic.among(own, request, answer, route_of)?);
    }
    let departure = (traffic.plane.local(departure.0), departure.1);
    let held = traffic.holding(own, departure);
    if !held.is_empty() {
        return Err(FleetError::Conflict(held));
    }
    // The others are first avoided until a horizon the route will rarely pass (fewer of
    // their pieces to look through); one arriving later is planned again among all of them.
    let straight = (traffic.plane.local(request.goal) - departure.0).norm();
    let horizon =
        departure.1 + HORIZON_STRETCH * straight / request.vehicle.speed_mps + HORIZON_EXTRA_S;
    let mut planning = request.clone();
    let mut until_s = horizon;
    let planned = loop {
        planning.traffic = Arc::new(traffic.airborne(own, departure.1, until_s));
        let outcome = job(&planning);
        match &outcome {
            Ok(answer)
                if until_s.is_finite()
                    && arrival_s(route_of(answer)).is_some_and(|t| t > until_s) =>
            {
                until_s = f64::INFINITY;
            }
            _ => break outcome,
        }
    };
    let answer = match planned {
        Ok(answer) => answer,
        Err(_) if !planning.traffic.is_empty() => {
            // Refused among them: the plan without them says whether they are the reason
            // (and its error, if it has one, names none of them).
            let free = job(request)?;
            let blocking: Vec<Conflict> = traffic
                .conflicts(own, request, route_of(&free))?
                .into_iter()
                .map(|p| p.mine)
                .filter(|c| {
                    others
                        .iter()
                        .any(|s| s.flight.uav_id == c.uav_id && s.priority >= own.priority)
                })
                .collect();
            if !blocking.is_empty() {
                return Err(FleetError::Conflict(blocking));
            }
            free
        }
        Err(e) => return Err(e.into()),
    };
    Ok(traffic.among(own, request, answer, route_of)?)
}

/// How much longer than the straight line to the goal a route among other aircraft is first
/// taken to fly at most: their pieces are taken until it arrives so.
const HORIZON_STRETCH: f64 = 2.0;

/// Seconds added to that horizon (for turns at the start and before the goal).
const HORIZON_EXTRA_S: f64 = 600.0;

/// When `route` arrives, seconds on its clock; `None` without a path (it is at its goal).
fn arrival_s(route: &Route) -> Option<f64> {
    route.path_times.last().map(|t| t[1])
}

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

    fn request(frame: &str, start: [f64; 2], goal: [f64; 2], bounds: [[f64; 2]; 2]) -> PlanRequest {
        serde_json::from_value(serde_json::json!({
            "frame": frame,
            "bounds": {"min": bounds[0], "max": bounds[1]},
            "start": start, "goal": goal,
            "vehicle": {"speed_mps": 50.0, "min_turn_radius_m": 1000.0, "max_turn_angle_deg": 30.0,
                        "step_m": 1000.0, "radar_range_m": 0.0},
            "threats": [],
        }))
        .unwrap()
    }

    const SEPARATION: Separation = Separation {
        distance_m: 1000.0,
        time_s: 30.0,
    };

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

    fn route(p: &crate::search::problem::Plan) -> &Route {
        &p.route
    }

    /// Deconfliction without the service: an aircraft head-on with another is told of the
    /// conflict when it plans alone, goes round it when it deconflicts, and is refused,
    /// naming it, when it departs inside its separation volume.
    #[test]
    fn the_core_deconflicts_aircraft_head_on() {
        let bounds = [[0.0, 0.0], [60_000.0, 60_000.0]];
        let east = request("local", [5000.0, 30_000.0], [55_000.0, 30_000.0], bounds);
        let east_route = crate::request::plan(&east).unwrap().route;
        let others = [Aircraft {
            flight: Flight {
                uav_id: "east",
                request: &east,
                route: &east_route,
            },
            separation: SEPARATION,
            priority: 0,
        }];
        let mut west = request("local", [55_000.0, 30_000.0], [5000.0, 30_000.0], bounds);
        west.start_heading_deg = Some(270.0);
        let own = |deconflict| Own {
            id: "west".to_owned(),
            priority: 0,
            separation: SEPARATION,
            deconflict,
        };
        let plan = crate::request::plan;
        let start = (west.start, 0.0);
        let alone = plan_among(&others, &own(false), None, &west, start, plan, route).unwrap();
        assert_eq!(alone.pairs.len(), 1);
        assert_eq!(alone.pairs[0].mine.uav_id, "east");
        assert_eq!(alone.pairs[0].theirs.uav_id, "west");
        let round = plan_among(&others, &own(true), None, &west, start, plan, route).unwrap();
        assert!(round.pairs.is_empty(), "{:?}", round.pairs);
        assert!(round.answer.metrics.length_m > alone.answer.metrics.length_m);
        let mut beside = west.clone();
        beside.start = Point::new(5500.0, 30_000.0);
        let refused = plan_among(
            &others,
            &own(true),
            None,
            &beside,
            (beside.start, 0.0),
            plan,
            route,
        );
        match refused {
            Err(FleetError::Conflict(list)) => assert_eq!(list[0].uav_id, "east"),
            other => panic!("{other:?}"),
        }
    }

    /// A route that must go far round a wall arrives long after the first horizon the
    /// others are taken to: an aircraft crossing its way there and then is avoided all the
    /// same (planned again among all of them).
    #[test]
    fn an_aircraft_met_past_the_first_horizon_is_avoided() {
        let bounds = [[0.0, 0.0], [100_000.0, 100_000.0]];
        let mut own_request = request("local", [5000.0, 50_000.0], [16_000.0, 50_000.0], bounds);
        own_request.start_heading_deg = Some(90.0);
        own_request.no_fly_zones = serde_json::from_value(serde_json::json!([{
            "id": "wall",
            "polygon": [[11_500.0, 3000.0], [12_500.0, 3000.0], [12_500.0, 90_000.0],
                        [11_500.0, 90_000.0]],
        }]))
        .unwrap();
        let alone = crate::request::plan(&own_request).unwrap().route;
        let arrival = arrival_s(&alone).unwrap();
        let straight = 11_000.0 / own_request.vehicle.speed_mps;
        let horizon = HORIZON_STRETCH * straight + HORIZON_EXTRA_S;
        assert!(arrival > horizon + 300.0, "arrives at {arrival} s");
        // Where the route alone is a little before it arrives: another aircraft crosses
        // there, then.
        let frame = Track::flown("own", &alone.path, 0.0, own_request.vehicle.speed_mps);
        let t = arrival - 200.0;
        let at = frame
            .legs
            .iter()
            .find(|l| l.ta <= t && t <= l.tb)
            .unwrap()
            .at(t);
        let mut crossing = request(
            "local",
            [at.x - 10_000.0, at.y + 1.0],
            [at.x + 10_000.0, at.y + 1.0],
            bounds,
        );
        crossing.start_heading_deg = Some(90.0);
        let mut crossing_route = crate::request::plan(&crossing).unwrap().route;
        // It departs so as to be at the meeting point at `t`.
        let delay = t - 10_000.0 / crossing.vehicle.speed_mps;
        for times in &mut crossing_route.path_times {
            times[0] += delay;
            times[1] += delay;
        }
        let others = [Aircraft {
            flight: Flight {
                uav_id: "crossing",
                request: &crossing,
                route: &crossing_route,
            },
            separation: SEPARATION,
            priority: 0,
        }];
        let own = |deconflict| Own {
            id: "own".to_owned(),
            priority: 0,
            separation: SEPARATION,
            deconflict,
        };
        let start = (own_request.start, 0.0);
        let plan = crate::request::plan;
        let told =
            plan_among(&others, &own(false), None, &own_request, start, plan, route).unwrap();
        assert_eq!(told.pairs.len(), 1, "the route alone meets it");
        let round =
            plan_among(&others, &own(true), None, &own_request, start, plan, route).unwrap();
        assert!(round.pairs.is_empty(), "{:?}", round.pairs);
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
