//! What the radar reveals in flight: threats and no-fly zones in one list (`detected_threats`
//! of a replan, `unknown_threats` of a mission), told apart by a zone's `polygon`; validated
//! into sightings that say when the aircraft senses them.

use super::motion::{first_reached, route_reaches};
use super::{Motion, NoFlyZone, SeenIds, Threat, Vehicle, World, Zone, check_threat};
use crate::error::PlanError;
use crate::model::geometry::{Point, segment_point_distance};
use crate::model::path::PathElement;
use serde::{Deserialize, Deserializer, Serialize};

/// A threat or a no-fly zone as given in a list of detections.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(untagged)]
pub enum Detection {
    /// A threat: `center`, `r_min_m`, `r_max_m`.
    Threat(Threat),
    /// A no-fly zone: `polygon`, `floor_m`, `ceiling_m`.
    Zone(NoFlyZone),
}

impl Detection {
    /// Its id.
    #[must_use]
    pub fn id(&self) -> &str {
        match self {
            Detection::Threat(t) => &t.id,
            Detection::Zone(z) => &z.id,
        }
    }
}

impl From<Threat> for Detection {
    fn from(threat: Threat) -> Self {
        Detection::Threat(threat)
    }
}

/// Every field a detection may have, read in one pass so that errors keep their path
/// (`detected_threats[0].center`), then sorted into a threat or a zone.
#[derive(Deserialize)]
struct DetectionFields {
    id: String,
    center: Option<Point>,
    r_min_m: Option<f64>,
    r_max_m: Option<f64>,
    #[serde(default, deserialize_with = "super::optional_ring")]
    polygon: Option<Vec<Point>>,
    floor_m: Option<f64>,
    ceiling_m: Option<f64>,
    #[serde(flatten)]
    motion: Motion,
}

impl<'de> Deserialize<'de> for Detection {
    /// A zone when it has a `polygon`, else a threat, each with its own errors (not an
    /// untagged enum's "matches no variant").
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let fields = DetectionFields::deserialize(deserializer)?;
        if let Some(polygon) = fields.polygon {
            return Ok(Detection::Zone(NoFlyZone {
                id: fields.id,
                polygon,
                floor_m: fields.floor_m,
                ceiling_m: fields.ceiling_m,
                motion: fields.motion,
            }));
        }
        Ok(Detection::Threat(Threat {
            id: fields.id,
            center: fields
                .center
                .ok_or_else(|| D::Error::missing_field("center"))?,
            r_min_m: fields
                .r_min_m
                .ok_or_else(|| D::Error::missing_field("r_min_m"))?,
            r_max_m: fields
                .r_max_m
                .ok_or_else(|| D::Error::missing_field("r_max_m"))?,
            motion: fields.motion,
        }))
    }
}

/// A validated detection. A zone that does not apply at the cruise altitude is none.
#[derive(Debug, Clone, PartialEq)]
pub enum Sighting {
    /// A threat, sensed within `Ru + r_max_m` of its centre.
    Threat(Threat),
    /// A no-fly zone, sensed within `Ru` of its polygon.
    Zone(Zone),
}

impl Sighting {
    /// Its id.
    #[must_use]
    pub fn id(&self) -> &str {
        match self {
            Sighting::Threat(t) => &t.id,
            Sighting::Zone(z) => &z.id,
        }
    }

    /// Whether an aircraft at `at` at time `t` with radar range `radar_range_m` senses it
    /// (as it is then).
    #[must_use]
    pub fn sensed_at(&self, at: &Point, t: f64, radar_range_m: f64) -> bool {
        match self {
            Sighting::Threat(threat) => threat.exposes(at, t, radar_range_m),
            Sighting::Zone(z) => {
                z.motion.active_at(t)
                    && z.polygon
                        .within(&(at - z.motion.offset_at(t)), radar_range_m)
            }
        }
    }

