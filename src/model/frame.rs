//! Geographic frames. A request in `wgs84` gives positions as `[lon, lat]` degrees (GeoJSON
//! order); the planners work in metres on the local east-north tangent plane at the mission's
//! origin (`map_3d`'s ENU on the WGS84 ellipsoid, height dropped), and answers go back to
//! longitude and latitude through [`Positions`].

use crate::error::{NoRouteReason, PlanError, Unsafe};
use crate::model::certificate::Certificate;
use crate::model::geometry::Point;
use crate::model::path::PathElement;
use crate::model::polygon::Polygon;
use crate::model::route::Route;
use crate::model::world::{Bounds, Detection, NoFlyZone, Threat};
use map_3d::{Ellipsoid, enu2geodetic, geodetic2enu};
use serde::{Deserialize, Serialize};

/// How a request gives positions.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Frame {
    /// `[x, y]` metres, x east and y north, on the caller's own plane.
    #[default]
    Local,
    /// `[lon, lat]` degrees on WGS84; distances and radii stay in metres.
    Wgs84,
}

/// Farthest a position may lie from the origin: within it the tangent plane's lengths stay
/// within 0.1% of the geodesic ones (the scale error grows as `(d / R)² / 6`).
pub const MAX_ORIGIN_DISTANCE_M: f64 = 500_000.0;

/// Largest spacing of the vertices along each edge of a geographic rectangle's ring,
/// metres: a chord of a parallel 1.5 km long strays from it by under 5 cm (its radius of
/// curvature on the plane is thousands of kilometres).
pub const BOX_EDGE_SPACING_M: f64 = 1500.0;

/// Most pieces per edge of a geographic rectangle's ring (the ring stays within the
/// polygon vertex limit); edges longer than 360 km get longer chords.
const MAX_BOX_EDGE_PIECES: f64 = 240.0;

/// Height above the ellipsoid at which the inverse projection has converged, metres.
const HEIGHT_ROUNDING_M: f64 = 1e-6;

/// How far north the meridian's direction is measured over, degrees (about 11 m).
const NORTH_STEP_DEG: f64 = 1e-4;

/// The tangent plane at an origin on WGS84.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeoFrame {
    origin: Point,
    lat0: f64,
    lon0: f64,
}

fn check_lon_lat(field: &str, p: &Point) -> Result<(), PlanError> {
    if !p.x.is_finite() || !(-180.0..=180.0).contains(&p.x) {
        return Err(PlanError::invalid(
            format!("{field}[0]"),
            "must be a longitude in [-180, 180] degrees",
        ));
    }
    if !p.y.is_finite() || !(-90.0..=90.0).contains(&p.y) {
        return Err(PlanError::invalid(
            format!("{field}[1]"),
            "must be a latitude in [-90, 90] degrees",
        ));
    }
    Ok(())
}

impl GeoFrame {
    /// The tangent plane at `origin`, `[lon, lat]` degrees (the request's `field`).
    ///
    /// # Errors
    /// `invalid_input` when `origin` is not a longitude and latitude, or lies within a degree
    /// of a pole (where east and north stop being directions).
    pub fn new(field: &str, origin: Point) -> Result<Self, PlanError> {
        check_lon_lat(field, &origin)?;
        if origin.y.abs() > 89.0 {
            return Err(PlanError::invalid(
                format!("{field}[1]"),
                "must be within 89 degrees of the equator",
            ));
        }
        Ok(GeoFrame {
            origin,
            lat0: origin.y.to_radians(),
            lon0: origin.x.to_radians(),
        })
    }

    /// `lon_lat` on the plane, metres, without range checks: for positions already checked.
    #[must_use]
    pub fn project(&self, lon_lat: Point) -> Point {
        let (e, n, _) = geodetic2enu(
            lon_lat.y.to_radians(),
            lon_lat.x.to_radians(),
            0.0,
            self.lat0,
            self.lon0,
            0.0,
            Ellipsoid::WGS84,
        );
        Point::new(e, n)
    }

