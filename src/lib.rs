//! uav-planner: route planning for unmanned aircraft around graded circular threats.
//!
//! The planning core: world model ([`world`]), geometry, the paper's improved A* ([`astar`])
//! and its grid baseline ([`grid_astar`]), route post-processing and flyability ([`route`]),
//! and the exact tangent-graph oracle ([`tangent`]), the potential field ([`apf`]), the hybrid
//! replanner ([`hybrid`]) and mission simulation ([`mission`]). None of it knows about HTTP:
//! the HTTP service (`service`, with its stores) is the default `service` feature, and
//! `--no-default-features` builds the core alone, without axum, tokio, redis, redb or utoipa.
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

pub mod apf;
pub mod astar;
pub mod connectivity;
pub mod error;
pub mod export;
pub mod frame;
pub mod geometry;
pub mod grid_astar;
pub mod hybrid;
pub mod mission;
pub mod path;
pub mod planner;
pub mod route;
pub mod search;
#[cfg(feature = "service")]
pub mod service;
pub mod smoothing;
pub mod svg;
pub mod tangent;
pub mod world;

pub use error::PlanError;
pub use geometry::Point;
pub use planner::{Algorithm, Plan, PlanRequest, plan};
pub use route::{Departure, Route, RouteMetrics, check_flyable};
pub use search::SearchLimits;
pub use tangent::shortest_lethal_free_length;
pub use world::{Bounds, Threat, Vehicle, World};
