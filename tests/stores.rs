//! One contract, every store: create, read, list, replace, conditional update, delete,
//! expiry, concurrent conditional updates and airspace versions checked with the session in
//! one atomic write, run against the memory, embedded and Redis stores.
// Drives the service (its router, binary or stores): needs the `service` feature.
#![cfg(feature = "service")]

mod common;

use common::test_redis;
use std::sync::Arc;
use std::time::Duration;
use uav_planner::model::traffic::Separation;
use uav_planner::service::airspace::Airspace;
use uav_planner::service::sessions::embedded::EmbeddedStore;
use uav_planner::service::sessions::redis::RedisStore;
use uav_planner::service::sessions::{
    Commit, MemoryStore, Session, SessionStore, StoreError, now_ms,
};
use uav_planner::{PlanRequest, Route};

fn session(uav_id: &str, route_version: u64) -> Session {
    let path = format!(
        "{}/examples/scenarios/paper-1.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let request: PlanRequest =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    Session {
        uav_id: uav_id.to_owned(),
        route_version,
        route: Route {
            waypoints: vec![request.start, request.goal],
            path: Vec::new(),
            eta_s: Vec::new(),
            path_times: Vec::new(),
            certificate: None,
        },
        request,
        last_pose: None,
        lateness_s: None,
        history: Vec::new(),
        updated_at_ms: now_ms(),
        owner: None,
        airspace: "default".to_owned(),
        priority: 0,
        separation: Separation::default(),
        deconflict: false,
        conflicts: Vec::new(),
    }
}

fn put(store: &dyn SessionStore, session: Session) -> Result<(), StoreError> {
    store.commit(Commit {
        session,
        expected_version: None,
        airspaces: Vec::new(),
    })
}

fn update(store: &dyn SessionStore, session: Session, expected: u64) -> Result<(), StoreError> {
    store.commit(Commit {
        session,
        expected_version: Some(expected),
        airspaces: Vec::new(),
    })
}

fn contract(store: &dyn SessionStore) {
    assert_eq!(store.get("a").unwrap(), None);
    put(store, session("a", 1)).unwrap();
    put(store, session("b", 1)).unwrap();
    assert_eq!(store.get("a").unwrap().unwrap().route_version, 1);
    let ids: Vec<String> = {
        let l = store.list(None, usize::MAX).unwrap();
        l.into_iter().map(|s| s.uav_id).collect()
    };
    assert_eq!(ids, ["a", "b"]);
    // Pages, in id order.
    let page = |after: Option<&str>, limit| -> Vec<String> {
        store
            .list(after, limit)
            .unwrap()
            .into_iter()
            .map(|s| s.uav_id)
            .collect()
    };
    assert_eq!(page(None, 1), ["a"]);
    assert_eq!(page(Some("a"), 10), ["b"]);
    assert!(page(Some("b"), 10).is_empty());
    assert_eq!(store.count().unwrap(), 2);
    // Replace unconditionally, then update conditionally.
    put(store, session("a", 2)).unwrap();
    update(store, session("a", 3), 2).unwrap();
    assert_eq!(
        update(store, session("a", 4), 2),
        Err(StoreError::VersionConflict {
            expected: 2,
            current: 3
        })
    );
    assert_eq!(store.get("a").unwrap().unwrap().route_version, 3);
    assert!(matches!(
        update(store, session("zzz", 2), 1),
        Err(StoreError::NotFound(_))
    ));
    assert!(store.withdraw("b", &[]).unwrap());
    assert!(!store.withdraw("b", &[]).unwrap());
    assert_eq!(store.get("b").unwrap(), None);
    assert_eq!(store.count().unwrap(), 1);
}

/// Sixteen writers race to move one session from version 1 to 2: exactly one wins.
fn concurrent_updates(store: &Arc<dyn SessionStore>) {
    put(store.as_ref(), session("race", 1)).unwrap();
    let handles: Vec<_> = (0..16)
        .map(|_| {
            let store = store.clone();
            std::thread::spawn(move || update(store.as_ref(), session("race", 2), 1))
        })
        .collect();
    let results: Vec<_> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    assert_eq!(results.iter().filter(|r| r.is_ok()).count(), 1);
    assert!(
        results
            .iter()
            .filter(|r| r.is_err())
            .all(|r| matches!(r, Err(StoreError::VersionConflict { .. })))
    );
    assert_eq!(store.get("race").unwrap().unwrap().route_version, 2);
}

