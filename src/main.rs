//! Command-line front end: `serve` runs the HTTP service; `plan FILE.json` prints a route and
//! its metrics; `simulate FILE.json [--svg OUT.svg]` flies a mission and can draw it;
//! `openapi` prints the service's OpenAPI document.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;
use uav_planner::export::svg::simulated_figure;
use uav_planner::service::auth::Tokens;
use uav_planner::service::server::{self, ConnectionLimits};
use uav_planner::service::sessions::embedded::EmbeddedStore;
use uav_planner::service::sessions::redis::RedisStore;
use uav_planner::service::sessions::{MemoryStore, SessionStore};
use uav_planner::service::{self, AppState, ServiceConfig};
use uav_planner::{Algorithm, Mission, PlanError, PlanRequest, plan, simulate};

#[derive(Parser)]
#[command(
    version,
    about = "Route planning for unmanned aircraft around circular threats"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the HTTP service.
    Serve(Box<ServeArgs>),
    /// Print the service's OpenAPI document (JSON), as committed in `openapi/openapi.json`.
    Openapi,
    /// Exit 0 if the service at the address answers `/healthz` with 200 (the container's
    /// health check; a wildcard address is checked on loopback).
    Healthcheck {
        /// Address of the service.
        #[arg(long, env = "UAV_PLANNER_ADDR", default_value = "127.0.0.1:8080")]
        addr: std::net::SocketAddr,
    },
    /// Plan a static route for a plan request or scenario file and print it as JSON.
    Plan {
        /// A plan request or a scenario file (JSON).
        file: PathBuf,
        /// Planner to run; overrides the file's `algorithm`.
        #[arg(long, value_parser = parse_algorithm)]
        algorithm: Option<Algorithm>,
    },
    /// Fly a mission (a scenario file) with the hybrid, replanning around unknown threats as
    /// they are sensed, and print the report as JSON.
    Simulate {
        /// A mission or scenario file (JSON).
        file: PathBuf,
        /// Also draw the mission, with the pure APF run for comparison, to this SVG file.
        #[arg(long)]
        svg: Option<PathBuf>,
    },
}

