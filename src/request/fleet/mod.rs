//! Deconfliction among an airspace's other aircraft, without the service: their routes on
//! one request's plane and clock ([`Plane`], [`Flight`]), planning around them and the
//! conflicts of what was planned ([`plan_among`]), where and when each can be met
//! ([`Footprint`]), the airspace filed once for many plans ([`FiledFleet`]).

mod filed;
mod footprint;

pub use filed::FiledFleet;
pub use footprint::Footprint;

use super::{PlanRequest, Scenario};
use crate::error::PlanError;
use crate::model::frame::GeoFrame;
use crate::model::geometry::Point;
use crate::model::path::PathElement;
use crate::model::route::Route;
use crate::model::traffic::{Separation, Track, filed, first_encounter, holds_departure};
use crate::model::world::{Airborne, View};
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
#[derive(Debug, Clone, PartialEq)]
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
    /// How many of the aircraft it avoided were in none of the shared filings it was given
    /// (all of them without one): filed for this plan alone.
    pub filed_alone: usize,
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
    /// `departure_s` until `until_s`: those one of the `shared` filings holds as they are now
    /// from there, the others filed for this plan; with how many those are.
    fn airborne(
        &self,
        own: &Own,
        (departure_s, until_s): (f64, f64),
        shared: &[&FiledFleet],
    ) -> (Airborne, usize) {
        let shared: Vec<&FiledFleet> = shared
            .iter()
            .copied()
            .filter(|f| f.fits(&self.plane, self.epoch))
            .collect();
        let mut avoided: Vec<Vec<bool>> =
            shared.iter().map(|f| vec![false; f.tracks.len()]).collect();
        let mut alone: Vec<(&Track, Separation)> = Vec::new();
        for (track, _, other, _) in self.avoided(own) {
            let found = shared.iter().enumerate().find_map(|(k, filing)| {
                filing
                    .place_of(other, track, self.clock_s)
                    .map(|place| (k, place))
            });
            match found {
                Some((k, place)) => avoided[k][place] = true,
                None => alone.push((track, other.separation)),
            }
        }
        let mut views: Vec<View> = shared
            .iter()
            .zip(avoided)
            .map(|(filing, avoided)| View {
                filed: filing.filed.clone(),
                offset_s: self.clock_s,
                own: own.separation,
                avoided,
            })
            .collect();
        let count = alone.len();
        if count > 0 {
            views.push(View {
                filed: Arc::new(filed(&alone, (departure_s, until_s))),
                offset_s: 0.0,
                own: own.separation,
                avoided: vec![true; count],
            });
        }
        (Airborne::new(views), count)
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
        (answer, filed_alone): (T, usize),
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
            filed_alone,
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
/// else it plans around them, those one of the `shared` filings holds as they fly now seen
/// there, the others filed for this plan. When that fails but the plan without them succeeds, the route
/// without them is the answer if it keeps separation from them all (the search keeps its
/// safety margin and the tracks' tolerance on top of the separation), and otherwise they are what it cannot avoid:
/// [`FleetError::Conflict`] listing them. An error never names another aircraft but in that
/// list. Without deconfliction it plans as if alone. Either way the answer comes with its
/// conflicts with every other aircraft and its footprint.
///
/// # Errors
/// `job`'s errors; [`FleetError::Conflict`].
#[allow(clippy::too_many_arguments)]
pub fn plan_among<T>(
    others: &[Aircraft],
    own: &Own,
    epoch: Option<OffsetDateTime>,
    scenario: &Scenario,
    departure: (Point, f64),
    shared: &[&FiledFleet],
    job: impl Fn(&Scenario) -> Result<T, PlanError>,
    route_of: impl Fn(&T) -> &Route,
) -> Result<Among<T>, FleetError> {
    let request = &scenario.given;
    let traffic = Traffic::new(others, own, epoch, request)?;
    if !own.deconflict {
        let answer = job(scenario)?;
        return Ok(traffic.among(own, request, (answer, 0), route_of)?);
    }
    let departure = (traffic.plane.local(departure.0), departure.1);
    let held = traffic.holding(own, departure);
    if !held.is_empty() {
        return Err(FleetError::Conflict(held));
    }
    // Filed for this plan alone, the others are first avoided until a horizon the route will
    // rarely pass (fewer of their pieces to file); one arriving later is planned again among
    // all of them. Those filed for the airspace are there at all times already.
    let straight = (traffic.plane.local(request.goal) - departure.0).norm();
    let horizon =
        departure.1 + HORIZON_STRETCH * straight / request.vehicle.speed_mps + HORIZON_EXTRA_S;
    let mut until_s = horizon;
    let (mut among, mut filed_alone);
    let planned = loop {
        let (airborne, filed) = traffic.airborne(own, (departure.1, until_s), shared);
        (among, filed_alone) = (Arc::new(airborne), filed);
        let outcome = job(&scenario.with_traffic(&among));
        match &outcome {
            Ok(answer)
                if filed_alone > 0
                    && until_s.is_finite()
                    && arrival_s(route_of(answer)).is_some_and(|t| t > until_s) =>
            {
                until_s = f64::INFINITY;
            }
            _ => break outcome,
        }
    };
    let answer = match planned {
        Ok(answer) => answer,
        Err(_) if !among.is_empty() => {
            // Refused among them: the plan without them says whether they are the reason
            // (and its error, if it has one, names none of them).
            let free = job(scenario)?;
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
    Ok(traffic.among(own, request, (answer, filed_alone), route_of)?)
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

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::model::world::TimedLeg;

    pub(crate) fn request(
        frame: &str,
        start: [f64; 2],
        goal: [f64; 2],
        bounds: [[f64; 2]; 2],
    ) -> PlanRequest {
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

    pub(crate) const SEPARATION: Separation = Separation {
        distance_m: 1000.0,
        time_s: 30.0,
    };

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
        let plan = Scenario::plan;
        let start = (west.start, 0.0);
        let among = |deconflict, shared: &[&FiledFleet]| {
            plan_among(
                &others,
                &own(deconflict),
                None,
                &Scenario::new(&west).unwrap(),
                start,
                shared,
                plan,
                route,
            )
        };
        let alone = among(false, &[]).unwrap();
        assert_eq!(alone.pairs.len(), 1);
        assert_eq!(alone.pairs[0].mine.uav_id, "east");
        assert_eq!(alone.pairs[0].theirs.uav_id, "west");
        let round = among(true, &[]).unwrap();
        assert!(round.pairs.is_empty(), "{:?}", round.pairs);
        assert!(round.answer.metrics.length_m > alone.answer.metrics.length_m);
        assert_eq!(round.filed_alone, 1);
        // Filed for the airspace, it is seen there; filed with another route, it is filed
        // for the plan again: the same way round either way.
        let shared = FiledFleet::new(&others, None, &west, None).unwrap();
        let seen = among(true, &[&shared]).unwrap();
        assert_eq!(
            (seen.filed_alone, seen.answer.route),
            (0, round.answer.route.clone())
        );
        let mut moved = east.clone();
        moved.start = Point::new(5000.0, 20_000.0);
        let moved_route = crate::request::plan(&moved).unwrap().route;
        let stale = FiledFleet::new(
            &[Aircraft {
                flight: Flight {
                    route: &moved_route,
                    ..others[0].flight
                },
                ..others[0]
            }],
            None,
            &west,
            None,
        )
        .unwrap();
        let refiled = among(true, &[&stale]).unwrap();
        assert_eq!(
            (refiled.filed_alone, refiled.answer.route),
            (1, round.answer.route)
        );
        let mut beside = west.clone();
        beside.start = Point::new(5500.0, 30_000.0);
        let refused = plan_among(
            &others,
            &own(true),
            None,
            &Scenario::new(&beside).unwrap(),
            (beside.start, 0.0),
            &[],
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
        let plan = Scenario::plan;
        let among = |deconflict| {
            plan_among(
                &others,
                &own(deconflict),
                None,
                &Scenario::new(&own_request).unwrap(),
                start,
                &[],
                plan,
                route,
            )
        };
        let told = among(false).unwrap();
        assert_eq!(told.pairs.len(), 1, "the route alone meets it");
        let round = among(true).unwrap();
        assert!(round.pairs.is_empty(), "{:?}", round.pairs);
    }

    /// A random fleet's aircraft, each a request departing `offset` seconds after 10:00.
    fn departing(start: [f64; 2], goal: [f64; 2], offset: u32) -> PlanRequest {
        let bounds = [[-20_000.0, -20_000.0], [80_000.0, 80_000.0]];
        let mut r = request("local", start, goal, bounds);
        let at = OffsetDateTime::parse("2026-12-24T10:00:00Z", &Rfc3339).unwrap()
            + time::Duration::seconds(offset.into());
        r.departure_time = Some(at.format(&Rfc3339).unwrap());
        r
    }

    /// Each aircraft's nearest approach to a leg, as `airborne` has it.
    fn nearest_by_aircraft(airborne: &Airborne, leg: &TimedLeg) -> Vec<(String, f64)> {
        let (lo, hi) = (leg.a.inf(&leg.b), leg.a.sup(&leg.b));
        let mut by_aircraft: Vec<(String, f64)> = Vec::new();
        for piece in airborne.near(lo, hi, (leg.ta, leg.tb), 2000.0) {
            if let Some(e) = airborne.piece_hit(piece, leg, 2000.0, 0.0) {
                by_aircraft.push((airborne.id_of(piece).to_owned(), e.distance_m));
            }
        }
        by_aircraft.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
        by_aircraft.dedup_by(|a, b| a.0 == b.0);
        by_aircraft
    }

    /// Where `airborne`'s aircraft near `x` at `t` are nearest it, with their reach.
    fn near_point(airborne: &Airborne, x: &Point, t: f64) -> Vec<(f64, f64, f64)> {
        let mut found = Vec::new();
        airborne.for_each_near_point(x, t, 500.0, |p, reach| found.push((p.x, p.y, reach)));
        found.sort_by(|p, q| p.partial_cmp(q).unwrap());
        found
    }

    /// Whether two views show the same aircraft as near, as soon and as close on 80 legs
    /// across the fleet's square and times; with how many approaches they found.
    fn same_view(
        alone: &Airborne,
        seen: &Airborne,
    ) -> Result<usize, proptest::test_runner::TestCaseError> {
        use proptest::{prop_assert, prop_assert_eq};
        let mut met = 0;
        for k in 0..80u32 {
            let f = f64::from(k);
            let a = Point::new((f * 7919.0) % 60_000.0, (f * 104_729.0) % 60_000.0);
            let b = a + nalgebra::Vector2::new(3000.0 - f * 150.0, f * 100.0 - 2000.0);
            let ta = f * 60.0 - 600.0;
            let leg = TimedLeg {
                a,
                b,
                ta,
                tb: ta + 900.0,
                slack: 0.0,
            };
            let (x, y) = (
                nearest_by_aircraft(alone, &leg),
                nearest_by_aircraft(seen, &leg),
            );
            met += x.len();
            prop_assert_eq!(x.len(), y.len(), "{:?} against {:?}", x, y);
            for (p, q) in x.iter().zip(&y) {
                prop_assert!(p.0 == q.0 && (p.1 - q.1).abs() < 1e-6, "{:?} {:?}", p, q);
            }
            prop_assert_eq!(
                alone.first_hit(&leg, 2000.0, 30.0).is_some(),
                seen.first_hit(&leg, 2000.0, 30.0).is_some()
            );
            let (x, y) = (near_point(alone, &a, ta), near_point(seen, &a, ta));
            prop_assert_eq!(x.len(), y.len());
            for (p, q) in x.iter().zip(&y) {
                prop_assert!(
                    (p.0 - q.0).abs() < 1e-3
                        && (p.1 - q.1).abs() < 1e-3
                        && (p.2 - q.2).abs() < 1e-9
                );
            }
        }
        Ok(met)
    }

    /// A random fleet's member: its start and goal (at least 5 km apart, within 19 km of the
    /// 60 km square), departure after 10:00, separation, priority and what a filing holds of
    /// it (0 as it flies, 1 nothing, 2 an older route, 3 another separation).
    #[allow(clippy::type_complexity)]
    fn member()
    -> impl proptest::strategy::Strategy<Value = ([f64; 2], [f64; 2], u32, f64, f64, i64, u8)> {
        use proptest::prelude::*;
        let point = || (0.0..60_000.0f64, 0.0..60_000.0f64).prop_map(|(x, y)| [x, y]);
        // A goal at least 5 km from the start (its bounds are 19 km past the square).
        let within = |v: f64| v.clamp(-19_000.0, 79_000.0);
        let line = (point(), 5000.0..40_000.0f64, 0.0..std::f64::consts::TAU).prop_map(
            move |(a, d, h)| (a, [within(a[0] + d * h.cos()), within(a[1] + d * h.sin())]),
        );
        (
            line,
            0..3600u32,
            300.0..3000.0f64,
            0.0..60.0f64,
            -1..2i64,
            0..4u8,
        )
            .prop_map(|((a, b), departs, d, t, priority, filed)| {
                (a, b, departs, d, t, priority, filed)
            })
    }

    /// Every aircraft a shared filing shows a plan (those filed as they fly now, the others
    /// filed for the plan alone) is where and when, and as near, as filing them all for the
    /// plan puts them: on random fleets with their own departures, separations and
    /// priorities, a filing missing some, holding others with old routes and one that is gone.
    #[test]
    fn a_shared_filing_shows_a_plan_what_filing_alone_does() {
        use proptest::prelude::*;
        use proptest::test_runner::{Config, TestRunner};
        let mut runner = TestRunner::new(Config::with_cases(24));
        let met = std::cell::Cell::new(0);
        let fleet = proptest::collection::vec(member(), 2..10);
        let own = (0..3600u32, 0.0..3000.0f64, 0.0..90.0f64);
        runner
            .run(&(fleet, own), |(fleet, (departs, distance_m, time_s))| {
                let requests: Vec<PlanRequest> =
                    fleet.iter().map(|m| departing(m.0, m.1, m.2)).collect();
                let routes: Vec<Route> = requests
                    .iter()
                    .map(|r| crate::request::plan(r).unwrap().route)
                    .collect();
                // What the filing holds of each: 0 as it flies, 1 not at all, 2 an older
                // route, 3 as it flies but at another separation.
                let old: Vec<PlanRequest> =
                    fleet.iter().map(|m| departing(m.1, m.0, m.2)).collect();
                let old_routes: Vec<Route> = old
                    .iter()
                    .map(|r| crate::request::plan(r).unwrap().route)
                    .collect();
                let ids: Vec<String> = (0..fleet.len()).map(|i| format!("a{i}")).collect();
                let others: Vec<Aircraft> = (0..fleet.len())
                    .map(|i| Aircraft {
                        flight: Flight {
                            uav_id: &ids[i],
                            request: &requests[i],
                            route: &routes[i],
                        },
                        separation: Separation {
                            distance_m: fleet[i].3,
                            time_s: fleet[i].4,
                        },
                        priority: fleet[i].5,
                    })
                    .collect();
                let mut filed: Vec<Aircraft> = Vec::new();
                for (i, other) in others.iter().enumerate() {
                    match fleet[i].6 {
                        0 => filed.push(*other),
                        2 => filed.push(Aircraft {
                            flight: Flight {
                                request: &old[i],
                                route: &old_routes[i],
                                ..other.flight
                            },
                            ..*other
                        }),
                        3 => filed.push(Aircraft {
                            separation: Separation {
                                distance_m: other.separation.distance_m + 1.0,
                                ..other.separation
                            },
                            ..*other
                        }),
                        _ => {}
                    }
                }
                let gone = departing([0.0, 0.0], [60_000.0, 60_000.0], 0);
                let gone_route = crate::request::plan(&gone).unwrap().route;
                filed.push(Aircraft {
                    flight: Flight {
                        uav_id: "gone",
                        request: &gone,
                        route: &gone_route,
                    },
                    separation: SEPARATION,
                    priority: 5,
                });
                let epoch = Some(OffsetDateTime::parse("2026-12-24T09:30:00Z", &Rfc3339).unwrap());
                let mine = departing([30_000.0, 0.0], [30_000.0, 60_000.0], departs / 4);
                let own = Own {
                    id: "own".to_owned(),
                    priority: 0,
                    separation: Separation { distance_m, time_s },
                    deconflict: true,
                };
                // Filed in two: the older aircraft, and those filed since beside them.
                let older = &filed[..filed.len() / 2];
                let base = FiledFleet::new(older, epoch, &mine, None).unwrap();
                let recent = FiledFleet::new(&filed, epoch, &mine, Some(&base)).unwrap();
                prop_assert_eq!(base.len() + recent.len(), filed.len());
                let traffic = Traffic::new(&others, &own, epoch, &mine).unwrap();
                let always = (f64::NEG_INFINITY, f64::INFINITY);
                let (alone, all) = traffic.airborne(&own, always, &[]);
                let (seen, unfiled) = traffic.airborne(&own, always, &[&base, &recent]);
                let avoided = |i: usize| fleet[i].5 >= 0;
                prop_assert_eq!(all, (0..fleet.len()).filter(|&i| avoided(i)).count());
                let refiled = (0..fleet.len()).filter(|&i| avoided(i) && fleet[i].6 != 0);
                prop_assert_eq!(unfiled, refiled.count());
                prop_assert_eq!(alone.len(), seen.len());
                met.set(met.get() + same_view(&alone, &seen)?);
                Ok(())
            })
            .unwrap();
        assert!(met.get() > 40, "the legs meet aircraft {} times", met.get());
    }
}