    /// `lon_lat` (the request's `field`) on the plane, metres.
    ///
    /// # Errors
    /// `invalid_input` naming `field` when it is not a longitude and latitude or lies farther
    /// than [`MAX_ORIGIN_DISTANCE_M`] from the origin.
    pub fn to_local(&self, field: &str, lon_lat: Point) -> Result<Point, PlanError> {
        check_lon_lat(field, &lon_lat)?;
        let local = self.project(lon_lat);
        if local.coords.norm() > MAX_ORIGIN_DISTANCE_M {
            return Err(PlanError::invalid(
                field,
                format!(
                    "lies {:.0} km from the origin; the tangent plane is used to {:.0} km",
                    local.coords.norm() / 1000.0,
                    MAX_ORIGIN_DISTANCE_M / 1000.0
                ),
            ));
        }
        Ok(local)
    }

    /// The point on the ellipsoid whose projection is `local`, `[lon, lat]` degrees.
    #[must_use]
    pub fn to_geographic(&self, local: Point) -> Point {
        // Moving along the origin's up axis keeps east and north; slide until the point lies
        // on the ellipsoid (height 0). The height changes by about cos(arc) per metre of up,
        // so a few steps reach well below a millimetre.
        let mut up = 0.0;
        let mut at = (0.0, 0.0);
        for _ in 0..8 {
            let (lat, lon, height) = enu2geodetic(
                local.x,
                local.y,
                up,
                self.lat0,
                self.lon0,
                0.0,
                Ellipsoid::WGS84,
            );
            at = (lon, lat);
            if height.abs() < HEIGHT_ROUNDING_M {
                break;
            }
            up -= height;
        }
        Point::new(at.0.to_degrees(), at.1.to_degrees())
    }

    /// Bearing of true north on the plane at `local`, degrees clockwise from the plane's
    /// north (the meridian convergence).
    fn convergence_deg(&self, local: Point) -> f64 {
        let here = self.to_geographic(local);
        let north = self.project(Point::new(here.x, (here.y + NORTH_STEP_DEG).min(90.0)));
        let d = north - local;
        d.x.atan2(d.y).to_degrees()
    }

    /// A planner's answer on the plane in the request's frame: unchanged for a local request
    /// (`geo` is `None`), else with its positions (also those an error names) as `[lon, lat]`.
    ///
    /// # Errors
    /// The planner's error, reframed ([`GeoFrame::error_in_frame`]).
    pub fn answer<T: Positions>(
        geo: Option<&GeoFrame>,
        planned: Result<T, PlanError>,
    ) -> Result<T, PlanError> {
        let Some(geo) = geo else {
            return planned;
        };
        match planned {
            Ok(mut value) => {
                value.map_positions(&|p| geo.to_geographic(p));
                Ok(value)
            }
            Err(e) => Err(geo.error_in_frame(e)),
        }
    }

    /// A planner's error with the positions it names as `[lon, lat]`: a failed APF run's
    /// trajectory, a point out of bounds or of the operating area, where a refused route met
    /// a moving threat.
    #[must_use]
    pub fn error_in_frame(&self, mut e: PlanError) -> PlanError {
        let to_geographic = |p| self.to_geographic(p);
        match &mut e {
            PlanError::Apf { partial_route, .. } => partial_route.map_positions(&to_geographic),
            PlanError::OutOfBounds { x, y, .. } | PlanError::OutOfOperatingArea { x, y, .. } => {
                let at = self.to_geographic(Point::new(*x, *y));
                (*x, *y) = (at.x, at.y);
            }
            PlanError::NoRoute {
                reason:
                    NoRouteReason::Refused {
                        why: Unsafe::MeetsInTime { position, .. },
                        ..
                    }
                    | NoRouteReason::NothingSafeFromPose(Unsafe::MeetsInTime { position, .. }),
            } => *position = self.to_geographic(*position),
            _ => {}
        }
        e
    }