/// Planning allocates and frees large search arenas on many threads; mimalloc keeps that off
/// the kernel (glibc's allocator returns them with `munmap`, costing TLB shootdowns).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Settings of `serve`; each flag can also come from the environment.
#[derive(clap::Args)]
struct ServeArgs {
    /// Address to listen on.
    #[arg(long, env = "UAV_PLANNER_ADDR", default_value = "127.0.0.1:8080")]
    addr: std::net::SocketAddr,
    /// Largest request body, bytes.
    #[arg(long, env = "UAV_PLANNER_MAX_BODY_BYTES", default_value_t = 1 << 20)]
    max_body_bytes: usize,
    /// Longest planning time a request may ask for, milliseconds.
    #[arg(long, env = "UAV_PLANNER_MAX_PLANNING_MS", default_value_t = 2000)]
    max_planning_ms: u64,
    /// Seconds a client has to send a request's headers, also the idle keep-alive timeout.
    #[arg(
        long,
        env = "UAV_PLANNER_HEADER_READ_TIMEOUT_SECS",
        default_value_t = 10
    )]
    header_read_timeout_secs: u64,
    /// Seconds a client has to send a request's body.
    #[arg(long, env = "UAV_PLANNER_BODY_READ_TIMEOUT_SECS", default_value_t = 30)]
    body_read_timeout_secs: u64,
    /// Connections served at once (kept below the open-file limit).
    #[arg(long, env = "UAV_PLANNER_MAX_CONNECTIONS", default_value_t = 1024)]
    max_connections: usize,
    /// Most search expansions a request may ask for (they bound its memory).
    #[arg(long, env = "UAV_PLANNER_MAX_EXPANSIONS", default_value_t = 500_000)]
    max_expansions: usize,
    /// Plans computed at once (default: twice the number of cores).
    #[arg(long, env = "UAV_PLANNER_PLANNING_WORKERS")]
    planning_workers: Option<usize>,
    /// Plans running or queued at once; beyond it requests get 503 `overloaded`.
    #[arg(long, env = "UAV_PLANNER_MAX_QUEUED_PLANS", default_value_t = 256)]
    max_queued_plans: usize,
    /// Session store: `embedded` (a database under --data-dir, the default), `memory` (lost
    /// on restart) or `redis://HOST:PORT/DB` (shared by several replicas).
    #[arg(long, env = "UAV_PLANNER_STORE", default_value = "embedded")]
    store: String,
    /// Directory of the embedded store.
    #[arg(long, env = "UAV_PLANNER_DATA_DIR", default_value = "./data")]
    data_dir: PathBuf,
    /// Most sessions kept at once.
    #[arg(long, env = "UAV_PLANNER_MAX_SESSIONS", default_value_t = 10_000)]
    max_sessions: usize,
    /// A session unchanged for this many seconds is dropped.
    #[arg(long, env = "UAV_PLANNER_SESSION_IDLE_SECS", default_value_t = 86_400)]
    session_idle_secs: u64,
    /// Route-change entries kept per session.
    #[arg(long, env = "UAV_PLANNER_HISTORY_LEN", default_value_t = 50)]
    history_len: usize,
    /// Most threats in one request (known plus unknown or detected).
    #[arg(long, env = "UAV_PLANNER_MAX_THREATS", default_value_t = 2000)]
    max_threats: usize,
    /// Most polygon vertices in one request (operating area, zones, geofence, detected).
    #[arg(
        long,
        env = "UAV_PLANNER_MAX_POLYGON_VERTICES",
        default_value_t = 20_000
    )]
    max_polygon_vertices: usize,
    /// Most waypoints in a route the service returns or stores.
    #[arg(
        long,
        env = "UAV_PLANNER_MAX_ROUTE_WAYPOINTS",
        default_value_t = 20_000
    )]
    max_route_waypoints: usize,
    /// Most search cells (bounds area / step²) in one request (default the core's 10¹⁰: a
    /// request's work is bounded by its expansions and time, not by the lattice's area).
    #[arg(long, env = "UAV_PLANNER_MAX_SEARCH_CELLS", default_value_t = 1.0e10)]
    max_search_cells: f64,
    /// Tokens file (one `NAME TOKEN` or `TOKEN` per line): when set, every /v1 route needs
    /// `Authorization: Bearer TOKEN`, and sessions belong to the token that created them.
    #[arg(long, env = "UAV_PLANNER_TOKENS_FILE")]
    tokens_file: Option<PathBuf>,
    /// Most airspace event streams open at once; the next is 503 `overloaded`. Below
    /// --max-connections, so that other requests always find a connection.
    #[arg(long, env = "UAV_PLANNER_MAX_EVENT_STREAMS", default_value_t = 256)]
    max_event_streams: usize,
    /// Airspace every token may plan in (repeat, or comma-separate): each tenant sees the
    /// others' aircraft there only by opaque ids, and streams only its own aircraft's
    /// events. Every other airspace (and a plan's default one) is private to its token.
    #[arg(long, env = "UAV_PLANNER_SHARED_AIRSPACES", value_delimiter = ',')]
    shared_airspace: Vec<String>,
    /// Origin allowed to call from a browser (repeat, or comma-separate; `*` for any).
    #[arg(long, env = "UAV_PLANNER_CORS_ORIGINS", value_delimiter = ',')]
    cors_origin: Vec<String>,
    /// With a tokens file, protect /metrics too.
    #[arg(long, env = "UAV_PLANNER_PROTECT_METRICS")]
    protect_metrics: bool,
    /// Log format.
    #[arg(
        long,
        env = "UAV_PLANNER_LOG_FORMAT",
        value_enum,
        default_value = "text"
    )]
    log_format: LogFormat,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum LogFormat {
    /// Human-readable lines.
    Text,
    /// One JSON object per line.
    Json,
}

/// The stream cap below the connection cap, and shared airspaces with names a plan can give.
fn check_fleet_settings(args: &ServeArgs) -> Result<(), String> {
    if args.max_event_streams >= args.max_connections {
        return Err(format!(
            "--max-event-streams ({}) must be below --max-connections ({}): streams hold their connections",
            args.max_event_streams, args.max_connections
        ));
    }
    if let Some(bad) = args
        .shared_airspace
        .iter()
        .find(|name| uav_planner::service::error::check_identifier("airspace", name).is_err())
    {
        return Err(format!(
            "--shared-airspace `{bad}`: an airspace name is 1-128 characters of letters, digits, '-', '_', '.' or ':'"
        ));
    }
    Ok(())
}

