//! The world a route is planned in, built from its input (`input`: bounds, threats, vehicle,
//! no-fly zones) once validated: a [`World`] holds each threat's lethal and exposure radii with
//! the radar range already added (its circles), the zones, and the indexes the planners' collision and cost
//! queries go through.

mod airborne;
mod clearance;
mod detection;
mod index;
mod input;
mod motion;
mod moving;
mod space_time;
mod threat_times;
mod validation;

use crate::error::PlanError;
use crate::model::geometry::{Point, circle_box, segment_disk_interval, segment_point_distance};
use crate::model::path::PathElement;
use crate::model::polygon::Polygon;
pub use airborne::{
    Airborne, AircraftPiece, Encounter, FiledPieces, Separation, View, apart, closest_approach,
};
pub use clearance::{Checked, Clearance, Margin, Violation};
pub use detection::{Detection, Sighting};
use index::ThreatIndex;
pub(crate) use input::optional_ring;
pub use input::{
    Bounds, MAX_LATTICE_CELLS, MIN_TURN_PER_STEP_DEG, NoFlyZone, Threat, Vehicle, check_threats,
};
use input::{SeenIds, check_threat};
pub use motion::{
    MAX_OBJECT_SPEED_MPS, MAX_WINDOW_S, MOVING_ARC_TOLERANCE_M, Motion, TimedLeg,
    for_each_timed_chord, for_each_timed_piece,
};
pub use moving::{Meeting, NearestMoving};
use nalgebra::Vector2;
pub use threat_times::MovingThreat;
use validation::finite_point;
pub(crate) use validation::{finite, non_negative, positive};

/// The threats whose exposure circle grown by a reach may hold a point (see
/// [`World::circle_reach`]).
#[derive(Debug, Clone)]
pub struct CircleReach {
    index: ThreatIndex,
}

impl CircleReach {
    /// Calls `visit` once with the index of every threat whose grown circle's box holds `p`
    /// (and perhaps a few more near it).
    pub fn for_each_at(&self, p: &Point, mut visit: impl FnMut(usize)) {
        // One bucket holds each threat once.
        self.index.for_each_in_box(p, p, |i| {
            visit(i);
            true
        });
    }
}

/// A no-fly zone that applies at the cruise altitude.
#[derive(Debug, Clone, PartialEq)]
pub struct Zone {
    /// The zone's id.
    pub id: String,
    /// Its polygon (where it is at t = 0 when it moves).
    pub polygon: Polygon,
    /// How it moves and when it exists.
    pub motion: Motion,
}

/// A threat's circles with the radar range added.
#[derive(Debug, Clone, PartialEq)]
pub struct ThreatCircles {
    /// Centre, metres.
    pub center: Point,
    /// `Ru + r_min_m`: never entered.
    pub lethal_radius: f64,
    /// `Ru + r_max_m`: inside it (and outside the lethal circle) is exposure.
    pub exposure_radius: f64,
    /// The lethal radius plus the vehicle's safety margin: what planned paths stay out of.
    pub keep_out_radius: f64,
}

/// Where a flown path comes nearest a threat's circle ([`World::nearest_circle`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearestCircle {
    /// The threat, by its place in [`World::circles`] (and `threats`).
    pub threat: usize,
    /// The path's signed clearance from the circle, metres (negative inside).
    pub clearance: f64,
    /// The path element where it is nearest, by its place in the path.
    pub element: usize,
    /// How far along that element, metres.
    pub along: f64,
}

