//! Planning among the other aircraft of an airspace: who an aircraft is there ([`Pilot`]),
//! the airspace as read for one plan ([`Snapshot`]), planning with their routes as moving
//! zones when asked and finding the conflicts of what was planned ([`plan_among`]). Storing
//! the result with the airspace's version is the store's atomic commit.

use super::airspace::{Airspace, Conflict, ConflictPair};
use super::auth::Caller;
use super::error::{ApiError, check_identifier};
use super::sessions::{DEFAULT_AIRSPACE, SeparationMinima, Session, StoreError};
use super::tenancy::Tenancy;
use crate::error::PlanError;
use crate::model::geometry::Point;
use crate::model::route::Route;
use crate::model::traffic::{
    Separation, Track, first_encounter, holds_departure, separation_zones,
};
use crate::request::PlanRequest;
use crate::request::fleet::{Flight, Plane};
use serde::Deserialize;
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;
use utoipa::ToSchema;

/// Times a plan is made again when other writes to its airspace keep winning the race to
/// store; then the request is refused with 409 `version_conflict`.
pub const MAX_ATTEMPTS: usize = 4;

/// Why one try at writing to an airspace ended without an answer.
#[derive(Debug)]
pub enum Attempt {
    /// Refused: the answer.
    Failed(ApiError),
    /// Another write to the airspace landed between this one's read and its commit
    /// ([`StoreError::AirspaceChanged`]): read and plan again.
    Raced(StoreError),
}

impl From<ApiError> for Attempt {
    fn from(e: ApiError) -> Self {
        Attempt::Failed(e)
    }
}

impl From<StoreError> for Attempt {
    fn from(e: StoreError) -> Self {
        match e {
            StoreError::AirspaceChanged { .. } => Attempt::Raced(e),
            other => Attempt::Failed(other.into()),
        }
    }
}

/// Runs `attempt` (read the airspace, plan, commit with its version) again while other writes
/// win the race, [`MAX_ATTEMPTS`] times in all; the last race lost is 409 `version_conflict`.
///
/// # Errors
/// The attempt's refusal.
pub async fn until_committed<T, F: Future<Output = Result<T, Attempt>>>(
    mut attempt: impl FnMut() -> F,
) -> Result<T, ApiError> {
    for _ in 1..MAX_ATTEMPTS {
        match attempt().await {
            Err(Attempt::Raced(_)) => {}
            Err(Attempt::Failed(e)) => return Err(e),
            Ok(answer) => return Ok(answer),
        }
    }
    attempt().await.map_err(|e| match e {
        Attempt::Failed(e) => e,
        Attempt::Raced(e) => e.into(),
    })
}

/// How a plan request places its aircraft in an airspace (members of the plan body).
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
pub struct FleetOptions {
    /// The airspace: its other aircraft are the ones separated from. Private to the token
    /// unless the operator declared it shared (`--shared-airspace`); default `default`, the
    /// token's own.
    #[serde(default)]
    pub airspace: Option<String>,
    /// Plan around the other aircraft of the airspace of this priority and higher, their
    /// stored paths at their times widened by the separation; one that cannot be avoided is
    /// 409 `conflict`. Without it, a conflicting route is stored and flagged.
    #[serde(default)]
    pub deconflict: bool,
    /// Separation distance, metres (default 1000).
    #[serde(default)]
    #[schema(minimum = 0.0, maximum = 100_000.0)]
    pub separation_m: Option<f64>,
    /// Time buffer each way, seconds (default 30).
    #[serde(default)]
    #[schema(minimum = 0.0, maximum = 3_600.0)]
    pub separation_s: Option<f64>,
    /// Priority (default 0): a higher-priority aircraft keeps its route; lower ones must
    /// avoid it.
    #[serde(default)]
    pub priority: Option<i64>,
}

/// Members of a plan body that [`FleetOptions`] reads.
pub const FLEET_MEMBERS: [&str; 5] = [
    "airspace",
    "deconflict",
    "separation_m",
    "separation_s",
    "priority",
];

/// An aircraft as it plans in its airspace.
#[derive(Debug, Clone)]
pub struct Pilot {
    /// The aircraft, by the store's name (empty for a plan that is not stored).
    pub uav_id: String,
    /// Its airspace, by the store's name.
    pub airspace: String,
    /// Its priority.
    pub priority: i64,
    /// The separation it keeps.
    pub separation: SeparationMinima,
    /// Whether it plans around the others.
    pub deconflict: bool,
}

impl Pilot {
    /// The pilot a plan body describes, for `caller`: its aircraft and airspace by the
    /// store's names (the airspace a plan names, or the caller's default one).
    ///
    /// # Errors
    /// `invalid_input` naming `airspace`, `separation_m` or `separation_s`.
    pub fn new(
        tenancy: &Tenancy,
        caller: &Caller,
        uav_id: Option<&str>,
        options: &FleetOptions,
    ) -> Result<Self, ApiError> {
        let name = match &options.airspace {
            Some(name) => {
                check_identifier("airspace", name)?;
                name.as_str()
            }
            None => DEFAULT_AIRSPACE,
        };
        let airspace = tenancy.airspace(caller, name);
        let defaults = SeparationMinima::default();
        let separation = SeparationMinima {
            separation_m: within("separation_m", options.separation_m, MAX_SEPARATION_M)?
                .unwrap_or(defaults.separation_m),
            separation_s: within("separation_s", options.separation_s, MAX_SEPARATION_S)?
                .unwrap_or(defaults.separation_s),
        };
        Ok(Pilot {
            uav_id: uav_id.map_or_else(String::new, |id| tenancy.aircraft(caller, id)),
            airspace,
            priority: options.priority.unwrap_or(0),
            separation,
            deconflict: options.deconflict,
        })
    }

