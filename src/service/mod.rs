//! The HTTP service: `app` builds the axum router (routes registered through utoipa so the
//! OpenAPI document cannot drift from them), with its middleware, worker pool and session
//! store. Handlers stay thin: they check and admit a request, hand it to the request layer
//! off the async runtime, and store the answer. The top layer: it may use every layer below,
//! and nothing below uses it.

pub mod airspace;
pub mod api;
pub mod auth;
pub mod error;
pub mod fleet;
pub mod members;
pub mod server;
pub mod sessions;
pub mod streams;
pub mod tenancy;
pub mod viewer;

use crate::model::route::{Route, RouteMetrics};
use crate::model::world::{Detection, MAX_LATTICE_CELLS};
use crate::request::PlanRequest;
use crate::request::fleet::{FiledFleet, Footprint};
use crate::search::bounded::SearchLimits;
use axum::Router;
use axum::extract::{DefaultBodyLimit, MatchedPath, Request};
use axum::http::StatusCode;
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use error::ApiError;
use metrics_exporter_prometheus::{PrometheusBuilder, PrometheusHandle};
use sessions::{Commit, HistoryEntry, Session, SessionStore, StoreError, now_ms};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;
use tokio::sync::Semaphore;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::trace::TraceLayer;
use utoipa::OpenApi;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;
use utoipa_swagger_ui::SwaggerUi;

/// Service limits and sizes.
#[derive(Debug, Clone)]
pub struct ServiceConfig {
    /// Largest request body, bytes.
    pub max_body_bytes: usize,
    /// Longest planning time a request may ask for, milliseconds.
    pub max_planning_ms: u64,
    /// Most search expansions a request may ask for (every search of the request together):
    /// with the lattice's at most eight successors per expansion this bounds a request's
    /// memory (about 120 MB at 500 000, measured).
    pub max_expansions: usize,
    /// Plans computed at once (threads of the planning pool; default twice the cores).
    pub planning_workers: usize,
    /// Plans running or waiting at once; beyond it requests get 503 `overloaded`.
    pub max_queued_plans: usize,
    /// Route-change entries kept per session.
    pub history_len: usize,
    /// Most threats in one request (known plus unknown or detected).
    pub max_threats: usize,
    /// Most polygon vertices in one request (operating area, zones, geofence and zones
    /// unknown or detected).
    pub max_polygon_vertices: usize,
    /// Most search cells, bounds area / step², in one request.
    pub max_search_cells: f64,
    /// Origins allowed to call from browsers (`*`: any); none: no CORS headers.
    pub cors_origins: Vec<String>,
    /// Most waypoints in a route the service returns or stores.
    pub max_route_waypoints: usize,
    /// Time a client has to send a request's whole body once its headers are in.
    pub body_read_timeout: std::time::Duration,
    /// Most airspace event streams open at once (each holds a connection: keep it well
    /// below the connection cap, so that other requests always find room).
    pub max_event_streams: usize,
    /// Airspaces every token may plan in (each tenant seeing the others' aircraft only by
    /// opaque ids); every other airspace is private to the token that names it.
    pub shared_airspaces: Vec<String>,
}

impl Default for ServiceConfig {
    fn default() -> Self {
        ServiceConfig {
            max_body_bytes: 1 << 20,
            max_planning_ms: 2000,
            max_expansions: 500_000,
            // Twice the cores: with one job per core, the hand-over between a finished job
            // and the next leaves cores idle (measured: 65% of in-process throughput at 1×,
            // above 80% at 2× on 2 cores).
            planning_workers: 2 * std::thread::available_parallelism().map_or(2, usize::from),
            max_queued_plans: 256,
            history_len: 50,
            max_threats: 2000,
            // 20 zones of the most vertices a polygon may have: each validated in O(n²).
            max_polygon_vertices: 20_000,
            // The core's own limit: expansions and time bound a request's work and memory
            // (the guide plans long routes in one expansion at any step length).
            max_search_cells: MAX_LATTICE_CELLS,
            cors_origins: Vec::new(),
            max_route_waypoints: 20_000,
            // A megabyte over a 300 kbit/s link, with room to spare.
            body_read_timeout: std::time::Duration::from_secs(30),
            shared_airspaces: Vec::new(),
            // A quarter of the default connection cap.
            max_event_streams: 256,
        }
    }
}