/// Sixteen writers race to store sixteen aircraft in one airspace, each from the airspace's
/// version 1: exactly one wins, the others learn the airspace changed and store nothing.
fn airspace_races(store: &Arc<dyn SessionStore>) {
    let first = Airspace::empty("shared").with_route("first", 1, 0, &[], |_| true);
    store
        .commit(Commit {
            session: session("first", 1),
            expected_version: None,
            airspaces: vec![first.clone()],
        })
        .unwrap();
    assert_eq!(store.airspace("shared").unwrap(), first);
    let handles: Vec<_> = (0..16)
        .map(|i| {
            let (store, first) = (store.clone(), first.clone());
            std::thread::spawn(move || {
                let id = format!("racer{i}");
                store.commit(Commit {
                    session: session(&id, 1),
                    expected_version: None,
                    airspaces: vec![first.with_route(&id, 1, 0, &[], |_| true)],
                })
            })
        })
        .collect();
    let results: Vec<_> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    assert_eq!(
        results.iter().filter(|r| r.is_ok()).count(),
        1,
        "{results:?}"
    );
    assert!(results.iter().all(|r| r.is_ok()
        || matches!(
            r,
            Err(StoreError::AirspaceChanged {
                expected: 1,
                current: 2,
                ..
            })
        )));
    let stored = store.airspace("shared").unwrap();
    assert_eq!(stored.version, 2);
    let racers: Vec<&String> = stored.aircraft.keys().filter(|k| *k != "first").collect();
    assert_eq!(racers.len(), 1);
    assert!(store.get(racers[0]).unwrap().is_some());
    let losers = (0..16)
        .map(|i| format!("racer{i}"))
        .filter(|id| id != racers[0] && store.get(id).unwrap().is_some())
        .count();
    assert_eq!(losers, 0, "a losing write stored its session");
    // The winner moves to another airspace, leaving this one in the same write: refused
    // whole while this one is stale, stored whole once it is not.
    let winner = racers[0].clone();
    let elsewhere = Airspace::empty("elsewhere").with_route(&winner, 2, 0, &[], |_| true);
    let moved = |from: &Airspace| Commit {
        session: Session {
            airspace: "elsewhere".to_owned(),
            ..session(&winner, 2)
        },
        expected_version: None,
        airspaces: vec![elsewhere.clone(), from.with_removed(&winner, |_| true)],
    };
    assert!(matches!(
        store.commit(moved(&first)),
        Err(StoreError::AirspaceChanged { name, expected: 1, current: 2 }) if name == "shared"
    ));
    assert_eq!(store.airspace("elsewhere").unwrap().version, 0);
    assert_eq!(store.get(&winner).unwrap().unwrap().route_version, 1);
    store.commit(moved(&stored)).unwrap();
    assert_eq!(store.airspace("elsewhere").unwrap(), elsewhere);
    let stored = store.airspace("shared").unwrap();
    assert_eq!(stored.version, 3);
    assert!(!stored.aircraft.contains_key(&winner));
    assert_eq!(store.get(&winner).unwrap().unwrap().airspace, "elsewhere");
    // A withdrawal from a stale airspace is refused too, and deletes nothing.
    assert!(matches!(
        store.withdraw("first", &[first.with_removed("first", |_| true)]),
        Err(StoreError::AirspaceChanged { .. })
    ));
    assert!(store.get("first").unwrap().is_some());
    let gone = stored.with_removed("first", |_| true);
    assert!(
        store
            .withdraw("first", std::slice::from_ref(&gone))
            .unwrap()
    );
    assert_eq!(store.airspace("shared").unwrap(), gone);
}

/// Idle sessions expire: for a store with a 60 ms idle expiry.
fn expiry(store: &dyn SessionStore) {
    put(store, session("old", 1)).unwrap();
    std::thread::sleep(Duration::from_millis(120));
    assert_eq!(store.get("old").unwrap(), None, "idle sessions expire");
    assert!(store.list(None, usize::MAX).unwrap().is_empty());
}