    /// The pilot of a stored session, deconflicting as `deconflict` says (the session's
    /// choice when `None`).
    #[must_use]
    pub fn of(session: &Session, deconflict: Option<bool>) -> Self {
        Pilot {
            uav_id: session.uav_id.clone(),
            airspace: session.airspace.clone(),
            priority: session.priority,
            separation: session.separation,
            deconflict: deconflict.unwrap_or(session.deconflict),
        }
    }
}

/// Largest separation distance a plan may ask for, metres: more is no minimum between
/// aircraft but a ban on sharing the airspace.
pub const MAX_SEPARATION_M: f64 = 100_000.0;

/// Largest time buffer a plan may ask for, seconds. Conflict tests compare every piece of
/// two tracks flown within the buffer of each other, so a buffer of days would compare every
/// piece with every other.
pub const MAX_SEPARATION_S: f64 = 3_600.0;

fn within(field: &str, value: Option<f64>, max: f64) -> Result<Option<f64>, ApiError> {
    match value {
        Some(v) if !(0.0..=max).contains(&v) => Err(ApiError::invalid(
            field,
            format!("must be a number from 0 to {max}"),
        )),
        other => Ok(other),
    }
}

/// An airspace as read for one plan: its record, read first, then the live sessions of its
/// other aircraft (so that any later change to them bumps the version read).
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// The record.
    pub airspace: Airspace,
    /// The other aircraft's sessions, live and in this airspace.
    pub others: Vec<Session>,
}

impl Snapshot {
    /// The airspace's t = 0: its epoch, or (none yet) the departure of `request`.
    fn epoch(&self, request: &PlanRequest) -> Result<Option<OffsetDateTime>, PlanError> {
        match &self.airspace.epoch {
            Some(text) => Ok(OffsetDateTime::parse(text, &Rfc3339).ok()),
            None => request.departure(),
        }
    }

    /// The airspace after `pilot` stores `route_version` with `pairs`, its epoch set by
    /// `request` when it had none.
    #[must_use]
    pub fn after_route(
        &self,
        pilot: &Pilot,
        request: &PlanRequest,
        route_version: u64,
        pairs: &[ConflictPair],
    ) -> Airspace {
        let mut next =
            self.airspace
                .with_route(&pilot.uav_id, route_version, pilot.priority, pairs, |id| {
                    self.others.iter().any(|s| s.uav_id == id)
                });
        if next.epoch.is_none() {
            next.epoch.clone_from(&request.departure_time);
        }
        next
    }

    /// The airspace after `uav_id`'s session is deleted.
    #[must_use]
    pub fn after_removal(&self, uav_id: &str) -> Airspace {
        self.airspace
            .with_removed(uav_id, |id| self.others.iter().any(|s| s.uav_id == id))
    }
}

/// Seconds from `epoch` to `departure` (0 when either is missing).
fn clock_s(epoch: Option<OffsetDateTime>, departure: Option<OffsetDateTime>) -> f64 {
    match (epoch, departure) {
        (Some(e), Some(d)) => (d - e).as_seconds_f64(),
        _ => 0.0,
    }
}

/// A plan made among an airspace's aircraft, with the conflicts it has.
#[derive(Debug)]
pub struct Among<T> {
    /// The answer.
    pub answer: T,
    /// Its conflicts with the other aircraft (with deconfliction, only lower-priority ones).
    pub pairs: Vec<ConflictPair>,
}

/// The other aircraft placed on one request's plane and clock.
struct Traffic<'a> {
    plane: Plane,
    epoch: Option<OffsetDateTime>,
    clock_s: f64,
    tracks: Vec<(Track, Separation, &'a Session, f64)>,
}

