//! The HTTP/1.1 server loop: hyper with a header-read timeout that also closes idle
//! keep-alive connections, a cap on concurrent connections below the process's file limit,
//! an overflow lane that still answers quick requests (health checks) when the cap is
//! reached (cutting its oldest silent socket to make room), and graceful shutdown.

use axum::Router;
use hyper::server::conn::http1;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::server::graceful::GracefulShutdown;
use hyper_util::service::TowerToHyperService;
use std::collections::VecDeque;
use std::future::Future;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;
use tokio::net::TcpListener;
use tokio::sync::Semaphore;
use tokio::task::AbortHandle;
use tower::ServiceExt;

/// How the server treats connections.
#[derive(Debug, Clone, Copy)]
pub struct ConnectionLimits {
    /// Time a client has to send a request's headers, on a new connection and between the
    /// requests of a kept-alive one (so it is also the idle timeout).
    pub header_read: Duration,
    /// Connections served at once; lowered to leave file descriptors to spare.
    pub max_connections: usize,
}

impl Default for ConnectionLimits {
    /// 10 s for headers (generous on a slow ground-station link, short for slowloris), and
    /// 1024 connections.
    fn default() -> Self {
        ConnectionLimits {
            header_read: Duration::from_secs(10),
            max_connections: 1024,
        }
    }
}

/// File descriptors kept free of connections: the store, logs, the planner's threads.
const RESERVED_FDS: usize = 64;

/// Connections beyond the cap that are still served, one quick request each.
const OVERFLOW_CONNECTIONS: usize = 32;

/// Time an overflow connection has to send its one request.
const OVERFLOW_HEADER_READ: Duration = Duration::from_millis(500);

/// Header fields hyper parses before refusing with its own bodiless 431; above the
/// router's limit (`MAX_HEADER_FIELDS`) so that oversized requests get a problem document.
const PARSED_HEADER_FIELDS: usize = 4 * super::MAX_HEADER_FIELDS;

/// The overflow lane's connections, oldest first. When it is full, the oldest one that has
/// not sent a request yet is cut for the newcomer: idle sockets cannot starve a health check,
/// and a request being answered is never cut.
struct OverflowLane {
    open: VecDeque<(AbortHandle, Arc<AtomicBool>)>,
    capacity: usize,
}

impl OverflowLane {
    /// Makes room for one more connection; false when every one is busy with a request.
    fn make_room(&mut self) -> bool {
        self.open.retain(|(task, _)| !task.is_finished());
        if self.open.len() < self.capacity {
            return true;
        }
        let silent = self
            .open
            .iter()
            .position(|(_, requested)| !requested.load(Ordering::Relaxed));
        let Some((task, _)) = silent.and_then(|i| self.open.remove(i)) else {
            return false;
        };
        task.abort();
        metrics::counter!("uav_planner_evicted_connections_total").increment(1);
        true
    }
}

/// The soft limit on open files, from `/proc/self/limits` where there is one.
fn open_file_limit() -> Option<usize> {
    let limits = std::fs::read_to_string("/proc/self/limits").ok()?;
    let line = limits.lines().find(|l| l.starts_with("Max open files"))?;
    line.split_whitespace().nth(3)?.parse().ok()
}

impl ConnectionLimits {
    /// The regular and overflow connection caps, within the process's file limit.
    fn caps(&self) -> (usize, usize) {
        let files = open_file_limit().unwrap_or(usize::MAX);
        let room = files.saturating_sub(RESERVED_FDS).max(2);
        let overflow = OVERFLOW_CONNECTIONS.min(room / 4).max(1);
        (self.max_connections.min(room - overflow).max(1), overflow)
    }
}

/// Serves `app` on `listener` until `shutdown` completes, then lets open requests finish.
pub async fn serve(
    listener: TcpListener,
    app: Router,
    limits: ConnectionLimits,
    shutdown: impl Future<Output = ()>,
) {
    let (regular, overflow) = limits.caps();
    tracing::info!(regular, overflow, "connection caps");
    let regular = Arc::new(Semaphore::new(regular));
    let mut overflow = OverflowLane {
        open: VecDeque::with_capacity(overflow),
        capacity: overflow,
    };
    let graceful = GracefulShutdown::new();
    tokio::pin!(shutdown);
    loop {
        let stream = tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok((stream, _)) => stream,
                Err(e) => {
                    // Out of descriptors or a reset before accept: wait, do not spin.
                    tracing::warn!(error = %e, "accept failed");
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    continue;
                }
            },
            () = &mut shutdown => break,
        };
        let permit = regular.clone().try_acquire_owned().ok();
        if permit.is_none() && !overflow.make_room() {
            metrics::counter!("uav_planner_refused_connections_total").increment(1);
            continue;
        }
        let in_overflow = permit.is_none();
        if in_overflow {
            metrics::counter!("uav_planner_overflow_connections_total").increment(1);
        }
        let requested = Arc::new(AtomicBool::new(false));
        let mark = requested.clone();
        let service = TowerToHyperService::new(app.clone().map_request(
            move |request: hyper::Request<hyper::body::Incoming>| {
                mark.store(true, Ordering::Relaxed);
                request
            },
        ));
        let connection = http1::Builder::new()
            .timer(TokioTimer::new())
            .header_read_timeout(if in_overflow {
                OVERFLOW_HEADER_READ
            } else {
                limits.header_read
            })
            .keep_alive(!in_overflow)
            .max_headers(PARSED_HEADER_FIELDS)
            .serve_connection(TokioIo::new(stream), service);
        let connection = graceful.watch(connection);
        let task = tokio::spawn(async move {
            if let Err(e) = connection.await {
                tracing::debug!(error = %e, "connection closed");
            }
            drop(permit);
        });
        if in_overflow {
            overflow.open.push_back((task.abort_handle(), requested));
        }
    }
    graceful.shutdown().await;
}
