//! QGroundControl geofences in: a plan file's `geoFence` object as it is (`[lat, lon]`
//! positions, other keys ignored), mapped onto the request's no-fly zones (exclusion polygons
//! and circles) and operating area (the inclusion polygons and circles, united). Circles become 36-gons
//! on the tangent plane that err on the safe side: round an exclusion, inside an inclusion.

use crate::error::PlanError;
use crate::model::frame::GeoFrame;
use crate::model::geometry::{Point, unit};
use crate::model::polygon::Polygon;
use crate::model::world::{Motion, NoFlyZone};
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// Vertices of the polygon standing for a fence circle.
const CIRCLE_VERTICES: u32 = 36;

/// A QGroundControl `geoFence` object (version 2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct GeoFence {
    /// Fence polygons.
    #[serde(default)]
    pub polygons: Vec<FencePolygon>,
    /// Fence circles.
    #[serde(default)]
    pub circles: Vec<FenceCircle>,
}

impl GeoFence {
    /// How many vertices its polygons and circles become.
    #[must_use]
    pub fn vertices(&self) -> usize {
        let circles = self.circles.len() * CIRCLE_VERTICES as usize;
        self.polygons.iter().map(|p| p.polygon.len()).sum::<usize>() + circles
    }
}

/// A fence polygon: its vertices `[lat, lon]` and whether the vehicle must stay inside.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct FencePolygon {
    /// Vertices, `[lat, lon]` degrees (QGroundControl's order).
    pub polygon: Vec<[f64; 2]>,
    /// Inside (true) or outside (false).
    pub inclusion: bool,
}

/// A fence circle and whether the vehicle must stay inside.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct FenceCircle {
    /// The circle.
    pub circle: FenceCircleShape,
    /// Inside (true) or outside (false).
    pub inclusion: bool,
}

/// A circle of a fence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct FenceCircleShape {
    /// Centre, `[lat, lon]` degrees.
    pub center: [f64; 2],
    /// Radius, metres.
    pub radius: f64,
}

/// The no-fly zones (ids `geofence.polygons[k]`, `geofence.circles[k]`) and the operating
/// area of `fence`, on the plane of `geo`. Several inclusion fences make the area their
/// union: the part of it that holds `start` (the path cannot leave it), with that part's
/// holes as zones (`geofence.inclusions.holes[k]`).
///
/// # Errors
/// `invalid_input` naming the fence's field: a position out of range, a polygon that is not
/// simple, a radius that is not positive.
pub fn on_plane(
    fence: &GeoFence,
    geo: &GeoFrame,
    start: &Point,
) -> Result<(Vec<NoFlyZone>, Option<Vec<Point>>), PlanError> {
    let mut zones = Vec::new();
    let mut inclusions: Vec<Vec<Point>> = Vec::new();
    let mut keep = |field: String, inclusion: bool, ring: Vec<Point>| {
        Polygon::new(&field, &ring)?;
        if inclusion {
            inclusions.push(ring);
        } else {
            zones.push(NoFlyZone {
                id: field,
                polygon: ring,
                floor_m: None,
                ceiling_m: None,
                motion: Motion::default(),
            });
        }
        Ok::<(), PlanError>(())
    };
    for (k, p) in fence.polygons.iter().enumerate() {
        let field = format!("geofence.polygons[{k}].polygon");
        let ring = p
            .polygon
            .iter()
            .enumerate()
            .map(|(i, &[lat, lon])| geo.to_local(&format!("{field}[{i}]"), Point::new(lon, lat)))
            .collect::<Result<Vec<_>, _>>()?;
        keep(format!("geofence.polygons[{k}]"), p.inclusion, ring)?;
    }
    for (k, c) in fence.circles.iter().enumerate() {
        let field = format!("geofence.circles[{k}].circle");
        let [lat, lon] = c.circle.center;
        let center = geo.to_local(&format!("{field}.center"), Point::new(lon, lat))?;
        let radius = c.circle.radius;
        if !radius.is_finite() || radius <= 0.0 {
            return Err(PlanError::invalid(
                format!("{field}.radius"),
                "must be a positive number of metres",
            ));
        }
        // Circumscribed round an exclusion, inscribed in an inclusion.
        let reach = if c.inclusion {
            radius
        } else {
            radius / (PI / f64::from(CIRCLE_VERTICES)).cos()
        };
        let ring = (0..CIRCLE_VERTICES)
            .map(|i| center + unit(TAU * f64::from(i) / f64::from(CIRCLE_VERTICES)) * reach)
            .collect();
        keep(format!("geofence.circles[{k}]"), c.inclusion, ring)?;
    }
    if inclusions.len() < 2 {
        return Ok((zones, inclusions.pop()));
    }
    let (area, holes) = union_holding(&inclusions, start)?;
    zones.extend(holes.into_iter().enumerate().map(|(k, polygon)| NoFlyZone {
        id: format!("geofence.inclusions.holes[{k}]"),
        polygon,
        floor_m: None,
        ceiling_m: None,
        motion: Motion::default(),
    }));
    Ok((zones, Some(area)))
}

/// The part of the union of `rings` that holds `start` (else the first part), and its holes.
///
/// # Errors
/// `invalid_input` naming `geofence` when a part of the union is not a simple polygon.
fn union_holding(
    rings: &[Vec<Point>],
    start: &Point,
) -> Result<(Vec<Point>, Vec<Vec<Point>>), PlanError> {
    let polygons: Vec<geo::Polygon> = rings
        .iter()
        .map(|ring| {
            let coordinates: Vec<(f64, f64)> = ring.iter().map(|p| (p.x, p.y)).collect();
            geo::Polygon::new(geo::LineString::from(coordinates), Vec::new())
        })
        .collect();
    let ring_of = |line: &geo::LineString| -> Vec<Point> {
        line.coords().map(|c| Point::new(c.x, c.y)).collect()
    };
    let parts = geo::unary_union(&polygons);
    let mut chosen = None;
    for part in &parts.0 {
        let outer = ring_of(part.exterior());
        let holds_start = Polygon::new("geofence", &outer)?.contains(start);
        if holds_start || chosen.is_none() {
            chosen = Some((outer, part.interiors().iter().map(ring_of).collect()));
        }
        if holds_start {
            break;
        }
    }
    chosen.ok_or_else(|| PlanError::invalid("geofence", "its inclusion fences enclose no area"))
}
