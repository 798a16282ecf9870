//! The planning core's error type: every way a plan request can be refused, as a value with a
//! stable machine-readable code. It knows nothing of HTTP; the service maps codes to statuses.

use crate::model::flyability::FlyabilityViolation;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Which search bound a planner ran into.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Budget {
    /// `limits.max_expansions` nodes were expanded.
    Expansions,
    /// `limits.timeout_ms` elapsed.
    Time,
}

impl std::fmt::Display for Budget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Budget::Expansions => "max_expansions",
            Budget::Time => "timeout_ms",
        })
    }
}

/// How a potential-field flight failed (its `code` is also its JSON name).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum ApfFailure {
    /// It stalled or oscillated far from the goal.
    LocalMinimum,
    /// It hovered near a goal it could not settle on (GNRON).
    GoalUnreachable,
    /// Its next step would have entered a lethal circle.
    LethalEntry,
    /// Its next step would have left the bounds.
    LeftBounds,
    /// It ran out of the request's steps (`limits.max_expansions`) or time.
    #[serde(rename = "search_budget_exceeded")]
    OverBudget,
    /// A replan's detour only: the field reached the rejoin point B, but no turn-limited
    /// join from there onto the old route passed the safety gate.
    NoRejoin,
}

impl ApfFailure {
    /// The stable machine-readable code.
    #[must_use]
    pub fn code(self) -> &'static str {
        match self {
            ApfFailure::LocalMinimum => "local_minimum",
            ApfFailure::GoalUnreachable => "goal_unreachable",
            ApfFailure::LethalEntry => "lethal_entry",
            ApfFailure::LeftBounds => "left_bounds",
            ApfFailure::OverBudget => "search_budget_exceeded",
            ApfFailure::NoRejoin => "no_rejoin",
        }
    }
}

