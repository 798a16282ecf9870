//! An airspace's other aircraft filed once for the many plans made among them
//! ([`FiledFleet`]): their pieces on one plane and the airspace's clock, each at its own
//! separation, and whether an aircraft a plan meets is still the one filed.

use super::{Aircraft, Plane, clock_s, on_clock};
use crate::error::PlanError;
use crate::model::traffic::{Separation, Track, filed};
use crate::model::world::{FiledPieces, TimedLeg};
use crate::request::PlanRequest;
use std::collections::HashMap;
use std::sync::Arc;
use time::OffsetDateTime;

/// The other aircraft of an airspace filed once for the plans made among them
/// ([`plan_among`](super::plan_among)), on one plane and the airspace's clock, each at its own separation: a
/// plan finds each aircraft there whose track is still the one filed, and files only the
/// others for itself. Built from a snapshot of the airspace, kept while it changes little.
#[derive(Debug)]
pub struct FiledFleet {
    pub(super) plane: Plane,
    pub(super) epoch: Option<OffsetDateTime>,
    /// Each filed aircraft's place, by id.
    places: HashMap<String, usize>,
    /// Each filed aircraft's track on the airspace's clock and separation, by place.
    pub(super) tracks: Vec<(Track, Separation)>,
    pub(super) filed: Arc<FiledPieces>,
}

/// How far a track's times may be from those filed for it, seconds, for it to be the one
/// filed: the same flight placed on two clocks differs by rounding only (a microsecond moves
/// no aircraft by a millimetre, well inside the tracks' tolerance the search keeps).
const SAME_TRACK_S: f64 = 1e-6;

impl FiledFleet {
    /// `others` filed as plans of `request`'s frame see them, on the clock whose t = 0 is
    /// `epoch` (the request's departure when `None`, as [`plan_among`](super::plan_among) takes it); those
    /// `beside` (a filing for the same plane and clock) holds as they fly now are left to it.
    ///
    /// # Errors
    /// An origin or departure time that cannot be read.
    pub fn new(
        others: &[Aircraft],
        epoch: Option<OffsetDateTime>,
        request: &PlanRequest,
        beside: Option<&FiledFleet>,
    ) -> Result<Self, PlanError> {
        let (epoch, _) = on_clock(epoch, request)?;
        let plane = Plane::of(request)?;
        let beside = beside.filter(|b| b.fits(&plane, epoch));
        let mut places = HashMap::with_capacity(others.len());
        let mut tracks = Vec::with_capacity(others.len());
        for other in others {
            let departs = clock_s(epoch, other.flight.request.departure()?);
            let Some(track) = plane.track(&other.flight, departs, 0.0)? else {
                continue;
            };
            if beside.is_some_and(|b| b.place_of(other, &track, 0.0).is_some()) {
                continue;
            }
            places.insert(other.flight.uav_id.to_owned(), tracks.len());
            tracks.push((track, other.separation));
        }
        let refs: Vec<(&Track, Separation)> = tracks.iter().map(|(t, s)| (t, *s)).collect();
        let filed = Arc::new(filed(&refs, (f64::NEG_INFINITY, f64::INFINITY)));
        Ok(FiledFleet {
            plane,
            epoch,
            places,
            tracks,
            filed,
        })
    }

    /// How many aircraft it holds.
    #[must_use]
    pub fn len(&self) -> usize {
        self.tracks.len()
    }

    /// Whether it holds none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.tracks.is_empty()
    }

    /// Whether it was filed for plans on `plane` whose clock's t = 0 is `epoch`: only those
    /// can see it.
    pub(super) fn fits(&self, plane: &Plane, epoch: Option<OffsetDateTime>) -> bool {
        self.plane == *plane && self.epoch == epoch
    }

    /// Where `other` is filed, when it is with `track` (on a plan's clock whose t = 0 falls
    /// at `clock_s`) and its separation.
    pub(super) fn place_of(&self, other: &Aircraft, track: &Track, clock_s: f64) -> Option<usize> {
        let place = *self.places.get(other.flight.uav_id)?;
        let (filed, separation) = &self.tracks[place];
        let same = |mine: &TimedLeg, theirs: &TimedLeg| {
            mine.a == theirs.a
                && mine.b == theirs.b
                && mine.slack.to_bits() == theirs.slack.to_bits()
                && (mine.ta + clock_s - theirs.ta).abs() <= SAME_TRACK_S
                && (mine.tb + clock_s - theirs.tb).abs() <= SAME_TRACK_S
        };
        (*separation == other.separation
            && filed.legs.len() == track.legs.len()
            && track.legs.iter().zip(&filed.legs).all(|(m, t)| same(m, t)))
        .then_some(place)
    }
}
