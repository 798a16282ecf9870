//! Bearer-token authentication: guarded `/v1` routes, open health checks, sessions visible
//! only to the token that created them.
// Drives the service (its router, binary or stores): needs the `service` feature.
#![cfg(feature = "service")]

mod common;

use reqwest::{Client, StatusCode};
use serde_json::{Value, json};
use std::sync::Arc;
use std::time::Duration;
use uav_planner::service::auth::Tokens;
use uav_planner::service::sessions::MemoryStore;
use uav_planner::service::{AppState, ServiceConfig};

async fn start(protect_metrics: bool) -> String {
    let dir = std::env::temp_dir().join(format!("uav-planner-auth-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("tokens-{protect_metrics}"));
    std::fs::write(
        &file,
        "# stations\nalpha secret-alpha\nbravo secret-bravo\n",
    )
    .unwrap();
    let store = Arc::new(MemoryStore::new(100, Duration::from_hours(1)));
    let state = AppState::new(store, ServiceConfig::default())
        .with_tokens(Tokens::load(&file, protect_metrics).unwrap());
    common::serve_state(state).await
}

async fn call(
    method: reqwest::Method,
    url: String,
    token: Option<&str>,
    body: Option<&Value>,
) -> (StatusCode, reqwest::header::HeaderMap, Value) {
    let mut request = Client::new().request(method, url);
    if let Some(t) = token {
        request = request.bearer_auth(t);
    }
    if let Some(b) = body {
        request = request.json(b);
    }
    let response = request.send().await.unwrap();
    let (status, headers) = (response.status(), response.headers().clone());
    (
        status,
        headers,
        response.json().await.unwrap_or(Value::Null),
    )
}

#[tokio::test]
async fn v1_routes_need_a_valid_token_and_health_checks_do_not() {
    let base = start(false).await;
    let mut plan = common::scenario(4);
    plan["uav_id"] = json!("alpha-1");
    for token in [None, Some("wrong"), Some("secret-alph")] {
        let (status, headers, body) = call(
            reqwest::Method::POST,
            format!("{base}/v1/plan"),
            token,
            Some(&plan),
        )
        .await;
        assert_eq!(status, StatusCode::UNAUTHORIZED, "{token:?}");
        assert_eq!(body["code"], "unauthorized");
        assert!(
            headers["www-authenticate"]
                .to_str()
                .unwrap()
                .starts_with("Bearer")
        );
    }
    for open in ["/healthz", "/readyz", "/metrics", "/openapi.json"] {
        let (status, _, _) = call(reqwest::Method::GET, format!("{base}{open}"), None, None).await;
        assert_eq!(status, StatusCode::OK, "{open}");
    }
    let (status, _, body) = call(
        reqwest::Method::POST,
        format!("{base}/v1/plan"),
        Some("secret-alpha"),
        Some(&plan),
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{body}");
}

#[tokio::test]
async fn sessions_belong_to_their_token_and_others_get_404_or_their_own() {
    let base = start(true).await;
    let mut plan = common::scenario(4);
    plan["uav_id"] = json!("alpha-1");
    let alpha = Some("secret-alpha");
    let bravo = Some("secret-bravo");
    assert_eq!(
        call(
            reqwest::Method::POST,
            format!("{base}/v1/plan"),
            alpha,
            Some(&plan)
        )
        .await
        .0,
        StatusCode::OK
    );
    let url = format!("{base}/v1/sessions/alpha-1");
    assert_eq!(
        call(reqwest::Method::GET, url.clone(), alpha, None).await.0,
        StatusCode::OK
    );
    let (status, _, body) = call(reqwest::Method::GET, url.clone(), bravo, None).await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    assert_eq!(body["code"], "session_not_found");
    let (_, _, listed) = call(
        reqwest::Method::GET,
        format!("{base}/v1/sessions"),
        bravo,
        None,
    )
    .await;
    assert!(listed.as_array().unwrap().is_empty(), "{listed}");
    let replan = json!({"uav_id": "alpha-1", "pose": {"position": [1000.0, 1000.0]}});
    let (status, _, _) = call(
        reqwest::Method::POST,
        format!("{base}/v1/replan"),
        bravo,
        Some(&replan),
    )
    .await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    // Bravo's `alpha-1` is an aircraft of its own: planning and deleting it leaves alpha's.
    let (status, _, mine) = call(reqwest::Method::GET, url.clone(), alpha, None).await;
    assert_eq!(status, StatusCode::OK);
    let (status, _, body) = call(
        reqwest::Method::POST,
        format!("{base}/v1/plan"),
        bravo,
        Some(&plan),
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{body}");
    assert_eq!(body["route_version"], 1, "{body}");
    assert_eq!(
        call(reqwest::Method::DELETE, url.clone(), bravo, None)
            .await
            .0,
        StatusCode::NO_CONTENT
    );
    assert_eq!(
        call(reqwest::Method::DELETE, url.clone(), bravo, None)
            .await
            .0,
        StatusCode::NOT_FOUND
    );
    let (status, _, again) = call(reqwest::Method::GET, url.clone(), alpha, None).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(again, mine);
    // Metrics are protected on request.
    assert_eq!(
        call(reqwest::Method::GET, format!("{base}/metrics"), None, None)
            .await
            .0,
        StatusCode::UNAUTHORIZED
    );
    assert_eq!(
        call(reqwest::Method::GET, format!("{base}/metrics"), alpha, None)
            .await
            .0
            .as_u16(),
        200
    );
    assert_eq!(
        call(reqwest::Method::DELETE, url, alpha, None).await.0,
        StatusCode::NO_CONTENT
    );
}

#[tokio::test]
async fn cors_lets_the_configured_origin_in() {
    let config = ServiceConfig {
        cors_origins: vec!["https://station.example".into()],
        ..ServiceConfig::default()
    };
    let base = common::serve_memory(10, config).await;
    let preflight = |origin: &'static str| {
        Client::new()
            .request(reqwest::Method::OPTIONS, format!("{base}/v1/plan"))
            .header("origin", origin)
            .header("access-control-request-method", "POST")
            .header(
                "access-control-request-headers",
                "content-type,authorization",
            )
            .send()
    };
    let allowed = preflight("https://station.example").await.unwrap();
    assert_eq!(
        allowed.headers()["access-control-allow-origin"],
        "https://station.example"
    );
    let other = preflight("https://elsewhere.example").await.unwrap();
    assert!(!other.headers().contains_key("access-control-allow-origin"));
}

#[test]
fn a_tokens_file_that_would_make_two_callers_one_owner_is_refused() {
    let dir = std::env::temp_dir().join(format!("uav-planner-auth-dup-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        // A named token called what the bare token on line 2 is named.
        ("token-2 secret-x\nsecret-bare\n", "token-2"),
        ("alpha one\nalpha two\n", "alpha"),
        ("alpha same\nbravo same\n", "one token"),
    ];
    for (i, (text, says)) in cases.iter().enumerate() {
        let file = dir.join(format!("tokens-{i}"));
        std::fs::write(&file, text).unwrap();
        let err = Tokens::load(&file, false)
            .err()
            .unwrap_or_else(|| panic!("{text} loaded"));
        assert!(err.contains(says), "{err}");
    }
}

#[tokio::test]
async fn the_bearer_scheme_is_case_insensitive() {
    let base = start(false).await;
    for scheme in ["bearer", "BEARER", "Bearer"] {
        let response = Client::new()
            .get(format!("{base}/v1/sessions"))
            .header("authorization", format!("{scheme} secret-alpha"))
            .send()
            .await
            .unwrap();
        assert_eq!(response.status(), StatusCode::OK, "{scheme}");
    }
}
