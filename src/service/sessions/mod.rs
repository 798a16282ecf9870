//! Per-aircraft sessions: what the planner knows of each aircraft's mission, and the
//! airspaces they share, behind the [`SessionStore`] trait, and the stores that keep them:
//! in process ([`MemoryStore`]), in an embedded database ([`self::embedded`]) and in Redis
//! ([`self::redis`]).

pub mod embedded;
mod memory;
pub mod redis;

pub use memory::MemoryStore;

use super::airspace::{Airspace, Conflict};
use crate::dynamic::hybrid::Detour;
use crate::model::route::Route;
use crate::model::traffic::Separation;
use crate::request::PlanRequest;
use crate::request::replan::{PoseReport, ReplanAnswer};
use serde::{Deserialize, Serialize};
use std::time::{Duration, SystemTime, UNIX_EPOCH};
use thiserror::Error;
use utoipa::ToSchema;

/// Something that happened to a session's route.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum HistoryEntry {
    /// A static route was planned.
    Planned {
        /// The version it got.
        route_version: u64,
        /// Its length, metres.
        length_m: f64,
    },
    /// A detour was spliced in.
    Detoured {
        /// The version it got.
        route_version: u64,
        /// The detour.
        detour: Detour,
    },
    /// The aircraft was off its route (or pointing elsewhere) and was given a turn-limited
    /// way back onto it or a new plan.
    Rejoined {
        /// The version it got.
        route_version: u64,
    },
    /// New threats were reported that do not touch the route.
    ThreatsNoted {
        /// Their ids.
        threat_ids: Vec<String>,
    },
}

/// One aircraft's mission as the planner knows it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Session {
    /// The aircraft.
    pub uav_id: String,
    /// Bumped on every route change.
    pub route_version: u64,
    /// The plan request, its threats updated with every detection.
    pub request: PlanRequest,
    /// The current route from the last pose (or the start) to the goal.
    pub route: Route,
    /// The last pose reported with a replan.
    pub last_pose: Option<PoseReport>,
    /// How late the aircraft was at its last pose against the route it was flying, seconds
    /// (negative: early): the pose's `time_s` less the time the route planned for the
    /// route's point nearest the pose. `null` until a replan reports a time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lateness_s: Option<f64>,
    /// The latest route changes, oldest first (bounded).
    pub history: Vec<HistoryEntry>,
    /// Last change, milliseconds since the Unix epoch.
    pub updated_at_ms: u64,
    /// Name of the token that created the session, when authentication is on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub owner: Option<String>,
    /// The airspace the aircraft flies in.
    #[serde(default = "default_airspace")]
    pub airspace: String,
    /// Its priority there (higher keeps its route).
    #[serde(default)]
    pub priority: i64,
    /// The separation it keeps from the other aircraft there.
    #[serde(default)]
    pub separation: Separation,
    /// Whether its plans and replans avoid the other aircraft.
    #[serde(default)]
    pub deconflict: bool,
    /// Where its route breaks separation with other aircraft's, as the airspace holds it
    /// when the session is read.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub conflicts: Vec<Conflict>,
}

/// The airspace of sessions stored before airspaces existed, and of callers without a token.
pub const DEFAULT_AIRSPACE: &str = "default";

fn default_airspace() -> String {
    DEFAULT_AIRSPACE.to_owned()
}

/// A session write, checked and made atomically with its airspace's.
#[derive(Debug, Clone, PartialEq)]
pub struct Commit {
    /// The session to store.
    pub session: Session,
    /// The session's version the write was made from; `None`: create or replace.
    pub expected_version: Option<u64>,
    /// The airspaces after the write, each one version after the one it was made from: the
    /// session's, and the one it left when it moved; none: leave airspaces alone.
    pub airspaces: Vec<Airspace>,
}

impl Session {
    /// The session after replan `r` from `pose`: the detections merged into its request, the
    /// new route (its version one more when the route changed) and its history entry.
    #[must_use]
    pub fn replanned(
        &self,
        r: &ReplanAnswer,
        pose: PoseReport,
        lateness_s: Option<f64>,
        deconflict: bool,
    ) -> Session {
        let mut next = self.clone();
        next.request.threats.clone_from(&r.threats);
        next.request.no_fly_zones.clone_from(&r.no_fly_zones);
        next.last_pose = Some(pose);
        next.lateness_s = lateness_s;
        next.updated_at_ms = now_ms();
        next.deconflict = deconflict;
        if r.changed {
            next.route_version += 1;
        }
        let entry = if let Some(d) = &r.detour {
            Some(HistoryEntry::Detoured {
                route_version: next.route_version,
                detour: d.clone(),
            })
        } else if r.changed {
            Some(HistoryEntry::Rejoined {
                route_version: next.route_version,
            })
        } else if !r.new_threat_ids.is_empty() {
            Some(HistoryEntry::ThreatsNoted {
                threat_ids: r.new_threat_ids.clone(),
            })
        } else {
            None
        };
        next.history.extend(entry);
        next.route = r.route.clone();
        next
    }

