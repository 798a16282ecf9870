//! The one way to ask whether a point, a flown element or a flown path is clear
//! ([`World::first_violation`]): of which of the world's objects and how strictly
//! ([`Clearance`], with the questions the planner asks named), answered with the first
//! [`Violation`]. The safety gate, the searches, the field and the simulator all ask it.

use super::World;
use super::moving::Meeting;
use crate::model::geometry::Point;
use crate::model::path::PathElement;

/// What a clearance question is asked of.
#[derive(Debug, Clone, Copy)]
pub enum Checked<'a> {
    /// A point (what moves is not asked of: a point has no time).
    Point(&'a Point),
    /// One flown element (a leg is a [`PathElement::Line`]; what moves is not asked of).
    Element(&'a PathElement),
    /// A continuous flown path flown from `t0` seconds, checked whole (what moves is met as
    /// it is when the path passes).
    Path(&'a [PathElement], f64),
}

/// Which of the world's objects a question is about and how near their edges it allows.
/// Objects the world does not have are clear at no cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(
    clippy::struct_excessive_bools,
    reason = "one flag per class of object a question may be about"
)]
pub struct Clearance {
    /// The bounds' rectangle.
    pub bounds: bool,
    /// The bounds' true shape (a geographic request's box as it lies on the plane), held
    /// without margin.
    pub shape: bool,
    /// The operating area.
    pub operating_area: bool,
    /// The no-fly zones.
    pub no_fly: bool,
    /// The lethal circles of the threats that stay.
    pub lethal: bool,
    /// The threats and zones that move or have windows, and the other aircraft (of a path,
    /// with the safety margin whatever `margin` says).
    pub moving: bool,
    /// How near the edges may be.
    pub margin: Margin,
    /// Whether what is checked starts where a planned route already is (in the bounds and
    /// the areas, clear of the zones): then only its leaving is looked for, which is cheaper.
    /// A path is always checked whole.
    pub continuing: bool,
}

/// How near a question allows the edges of what it is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Margin {
    /// The vehicle's safety margin from the operating area's edges, the no-fly zones and the
    /// lethal circles (what the planner keeps).
    Safety,
    /// None: the edges themselves may be flown along (the exact shortest path's
    /// obstacles, the truth a simulation is judged by).
    Exact,
}

/// What a clearance question found first, in the order they are asked: the bounds, their
/// shape, the operating area, the no-fly zones, the lethal circles, what moves.
#[derive(Debug, Clone, PartialEq)]
pub enum Violation {
    /// Outside the bounds' rectangle.
    OutOfBounds,
    /// Outside the bounds' true shape.
    OutOfShape,
    /// Outside the operating area (or nearer its edge than the margin).
    OutOfOperatingArea,
    /// In the no-fly zone of this index (or nearer it than the margin).
    NoFly(usize),
    /// Nearer the lethal circle of the threat of this index than allowed, by `clearance_m`
    /// from the circle (negative inside).
    Lethal {
        /// The threat's index.
        threat: usize,
        /// The signed clearance from its lethal circle, metres.
        clearance_m: f64,
    },
    /// Meets what moves, or another aircraft, where and when it says.
    Meets(Meeting),
}

/// Rounding allowed when a path's clearance from the lethal circles is measured, metres.
const LETHAL_ROUNDING_M: f64 = 1e-6;

impl Clearance {
    /// About nothing: the start of a question built field by field.
    pub const NOTHING: Clearance = Clearance {
        bounds: false,
        shape: false,
        operating_area: false,
        no_fly: false,
        lethal: false,
        moving: false,
        margin: Margin::Safety,
        continuing: false,
    };

    /// Held: in the bounds, their shape and the operating area, the safety margin from its
    /// edges.
    pub const HELD: Clearance = Clearance {
        bounds: true,
        shape: true,
        operating_area: true,
        ..Clearance::NOTHING
    };

    /// Admitted: held and the safety margin clear of every no-fly zone (what a guide's path
    /// must be).
    pub const ADMITTED: Clearance = Clearance {
        no_fly: true,
        ..Clearance::HELD
    };

    /// The no-fly zones, with the safety margin.
    pub const NO_FLY: Clearance = Clearance {
        no_fly: true,
        ..Clearance::NOTHING
    };

    /// Everything, as flown: the safety gate's question of a route.
    pub const FLOWN: Clearance = Clearance {
        lethal: true,
        moving: true,
        ..Clearance::ADMITTED
    };

    /// A planned leg from where the route already is: it stays in the bounds' shape and the
    /// operating area and out of the no-fly zones (the lethal circles are asked apart, with
    /// the allowance for the arcs at its corners).
    pub const PLANNED_LEG: Clearance = Clearance {
        shape: true,
        operating_area: true,
        no_fly: true,
        continuing: true,
        ..Clearance::NOTHING
    };

    /// The polygons an exact shortest path keeps to, margins aside: inside the operating
    /// area and out of the no-fly zones' interiors, their edges allowed.
    pub const EXACT_POLYGONS: Clearance = Clearance {
        operating_area: true,
        no_fly: true,
        margin: Margin::Exact,
        continuing: true,
        ..Clearance::NOTHING
    };

