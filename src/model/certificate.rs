//! The safety certificate of a route as flown: for each class of object in its world — lethal
//! circles, exposure bands, no-fly zones, the operating area, the bounds — the least
//! clearance of the flown lines and arcs, where and when it occurs and against which object,
//! and the tightest turn flown. Measured on the path itself, not on how it was planned.

use crate::model::geometry::{LENGTH_ROUNDING_M, Point};
use crate::model::path::PathElement;
use crate::model::polygon::{KeptTo, Polygon};
use crate::model::world::{Encounter, ThreatCircles, World, for_each_timed_piece};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// What a route's flown path keeps from everything in its world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Certificate {
    /// Whether the path, as flown, enters no lethal circle and no no-fly zone, stays inside
    /// the operating area and the bounds (a clearance of at least −1 mm counts as touching)
    /// and turns no tighter than the vehicle's minimum turn radius. The safety margin is
    /// not part of it: the clearances show how much of it is kept.
    pub safe: bool,
    /// One entry per class present in the world (`lethal` and `exposure` with threats,
    /// `no_fly_zone` with zones at the cruise altitude, `operating_area` with one, `bounds`
    /// always, `aircraft` with other aircraft a deconflicted plan kept from within 10 km of
    /// their separation), moving objects counted as they are when the path passes.
    pub clearances: Vec<ClassClearance>,
    /// Smallest radius of the path's arcs, metres; `null` when it flies no arc.
    pub min_turn_radius_m: Option<f64>,
}

/// A class of object a path keeps clear of (or inside of).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum ClearanceClass {
    /// Threats' lethal circles (`Ru + r_min_m`): the distance outside the circle.
    Lethal,
    /// Threats' exposure circles (`Ru + r_max_m`): the distance outside the circle.
    Exposure,
    /// No-fly zones: the distance outside the polygon.
    NoFlyZone,
    /// The operating area (or a geofence's inclusion): the distance inside its edge.
    OperatingArea,
    /// The bounds (a `wgs84` box's true shape): the distance inside their edge.
    Bounds,
    /// Other aircraft a deconflicted plan keeps from: the least distance less the
    /// separation, both where they are then (within their time buffer).
    Aircraft,
}

/// How far beyond their separation other aircraft are looked for, metres: one farther off
/// leaves the `aircraft` class out (measuring every aircraft of a large airspace against
/// every leg would cost more than the plan).
pub const AIRCRAFT_REACH_M: f64 = 10_000.0;

/// How far beyond their separation other aircraft are looked for first, metres.
const AIRCRAFT_NEAR_M: f64 = 500.0;

/// The least clearance of a path from one class of object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct ClassClearance {
    /// The class.
    pub class: ClearanceClass,
    /// The least clearance as flown, metres; negative is the depth inside what is to be kept
    /// out of (or outside what is to be kept in).
    pub min_clearance_m: f64,
    /// Where on the path it occurs: `[x, y]` metres, or `[lon, lat]` with `wgs84`.
    #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
    pub position: Point,
    /// When the aircraft is there, seconds (as the route's `eta_s`).
    pub time_s: f64,
    /// The threat's or zone's id; `null` for the operating area and the bounds.
    pub object_id: Option<String>,
}

/// The certificate of `path`, flown from `t0_s` at the world's speed (`times` gives each
/// element's start and end, when known), in `world`; `None` when `deadline` passed first (a
/// long path through many large zones is sampled for its depths in each).
#[must_use]
pub fn certify(
    world: &World,
    path: &[PathElement],
    times: &[[f64; 2]],
    t0_s: f64,
    deadline: Option<Instant>,
) -> Option<Certificate> {
    let mut ledger = Ledger::default();
    if !path.is_empty() {
        let flown = Flown::new(world, path, times, t0_s);
        flown.circles(&mut ledger);
        flown.zones(&mut ledger, deadline)?;
        flown.areas(&mut ledger);
        flown.aircraft(&mut ledger);
    }
    let min_turn_radius_m = path
        .iter()
        .filter_map(|e| match e {
            PathElement::Arc { radius_m, .. } => Some(*radius_m),
            PathElement::Line { .. } => None,
        })
        .reduce(f64::min);
    let kept = |c: &ClassClearance| {
        c.class == ClearanceClass::Exposure || c.min_clearance_m >= -LENGTH_ROUNDING_M
    };
    let turns =
        min_turn_radius_m.is_none_or(|r| r >= world.vehicle.min_turn_radius_m - LENGTH_ROUNDING_M);
    Some(Certificate {
        safe: turns && ledger.0.iter().all(kept),
        clearances: ledger.0,
        min_turn_radius_m,
    })
}

