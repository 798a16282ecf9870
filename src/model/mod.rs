//! The world and its geometry: points and headings, bounds, threats and the vehicle, the
//! turn rules a waypoint route must meet, the path the aircraft flies along it (lines and
//! arcs), the safety gate and metrics, and the WGS84 tangent plane. The bottom layer: it uses
//! only the crate's error type.

pub mod certificate;
pub mod flyability;
pub mod frame;
pub mod geometry;
pub mod path;
pub mod polygon;
pub mod route;
pub mod traffic;
pub mod world;
