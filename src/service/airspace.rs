//! Airspaces: the aircraft that share one, the conflicts between their stored routes, the
//! airspace's version (bumped with every route change, in the same atomic write, so that a
//! plan made against an older airspace is refused rather than stored beside a conflict) and
//! its recent events, which `GET /v1/airspaces/{name}/events` streams.

use crate::request::fleet::Footprint;
pub use crate::request::fleet::{Conflict, ConflictPair};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use utoipa::ToSchema;

/// Events an airspace keeps for its streams: a subscriber further behind misses the oldest.
pub const MAX_EVENTS: usize = 256;

/// One airspace as stored.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Airspace {
    /// Its name.
    pub name: String,
    /// Bumped with every route stored or removed in it (0: nothing ever was).
    pub version: u64,
    /// The airspace's t = 0, RFC 3339: the `departure_time` of the first plan that gave one;
    /// each aircraft's times are on it shifted by its own `departure_time` (plans without one
    /// depart at the epoch).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub epoch: Option<String>,
    /// The aircraft in it, by id.
    #[serde(default)]
    pub aircraft: BTreeMap<String, Member>,
    /// The latest events, oldest first (at most [`MAX_EVENTS`]).
    #[serde(default)]
    pub events: Vec<AirspaceEvent>,
    /// The id of the latest event no longer kept (0: none dropped yet): a stream that saw
    /// less than it has missed some.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub events_dropped_through: u64,
    /// The id of the latest event (0: none yet); each event's is one more than the one
    /// before.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub last_event_id: u64,
}

#[allow(clippy::trivially_copy_pass_by_ref)] // serde's `skip_serializing_if` passes a reference
fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// An aircraft in an airspace.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Member {
    /// Its current route version.
    pub route_version: u64,
    /// Its priority: a deconflicting plan avoids aircraft of its own priority and higher.
    pub priority: i64,
    /// Where its stored route comes too close to another's.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub conflicts: Vec<Conflict>,
    /// Where and when its route can be met (none: anywhere, any time — a record written
    /// before footprints, or a route flying nowhere): a write whose own footprint meets no
    /// changed one's need not be planned again.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub footprint: Option<Footprint>,
}

/// A change in an airspace, with its own number.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct AirspaceEvent {
    /// Its id (the stream's): one more than the event before it in the airspace.
    pub id: u64,
    /// What happened (its `event` names it, as in the stream).
    // Nested, not flattened: an `allOf` over a `oneOf` breaks client generators.
    pub change: Change,
}

/// What happened in an airspace.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum Change {
    /// An aircraft's route was stored (`route_version`) or removed (`null`).
    Route {
        /// The aircraft.
        uav_id: String,
        /// Its new route version; null when its session was deleted.
        route_version: Option<u64>,
    },
    /// An aircraft's route now conflicts with others'.
    Conflict {
        /// The aircraft.
        uav_id: String,
        /// All its conflicts now.
        conflicts: Vec<Conflict>,
    },
}

impl Change {
    /// The event's name in a stream.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Change::Route { .. } => "route",
            Change::Conflict { .. } => "conflict",
        }
    }
}

impl Airspace {
    /// An airspace nothing was stored in yet.
    #[must_use]
    pub fn empty(name: &str) -> Self {
        Airspace {
            name: name.to_owned(),
            ..Airspace::default()
        }
    }

