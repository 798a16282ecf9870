//! Tenants kept apart: the store's names for aircraft and airspaces are scoped by the token
//! that made them, so no token reaches another's by any name; airspaces the operator declares
//! shared are the one exception, where each tenant sees the others' aircraft only by opaque
//! ids. Without authentication there is one tenant and names are as given.

use super::airspace::{Airspace, AirspaceEvent, Change, Conflict, Member};
use super::auth::Caller;
use crate::model::certificate::ClearanceClass;
use crate::model::route::Route;
use sha2::{Digest, Sha256};
use std::collections::{BTreeMap, BTreeSet};

/// Between a tenant's name and an aircraft's or airspace's in the store's names: no
/// identifier holds it.
const SCOPE: char = '/';

/// How the callers' names map to the store's and back.
#[derive(Debug, Clone, Default)]
pub struct Tenancy {
    shared: BTreeSet<String>,
    salt: Vec<u8>,
}

impl Tenancy {
    /// Tenancy with the airspaces `shared` open to every token, and `salt` (a secret all
    /// replicas share, such as a digest of the tokens file) making opaque ids unguessable.
    #[must_use]
    pub fn new(shared: &[String], salt: Vec<u8>) -> Self {
        Tenancy {
            shared: shared.iter().cloned().collect(),
            salt,
        }
    }

    /// The store's name of `caller`'s aircraft `uav_id`.
    #[must_use]
    pub fn aircraft(&self, caller: &Caller, uav_id: &str) -> String {
        scoped(caller, uav_id)
    }

    /// The store's name of the airspace `name` as `caller` names it: a shared one as it is,
    /// any other the caller's own.
    #[must_use]
    pub fn airspace(&self, caller: &Caller, name: &str) -> String {
        if self.shared.contains(name) {
            name.to_owned()
        } else {
            scoped(caller, name)
        }
    }

    /// The prefix of every store name of `caller`'s (empty without authentication).
    #[must_use]
    pub fn prefix(caller: &Caller) -> String {
        caller
            .0
            .as_ref()
            .map_or_else(String::new, |name| format!("{name}{SCOPE}"))
    }

    /// The id `caller` knows the aircraft stored as `key` by: its own by the id it gave,
    /// another tenant's by an opaque one that tells nothing of the tenant or the id.
    #[must_use]
    pub fn aircraft_seen(&self, caller: &Caller, key: &str) -> String {
        match own(caller, key) {
            Some(id) => id.to_owned(),
            None => self.opaque(key),
        }
    }

    /// `route` as `caller` sees it: the other aircraft its certificate names, by the ids the
    /// caller knows them by.
    #[must_use]
    pub fn route_seen(&self, caller: &Caller, mut route: Route) -> Route {
        if let Some(certificate) = &mut route.certificate {
            for c in &mut certificate.clearances {
                if c.class == ClearanceClass::Aircraft
                    && let Some(id) = &mut c.object_id
                {
                    *id = self.aircraft_seen(caller, id);
                }
            }
        }
        route
    }

    /// Whether the aircraft stored as `key` is `caller`'s.
    #[must_use]
    pub fn owns(caller: &Caller, key: &str) -> bool {
        own(caller, key).is_some()
    }

    /// The airspace name `caller` knows the airspace stored as `key` by.
    #[must_use]
    pub fn airspace_seen(&self, caller: &Caller, key: &str) -> String {
        if self.shared.contains(key) {
            key.to_owned()
        } else {
            own(caller, key).unwrap_or(key).to_owned()
        }
    }

    /// `conflict` as `caller` sees it: the other aircraft by the id the caller knows it by.
    #[must_use]
    pub fn conflict_seen(&self, caller: &Caller, conflict: &Conflict) -> Conflict {
        Conflict {
            uav_id: self.aircraft_seen(caller, &conflict.uav_id),
            ..conflict.clone()
        }
    }

    /// `conflicts` as `caller` sees them.
    #[must_use]
    pub fn conflicts_seen(&self, caller: &Caller, conflicts: &[Conflict]) -> Vec<Conflict> {
        conflicts
            .iter()
            .map(|c| self.conflict_seen(caller, c))
            .collect()
    }