/// Runs CPU-heavy planning on the blocking pool, at most `workers` at once, with a bounded
/// queue in front: the async runtime never plans, and a full queue sheds load.
pub struct PlanningPool {
    queue: Arc<Semaphore>,
    workers: Arc<Semaphore>,
}

impl PlanningPool {
    fn new(workers: usize, queued: usize) -> Self {
        PlanningPool {
            queue: Arc::new(Semaphore::new(queued.max(workers))),
            workers: Arc::new(Semaphore::new(workers.max(1))),
        }
    }

    /// Runs `job` on a planning thread.
    ///
    /// # Errors
    /// 503 `overloaded` when the queue is full.
    pub async fn run<T: Send + 'static>(
        &self,
        job: impl FnOnce() -> T + Send + 'static,
    ) -> Result<T, ApiError> {
        let queued = self
            .queue
            .clone()
            .try_acquire_owned()
            .map_err(|_| ApiError::overloaded())?;
        let worker = self
            .workers
            .clone()
            .acquire_owned()
            .await
            .map_err(|_| ApiError::overloaded())?;
        // The permits go with the job, not with the request: a client that hangs up drops
        // its handler, but the job runs on to its deadline and keeps its slot until then, so
        // the queue limit counts every job that is really running.
        let job = move || {
            let result = job();
            drop((queued, worker));
            result
        };
        tokio::task::spawn_blocking(job).await.map_err(|e| {
            ApiError::new(
                StatusCode::INTERNAL_SERVER_ERROR,
                "internal",
                format!("planning failed: {e}"),
            )
        })
    }
}

/// What every handler shares.
#[derive(Clone)]
pub struct AppState {
    /// Where sessions live.
    pub store: Arc<dyn SessionStore>,
    /// The planning pool.
    pub pool: Arc<PlanningPool>,
    /// Limits.
    pub config: Arc<ServiceConfig>,
    /// Renders `/metrics`.
    pub metrics: PrometheusHandle,
    /// Accepted bearer tokens; `None`: no authentication.
    pub tokens: Option<Arc<auth::Tokens>>,
    /// How callers' names of aircraft and airspaces map to the store's.
    pub tenancy: Arc<tenancy::Tenancy>,
    locks: Arc<Mutex<HashMap<String, Arc<tokio::sync::Mutex<()>>>>>,
    /// The airspaces' event streams (woken by this replica's changes; other replicas' are
    /// found by reading the store).
    pub streams: Arc<streams::StreamHub>,
    /// The airspaces' aircraft as filed for deconflicted plans (this replica's).
    pub filings: Arc<fleet::Filings>,
}

impl AppState {
    /// State over `store` with `config`.
    #[must_use]
    pub fn new(store: Arc<dyn SessionStore>, config: ServiceConfig) -> Self {
        AppState {
            store,
            pool: Arc::new(PlanningPool::new(
                config.planning_workers,
                config.max_queued_plans,
            )),
            tenancy: Arc::new(tenancy::Tenancy::new(&config.shared_airspaces, Vec::new())),
            streams: Arc::new(streams::StreamHub::new(config.max_event_streams)),
            config: Arc::new(config),
            metrics: metrics_handle(),
            tokens: None,
            locks: Arc::default(),
            filings: Arc::default(),
        }
    }

    /// The same state requiring one of `tokens` on the `/v1` routes.
    #[must_use]
    pub fn with_tokens(self, tokens: auth::Tokens) -> Self {
        AppState {
            tenancy: Arc::new(tenancy::Tenancy::new(
                &self.config.shared_airspaces,
                tokens.fingerprint(),
            )),
            tokens: Some(Arc::new(tokens)),
            ..self
        }
    }

    /// The filings of `pilot`'s airspace a deconflicted plan sees its aircraft in.
    fn filing(&self, pilot: &fleet::Pilot) -> Vec<Arc<FiledFleet>> {
        if pilot.deconflict {
            self.filings.get(&pilot.airspace)
        } else {
            Vec::new()
        }
    }

