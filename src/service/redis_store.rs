//! The shared session store for several replicas: Redis. Every change is one Lua script, so
//! version checks (the session's and its airspace's) are atomic across replicas: of two
//! racing writes one wins, the other gets a conflict. Idle expiry is Redis's own TTL.

use super::airspace::Airspace;
use super::sessions::{Commit, Session, SessionStore, SessionSummary, StoreError, now_ms};
use redis::{Client, Connection, Script};
use std::sync::Mutex;
use std::time::Duration;

/// Key prefix of everything this store writes.
const PREFIX: &str = "uav-planner";
/// How long a call may wait on Redis before the store reports itself unavailable.
const IO_TIMEOUT: Duration = Duration::from_secs(2);

/// Checks and stores the airspace, then creates or replaces the session (when no version is
/// expected) unless that would exceed the limit, or replaces it at the expected version.
/// KEYS: session hash, index, airspace hash (or the session hash again when none);
/// ARGV: id, expected version ('' for none), version, json, now, expiry, max, ttl ms, owner,
/// airspace version before ('' for none), airspace json.
/// Returns {0} on success, {1} when full, {2} when the expected session is missing,
/// {3, stored} on a stale session version, {4, stored} on a stale airspace.
const COMMIT: &str = r"
if ARGV[10] ~= '' then
  local av = tonumber(redis.call('HGET', KEYS[3], 'v') or '0')
  if av ~= tonumber(ARGV[10]) then return {4, av} end
end
redis.call('ZREMRANGEBYSCORE', KEYS[2], '-inf', ARGV[5])
if ARGV[2] == '' then
  if redis.call('EXISTS', KEYS[1]) == 0 and redis.call('ZCARD', KEYS[2]) >= tonumber(ARGV[7]) then
    return {1}
  end
else
  local current = redis.call('HGET', KEYS[1], 'v')
  if not current then return {2} end
  if tonumber(current) ~= tonumber(ARGV[2]) then return {3, tonumber(current)} end
end
if ARGV[10] ~= '' then
  redis.call('HSET', KEYS[3], 'v', tonumber(ARGV[10]) + 1, 'j', ARGV[11])
end
redis.call('HSET', KEYS[1], 'v', ARGV[3], 'u', ARGV[5], 'j', ARGV[4], 'o', ARGV[9])
redis.call('PEXPIRE', KEYS[1], ARGV[8])
redis.call('ZADD', KEYS[2], ARGV[6], ARGV[1])
return {0}
";

/// Checks and stores the airspace, then deletes the session.
/// KEYS: session hash, index, airspace hash (or the session hash again when none);
/// ARGV: id, airspace version before ('' for none), airspace json.
/// Returns {1} or {0} (whether a session was deleted), {4, stored} on a stale airspace.
const WITHDRAW: &str = r"
if ARGV[2] ~= '' then
  local av = tonumber(redis.call('HGET', KEYS[3], 'v') or '0')
  if av ~= tonumber(ARGV[2]) then return {4, av} end
  redis.call('HSET', KEYS[3], 'v', av + 1, 'j', ARGV[3])
end
local removed = redis.call('DEL', KEYS[1])
redis.call('ZREM', KEYS[2], ARGV[1])
return {removed}
";

/// A session hash's version, update time and owner, as `HMGET` returns them.
type SummaryFields = (Option<u64>, Option<u64>, Option<String>);

/// Sessions in Redis, shared by every replica pointed at it.
pub struct RedisStore {
    client: Client,
    connection: Mutex<Option<Connection>>,
    max_sessions: usize,
    idle_ms: u64,
    commit: Script,
    withdraw: Script,
}

fn unavailable(e: impl std::fmt::Display) -> StoreError {
    StoreError::Unavailable(e.to_string())
}