    /// The truth a simulated flight is judged by: no lethal circle or no-fly zone entered,
    /// margins aside.
    pub const ENTERED: Clearance = Clearance {
        lethal: true,
        no_fly: true,
        margin: Margin::Exact,
        ..Clearance::NOTHING
    };
}

impl World {
    /// The first violation of `clearance` by `checked`, in the order of [`Violation`];
    /// `None` when it is clear.
    #[must_use]
    pub fn first_violation(&self, checked: Checked, clearance: Clearance) -> Option<Violation> {
        let margin = match clearance.margin {
            Margin::Safety => self.vehicle.safety_margin_m,
            Margin::Exact => 0.0,
        };
        let continuing = clearance.continuing;
        if clearance.bounds && !self.bounds_hold(checked, continuing) {
            return Some(Violation::OutOfBounds);
        }
        if clearance.shape
            && let Some(shape) = &self.shape
            && !holds(shape, checked, 0.0, continuing)
        {
            return Some(Violation::OutOfShape);
        }
        if clearance.operating_area
            && let Some(area) = &self.operating_area
            && !holds(area, checked, margin, continuing)
        {
            return Some(Violation::OutOfOperatingArea);
        }
        if clearance.no_fly
            && let Some(k) = self.no_fly.iter().position(|z| {
                let polygon = &z.polygon;
                match (checked, clearance.margin) {
                    (Checked::Point(p), _) => !polygon.clear_of_point(p, margin),
                    (Checked::Element(e), Margin::Exact) => !polygon.stays_out_of_interior(e),
                    (Checked::Path(path, _), Margin::Exact) => {
                        path.iter().any(|e| !polygon.stays_out_of_interior(e))
                    }
                    (Checked::Element(e), Margin::Safety) if continuing => {
                        !polygon.keeps_outside(e, margin)
                    }
                    (Checked::Element(e), Margin::Safety) => {
                        !polygon.clear_of_path(std::slice::from_ref(e), margin)
                    }
                    (Checked::Path(path, _), Margin::Safety) => {
                        !polygon.clear_of_path(path, margin)
                    }
                }
            })
        {
            return Some(Violation::NoFly(k));
        }
        if clearance.lethal
            && let Some(violation) =
                self.lethal_violation(checked, margin, clearance.margin == Margin::Exact)
        {
            return Some(violation);
        }
        if clearance.moving
            && let Checked::Path(path, t0) = checked
        {
            return self.path_meets_moving(path, t0).map(Violation::Meets);
        }
        None
    }

    /// Whether the bounds' rectangle holds `checked` (a continuing line only needs its end).
    fn bounds_hold(&self, checked: Checked, continuing: bool) -> bool {
        match checked {
            Checked::Point(p) => self.bounds.contains(p),
            Checked::Element(PathElement::Line { end, .. }) if continuing => {
                self.bounds.contains(end)
            }
            Checked::Element(e) => self.bounds.holds(e),
            Checked::Path(path, _) => path.iter().all(|e| self.bounds.holds(e)),
        }
    }

    /// A lethal circle `checked` comes nearer than `margin` (0 when `exact`, else the safety
    /// margin): of a path, the nearest.
    fn lethal_violation(&self, checked: Checked, margin: f64, exact: bool) -> Option<Violation> {
        // The keep-out circle is the lethal one grown by the safety margin.
        let within = |i: usize, distance: f64| {
            let z = &self.circles[i];
            let radius = if exact {
                z.lethal_radius
            } else {
                z.keep_out_radius
            };
            (distance < radius).then_some((i, distance - z.lethal_radius))
        };
        let mut found = None;
        match checked {
            Checked::Point(p) => {
                self.index.for_each_near(p, p, |i| {
                    found = within(i, (p - self.circles[i].center).norm());
                    found.is_none()
                });
            }
            Checked::Element(e) => {
                let (min, max) = e.bounding_box();
                self.index.for_each_in_box(&min, &max, |i| {
                    found = within(i, e.distance_to(&self.circles[i].center));
                    found.is_none()
                });
            }
            Checked::Path(path, _) => {
                found = self
                    .nearest_lethal(path)
                    .filter(|&(_, clearance)| clearance < margin - LETHAL_ROUNDING_M);
            }
        }
        found.map(|(threat, clearance_m)| Violation::Lethal {
            threat,
            clearance_m,
        })
    }
}

