//! The static planning entry point: validates a plan request, refuses hopeless ones early,
//! runs the chosen algorithm, and checks and measures the route before returning it.

use crate::dynamic::apf::{ApfParams, Field, Flight, FlightEnd};
use crate::error::ApfFailure;
use crate::error::{Budget, PlanError};
use crate::model::frame::{Frame, GeoFrame, Positions};
use crate::model::geometry::{Point, heading_deg_to_angle};
use crate::model::route::{Departure, Route, RouteMetrics, Unsafe, measure};
use crate::model::world::{Bounds, MAX_LATTICE_CELLS, Threat, Vehicle, World};
use crate::search::astar::plan_improved;
use crate::search::bounded::{SearchFailure, SearchLimits};
use crate::search::connectivity::may_reach;
use crate::search::grid_astar::plan_grid;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::time::Instant;

/// Which static planner to run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Algorithm {
    /// The paper's heading-constrained (improved) A*.
    #[default]
    Astar,
    /// Classic 8-neighbour grid A*, for comparison.
    GridAstar,
    /// Pure artificial potential field from start to goal, for comparison.
    Apf,
}

impl Algorithm {
    /// The algorithm's name as it appears in requests.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Astar => "astar",
            Algorithm::GridAstar => "grid_astar",
            Algorithm::Apf => "apf",
        }
    }
}

/// Expansions of the first, short search attempt (see [`plan_in`]).
const QUICK_EXPANSIONS: usize = 4096;

fn default_exposure_weight() -> f64 {
    1.0
}

/// A request for a static route. Extra fields (as in the scenario files) are ignored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct PlanRequest {
    /// Map rectangle.
    pub bounds: Bounds,
    /// Start position: `[x, y]` metres, or `[lon, lat]` degrees with `wgs84`.
    #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
    pub start: Point,
    /// Heading at the start, degrees clockwise from (true) north; free when absent.
    #[serde(default)]
    pub start_heading_deg: Option<f64>,
    /// Goal position: `[x, y]` metres, or `[lon, lat]` degrees with `wgs84`.
    #[cfg_attr(feature = "service", schema(value_type = Vec<f64>, min_items = 2, max_items = 2))]
    pub goal: Point,
    /// Vehicle limits.
    pub vehicle: Vehicle,
    /// Known threats.
    #[serde(default)]
    pub threats: Vec<Threat>,
    /// Planner to run.
    #[serde(default)]
    pub algorithm: Algorithm,
    /// Extra cost per metre flown inside exposure bands (0: shortest lethal-free route).
    #[serde(default = "default_exposure_weight")]
    #[cfg_attr(feature = "service", schema(minimum = 0.0, default = 1.0))]
    pub exposure_weight: f64,
    /// Search bounds.
    #[serde(default)]
    pub limits: SearchLimits,
    /// Potential-field gains (pure APF runs and replanning detours).
    #[serde(default)]
    pub apf: ApfParams,
    /// How positions are given: `local` `[x, y]` metres, or `wgs84` `[lon, lat]` degrees
    /// (answers come back in the same frame).
    #[serde(default)]
    pub frame: Frame,
    /// With `wgs84`: the tangent plane's origin `[lon, lat]`; the start when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = Option<Vec<f64>>, min_items = 2, max_items = 2))]
    pub origin: Option<Point>,
}

/// A validated planning problem in internal units (math angles in radians).
#[derive(Debug, Clone, Copy)]
pub struct Problem {
    /// Start position.
    pub start: Point,
    /// Start heading and the turn allowed onto the first leg.
    pub departure: Departure,
    /// Goal position.
    pub goal: Point,
    /// Extra cost per metre of exposure.
    pub exposure_weight: f64,
    /// Search bounds.
    pub limits: SearchLimits,
}

/// A planned route with its metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Plan {
    /// The planner that produced it.
    pub algorithm: Algorithm,
    /// The route.
    pub route: Route,
    /// Its metrics.
    pub metrics: RouteMetrics,
}

impl PlanRequest {
    /// The request on the local plane, with the geographic frame it was given in (`None`
    /// for `local`): every planner works on the former.
    ///
    /// # Errors
    /// `invalid_input` naming a position that is not a longitude and latitude within range
    /// of the origin, or an `origin` given with the `local` frame.
    pub fn localised(&self) -> Result<(Cow<'_, PlanRequest>, Option<GeoFrame>), PlanError> {
        let Some(geo) = self.geo_frame()? else {
            return Ok((Cow::Borrowed(self), None));
        };
        let start = geo.to_local("start", self.start)?;
        let start_heading_deg = self.start_heading_deg.map(|h| {
            if h.is_finite() {
                geo.heading_to_local(start, h)
            } else {
                h
            }
        });
        let local = PlanRequest {
            bounds: geo.local_bounds(&self.bounds)?,
            start,
            start_heading_deg,
            goal: geo.to_local("goal", self.goal)?,
            threats: geo.local_threats("threats", &self.threats)?,
            frame: Frame::Local,
            origin: None,
            ..self.clone()
        };
        Ok((Cow::Owned(local), Some(geo)))
    }