/// Why a plan could not be produced.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    /// A field is missing, malformed, non-finite or out of its domain.
    #[error("invalid {field}: {reason}")]
    InvalidInput {
        /// The field's path in the request, e.g. `vehicle.step_m` or `threats[2].r_min_m`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The start or the goal lies outside the bounds.
    #[error("{field} ({x}, {y}) is outside the bounds")]
    OutOfBounds {
        /// `start` or `goal`.
        field: &'static str,
        /// East coordinate, metres (the longitude for a `wgs84` request).
        x: f64,
        /// North coordinate, metres (the latitude for a `wgs84` request).
        y: f64,
    },
    /// The start or goal lies outside the operating area, or nearer its edge than the
    /// safety margin.
    #[error(
        "{field} ({x}, {y}) is outside the operating area or within the safety margin of its edge"
    )]
    OutOfOperatingArea {
        /// `start` or `goal`.
        field: &'static str,
        /// East coordinate, metres (the longitude for a `wgs84` request).
        x: f64,
        /// North coordinate, metres (the latitude for a `wgs84` request).
        y: f64,
    },
    /// The start lies inside a no-fly zone or within the safety margin of it.
    #[error("start is inside no-fly zone {zone_id} or within the safety margin of it")]
    StartInZone {
        /// The zone's id.
        zone_id: String,
    },
    /// The goal lies inside a no-fly zone or within the safety margin of it.
    #[error("goal is inside no-fly zone {zone_id} or within the safety margin of it")]
    GoalInZone {
        /// The zone's id.
        zone_id: String,
    },
    /// The start lies inside a threat's lethal circle.
    #[error("start is inside the lethal circle of threat {threat_id}")]
    StartInThreat {
        /// The threat's id.
        threat_id: String,
    },
    /// The goal lies inside a threat's lethal circle.
    #[error("goal is inside the lethal circle of threat {threat_id}")]
    GoalInThreat {
        /// The threat's id.
        threat_id: String,
    },
    /// A replan's pose lies inside (or within the safety margin of) a lethal circle.
    #[error("the pose is inside the lethal circle of threat {threat_id}")]
    PoseInThreat {
        /// The threat's id.
        threat_id: String,
    },
    /// A replan's pose lies inside (or within the safety margin of) a no-fly zone.
    #[error("the pose is inside no-fly zone {zone_id}")]
    PoseInZone {
        /// The zone's id.
        zone_id: String,
    },
    /// The vehicle turns so little per planning step that the heading lattice (and every
    /// turning manoeuvre on it) would need more headings or steps than any request may use.
    #[error(
        "the vehicle turns {per_step_deg:.2e}° per planning step (min(max_turn_angle_deg, 2·atan(step_m / 2·min_turn_radius_m))); at least {limit_deg}° is needed: use a longer step_m or a smaller min_turn_radius_m"
    )]
    TurnResolutionTooFine {
        /// The heading change per step, degrees.
        per_step_deg: f64,
        /// The smallest admitted, degrees.
        limit_deg: f64,
    },
    /// The lattice of the bounds at the planning step is too large to search.
    #[error("bounds area / step² is {} cells; at most {limit:.0} are admitted", cell_count(*.cells))]
    SearchSpaceTooLarge {
        /// The lattice cells (infinite when the count overflows).
        cells: f64,
        /// The largest admitted.
        limit: f64,
    },
    /// No flyable lethal-free route exists (or none was found in the whole search space).
    #[error("no route: {reason}")]
    NoRoute {
        /// Why the planner concluded that.
        reason: NoRouteReason,
    },
    /// The search hit a bound before it found a route.
    #[error(
        "search budget exceeded: {limit} reached after {expanded_nodes} expansions in {elapsed_ms:.1} ms"
    )]
    SearchBudgetExceeded {
        /// The bound that stopped the search.
        limit: Budget,
        /// Nodes expanded before stopping.
        expanded_nodes: usize,
        /// Wall time spent, milliseconds.
        elapsed_ms: f64,
    },
    /// A pure potential-field run failed; what it flew is returned, never as a route.
    #[error("potential field failed: {} after {} points", failure.code(), partial_route.len())]
    Apf {
        /// How it failed.
        failure: ApfFailure,
        /// The trajectory flown up to the failure.
        partial_route: Vec<crate::model::geometry::Point>,
    },
}

/// Why a planner answered `no_route`.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum NoRouteReason {
    /// The coarse reachability check found the goal walled off by lethal circles.
    #[error("lethal circles wall the goal off from the start")]
    WalledOff,
    /// The search expanded its whole space at this step length without a route.
    #[error("no flyable lethal-free route at this step length ({expanded_nodes} nodes expanded)")]
    Exhausted {
        /// Nodes expanded.
        expanded_nodes: usize,
    },
    /// The route a planner found failed the safety gate.
    #[error("the {planner} route is refused by the safety gate: {why}")]
    Refused {
        /// The planner's name (`astar`, `grid_astar`, `apf`).
        planner: &'static str,
        /// What the gate found.
        why: Unsafe,
    },
    /// A replan: nothing that passes the safety gate can be flown from the pose.
    #[error("nothing safe can be flown from the pose: {0}")]
    NothingSafeFromPose(Unsafe),
}

/// Why a route failed the safety gate.
#[derive(Debug, Clone, PartialEq)]
pub enum Unsafe {
    /// Its corners cannot be flown at the minimum turn radius.
    Unflyable(FlyabilityViolation),
    /// Its flown path comes closer to a lethal circle than the safety margin.
    EntersThreat {
        /// The threat's id.
        threat_id: String,
        /// The path's clearance from its lethal circle, metres (negative inside).
        clearance_m: f64,
    },
    /// Its flown path leaves the bounds (their true shape) or the operating area.
    LeavesBounds,
    /// Its flown path enters a no-fly zone or comes nearer than the safety margin.
    EntersZone {
        /// The zone's id.
        zone_id: String,
    },
    /// Its flown path, at the times it is flown, comes nearer than the safety margin to a
    /// moving or windowed threat's lethal circle or zone as it is then.
    MeetsInTime {
        /// The threat's or zone's id.
        id: String,
        /// When, seconds.
        time_s: f64,
        /// Where the aircraft is then (on the local plane, or `[lon, lat]` in an answer to a
        /// `wgs84` request).
        position: crate::model::geometry::Point,
    },
    /// It does not end at the goal.
    MissesGoal,
}