    /// The session's listing entry.
    #[must_use]
    pub fn summary(&self) -> SessionSummary {
        SessionSummary {
            uav_id: self.uav_id.clone(),
            route_version: self.route_version,
            updated_at_ms: self.updated_at_ms,
            owner: self.owner.clone(),
        }
    }
}

/// A session in a listing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SessionSummary {
    /// The aircraft.
    pub uav_id: String,
    /// Current route version.
    pub route_version: u64,
    /// Last change, milliseconds since the Unix epoch.
    pub updated_at_ms: u64,
    /// Name of the token that owns the session, when authentication is on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub owner: Option<String>,
}

/// Why a store refused.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum StoreError {
    /// The airspace changed since it was read: the write was planned against old routes.
    #[error(
        "airspace `{name}` changed while planning (version {expected} read, {current} stored); retry"
    )]
    AirspaceChanged {
        /// The airspace.
        name: String,
        /// The version the write was made from.
        expected: u64,
        /// The version stored.
        current: u64,
    },
    /// The session was changed since it was read.
    #[error("route version {expected} is stale; the current version is {current}")]
    VersionConflict {
        /// The version the caller read.
        expected: u64,
        /// The version stored.
        current: u64,
    },
    /// No such session.
    #[error("no session for `{0}`")]
    NotFound(String),
    /// The store holds as many sessions as it may.
    #[error("the store holds its maximum of {0} sessions")]
    Full(usize),
    /// The store cannot be reached or read.
    #[error("session store unavailable: {0}")]
    Unavailable(String),
}

/// Where sessions live.
pub trait SessionStore: Send + Sync {
    /// The session of `uav_id`, if any (and not expired).
    ///
    /// # Errors
    /// Store failures.
    fn get(&self, uav_id: &str) -> Result<Option<Session>, StoreError>;
    /// Stores `change.session` if, in one atomic step, its stored version is still the
    /// expected one (when given) and each of `change.airspaces` still follows the stored one
    /// (then stored too).
    ///
    /// # Errors
    /// [`StoreError::VersionConflict`], [`StoreError::NotFound`] (an expected version of a
    /// session that is gone), [`StoreError::AirspaceChanged`], [`StoreError::Full`] for a new
    /// session in a full store.
    fn commit(&self, change: Commit) -> Result<(), StoreError>;
    /// Deletes a session, storing `airspaces` (each one version after the stored one) with
    /// it; `true` if there was one.
    ///
    /// # Errors
    /// [`StoreError::AirspaceChanged`]; store failures.
    fn withdraw(&self, uav_id: &str, airspaces: &[Airspace]) -> Result<bool, StoreError>;
    /// The airspace `name` as stored; an empty one, at version 0, when nothing was.
    ///
    /// # Errors
    /// Store failures.
    fn airspace(&self, name: &str) -> Result<Airspace, StoreError>;
    /// Up to `limit` live sessions whose ids come after `after` (all when `None`), in id
    /// order: one page of a listing, read without reading the rest.
    ///
    /// # Errors
    /// Store failures.
    fn list(&self, after: Option<&str>, limit: usize) -> Result<Vec<SessionSummary>, StoreError>;
    /// How many sessions are stored, without reading them: a store's own count, so that
    /// writes can keep the gauge current whatever the number of sessions.
    ///
    /// # Errors
    /// Store failures.
    fn count(&self) -> Result<usize, StoreError>;
    /// Whether the store answers (for readiness).
    ///
    /// # Errors
    /// [`StoreError::Unavailable`].
    fn ping(&self) -> Result<(), StoreError> {
        self.count().map(drop)
    }
}

/// Milliseconds since the Unix epoch, now.
#[must_use]
pub fn now_ms() -> u64 {
    let since = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap_or(Duration::ZERO);
    u64::try_from(since.as_millis()).unwrap_or(u64::MAX)
}

/// Refuses `next` unless it may be stored over its airspace at version `stored`: it must be
/// the one right after it.
///
/// # Errors
/// [`StoreError::AirspaceChanged`].
pub(crate) fn check_follows(next: &Airspace, stored: u64) -> Result<(), StoreError> {
    if stored + 1 == next.version {
        Ok(())
    } else {
        Err(StoreError::AirspaceChanged {
            name: next.name.clone(),
            expected: next.version.saturating_sub(1),
            current: stored,
        })
    }
}

/// Refuses to write over `stored` what was made from `expected` (or to create a session
/// beyond the limit when `expected` is `None`).
pub(crate) fn check_session(
    uav_id: &str,
    stored: Option<u64>,
    expected: Option<u64>,
    room: bool,
    max: usize,
) -> Result<(), StoreError> {
    match (expected, stored) {
        (None, None) if !room => Err(StoreError::Full(max)),
        (Some(_), None) => Err(StoreError::NotFound(uav_id.to_owned())),
        (Some(e), Some(c)) if e != c => Err(StoreError::VersionConflict {
            expected: e,
            current: c,
        }),
        _ => Ok(()),
    }
}