    /// Files `snapshot`'s aircraft anew for `pilot`'s airspace, off the request's path, when
    /// its plan for `request` had to file `alone` of them for itself (see
    /// [`fleet::Filings::refiling`]).
    fn refile(
        &self,
        pilot: &fleet::Pilot,
        snapshot: &fleet::Snapshot,
        request: &PlanRequest,
        alone: usize,
    ) {
        if !pilot.deconflict {
            return;
        }
        if let Some(refiling) = self.filings.refiling(&pilot.airspace, alone) {
            self.file(snapshot, request, &pilot.airspace, refiling);
        }
    }

    /// Files all of `pilot`'s airspace anew, off the request's path, when enough routes were
    /// stored there since it last was (see [`fleet::Filings::stored`]): so the first
    /// deconflicted plan after many writes finds them filed (`request`, just stored, gives
    /// the plane and clock of the plans like it).
    fn refile_after_store(&self, pilot: &fleet::Pilot, request: &PlanRequest) {
        let Some(refiling) = self.filings.stored(&pilot.airspace) else {
            return;
        };
        let (state, pilot, request) = (self.clone(), pilot.clone(), request.clone());
        tokio::spawn(async move {
            match state.snapshot(&pilot, fleet::Reading::Everyone).await {
                Ok(snapshot) => state.file(&snapshot, &request, &pilot.airspace, refiling),
                Err(_) => state.filings.put(&pilot.airspace, &refiling, None),
            }
        });
    }

    /// Files `snapshot`'s aircraft for plans like `request` as `refiling` says, for the
    /// airspace `name`, on a thread of its own, not a planning worker: a plan waits for no
    /// filing (and at most one per airspace runs at a time).
    fn file(
        &self,
        snapshot: &fleet::Snapshot,
        request: &PlanRequest,
        name: &str,
        refiling: fleet::Refiling,
    ) {
        let job = snapshot.filing(request, refiling.clone());
        let (filings, name) = (self.filings.clone(), name.to_owned());
        tokio::task::spawn_blocking(move || {
            let fleet = job();
            let outcome = if fleet.is_some() { "ok" } else { "error" };
            let kind = match refiling {
                fleet::Refiling::Base => "base",
                fleet::Refiling::Beside(_) => "beside",
            };
            metrics::counter!("airspace_filings_total", "kind" => kind, "outcome" => outcome)
                .increment(1);
            filings.put(&name, &refiling, fleet);
        });
    }

    /// The lock that serialises one aircraft's replans.
    fn session_lock(&self, uav_id: &str) -> Arc<tokio::sync::Mutex<()>> {
        let mut locks = self
            .locks
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        // Forget locks nobody holds, so the map does not grow with every aircraft ever seen.
        locks.retain(|_, l| Arc::strong_count(l) > 1);
        locks.entry(uav_id.to_owned()).or_default().clone()
    }

    /// `limits` with the time capped by the server's planning deadline.
    fn capped(&self, limits: SearchLimits) -> SearchLimits {
        SearchLimits {
            timeout_ms: limits.timeout_ms.min(self.config.max_planning_ms),
            max_expansions: limits.max_expansions.min(self.config.max_expansions),
            ..limits
        }
    }