    /// A true heading at `local` as a heading on the plane, degrees.
    #[must_use]
    pub fn heading_to_local(&self, local: Point, true_heading_deg: f64) -> f64 {
        (true_heading_deg + self.convergence_deg(local)).rem_euclid(360.0)
    }

    /// The geographic rectangle `bounds` on the plane: its true shape (its meridians and
    /// parallels, curves on the plane, as a ring through its four corners with a vertex at
    /// least every [`BOX_EDGE_SPACING_M`]), and the east-north rectangle holding that ring.
    /// Containment is judged against the ring, so positions on the box's edges and corners
    /// stay inside it.
    ///
    /// # Errors
    /// `invalid_input` naming the corner that is not a longitude and latitude, too far from
    /// the origin, or not north-east of the other.
    pub fn local_box(&self, bounds: &Bounds) -> Result<(Bounds, Polygon), PlanError> {
        let (min, max) = (bounds.min, bounds.max);
        check_lon_lat("bounds.min", &min)?;
        check_lon_lat("bounds.max", &max)?;
        if max.x <= min.x || max.y <= min.y {
            return Err(PlanError::invalid(
                "bounds.max",
                "must be strictly north-east of bounds.min (a box across the antimeridian is not supported)",
            ));
        }
        let (south_east, north_west) = (Point::new(max.x, min.y), Point::new(min.x, max.y));
        let corners = [min, south_east, max, north_west];
        for (field, corner) in ["bounds.min", "bounds.max", "bounds.max", "bounds.min"]
            .into_iter()
            .zip(corners)
        {
            self.to_local(field, corner)?;
        }
        let mut ring = Vec::new();
        // The largest east-north rectangle inside: west, south, east and north limits.
        let mut inner = [f64::MIN, f64::MIN, f64::MAX, f64::MAX];
        for k in 0..4 {
            let (from, to) = (corners[k], corners[(k + 1) % 4]);
            let length = (self.project(to) - self.project(from)).norm();
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let pieces = (length / BOX_EDGE_SPACING_M)
                .ceil()
                .clamp(1.0, MAX_BOX_EDGE_PIECES) as u32;
            for i in 0..=pieces {
                let p = self.project(from + (to - from) * (f64::from(i) / f64::from(pieces)));
                // South edge, east edge, north edge, west edge, in ring order.
                match k {
                    0 => inner[1] = inner[1].max(p.y),
                    1 => inner[2] = inner[2].min(p.x),
                    2 => inner[3] = inner[3].min(p.y),
                    _ => inner[0] = inner[0].max(p.x),
                }
                if i < pieces {
                    ring.push(p);
                }
            }
        }
        let lo = ring.iter().fold(ring[0], |m, p| m.inf(p));
        let hi = ring.iter().fold(ring[0], |m, p| m.sup(p));
        let inside = (
            Point::new(inner[0], inner[1]),
            Point::new(inner[2], inner[3]),
        );
        Ok((
            Bounds { min: lo, max: hi },
            Polygon::known_simple(ring, Some(inside)),
        ))
    }

    /// `threats[i]` with their centres on the plane; `field` names the list in errors.
    ///
    /// # Errors
    /// `invalid_input` naming the first centre that cannot be placed.
    pub fn local_threats(&self, field: &str, threats: &[Threat]) -> Result<Vec<Threat>, PlanError> {
        threats
            .iter()
            .enumerate()
            .map(|(i, t)| self.local_threat(&format!("{field}[{i}]"), t))
            .collect()
    }

    /// `threat` (the request's `field`) with its centre on the plane.
    fn local_threat(&self, field: &str, threat: &Threat) -> Result<Threat, PlanError> {
        Ok(Threat {
            center: self.to_local(&format!("{field}.center"), threat.center)?,
            ..threat.clone()
        })
    }

    /// The vertices of a ring (the request's `field`) on the plane.
    ///
    /// # Errors
    /// `invalid_input` naming the first vertex that cannot be placed.
    pub fn local_ring(&self, field: &str, ring: &[Point]) -> Result<Vec<Point>, PlanError> {
        ring.iter()
            .enumerate()
            .map(|(k, p)| self.to_local(&format!("{field}[{k}]"), *p))
            .collect()
    }

