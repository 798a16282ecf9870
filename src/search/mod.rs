//! The static stage: searches that find a flyable lethal-free route for a planning problem
//! (the paper's improved A* and the grid baseline, on one bounded generic A*), the exact
//! tangent-graph oracle and heuristic, coarse reachability, the smoother, and the pipeline
//! that runs a search under a request's budget ([`plan`]). Uses the model only.

pub mod astar;
pub mod bounded;
pub mod connectivity;
pub mod grid_astar;
pub mod guide;
pub mod plan;
pub mod problem;
pub mod smoothing;
pub mod tangent;
