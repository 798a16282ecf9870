//! What the world is built from, as stations send it: the map's bounds, threats, the vehicle
//! and no-fly zones (a ring or a GeoJSON polygon), each with its own validation.

use super::Motion;
use super::validation::{finite, finite_point, positive};
use crate::error::PlanError;
use crate::model::geometry::{MAX_COORDINATE_M, Point, is_placed};
use crate::model::path::PathElement;
use nalgebra::Vector2;
use rustc_hash::FxHashMap;
use serde::{Deserialize, Serialize};

/// Axis-aligned map rectangle, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Bounds {
    /// South-west corner: `[x, y]` metres, or `[lon, lat]` degrees with `wgs84` (the
    /// box itself: routes stay inside its true shape, edges and corners included).
    #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
    pub min: Point,
    /// North-east corner, in the same frame.
    #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
    pub max: Point,
}

/// How far past the bounds' edges a flown element may round, metres (a millimetre).
const BOUNDS_SLACK_M: f64 = 1e-3;

impl Bounds {
    /// Whether `p` lies inside the rectangle (edges included).
    #[must_use]
    pub fn contains(&self, p: &Point) -> bool {
        p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y
    }

    /// Width and height, metres.
    #[must_use]
    pub fn size(&self) -> (f64, f64) {
        (self.max.x - self.min.x, self.max.y - self.min.y)
    }

    /// Whether every point of a flown path element lies inside (edges included, with a
    /// millimetre of slack for rounding).
    #[must_use]
    pub fn holds(&self, element: &PathElement) -> bool {
        let slack = Vector2::repeat(BOUNDS_SLACK_M);
        let slack = Bounds {
            min: self.min - slack,
            max: self.max + slack,
        };
        let (min, max) = element.bounding_box();
        slack.contains(&min) && slack.contains(&max)
    }
}

/// A threat as given: a centre with a lethal and a detection radius, before the radar range
/// is added.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Threat {
    /// Caller's identifier, unique per mission.
    pub id: String,
    /// Centre: `[x, y]` metres (each within 10⁸ m of the origin), or `[lon, lat]` degrees
    /// with `wgs84`.
    #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
    pub center: Point,
    /// Lethal radius, metres (`0 < r_min_m <= r_max_m`).
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0, maximum = 1e8))]
    pub r_min_m: f64,
    /// Detection radius, metres.
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0, maximum = 1e8))]
    pub r_max_m: f64,
    /// How it moves and when it exists (it stays, for ever, by default).
    #[serde(flatten)]
    pub motion: Motion,
}

impl Threat {
    /// The capture circle's radius for an aircraft with radar range `radar_range_m`:
    /// `Ru + r_min`, never to be entered.
    #[must_use]
    pub fn lethal_radius(&self, radar_range_m: f64) -> f64 {
        radar_range_m + self.r_min_m
    }

    /// The exposure circle's radius, `Ru + r_max`: inside it the aircraft is exposed, and on
    /// reaching it an unknown threat is sensed.
    #[must_use]
    pub fn exposure_radius(&self, radar_range_m: f64) -> f64 {
        radar_range_m + self.r_max_m
    }

    /// Whether `p` is within the exposure circle (its boundary included) at time `t`: where
    /// the threat is sensed, and where a route is touched by it.
    #[must_use]
    pub fn exposes(&self, p: &Point, t: f64, radar_range_m: f64) -> bool {
        self.motion.active_at(t)
            && (p - self.center_at(t)).norm() <= self.exposure_radius(radar_range_m)
    }

    /// Where its centre is at time `t`.
    #[must_use]
    pub fn center_at(&self, t: f64) -> Point {
        self.center + self.motion.offset_at(t)
    }
}

/// The aircraft's performance and sensing limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Vehicle {
    /// Cruise speed, metres per second.
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0))]
    pub speed_mps: f64,
    /// Minimum turn radius `R_min`, metres.
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0))]
    pub min_turn_radius_m: f64,
    /// Largest heading change per planning step φmax, degrees.
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0, maximum = 90.0))]
    pub max_turn_angle_deg: f64,
    /// Planning step length L, metres; at most the larger side of the bounds.
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0))]
    pub step_m: f64,
    /// Radar range Ru, metres; added to both threat radii.
    #[cfg_attr(feature = "service", schema(minimum = 0.0))]
    pub radar_range_m: f64,
    /// Distance the flown path keeps from every lethal circle, metres (default 0); a start,
    /// goal or pose closer than this is refused like one inside.
    #[serde(default)]
    #[cfg_attr(feature = "service", schema(minimum = 0.0, default = 0.0))]
    pub safety_margin_m: f64,
    /// Cruise altitude above mean sea level, metres: a no-fly zone applies when its altitude
    /// band holds it (every zone applies without it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cruise_altitude_m: Option<f64>,
}

