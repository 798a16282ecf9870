//! The HTTP resources, one module each: plans, replans, simulations, sessions, airspaces,
//! maps and operations. Each validates, hands the planning to the worker pool and records the
//! result in the session store; the planning itself is the core's.

mod airspaces;
mod health;
pub mod maps;
mod plan;
mod replan;
mod sessions;
mod simulate;
mod validate;

pub use airspaces::*;
pub use health::*;
pub use plan::*;
pub use replan::*;
pub use sessions::*;
pub use simulate::*;
pub use validate::*;