/// A validated world: bounds, vehicle, indexed threat zones, and the polygons the flown path
/// stays inside (the areas) and out of (the no-fly zones).
#[derive(Debug, Clone)]
pub struct World {
    /// Map rectangle: every position the planners consider lies in it.
    pub bounds: Bounds,
    /// The true shape of the bounds when it is not their rectangle (a `wgs84` box on the
    /// tangent plane, inside `bounds`): paths stay inside it, edges included.
    pub shape: Option<Polygon>,
    /// The station's operating area: paths stay inside it, the safety margin from its edges.
    pub operating_area: Option<Polygon>,
    /// The no-fly zones that apply at the cruise altitude and stay as they are: paths stay
    /// out of them, the safety margin from their edges.
    pub no_fly: Vec<Zone>,
    /// The applicable no-fly zones that move or exist only for a window.
    pub moving_no_fly: Vec<Zone>,
    /// Vehicle limits.
    pub vehicle: Vehicle,
    /// The threats that stay as they are, as given.
    pub threats: Vec<Threat>,
    /// Zones, same order as `threats`.
    pub circles: Vec<ThreatCircles>,
    /// The threats that move or exist only for a window: checked at the times they are met.
    pub moving: Vec<MovingThreat>,
    /// Other aircraft, kept from by their separation.
    pub traffic: std::sync::Arc<Airborne>,
    index: ThreatIndex,
    /// `moving_no_fly` by place and time; emptied whenever that changes.
    zone_times: std::sync::OnceLock<space_time::SpaceTimeIndex>,
    /// `moving` by place and time, from about when it is first asked about.
    threat_times: std::sync::OnceLock<threat_times::ThreatTimes>,
}

impl World {
    /// Validates the inputs and builds the indexed world.
    ///
    /// # Errors
    /// [`PlanError::InvalidInput`] naming the first offending field.
    pub fn new(bounds: Bounds, vehicle: Vehicle, threats: Vec<Threat>) -> Result<Self, PlanError> {
        finite_point("bounds.min", &bounds.min)?;
        finite_point("bounds.max", &bounds.max)?;
        if bounds.max.x <= bounds.min.x || bounds.max.y <= bounds.min.y {
            return Err(PlanError::invalid(
                "bounds.max",
                "must be strictly north-east of bounds.min",
            ));
        }
        positive("vehicle.speed_mps", vehicle.speed_mps)?;
        positive("vehicle.min_turn_radius_m", vehicle.min_turn_radius_m)?;
        positive("vehicle.step_m", vehicle.step_m)?;
        let turn = positive("vehicle.max_turn_angle_deg", vehicle.max_turn_angle_deg)?;
        if turn > 90.0 {
            return Err(PlanError::invalid(
                "vehicle.max_turn_angle_deg",
                "must be at most 90",
            ));
        }
        non_negative("vehicle.radar_range_m", vehicle.radar_range_m)?;
        non_negative("vehicle.safety_margin_m", vehicle.safety_margin_m)?;
        if let Some(altitude) = vehicle.cruise_altitude_m {
            finite("vehicle.cruise_altitude_m", altitude)?;
        }
        let (width, height) = bounds.size();
        if vehicle.step_m > width.max(height) {
            return Err(PlanError::invalid(
                "vehicle.step_m",
                "must not exceed the larger side of the bounds",
            ));
        }
        check_threats("threats", &threats)?;
        let circles_of = |t: &Threat| {
            let lethal_radius = t.lethal_radius(vehicle.radar_range_m);
            ThreatCircles {
                center: t.center,
                lethal_radius,
                exposure_radius: t.exposure_radius(vehicle.radar_range_m),
                keep_out_radius: lethal_radius + vehicle.safety_margin_m,
            }
        };
        let (threats, moving): (Vec<Threat>, Vec<Threat>) =
            threats.into_iter().partition(|t| t.motion.is_static());
        let circles: Vec<ThreatCircles> = threats.iter().map(circles_of).collect();
        let moving = moving
            .into_iter()
            .map(|threat| MovingThreat {
                circles: circles_of(&threat),
                threat,
            })
            .collect();
        // A threat's box holds its exposure circle and its keep-out circle grown by the most a
        // clearance query adds to it (the lattice's arc allowance).
        let extra_reach = vehicle.step_arc_allowance();
        let boxes: Vec<(Point, Point)> = circles
            .iter()
            .map(|z| {
                let r = z.exposure_radius.max(z.keep_out_radius + extra_reach);
                circle_box(&z.center, r)
            })
            .collect();
        let index = ThreatIndex::new(bounds.min, bounds.max, &boxes);
        Ok(World {
            bounds,
            shape: None,
            operating_area: None,
            no_fly: Vec::new(),
            moving_no_fly: Vec::new(),
            vehicle,
            threats,
            circles,
            moving,
            traffic: std::sync::Arc::default(),
            index,
            zone_times: std::sync::OnceLock::new(),
            threat_times: std::sync::OnceLock::new(),
        })
    }