    /// `detections[i]` on the plane: threats' centres, zones' polygons.
    ///
    /// # Errors
    /// `invalid_input` naming the first position that cannot be placed.
    pub fn local_detections(
        &self,
        field: &str,
        detections: &[Detection],
    ) -> Result<Vec<Detection>, PlanError> {
        detections
            .iter()
            .enumerate()
            .map(|(i, d)| match d {
                Detection::Threat(t) => self
                    .local_threat(&format!("{field}[{i}]"), t)
                    .map(Detection::Threat),
                Detection::Zone(z) => Ok(Detection::Zone(NoFlyZone {
                    polygon: self.local_ring(&format!("{field}[{i}].polygon"), &z.polygon)?,
                    ..z.clone()
                })),
            })
            .collect()
    }
}

/// Values that hold positions, mapped from one frame to another.
pub trait Positions {
    /// Replaces every position `p` with `f(p)`.
    fn map_positions(&mut self, f: &impl Fn(Point) -> Point);
}

impl Positions for Point {
    fn map_positions(&mut self, f: &impl Fn(Point) -> Point) {
        *self = f(*self);
    }
}

impl<T: Positions> Positions for Vec<T> {
    fn map_positions(&mut self, f: &impl Fn(Point) -> Point) {
        for item in self.iter_mut() {
            item.map_positions(f);
        }
    }
}

impl<T: Positions> Positions for Option<T> {
    fn map_positions(&mut self, f: &impl Fn(Point) -> Point) {
        if let Some(item) = self {
            item.map_positions(f);
        }
    }
}

impl Positions for Route {
    fn map_positions(&mut self, f: &impl Fn(Point) -> Point) {
        self.waypoints.map_positions(f);
        self.path.map_positions(f);
        self.certificate.map_positions(f);
    }
}

impl Positions for Certificate {
    fn map_positions(&mut self, f: &impl Fn(Point) -> Point) {
        for clearance in &mut self.clearances {
            clearance.position.map_positions(f);
        }
    }
}

impl Positions for PathElement {
    fn map_positions(&mut self, f: &impl Fn(Point) -> Point) {
        *self = self.mapped(f);
    }
}

