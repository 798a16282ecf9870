//! uav-planner: route planning for unmanned aircraft around graded circular threats, after
//! the paper's hybrid of a heading-constrained ("improved") A* for the static route and an
//! artificial potential field for detours around threats sensed in flight.
//!
//! # Layers
//!
//! Each layer uses only itself and those below it (`tests/layers.rs` checks the imports):
//!
//! - [`model`]: geometry, the world (bounds, threats, vehicle), the turn rules, the path the
//!   aircraft flies along a route (lines and arcs), the safety gate every answer passes, the
//!   metrics, and the WGS84 tangent plane; [`error`] holds the core's error type.
//! - [`search`]: the static stage. A [`search::problem::RouteSearch`] (the improved A*, the
//!   grid baseline) finds waypoints for a [`Problem`]; [`search::plan::plan_route`] runs it
//!   under one budget and gates and measures its route. The tangent graph is the exact
//!   oracle and the heuristic.
//! - [`dynamic`]: the potential field and its turn-limited flight, the hybrid replanner
//!   ([`dynamic::hybrid::replan_route`]) and mission simulation ([`dynamic::mission::fly`]),
//!   on the local plane.
//! - [`request`]: the bodies a station sends ([`PlanRequest`], [`Mission`], [`PoseReport`]),
//!   with frames, limits and the algorithm choice, made once into a [`Scenario`] (the
//!   request on the local plane with its world); the entry points [`plan`], [`replan`] (of a
//!   scenario) and [`simulate`] answer in the station's frame.
//! - [`export`]: GeoJSON, QGroundControl plans and SVG figures.
//!
//! None of it knows about HTTP: the service (`service`, with its stores) is the default
//! `service` feature, and `--no-default-features` builds the core alone, without axum, tokio,
//! redis, redb or utoipa.
//!
//! # Planning from a request
//!
//! A station's body, as JSON, planned around a threat; the answer is what the aircraft flies:
//!
//! ```
//! use uav_planner::{PlanRequest, plan};
//!
//! let request: PlanRequest = serde_json::from_value(serde_json::json!({
//!     "bounds": { "min": [0.0, 0.0], "max": [60000.0, 40000.0] },
//!     "start": [5000.0, 20000.0],
//!     "goal": [55000.0, 20000.0],
//!     "vehicle": { "speed_mps": 50.0, "min_turn_radius_m": 2000.0,
//!                  "max_turn_angle_deg": 30.0, "step_m": 1000.0, "radar_range_m": 2000.0 },
//!     "threats": [{ "id": "sam", "center": [30000.0, 20000.0],
//!                   "r_min_m": 4000.0, "r_max_m": 7000.0 }]
//! }))?;
//! let planned = plan(&request)?;
//! // The flown path (lines and arcs) keeps out of the 6 km capture circle and ends at the goal.
//! assert!(planned.metrics.min_clearance_m.unwrap() >= 0.0);
//! assert_eq!(planned.route.waypoints.last(), Some(&request.goal));
//! assert!(planned.metrics.length_m > 50_000.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Using the core directly
//!
//! The same world built from core types, a static route planned with the improved A*, and
//! the hybrid's detour when the radar senses that threat in flight:
//!
//! ```
//! use std::time::Instant;
//! use uav_planner::dynamic::hybrid::{Pose, ReplanSettings, replan_route};
//! use uav_planner::model::world::Sighting;
//! use uav_planner::search::{astar::ImprovedAstar, plan::plan_route};
//! use uav_planner::{Bounds, Departure, Point, Problem, SearchLimits, Threat, Vehicle, World};
//!
//! let vehicle = Vehicle {
//!     speed_mps: 50.0, min_turn_radius_m: 2000.0, max_turn_angle_deg: 30.0,
//!     step_m: 1000.0, radar_range_m: 2000.0, safety_margin_m: 0.0, cruise_altitude_m: None,
//! };
//! let bounds = Bounds { min: Point::new(0.0, 0.0), max: Point::new(60_000.0, 40_000.0) };
//! let world = World::new(bounds, vehicle, Vec::new())?;
//! let limits = SearchLimits::new(100_000, 2000);
//! let problem = Problem {
//!     start: Point::new(5000.0, 20_000.0),
//!     // Heading east (a math angle), its first step turning at most one step's worth.
//!     departure: Departure::at_start(Some(0.0), world.vehicle.max_turn_per_step()),
//!     goal: Point::new(55_000.0, 20_000.0),
//!     exposure_weight: 0.0,
//!     limits: limits.from_now(),
//!     start_time_s: 0.0,
//!     time_slack_s: 0.0,
//! };
//! let planned = plan_route(&world, &problem, &ImprovedAstar, Instant::now())?;
//! assert_eq!(planned.route.waypoints.len(), 2, "nothing in the way: a straight line");
//!
//! let sam = Threat {
//!     id: "sam".into(), center: Point::new(30_000.0, 20_000.0),
//!     r_min_m: 4000.0, r_max_m: 7000.0, motion: Default::default(),
//! };
//! let pose = Pose { position: Point::new(15_000.0, 20_000.0), heading: Some(0.0),
//!                   turn_remaining_m: 0.0, time_s: 0.0 };
//! let settings = ReplanSettings { apf: Default::default(), exposure_weight: 0.0, limits };
//! let sensed = [Sighting::Threat(sam)];
//! let replanned = replan_route(&world, &planned.route.waypoints, &pose, &sensed, &settings)?;
//! assert!(replanned.detour.is_some() && replanned.changed);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod dynamic;
pub mod error;
pub mod export;
pub mod model;
pub mod request;
pub mod search;
#[cfg(feature = "service")]
pub mod service;

pub use error::PlanError;
pub use model::flyability::{Departure, check_flyable};
pub use model::geometry::Point;
pub use model::route::{Route, RouteMetrics};
pub use model::world::{Bounds, Detection, Motion, NoFlyZone, Threat, Vehicle, World};
pub use request::mission::{Mission, simulate};
pub use request::replan::{PoseReport, replan};
pub use request::{PlanRequest, Scenario, plan};
pub use search::bounded::SearchLimits;
pub use search::problem::{Algorithm, Plan, Problem};
pub use search::tangent::shortest_lethal_free_length;