    /// The world with `shape` (the true shape of the bounds) and `operating_area`; each must
    /// lie in the bounds (the request's `field`s `bounds` and `operating_area`).
    ///
    /// # Errors
    /// `invalid_input` naming `operating_area` when it reaches out of the bounds.
    pub fn with_areas(
        mut self,
        shape: Option<Polygon>,
        operating_area: Option<Polygon>,
    ) -> Result<Self, PlanError> {
        if let Some(area) = &operating_area {
            let (lo, hi) = area.bounding_box();
            if !self.bounds.contains(&lo) || !self.bounds.contains(&hi) {
                return Err(PlanError::invalid(
                    "operating_area",
                    "must lie inside the bounds",
                ));
            }
        }
        self.shape = shape;
        self.operating_area = operating_area;
        Ok(self)
    }

    /// The world with the no-fly zones of `zones` (the request's `no_fly_zones`) that apply
    /// at the vehicle's cruise altitude.
    ///
    /// # Errors
    /// `invalid_input` naming the zone's field: a repeated id, a polygon that is not simple,
    /// a floor or ceiling that is not finite or a floor above the ceiling.
    pub fn with_no_fly_zones(mut self, zones: &[NoFlyZone]) -> Result<Self, PlanError> {
        let mut ids = SeenIds::new("no_fly_zones");
        for (i, zone) in zones.iter().enumerate() {
            ids.note(&zone.id, i)?;
            if let Some(applied) = self.applied_zone(&format!("no_fly_zones[{i}]"), zone)? {
                self.add_zone(applied);
            }
        }
        Ok(self)
    }

    /// The world with the other aircraft it is planned among (in its plane, on its clock).
    #[must_use]
    pub fn with_traffic(mut self, traffic: std::sync::Arc<Airborne>) -> Self {
        self.traffic = traffic;
        self
    }

    /// Adds an applicable zone to those that stay or those that change with time.
    fn add_zone(&mut self, zone: Zone) {
        if zone.motion.is_static() {
            self.no_fly.push(zone);
        } else {
            self.moving_no_fly.push(zone);
            self.zone_times = std::sync::OnceLock::new();
        }
    }

    /// The world without its no-fly zones, those that stay and those that move.
    pub(crate) fn clear_zones(&mut self) {
        self.no_fly.clear();
        self.moving_no_fly.clear();
        self.zone_times = std::sync::OnceLock::new();
    }

    /// Validates `zone` (errors naming `at.polygon`, `at.floor_m`, …) into the zone
    /// it is, or `None` when it does not apply at the cruise altitude.
    fn applied_zone(&self, at: &str, zone: &NoFlyZone) -> Result<Option<Zone>, PlanError> {
        let field = |name: &str| format!("{at}.{name}");
        let polygon = Polygon::new(&field("polygon"), &zone.polygon)?;
        zone.motion.check(at)?;
        let floor = zone
            .floor_m
            .map(|f| finite(&field("floor_m"), f))
            .transpose()?;
        let ceiling = zone
            .ceiling_m
            .map(|c| finite(&field("ceiling_m"), c))
            .transpose()?;
        if let (Some(f), Some(c)) = (floor, ceiling)
            && f > c
        {
            return Err(PlanError::invalid(
                field("floor_m"),
                "must not be above ceiling_m",
            ));
        }
        let applies = self.vehicle.cruise_altitude_m.is_none_or(|altitude| {
            floor.is_none_or(|f| f <= altitude) && ceiling.is_none_or(|c| altitude <= c)
        });
        Ok(applies.then(|| Zone {
            id: zone.id.clone(),
            polygon,
            motion: zone.motion,
        }))
    }

    /// The same bounds, areas and no-fly zones with another vehicle and threats.
    ///
    /// # Errors
    /// As [`World::new`], for the vehicle and the threats.
    pub fn rebuilt(&self, vehicle: Vehicle, threats: Vec<Threat>) -> Result<World, PlanError> {
        Ok(World {
            shape: self.shape.clone(),
            operating_area: self.operating_area.clone(),
            no_fly: self.no_fly.clone(),
            moving_no_fly: self.moving_no_fly.clone(),
            traffic: self.traffic.clone(),
            ..World::new(self.bounds, vehicle, threats)?
        })
    }

    /// Whether a threat, staying or moving, has an exposure band round its lethal circle:
    /// elsewhere a route's cost is its length.
    #[must_use]
    pub fn has_exposure(&self) -> bool {
        self.all_threats().any(|t| t.r_max_m > t.r_min_m)
    }

