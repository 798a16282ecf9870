//! Per-aircraft sessions: what the planner knows of each aircraft's mission, behind the
//! [`SessionStore`] trait so that other stores can plug in; [`MemoryStore`] keeps them in
//! process with a bound on their number and an idle expiry.

use crate::dynamic::hybrid::Detour;
use crate::model::route::Route;
use crate::request::PlanRequest;
use crate::request::replan::PoseReport;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::sync::Mutex;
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
}

impl Session {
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
    /// Creates or replaces a session unconditionally.
    ///
    /// # Errors
    /// [`StoreError::Full`] for a new session in a full store.
    fn put(&self, session: Session) -> Result<(), StoreError>;
    /// Replaces a session only if its stored version is still `expected_version`.
    ///
    /// # Errors
    /// [`StoreError::VersionConflict`], [`StoreError::NotFound`].
    fn update(&self, session: Session, expected_version: u64) -> Result<(), StoreError>;
    /// Deletes a session; `true` if there was one.
    ///
    /// # Errors
    /// Store failures.
    fn delete(&self, uav_id: &str) -> Result<bool, StoreError>;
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

/// Sessions in process memory: at most `max_sessions`, each dropped after `idle` without a
/// change.
pub struct MemoryStore {
    sessions: Mutex<HashMap<String, Session>>,
    max_sessions: usize,
    idle: Duration,
}

impl MemoryStore {
    /// An empty store.
    #[must_use]
    pub fn new(max_sessions: usize, idle: Duration) -> Self {
        MemoryStore {
            sessions: Mutex::new(HashMap::new()),
            max_sessions,
            idle,
        }
    }

    /// The map with expired sessions dropped.
    fn live(&self) -> std::sync::MutexGuard<'_, HashMap<String, Session>> {
        // A panic while holding the lock leaves the map itself consistent.
        let mut map = self
            .sessions
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let idle_ms = u64::try_from(self.idle.as_millis()).unwrap_or(u64::MAX);
        let cutoff = now_ms().saturating_sub(idle_ms);
        map.retain(|_, s| s.updated_at_ms >= cutoff);
        map
    }
}

impl SessionStore for MemoryStore {
    fn get(&self, uav_id: &str) -> Result<Option<Session>, StoreError> {
        Ok(self.live().get(uav_id).cloned())
    }

    fn put(&self, session: Session) -> Result<(), StoreError> {
        let mut map = self.live();
        if !map.contains_key(&session.uav_id) && map.len() >= self.max_sessions {
            return Err(StoreError::Full(self.max_sessions));
        }
        map.insert(session.uav_id.clone(), session);
        Ok(())
    }

    fn update(&self, session: Session, expected_version: u64) -> Result<(), StoreError> {
        let mut map = self.live();
        let current = map
            .get(&session.uav_id)
            .ok_or_else(|| StoreError::NotFound(session.uav_id.clone()))?
            .route_version;
        if current != expected_version {
            return Err(StoreError::VersionConflict {
                expected: expected_version,
                current,
            });
        }
        map.insert(session.uav_id.clone(), session);
        Ok(())
    }

    fn delete(&self, uav_id: &str) -> Result<bool, StoreError> {
        Ok(self.live().remove(uav_id).is_some())
    }

    fn list(&self, after: Option<&str>, limit: usize) -> Result<Vec<SessionSummary>, StoreError> {
        let live = self.live();
        let mut ids: Vec<&String> = live
            .keys()
            .filter(|id| after.is_none_or(|a| id.as_str() > a))
            .collect();
        ids.sort();
        Ok(ids
            .into_iter()
            .take(limit)
            .map(|id| live[id].summary())
            .collect())
    }

    fn count(&self) -> Result<usize, StoreError> {
        Ok(self.live().len())
    }
}