/// The least clearance found so far of each class.
#[derive(Default)]
struct Ledger(Vec<ClassClearance>);

impl Ledger {
    /// Keeps `found` when it is the first or the least of its class.
    fn offer(&mut self, found: Option<ClassClearance>) {
        let Some(found) = found else {
            return;
        };
        match self.0.iter_mut().find(|c| c.class == found.class) {
            Some(kept) if kept.min_clearance_m <= found.min_clearance_m => {}
            Some(kept) => *kept = found,
            None => self.0.push(found),
        }
    }
}

/// Which of a threat's circles a clearance is measured from.
type Radius = fn(&ThreatCircles) -> f64;

/// A path as flown in a world: where and when each point of it is.
struct Flown<'a> {
    world: &'a World,
    path: &'a [PathElement],
    /// When each element is begun, seconds.
    starts: Vec<f64>,
    t0_s: f64,
}

impl<'a> Flown<'a> {
    fn new(world: &'a World, path: &'a [PathElement], times: &[[f64; 2]], t0_s: f64) -> Self {
        let speed = world.vehicle.speed_mps;
        let starts = if times.len() == path.len() {
            times.iter().map(|t| t[0]).collect()
        } else {
            path.iter()
                .scan(t0_s, |t, e| {
                    let start = *t;
                    *t += e.length() / speed;
                    Some(start)
                })
                .collect()
        };
        Self {
            world,
            path,
            starts,
            t0_s,
        }
    }

    /// The entry of `class` for clearance `min_clearance_m` at `along` metres into element
    /// `element`, against `object_id`.
    fn entry(
        &self,
        class: ClearanceClass,
        min_clearance_m: f64,
        (element, along): (usize, f64),
        object_id: Option<String>,
    ) -> ClassClearance {
        ClassClearance {
            class,
            min_clearance_m,
            position: self.path[element].pose_at(along).0,
            time_s: self.starts[element] + along / self.world.vehicle.speed_mps,
            object_id,
        }
    }

    /// What element `k` alone enters (or leaves) that it must not.
    fn element_breaches(&self, k: usize) -> Vec<Breach> {
        let (world, element) = (self.world, &self.path[k]);
        let one = std::slice::from_ref(element);
        let t = self.starts[k];
        let mut found = Vec::new();
        let mut breach =
            |class, clearance: f64, at: Result<f64, (Point, f64)>, id: Option<String>| {
                if clearance < -LENGTH_ROUNDING_M {
                    let (position, time_s) = match at {
                        Ok(along) => (
                            element.pose_at(along).0,
                            t + along / world.vehicle.speed_mps,
                        ),
                        Err(place) => place,
                    };
                    found.push(Breach {
                        element: k,
                        class,
                        object_id: id,
                        depth_m: -clearance,
                        position,
                        time_s,
                    });
                }
            };
        world.for_each_circle_entered_by(element, |i| {
            let circles = &world.circles[i];
            let clearance = element.distance_to(&circles.center) - circles.lethal_radius;
            let along = element.closest_along(&circles.center);
            breach(
                ClearanceClass::Lethal,
                clearance,
                Ok(along),
                Some(world.threats[i].id.clone()),
            );
        });
        if let Some(n) = world.nearest_moving(one, t, |c| c.lethal_radius) {
            breach(
                ClearanceClass::Lethal,
                n.clearance,
                Err((n.position, n.time_s)),
                Some(n.id.to_owned()),
            );
        }
        let (lo, hi) = element.bounding_box();
        for zone in &world.no_fly {
            let (zlo, zhi) = zone.polygon.bounding_box();
            if lo.x > zhi.x || zlo.x > hi.x || lo.y > zhi.y || zlo.y > hi.y {
                continue;
            }
            if let Some((c, _, along)) = zone.polygon.nearest_on_path(one, KeptTo::Outside) {
                breach(
                    ClearanceClass::NoFlyZone,
                    c,
                    Ok(along),
                    Some(zone.id.clone()),
                );
            }
        }
        for zone in &world.moving_no_fly {
            if let Some((c, position, time_s)) = world.nearest_moving_zone(zone, one, t) {
                breach(
                    ClearanceClass::NoFlyZone,
                    c,
                    Err((position, time_s)),
                    Some(zone.id.clone()),
                );
            }
        }
        self.with_areas(|class, area| {
            if let Some((c, _, along)) = area.nearest_inside(one) {
                breach(class, c, Ok(along), None);
            }
        });
        found
    }