impl Positions for Threat {
    fn map_positions(&mut self, f: &impl Fn(Point) -> Point) {
        self.center.map_positions(f);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geographiclib_rs::{DirectGeodesic, Geodesic, InverseGeodesic};
    use proptest::prelude::*;

    proptest! {
        /// Any point within range of any origin comes back within a centimetre.
        #[test]
        fn round_trips_stay_within_a_centimetre(
            lon0 in -180.0..180.0f64,
            lat0 in -80.0..80.0f64,
            azimuth in 0.0..360.0f64,
            distance in 0.0..MAX_ORIGIN_DISTANCE_M,
        ) {
            let frame = GeoFrame::new("origin", Point::new(lon0, lat0)).unwrap();
            let geodesic = Geodesic::wgs84();
            let (lat, lon, _) = geodesic.direct(lat0, lon0, azimuth, distance);
            let local = frame.to_local("p", Point::new(lon, lat)).unwrap();
            let back = frame.to_geographic(local);
            let error: f64 = geodesic.inverse(lat, lon, back.y, back.x);
            prop_assert!(error < 0.01, "{error} m");
        }
    }

    #[test]
    fn lengths_across_a_300_km_mission_match_the_geodesic_within_a_thousandth() {
        let frame = GeoFrame::new("origin", Point::new(8.5, 47.0)).unwrap();
        let geodesic = Geodesic::wgs84();
        // Legs of 10 km around a 300 km box centred on the origin.
        let corners = [
            (-150e3, -150e3),
            (150e3, -150e3),
            (150e3, 150e3),
            (-150e3, 150e3),
        ];
        for (k, a) in corners.iter().enumerate() {
            let b = corners[(k + 1) % 4];
            let (a, b) = (Point::new(a.0, a.1), Point::new(b.0, b.1));
            let mut planar = 0.0;
            let mut true_length = 0.0;
            for i in 0..30 {
                let p = a + (b - a) * (f64::from(i) / 30.0);
                let q = a + (b - a) * (f64::from(i + 1) / 30.0);
                planar += (q - p).norm();
                let (gp, gq) = (frame.to_geographic(p), frame.to_geographic(q));
                let s: f64 = geodesic.inverse(gp.y, gp.x, gq.y, gq.x);
                true_length += s;
            }
            let relative = (planar - true_length).abs() / true_length;
            assert!(relative < 1e-3, "edge {k}: {relative}");
        }
    }

    #[test]
    fn true_north_away_from_the_central_meridian_leans_towards_it() {
        let frame = GeoFrame::new("origin", Point::new(10.0, 45.0)).unwrap();
        let east = frame.to_local("p", Point::new(11.5, 45.0)).unwrap();
        // East of the origin true north points slightly west of the plane's north.
        let grid = frame.heading_to_local(east, 0.0);
        assert!(grid > 358.0 && grid < 359.5, "{grid}");
    }

    #[test]
    fn a_geographic_box_keeps_its_corners_and_follows_its_edges() {
        let frame = GeoFrame::new("origin", Point::new(10.0, 45.0)).unwrap();
        let geographic = Bounds {
            min: Point::new(9.0, 44.0),
            max: Point::new(11.0, 46.0),
        };
        let (outer, shape) = frame.local_box(&geographic).unwrap();
        let ring = shape.vertices().to_vec();
        let checked = crate::model::polygon::Polygon::new("bounds", &ring).unwrap();
        // Its shortcut (a box known inside) answers as the edges do, over the outer box.
        for i in 0..=40 {
            for j in 0..=40 {
                let p = outer.min
                    + (outer.max - outer.min)
                        .component_mul(&nalgebra::Vector2::new(f64::from(i), f64::from(j)))
                        / 40.0;
                assert_eq!(shape.contains(&p), checked.contains(&p), "{p}");
            }
        }
        let (min, max) = (geographic.min, geographic.max);
        let corners = [min, Point::new(max.x, min.y), max, Point::new(min.x, max.y)];
        for corner in corners {
            let local = frame.project(corner);
            assert!(ring.contains(&local), "{corner} is a vertex");
            assert!(shape.contains(&local) && outer.contains(&local));
        }
        // Every point of the box's true edges lies within 5 cm of the ring, and the ring's
        // vertices lie on those edges.
        for k in 0..4 {
            let (from, to) = (corners[k], corners[(k + 1) % 4]);
            for i in 0..=2000 {
                let p = frame.project(from + (to - from) * (f64::from(i) / 2000.0));
                assert!(shape.boundary_distance(&p) < 0.05, "{p}");
            }
        }
        for v in &ring {
            let g = frame.to_geographic(*v);
            let off_edge = [g.x - min.x, max.x - g.x, g.y - min.y, max.y - g.y]
                .into_iter()
                .map(f64::abs)
                .fold(f64::INFINITY, f64::min);
            assert!(off_edge < 1e-9, "{g} is on an edge");
        }
        let (width, height) = outer.size();
        assert!(width > 150e3 && height > 220e3, "{width} x {height}");
    }

    #[test]
    fn positions_out_of_range_name_their_field() {
        let frame = GeoFrame::new("origin", Point::new(10.0, 45.0)).unwrap();
        let far = frame.to_local("goal", Point::new(20.0, 45.0)).unwrap_err();
        assert!(
            matches!(&far, PlanError::InvalidInput { field, .. } if field == "goal"),
            "{far}"
        );
        let wrapped = frame
            .to_local("start", Point::new(200.0, 45.0))
            .unwrap_err();
        assert!(
            matches!(&wrapped, PlanError::InvalidInput { field, .. } if field == "start[0]"),
            "{wrapped}"
        );
    }
}