impl RedisStore {
    /// Connects to `url` (`redis://HOST:PORT/DB`).
    ///
    /// # Errors
    /// [`StoreError::Unavailable`] with a one-line cause when the URL is invalid or Redis
    /// does not answer.
    pub fn open(url: &str, max_sessions: usize, idle: Duration) -> Result<Self, StoreError> {
        let client = Client::open(url).map_err(|e| unavailable(format!("{url}: {e}")))?;
        let store = RedisStore {
            client,
            connection: Mutex::new(None),
            max_sessions,
            idle_ms: u64::try_from(idle.as_millis()).unwrap_or(u64::MAX).max(1),
            commit: Script::new(COMMIT),
            withdraw: Script::new(WITHDRAW),
        };
        store
            .ping()
            .map_err(|e| unavailable(format!("{url}: {e}")))?;
        Ok(store)
    }

    /// Runs `call` on the connection, opening one if needed; a failed call drops the
    /// connection so that the next one reconnects (the store recovers when Redis returns).
    fn with<T>(
        &self,
        call: impl FnOnce(&mut Connection) -> redis::RedisResult<T>,
    ) -> Result<T, StoreError> {
        let mut slot = self
            .connection
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if slot.is_none() {
            let connection = self
                .client
                .get_connection_with_timeout(IO_TIMEOUT)
                .map_err(unavailable)?;
            connection
                .set_read_timeout(Some(IO_TIMEOUT))
                .map_err(unavailable)?;
            connection
                .set_write_timeout(Some(IO_TIMEOUT))
                .map_err(unavailable)?;
            *slot = Some(connection);
        }
        let connection = slot.as_mut().expect("just connected");
        call(connection).map_err(|e| {
            *slot = None;
            unavailable(e)
        })
    }

    fn key(uav_id: &str) -> String {
        format!("{PREFIX}:session:{uav_id}")
    }

    fn index() -> String {
        format!("{PREFIX}:sessions")
    }

    /// The airspace's hash, or (without one) a key the scripts do not touch for it.
    fn airspace_key(airspace: Option<&Airspace>, uav_id: &str) -> String {
        airspace.map_or_else(
            || Self::key(uav_id),
            |a| format!("{PREFIX}:airspace:{}", a.name),
        )
    }

    /// The airspace's version before and JSON, as the scripts take them ('' without one).
    fn airspace_args(airspace: Option<&Airspace>) -> Result<(String, String), StoreError> {
        airspace.map_or(Ok((String::new(), String::new())), |a| {
            Ok((
                a.version.saturating_sub(1).to_string(),
                serde_json::to_string(a).map_err(unavailable)?,
            ))
        })
    }

    fn encode(session: &Session) -> Result<String, StoreError> {
        serde_json::to_string(session).map_err(unavailable)
    }
}

impl RedisStore {
    fn airspace_changed(airspace: Option<&Airspace>, current: u64) -> StoreError {
        let (name, expected) = airspace.map_or((String::new(), 0), |a| {
            (a.name.clone(), a.version.saturating_sub(1))
        });
        StoreError::AirspaceChanged {
            name,
            expected,
            current,
        }
    }
}

impl SessionStore for RedisStore {
    fn get(&self, uav_id: &str) -> Result<Option<Session>, StoreError> {
        let json: Option<String> =
            self.with(|c| redis::cmd("HGET").arg(Self::key(uav_id)).arg("j").query(c))?;
        json.map(|j| serde_json::from_str(&j).map_err(unavailable))
            .transpose()
    }