    /// The same world with every exposure circle made lethal, for routes that must stay out
    /// of the bands; `None` if that cannot be built.
    #[must_use]
    pub fn with_exposure_as_lethal(&self) -> Option<World> {
        let threats = self
            .all_threats()
            .map(|t| Threat {
                r_min_m: t.r_max_m,
                ..t.clone()
            })
            .collect();
        self.rebuilt(self.vehicle, threats).ok()
    }

    /// The polygon corners a guide goes round, each with the margin it keeps (0 from the
    /// bounds): with `path`, those a flown path must go round where it leaves the true shape
    /// of the bounds or the operating area (their reflex corners there) or enters a no-fly
    /// zone (all the zone's convex corners); without, every such corner.
    #[must_use]
    pub fn area_corners(&self, path: Option<&[PathElement]>) -> Vec<(Point, f64)> {
        let margin = self.vehicle.safety_margin_m;
        let mut corners: Vec<(Point, f64)> = Vec::new();
        for (area, keep) in [(&self.shape, 0.0), (&self.operating_area, margin)] {
            if let Some(polygon) = area {
                let found = match path {
                    Some(path) => polygon.corners_in_the_way(path, keep),
                    None => polygon.reflex_vertices(),
                };
                corners.extend(found.into_iter().map(|p| (p, keep)));
            }
        }
        for zone in &self.no_fly {
            if path.is_none_or(|path| !zone.polygon.clear_of_path(path, margin)) {
                let found = zone.polygon.convex_vertices();
                corners.extend(found.into_iter().map(|p| (p, margin)));
            }
        }
        corners
    }

    /// The polygon corners an exact shortest path may bend round, margins aside: the
    /// operating area's reflex vertices and the no-fly zones' convex ones. The true shape of
    /// the bounds is left out, as the exact length leaves out rectangular bounds.
    #[must_use]
    pub fn polygon_corners(&self) -> Vec<Point> {
        let mut corners = self
            .operating_area
            .as_ref()
            .map(Polygon::reflex_vertices)
            .unwrap_or_default();
        for zone in &self.no_fly {
            corners.extend(zone.polygon.convex_vertices());
        }
        corners
    }

    /// Whether the planned leg `a`–`b`, from where the route already is, stays in the
    /// bounds' shape and the operating area and out of the no-fly zones
    /// ([`Clearance::PLANNED_LEG`]).
    fn keeps_to_areas(&self, a: &Point, b: &Point) -> bool {
        let leg = PathElement::Line { start: *a, end: *b };
        self.first_violation(Checked::Element(&leg), Clearance::PLANNED_LEG)
            .is_none()
    }

    /// Checks that `p` (the request's `field`, `start` or `goal`) is in bounds, in the
    /// operating area and outside every no-fly zone and lethal circle (by the margin).
    ///
    /// # Errors
    /// `OutOfBounds`, `OutOfOperatingArea`, `StartInZone`, `GoalInZone`, `StartInThreat` or
    /// `GoalInThreat`.
    pub fn check_endpoint(&self, field: &'static str, p: &Point) -> Result<(), PlanError> {
        finite_point(field, p)?;
        if !self.bounds.contains(p) || self.shape.as_ref().is_some_and(|s| !s.contains(p)) {
            return Err(PlanError::OutOfBounds {
                field,
                x: p.x,
                y: p.y,
            });
        }
        let margin = self.vehicle.safety_margin_m;
        if let Some(area) = &self.operating_area
            && !area.holds_point(p, margin)
        {
            return Err(PlanError::OutOfOperatingArea {
                field,
                x: p.x,
                y: p.y,
            });
        }
        // The start is judged as things are at departure, the goal at arrival (by the gate).
        let moving_zone = (field == "start")
            .then(|| self.moving_zone_at(p, 0.0))
            .flatten();
        let moving_threat = (field == "start")
            .then(|| self.moving_threat_at(p, 0.0))
            .flatten();
        let zone = match self.first_violation(Checked::Point(p), Clearance::NO_FLY) {
            Some(Violation::NoFly(k)) => Some(self.no_fly[k].id.as_str()),
            _ => None,
        };
        if let Some(zone_id) = zone.or(moving_zone) {
            let zone_id = zone_id.to_owned();
            return Err(if field == "start" {
                PlanError::StartInZone { zone_id }
            } else {
                PlanError::GoalInZone { zone_id }
            });
        }
        if let Some(threat_id) = self
            .lethal_circle_at(p)
            .map(|i| self.threats[i].id.as_str())
            .or(moving_threat)
        {
            let threat_id = threat_id.to_owned();
            return Err(if field == "start" {
                PlanError::StartInThreat { threat_id }
            } else {
                PlanError::GoalInThreat { threat_id }
            });
        }
        Ok(())
    }