    /// 422 `route_too_long` for a route of more than the configured waypoints (a pure-APF run
    /// at fine steps can fly tens of thousands).
    fn check_route_length(&self, waypoints: usize) -> Result<(), ApiError> {
        if waypoints > self.config.max_route_waypoints {
            return Err(ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "route_too_long",
                format!(
                    "the route has {waypoints} waypoints; this service returns at most {}",
                    self.config.max_route_waypoints
                ),
            ));
        }
        Ok(())
    }

    /// Caps the request's planning time and refuses requests larger than the service takes,
    /// with the detections that come with it: 422 `too_many_threats`, `too_many_vertices` or
    /// `search_space_too_large`, naming the limit.
    fn admit(&self, request: &mut PlanRequest, detections: &[Detection]) -> Result<(), ApiError> {
        // One deadline for all the request's work from here: its frames, world, searches,
        // smoothing, gate and deconfliction's plans.
        request.limits = self.capped(request.limits).due_from(Instant::now());
        let (mut threats, mut vertices) = (request.threats.len(), request.polygon_vertices());
        for detection in detections {
            match detection {
                Detection::Threat(_) => threats += 1,
                Detection::Zone(zone) => vertices += zone.polygon.len(),
            }
        }
        self.admit_sizes(threats, vertices)?;
        // A `wgs84` request is judged on the plane it will be planned on.
        // Values out of their domain are refused, naming the field, by validation.
        let bounds = request.planning_bounds()?;
        let v = &request.vehicle;
        let judged = [v.step_m, v.min_turn_radius_m, v.max_turn_angle_deg]
            .iter()
            .all(|x| x.is_finite() && *x > 0.0);
        if judged {
            v.check_work(&bounds, self.config.max_search_cells)?;
        }
        Ok(())
    }

    /// Refuses a request larger than the service takes: 422 `too_many_vertices` or
    /// `too_many_threats`, naming the limit.
    fn admit_sizes(&self, threats: usize, vertices: usize) -> Result<(), ApiError> {
        if vertices > self.config.max_polygon_vertices {
            return Err(ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "too_many_vertices",
                format!(
                    "{vertices} polygon vertices; this service takes at most {}",
                    self.config.max_polygon_vertices
                ),
            ));
        }
        if threats > self.config.max_threats {
            return Err(ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "too_many_threats",
                format!(
                    "{threats} threats; this service takes at most {}",
                    self.config.max_threats
                ),
            ));
        }
        Ok(())
    }

    /// The session of `caller`'s aircraft `uav_id` (its `uav_id` the store's name); another
    /// token's is not found, whatever its id.
    async fn visible_session(
        &self,
        caller: auth::Caller,
        uav_id: &str,
    ) -> Result<Session, ApiError> {
        let key = self.tenancy.aircraft(&caller, uav_id);
        self.stored(move |s| s.get(&key))
            .await?
            .filter(|s| caller.may_see(s.owner.as_ref()))
            .ok_or_else(|| ApiError::session_not_found(uav_id))
    }

    /// `error` as `caller` may read it: the aircraft it names by the ids the caller knows.
    fn seen_by(&self, caller: &auth::Caller, error: ApiError) -> ApiError {
        error.with_conflicts(|c| self.tenancy.conflict_seen(caller, c))
    }

    fn trim_history(&self, session: &mut Session) {
        keep_last(&mut session.history, self.config.history_len);
    }

    /// Runs a store call on the blocking pool: stores may wait on disks or networks, which
    /// the async runtime must not.
    async fn stored<T: Send + 'static>(
        &self,
        call: impl FnOnce(&dyn SessionStore) -> Result<T, StoreError> + Send + 'static,
    ) -> Result<T, ApiError> {
        Ok(self.store_call(call).await?)
    }

    /// [`AppState::stored`] keeping the store's error, for callers that retry on some.
    async fn store_call<T: Send + 'static>(
        &self,
        call: impl FnOnce(&dyn SessionStore) -> Result<T, StoreError> + Send + 'static,
    ) -> Result<T, StoreError> {
        let store = self.store.clone();
        let began = Instant::now();
        let result = tokio::task::spawn_blocking(move || call(store.as_ref()))
            .await
            .map_err(|e| StoreError::Unavailable(format!("store call failed: {e}")))
            .and_then(|r| r);
        let outcome = match &result {
            Ok(_)
            | Err(
                StoreError::VersionConflict { .. }
                | StoreError::AirspaceChanged { .. }
                | StoreError::NotFound(_),
            ) => "ok",
            Err(_) => "error",
        };
        metrics::histogram!("store_operation_seconds", "outcome" => outcome)
            .record(began.elapsed().as_secs_f64());
        result
    }

    /// The airspace `pilot` flies in and the live sessions of those of its aircraft that
    /// `reading` names, read in that order (see [`fleet::Snapshot`]).
    async fn snapshot(
        &self,
        pilot: &fleet::Pilot,
        reading: fleet::Reading,
    ) -> Result<fleet::Snapshot, ApiError> {
        let pilot = pilot.clone();
        self.stored(move |store| {
            let airspace = store.airspace(&pilot.airspace)?;
            let reach = match &reading {
                fleet::Reading::Reach(request, t0) => {
                    fleet::Snapshot::reach(&airspace, &pilot, request, *t0)
                }
                fleet::Reading::Record | fleet::Reading::Everyone => None,
            };
            let mut others = Vec::new();
            let mut gone = Vec::new();
            for (id, member) in &airspace.aircraft {
                let within = match (&reading, &reach, &member.footprint) {
                    (fleet::Reading::Record, ..) => false,
                    (fleet::Reading::Reach(..), Some(reach), Some(theirs)) => theirs.meets(reach),
                    (fleet::Reading::Everyone | fleet::Reading::Reach(..), ..) => true,
                };
                let own = *id == pilot.uav_id && !matches!(reading, fleet::Reading::Everyone);
                if own || !within {
                    continue;
                }
                match store.get(id)? {
                    Some(session) if session.airspace == pilot.airspace => others.push(session),
                    _ => gone.push(id.clone()),
                }
            }
            Ok(fleet::Snapshot {
                airspace,
                others: others.into(),
                gone,
            })
        })
        .await
    }

    /// Stores a freshly planned route as `pilot`'s session with its airspace, as read in
    /// `snapshot`, in one atomic write (with the airspace the aircraft leaves, when it was in
    /// another); returns its version.
    async fn store_plan(
        &self,
        pilot: &fleet::Pilot,
        owner: Option<String>,
        request: PlanRequest,
        planned: (&Route, &RouteMetrics),
        snapshot: fleet::Snapshot,
        among: (&[airspace::ConflictPair], Option<Footprint>),
    ) -> Result<u64, StoreError> {
        let (id, route, length_m) = (pilot.uav_id.clone(), planned.0.clone(), planned.1.length_m);
        let history_len = self.config.history_len;
        let written = request.clone();
        let (writer, pairs, footprint) = (pilot.clone(), among.0.to_vec(), among.1);
        let (version, left) = self
            .store_call(move |store| {
                let previous = store.get(&id)?;
                // Another token's aircraft is invisible: replacing it would be a takeover.
                if previous.as_ref().is_some_and(|p| p.owner != owner) {
                    return Err(StoreError::NotFound(id));
                }
                let route_version = previous.as_ref().map_or(1, |s| s.route_version + 1);
                let mut history = previous
                    .as_ref()
                    .map(|s| s.history.clone())
                    .unwrap_or_default();
                history.push(HistoryEntry::Planned {
                    route_version,
                    length_m,
                });
                keep_last(&mut history, history_len);
                let session = Session {
                    uav_id: id.clone(),
                    route_version,
                    request: request.clone(),
                    route,
                    last_pose: None,
                    lateness_s: None,
                    history,
                    updated_at_ms: now_ms(),
                    owner,
                    airspace: writer.airspace.clone(),
                    priority: writer.priority,
                    separation: writer.separation,
                    deconflict: writer.deconflict,
                    conflicts: Vec::new(),
                };
                let placed = (&pairs[..], footprint.as_ref());
                snapshot.commit_rebasing(store, &id, placed, |snapshot| {
                    let mut airspaces = vec![snapshot.after_route(
                        &writer,
                        &request,
                        route_version,
                        (&pairs, footprint),
                    )];
                    // An aircraft planned into another airspace leaves its old one in the
                    // same write, so that no station sees it (or a conflict with it) there
                    // any more.
                    let mut left = None;
                    if let Some(old) = previous.as_ref().map(|p| &p.airspace)
                        && *old != writer.airspace
                    {
                        let old = store.airspace(old)?;
                        if old.aircraft.contains_key(&id) {
                            airspaces.push(old.with_removed(&id, |_| true));
                            left = Some(old.name);
                        }
                    }
                    store.commit(Commit {
                        session: session.clone(),
                        expected_version: None,
                        airspaces,
                    })?;
                    Ok((route_version, left))
                })
            })
            .await?;
        self.route_stored(pilot, &written);
        if let Some(old) = &left {
            self.airspace_changed(old);
        }
        self.note_sessions().await;
        Ok(version)
    }

    /// Stores `session`, replanned from `expected_version` as `pilot`, with its airspace as
    /// read in `snapshot` (laid anew on the stored airspace when other writes landed first
    /// without touching it), in one atomic write.
    async fn store_replan(
        &self,
        pilot: &fleet::Pilot,
        session: Session,
        expected_version: u64,
        snapshot: fleet::Snapshot,
        among: (&[airspace::ConflictPair], Option<Footprint>),
    ) -> Result<(), StoreError> {
        let written = session.request.clone();
        let (writer, pairs, footprint) = (pilot.clone(), among.0.to_vec(), among.1);
        self.store_call(move |store| {
            let key = writer.uav_id.clone();
            snapshot.commit_rebasing(store, &key, (&pairs, footprint.as_ref()), |snapshot| {
                let airspace = snapshot.after_route(
                    &writer,
                    &session.request,
                    session.route_version,
                    (&pairs, footprint),
                );
                store.commit(Commit {
                    session: session.clone(),
                    expected_version: Some(expected_version),
                    airspaces: vec![airspace],
                })
            })
        })
        .await?;
        self.route_stored(pilot, &written);
        Ok(())
    }

    /// Wakes this replica's event streams of airspace `name`.
    fn airspace_changed(&self, name: &str) {
        self.streams.changed(name);
    }

    /// After `pilot`'s route for `request` is stored: its airspace's streams woken, and the
    /// airspace filed anew when enough were stored since it last was.
    fn route_stored(&self, pilot: &fleet::Pilot, request: &PlanRequest) {
        self.airspace_changed(&pilot.airspace);
        self.refile_after_store(pilot, request);
    }

    async fn note_sessions(&self) {
        if let Ok(count) = self.stored(|s| s.count()).await {
            #[allow(clippy::cast_precision_loss)]
            metrics::gauge!("sessions_live").set(count as f64);
        }
    }
}