    /// The airspace after `uav_id` stores `route_version` at `priority`, conflicting with
    /// the aircraft in `pairs` (and no others any more); `keep` says which other members are
    /// still there (their sessions live, in this airspace). One version later, with a
    /// `route` event and a `conflict` event for each aircraft whose conflicts grew.
    #[must_use]
    pub fn with_route(
        &self,
        uav_id: &str,
        route_version: u64,
        priority: i64,
        pairs: &[ConflictPair],
        keep: impl Fn(&str) -> bool,
    ) -> Airspace {
        let mut next = self.without_member(uav_id, keep);
        let mine: Vec<Conflict> = pairs.iter().map(|p| p.mine.clone()).collect();
        for pair in pairs {
            if let Some(other) = next.aircraft.get_mut(&pair.mine.uav_id) {
                other.conflicts.push(pair.theirs.clone());
            }
        }
        next.aircraft.insert(
            uav_id.to_owned(),
            Member {
                route_version,
                priority,
                conflicts: mine,
                footprint: None,
            },
        );
        if self.aircraft.get(uav_id).map(|m| m.route_version) != Some(route_version) {
            next.push(Change::Route {
                uav_id: uav_id.to_owned(),
                route_version: Some(route_version),
            });
        }
        let grown: Vec<(String, Vec<Conflict>)> = next
            .aircraft
            .iter()
            .filter(|(id, m)| {
                let before = self.aircraft.get(*id).map_or(&[][..], |b| &b.conflicts[..]);
                m.conflicts
                    .iter()
                    .any(|c| !before.iter().any(|b| b.uav_id == c.uav_id))
            })
            .map(|(id, m)| (id.clone(), m.conflicts.clone()))
            .collect();
        for (id, conflicts) in grown {
            next.push(Change::Conflict {
                uav_id: id,
                conflicts,
            });
        }
        next
    }

    /// The airspace with `uav_id`'s footprint set to `footprint` (nothing else changes).
    #[must_use]
    pub fn with_footprint(mut self, uav_id: &str, footprint: Option<Footprint>) -> Airspace {
        if let Some(member) = self.aircraft.get_mut(uav_id) {
            member.footprint = footprint;
        }
        self
    }

    /// The airspace after `uav_id`'s session is deleted: one version later, with a `route`
    /// event whose version is null.
    #[must_use]
    pub fn with_removed(&self, uav_id: &str, keep: impl Fn(&str) -> bool) -> Airspace {
        let mut next = self.without_member(uav_id, keep);
        next.push(Change::Route {
            uav_id: uav_id.to_owned(),
            route_version: None,
        });
        next
    }

    /// One version later, without `uav_id`, the members `keep` rejects, or any conflict
    /// with them.
    fn without_member(&self, uav_id: &str, keep: impl Fn(&str) -> bool) -> Airspace {
        let mut next = self.clone();
        next.version += 1;
        next.aircraft.retain(|id, _| id != uav_id && keep(id));
        let present: rustc_hash::FxHashSet<String> = next.aircraft.keys().cloned().collect();
        for member in next.aircraft.values_mut() {
            member
                .conflicts
                .retain(|c| c.uav_id != uav_id && present.contains(&c.uav_id));
        }
        next
    }

    fn push(&mut self, change: Change) {
        // Records written before events had ids of their own numbered them by version.
        self.last_event_id = self.last_event() + 1;
        self.events.push(AirspaceEvent {
            id: self.last_event_id,
            change,
        });
        let excess = self.events.len().saturating_sub(MAX_EVENTS);
        if excess > 0 {
            self.events_dropped_through = self.events[excess - 1].id;
            self.events.drain(..excess);
        }
    }

    /// The events after `id`, oldest first.
    pub fn events_after(&self, id: u64) -> impl Iterator<Item = &AirspaceEvent> {
        self.events.iter().filter(move |e| e.id > id)
    }

    /// The id of the latest event (0: none yet).
    #[must_use]
    pub fn last_event(&self) -> u64 {
        self.last_event_id
            .max(self.events.last().map_or(0, |e| e.id))
    }