    /// How far along `element`, flown from `t_start` at `speed_mps`, it is first sensed, if
    /// it is: where the aircraft first comes within reach of it as it is then.
    #[must_use]
    pub fn first_sensed(
        &self,
        element: &PathElement,
        t_start: f64,
        speed_mps: f64,
        radar_range_m: f64,
    ) -> Option<f64> {
        match self {
            Sighting::Threat(t) => {
                let r = t.exposure_radius(radar_range_m);
                if t.motion.is_static() {
                    return element.first_entry(&t.center, r);
                }
                first_reached(element, t_start, speed_mps, &t.motion, |line| {
                    line.first_entry(&t.center, r)
                })
            }
            Sighting::Zone(z) => {
                if z.motion.is_static() {
                    return z.polygon.first_within(element, radar_range_m);
                }
                first_reached(element, t_start, speed_mps, &z.motion, |line| {
                    z.polygon.first_within(line, radar_range_m)
                })
            }
        }
    }

    /// Whether the polyline `route`, flown from `t0` by `vehicle`, comes within a threat's
    /// exposure circle or a zone's safety margin, as they are when it passes.
    #[must_use]
    pub fn touches_route(&self, route: &[Point], t0: f64, vehicle: &Vehicle) -> bool {
        let speed = vehicle.speed_mps;
        match self {
            Sighting::Threat(t) => {
                let r = t.exposure_radius(vehicle.radar_range_m);
                route_reaches(route, t0, speed, &t.motion, |a, b| {
                    segment_point_distance(a, b, &t.center) <= r
                })
            }
            Sighting::Zone(z) => route_reaches(route, t0, speed, &z.motion, |a, b| {
                let line = PathElement::Line { start: *a, end: *b };
                !z.polygon
                    .clear_of_path(std::slice::from_ref(&line), vehicle.safety_margin_m)
            }),
        }
    }
}

impl World {
    /// This world with `sightings` added, each replacing what it knew under the same id.
    ///
    /// # Errors
    /// As [`World::new`], for the threats.
    pub fn with_sightings<'s>(
        &self,
        sightings: impl IntoIterator<Item = &'s Sighting>,
    ) -> Result<World, PlanError> {
        let sightings: Vec<&Sighting> = sightings.into_iter().collect();
        let told = |id: &str| sightings.iter().any(|s| s.id() == id);
        let mut threats: Vec<Threat> = self
            .all_threats()
            .filter(|t| !told(&t.id))
            .cloned()
            .collect();
        let mut zones: Vec<Zone> = self
            .all_no_fly()
            .filter(|z| !told(&z.id))
            .cloned()
            .collect();
        for sighting in sightings {
            match sighting {
                Sighting::Threat(t) => threats.push(t.clone()),
                Sighting::Zone(z) => zones.push(z.clone()),
            }
        }
        let mut merged = self.rebuilt(self.vehicle, threats)?;
        merged.clear_zones();
        for zone in zones {
            merged.add_zone(zone);
        }
        Ok(merged)
    }

    /// Validates `detections` for this world's vehicle, errors naming `list[i]` (an id may
    /// not repeat within the list). Zones that do not apply at the cruise altitude drop out.
    ///
    /// # Errors
    /// `invalid_input` naming the detection's field, as for `threats` and `no_fly_zones`.
    pub fn sightings(
        &self,
        list: &str,
        detections: &[Detection],
    ) -> Result<Vec<Sighting>, PlanError> {
        let mut ids = SeenIds::new(list);
        let mut sightings = Vec::with_capacity(detections.len());
        for (i, detection) in detections.iter().enumerate() {
            ids.note(detection.id(), i)?;
            match detection {
                Detection::Threat(t) => {
                    check_threat(list, i, t)?;
                    sightings.push(Sighting::Threat(t.clone()));
                }
                Detection::Zone(zone) => {
                    let applied = self.applied_zone(&format!("{list}[{i}]"), zone)?;
                    sightings.extend(applied.map(Sighting::Zone));
                }
            }
        }
        Ok(sightings)
    }
}
