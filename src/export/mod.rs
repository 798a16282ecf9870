//! What a ground station reads besides JSON: GeoJSON and QGroundControl exports of routes and
//! missions, and SVG figures. Uses the request layer's bodies and everything below it.

pub mod formats;
pub mod svg;
