//! The shared session store for several replicas: Redis. Every change is one Lua script, so
//! version checks are atomic across replicas (one of two racing replans wins, the other gets
//! a conflict), and idle expiry is Redis's own TTL.

use super::sessions::{Session, SessionStore, SessionSummary, StoreError, now_ms};
use redis::{Client, Connection, Script};
use std::sync::Mutex;
use std::time::Duration;

/// Key prefix of everything this store writes.
const PREFIX: &str = "uav-planner";
/// How long a call may wait on Redis before the store reports itself unavailable.
const IO_TIMEOUT: Duration = Duration::from_secs(2);

/// Creates or replaces a session unless that would exceed the limit.
/// KEYS: session hash, index; ARGV: id, version, json, now, expiry, max, ttl ms, owner.
const PUT: &str = r"
redis.call('ZREMRANGEBYSCORE', KEYS[2], '-inf', ARGV[4])
if redis.call('EXISTS', KEYS[1]) == 0 and redis.call('ZCARD', KEYS[2]) >= tonumber(ARGV[6]) then
  return -1
end
redis.call('HSET', KEYS[1], 'v', ARGV[2], 'u', ARGV[4], 'j', ARGV[3], 'o', ARGV[8])
redis.call('PEXPIRE', KEYS[1], ARGV[7])
redis.call('ZADD', KEYS[2], ARGV[5], ARGV[1])
return 0
";

/// Replaces a session only at the expected version.
/// KEYS: session hash, index; ARGV: id, expected, version, json, now, expiry, ttl ms, owner.
/// Returns -1 when missing, the stored version on a conflict, -2 on success.
const UPDATE: &str = r"
local current = redis.call('HGET', KEYS[1], 'v')
if not current then return -1 end
if tonumber(current) ~= tonumber(ARGV[2]) then return tonumber(current) end
redis.call('HSET', KEYS[1], 'v', ARGV[3], 'u', ARGV[5], 'j', ARGV[4], 'o', ARGV[8])
redis.call('PEXPIRE', KEYS[1], ARGV[7])
redis.call('ZADD', KEYS[2], ARGV[6], ARGV[1])
return -2
";

/// A session hash's version, update time and owner, as `HMGET` returns them.
type SummaryFields = (Option<u64>, Option<u64>, Option<String>);

/// Sessions in Redis, shared by every replica pointed at it.
pub struct RedisStore {
    client: Client,
    connection: Mutex<Option<Connection>>,
    max_sessions: usize,
    idle_ms: u64,
    put: Script,
    update: Script,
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
            put: Script::new(PUT),
            update: Script::new(UPDATE),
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

    fn put(&self, session: Session) -> Result<(), StoreError> {
        let json = Self::encode(&session)?;
        let now = now_ms();
        let outcome: i64 = self.with(|c| {
            self.put
                .key(Self::key(&session.uav_id))
                .key(Self::index())
                .arg(&session.uav_id)
                .arg(session.route_version)
                .arg(&json)
                .arg(now)
                .arg(now.saturating_add(self.idle_ms))
                .arg(self.max_sessions)
                .arg(self.idle_ms)
                .arg(session.owner.as_deref().unwrap_or(""))
                .invoke(c)
        })?;
        if outcome < 0 {
            Err(StoreError::Full(self.max_sessions))
        } else {
            Ok(())
        }
    }

    fn update(&self, session: Session, expected_version: u64) -> Result<(), StoreError> {
        let json = Self::encode(&session)?;
        let now = now_ms();
        let outcome: i64 = self.with(|c| {
            self.update
                .key(Self::key(&session.uav_id))
                .key(Self::index())
                .arg(&session.uav_id)
                .arg(expected_version)
                .arg(session.route_version)
                .arg(&json)
                .arg(now)
                .arg(now.saturating_add(self.idle_ms))
                .arg(self.idle_ms)
                .arg(session.owner.as_deref().unwrap_or(""))
                .invoke(c)
        })?;
        match outcome {
            -2 => Ok(()),
            -1 => Err(StoreError::NotFound(session.uav_id)),
            current => Err(StoreError::VersionConflict {
                expected: expected_version,
                current: u64::try_from(current).unwrap_or_default(),
            }),
        }
    }

    fn delete(&self, uav_id: &str) -> Result<bool, StoreError> {
        let (removed, _): (u64, u64) = self.with(|c| {
            redis::pipe()
                .cmd("DEL")
                .arg(Self::key(uav_id))
                .cmd("ZREM")
                .arg(Self::index())
                .arg(uav_id)
                .query(c)
        })?;
        Ok(removed > 0)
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