    /// Index of a threat whose lethal circle, grown by the safety margin, contains `p`.
    #[must_use]
    pub fn lethal_circle_at(&self, p: &Point) -> Option<usize> {
        let mut hit = None;
        self.index.for_each_near(p, p, |i| {
            let z = &self.circles[i];
            if (p - z.center).norm() < z.keep_out_radius {
                hit = Some(i);
                false
            } else {
                true
            }
        });
        hit
    }

    /// The threats bucketed by their exposure circles grown by `reach`, for point queries
    /// (a potential field's influence).
    #[must_use]
    pub fn circle_reach(&self, reach: f64) -> CircleReach {
        let boxes: Vec<(Point, Point)> = self
            .circles
            .iter()
            .map(|z| {
                let r = z.exposure_radius + reach;
                circle_box(&z.center, r)
            })
            .collect();
        CircleReach {
            index: ThreatIndex::new(self.bounds.min, self.bounds.max, &boxes),
        }
    }

    /// Whether segment `a`–`b` keeps the safety margin and `extra` metres more from every
    /// lethal circle (`extra` at most [`Vehicle::step_arc_allowance`]) and, from a point
    /// inside the true shape of the bounds and the operating area, stays inside them.
    #[must_use]
    pub fn segment_is_clear(&self, a: &Point, b: &Point, extra: f64) -> bool {
        self.index.for_each_near(a, b, |i| {
            let z = &self.circles[i];
            segment_point_distance(a, b, &z.center) >= z.keep_out_radius + extra
        }) && self.keeps_to_areas(a, b)
    }

    /// Calls `visit` with each threat whose keep-out circle segment `a`–`b` enters (a threat
    /// may come more than once).
    pub fn for_each_circle_entered(&self, a: &Point, b: &Point, mut visit: impl FnMut(usize)) {
        self.index.for_each_near(a, b, |i| {
            let z = &self.circles[i];
            if segment_point_distance(a, b, &z.center) < z.keep_out_radius {
                visit(i);
            }
            true
        });
    }

    /// Calls `visit` with each threat whose keep-out circle a flown path element enters (a
    /// threat may come more than once).
    pub fn for_each_circle_entered_by(&self, element: &PathElement, mut visit: impl FnMut(usize)) {
        let (min, max) = element.bounding_box();
        self.index.for_each_in_box(&min, &max, |i| {
            let z = &self.circles[i];
            if element.distance_to(&z.center) < z.keep_out_radius {
                visit(i);
            }
            true
        });
    }

    /// Whether a flown path element keeps the safety margin from every lethal circle and,
    /// starting inside the true shape of the bounds and the operating area, stays inside them.
    #[must_use]
    pub fn element_is_clear(&self, element: &PathElement) -> bool {
        let clearance = Clearance {
            lethal: true,
            ..Clearance::PLANNED_LEG
        };
        self.first_violation(Checked::Element(element), clearance)
            .is_none()
    }

    /// The lethal circle nearest to a flown path, and the path's signed clearance from it in
    /// metres (negative inside); `None` without threats or path.
    #[must_use]
    pub fn nearest_lethal(&self, path: &[PathElement]) -> Option<(usize, f64)> {
        self.nearest_circle(path, |c| c.lethal_radius)
            .map(|n| (n.threat, n.clearance))
    }

