//! Other aircraft's stored routes placed on one request's plane and clock, for deconfliction:
//! the frame work (tangent planes, shared clock); the geometry is the core's
//! [`crate::model::traffic`].

use super::PlanRequest;
use crate::error::PlanError;
use crate::model::frame::GeoFrame;
use crate::model::geometry::Point;
use crate::model::path::PathElement;
use crate::model::route::Route;
use crate::model::traffic::Track;

/// A stored flight: the aircraft's request (its frame and speed), its route in that frame,
/// and where its t = 0 falls on the airspace's clock.
#[derive(Debug, Clone, Copy)]
pub struct Flight<'a> {
    /// The aircraft.
    pub id: &'a str,
    /// Its request.
    pub request: &'a PlanRequest,
    /// Its route, as answered.
    pub route: &'a Route,
    /// Its t = 0 on the airspace's clock, seconds.
    pub clock_s: f64,
}

/// The plane a request plans on, where other flights are placed.
pub struct Plane {
    geo: Option<GeoFrame>,
}

impl Plane {
    /// The plane of `request`.
    ///
    /// # Errors
    /// An origin that cannot be a tangent plane's.
    pub fn of(request: &PlanRequest) -> Result<Plane, PlanError> {
        Ok(Plane {
            geo: request.geo_frame()?,
        })
    }

    /// `flight`'s track on this plane, timed on the clock of a flight whose t = 0 falls at
    /// `clock_s` on the airspace's; `None` when one of the two is `local` and the other
    /// `wgs84`: a local frame has no place on the Earth, so such routes never meet.
    ///
    /// # Errors
    /// An origin of `flight`'s that cannot be a tangent plane's.
    pub fn track(&self, flight: &Flight, clock_s: f64) -> Result<Option<Track>, PlanError> {
        let theirs = Plane::of(flight.request)?;
        if self.geo.is_some() != theirs.geo.is_some() {
            return Ok(None);
        }
        let path: Vec<PathElement> = match &theirs.geo {
            Some(g) => flight
                .route
                .path
                .iter()
                .map(|e| e.mapped(&|p| g.project(p)))
                .collect(),
            None => flight.route.path.clone(),
        };
        let t0 = flight.route.path_times.first().map_or(0.0, |t| t[0]);
        let track = Track::flown(
            flight.id,
            &path,
            t0 + flight.clock_s - clock_s,
            flight.request.vehicle.speed_mps,
        );
        Ok(Some(match (&self.geo, &theirs.geo) {
            (Some(mine), Some(g)) => track.mapped(|p| mine.project(g.to_geographic(p))),
            _ => track,
        }))
    }

    /// A point of the request's frame on this plane.
    #[must_use]
    pub fn local(&self, p: Point) -> Point {
        self.geo.as_ref().map_or(p, |g| g.project(p))
    }

    /// A point of this plane in the request's frame.
    #[must_use]
    pub fn in_frame(&self, p: Point) -> Point {
        self.geo.as_ref().map_or(p, |g| g.to_geographic(p))
    }
}
