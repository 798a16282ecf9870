//! Static planning with a route search: one deadline and expansion budget for the whole
//! request, a short first attempt, the reachability check only when that is not enough, then
//! the safety gate and the metrics on the flown path.

use crate::error::{Budget, NoRouteReason, PlanError, Unsafe};
use crate::model::geometry::Point;
use crate::model::route::{Route, RouteMetrics, SearchStats, measure};
use crate::model::world::World;
use crate::search::astar::ImprovedAstar;
use crate::search::bounded::{SearchFailure, SearchLimits};
use crate::search::connectivity::{may_reach, surely_reaches};
use crate::search::grid_astar::GridAstar;
use crate::search::problem::{Algorithm, Plan, Problem, RouteSearch};
use std::time::Instant;

/// Expansions of the first, short search attempt (see [`plan_route`]).
const QUICK_EXPANSIONS: usize = 4096;

/// The route search of a lattice planner; `None` for the potential field, which flies
/// instead of searching (`crate::dynamic::apf::plan_field`).
#[must_use]
pub fn route_search(algorithm: Algorithm) -> Option<&'static dyn RouteSearch> {
    match algorithm {
        Algorithm::Astar => Some(&ImprovedAstar),
        Algorithm::GridAstar => Some(&GridAstar),
        Algorithm::Apf => None,
    }
}

/// Plans with `search` in an already validated world; `began` is when the caller's clock
/// started (the answer's `planning_ms` and a budget refusal's `elapsed_ms` count from it).
///
/// # Errors
/// `no_route` (walled off, the search space exhausted, or the route refused by the safety
/// gate) and `search_budget_exceeded`.
pub fn plan_route(
    world: &World,
    problem: &Problem,
    search: &dyn RouteSearch,
    began: Instant,
) -> Result<Plan, PlanError> {
    // One deadline and one expansion budget for every search this plan runs.
    let problem = &Problem {
        limits: problem.limits.from_now(),
        ..*problem
    };
    // A lattice corner cuts a few metres off the polyline: a quarter step's time covers
    // many of them.
    let mut slack = world.vehicle.step_m / (4.0 * world.vehicle.speed_mps);
    let mut expanded_before = 0;
    let mut attempt = 0;
    loop {
        let timed = Problem {
            limits: problem.limits.less(expanded_before),
            time_slack_s: slack,
            ..*problem
        };
        let (waypoints, expanded) = search_within_budget(world, &timed, search, began)?;
        let expanded = expanded + expanded_before;
        let gated = Route::gated(
            world,
            waypoints,
            problem.departure.angle,
            &problem.goal,
            problem.start_time_s,
        );
        let route = match gated {
            Ok(route) => route,
            // The search timed its polyline, the gate the flown arcs: a moving threat met
            // in between is kept further away on a new search.
            Err(Unsafe::MeetsInTime { .. })
                if attempt < TIME_SLACK_RETRIES && !problem.limits.past_deadline() =>
            {
                attempt += 1;
                slack *= 4.0;
                expanded_before = expanded;
                continue;
            }
            Err(why) => {
                return Err(PlanError::NoRoute {
                    reason: NoRouteReason::Refused {
                        planner: search.algorithm().name(),
                        why,
                    },
                });
            }
        };
        let metrics = RouteMetrics::new(
            measure(world, &route, problem.departure.angle),
            SearchStats::since(began, expanded),
        );
        return Ok(Plan {
            algorithm: search.algorithm(),
            route,
            metrics,
        });
    }
}

/// Searches a route gated for a moving threat met between the search's times and the
/// flown path's are searched again this many times, the time slack four times wider each.
const TIME_SLACK_RETRIES: usize = 2;

/// One search under the request's budget: a short first attempt, the reachability check only
/// when that is not enough, then the rest of the budget. Returns the waypoints and the
/// expansions.
fn search_within_budget(
    world: &World,
    problem: &Problem,
    search: &dyn RouteSearch,
    began: Instant,
) -> Result<(Vec<Point>, usize), PlanError> {
    let limits = problem.limits;
    let run = |limits: SearchLimits| search.search(world, &Problem { limits, ..*problem });
    // Easy problems finish within a short first search; only a search that runs long pays
    // for the reachability check, which then refuses a walled-off goal before the budget burns.
    // Where a glance says the goal is reachable, the check cannot refuse: one search has it
    // all (among other aircraft, a first search cut short is most of the work thrown away).
    let first = if surely_reaches(world, &problem.start, &problem.goal) {
        limits
    } else {
        SearchLimits {
            max_expansions: limits.max_expansions.min(QUICK_EXPANSIONS),
            ..limits
        }
    };
    let searched = match run(first) {
        Err(SearchFailure::OverBudget {
            limit: Budget::Expansions,
            expanded,
            ..
        }) if first.max_expansions < limits.max_expansions => {
            if !may_reach(world, &problem.start, &problem.goal) {
                return Err(PlanError::NoRoute {
                    reason: NoRouteReason::WalledOff,
                });
            }
            run(limits.less(expanded)).map(|(route, more)| (route, more + expanded))
        }
        other => other,
    };
    let (waypoints, expanded) = searched.map_err(|failure| match failure {
        SearchFailure::Exhausted { expanded } => PlanError::NoRoute {
            reason: NoRouteReason::Exhausted {
                expanded_nodes: expanded,
            },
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
    Ok((waypoints, expanded))
}