/// Drops the oldest entries beyond the `len` newest.
fn keep_last(history: &mut Vec<HistoryEntry>, len: usize) {
    let excess = history.len().saturating_sub(len);
    history.drain(..excess);
}

/// The process-wide Prometheus recorder (installed once, shared by every app).
fn metrics_handle() -> PrometheusHandle {
    static HANDLE: OnceLock<PrometheusHandle> = OnceLock::new();
    HANDLE
        .get_or_init(|| {
            let recorder = PrometheusBuilder::new().build_recorder();
            let handle = recorder.handle();
            // Another recorder may already be installed (a host program's); ours then
            // renders an empty page rather than failing the service.
            let _ = metrics::set_global_recorder(recorder);
            handle
        })
        .clone()
}

#[derive(OpenApi)]
#[openapi(
    info(
        title = "uav-planner",
        description = "Route planning for unmanned aircraft around circular threats: a heading-constrained A* for the static route and potential-field detours when the radar senses new threats. Positions are [x, y] metres (x east, y north), headings degrees clockwise from north. Errors are RFC 9457 problem documents with a stable `code`.",
        license(name = "MIT OR Apache-2.0")
    ),
    modifiers(&BearerTokens),
    tags(
        (name = "planning", description = "Static routes, replanning and mission simulation"),
        (name = "sessions", description = "Per-aircraft sessions"),
        (name = "airspaces", description = "Aircraft sharing an airspace: their conflicts and live events"),
        (name = "operations", description = "Health, readiness and metrics"),
    )
)]
struct ApiDoc;