/// A no-fly zone as given: a polygon never entered (the safety margin kept), between the
/// altitudes it applies at.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct NoFlyZone {
    /// Caller's identifier, unique among the zones.
    pub id: String,
    /// Vertices: `[[x, y], ...]` metres, or `[[lon, lat], ...]` with `wgs84` (edges straight
    /// on the tangent plane); simple, either orientation, closed or open. A GeoJSON Polygon
    /// geometry with its one ring is read the same way.
    #[serde(deserialize_with = "ring_or_geojson")]
    #[cfg_attr(feature = "service", schema(value_type = RingInput))]
    pub polygon: Vec<Point>,
    /// Lowest altitude it applies at, metres above mean sea level (unbounded when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub floor_m: Option<f64>,
    /// Highest altitude it applies at, metres above mean sea level (unbounded when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ceiling_m: Option<f64>,
    /// How it moves and when it exists (it stays, for ever, by default).
    #[serde(flatten)]
    pub motion: Motion,
}

/// A polygon as a request gives it: a ring of positions, or a GeoJSON Polygon geometry
/// (RFC 7946 §3.1.6) whose one ring is read the same way.
#[derive(Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(untagged)]
pub(crate) enum RingInput {
    /// Positions in the request's frame: `[x, y]` metres, or `[lon, lat]` with `wgs84`.
    Ring(Vec<[f64; 2]>),
    /// A GeoJSON Polygon without holes.
    GeoJson(GeoJsonPolygon),
}

/// A GeoJSON Polygon geometry.
#[derive(Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub(crate) struct GeoJsonPolygon {
    /// `Polygon`.
    #[serde(rename = "type")]
    kind: GeoJsonPolygonType,
    /// One ring (holes are not taken) of positions `[lon, lat]` (or `[x, y]` in the local
    /// frame), a third number (an altitude) ignored.
    coordinates: Vec<Vec<Vec<f64>>>,
}

/// The one geometry type a polygon may be given as.
#[derive(Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
enum GeoJsonPolygonType {
    /// A polygon.
    Polygon,
}

/// Reads a ring or a GeoJSON Polygon's one ring.
fn ring_or_geojson<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<Point>, D::Error> {
    use serde::de::Error;
    match RingInput::deserialize(d)? {
        RingInput::Ring(ring) => Ok(ring.into_iter().map(Point::from).collect()),
        RingInput::GeoJson(GeoJsonPolygon {
            kind: GeoJsonPolygonType::Polygon,
            coordinates,
        }) => {
            let [ring] = coordinates.as_slice() else {
                return Err(D::Error::custom(
                    "a GeoJSON Polygon zone takes exactly one ring (holes are not supported)",
                ));
            };
            ring.iter()
                .map(|p| match p.as_slice() {
                    [x, y] | [x, y, _] => Ok(Point::new(*x, *y)),
                    _ => Err(D::Error::custom("a GeoJSON position has 2 or 3 numbers")),
                })
                .collect()
        }
    }
}

/// [`ring_or_geojson`] for an optional field.
pub(crate) fn optional_ring<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Option<Vec<Point>>, D::Error> {
    ring_or_geojson(d).map(Some)
}

impl Vehicle {
    /// Largest heading change per step, radians: `min(φmax, 2·atan(L / 2R_min))`.
    ///
    /// The paper's bound is `L / R_min`; a polyline whose corners turn that much cannot hold
    /// both corners' fillets (`R_min·tan(θ/2)` each) on one step, so the slightly smaller
    /// `2·atan(L / 2R_min)` is used: then every step of the search is flyable by construction.
    #[must_use]
    pub fn max_turn_per_step(&self) -> f64 {
        let fillet_bound = 2.0 * (self.step_m / (2.0 * self.min_turn_radius_m)).atan();
        self.max_turn_angle_deg.to_radians().min(fillet_bound)
    }

    /// Refuses vehicles whose planning would need unbounded work: a per-step turn below
    /// [`MIN_TURN_PER_STEP_DEG`] (the free start's headings, the turning manoeuvres and the
    /// heading bins all grow as its inverse), and a lattice of more than `max_cells` cells
    /// over `bounds` (non-finite counts included).
    ///
    /// # Errors
    /// `turn_resolution_too_fine` or `search_space_too_large`.
    pub fn check_work(&self, bounds: &Bounds, max_cells: f64) -> Result<(), PlanError> {
        let per_step_deg = self.max_turn_per_step().to_degrees();
        // NaN counts as too fine: it is no resolution at all.
        if per_step_deg.is_nan() || per_step_deg < MIN_TURN_PER_STEP_DEG {
            return Err(PlanError::TurnResolutionTooFine {
                per_step_deg,
                limit_deg: MIN_TURN_PER_STEP_DEG,
            });
        }
        let (width, height) = bounds.size();
        let cells = (width / self.step_m) * (height / self.step_m);
        if !cells.is_finite() || cells > max_cells {
            return Err(PlanError::SearchSpaceTooLarge {
                cells,
                limit: max_cells,
            });
        }
        Ok(())
    }