impl std::fmt::Display for Unsafe {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Unsafe::Unflyable(violation) => write!(f, "not flyable: {violation}"),
            Unsafe::EntersThreat {
                threat_id,
                clearance_m,
            } => write!(
                f,
                "its flown path comes {clearance_m:.1} m from the lethal circle of threat {threat_id}, inside the safety margin"
            ),
            Unsafe::LeavesBounds => {
                f.write_str("its flown path leaves the bounds or the operating area")
            }
            Unsafe::EntersZone { zone_id } => write!(
                f,
                "its flown path enters no-fly zone {zone_id} or its safety margin"
            ),
            Unsafe::MeetsInTime {
                id,
                time_s,
                position,
            } => write!(
                f,
                "its flown path meets {id} at t = {time_s:.1} s, at [{}, {}]: inside its lethal circle or zone (or the safety margin) as it is then",
                trimmed(position.x),
                trimmed(position.y)
            ),
            Unsafe::MissesGoal => f.write_str("it does not end at the goal"),
        }
    }
}

/// A coordinate to seven decimals (a centimetre in degrees), trailing zeros dropped.
fn trimmed(value: f64) -> String {
    let text = format!("{value:.7}");
    text.trim_end_matches('0').trim_end_matches('.').to_owned()
}

/// A cell count as a whole number, or in words when it overflowed.
fn cell_count(cells: f64) -> String {
    if cells.is_finite() {
        format!("{cells:.0}")
    } else {
        "more than can be counted".to_owned()
    }
}

impl PlanError {
    /// The moving threat or zone a refused route met: its id, when and where.
    #[must_use]
    pub fn blocked_by(&self) -> Option<(&str, f64, crate::model::geometry::Point)> {
        match self {
            PlanError::NoRoute {
                reason:
                    NoRouteReason::Refused {
                        why:
                            Unsafe::MeetsInTime {
                                id,
                                time_s,
                                position,
                            },
                        ..
                    }
                    | NoRouteReason::NothingSafeFromPose(Unsafe::MeetsInTime {
                        id,
                        time_s,
                        position,
                    }),
            } => Some((id, *time_s, *position)),
            _ => None,
        }
    }

    /// The stable machine-readable code of this error (listed with the errors under "The
    /// service" in the README; the service maps each to an HTTP status).
    #[must_use]
    pub fn code(&self) -> &'static str {
        match self {
            PlanError::InvalidInput { .. } => "invalid_input",
            PlanError::OutOfBounds { .. } => "out_of_bounds",
            PlanError::OutOfOperatingArea { .. } => "out_of_operating_area",
            PlanError::StartInZone { .. } => "start_in_zone",
            PlanError::GoalInZone { .. } => "goal_in_zone",
            PlanError::StartInThreat { .. } => "start_in_threat",
            PlanError::GoalInThreat { .. } => "goal_in_threat",
            PlanError::PoseInThreat { .. } => "pose_in_threat",
            PlanError::PoseInZone { .. } => "pose_in_zone",
            PlanError::TurnResolutionTooFine { .. } => "turn_resolution_too_fine",
            PlanError::SearchSpaceTooLarge { .. } => "search_space_too_large",
            PlanError::NoRoute { .. } => "no_route",
            PlanError::SearchBudgetExceeded { .. } => "search_budget_exceeded",
            PlanError::Apf { failure, .. } => failure.code(),
        }
    }

    pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        PlanError::InvalidInput {
            field: field.into(),
            reason: reason.into(),
        }
    }
}
