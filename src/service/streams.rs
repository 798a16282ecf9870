//! Airspace event streams that hold under many subscribers: one watcher per airspace reads
//! the store when it changes (woken by this replica's writes, polling for other replicas')
//! and fans its new events out through one bounded ring that every subscriber reads at its
//! own pace; one that falls behind the ring is told to `resync`, so no subscriber slows a
//! write or another subscriber. Open streams are capped below the connection cap.

use super::airspace::{Airspace, AirspaceEvent};
use super::sessions::{SessionStore, StoreError};
use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::sync::{OwnedSemaphorePermit, Semaphore, broadcast};

/// How often a watcher looks at the store for changes made by other replicas.
pub const EVENT_POLL: Duration = Duration::from_millis(500);

/// Events a watcher's ring holds for its subscribers: as many as an airspace keeps, so a
/// subscriber the ring has left behind has missed no more than a reconnection would.
const RING: usize = super::airspace::MAX_EVENTS;

/// What a watcher sends its subscribers.
#[derive(Debug, Clone)]
pub enum Fanned {
    /// A new event.
    Event(Arc<AirspaceEvent>),
    /// The watcher's read of the store missed events (dropped before it read them): read
    /// the airspace afresh; later events follow.
    Resync {
        /// The airspace's latest event id then.
        through: u64,
        /// Its version then.
        version: u64,
    },
}

/// The watchers of the airspaces being streamed, and the cap on open streams.
pub struct StreamHub {
    watchers: Mutex<HashMap<String, broadcast::Sender<Fanned>>>,
    permits: Arc<Semaphore>,
    /// Names of airspaces this replica just changed.
    changed: broadcast::Sender<String>,
}

/// One open stream's hold on the hub: its permit (given back when the stream ends) and its
/// subscription to the airspace's watcher.
pub struct Subscription {
    /// Events from the watcher, from the moment of subscribing.
    pub events: broadcast::Receiver<Fanned>,
    _permit: OwnedSemaphorePermit,
}

impl StreamHub {
    /// A hub letting at most `max_streams` streams be open at once.
    #[must_use]
    pub fn new(max_streams: usize) -> Self {
        StreamHub {
            watchers: Mutex::default(),
            permits: Arc::new(Semaphore::new(max_streams)),
            changed: broadcast::channel(64).0,
        }
    }

    /// Wakes the watcher of airspace `name`, if it has one.
    pub fn changed(&self, name: &str) {
        // No watcher is no error.
        let _ = self.changed.send(name.to_owned());
    }

    /// How many airspaces have a watcher (each ends within a poll of its last subscriber
    /// leaving).
    #[must_use]
    pub fn watched(&self) -> usize {
        self.lock().len()
    }

    /// Subscribes to airspace `name`'s events (starting its watcher if it has none), or
    /// `None` when as many streams are open as may be.
    pub fn subscribe(
        self: &Arc<Self>,
        store: &Arc<dyn SessionStore>,
        name: &str,
        from: &Airspace,
    ) -> Option<Subscription> {
        let permit = self.permits.clone().try_acquire_owned().ok()?;
        let mut watchers = self.lock();
        let events = if let Some(sender) = watchers.get(name) {
            sender.subscribe()
        } else {
            let (sender, events) = broadcast::channel(RING);
            watchers.insert(name.to_owned(), sender.clone());
            let watch = Watch {
                hub: self.clone(),
                store: store.clone(),
                name: name.to_owned(),
                sender,
                seen: from.last_event(),
            };
            tokio::spawn(watch.run(self.changed.subscribe()));
            events
        };
        Some(Subscription {
            events,
            _permit: permit,
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<String, broadcast::Sender<Fanned>>> {
        self.watchers
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// One airspace's watcher.
struct Watch {
    hub: Arc<StreamHub>,
    store: Arc<dyn SessionStore>,
    name: String,
    sender: broadcast::Sender<Fanned>,
    /// The latest event id sent.
    seen: u64,
}

impl Watch {
    async fn run(mut self, mut woken: broadcast::Receiver<String>) {
        loop {
            let wait = async {
                loop {
                    match woken.recv().await {
                        Ok(name) if name != self.name => {}
                        _ => break,
                    }
                }
            };
            let _ = tokio::time::timeout(EVENT_POLL, wait).await;
            {
                // Removed under the hub's lock, so that no subscriber joins a watcher that
                // is ending.
                let mut watchers = self.hub.lock();
                if self.sender.receiver_count() == 0 {
                    watchers.remove(&self.name);
                    return;
                }
            }
            let (store, name) = (self.store.clone(), self.name.clone());
            let read: Result<Airspace, StoreError> =
                tokio::task::spawn_blocking(move || store.airspace(&name))
                    .await
                    .unwrap_or_else(|e| Err(StoreError::Unavailable(e.to_string())));
            // A store that does not answer is read again at the next poll.
            let Ok(airspace) = read else { continue };
            self.send_after(&airspace);
        }
    }

    /// Sends `airspace`'s events after the latest one sent, or a resync when some of them
    /// are no longer kept.
    fn send_after(&mut self, airspace: &Airspace) {
        if !airspace.resumes_after(self.seen) {
            self.seen = airspace.last_event();
            let _ = self.sender.send(Fanned::Resync {
                through: self.seen,
                version: airspace.version,
            });
            return;
        }
        for event in airspace.events_after(self.seen) {
            self.seen = event.id;
            let _ = self.sender.send(Fanned::Event(Arc::new(event.clone())));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::service::sessions::MemoryStore;
    use tokio::sync::broadcast::error::RecvError;

    /// A subscriber that stops reading is passed by the ring (and told so when it reads
    /// again), while one that reads gets every event once, in order; with both gone the
    /// watcher ends.
    #[tokio::test]
    async fn a_subscriber_that_stops_reading_slows_no_one_and_is_told_it_was_passed() {
        let store: Arc<dyn SessionStore> = Arc::new(MemoryStore::new(10, Duration::from_mins(10)));
        let hub = Arc::new(StreamHub::new(2));
        let start = store.airspace("x").unwrap();
        let mut stopped = hub.subscribe(&store, "x", &start).expect("room");
        let mut reading = hub.subscribe(&store, "x", &start).expect("room");
        assert!(
            hub.subscribe(&store, "x", &start).is_none(),
            "capped at two"
        );
        let writes = u64::try_from(RING).unwrap() + 50;
        let mut airspace = start;
        let mut got = Vec::new();
        for version in 1..=writes {
            airspace = airspace.with_route("a", version, 0, &[], |_| true);
            // A withdrawal of no session stores the airspace alone.
            store.withdraw("nobody", &[airspace.clone()]).unwrap();
            hub.changed("x");
            match tokio::time::timeout(Duration::from_secs(5), reading.events.recv()).await {
                Ok(Ok(Fanned::Event(e))) => got.push(e.id),
                other => panic!("{other:?}"),
            }
        }
        assert_eq!(got, (1..=writes).collect::<Vec<_>>());
        assert!(matches!(
            stopped.events.recv().await,
            Err(RecvError::Lagged(_))
        ));
        drop((stopped, reading));
        for _ in 0..20 {
            if hub.watched() == 0 {
                break;
            }
            tokio::time::sleep(EVENT_POLL).await;
        }
        assert_eq!(hub.watched(), 0, "the watcher ended with its subscribers");
        assert!(
            hub.subscribe(&store, "x", &airspace).is_some(),
            "places given back"
        );
    }
}