    /// Where a flown path comes nearest the threat circle of the radius `radius` picks (the
    /// lethal or the exposure circle), with its signed clearance in metres (negative inside);
    /// `None` without threats or path.
    #[must_use]
    pub fn nearest_circle(
        &self,
        path: &[PathElement],
        radius: impl Fn(&ThreatCircles) -> f64,
    ) -> Option<NearestCircle> {
        let widest = self.circles.iter().map(&radius).fold(0.0, f64::max);
        let span = (self.bounds.max - self.bounds.min).norm();
        let mut nearest: Option<NearestCircle> = None;
        for (k, element) in path.iter().enumerate() {
            let (min, max) = element.bounding_box();
            // A circle nearer than the nearest so far has its centre within that clearance
            // plus the widest radius of the element's box: only the index's buckets there are
            // read, unless that box spans most of the map.
            let reach = nearest
                .as_ref()
                .map_or(f64::INFINITY, |n| (n.clearance + widest).max(0.0));
            let mut consider = |i: usize| {
                let z = &self.circles[i];
                let r = radius(z);
                // The distance to the element's box bounds the distance to the element from
                // below: most circles are ruled out without the exact (arc) distance.
                let outside = Vector2::new(
                    (min.x - z.center.x).max(z.center.x - max.x).max(0.0),
                    (min.y - z.center.y).max(z.center.y - max.y).max(0.0),
                );
                if nearest
                    .as_ref()
                    .is_some_and(|n| outside.norm() - r >= n.clearance)
                {
                    return true;
                }
                let clearance = element.distance_to(&z.center) - r;
                if nearest.as_ref().is_none_or(|n| clearance < n.clearance) {
                    nearest = Some(NearestCircle {
                        threat: i,
                        clearance,
                        element: k,
                        along: element.closest_along(&z.center),
                    });
                }
                true
            };
            if reach < span / 4.0 {
                let grow = Vector2::new(reach, reach);
                self.index
                    .for_each_in_box(&(min - grow), &(max + grow), consider);
            } else {
                (0..self.circles.len()).for_each(|i| {
                    consider(i);
                });
            }
        }
        nearest
    }

    /// Length of segment `a`–`b` inside the union of the exposure circles, metres.
    #[must_use]
    #[expect(
        clippy::missing_panics_doc,
        reason = "an infinitely negative margin never fails the lethal check"
    )]
    pub fn exposure_length(&self, a: &Point, b: &Point) -> f64 {
        self.lethal_free_exposure(a, b, f64::NEG_INFINITY)
            .expect("no lethal check at an infinitely negative margin")
    }

    /// The cost of a planning leg: its length plus `exposure_weight` per metre of exposure,
    /// or `None` when it comes closer than the safety margin and `extra` to a lethal circle
    /// or, from a point inside them, leaves the true shape of the bounds or the operating area.
    #[must_use]
    pub fn leg_cost(&self, a: &Point, b: &Point, extra: f64, exposure_weight: f64) -> Option<f64> {
        if !self.keeps_to_areas(a, b) {
            return None;
        }
        self.lethal_free_exposure(a, b, extra)
            .map(|exposure| (b - a).norm() + exposure_weight * exposure)
    }

    /// [`World::leg_cost`] for the leg `a`–`b` flown from time `ta`, against the moving
    /// threats and zones too as they are while it is flown (its times known to `lead`
    /// seconds); their exposure is added circle by circle.
    #[must_use]
    pub fn timed_leg_cost(
        &self,
        a: &Point,
        b: &Point,
        ta: f64,
        extra: f64,
        exposure_weight: f64,
        lead: f64,
    ) -> Option<f64> {
        let cost = self.leg_cost(a, b, extra, exposure_weight)?;
        if !self.has_time() {
            return Some(cost);
        }
        let leg = TimedLeg::flown(*a, *b, ta, self.vehicle.speed_mps);
        if self.moving_blocks(&leg, extra, lead) {
            return None;
        }
        Some(cost + exposure_weight * self.moving_exposure(&leg))
    }

    /// The moving threat whose lethal circle, grown by the safety margin, holds `p` at time
    /// `t`, by id.
    #[must_use]
    pub fn moving_threat_at(&self, p: &Point, t: f64) -> Option<&str> {
        self.moving
            .iter()
            .find(|m| {
                m.threat.motion.active_at(t)
                    && (p - m.center_at(t)).norm() < m.circles.keep_out_radius
            })
            .map(|m| m.threat.id.as_str())
    }

    /// The moving no-fly zone `p` is in, or nearer than the safety margin to, at time `t`.
    #[must_use]
    pub fn moving_zone_at(&self, p: &Point, t: f64) -> Option<&str> {
        let margin = self.vehicle.safety_margin_m;
        self.moving_no_fly
            .iter()
            .find(|z| {
                z.motion.active_at(t)
                    && !z
                        .polygon
                        .clear_of_point(&(p - z.motion.offset_at(t)), margin)
            })
            .map(|z| z.id.as_str())
    }

    /// One pass over the nearby threats for a planning leg: `None` when the segment comes
    /// closer than the safety margin and `extra` to a lethal circle, else its exposure length
    /// in metres.
    #[must_use]
    pub fn lethal_free_exposure(&self, a: &Point, b: &Point, extra: f64) -> Option<f64> {
        // The first interval stays on the stack; most legs touch at most one band.
        let mut first: Option<(f64, f64)> = None;
        let mut more: Vec<(f64, f64)> = Vec::new();
        let clear = self.index.for_each_near(a, b, |i| {
            let z = &self.circles[i];
            if segment_point_distance(a, b, &z.center) < z.keep_out_radius + extra {
                return false;
            }
            if let Some(iv) = segment_disk_interval(a, b, &z.center, z.exposure_radius) {
                match first {
                    None => first = Some(iv),
                    Some(f) if f == iv => {}
                    Some(_) => more.push(iv),
                }
            }
            true
        });
        if !clear {
            return None;
        }
        let covered = match first {
            None => 0.0,
            Some((s, e)) if more.is_empty() => e - s,
            Some(f) => {
                more.push(f);
                union_length(&mut more)
            }
        };
        Some(covered * (b - a).norm())
    }
}