impl<'a> Traffic<'a> {
    fn new(
        snapshot: &'a Snapshot,
        pilot: &Pilot,
        request: &PlanRequest,
    ) -> Result<Self, PlanError> {
        let epoch = snapshot.epoch(request)?;
        let clock = clock_s(epoch, request.departure()?);
        let plane = Plane::of(request)?;
        let mut tracks = Vec::with_capacity(snapshot.others.len());
        for other in &snapshot.others {
            let their_clock = clock_s(epoch, other.request.departure()?);
            let flight = Flight {
                id: &other.uav_id,
                request: &other.request,
                route: &other.route,
                clock_s: their_clock,
            };
            let separation =
                Separation::from(pilot.separation).stricter(Separation::from(other.separation));
            if let Some(track) = plane.track(&flight, clock)? {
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

    /// The aircraft `pilot` must avoid: its priority and higher.
    fn avoided<'t>(
        &'t self,
        pilot: &'t Pilot,
    ) -> impl Iterator<Item = &'t (Track, Separation, &'a Session, f64)> {
        self.tracks
            .iter()
            .filter(|(_, _, s, _)| s.priority >= pilot.priority)
    }

    /// The separation zones of the aircraft `pilot` must avoid, cut fine where they would
    /// hold `departure` (on this plane).
    fn zones(
        &self,
        pilot: &Pilot,
        departure: (Point, f64),
    ) -> Vec<crate::model::world::Restriction> {
        let avoided: Vec<(&Track, Separation)> = self
            .avoided(pilot)
            .map(|(track, separation, _, _)| (track, *separation))
            .collect();
        separation_zones(&avoided, Some(departure))
    }

    /// The aircraft `pilot` must avoid whose separation volume holds `departure` (on this
    /// plane), each with where and when (in the request's frame, on its clock).
    fn holding(&self, pilot: &Pilot, departure: (Point, f64)) -> Vec<Conflict> {
        self.avoided(pilot)
            .filter(|(track, separation, _, _)| holds_departure(track, separation, departure))
            .map(|(_, _, other, _)| Conflict {
                uav_id: other.uav_id.clone(),
                position: self.plane.in_frame(departure.0),
                time_s: departure.1,
                time: self.dated(departure.1),
            })
            .collect()
    }

    /// The conflicts of `route` (answered for `request`) with every other aircraft.
    fn conflicts(
        &self,
        pilot: &Pilot,
        request: &PlanRequest,
        route: &Route,
    ) -> Result<Vec<ConflictPair>, PlanError> {
        let flight = Flight {
            id: &pilot.uav_id,
            request,
            route,
            clock_s: self.clock_s,
        };
        let Some(mine) = self.plane.track(&flight, self.clock_s)? else {
            return Ok(Vec::new());
        };
        Ok(self
            .tracks
            .iter()
            .filter_map(|(theirs, separation, other, their_clock)| {
                let e = first_encounter(&mine, theirs, separation)?;
                Some(ConflictPair {
                    mine: Conflict {
                        uav_id: other.uav_id.clone(),
                        position: self.plane.in_frame(e.position),
                        time_s: e.time_s,
                        time: self.dated(e.time_s),
                    },
                    theirs: Conflict {
                        uav_id: pilot.uav_id.clone(),
                        position: self.plane.in_frame(e.other_position),
                        time_s: e.other_time_s + self.clock_s - their_clock,
                        time: self.dated(e.other_time_s),
                    },
                })
            })
            .collect())
    }
}

/// Plans `request` with `job` among `snapshot`'s aircraft as `pilot`, who begins at
/// `departure` (a point of the request's frame, at a time on its clock: the start at 0, or a
/// replan's pose at its time). With deconfliction: a departure inside the separation volume
/// of an aircraft it must avoid is 409 `conflict` naming them; else it plans around them. When
/// that fails but the plan without them succeeds, the route without them is the answer if it
/// keeps separation from them all (the search's zones hold more than their volumes), and
/// otherwise they are what it cannot avoid: 409 `conflict` listing them. An error never names
/// another aircraft but in `conflict`'s list (whose ids the caller maps to what the station
/// may know).
///
/// # Errors
/// `job`'s errors; 409 `conflict`.
pub fn plan_among<T>(
    snapshot: &Snapshot,
    pilot: &Pilot,
    request: &PlanRequest,
    departure: (Point, f64),
    job: impl Fn(&PlanRequest) -> Result<T, PlanError>,
    route_of: impl Fn(&T) -> &Route,
) -> Result<Among<T>, ApiError> {
    let traffic = Traffic::new(snapshot, pilot, request)?;
    if !pilot.deconflict {
        let answer = job(request)?;
        let pairs = traffic.conflicts(pilot, request, route_of(&answer))?;
        return Ok(Among { answer, pairs });
    }
    let departure = (traffic.plane.local(departure.0), departure.1);
    let held = traffic.holding(pilot, departure);
    if !held.is_empty() {
        return Err(ApiError::conflict(held));
    }
    let mut planning = request.clone();
    planning.traffic = traffic.zones(pilot, departure);
    let answer = match job(&planning) {
        Ok(answer) => answer,
        Err(_) if !planning.traffic.is_empty() => {
            // Refused among them: the plan without them says whether they are the reason
            // (and its error, if it has one, names none of them).
            let free = job(request)?;
            let blocking: Vec<Conflict> = traffic
                .conflicts(pilot, request, route_of(&free))?
                .into_iter()
                .map(|p| p.mine)
                .filter(|c| {
                    snapshot
                        .others
                        .iter()
                        .any(|s| s.uav_id == c.uav_id && s.priority >= pilot.priority)
                })
                .collect();
            if !blocking.is_empty() {
                return Err(ApiError::conflict(blocking));
            }
            free
        }
        Err(e) => return Err(e.into()),
    };
    let pairs = traffic.conflicts(pilot, request, route_of(&answer))?;
    Ok(Among { answer, pairs })
}