/// Whether `polygon` (an area to stay inside) holds `checked`, `margin` from its edges.
fn holds(
    polygon: &crate::model::polygon::Polygon,
    checked: Checked,
    margin: f64,
    continuing: bool,
) -> bool {
    match checked {
        Checked::Point(p) => polygon.holds_point(p, margin),
        Checked::Element(e) if continuing => polygon.keeps_inside(e, margin),
        Checked::Element(e) => polygon.holds_path(std::slice::from_ref(e), margin),
        Checked::Path(path, _) => polygon.holds_path(path, margin),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::polygon::Polygon;
    use crate::model::world::tests::{bounds, paper_vehicle, threat};
    use crate::model::world::{NoFlyZone, Vehicle};

    fn km(x: f64, y: f64) -> Point {
        Point::new(x * 1000.0, y * 1000.0)
    }

    fn square(lo: f64, hi: f64) -> Vec<Point> {
        vec![km(lo, lo), km(hi, lo), km(hi, hi), km(lo, hi)]
    }

    /// 100 km bounds, an operating area 5 km in from them, a no-fly square from 20 to 30 km,
    /// a threat at (70, 70) km with its lethal circle 6 km round it; margin 500 m.
    fn world() -> World {
        let vehicle = Vehicle {
            safety_margin_m: 500.0,
            ..paper_vehicle()
        };
        let zone = NoFlyZone {
            id: "z".into(),
            polygon: square(20.0, 30.0),
            floor_m: None,
            ceiling_m: None,
            motion: crate::model::world::Motion::default(),
        };
        World::new(bounds(), vehicle, vec![threat("t", 70_000.0, 70_000.0)])
            .unwrap()
            .with_areas(
                None,
                Some(Polygon::new("area", &square(5.0, 95.0)).unwrap()),
            )
            .unwrap()
            .with_no_fly_zones(&[zone])
            .unwrap()
    }

    fn exact(clearance: Clearance) -> Clearance {
        Clearance {
            margin: Margin::Exact,
            ..clearance
        }
    }

    #[test]
    fn a_point_is_judged_against_each_object_in_order_with_the_margin_asked() {
        let world = world();
        let at = |x: f64, y: f64, clearance: Clearance| {
            world.first_violation(Checked::Point(&km(x, y)), clearance)
        };
        assert_eq!(at(50.0, 50.0, Clearance::FLOWN), None);
        assert_eq!(at(25.0, 25.0, Clearance::FLOWN), Some(Violation::NoFly(0)));
        // 200 m from the zone's edge: inside the margin, outside the zone.
        assert_eq!(at(30.2, 25.0, Clearance::FLOWN), Some(Violation::NoFly(0)));
        assert_eq!(at(30.2, 25.0, exact(Clearance::FLOWN)), None);
        // Out of the bounds and of the area: the bounds come first.
        assert_eq!(
            at(-1.0, 50.0, Clearance::FLOWN),
            Some(Violation::OutOfBounds)
        );
        assert_eq!(
            at(3.0, 50.0, Clearance::FLOWN),
            Some(Violation::OutOfOperatingArea)
        );
        assert_eq!(
            at(5.3, 50.0, Clearance::FLOWN),
            Some(Violation::OutOfOperatingArea)
        );
        assert_eq!(at(5.3, 50.0, exact(Clearance::FLOWN)), None);
        // 6.3 km from the threat: 300 m outside its lethal circle, inside the margin.
        let Some(Violation::Lethal {
            threat,
            clearance_m,
        }) = at(70.0, 76.3, Clearance::FLOWN)
        else {
            panic!("within the margin of the lethal circle");
        };
        assert_eq!(threat, 0);
        assert!((clearance_m - 300.0).abs() < 1e-6, "{clearance_m}");
        assert_eq!(at(70.0, 76.3, exact(Clearance::FLOWN)), None);
        // Only what is asked about is looked at.
        assert_eq!(at(25.0, 25.0, Clearance::HELD), None);
        assert_eq!(at(70.0, 70.0, Clearance::ADMITTED), None);
    }

    #[test]
    fn legs_and_paths_are_judged_along_their_whole_length() {
        let world = world();
        let line = |a: Point, b: Point| PathElement::Line { start: a, end: b };
        let through = line(km(10.0, 25.0), km(40.0, 25.0));
        for clearance in [Clearance::PLANNED_LEG, Clearance::EXACT_POLYGONS] {
            assert_eq!(
                world.first_violation(Checked::Element(&through), clearance),
                Some(Violation::NoFly(0))
            );
        }
        // Along the zone's edge: the exact shortest path may run there, a planned leg not.
        let along = line(km(15.0, 30.0), km(35.0, 30.0));
        assert_eq!(
            world.first_violation(Checked::Element(&along), Clearance::EXACT_POLYGONS),
            None
        );
        assert_eq!(
            world.first_violation(Checked::Element(&along), Clearance::PLANNED_LEG),
            Some(Violation::NoFly(0))
        );
        let clear = [line(km(10.0, 50.0), km(90.0, 50.0))];
        assert_eq!(
            world.first_violation(Checked::Path(&clear, 0.0), Clearance::FLOWN),
            None
        );
        let lethal = [line(km(50.0, 70.0), km(90.0, 70.0))];
        let Some(Violation::Lethal { clearance_m, .. }) =
            world.first_violation(Checked::Path(&lethal, 0.0), Clearance::ENTERED)
        else {
            panic!("through the threat's centre");
        };
        assert!((clearance_m + 6000.0).abs() < 1e-6, "{clearance_m}");
        // Leaving the area half way: held only by the leg that stays in.
        let out = [line(km(50.0, 50.0), km(50.0, 97.0))];
        assert_eq!(
            world.first_violation(Checked::Path(&out, 0.0), Clearance::HELD),
            Some(Violation::OutOfOperatingArea)
        );
    }
}