    /// The bounds the planners work in: as given in the `local` frame, the largest east-north
    /// rectangle inside the longitude-latitude box in `wgs84`.
    ///
    /// # Errors
    /// As [`PlanRequest::localised`], for the origin and the bounds.
    pub fn planning_bounds(&self) -> Result<Bounds, PlanError> {
        match self.geo_frame()? {
            Some(geo) => geo.local_bounds(&self.bounds),
            None => Ok(self.bounds),
        }
    }

    /// The tangent plane of a `wgs84` request, at its origin (the start when absent).
    fn geo_frame(&self) -> Result<Option<GeoFrame>, PlanError> {
        match (self.frame, self.origin) {
            (Frame::Local, None) => Ok(None),
            (Frame::Local, Some(_)) => Err(PlanError::invalid(
                "origin",
                "applies only with `frame: \"wgs84\"`",
            )),
            (Frame::Wgs84, Some(origin)) => GeoFrame::new("origin", origin).map(Some),
            (Frame::Wgs84, None) => GeoFrame::new("start", self.start).map(Some),
        }
    }

    /// Validates the request into a world and a problem.
    ///
    /// # Errors
    /// The first validation failure, naming the field.
    pub fn validate(&self) -> Result<(World, Problem), PlanError> {
        let world = World::new(self.bounds, self.vehicle, self.threats.clone())?;
        world.vehicle.check_work(&world.bounds, MAX_LATTICE_CELLS)?;
        let max_start_turn = world.vehicle.max_turn_per_step();
        world.check_endpoint("start", &self.start)?;
        world.check_endpoint("goal", &self.goal)?;
        if self.start == self.goal {
            return Err(PlanError::invalid("goal", "must differ from the start"));
        }
        let start_angle = match self.start_heading_deg {
            Some(h) if !h.is_finite() => {
                return Err(PlanError::invalid(
                    "start_heading_deg",
                    "must be a finite number",
                ));
            }
            Some(h) => Some(heading_deg_to_angle(h)),
            None => None,
        };
        if !self.exposure_weight.is_finite() || self.exposure_weight < 0.0 {
            return Err(PlanError::invalid(
                "exposure_weight",
                "must be a finite number >= 0",
            ));
        }
        if self.limits.max_expansions == 0 {
            return Err(PlanError::invalid(
                "limits.max_expansions",
                "must be at least 1",
            ));
        }
        self.apf.validate()?;
        if self.limits.timeout_ms == 0 {
            return Err(PlanError::invalid(
                "limits.timeout_ms",
                "must be at least 1",
            ));
        }
        Ok((
            world,
            Problem {
                start: self.start,
                // The path begins at the start; its first step may turn one step's worth.
                departure: Departure::at_start(start_angle, max_start_turn),
                goal: self.goal,
                exposure_weight: self.exposure_weight,
                limits: self.limits.from_now(),
            },
        ))
    }
}

/// Plans a static route.
///
/// # Errors
/// Validation errors, `no_route` (proved unreachable, or the search space exhausted),
/// `search_budget_exceeded`.
pub fn plan(request: &PlanRequest) -> Result<Plan, PlanError> {
    let (local, geo) = request.localised()?;
    GeoFrame::answer(geo.as_ref(), plan_local(&local))
}

fn plan_local(request: &PlanRequest) -> Result<Plan, PlanError> {
    let began = Instant::now();
    let (world, problem) = request.validate()?;
    let search = match request.algorithm {
        Algorithm::Apf => return plan_apf(&world, &problem, &request.apf, began),
        Algorithm::Astar => SearchAlgorithm::Astar,
        Algorithm::GridAstar => SearchAlgorithm::GridAstar,
    };
    plan_in(&world, &problem, search, began)
}

/// The search-based planners.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SearchAlgorithm {
    /// The improved A*.
    Astar,
    /// The grid baseline.
    GridAstar,
}

impl From<SearchAlgorithm> for Algorithm {
    fn from(algorithm: SearchAlgorithm) -> Self {
        match algorithm {
            SearchAlgorithm::Astar => Algorithm::Astar,
            SearchAlgorithm::GridAstar => Algorithm::GridAstar,
        }
    }
}

