//! Planning among the other aircraft of an airspace: who an aircraft is there ([`Pilot`]),
//! the airspace as read for one plan ([`Snapshot`]), planning with their routes as moving
//! zones when asked and finding the conflicts of what was planned ([`plan_among`]). Storing
//! the result with the airspace's version is the store's atomic commit.

use super::airspace::{Airspace, ConflictPair};
use super::auth::Caller;
use super::error::{ApiError, check_identifier};
use super::sessions::{DEFAULT_AIRSPACE, Session, SessionStore, StoreError};
use super::tenancy::Tenancy;
use crate::error::PlanError;
use crate::model::geometry::Point;
use crate::model::route::Route;
use crate::model::traffic::Separation;
use crate::request::fleet::{
    self, Aircraft, Among, FiledFleet, FleetError, Flight, Footprint, Own, on_clock,
};
use crate::request::{PlanRequest, Scenario};
use serde::Deserialize;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, PoisonError};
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

/// Times a write that does not deconflict is tried: its route, planned once, does not depend
/// on the other aircraft, so another try only reads the airspace and finds its conflicts again.
pub const MAX_ALONE_ATTEMPTS: usize = 32;

/// The attempts a write of `pilot`'s may make: few when each plans again among the others,
/// more when each only finds conflicts again ([`Planned`]).
#[must_use]
pub fn attempts(pilot: &Pilot) -> usize {
    if pilot.deconflict {
        MAX_ATTEMPTS
    } else {
        MAX_ALONE_ATTEMPTS
    }
}

/// What a write that does not deconflict planned, kept across its attempts: its route does not
/// depend on the other aircraft, so a lost race need not plan it again.
pub struct Planned<T>(std::sync::Mutex<Option<T>>);

impl<T: Clone> Planned<T> {
    /// Nothing planned yet.
    #[must_use]
    pub fn new() -> Self {
        Planned(std::sync::Mutex::new(None))
    }

    /// What was planned, when `pilot` plans alone and it was.
    #[must_use]
    pub fn reused(&self, pilot: &Pilot) -> Option<T> {
        if pilot.deconflict {
            return None;
        }
        self.0
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .clone()
    }

    /// Keeps `answer` for the next attempt.
    pub fn keep(&self, answer: &T) {
        *self
            .0
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner) = Some(answer.clone());
    }
}

