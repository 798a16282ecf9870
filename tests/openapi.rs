//! The committed OpenAPI document is the one the code generates.
// Drives the service (its router, binary or stores): needs the `service` feature.
#![cfg(feature = "service")]

#[test]
fn the_committed_openapi_document_matches_the_code() {
    let generated = serde_json::to_string_pretty(&uav_planner::service::openapi())
        .expect("the document serializes");
    let path = format!("{}/openapi/openapi.json", env!("CARGO_MANIFEST_DIR"));
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed.trim_end() == generated.trim_end(),
        "openapi/openapi.json is out of date; regenerate it with \
         `cargo run -- openapi > openapi/openapi.json`"
    );
}