    /// How far the arc of a corner turning at most one step's worth strays from the corner's
    /// legs, metres: `R_min·(1 − cos(φ/2))`. Searches keep their legs this much further from
    /// the lethal circles, so that the arcs flown at their corners stay clear too.
    #[must_use]
    pub fn step_arc_allowance(&self) -> f64 {
        self.min_turn_radius_m * (1.0 - (self.max_turn_per_step() / 2.0).cos())
    }

    /// The radius a stepwise flight turns at when it turns its most every step, metres:
    /// `L / φ` with φ the per-step limit, `R_min` or wider when φmax binds. Rules about
    /// turning (how long an orbit is, how far a join needs) are in multiples of it.
    #[must_use]
    pub fn step_turn_radius(&self) -> f64 {
        self.step_m / self.max_turn_per_step()
    }
}

/// Smallest heading change per planning step, degrees: with it a free start expands at most
/// [`crate::search::astar::MAX_START_HEADINGS`] headings and a turn-and-shoot manoeuvre at most 3600
/// steps; `R_min / step_m` up to about 1100 passes.
pub const MIN_TURN_PER_STEP_DEG: f64 = 0.05;

/// Largest lattice (bounds area / step²) the planning core accepts, whoever calls it; the
/// service sets its own, smaller limit.
pub const MAX_LATTICE_CELLS: f64 = 1e10;

/// Validates a list of threats as given in the request field `list` (`threats`,
/// `unknown_threats`, `detected_threats`): finite centres, `0 < r_min_m <= r_max_m`, and ids
/// unique within the list.
///
/// # Errors
/// [`PlanError::InvalidInput`] naming the first offending field, e.g. `threats[2].r_min_m`.
pub fn check_threats(list: &str, threats: &[Threat]) -> Result<(), PlanError> {
    let mut ids = SeenIds::new(list);
    for (i, t) in threats.iter().enumerate() {
        check_threat(list, i, t)?;
        ids.note(&t.id, i)?;
    }
    Ok(())
}

/// The ids met so far in one list, so that a repeat is refused naming both places.
pub(super) struct SeenIds<'a> {
    list: &'a str,
    first: FxHashMap<&'a str, usize>,
}

impl<'a> SeenIds<'a> {
    pub(super) fn new(list: &'a str) -> Self {
        SeenIds {
            list,
            first: FxHashMap::default(),
        }
    }

    /// Notes that item `i` of the list has `id`.
    ///
    /// # Errors
    /// `invalid_input` naming `list[i].id` when an earlier item had it.
    pub(super) fn note(&mut self, id: &'a str, i: usize) -> Result<(), PlanError> {
        match self.first.insert(id, i) {
            Some(j) => Err(PlanError::invalid(
                format!("{}[{i}].id", self.list),
                format!("repeats the id of {}[{j}]", self.list),
            )),
            None => Ok(()),
        }
    }
}

/// Checks threat `i` of `list` on its own (see [`check_threats`]).
pub(super) fn check_threat(list: &str, i: usize, t: &Threat) -> Result<(), PlanError> {
    // Field names are only spelt out for a threat that is refused.
    let fine = is_placed(&t.center)
        && t.r_min_m > 0.0
        && t.r_max_m <= MAX_COORDINATE_M
        && t.r_min_m <= t.r_max_m
        && t.motion.check("").is_ok();
    if fine {
        Ok(())
    } else {
        refuse_threat(list, i, t)
    }
}

/// The error naming what is wrong with threat `i` of `list`.
fn refuse_threat(list: &str, i: usize, t: &Threat) -> Result<(), PlanError> {
    let center = format!("{list}[{i}].center");
    finite_point(&center, &t.center)?;
    if !is_placed(&t.center) {
        return Err(PlanError::invalid(
            center,
            format!("must be within {MAX_COORDINATE_M} m of the origin"),
        ));
    }
    let r_min = positive(&format!("{list}[{i}].r_min_m"), t.r_min_m)?;
    let r_max = finite(&format!("{list}[{i}].r_max_m"), t.r_max_m)?;
    if r_max > MAX_COORDINATE_M {
        return Err(PlanError::invalid(
            format!("{list}[{i}].r_max_m"),
            format!("must be at most {MAX_COORDINATE_M} m"),
        ));
    }
    if r_min > r_max {
        return Err(PlanError::invalid(
            format!("{list}[{i}].r_min_m"),
            "must not exceed r_max_m",
        ));
    }
    t.motion.check(&format!("{list}[{i}]"))
}