/// Measure of the union of parameter intervals (sorted in place).
fn union_length(intervals: &mut [(f64, f64)]) -> f64 {
    intervals.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut total = 0.0;
    let mut current: Option<(f64, f64)> = None;
    for &(s, e) in intervals.iter() {
        current = match current {
            Some((cs, ce)) if s <= ce => Some((cs, ce.max(e))),
            Some((cs, ce)) => {
                total += ce - cs;
                Some((s, e))
            }
            None => Some((s, e)),
        };
    }
    if let Some((cs, ce)) = current {
        total += ce - cs;
    }
    total
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) fn paper_vehicle() -> Vehicle {
        Vehicle {
            speed_mps: 50.0,
            min_turn_radius_m: 2000.0,
            max_turn_angle_deg: 30.0,
            step_m: 1000.0,
            radar_range_m: 2000.0,
            safety_margin_m: 0.0,
            cruise_altitude_m: None,
        }
    }

    /// A threat of the paper's size: lethal radius 4 km, detection radius 7 km.
    pub(crate) fn threat(id: &str, x: f64, y: f64) -> Threat {
        Threat {
            id: id.into(),
            center: Point::new(x, y),
            r_min_m: 4000.0,
            r_max_m: 7000.0,
            motion: Motion::default(),
        }
    }

    /// A 100 km square.
    pub(crate) fn bounds() -> Bounds {
        Bounds {
            min: Point::new(0.0, 0.0),
            max: Point::new(100_000.0, 100_000.0),
        }
    }

    #[test]
    fn radar_range_is_added_to_both_radii() {
        let w = World::new(bounds(), paper_vehicle(), vec![threat("a", 50e3, 50e3)]).unwrap();
        assert!((w.circles[0].lethal_radius - 6000.0).abs() < 1e-9);
        assert!((w.circles[0].exposure_radius - 9000.0).abs() < 1e-9);
    }

    #[test]
    fn validation_names_the_field() {
        let mut t = threat("a", 50e3, 50e3);
        t.r_min_m = 8000.0;
        let err = World::new(bounds(), paper_vehicle(), vec![threat("ok", 1.0, 1.0), t]);
        assert_eq!(
            err.unwrap_err(),
            PlanError::invalid("threats[1].r_min_m", "must not exceed r_max_m")
        );
        let mut v = paper_vehicle();
        v.step_m = f64::NAN;
        let err = World::new(bounds(), v, vec![]).unwrap_err();
        assert!(
            matches!(err, PlanError::InvalidInput { ref field, .. } if field == "vehicle.step_m")
        );
    }

    #[test]
    fn endpoints_are_checked_against_bounds_and_lethal_circles() {
        let w = World::new(bounds(), paper_vehicle(), vec![threat("a", 50e3, 50e3)]).unwrap();
        assert_eq!(
            w.check_endpoint("start", &Point::new(-1.0, 5.0))
                .unwrap_err()
                .code(),
            "out_of_bounds"
        );
        assert_eq!(
            w.check_endpoint("goal", &Point::new(52e3, 50e3))
                .unwrap_err()
                .code(),
            "goal_in_threat"
        );
        assert_eq!(
            w.check_endpoint("start", &Point::new(55e3, 50e3))
                .unwrap_err()
                .code(),
            "start_in_threat"
        );
        assert!(w.check_endpoint("start", &Point::new(57e3, 50e3)).is_ok());
    }

    #[test]
    fn exposure_counts_overlapping_bands_once() {
        let w = World::new(
            bounds(),
            paper_vehicle(),
            vec![threat("a", 50e3, 50e3), threat("b", 52e3, 50e3)],
        )
        .unwrap();
        // Along y = 50e3 + 8000 both exposure disks (radius 9000) overlap; the union spans
        // from 50e3 - sqrt(9000²-8000²) to 52e3 + sqrt(9000²-8000²).
        let half = (9000.0f64.powi(2) - 8000.0f64.powi(2)).sqrt();
        let a = Point::new(0.0, 58e3);
        let b = Point::new(100e3, 58e3);
        assert!((w.exposure_length(&a, &b) - (2000.0 + 2.0 * half)).abs() < 1e-6);
        assert!(w.segment_is_clear(&a, &b, 0.0));
        assert!(!w.segment_is_clear(&Point::new(0.0, 50e3), &Point::new(100e3, 50e3), 0.0));
    }

    proptest::proptest! {
        /// The index-pruned nearest circle is the one a scan of every circle and element
        /// finds, threats outside the bounds included.
        #[test]
        fn nearest_lethal_is_the_exhaustive_minimum(
            centres in proptest::collection::vec((-20e3..120e3f64, -20e3..120e3f64, 500.0..9000.0f64), 1..60),
            corners in proptest::collection::vec((5e3..95e3f64, 5e3..95e3f64), 2..8),
        ) {
            let threats = centres
                .iter()
                .enumerate()
                .map(|(i, &(x, y, r))| Threat { id: format!("t{i}"), center: Point::new(x, y), r_min_m: r, r_max_m: r * 1.5, motion: Motion::default() })
                .collect();
            let w = World::new(bounds(), paper_vehicle(), threats).unwrap();
            let mut waypoints: Vec<Point> = corners.iter().map(|&(x, y)| Point::new(x, y)).collect();
            waypoints.dedup_by(|a, b| (*a - *b).norm() < 1.0);
            let Ok(path) = crate::model::path::flown_path(&waypoints, None, 300.0) else {
                return Ok(());
            };
            let exhaustive = path
                .iter()
                .flat_map(|e| w.circles.iter().map(move |z| e.distance_to(&z.center) - z.lethal_radius))
                .fold(f64::INFINITY, f64::min);
            let (_, found) = w.nearest_lethal(&path).unwrap();
            proptest::prop_assert!((found - exhaustive).abs() < 1e-9, "{found} vs {exhaustive}");
        }
    }

    #[test]
    fn bounds_hold_an_arc_only_when_its_bulge_is_inside() {
        let arc = crate::model::path::tests::quarter_arc();
        let square = Bounds {
            min: Point::new(0.0, 0.0),
            max: Point::new(100.0, 100.0),
        };
        assert!(square.holds(&arc));
        let narrow = Bounds {
            min: Point::new(0.0, 0.0),
            max: Point::new(80.0, 100.0),
        };
        assert!(!narrow.holds(&arc));
    }

    #[test]
    fn a_threat_list_refuses_a_repeated_id_and_names_it() {
        let threats = vec![
            threat("a", 10_000.0, 10_000.0),
            threat("b", 50_000.0, 10_000.0),
            threat("a", 90_000.0, 10_000.0),
        ];
        match check_threats("detected_threats", &threats) {
            Err(PlanError::InvalidInput { field, reason }) => {
                assert_eq!(field, "detected_threats[2].id");
                assert!(reason.contains("detected_threats[0]"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
        assert!(check_threats("threats", &threats[..2]).is_ok());
    }
}