    /// `airspace` as `caller` sees it: its own aircraft by their ids with everything; the
    /// others by opaque ids with their priority and only their conflicts with the caller's;
    /// only the events about its own aircraft.
    #[must_use]
    pub fn airspace_view(&self, caller: &Caller, airspace: &Airspace) -> Airspace {
        let aircraft: BTreeMap<String, Member> = airspace
            .aircraft
            .iter()
            .map(|(key, member)| {
                let mut seen = member.clone();
                if !Self::owns(caller, key) {
                    seen.route_version = 0;
                    seen.conflicts.retain(|c| Self::owns(caller, &c.uav_id));
                }
                seen.conflicts = self.conflicts_seen(caller, &seen.conflicts);
                (self.aircraft_seen(caller, key), seen)
            })
            .collect();
        Airspace {
            name: self.airspace_seen(caller, &airspace.name),
            aircraft,
            events: airspace
                .events
                .iter()
                .filter_map(|e| self.event_view(caller, e))
                .collect(),
            ..airspace.clone()
        }
    }

    /// `event` as `caller` sees it, if it is about one of the caller's aircraft.
    #[must_use]
    pub fn event_view(&self, caller: &Caller, event: &AirspaceEvent) -> Option<AirspaceEvent> {
        let change = match &event.change {
            Change::Route {
                uav_id,
                route_version,
            } => Change::Route {
                uav_id: own(caller, uav_id)?.to_owned(),
                route_version: *route_version,
            },
            Change::Conflict { uav_id, conflicts } => Change::Conflict {
                uav_id: own(caller, uav_id)?.to_owned(),
                conflicts: self.conflicts_seen(caller, conflicts),
            },
        };
        Some(AirspaceEvent {
            id: event.id,
            change,
        })
    }

    /// An id for the aircraft stored as `key` that is the same on every replica and every
    /// call, and from which neither the tenant nor its id can be read back.
    fn opaque(&self, key: &str) -> String {
        let digest = Sha256::new()
            .chain_update(&self.salt)
            .chain_update(key.as_bytes())
            .finalize();
        let id = u64::from_be_bytes(digest[..8].try_into().unwrap_or_default());
        format!("aircraft-{id:016x}")
    }
}

fn scoped(caller: &Caller, name: &str) -> String {
    format!("{}{name}", Tenancy::prefix(caller))
}

/// The id `caller` gave the aircraft or airspace stored as `key`, if it is the caller's.
fn own<'k>(caller: &Caller, key: &'k str) -> Option<&'k str> {
    match &caller.0 {
        None => Some(key),
        Some(name) => key
            .strip_prefix(name.as_str())
            .and_then(|rest| rest.strip_prefix(SCOPE))
            // A tenant named `a/b` owns `a/b/x`; tenant `a` does not.
            .filter(|id| !id.contains(SCOPE)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn caller(name: &str) -> Caller {
        Caller(Some(name.to_owned()))
    }

    #[test]
    fn tenants_names_never_meet_and_others_are_opaque() {
        let tenancy = Tenancy::new(&["city".to_owned()], b"secret".to_vec());
        let (a, b) = (caller("a"), caller("b"));
        assert_ne!(tenancy.aircraft(&a, "uav-1"), tenancy.aircraft(&b, "uav-1"));
        assert_ne!(
            tenancy.airspace(&a, "default"),
            tenancy.airspace(&b, "default")
        );
        assert_eq!(tenancy.airspace(&a, "city"), tenancy.airspace(&b, "city"));
        let key = tenancy.aircraft(&a, "uav-1");
        assert_eq!(tenancy.aircraft_seen(&a, &key), "uav-1");
        let seen = tenancy.aircraft_seen(&b, &key);
        assert!(
            seen.starts_with("aircraft-") && !seen.contains("uav-1"),
            "{seen}"
        );
        assert_eq!(seen, tenancy.aircraft_seen(&b, &key), "stable");
        // A tenant whose name extends another's owns nothing of the other's.
        let nested = caller("a/b");
        let theirs = tenancy.aircraft(&nested, "x");
        assert!(!Tenancy::owns(&a, &theirs));
        assert!(Tenancy::owns(&nested, &theirs));
        // Without authentication there is one tenant and names are as given.
        let anyone = Caller(None);
        assert_eq!(tenancy.aircraft(&anyone, "uav-1"), "uav-1");
        assert_eq!(tenancy.aircraft_seen(&anyone, "uav-1"), "uav-1");
    }
}
