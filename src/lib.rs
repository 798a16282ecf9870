//! uav-planner: route planning for unmanned aircraft around graded circular threats.
//!
//! The planning core: world model ([`world`]), geometry, the paper's improved A* ([`astar`])
//! and its grid baseline ([`grid_astar`]), route post-processing and flyability ([`route`]),
//! and the exact tangent-graph oracle ([`tangent`]). Nothing here knows about HTTP.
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
pub mod index;
pub mod mission;
pub mod path;
pub mod planner;
pub mod route;
pub mod search;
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
