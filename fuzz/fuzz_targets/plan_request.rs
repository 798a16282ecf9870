//! Arbitrary bytes as a plan request: decoding, validation and planning must refuse with a
//! domain error or return a route that passes the checks, never panic or hang.
#![no_main]

use libfuzzer_sys::fuzz_target;
use uav_planner::{PlanRequest, SearchLimits, plan};

fuzz_target!(|data: &[u8]| {
    let Ok(mut request) = serde_json::from_slice::<PlanRequest>(data) else {
        return;
    };
    // Keep each run short: the budget bounds every search.
    request.limits = SearchLimits {
        max_expansions: request.limits.max_expansions.min(20_000),
        timeout_ms: request.limits.timeout_ms.min(200),
    };
    if let Ok(planned) = plan(&request) {
        assert_eq!(planned.route.waypoints.first(), Some(&request.start));
        assert_eq!(planned.route.waypoints.last(), Some(&request.goal));
        if let Some(clearance) = planned.metrics.min_clearance_m {
            assert!(clearance >= -1e-6, "route enters a lethal circle");
        }
    }
});
