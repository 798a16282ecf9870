//! uav-planner: route planning for unmanned aircraft around graded circular threats.
//!
//! The planning core is four layers, each using only those below it: the world and its
//! geometry ([`model`]), the static searches ([`search`]: the paper's improved A*, the grid
//! baseline, the exact tangent-graph oracle), the dynamic stage ([`dynamic`]: the potential
//! field, the hybrid replanner, mission simulation), and the request bodies a station sends
//! ([`request`]), converted once into the core's problem; [`export`] writes GeoJSON,
//! QGroundControl plans and SVG figures. None of it knows about HTTP: the service (`service`,
//! with its stores) is the default `service` feature, and `--no-default-features` builds the
//! core alone, without axum, tokio, redis, redb or utoipa.
//!
//! Planning a route around a threat, and reading what the aircraft will fly:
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
pub use model::world::{Bounds, Threat, Vehicle, World};
pub use request::mission::{Mission, simulate};
pub use request::replan::{PoseReport, replan};
pub use request::{PlanRequest, plan};
pub use search::bounded::SearchLimits;
pub use search::problem::{Algorithm, Plan, Problem};
pub use search::tangent::shortest_lethal_free_length;
