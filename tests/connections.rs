//! Misbehaving clients on real sockets: slow headers, bodies that never come or never end,
//! idle keep-alive connections, hundreds of idle sockets, and clients that hang up on long
//! plans. Each loop here is bounded in count and time and ends by itself.
// Drives the service (its router, binary or stores): needs the `service` feature.
#![cfg(feature = "service")]

mod common;

use reqwest::StatusCode;
use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;
use uav_planner::service::server::{ConnectionLimits, serve};
use uav_planner::service::sessions::MemoryStore;
use uav_planner::service::{AppState, ServiceConfig, app};

async fn start(limits: ConnectionLimits, config: ServiceConfig) -> std::net::SocketAddr {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let store = std::sync::Arc::new(MemoryStore::new(100, Duration::from_hours(1)));
    let router = app(AppState::new(store, config));
    tokio::spawn(serve(listener, router, limits, std::future::pending()));
    addr
}

fn quick() -> ConnectionLimits {
    ConnectionLimits {
        header_read: Duration::from_secs(1),
        max_connections: 64,
    }
}

fn short_bodies() -> ServiceConfig {
    ServiceConfig {
        body_read_timeout: Duration::from_secs(1),
        ..ServiceConfig::default()
    }
}

/// Reads until the server closes the connection or `limit` passes; returns what was read
/// and whether it closed.
async fn read_until_closed(stream: &mut TcpStream, limit: Duration) -> (String, bool) {
    let mut got = Vec::new();
    let mut buf = [0u8; 4096];
    let until = Instant::now() + limit;
    loop {
        let left = until.saturating_duration_since(Instant::now());
        match tokio::time::timeout(left, stream.read(&mut buf)).await {
            Ok(Ok(0) | Err(_)) => return (String::from_utf8_lossy(&got).into_owned(), true),
            Ok(Ok(n)) => got.extend_from_slice(&buf[..n]),
            Err(_) => return (String::from_utf8_lossy(&got).into_owned(), false),
        }
    }
}

#[tokio::test]
async fn slow_headers_are_cut_off() {
    let addr = start(quick(), short_bodies()).await;
    let mut stream = TcpStream::connect(addr).await.unwrap();
    // Slowloris: one byte of headers every half second.
    let mut closed = false;
    for byte in b"GET /healthz HTTP/1.1\r\nHost: x\r\n".iter().take(20) {
        if stream.write_all(&[*byte]).await.is_err() {
            closed = true;
            break;
        }
        tokio::time::sleep(Duration::from_millis(500)).await;
    }
    if !closed {
        closed = read_until_closed(&mut stream, Duration::from_secs(5))
            .await
            .1;
    }
    assert!(closed, "the server kept a slowloris connection open");
}

#[tokio::test]
async fn idle_keep_alive_connections_are_closed() {
    let addr = start(quick(), short_bodies()).await;
    let mut stream = TcpStream::connect(addr).await.unwrap();
    stream
        .write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n")
        .await
        .unwrap();
    let (answer, closed) = read_until_closed(&mut stream, Duration::from_secs(5)).await;
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
    assert!(closed, "an idle keep-alive connection stayed open");
}

async fn post_raw(addr: std::net::SocketAddr, head: &str, chunks: &[&[u8]]) -> String {
    let mut stream = TcpStream::connect(addr).await.unwrap();
    stream.write_all(head.as_bytes()).await.unwrap();
    for chunk in chunks {
        if stream.write_all(chunk).await.is_err() {
            break;
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    read_until_closed(&mut stream, Duration::from_secs(10))
        .await
        .0
}

#[tokio::test]
async fn bodies_that_never_come_or_never_end_get_408() {
    let addr = start(quick(), short_bodies()).await;
    // Content-Length promised, body never sent.
    let answer = post_raw(
        addr,
        "POST /v1/plan HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n",
        &[],
    )
    .await;
    assert!(answer.starts_with("HTTP/1.1 408"), "{answer}");
    assert!(answer.contains("request_timeout"), "{answer}");
    // A chunked body that trickles on for longer than the timeout.
    let chunk: &[u8] = b"1\r\n \r\n";
    let answer = post_raw(
        addr,
        "POST /v1/plan HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n",
        &[chunk; 30],
    )
    .await;
    assert!(answer.starts_with("HTTP/1.1 408"), "{answer}");
}

#[tokio::test]
async fn health_checks_are_answered_while_hundreds_of_sockets_idle() {
    let limits = ConnectionLimits {
        header_read: Duration::from_secs(30),
        max_connections: 50,
    };
    let addr = start(limits, short_bodies()).await;
    let mut idle = Vec::new();
    for _ in 0..300 {
        if let Ok(s) = TcpStream::connect(addr).await {
            idle.push(s);
        }
    }
    // The regular connections are all held by idle sockets; the overflow lane cuts its oldest
    // silent socket for each newcomer, so every health check is answered at the first try.
    for probe in 0..10 {
        let mut stream = TcpStream::connect(addr).await.unwrap();
        stream
            .write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n")
            .await
            .unwrap();
        let (answer, _) = read_until_closed(&mut stream, Duration::from_secs(2)).await;
        assert!(
            answer.starts_with("HTTP/1.1 200"),
            "probe {probe} behind 300 idle sockets: {answer:?}"
        );
    }
    drop(idle);
}

#[tokio::test]
async fn oversized_header_sections_get_a_problem_document() {
    let addr = start(quick(), short_bodies()).await;
    let many = "X-Field: 1\r\n".repeat(150);
    let long = format!("X-Long: {}\r\n", "a".repeat(40 * 1024));
    for extra in [many, long] {
        let mut stream = TcpStream::connect(addr).await.unwrap();
        let head = format!("GET /healthz HTTP/1.1\r\nHost: x\r\n{extra}\r\n");
        stream.write_all(head.as_bytes()).await.unwrap();
        let (answer, _) = read_until_closed(&mut stream, Duration::from_secs(2)).await;
        assert!(answer.starts_with("HTTP/1.1 431"), "{answer}");
        assert!(
            answer.contains("application/problem+json")
                && answer.contains(r#""code":"headers_too_large""#),
            "{answer}"
        );
    }
}

#[tokio::test]
async fn a_client_that_hangs_up_keeps_its_planning_slot_until_the_job_ends() {
    let config = ServiceConfig {
        planning_workers: 1,
        max_queued_plans: 1,
        max_search_cells: 1e8,
        ..ServiceConfig::default()
    };
    let addr = start(ConnectionLimits::default(), config).await;
    let base = format!("http://{addr}");
    let impatient = reqwest::Client::builder()
        .timeout(Duration::from_millis(300))
        .build()
        .unwrap();
    let hung_up = impatient
        .post(format!("{base}/v1/plan"))
        .json(&common::cup_of_threats(500_000, 3000))
        .send()
        .await;
    assert!(hung_up.is_err(), "the slow plan answered within 300 ms");
    // The job still runs, so the only slot is taken: a new plan is shed, not queued behind
    // a job nobody waits for.
    let (status, body) = common::post(&base, "/v1/plan", &common::scenario(4)).await;
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE, "{body}");
    assert_eq!(body["code"], "overloaded");
}