/// Flies the pure potential field from start to goal over the known threats.
///
/// # Errors
/// [`PlanError::Apf`] with the trajectory flown when the field fails.
pub fn plan_apf(
    world: &World,
    problem: &Problem,
    params: &ApfParams,
    began: Instant,
) -> Result<Plan, PlanError> {
    let field = Field::new(
        world.zones.clone(),
        problem.goal,
        *params,
        &world.vehicle,
        false,
    );
    let mut flight = Flight::new(
        problem.start,
        problem.departure,
        &world.vehicle,
        world.bounds,
        &problem.goal,
    )
    .within(&problem.limits);
    match flight.run(&field) {
        FlightEnd::Arrived => {
            let steps = flight.trajectory.len() - 1;
            let route = Route::gated(
                world,
                flight.trajectory.clone(),
                problem.departure.angle,
                &problem.goal,
            )
            .map_err(|unsafe_route| match unsafe_route {
                Unsafe::EntersThreat { .. } => PlanError::Apf {
                    failure: ApfFailure::LethalEntry,
                    partial_route: flight.trajectory.clone(),
                },
                Unsafe::LeavesBounds => PlanError::Apf {
                    failure: ApfFailure::LeftBounds,
                    partial_route: flight.trajectory.clone(),
                },
                other => refused(Algorithm::Apf, &other),
            })?;
            let planning_ms = began.elapsed().as_secs_f64() * 1000.0;
            let metrics = measure(world, &route, problem.departure.angle, steps, planning_ms);
            Ok(Plan {
                algorithm: Algorithm::Apf,
                route,
                metrics,
            })
        }
        FlightEnd::Failed(failure) => Err(PlanError::Apf {
            failure,
            partial_route: flight.trajectory,
        }),
    }
}

/// The refusal of a route that failed the safety gate.
fn refused(algorithm: Algorithm, unsafe_route: &Unsafe) -> PlanError {
    PlanError::NoRoute {
        reason: format!(
            "the {} route is refused by the safety gate: {unsafe_route}",
            algorithm.name()
        ),
    }
}

/// Plans with a search algorithm in an already validated world; `began` is when the caller's
/// clock started.
///
/// # Errors
/// As [`plan`], less validation.
pub fn plan_in(
    world: &World,
    problem: &Problem,
    algorithm: SearchAlgorithm,
    began: Instant,
) -> Result<Plan, PlanError> {
    // One deadline and one expansion budget for every search this plan runs.
    let limits = problem.limits.from_now();
    let search = |limits: SearchLimits| {
        let problem = Problem { limits, ..*problem };
        match algorithm {
            SearchAlgorithm::Astar => plan_improved(world, &problem),
            SearchAlgorithm::GridAstar => plan_grid(world, &problem),
        }
    };
    // Easy problems finish within a short first search; only a search that runs long pays
    // for the reachability check, which then refuses a walled-off goal before the budget burns.
    let first = SearchLimits {
        max_expansions: limits.max_expansions.min(QUICK_EXPANSIONS),
        ..limits
    };
    let searched = match search(first) {
        Err(SearchFailure::OverBudget {
            limit: Budget::Expansions,
            expanded,
            ..
        }) if first.max_expansions < limits.max_expansions => {
            if !may_reach(world, &problem.start, &problem.goal) {
                return Err(PlanError::NoRoute {
                    reason: "lethal circles wall the goal off from the start".into(),
                });
            }
            search(limits.less(expanded)).map(|(route, more)| (route, more + expanded))
        }
        other => other,
    };
    let (waypoints, expanded) = searched.map_err(|failure| match failure {
        SearchFailure::Exhausted { expanded } => PlanError::NoRoute {
            reason: format!(
                "no flyable lethal-free route at this step length ({expanded} nodes expanded)"
            ),
        },
        SearchFailure::OverBudget {
            limit, expanded, ..
        } => PlanError::SearchBudgetExceeded {
            limit,
            expanded_nodes: expanded,
            // The request's time, not the last search's.
            elapsed_ms: began.elapsed().as_secs_f64() * 1000.0,
        },
    })?;
    let route = Route::gated(world, waypoints, problem.departure.angle, &problem.goal)
        .map_err(|unsafe_route| refused(algorithm.into(), &unsafe_route))?;
    let planning_ms = began.elapsed().as_secs_f64() * 1000.0;
    let metrics = measure(
        world,
        &route,
        problem.departure.angle,
        expanded,
        planning_ms,
    );
    Ok(Plan {
        algorithm: algorithm.into(),
        route,
        metrics,
    })
}

impl Positions for Plan {
    fn map_positions(&mut self, f: &impl Fn(Point) -> Point) {
        self.route.map_positions(f);
    }
}