    /// Lethal and exposure circles, those that move as they are when passed.
    fn circles(&self, ledger: &mut Ledger) {
        let world = self.world;
        let radii: [(ClearanceClass, Radius); 2] = [
            (ClearanceClass::Lethal, |c| c.lethal_radius),
            (ClearanceClass::Exposure, |c| c.exposure_radius),
        ];
        for (class, radius) in radii {
            ledger.offer(world.nearest_circle(self.path, radius).map(|n| {
                let id = world.threats[n.threat].id.clone();
                self.entry(class, n.clearance, (n.element, n.along), Some(id))
            }));
            ledger.offer(world.nearest_moving(self.path, self.t0_s, radius).map(|n| {
                ClassClearance {
                    class,
                    min_clearance_m: n.clearance,
                    position: n.position,
                    time_s: n.time_s,
                    object_id: Some(n.id.to_owned()),
                }
            }));
        }
    }

    /// The no-fly zones that apply at the cruise altitude, those that move or have windows
    /// as they are when passed.
    fn zones(&self, ledger: &mut Ledger, deadline: Option<Instant>) -> Option<()> {
        let class = ClearanceClass::NoFlyZone;
        for zone in &self.world.no_fly {
            if past(deadline) {
                return None;
            }
            let nearest = zone.polygon.nearest_on_path(self.path, KeptTo::Outside);
            ledger.offer(nearest.map(|(c, element, along)| {
                self.entry(class, c, (element, along), Some(zone.id.clone()))
            }));
        }
        for zone in &self.world.moving_no_fly {
            let nearest = self.world.nearest_moving_zone(zone, self.path, self.t0_s);
            ledger.offer(nearest.map(|(c, position, time_s)| ClassClearance {
                class,
                min_clearance_m: c,
                position,
                time_s,
                object_id: Some(zone.id.clone()),
            }));
        }
        Some(())
    }

    /// The other aircraft the route was planned to keep from (a deconflicted plan's), within
    /// [`AIRCRAFT_REACH_M`] of their separation, as they are when passed.
    fn aircraft(&self, ledger: &mut Ledger) {
        let traffic = &self.world.traffic;
        if traffic.is_empty() {
            return;
        }
        // Deconflicted routes pass most aircraft near their separation: a narrow look finds
        // the nearest at a fraction of the wide one's cost, which is left for a route that
        // passes none that near. Once one is found, only nearer ones are looked for.
        let mut nearest: Option<(usize, Encounter, f64)> = None;
        for reach in [AIRCRAFT_NEAR_M, AIRCRAFT_REACH_M] {
            for_each_timed_piece(self.path, self.t0_s, self.world.vehicle.speed_mps, |leg| {
                let keep = nearest.as_ref().map_or(reach, |n| n.2.clamp(0.0, reach));
                if let Some(found) = traffic.nearest(leg, keep)
                    && nearest.as_ref().is_none_or(|n| found.2 < n.2)
                {
                    nearest = Some(found);
                }
                true
            });
            if nearest.is_some() {
                break;
            }
        }
        ledger.offer(nearest.map(|(piece, e, clearance)| ClassClearance {
            class: ClearanceClass::Aircraft,
            min_clearance_m: clearance,
            position: e.position,
            time_s: e.time_s,
            object_id: Some(traffic.id_of(piece).to_owned()),
        }));
    }

