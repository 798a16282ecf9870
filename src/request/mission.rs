//! A mission as a station (or a scenario file) sends it: a plan request plus the threats the
//! aircraft does not know about yet, in the request's frame; validated and converted here
//! into the core's sortie, and its report mapped back.

use crate::dynamic::mission::{MissionReport, Sortie, fly};
use crate::error::PlanError;
use crate::model::world::{Detection, Sighting};
use crate::request::{PlanRequest, Scenario};
use serde::{Deserialize, Serialize};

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

/// A mission made, once, into its plan's [`Scenario`] and its unknown threats and zones on
/// the same plane: what a simulation flies and its map draws.
#[derive(Debug, Clone)]
pub struct MissionScenario {
    /// The plan's scenario.
    pub scenario: Scenario,
    /// The threats and zones the aircraft does not know about yet, on the local plane.
    pub unknown_threats: Vec<Detection>,
}

impl Mission {
    /// The mission's scenario.
    ///
    /// # Errors
    /// As [`Scenario::new`], naming unknown threats' centres too.
    pub fn scenario(&self) -> Result<MissionScenario, PlanError> {
        let scenario = Scenario::new(&self.plan)?;
        let unknown_threats = match &scenario.geo {
            Some(geo) => geo.local_detections("unknown_threats", &self.unknown_threats)?,
            None => self.unknown_threats.clone(),
        };
        Ok(MissionScenario {
            scenario,
            unknown_threats,
        })
    }
}

impl MissionScenario {
    /// The core's sortie: the known world, the static problem and the unknown threats.
    ///
    /// # Errors
    /// As [`Scenario::problem`], and unknown threats' and zones' errors naming
    /// `unknown_threats[i]` (an id may repeat a known one's only for that same threat or
    /// zone).
    pub fn sortie(&self) -> Result<Sortie, PlanError> {
        let problem = self.scenario.problem()?;
        let known = &self.scenario.world;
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
        let request = &self.scenario.local;
        Ok(Sortie {
            known: known.clone(),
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
    mission.scenario()?.simulate()
}

impl MissionScenario {
    /// Flies the mission (see [`simulate`]), answered in its frame.
    ///
    /// # Errors
    /// As [`simulate`].
    pub fn simulate(&self) -> Result<MissionReport, PlanError> {
        let flown = self.simulate_local();
        self.scenario.answer(flown)
    }

    /// Flies the mission on the local plane.
    ///
    /// # Errors
    /// As [`simulate`].
    pub fn simulate_local(&self) -> Result<MissionReport, PlanError> {
        self.sortie()
            .and_then(|sortie| fly(&sortie, self.scenario.made()))
    }
}
