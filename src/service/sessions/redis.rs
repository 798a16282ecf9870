//! The shared session store for several replicas: Redis. Every change is one Lua script, so
//! version checks (the session's and its airspaces') are atomic across replicas: of two
//! racing writes one wins, the other gets a conflict. Idle expiry is Redis's own TTL.

use super::{Commit, Session, SessionStore, SessionSummary, StoreError, now_ms};
use crate::service::airspace::Airspace;
use redis::{Client, Connection, Script};
use std::sync::Mutex;
use std::time::Duration;

/// Key prefix of everything this store writes.
const PREFIX: &str = "uav-planner";
/// How long a call may wait on Redis before the store reports itself unavailable.
const IO_TIMEOUT: Duration = Duration::from_secs(2);

/// Lua both scripts share: the airspaces a write stores are `KEYS[3..]`, each with its
/// version before and its JSON as two of the `ARGV`s from `first` on.
macro_rules! airspaces_lua {
    () => {
        r"
local function stale_airspace(first)
  for i = 3, #KEYS do
    local av = tonumber(redis.call('HGET', KEYS[i], 'v') or '0')
    if av ~= tonumber(ARGV[first + 2 * (i - 3)]) then return {4, av, i - 2} end
  end
  return nil
end
local function store_airspaces(first)
  for i = 3, #KEYS do
    local at = first + 2 * (i - 3)
    redis.call('HSET', KEYS[i], 'v', tonumber(ARGV[at]) + 1, 'j', ARGV[at + 1])
  end
end
"
    };
}

/// Checks the airspaces, then creates or replaces the session (when no version is expected)
/// unless that would exceed the limit, or replaces it at the expected version, and stores
/// the airspaces with it.
/// KEYS: session hash, index, airspace hashes; ARGV: id, expected version ('' for none),
/// version, json, now, expiry, max, ttl ms, owner, then each airspace's version before and
/// json.
/// Returns {0} on success, {1} when full, {2} when the expected session is missing,
/// {3, stored} on a stale session version, {4, stored, which} on a stale airspace.
const COMMIT: &str = concat!(
    airspaces_lua!(),
    r"
local stale = stale_airspace(10)
if stale then return stale end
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
store_airspaces(10)
redis.call('HSET', KEYS[1], 'v', ARGV[3], 'u', ARGV[5], 'j', ARGV[4], 'o', ARGV[9])
redis.call('PEXPIRE', KEYS[1], ARGV[8])
redis.call('ZADD', KEYS[2], ARGV[6], ARGV[1])
return {0}
"
);

/// Checks and stores the airspaces, then deletes the session.
/// KEYS: session hash, index, airspace hashes; ARGV: id, then each airspace's version before
/// and json.
/// Returns {1} or {0} (whether a session was deleted), {4, stored, which} on a stale airspace.
const WITHDRAW: &str = concat!(
    airspaces_lua!(),
    r"
local stale = stale_airspace(2)
if stale then return stale end
store_airspaces(2)
local removed = redis.call('DEL', KEYS[1])
redis.call('ZREM', KEYS[2], ARGV[1])
return {removed}
"
);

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

    /// Adds `airspaces` to a script's call: their hashes as keys, their versions before
    /// and JSON as arguments.
    fn with_airspaces(
        call: &mut redis::ScriptInvocation<'_>,
        airspaces: &[Airspace],
    ) -> Result<(), StoreError> {
        for a in airspaces {
            call.key(format!("{PREFIX}:airspace:{}", a.name))
                .arg(a.version.saturating_sub(1))
                .arg(serde_json::to_string(a).map_err(unavailable)?);
        }
        Ok(())
    }

    /// A script's answer `{4, stored, which}`: the stale one of `airspaces`.
    fn airspace_changed(airspaces: &[Airspace], outcome: &[i64]) -> StoreError {
        let at = |i: usize| u64::try_from(outcome.get(i).copied().unwrap_or(0)).unwrap_or(0);
        let stale = usize::try_from(at(2).saturating_sub(1))
            .ok()
            .and_then(|i| airspaces.get(i));
        StoreError::AirspaceChanged {
            name: stale.map(|a| a.name.clone()).unwrap_or_default(),
            expected: stale.map_or(0, |a| a.version.saturating_sub(1)),
            current: at(1),
        }
    }

    fn encode(session: &Session) -> Result<String, StoreError> {
        serde_json::to_string(session).map_err(unavailable)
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
        let now = now_ms();
        let mut call = self.commit.prepare_invoke();
        call.key(Self::key(&session.uav_id))
            .key(Self::index())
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
            .arg(session.owner.as_deref().unwrap_or(""));
        Self::with_airspaces(&mut call, &change.airspaces)?;
        let outcome: Vec<i64> = self.with(|c| call.invoke(c))?;
        let stored = || u64::try_from(outcome.get(1).copied().unwrap_or(0)).unwrap_or(0);
        match outcome.first().copied() {
            Some(0) => Ok(()),
            Some(1) => Err(StoreError::Full(self.max_sessions)),
            Some(2) => Err(StoreError::NotFound(session.uav_id.clone())),
            Some(3) => Err(StoreError::VersionConflict {
                expected: change.expected_version.unwrap_or_default(),
                current: stored(),
            }),
            _ => Err(Self::airspace_changed(&change.airspaces, &outcome)),
        }
    }

    fn withdraw(&self, uav_id: &str, airspaces: &[Airspace]) -> Result<bool, StoreError> {
        let mut call = self.withdraw.prepare_invoke();
        call.key(Self::key(uav_id)).key(Self::index()).arg(uav_id);
        Self::with_airspaces(&mut call, airspaces)?;
        let outcome: Vec<i64> = self.with(|c| call.invoke(c))?;
        match outcome[..] {
            [removed] => Ok(removed > 0),
            _ => Err(Self::airspace_changed(airspaces, &outcome)),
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