    /// Calls `visit` with the operating area, when there is one, and the bounds (a `wgs84`
    /// box's true shape, else its rectangle), each with its class.
    fn with_areas(&self, mut visit: impl FnMut(ClearanceClass, Area<'_>)) {
        let world = self.world;
        if let Some(area) = &world.operating_area {
            visit(ClearanceClass::OperatingArea, Area::Polygon(area));
        }
        match &world.shape {
            Some(shape) => visit(ClearanceClass::Bounds, Area::Polygon(shape)),
            None => visit(
                ClearanceClass::Bounds,
                Area::Rectangle(world.bounds.min, world.bounds.max),
            ),
        }
    }

    /// The operating area and the bounds.
    fn areas(&self, ledger: &mut Ledger) {
        self.with_areas(|class, area| {
            let nearest = area.nearest_inside(self.path);
            ledger.offer(
                nearest.map(|(c, element, along)| self.entry(class, c, (element, along), None)),
            );
        });
    }
}

/// Something a path is kept inside of.
#[derive(Clone, Copy)]
enum Area<'a> {
    /// A polygon (an operating area, a `wgs84` box's true shape).
    Polygon(&'a Polygon),
    /// A rectangle from its south-west to its north-east corner (local bounds).
    Rectangle(Point, Point),
}

impl Area<'_> {
    /// The signed clearance of `path` inside the area (negative outside), with the element
    /// and the distance along it where it is least.
    fn nearest_inside(self, path: &[PathElement]) -> Option<(f64, usize, f64)> {
        match self {
            Area::Polygon(polygon) => polygon.nearest_on_path(path, KeptTo::Inside),
            // An element's box is exact at its extremes: the least of their distances from
            // the sides is the clearance, at the element's point furthest that way.
            Area::Rectangle(min, max) => path
                .iter()
                .enumerate()
                .flat_map(|(k, e)| {
                    let (lo, hi) = e.bounding_box();
                    [
                        (lo.x - min.x, Vector2::new(-1.0, 0.0)),
                        (max.x - hi.x, Vector2::new(1.0, 0.0)),
                        (lo.y - min.y, Vector2::new(0.0, -1.0)),
                        (max.y - hi.y, Vector2::new(0.0, 1.0)),
                    ]
                    .map(|(c, way)| (c, k, way))
                })
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(c, k, way)| {
                    let e = &path[k];
                    let far = e.start() + way * FAR_M;
                    (c, k, e.closest_along(&far))
                }),
        }
    }
}

/// How far off a point is put to find an element's point furthest in its direction, metres.
const FAR_M: f64 = 1e9;

/// Something a flown path enters (or leaves) that it must not, on one stretch of it: the
/// deepest point of that stretch.
#[derive(Debug, Clone, PartialEq)]
pub struct Breach {
    /// The first path element of the stretch.
    pub element: usize,
    /// What was entered: `lethal`, `no_fly_zone`, or left: `operating_area`, `bounds`.
    pub class: ClearanceClass,
    /// The threat's or zone's id.
    pub object_id: Option<String>,
    /// How deep, metres (positive).
    pub depth_m: f64,
    /// Where it is deepest.
    pub position: Point,
    /// When, seconds.
    pub time_s: f64,
}

/// Every breach of `path` (flown from `t0_s`, `times` as in [`certify`]) in `world`, in order
/// along the path: a lethal circle or no-fly zone entered (those that move as they are
/// then), the operating area or the bounds left. A stretch of elements in one object is one
/// breach, at its deepest. `None` when `deadline` passed first.
#[must_use]
pub fn breaches(
    world: &World,
    path: &[PathElement],
    times: &[[f64; 2]],
    t0_s: f64,
    deadline: Option<Instant>,
) -> Option<Vec<Breach>> {
    let flown = Flown::new(world, path, times, t0_s);
    // Each breach with the last element it was seen on.
    let mut found: Vec<(Breach, usize)> = Vec::new();
    for k in 0..path.len() {
        if past(deadline) {
            return None;
        }
        let mut here = flown.element_breaches(k);
        here.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        for breach in here {
            // The same object entered on this element or the one before: the same stretch
            // (the index may offer a circle more than once).
            let open = found.iter_mut().rev().find(|(b, last)| {
                *last + 1 >= k && b.class == breach.class && b.object_id == breach.object_id
            });
            match open {
                Some((kept, last)) => {
                    *last = k;
                    if breach.depth_m > kept.depth_m {
                        *kept = Breach {
                            element: kept.element,
                            ..breach
                        };
                    }
                }
                None => found.push((breach, k)),
            }
        }
    }
    Some(found.into_iter().map(|(b, _)| b).collect())
}