    fn commit(&self, change: Commit) -> Result<(), StoreError> {
        let session = &change.session;
        let json = Self::encode(session)?;
        let airspace = change.airspace.as_ref();
        let (before, airspace_json) = Self::airspace_args(airspace)?;
        let now = now_ms();
        let outcome: Vec<i64> = self.with(|c| {
            self.commit
                .key(Self::key(&session.uav_id))
                .key(Self::index())
                .key(Self::airspace_key(airspace, &session.uav_id))
                .arg(&session.uav_id)
                .arg(
                    change
                        .expected_version
                        .map(|v| v.to_string())
                        .unwrap_or_default(),
                )
                .arg(session.route_version)
                .arg(&json)
                .arg(now)
                .arg(now.saturating_add(self.idle_ms))
                .arg(self.max_sessions)
                .arg(self.idle_ms)
                .arg(session.owner.as_deref().unwrap_or(""))
                .arg(&before)
                .arg(&airspace_json)
                .invoke(c)
        })?;
        let stored = || u64::try_from(outcome.get(1).copied().unwrap_or(0)).unwrap_or(0);
        match outcome.first().copied() {
            Some(0) => Ok(()),
            Some(1) => Err(StoreError::Full(self.max_sessions)),
            Some(2) => Err(StoreError::NotFound(session.uav_id.clone())),
            Some(3) => Err(StoreError::VersionConflict {
                expected: change.expected_version.unwrap_or_default(),
                current: stored(),
            }),
            _ => Err(Self::airspace_changed(airspace, stored())),
        }
    }

    fn withdraw(&self, uav_id: &str, airspace: Option<&Airspace>) -> Result<bool, StoreError> {
        let (before, airspace_json) = Self::airspace_args(airspace)?;
        let outcome: Vec<i64> = self.with(|c| {
            self.withdraw
                .key(Self::key(uav_id))
                .key(Self::index())
                .key(Self::airspace_key(airspace, uav_id))
                .arg(uav_id)
                .arg(&before)
                .arg(&airspace_json)
                .invoke(c)
        })?;
        match outcome[..] {
            [removed] => Ok(removed > 0),
            _ => Err(Self::airspace_changed(
                airspace,
                u64::try_from(outcome.get(1).copied().unwrap_or(0)).unwrap_or(0),
            )),
        }
    }

    fn airspace(&self, name: &str) -> Result<Airspace, StoreError> {
        let json: Option<String> = self.with(|c| {
            redis::cmd("HGET")
                .arg(format!("{PREFIX}:airspace:{name}"))
                .arg("j")
                .query(c)
        })?;
        json.map_or_else(
            || Ok(Airspace::empty(name)),
            |j| serde_json::from_str(&j).map_err(unavailable),
        )
    }

    fn count(&self) -> Result<usize, StoreError> {
        let now = now_ms();
        self.with(|c| {
            redis::cmd("ZCOUNT")
                .arg(Self::index())
                .arg(now)
                .arg("+inf")
                .query(c)
        })
    }

    fn list(&self, after: Option<&str>, limit: usize) -> Result<Vec<SessionSummary>, StoreError> {
        let now = now_ms();
        let mut ids: Vec<String> = self.with(|c| {
            redis::cmd("ZRANGEBYSCORE")
                .arg(Self::index())
                .arg(now)
                .arg("+inf")
                .query(c)
        })?;
        // The index orders by expiry; a page is in id order, and only its sessions are read.
        ids.retain(|id| after.is_none_or(|a| id.as_str() > a));
        ids.sort();
        ids.truncate(limit);
        if ids.is_empty() {
            return Ok(Vec::new());
        }
        let fields: Vec<SummaryFields> = self.with(|c| {
            let mut pipe = redis::pipe();
            for id in &ids {
                pipe.cmd("HMGET")
                    .arg(Self::key(id))
                    .arg("v")
                    .arg("u")
                    .arg("o");
            }
            pipe.query(c)
        })?;
        Ok(ids
            .into_iter()
            .zip(fields)
            .filter_map(|(uav_id, (v, u, o))| {
                Some(SessionSummary {
                    uav_id,
                    route_version: v?,
                    updated_at_ms: u?,
                    owner: o.filter(|o| !o.is_empty()),
                })
            })
            .collect())
    }

    fn ping(&self) -> Result<(), StoreError> {
        self.with(|c| redis::cmd("PING").query::<String>(c))
            .map(drop)
    }
}
