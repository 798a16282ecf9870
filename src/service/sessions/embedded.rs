//! The default session store: redb, an embedded ACID key-value database, in one file under the
//! data directory. Every change is committed durably before the call returns, and conditional
//! updates compare the session's and its airspaces' versions inside the write transaction, so
//! no update is lost.

use super::{
    Commit, Session, SessionStore, SessionSummary, StoreError, check_follows, check_session, now_ms,
};
use crate::service::airspace::Airspace;
use redb::{Database, ReadableDatabase, ReadableTable, ReadableTableMetadata, TableDefinition};
use std::ops::Bound;
use std::path::Path;
use std::time::Duration;

/// Sessions by aircraft id, as JSON.
const SESSIONS: TableDefinition<&str, &str> = TableDefinition::new("sessions");

/// Airspaces by name, as JSON.
const AIRSPACES: TableDefinition<&str, &str> = TableDefinition::new("airspaces");

/// File name of the database inside the data directory.
pub const DATABASE_FILE: &str = "sessions.redb";

/// Sessions in a redb database file.
pub struct EmbeddedStore {
    db: Database,
    max_sessions: usize,
    idle_ms: u64,
}

fn unavailable(e: impl std::fmt::Display) -> StoreError {
    StoreError::Unavailable(e.to_string())
}

impl EmbeddedStore {
    /// Opens (or creates) the store in `dir`.
    ///
    /// # Errors
    /// [`StoreError::Unavailable`] with a one-line cause when the directory cannot be created
    /// or written, or the database file is not a valid database.
    pub fn open(dir: &Path, max_sessions: usize, idle: Duration) -> Result<Self, StoreError> {
        std::fs::create_dir_all(dir)
            .map_err(|e| unavailable(format!("cannot create {}: {e}", dir.display())))?;
        let path = dir.join(DATABASE_FILE);
        let db = Database::create(&path)
            .map_err(|e| unavailable(format!("cannot open {}: {e}", path.display())))?;
        // Create the table now, so that a read-only directory fails here and not later.
        let txn = db.begin_write().map_err(unavailable)?;
        txn.open_table(SESSIONS).map_err(unavailable)?;
        txn.open_table(AIRSPACES).map_err(unavailable)?;
        txn.commit()
            .map_err(|e| unavailable(format!("cannot write {}: {e}", path.display())))?;
        Ok(EmbeddedStore {
            db,
            max_sessions,
            idle_ms: u64::try_from(idle.as_millis()).unwrap_or(u64::MAX),
        })
    }

    fn live(&self, session: &Session) -> bool {
        session.updated_at_ms >= now_ms().saturating_sub(self.idle_ms)
    }

    fn decode(&self, json: &str) -> Result<Option<Session>, StoreError> {
        let session: Session = serde_json::from_str(json).map_err(unavailable)?;
        Ok(self.live(&session).then_some(session))
    }

    /// Checks and writes `airspaces` in `txn` (which a refusal leaves uncommitted).
    fn write_airspaces(
        txn: &redb::WriteTransaction,
        airspaces: &[Airspace],
    ) -> Result<(), StoreError> {
        let mut table = txn.open_table(AIRSPACES).map_err(unavailable)?;
        for next in airspaces {
            let current = match table.get(next.name.as_str()).map_err(unavailable)? {
                Some(json) => {
                    serde_json::from_str::<Airspace>(json.value())
                        .map_err(unavailable)?
                        .version
                }
                None => 0,
            };
            check_follows(next, current)?;
            let json = serde_json::to_string(next).map_err(unavailable)?;
            table
                .insert(next.name.as_str(), json.as_str())
                .map_err(unavailable)?;
        }
        Ok(())
    }
}

impl SessionStore for EmbeddedStore {
    fn get(&self, uav_id: &str) -> Result<Option<Session>, StoreError> {
        let txn = self.db.begin_read().map_err(unavailable)?;
        let table = txn.open_table(SESSIONS).map_err(unavailable)?;
        match table.get(uav_id).map_err(unavailable)? {
            Some(json) => self.decode(json.value()),
            None => Ok(None),
        }
    }