/// Declares the optional bearer-token scheme (`--tokens-file`).
struct BearerTokens;

impl utoipa::Modify for BearerTokens {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        use utoipa::openapi::security::{Http, HttpAuthScheme, SecurityScheme};
        let components = openapi.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "bearer",
            SecurityScheme::Http(Http::new(HttpAuthScheme::Bearer)),
        );
    }
}

fn api_router() -> OpenApiRouter<AppState> {
    OpenApiRouter::with_openapi(ApiDoc::openapi())
        .routes(routes!(api::post_plan))
        .routes(routes!(api::post_replan))
        .routes(routes!(api::post_simulate))
        .routes(routes!(api::post_validate))
        .routes(routes!(api::list_sessions))
        .routes(routes!(api::get_session, api::delete_session))
        .routes(routes!(api::get_airspace))
        .routes(routes!(api::airspace_events))
        .routes(routes!(api::maps::session_geojson))
        .routes(routes!(api::maps::session_plan_file))
        .routes(routes!(api::maps::session_svg))
        .routes(routes!(api::healthz))
        .routes(routes!(api::readyz))
        .routes(routes!(api::metrics_text))
        .routes(routes!(api::openapi_json))
}

/// The OpenAPI document of the service, as generated from the routes, with its request
/// bodies closed over the members they may hold ([`members::close_request_bodies`]).
#[must_use]
pub fn openapi() -> serde_json::Value {
    closed(&api_router().split_for_parts().1)
}

fn closed(api: &utoipa::openapi::OpenApi) -> serde_json::Value {
    let mut doc = serde_json::to_value(api).unwrap_or_default();
    members::close_request_bodies(&mut doc);
    doc
}

