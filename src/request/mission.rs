//! A mission as a station (or a scenario file) sends it: a plan request plus the threats the
//! aircraft does not know about yet, in the request's frame; validated and converted here
//! into the core's sortie, and its report mapped back.

use crate::dynamic::mission::{MissionReport, Sortie, fly};
use crate::error::PlanError;
use crate::model::frame::GeoFrame;
use crate::model::world::{Detection, Sighting};
use crate::request::PlanRequest;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::time::Instant;

/// A mission: a plan request plus the threats and zones the aircraft does not know about yet.
/// Members it does not name (a scenario file's descriptive ones) are ignored when it is read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Mission {
    /// The plan fields: bounds, start, goal, vehicle, known threats, algorithm, …
    #[serde(flatten)]
    pub plan: PlanRequest,
    /// Threats revealed only when the aircraft comes within `Ru + r_max_m` of them, and
    /// no-fly zones (items with a `polygon`) revealed within `Ru` of them.
    #[serde(default)]
    pub unknown_threats: Vec<Detection>,
}

impl Mission {
    /// The mission on the local plane, with the geographic frame it was given in (`None`
    /// for `local`).
    ///
    /// # Errors
    /// As [`PlanRequest::localised`], naming unknown threats' centres too.
    pub fn localised(&self) -> Result<(Cow<'_, Mission>, Option<GeoFrame>), PlanError> {
        let (plan, Some(geo)) = self.plan.localised()? else {
            return Ok((Cow::Borrowed(self), None));
        };
        let local = Mission {
            plan: plan.into_owned(),
            unknown_threats: geo.local_detections("unknown_threats", &self.unknown_threats)?,
        };
        Ok((Cow::Owned(local), Some(geo)))
    }

    /// Validates a local mission into the core's sortie.
    ///
    /// # Errors
    /// As [`PlanRequest::validate`], and unknown threats' and zones' errors naming
    /// `unknown_threats[i]` (an id may repeat a known one's only for that same threat or
    /// zone).
    pub fn validate(&self) -> Result<Sortie, PlanError> {
        let request = &self.plan;
        let (known, problem) = request.validate()?;
        let unknown = known.sightings("unknown_threats", &self.unknown_threats)?;
        let other_than_known = |s: &Sighting| match s {
            Sighting::Threat(t) => known.all_threats().any(|k| k.id == t.id && k != t),
            Sighting::Zone(z) => known.all_no_fly().any(|k| k.id == z.id && k != z),
        };
        if let Some(s) = unknown.iter().find(|s| other_than_known(s)) {
            // The same one again is a re-report; another one under a known id is not.
            let i = self
                .unknown_threats
                .iter()
                .position(|d| d.id() == s.id())
                .unwrap_or_default();
            return Err(PlanError::invalid(
                format!("unknown_threats[{i}].id"),
                format!(
                    "repeats the id of a different known threat or zone ({})",
                    s.id()
                ),
            ));
        }
        Ok(Sortie {
            known,
            problem,
            unknown,
            algorithm: request.algorithm,
            apf: request.apf,
        })
    }
}

/// Simulates a mission; a `wgs84` one answers in longitude and latitude.
///
/// # Errors
/// Validation errors of the request or of the unknown threats, and a static route that cannot
/// be planned. Failures in flight are reported in [`MissionReport::outcome`] instead.
pub fn simulate(mission: &Mission) -> Result<MissionReport, PlanError> {
    let began = Instant::now();
    let (local, geo) = mission.localised()?;
    let flown = local.validate().and_then(|sortie| fly(&sortie, began));
    GeoFrame::answer(geo.as_ref(), flown)
}