    fn commit(&self, change: Commit) -> Result<(), StoreError> {
        let session = &change.session;
        let json = serde_json::to_string(session).map_err(unavailable)?;
        let txn = self.db.begin_write().map_err(unavailable)?;
        Self::write_airspaces(&txn, &change.airspaces)?;
        {
            let mut table = txn.open_table(SESSIONS).map_err(unavailable)?;
            let stored = table
                .get(session.uav_id.as_str())
                .map_err(unavailable)?
                .map(|v| v.value().to_owned());
            let current = match stored {
                Some(json) => self.decode(&json)?,
                None => None,
            };
            let mut count =
                usize::try_from(table.len().map_err(unavailable)?).unwrap_or(usize::MAX);
            if current.is_none() && count >= self.max_sessions {
                // Expired sessions still occupy rows; drop them before judging the limit.
                let mut expired = Vec::new();
                for entry in table.iter().map_err(unavailable)? {
                    let (key, json) = entry.map_err(unavailable)?;
                    if self.decode(json.value())?.is_none() {
                        expired.push(key.value().to_owned());
                    }
                }
                for key in &expired {
                    table.remove(key.as_str()).map_err(unavailable)?;
                }
                count -= expired.len();
            }
            check_session(
                &session.uav_id,
                current.map(|c| c.route_version),
                change.expected_version,
                count < self.max_sessions,
                self.max_sessions,
            )?;
            table
                .insert(session.uav_id.as_str(), json.as_str())
                .map_err(unavailable)?;
        }
        txn.commit().map_err(unavailable)
    }

    fn withdraw(&self, uav_id: &str, airspaces: &[Airspace]) -> Result<bool, StoreError> {
        let txn = self.db.begin_write().map_err(unavailable)?;
        Self::write_airspaces(&txn, airspaces)?;
        let removed = {
            let mut table = txn.open_table(SESSIONS).map_err(unavailable)?;
            let old = table.remove(uav_id).map_err(unavailable)?;
            match old {
                Some(json) => self.decode(json.value())?.is_some(),
                None => false,
            }
        };
        txn.commit().map_err(unavailable)?;
        Ok(removed)
    }

    fn airspace(&self, name: &str) -> Result<Airspace, StoreError> {
        let txn = self.db.begin_read().map_err(unavailable)?;
        let table = txn.open_table(AIRSPACES).map_err(unavailable)?;
        match table.get(name).map_err(unavailable)? {
            Some(json) => serde_json::from_str(json.value()).map_err(unavailable),
            None => Ok(Airspace::empty(name)),
        }
    }

    fn ping(&self) -> Result<(), StoreError> {
        let txn = self.db.begin_read().map_err(unavailable)?;
        txn.open_table(SESSIONS).map_err(unavailable)?;
        Ok(())
    }

    fn list(&self, after: Option<&str>, limit: usize) -> Result<Vec<SessionSummary>, StoreError> {
        let txn = self.db.begin_read().map_err(unavailable)?;
        let table = txn.open_table(SESSIONS).map_err(unavailable)?;
        let rows = match after {
            Some(a) => table.range((Bound::Excluded(a), Bound::Unbounded)),
            None => table.range(..),
        }
        .map_err(unavailable)?;
        let mut out = Vec::new();
        for entry in rows {
            if out.len() >= limit {
                break;
            }
            let (_, json) = entry.map_err(unavailable)?;
            if let Some(s) = self.decode(json.value())? {
                out.push(s.summary());
            }
        }
        Ok(out)
    }

    /// Rows stored: sessions that expired count until a write at the limit purges them.
    fn count(&self) -> Result<usize, StoreError> {
        let txn = self.db.begin_read().map_err(unavailable)?;
        let table = txn.open_table(SESSIONS).map_err(unavailable)?;
        let rows = table.len().map_err(unavailable)?;
        Ok(usize::try_from(rows).unwrap_or(usize::MAX))
    }
}
