//! What every static planner shares: the problem it solves (a start pose, a goal, the
//! exposure weight and the search bounds, in a validated world), the names of the planners,
//! the plan they answer, and the contract of a route search ([`RouteSearch`]).

use crate::model::flyability::Departure;
use crate::model::frame::Positions;
use crate::model::geometry::Point;
use crate::model::route::{Route, RouteMetrics};
use crate::model::world::World;
use crate::search::bounded::{SearchFailure, SearchLimits};
use serde::{Deserialize, Serialize};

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
    /// Mission time at the start, seconds: the route's times count on from it (0 for a
    /// plan, the pose's time for a replan).
    pub start_time_s: f64,
    /// How far the search's times may be from those of the flown path it leads to, seconds
    /// (it times its polyline, the aircraft flies arcs): moving threats and zones are kept
    /// their drift over this much further away. Set by [`crate::search::plan::plan_route`].
    pub time_slack_s: f64,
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

impl Positions for Plan {
    fn map_positions(&mut self, f: &impl Fn(Point) -> Point) {
        self.route.map_positions(f);
    }
}

/// A search for a route on a lattice: given a validated world and problem, the waypoints of
/// a lethal-free polyline from the start to the goal that the flyability repair could make
/// flyable, and the nodes it expanded. It must stop within `problem.limits` and say why
/// (`SearchFailure`). [`crate::search::plan::plan_route`] runs it under the request's budget
/// and puts its answer through the safety gate; a new lattice planner implements this.
pub trait RouteSearch: Sync {
    /// The planner's name in requests and answers.
    fn algorithm(&self) -> Algorithm;

    /// Searches `world` for `problem`'s route.
    ///
    /// # Errors
    /// `Exhausted` when the search space holds no route, `OverBudget` at a bound.
    fn search(
        &self,
        world: &World,
        problem: &Problem,
    ) -> Result<(Vec<Point>, usize), SearchFailure>;
}