/// A full store refuses a new aircraft: for a store of two sessions that do not expire
/// during the test (a short expiry would race a slow machine).
fn limit(store: &dyn SessionStore) {
    put(store, session("one", 1)).unwrap();
    put(store, session("two", 1)).unwrap();
    assert_eq!(put(store, session("three", 1)), Err(StoreError::Full(2)));
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("uav-planner-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn the_memory_store_keeps_the_contract() {
    contract(&MemoryStore::new(100, Duration::from_hours(1)));
    concurrent_updates(
        &(Arc::new(MemoryStore::new(100, Duration::from_hours(1))) as Arc<dyn SessionStore>),
    );
    airspace_races(
        &(Arc::new(MemoryStore::new(100, Duration::from_hours(1))) as Arc<dyn SessionStore>),
    );
    expiry(&MemoryStore::new(100, Duration::from_millis(60)));
    limit(&MemoryStore::new(2, Duration::from_hours(1)));
}

#[test]
fn the_embedded_store_keeps_the_contract() {
    let open = |name: &str, max, idle| EmbeddedStore::open(&temp_dir(name), max, idle).unwrap();
    contract(&open("contract", 100, Duration::from_hours(1)));
    concurrent_updates(
        &(Arc::new(open("race", 100, Duration::from_hours(1))) as Arc<dyn SessionStore>),
    );
    airspace_races(
        &(Arc::new(open("airspace", 100, Duration::from_hours(1))) as Arc<dyn SessionStore>),
    );
    expiry(&open("expiry", 100, Duration::from_millis(60)));
    limit(&open("limit", 2, Duration::from_hours(1)));
}

#[test]
fn the_embedded_store_survives_reopening() {
    let dir = temp_dir("reopen");
    {
        let store = EmbeddedStore::open(&dir, 100, Duration::from_hours(1)).unwrap();
        put(&store, session("kept", 7)).unwrap();
    }
    let store = EmbeddedStore::open(&dir, 100, Duration::from_hours(1)).unwrap();
    assert_eq!(store.get("kept").unwrap().unwrap().route_version, 7);
}

#[test]
fn an_unusable_data_directory_fails_with_a_one_line_cause() {
    let dir = temp_dir("corrupt");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("sessions.redb"), "not a database").unwrap();
    let Err(err) = EmbeddedStore::open(&dir, 10, Duration::from_hours(1)) else {
        panic!("a corrupt file opened");
    };
    let message = err.to_string();
    assert!(matches!(err, StoreError::Unavailable(_)));
    assert_eq!(message.lines().count(), 1, "{message}");
    assert!(message.contains("sessions.redb"), "{message}");
}

fn flushed(url: &str, max: usize, idle: Duration) -> RedisStore {
    let client = redis::Client::open(url).unwrap();
    let mut c = client.get_connection().unwrap();
    redis::cmd("FLUSHDB").query::<()>(&mut c).unwrap();
    RedisStore::open(url, max, idle).unwrap()
}

#[test]
fn the_redis_store_keeps_the_contract() {
    let Some(url) = test_redis(0) else { return };
    contract(&flushed(&url, 100, Duration::from_hours(1)));
    let store: Arc<dyn SessionStore> = Arc::new(flushed(&url, 100, Duration::from_hours(1)));
    concurrent_updates(&store);
    airspace_races(
        &(Arc::new(flushed(&url, 100, Duration::from_hours(1))) as Arc<dyn SessionStore>),
    );
    expiry(&flushed(&url, 100, Duration::from_millis(60)));
    limit(&flushed(&url, 2, Duration::from_hours(1)));
}

#[test]
fn an_unreachable_redis_fails_with_a_one_line_cause() {
    let Err(err) = RedisStore::open("redis://127.0.0.1:1/0", 10, Duration::from_hours(1)) else {
        panic!("nothing listens on port 1");
    };
    assert!(matches!(err, StoreError::Unavailable(_)));
    assert_eq!(err.to_string().lines().count(), 1, "{err}");
}