/// The service's router over `state`.
pub fn app(state: AppState) -> Router {
    let limit = state.config.max_body_bytes;
    let body_read_timeout = state.config.body_read_timeout;
    let tokens = state.tokens.clone();
    let cors = cors_layer(&state.config.cors_origins);
    let (router, api) = api_router().with_state(state).split_for_parts();
    let spec = Arc::new(closed(&api));
    router
        .merge(SwaggerUi::new("/docs").config(utoipa_swagger_ui::Config::from("/openapi.json")))
        .merge(viewer::routes())
        .layer(axum::Extension(spec))
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(middleware::from_fn_with_state(tokens, auth::authenticate))
        .layer(middleware::from_fn(record_request))
        .layer(DefaultBodyLimit::max(limit))
        .layer(axum::Extension(error::BodyReadTimeout(body_read_timeout)))
        .layer(middleware::from_fn(limit_headers))
        .layer(PropagateRequestIdLayer::x_request_id())
        .layer(TraceLayer::new_for_http())
        .layer(SetRequestIdLayer::x_request_id(MakeRequestUuid))
        .layer(cors)
}

/// CORS for browser-based stations: the listed origins (or any, for `*`) may call with JSON
/// bodies and bearer tokens; with no origins the layer adds nothing.
fn cors_layer(origins: &[String]) -> tower_http::cors::CorsLayer {
    use axum::http::{Method, header};
    use tower_http::cors::{AllowOrigin, CorsLayer};
    if origins.is_empty() {
        return CorsLayer::new();
    }
    let allow = if origins.iter().any(|o| o == "*") {
        AllowOrigin::any()
    } else {
        AllowOrigin::list(origins.iter().filter_map(|o| o.parse().ok()))
    };
    CorsLayer::new()
        .allow_origin(allow)
        .allow_methods([Method::GET, Method::POST, Method::DELETE])
        .allow_headers([header::CONTENT_TYPE, header::AUTHORIZATION])
        .expose_headers([header::RETRY_AFTER])
}

async fn not_found() -> ApiError {
    ApiError::new(StatusCode::NOT_FOUND, "not_found", "no such resource")
}

async fn method_not_allowed() -> ApiError {
    ApiError::new(
        StatusCode::METHOD_NOT_ALLOWED,
        "method_not_allowed",
        "this resource does not accept that method",
    )
}

/// Header fields a request may carry: a ground station sends about ten.
pub const MAX_HEADER_FIELDS: usize = 100;

/// Bytes of header names and values a request may carry (browsers send 1–4 KiB).
pub const MAX_HEADER_BYTES: usize = 32 * 1024;

/// Refuses an oversized header section with a 431 `headers_too_large` problem document.
/// The server lets hyper parse more than this (see `server`), so that ordinary oversized
/// requests get a problem body here rather than hyper's bodiless 431.
async fn limit_headers(request: Request, next: Next) -> Response {
    let headers = request.headers();
    let bytes: usize = headers
        .iter()
        .map(|(name, value)| name.as_str().len() + value.len())
        .sum();
    if headers.len() > MAX_HEADER_FIELDS || bytes > MAX_HEADER_BYTES {
        return ApiError::new(
            StatusCode::REQUEST_HEADER_FIELDS_TOO_LARGE,
            "headers_too_large",
            format!(
                "the request has {} header fields of {bytes} bytes; at most \
                 {MAX_HEADER_FIELDS} fields and {MAX_HEADER_BYTES} bytes are accepted",
                headers.len()
            ),
        )
        .into_response();
    }
    next.run(request).await
}

/// Counts requests and their latencies by route and status.
async fn record_request(request: Request, next: Next) -> Response {
    let began = Instant::now();
    let route = request
        .extensions()
        .get::<MatchedPath>()
        .map_or_else(|| "unmatched".to_owned(), |p| p.as_str().to_owned());
    let method = request.method().to_string();
    let response = next.run(request).await;
    let status = response.status().as_u16().to_string();
    let labels = [("method", method), ("route", route), ("status", status)];
    metrics::counter!("http_requests_total", &labels).increment(1);
    metrics::histogram!("http_request_duration_seconds", &labels)
        .record(began.elapsed().as_secs_f64());
    response
}
