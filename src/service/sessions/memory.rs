//! Sessions and airspaces in process memory, bounded in number and dropped when idle.

use super::{
    Commit, Session, SessionStore, SessionSummary, StoreError, check_follows, check_session, now_ms,
};
use crate::service::airspace::Airspace;
use std::collections::HashMap;
use std::sync::Mutex;
use std::time::Duration;

/// Sessions and airspaces in process memory: at most `max_sessions` sessions, each dropped
/// after `idle` without a change (within a hundredth of `idle` more: the sweep over every
/// session runs no oftener, since a request among an airspace's aircraft reads each of them).
pub struct MemoryStore {
    state: Mutex<Held>,
    max_sessions: usize,
    idle: Duration,
}

/// How many times per idle period a [`MemoryStore`] drops its expired sessions at most.
const SWEEPS_PER_IDLE: u64 = 100;

/// What a [`MemoryStore`] holds, under one lock so that a commit is atomic.
#[derive(Default)]
struct Held {
    sessions: HashMap<String, Session>,
    airspaces: HashMap<String, Airspace>,
    /// When expired sessions are next dropped, milliseconds since the epoch.
    next_sweep_ms: u64,
}

impl Held {
    /// Refuses `airspaces` unless each stored one is its predecessor.
    fn check_airspaces(&self, airspaces: &[Airspace]) -> Result<(), StoreError> {
        for next in airspaces {
            let current = self.airspaces.get(&next.name).map_or(0, |a| a.version);
            check_follows(next, current)?;
        }
        Ok(())
    }

    fn store_airspaces(&mut self, airspaces: &[Airspace]) {
        for a in airspaces {
            self.airspaces.insert(a.name.clone(), a.clone());
        }
    }
}

impl MemoryStore {
    /// An empty store.
    #[must_use]
    pub fn new(max_sessions: usize, idle: Duration) -> Self {
        MemoryStore {
            state: Mutex::new(Held::default()),
            max_sessions,
            idle,
        }
    }

    /// What it holds, with expired sessions dropped (when the last sweep is a hundredth of
    /// the idle time ago).
    fn live(&self) -> std::sync::MutexGuard<'_, Held> {
        // A panic while holding the lock leaves the maps themselves consistent.
        let mut held = self
            .state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let idle_ms = u64::try_from(self.idle.as_millis()).unwrap_or(u64::MAX);
        let now = now_ms();
        if now >= held.next_sweep_ms {
            let cutoff = now.saturating_sub(idle_ms);
            held.sessions.retain(|_, s| s.updated_at_ms >= cutoff);
            held.next_sweep_ms = now.saturating_add(idle_ms / SWEEPS_PER_IDLE);
        }
        held
    }
}

impl SessionStore for MemoryStore {
    fn get(&self, uav_id: &str) -> Result<Option<Session>, StoreError> {
        Ok(self.live().sessions.get(uav_id).cloned())
    }

    fn commit(&self, change: Commit) -> Result<(), StoreError> {
        let mut held = self.live();
        held.check_airspaces(&change.airspaces)?;
        let id = &change.session.uav_id;
        let stored = held.sessions.get(id).map(|s| s.route_version);
        let room = held.sessions.len() < self.max_sessions;
        check_session(id, stored, change.expected_version, room, self.max_sessions)?;
        held.store_airspaces(&change.airspaces);
        held.sessions.insert(id.clone(), change.session);
        Ok(())
    }

    fn withdraw(&self, uav_id: &str, airspaces: &[Airspace]) -> Result<bool, StoreError> {
        let mut held = self.live();
        held.check_airspaces(airspaces)?;
        held.store_airspaces(airspaces);
        Ok(held.sessions.remove(uav_id).is_some())
    }

    fn airspace(&self, name: &str) -> Result<Airspace, StoreError> {
        Ok(self
            .live()
            .airspaces
            .get(name)
            .cloned()
            .unwrap_or_else(|| Airspace::empty(name)))
    }

    fn list(&self, after: Option<&str>, limit: usize) -> Result<Vec<SessionSummary>, StoreError> {
        let live = self.live();
        let mut ids: Vec<&String> = live
            .sessions
            .keys()
            .filter(|id| after.is_none_or(|a| id.as_str() > a))
            .collect();
        ids.sort();
        Ok(ids
            .into_iter()
            .take(limit)
            .map(|id| live.sessions[id].summary())
            .collect())
    }

    fn count(&self) -> Result<usize, StoreError> {
        Ok(self.live().sessions.len())
    }
}