    /// Whether a stream that has every event through `id` can go on from the kept ones: not
    /// when some after it were dropped, nor when `id` is past this airspace's latest (an id
    /// from a store that has since been emptied, say).
    #[must_use]
    pub fn resumes_after(&self, id: u64) -> bool {
        (self.events_dropped_through..=self.last_event()).contains(&id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::Point;

    fn pair(me: &str, other: &str) -> ConflictPair {
        let at = |id: &str| Conflict {
            uav_id: id.to_owned(),
            position: Point::new(1.0, 2.0),
            time_s: 10.0,
            time: None,
        };
        ConflictPair {
            mine: at(other),
            theirs: at(me),
        }
    }

    #[test]
    fn conflicts_are_kept_on_both_sides_and_cleared_with_the_route() {
        let keep = |_: &str| true;
        let a = Airspace::empty("x").with_route("a", 1, 0, &[], keep);
        let b = a.with_route("b", 1, 0, &[pair("b", "a")], keep);
        assert_eq!(b.version, 2);
        assert_eq!(b.aircraft["a"].conflicts[0].uav_id, "b");
        assert_eq!(b.aircraft["b"].conflicts[0].uav_id, "a");
        let names: Vec<&str> = b.events_after(1).map(|e| e.change.name()).collect();
        assert_eq!(names, ["route", "conflict", "conflict"]);
        // b replans clear of a: both lose the conflict, and no conflict event is sent.
        let clear = b.with_route("b", 2, 0, &[], keep);
        assert!(clear.aircraft.values().all(|m| m.conflicts.is_empty()));
        assert_eq!(clear.events_after(b.last_event()).count(), 1);
        // a is deleted: b keeps no conflict with it.
        let gone = b.with_removed("a", keep);
        assert!(gone.aircraft["b"].conflicts.is_empty());
        assert!(!gone.aircraft.contains_key("a"));
    }

    #[test]
    fn a_stream_resumes_only_where_no_event_was_dropped() {
        let keep = |_: &str| true;
        let mut airspace = Airspace::empty("x");
        assert!(airspace.resumes_after(0));
        // Each store with a conflict is three events of one version: a route event and
        // both aircraft's conflicts, each with its own id.
        airspace = airspace.with_route("a", 1, 0, &[], keep);
        for version in 1..=100 {
            airspace = airspace.with_route("b", version, 0, &[pair("b", "a")], keep);
            airspace = airspace.with_route("b", version, 0, &[], keep);
        }
        assert_eq!(airspace.version, 201);
        assert_eq!(airspace.events.len(), MAX_EVENTS);
        assert!(airspace.events.windows(2).all(|w| w[1].id == w[0].id + 1));
        let oldest = airspace.events[0].id;
        let latest = airspace.last_event();
        assert_eq!(latest, airspace.events[MAX_EVENTS - 1].id);
        assert_eq!(airspace.events_dropped_through, oldest - 1);
        assert!(airspace.resumes_after(oldest - 1));
        assert!(!airspace.resumes_after(oldest - 2));
        assert!(airspace.resumes_after(latest));
        assert!(!airspace.resumes_after(latest + 1));
        assert!(!Airspace::empty("y").resumes_after(3));
    }

    #[test]
    fn events_of_one_write_have_ids_of_their_own() {
        let keep = |_: &str| true;
        let b = Airspace::empty("x")
            .with_route("a", 1, 0, &[], keep)
            .with_route("b", 1, 0, &[pair("b", "a")], keep);
        let ids: Vec<u64> = b.events.iter().map(|e| e.id).collect();
        assert_eq!(ids, [1, 2, 3, 4]);
        assert_eq!(b.events_after(2).count(), 2);
        // A record from before numbered its events by version: new ones follow them.
        let mut old = b.clone();
        old.last_event_id = 0;
        for e in &mut old.events {
            e.id = 2;
        }
        let next = old.with_route("c", 1, 0, &[], keep);
        assert_eq!(next.events.last().map(|e| e.id), Some(3));
    }

    #[test]
    fn members_whose_sessions_are_gone_are_dropped() {
        let keep = |_: &str| true;
        let both = Airspace::empty("x")
            .with_route("a", 1, 0, &[], keep)
            .with_route("b", 1, 0, &[pair("b", "a")], keep);
        let next = both.with_route("c", 1, 0, &[], |id| id != "a");
        assert_eq!(next.aircraft.keys().collect::<Vec<_>>(), ["b", "c"]);
        assert!(next.aircraft["b"].conflicts.is_empty());
    }
}