impl<T: Clone> Default for Planned<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// Runs `attempt` (read the airspace, plan, commit with its version) again while other writes
/// win the race, `attempts` times in all; the last race lost is 409 `version_conflict`.
///
/// # Errors
/// The attempt's refusal.
pub async fn until_committed<T, F: Future<Output = Result<T, Attempt>>>(
    attempts: usize,
    mut attempt: impl FnMut() -> F,
) -> Result<T, ApiError> {
    for _ in 1..attempts {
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

/// What the airspace of an aircraft that names none and does not deconflict is called before
/// its id: a character no airspace a plan names may hold.
pub const ALONE: &str = "~";

/// How a plan request places its aircraft in an airspace (members of the plan body).
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
pub struct FleetOptions {
    /// The airspace: its other aircraft are the ones separated from. Private to the token
    /// unless the operator declared it shared (`--shared-airspace`). Absent: with
    /// `deconflict`, `default` (the token's own); without, an airspace of the aircraft's own
    /// (`~` and its id, which no plan can name, but read and streamed as any other): it flies
    /// alone, no conflicts are looked for, and its writes wait on no other aircraft's.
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
    pub separation: Separation,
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
        let name = match (&options.airspace, uav_id) {
            (Some(name), _) => {
                check_identifier("airspace", name)?;
                name.clone()
            }
            (None, Some(id)) if !options.deconflict => format!("{ALONE}{id}"),
            (None, _) => DEFAULT_AIRSPACE.to_owned(),
        };
        let airspace = tenancy.airspace(caller, &name);
        let defaults = Separation::default();
        let separation = Separation {
            distance_m: within("separation_m", options.separation_m, MAX_SEPARATION_M)?
                .unwrap_or(defaults.distance_m),
            time_s: within("separation_s", options.separation_s, MAX_SEPARATION_S)?
                .unwrap_or(defaults.time_s),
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

/// Which aircraft of an airspace a [`Snapshot`] reads besides its record.
#[derive(Debug, Clone)]
pub enum Reading {
    /// None.
    Record,
    /// The others whose footprints meet where and when a route planned for the request from
    /// the time on its clock can be: the rest can neither be met by it nor change it.
    Reach(Box<PlanRequest>, f64),
    /// All of them, the pilot's own too (to file them all).
    Everyone,
}

impl Reading {
    /// Those a route planned for `request` from `t0_s` on its clock can meet.
    #[must_use]
    pub fn reach(request: &PlanRequest, t0_s: f64) -> Reading {
        Reading::Reach(Box::new(request.clone()), t0_s)
    }
}

/// An airspace as read for one plan: its record, read first, then the live sessions of its
/// other aircraft (so that any later change to them bumps the version read).
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// The record.
    pub airspace: Airspace,
    /// The other aircraft's sessions, live and in this airspace.
    pub others: Arc<[Session]>,
    /// Members of the record whose sessions were found gone (expired, or moved to another
    /// airspace): a write drops them.
    pub gone: Vec<String>,
}

/// Most times a write is laid anew on an airspace that other writes changed meanwhile
/// without touching anything it was planned against (see [`Snapshot::rebased`]).
pub const MAX_REBASES: usize = 64;

impl Snapshot {
    /// Where and when a route `pilot` plans for `request` from `t0_s` on its clock (0, or
    /// a replan's pose time) can be met at most, on `airspace`'s clock (see
    /// [`Footprint::reach`]); `None` when that cannot be told (a departure that does not
    /// parse: validation refuses it later).
    #[must_use]
    pub fn reach(
        airspace: &Airspace,
        pilot: &Pilot,
        request: &PlanRequest,
        t0_s: f64,
    ) -> Option<Footprint> {
        let (_, clock) = on_clock(epoch(airspace), request).ok()?;
        Some(Footprint::reach(request, pilot.separation, clock + t0_s))
    }

    /// The airspace after `pilot` stores `route_version` with `pairs` and `footprint`, its
    /// epoch set by `request` when it had none.
    #[must_use]
    pub fn after_route(
        &self,
        pilot: &Pilot,
        request: &PlanRequest,
        route_version: u64,
        among: (&[ConflictPair], Option<Footprint>),
    ) -> Airspace {
        let (pairs, footprint) = among;
        let mut next = self
            .airspace
            .with_route(&pilot.uav_id, route_version, pilot.priority, pairs, |id| {
                !self.gone.iter().any(|g| g == id)
            })
            .with_footprint(&pilot.uav_id, footprint);
        if next.epoch.is_none() {
            next.epoch.clone_from(&request.departure_time);
        }
        next
    }

    /// A job filing this snapshot's aircraft for the plans of `request`'s frame among them,
    /// as `refiling` says (see [`FiledFleet::new`]; `None` when a stored departure or origin
    /// cannot be read).
    pub fn filing(
        &self,
        request: &PlanRequest,
        refiling: Refiling,
    ) -> impl FnOnce() -> Option<FiledFleet> + Send + 'static {
        let (others, epoch, request) = (
            Arc::clone(&self.others),
            epoch(&self.airspace),
            request.clone(),
        );
        move || {
            let beside = match &refiling {
                Refiling::Base => None,
                Refiling::Beside(base) => Some(base.as_ref()),
            };
            FiledFleet::new(&aircraft(&others), epoch, &request, beside).ok()
        }
    }

    /// The airspace after `uav_id`'s session is deleted.
    #[must_use]
    pub fn after_removal(&self, uav_id: &str) -> Airspace {
        self.airspace
            .with_removed(uav_id, |id| !self.gone.iter().any(|g| g == id))
    }

    /// This snapshot laid on `current` (the airspace as stored now, changed by other writes
    /// since this was read), for a write by `uav_id` whose route has `footprint` and
    /// conflicts `pairs`: when no aircraft that changed meanwhile (came, left, or stored
    /// another route) is one the write conflicts with or has a footprint meeting the
    /// write's, and the clock is the same, nothing the write was planned and judged against
    /// is different, so it holds on `current`. `None` otherwise: plan again. A write that
    /// flies nowhere (no footprint: a deletion, a route at its goal) always holds.
    #[must_use]
    pub fn rebased(
        &self,
        current: Airspace,
        uav_id: &str,
        footprint: Option<&Footprint>,
        pairs: &[ConflictPair],
    ) -> Option<Snapshot> {
        if let Some(mine) = footprint {
            if current.epoch != self.airspace.epoch {
                return None;
            }
            let before = &self.airspace.aircraft;
            let changed = current
                .aircraft
                .iter()
                .filter(|(id, m)| before.get(*id).map(|b| b.route_version) != Some(m.route_version))
                .map(|(id, m)| (id, m.footprint.as_ref()))
                .chain(
                    before
                        .keys()
                        .filter(|id| !current.aircraft.contains_key(*id))
                        .map(|id| (id, None)),
                );
            for (id, theirs) in changed {
                if id == uav_id {
                    continue;
                }
                let paired = pairs.iter().any(|p| p.mine.uav_id == *id);
                let gone = !current.aircraft.contains_key(id);
                if paired || (!gone && theirs.is_none_or(|t| t.meets(mine))) {
                    return None;
                }
            }
        }
        // A member found gone that was written again since is back: it stays.
        let unchanged = |id: &String| {
            current.aircraft.get(id).map(|m| m.route_version)
                == self.airspace.aircraft.get(id).map(|m| m.route_version)
        };
        let gone = self
            .gone
            .iter()
            .filter(|id| unchanged(id))
            .cloned()
            .collect();
        Some(Snapshot {
            airspace: current,
            others: Arc::clone(&self.others),
            gone,
        })
    }

    /// Runs `write` (a commit built from a snapshot) on this one, and again on the airspace
    /// as stored whenever another write landed first without touching this one (see
    /// [`Snapshot::rebased`]; at most [`MAX_REBASES`] times): the race is lost only to
    /// writes that change what this one was planned against.
    ///
    /// # Errors
    /// [`StoreError::AirspaceChanged`] when it was; `write`'s and the store's errors.
    pub fn commit_rebasing<T>(
        self,
        store: &dyn SessionStore,
        uav_id: &str,
        among: (&[ConflictPair], Option<&Footprint>),
        mut write: impl FnMut(&Snapshot) -> Result<T, StoreError>,
    ) -> Result<T, StoreError> {
        let (pairs, footprint) = among;
        let mut snapshot = self;
        let mut rebases = 0;
        loop {
            match write(&snapshot) {
                Err(e @ StoreError::AirspaceChanged { .. }) if rebases < MAX_REBASES => {
                    rebases += 1;
                    let StoreError::AirspaceChanged { name, .. } = &e else {
                        return Err(e);
                    };
                    // Another airspace in the write (the one an aircraft leaves) is read
                    // afresh by `write` itself.
                    if *name == snapshot.airspace.name {
                        let current = store.airspace(name)?;
                        snapshot = snapshot
                            .rebased(current, uav_id, footprint, pairs)
                            .ok_or(e)?;
                    }
                }
                other => return other,
            }
        }
    }
}

/// An airspace's t = 0, if it has one.
fn epoch(airspace: &Airspace) -> Option<OffsetDateTime> {
    airspace
        .epoch
        .as_deref()
        .and_then(|text| OffsetDateTime::parse(text, &Rfc3339).ok())
}

impl From<FleetError> for ApiError {
    fn from(e: FleetError) -> Self {
        match e {
            FleetError::Plan(e) => e.into(),
            FleetError::Conflict(conflicts) => ApiError::conflict(conflicts),
        }
    }
}

/// `sessions` as the core's aircraft.
fn aircraft(sessions: &[Session]) -> Vec<Aircraft<'_>> {
    sessions
        .iter()
        .map(|s| Aircraft {
            flight: Flight {
                uav_id: &s.uav_id,
                request: &s.request,
                route: &s.route,
            },
            separation: s.separation,
            priority: s.priority,
        })
        .collect()
}

/// Plans `scenario` with `job` among `snapshot`'s aircraft as `pilot`, who begins at
/// `departure` (see [`fleet::plan_among`]): the other sessions as the core's aircraft, the
/// airspace's epoch as its clock, those `shared` holds as they fly now seen there.
///
/// # Errors
/// `job`'s errors; 409 `conflict`.
pub fn plan_among<T>(
    snapshot: &Snapshot,
    pilot: &Pilot,
    scenario: &Scenario,
    (departure, shared): ((Point, f64), &[Arc<FiledFleet>]),
    job: impl Fn(&Scenario) -> Result<T, PlanError>,
    route_of: impl Fn(&T) -> &Route,
) -> Result<Among<T>, ApiError> {
    let others = aircraft(&snapshot.others);
    let own = Own {
        id: pilot.uav_id.clone(),
        priority: pilot.priority,
        separation: pilot.separation,
        deconflict: pilot.deconflict,
    };
    let epoch = epoch(&snapshot.airspace);
    let shared: Vec<&FiledFleet> = shared.iter().map(AsRef::as_ref).collect();
    Ok(fleet::plan_among(
        &others, &own, epoch, scenario, departure, &shared, job, route_of,
    )?)
}

/// Fewest aircraft a deconflicted plan files for itself before those are filed for the
/// plans after it: below it, filing them costs a plan less than a millisecond.
pub const REFILE_AT: usize = 16;

/// The airspace's aircraft are filed anew all together once those filed beside its filing
/// (and those its plans still file for themselves) are more than one in this many of it:
/// filing a thousand takes 40–130 ms of a core, filing the few since takes a few.
pub const REBASE_SHARE: usize = 8;

/// Most airspaces whose aircraft are kept filed; past it the one used least recently is
/// forgotten (each holds its aircraft's pieces: about 30 KB per aircraft of a 300 km route,
/// 150 pieces of about 190 bytes with their index).
pub const MAX_FILED_AIRSPACES: usize = 16;

/// The airspaces' aircraft filed once for the deconflicted plans made among them (see
/// [`FiledFleet`]), in two: most of them, filed all together now and then (`base`), and
/// those filed beside them since (`recent`). Each plan sees those whose tracks are still the
/// ones filed and files the others for itself; when those reach [`REFILE_AT`], the ones
/// beside are filed anew from that plan's snapshot, off the request's path, or all of them
/// when that would be more than one in [`REBASE_SHARE`] of the base.
#[derive(Debug, Default)]
pub struct Filings {
    airspaces: Mutex<HashMap<String, Filing>>,
}

#[derive(Debug, Default)]
struct Filing {
    base: Option<Arc<FiledFleet>>,
    recent: Option<Arc<FiledFleet>>,
    refiling: bool,
    /// Routes stored in the airspace since it was last filed anew.
    stored: usize,
    /// When last used, by a count of uses of all filings.
    used: u64,
}

/// The mark of a use of a filing now: later than every one before.
fn next_use(airspaces: &HashMap<String, Filing>) -> u64 {
    airspaces.values().map(|f| f.used).max().unwrap_or(0) + 1
}

/// Forgets the airspaces used least recently (those only written, never used, first) but
/// `kept` and those being filed, down to [`MAX_FILED_AIRSPACES`].
fn forget_least_used(airspaces: &mut HashMap<String, Filing>, kept: &str) {
    while airspaces.len() > MAX_FILED_AIRSPACES {
        let Some(oldest) = airspaces
            .iter()
            .filter(|(name, f)| !f.refiling && name.as_str() != kept)
            .min_by_key(|(_, f)| f.used)
            .map(|(name, _)| name.clone())
        else {
            break;
        };
        airspaces.remove(&oldest);
    }
}

/// What a plan's airspace is filed anew as: all its aircraft, or those beside `base`.
#[derive(Debug, Clone)]
pub enum Refiling {
    /// All of them.
    Base,
    /// Those that `base` does not hold as they fly now.
    Beside(Arc<FiledFleet>),
}

impl Filing {
    /// How this airspace is to be filed anew now that `beside` of its aircraft are not in
    /// its base (or all, without one), unless it is being filed already; marked as being
    /// filed.
    fn refiling_with(&mut self, beside: usize) -> Option<Refiling> {
        if self.refiling {
            return None;
        }
        (self.refiling, self.stored) = (true, 0);
        let beside = self.recent.as_ref().map_or(0, |r| r.len()) + beside;
        Some(match &self.base {
            Some(base) if beside * REBASE_SHARE <= base.len() => Refiling::Beside(base.clone()),
            _ => Refiling::Base,
        })
    }
}

impl Filings {
    fn airspaces(&self) -> std::sync::MutexGuard<'_, HashMap<String, Filing>> {
        self.airspaces
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
    }

    /// The filings of `airspace`: its base, then those filed beside it.
    #[must_use]
    pub fn get(&self, airspace: &str) -> Vec<Arc<FiledFleet>> {
        let mut airspaces = self.airspaces();
        let next = next_use(&airspaces);
        let Some(filing) = airspaces.get_mut(airspace) else {
            return Vec::new();
        };
        filing.used = next;
        filing.base.iter().chain(&filing.recent).cloned().collect()
    }

    /// How `airspace` is to be filed anew after a plan there filed `alone` of its aircraft
    /// for itself, if it is; it is then marked as being filed, so that one plan at a time
    /// files it.
    #[must_use]
    pub fn refiling(&self, airspace: &str, alone: usize) -> Option<Refiling> {
        if alone < REFILE_AT {
            return None;
        }
        self.airspaces()
            .entry(airspace.to_owned())
            .or_default()
            .refiling_with(alone)
    }

    /// Notes a route stored in `airspace`; once [`REFILE_AT`] were since it was last filed
    /// anew, how it is to be filed now (all of it read for that), marked as being filed.
    #[must_use]
    pub fn stored(&self, airspace: &str) -> Option<Refiling> {
        let mut airspaces = self.airspaces();
        airspaces.entry(airspace.to_owned()).or_default().stored += 1;
        forget_least_used(&mut airspaces, airspace);
        let filing = airspaces.get_mut(airspace)?;
        if filing.stored < REFILE_AT {
            return None;
        }
        let stored = filing.stored;
        filing.refiling_with(stored)
    }

    /// Files `airspace` anew as `refiling` said, as `fleet` (none: the filing failed, and
    /// the next plan may try). A base read by a plan that saw less than half of the base it
    /// replaces (its reach held fewer aircraft) is not kept: the plans that read more would
    /// file the rest for themselves.
    pub fn put(&self, airspace: &str, refiling: &Refiling, fleet: Option<FiledFleet>) {
        let mut airspaces = self.airspaces();
        let next = next_use(&airspaces);
        let filing = airspaces.entry(airspace.to_owned()).or_default();
        filing.refiling = false;
        if let Some(fleet) = fleet {
            match refiling {
                Refiling::Base => {
                    if filing
                        .base
                        .as_ref()
                        .is_none_or(|b| 2 * fleet.len() >= b.len())
                    {
                        filing.base = Some(Arc::new(fleet));
                        filing.recent = None;
                    }
                }
                Refiling::Beside(_) => filing.recent = Some(Arc::new(fleet)),
            }
            filing.used = next;
        }
        forget_least_used(&mut airspaces, airspace);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::Point;
    use crate::request::fleet::Conflict;

    fn footprint(x: f64) -> Footprint {
        Footprint {
            geographic: false,
            min: Point::new(x, 0.0),
            max: Point::new(x + 1000.0, 1000.0),
            from_s: 0.0,
            until_s: 100.0,
        }
    }

    fn placed(airspace: &Airspace, id: &str, version: u64, x: f64) -> Airspace {
        airspace
            .with_route(id, version, 0, &[], |_| true)
            .with_footprint(id, Some(footprint(x)))
    }

    #[test]
    fn a_write_is_laid_anew_only_past_changes_that_cannot_touch_it() {
        let read = placed(
            &placed(&Airspace::empty("x"), "a", 1, 0.0),
            "g",
            1,
            50_000.0,
        );
        let snapshot = Snapshot {
            airspace: read.clone(),
            others: Arc::default(),
            gone: vec!["g".to_owned()],
        };
        let mine = Some(footprint(500.0));
        // Far away: another aircraft came, and the one found gone was written again.
        let far = placed(&placed(&read, "b", 1, 20_000.0), "g", 2, 50_000.0);
        let rebased = snapshot.rebased(far.clone(), "me", mine.as_ref(), &[]);
        let rebased = rebased.expect("nothing it was planned against changed");
        assert_eq!(rebased.airspace, far);
        assert!(rebased.gone.is_empty(), "g is back");
        // Near: one that came where it flies, or one it was planned against that moved.
        let near = placed(&read, "c", 1, 900.0);
        assert!(snapshot.rebased(near, "me", mine.as_ref(), &[]).is_none());
        let moved = placed(&read, "a", 2, 30_000.0);
        let paired = ConflictPair {
            mine: Conflict {
                uav_id: "a".to_owned(),
                position: Point::new(0.0, 0.0),
                time_s: 1.0,
                time: None,
            },
            theirs: Conflict {
                uav_id: "me".to_owned(),
                position: Point::new(0.0, 0.0),
                time_s: 1.0,
                time: None,
            },
        };
        assert!(
            snapshot
                .rebased(moved.clone(), "me", mine.as_ref(), &[paired])
                .is_none()
        );
        assert!(snapshot.rebased(moved, "me", mine.as_ref(), &[]).is_some());
        // Another clock, or an aircraft with no footprint (anywhere, any time).
        let mut dated = far.clone();
        dated.epoch = Some("2026-12-23T10:00:00Z".to_owned());
        assert!(snapshot.rebased(dated, "me", mine.as_ref(), &[]).is_none());
        let unknown = read.with_route("d", 1, 0, &[], |_| true);
        assert!(
            snapshot
                .rebased(unknown.clone(), "me", mine.as_ref(), &[])
                .is_none()
        );
        // A write that flies nowhere (a deletion) always holds.
        assert!(snapshot.rebased(unknown, "me", None, &[]).is_some());
    }

    /// An airspace filing of no aircraft, as the store's put takes one.
    fn no_aircraft() -> FiledFleet {
        let request: PlanRequest = serde_json::from_value(serde_json::json!({
            "bounds": {"min": [0.0, 0.0], "max": [1000.0, 1000.0]},
            "start": [100.0, 100.0], "goal": [900.0, 900.0],
            "vehicle": {"speed_mps": 50.0, "min_turn_radius_m": 100.0, "max_turn_angle_deg": 30.0,
                        "step_m": 100.0, "radar_range_m": 0.0},
            "threats": [],
        }))
        .unwrap();
        FiledFleet::new(&[], None, &request, None).unwrap()
    }

    #[test]
    fn an_airspace_is_filed_anew_after_enough_routes_stored_or_filed_by_one_plan() {
        let filings = Filings::default();
        for _ in 1..REFILE_AT {
            assert!(filings.stored("a").is_none());
        }
        let Some(refiling) = filings.stored("a") else {
            panic!("the sixteenth route stored files the airspace");
        };
        assert!(matches!(refiling, Refiling::Base));
        // One filing of an airspace at a time, whatever asks.
        assert!(filings.refiling("a", 10 * REFILE_AT).is_none());
        for _ in 0..2 * REFILE_AT {
            assert!(filings.stored("a").is_none());
        }
        filings.put("a", &refiling, Some(no_aircraft()));
        assert_eq!(filings.get("a").len(), 1);
        // The routes stored while it was filed count from its start.
        assert!(filings.stored("a").is_some());
        filings.put("a", &Refiling::Base, None);
        assert!(filings.refiling("a", REFILE_AT - 1).is_none());
        assert!(filings.refiling("a", REFILE_AT).is_some());
    }

    #[test]
    fn airspaces_only_written_are_forgotten_first_and_never_the_one_written() {
        let filings = Filings::default();
        for _ in 0..REFILE_AT {
            let _ = filings.stored("used");
        }
        filings.put("used", &Refiling::Base, Some(no_aircraft()));
        for k in 0..4 * MAX_FILED_AIRSPACES {
            let name = format!("written-{k}");
            assert!(filings.stored(&name).is_none());
            let airspaces = filings.airspaces();
            assert!(airspaces.len() <= MAX_FILED_AIRSPACES);
            assert!(airspaces.contains_key(&name) && airspaces.contains_key("used"));
        }
    }
}
