//! The HTTP/1.1 server loop: hyper with a header-read timeout that also closes idle
//! keep-alive connections, a cap on concurrent connections below the process's file limit,
//! an overflow lane that still answers quick requests (health checks) when the cap is
//! reached, and graceful shutdown.

use axum::Router;
use hyper::server::conn::http1;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::server::graceful::GracefulShutdown;
use hyper_util::service::TowerToHyperService;
use std::future::Future;
use std::sync::Arc;
use std::time::Duration;
use tokio::net::TcpListener;
use tokio::sync::Semaphore;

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
    let overflow = Arc::new(Semaphore::new(overflow));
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
        let (permit, header_read, keep_alive) = if let Ok(p) = regular.clone().try_acquire_owned() {
            (p, limits.header_read, true)
        } else if let Ok(p) = overflow.clone().try_acquire_owned() {
            metrics::counter!("uav_planner_overflow_connections_total").increment(1);
            (p, OVERFLOW_HEADER_READ, false)
        } else {
            metrics::counter!("uav_planner_refused_connections_total").increment(1);
            continue;
        };
        let service = TowerToHyperService::new(app.clone());
        let connection = http1::Builder::new()
            .timer(TokioTimer::new())
            .header_read_timeout(header_read)
            .keep_alive(keep_alive)
            .serve_connection(TokioIo::new(stream), service);
        let connection = graceful.watch(connection);
        tokio::spawn(async move {
            if let Err(e) = connection.await {
                tracing::debug!(error = %e, "connection closed");
            }
            drop(permit);
        });
    }
    graceful.shutdown().await;
}