/// Whether `deadline` has passed.
fn past(deadline: Option<Instant>) -> bool {
    deadline.is_some_and(|d| Instant::now() >= d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::path::TurnDirection;
    use crate::model::world::NoFlyZone;
    use crate::model::world::tests::{bounds, paper_vehicle, threat};

    fn class(certificate: &Certificate, class: ClearanceClass) -> &ClassClearance {
        certificate
            .clearances
            .iter()
            .find(|c| c.class == class)
            .unwrap()
    }

    /// A line through a square zone and a threat's lethal circle, then out of the bounds, and
    /// an arc tighter than the vehicle turns: unsafe, each depth where it is deepest.
    #[test]
    fn what_a_path_enters_is_certified_with_its_depth() {
        let zone: NoFlyZone = serde_json::from_value(serde_json::json!({
            "id": "square",
            "polygon": [[20_000.0, 19_000.0], [22_000.0, 19_000.0], [22_000.0, 21_000.0], [20_000.0, 21_000.0]],
        }))
        .unwrap();
        // The paper's threat (lethal radius 6 km with the radar range) 5 km off the line.
        let world = World::new(
            bounds(),
            paper_vehicle(),
            vec![threat("sam", 60_000.0, 25_000.0)],
        )
        .unwrap()
        .with_no_fly_zones(&[zone])
        .unwrap();
        let (max_x, _) = (world.bounds.max.x, world.bounds.max.y);
        let line = PathElement::Line {
            start: Point::new(10_000.0, 20_000.0),
            end: Point::new(max_x + 300.0, 20_000.0),
        };
        let certificate = certify(&world, &[line], &[], 100.0, None).unwrap();
        assert!(!certificate.safe);
        let square = class(&certificate, ClearanceClass::NoFlyZone);
        assert!((square.min_clearance_m + 1000.0).abs() <= 0.5, "{square:?}");
        assert_eq!(square.object_id.as_deref(), Some("square"));
        assert!((square.position.y - 20_000.0).abs() < 1e-9);
        let lethal = class(&certificate, ClearanceClass::Lethal);
        assert!((lethal.min_clearance_m + 1000.0).abs() < 1e-6, "{lethal:?}");
        assert!((lethal.position - Point::new(60_000.0, 20_000.0)).norm() < 1e-6);
        assert!((lethal.time_s - (100.0 + 50_000.0 / 50.0)).abs() < 1e-6);
        let out = class(&certificate, ClearanceClass::Bounds);
        assert!((out.min_clearance_m + 300.0).abs() <= 0.5, "{out:?}");
        assert_eq!(certificate.min_turn_radius_m, None);
        // The breaches in order along the line, each at its deepest.
        let found = breaches(&world, &[line], &[], 100.0, None).unwrap();
        let classes: Vec<ClearanceClass> = found.iter().map(|b| b.class).collect();
        assert_eq!(
            classes,
            [
                ClearanceClass::NoFlyZone,
                ClearanceClass::Lethal,
                ClearanceClass::Bounds
            ]
        );
        assert!((found[1].depth_m - 1000.0).abs() < 1e-6, "{found:?}");
        assert!(found.windows(2).all(|w| w[0].time_s <= w[1].time_s));
        // Past its deadline, neither is answered.
        let gone = Some(std::time::Instant::now());
        assert!(certify(&world, &[line], &[], 100.0, gone).is_none());
        assert!(breaches(&world, &[line], &[], 100.0, gone).is_none());
        let tight = PathElement::Arc {
            start: Point::new(10_000.0, 10_000.0),
            end: Point::new(11_000.0, 11_000.0),
            center: Point::new(10_000.0, 11_000.0),
            radius_m: 1000.0,
            direction: TurnDirection::Left,
        };
        let turned = certify(&world, &[tight], &[], 0.0, None).unwrap();
        assert_eq!(turned.min_turn_radius_m, Some(1000.0));
        assert!(
            !turned.safe,
            "the paper's aircraft turns at 2 km at the least"
        );
    }
}