fn serve(args: &ServeArgs) -> ExitCode {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info,tower_http=info"));
    let builder = tracing_subscriber::fmt().with_env_filter(filter);
    match args.log_format {
        LogFormat::Text => builder.init(),
        LogFormat::Json => builder.json().init(),
    }
    let defaults = ServiceConfig::default();
    let config = ServiceConfig {
        max_body_bytes: args.max_body_bytes,
        max_planning_ms: args.max_planning_ms,
        max_expansions: args.max_expansions,
        planning_workers: args.planning_workers.unwrap_or(defaults.planning_workers),
        max_queued_plans: args.max_queued_plans,
        history_len: args.history_len,
        max_threats: args.max_threats,
        max_polygon_vertices: args.max_polygon_vertices,
        max_search_cells: args.max_search_cells,
        cors_origins: args.cors_origin.clone(),
        max_route_waypoints: args.max_route_waypoints,
        body_read_timeout: Duration::from_secs(args.body_read_timeout_secs),
        shared_airspaces: args.shared_airspace.clone(),
        max_event_streams: args.max_event_streams,
    };
    if let Err(e) = check_fleet_settings(args) {
        eprintln!("error: {e}");
        return ExitCode::from(EXIT_BAD_INPUT);
    }
    let connections = ConnectionLimits {
        header_read: Duration::from_secs(args.header_read_timeout_secs),
        max_connections: args.max_connections,
    };
    let idle = Duration::from_secs(args.session_idle_secs);
    let store: Arc<dyn SessionStore> = match args.store.as_str() {
        "memory" => Arc::new(MemoryStore::new(args.max_sessions, idle)),
        "embedded" => match EmbeddedStore::open(&args.data_dir, args.max_sessions, idle) {
            Ok(store) => Arc::new(store),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        },
        url if url.starts_with("redis://") => {
            match RedisStore::open(url, args.max_sessions, idle) {
                Ok(store) => Arc::new(store),
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::FAILURE;
                }
            }
        }
        other => {
            eprintln!(
                "error: unknown --store `{other}` (expected embedded, memory or redis://HOST:PORT/DB)"
            );
            return ExitCode::from(EXIT_BAD_INPUT);
        }
    };
    let mut state = AppState::new(store, config);
    if let Some(path) = &args.tokens_file {
        match Tokens::load(path, args.protect_metrics) {
            Ok(tokens) => state = state.with_tokens(tokens),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    let runtime = match tokio::runtime::Runtime::new() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: cannot start the runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    let addr = args.addr;
    runtime.block_on(async move {
        let listener = match tokio::net::TcpListener::bind(addr).await {
            Ok(l) => l,
            Err(e) => {
                eprintln!("error: cannot listen on {addr}: {e}");
                return ExitCode::FAILURE;
            }
        };
        let addr = listener.local_addr().unwrap_or(addr);
        tracing::info!(%addr, "uav-planner listening");
        let app = service::app(state);
        server::serve(listener, app, connections, shutdown_signal()).await;
        ExitCode::SUCCESS
    })
}

fn healthcheck(mut addr: std::net::SocketAddr) -> ExitCode {
    use std::io::{Read, Write};
    if addr.ip().is_unspecified() {
        addr.set_ip(std::net::Ipv4Addr::LOCALHOST.into());
    }
    let answered = (|| -> std::io::Result<bool> {
        let mut stream = std::net::TcpStream::connect_timeout(&addr, Duration::from_secs(2))?;
        stream.set_read_timeout(Some(Duration::from_secs(2)))?;
        stream
            .write_all(b"GET /healthz HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n")?;
        let mut head = [0u8; 12];
        stream.read_exact(&mut head)?;
        Ok(head.starts_with(b"HTTP/1.1 200"))
    })();
    match answered {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => {
            eprintln!("unhealthy: {addr} answered /healthz with an error");
            ExitCode::FAILURE
        }
        Err(e) => {
            eprintln!("unhealthy: {addr}: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Resolves on Ctrl-C or SIGTERM.
async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        () = ctrl_c => {},
        () = terminate => {},
    }
    tracing::info!("shutting down");
}

/// Accepts the algorithm names of the request format (`astar`, `grid_astar`, `apf`).
fn parse_algorithm(name: &str) -> Result<Algorithm, String> {
    serde_json::from_value(serde_json::Value::String(name.to_owned()))
        .map_err(|_| format!("unknown algorithm `{name}` (expected astar, grid_astar or apf)"))
}

/// Exit code for unreadable, malformed or invalid input.
const EXIT_BAD_INPUT: u8 = 2;
/// Exit code for a valid request that has no route.
const EXIT_NO_ROUTE: u8 = 1;

/// Reads `file` as a `T`, refusing (as the service does) a member the schema `schema` of the
/// service's document does not name.
fn read_json<T: serde::de::DeserializeOwned>(file: &PathBuf, schema: &str) -> Result<T, String> {
    let text = std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", file.display()))?;
    service::members::check_members(schema, &value)
        .map_err(|e| format!("{}: {e}", file.display()))?;
    serde_path_to_error::deserialize(value).map_err(|e| {
        let field = e.path().to_string();
        format!("{}: field `{field}`: {}", file.display(), e.into_inner())
    })
}

/// Refusals caused by the input itself, as opposed to a world with no route.
fn is_bad_input(e: &PlanError) -> bool {
    matches!(
        e,
        PlanError::InvalidInput { .. }
            | PlanError::OutOfBounds { .. }
            | PlanError::OutOfOperatingArea { .. }
            | PlanError::StartInZone { .. }
            | PlanError::GoalInZone { .. }
            | PlanError::StartInThreat { .. }
            | PlanError::GoalInThreat { .. }
            | PlanError::PoseInThreat { .. }
            | PlanError::PoseInZone { .. }
            | PlanError::TurnResolutionTooFine { .. }
            | PlanError::SearchSpaceTooLarge { .. }
    )
}

fn fail(e: &PlanError) -> ExitCode {
    eprintln!("error: {} ({e})", e.code());
    ExitCode::from(if is_bad_input(e) {
        EXIT_BAD_INPUT
    } else {
        EXIT_NO_ROUTE
    })
}

fn main() -> ExitCode {
    match Cli::parse().command {
        Command::Serve(args) => serve(&args),
        Command::Healthcheck { addr } => healthcheck(addr),
        Command::Openapi => {
            let spec = serde_json::to_string_pretty(&service::openapi())
                .expect("the OpenAPI document serializes");
            println!("{spec}");
            ExitCode::SUCCESS
        }
        Command::Plan { file, algorithm } => {
            let mut request: PlanRequest = match read_json(&file, "PlanBody") {
                Ok(r) => r,
                Err(message) => {
                    eprintln!("error: {message}");
                    return ExitCode::from(EXIT_BAD_INPUT);
                }
            };
            if let Some(a) = algorithm {
                request.algorithm = a;
            }
            match plan(&request) {
                Ok(p) => {
                    println!(
                        "{}",
                        serde_json::to_string_pretty(&p).expect("plans serialize")
                    );
                    ExitCode::SUCCESS
                }
                Err(e) => fail(&e),
            }
        }
        Command::Simulate { file, svg } => {
            let mission: Mission = match read_json(&file, "SimulateBody") {
                Ok(m) => m,
                Err(message) => {
                    eprintln!("error: {message}");
                    return ExitCode::from(EXIT_BAD_INPUT);
                }
            };
            let simulated = match &svg {
                Some(_) => simulated_figure(&mission).map(|(r, figure)| (r, Some(figure))),
                None => simulate(&mission).map(|r| (r, None)),
            };
            let (report, figure) = match simulated {
                Ok(done) => done,
                Err(e) => return fail(&e),
            };
            println!(
                "{}",
                serde_json::to_string_pretty(&report).expect("reports serialize")
            );
            if let (Some(out), Some(figure)) = (svg, figure)
                && let Err(e) = std::fs::write(&out, figure)
            {
                eprintln!("error: {}: {e}", out.display());
                return ExitCode::from(EXIT_BAD_INPUT);
            }
            ExitCode::SUCCESS
        }
    }
}
