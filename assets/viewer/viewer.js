// The uav-planner viewer: draws missions, plans, simulations and live sessions from the
// service's own JSON API. No framework and no network beyond this origin, so it works offline.
"use strict";

const SVG_NS = "http://www.w3.org/2000/svg";
const SIZE = 800;
const MARGIN = 20;
const $ = (id) => document.getElementById(id);

let view = null; // what is drawn: see `missionView`
let projection = null;
let following = null;
let clicks = 0;
let drawing = null; // the vertices of a zone being drawn, as positions
let clock = 0; // the mission time drawn, seconds: moving threats and the aircraft are where they are then
let playing = null; // the animation frame of a mission being played

function setStatus(text, error = false) {
  $("status").textContent = text;
  $("status").className = error ? "error" : "";
}

async function call(method, path, body) {
  const headers = { accept: "application/json" };
  if (body !== undefined) headers["content-type"] = "application/json";
  const token = $("token").value.trim();
  if (token) headers.authorization = `Bearer ${token}`;
  const response = await fetch(path, {
    method,
    headers,
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const answer = response.status === 204 ? null : await response.json();
  if (!response.ok) {
    const field = answer && answer.field ? ` (${answer.field})` : "";
    throw new Error(`${response.status} ${answer ? answer.code : ""}: ${answer ? answer.detail : ""}${field}`);
  }
  return answer;
}

function readMission() {
  try {
    return JSON.parse($("mission").value);
  } catch (e) {
    throw new Error(`the mission is not valid JSON: ${e.message}`);
  }
}

// Positions to metres on a plane: local missions as they are, wgs84 ones with an
// equirectangular approximation at the map's centre (for drawing only).
function makeProjection(mission) {
  const b = mission.bounds;
  if (mission.frame !== "wgs84") {
    return { toPlane: (p) => p, toPosition: (q) => q, bounds: b };
  }
  const lat0 = (b.min[1] + b.max[1]) / 2;
  const kx = 111320 * Math.cos((lat0 * Math.PI) / 180);
  const ky = 110540;
  const toPlane = (p) => [(p[0] - b.min[0]) * kx, (p[1] - b.min[1]) * ky];
  const toPosition = (q) => [b.min[0] + q[0] / kx, b.min[1] + q[1] / ky];
  return { toPlane, toPosition, bounds: { min: toPlane(b.min), max: toPlane(b.max) } };
}

function screen() {
  const b = projection.bounds;
  const scale = (SIZE - 2 * MARGIN) / Math.max(b.max[0] - b.min[0], b.max[1] - b.min[1]);
  const x = (q) => MARGIN + (q[0] - b.min[0]) * scale;
  const y = (q) => MARGIN + (b.max[1] - q[1]) * scale;
  return { scale, x, y, at: (p) => { const q = projection.toPlane(p); return [x(q), y(q)]; } };
}

function element(name, attributes, parent) {
  const e = document.createElementNS(SVG_NS, name);
  for (const [k, v] of Object.entries(attributes)) e.setAttribute(k, v);
  parent.appendChild(e);
  return e;
}

function polyline(points, attributes, parent) {
  const s = screen();
  const coords = points.map((p) => s.at(p).map((c) => c.toFixed(1)).join(",")).join(" ");
  return element("polyline", { points: coords, fill: "none", ...attributes }, parent);
}

function marker(p, radius, attributes, parent, label) {
  const [cx, cy] = screen().at(p);
  element("circle", { cx, cy, r: radius, ...attributes }, parent);
  if (label) {
    const t = element("text", { x: cx + 6, y: cy - 6, "font-size": 13, "font-weight": "bold" }, parent);
    t.textContent = label;
  }
}

/** Points along a route's flown path, every 5° on its arcs (in `wgs84`, on a plane with
 * longitudes scaled by the cosine of the latitude). */
function flownPoints(route, mission) {
  if (!route || !route.path || route.path.length === 0) return route ? route.waypoints : null;
  const points = [route.path[0].start];
  // The time each point is flown, from the elements' t_start_s/t_end_s.
  const times = [route.path[0].t_start_s ?? 0];
  points.times = times;
  for (const e of route.path) {
    const before = points.length;
    if (e.kind === "arc") {
      const k = mission.frame === "wgs84" ? Math.cos((e.center[1] * Math.PI) / 180) : 1;
      const rel = (p) => [(p[0] - e.center[0]) * k, p[1] - e.center[1]];
      const [sx, sy] = rel(e.start);
      const [ex, ey] = rel(e.end);
      const sign = e.direction === "left" ? 1 : -1;
      const a0 = Math.atan2(sy, sx);
      const sweep = (((sign * (Math.atan2(ey, ex) - a0)) % (2 * Math.PI)) + 2 * Math.PI) % (2 * Math.PI);
      const r = Math.hypot(sx, sy);
      const n = Math.max(1, Math.ceil(sweep / (Math.PI / 36)));
      for (let i = 1; i < n; i++) {
        const a = a0 + (sign * sweep * i) / n;
        points.push([e.center[0] + (r * Math.cos(a)) / k, e.center[1] + r * Math.sin(a)]);
      }
    }
    points.push(e.end);
    const added = points.length - before;
    for (let i = 1; i <= added; i++) times.push((e.t_start_s ?? 0) + (((e.t_end_s ?? 0) - (e.t_start_s ?? 0)) * i) / added);
  }
  return points;
}

/** Where a timed route's aircraft is at time `t`: between the points flown either side. */
function aircraftAt(points, t) {
  const times = points && points.times;
  if (!times || times.length < 2) return null;
  if (t <= times[0]) return points[0];
  for (let i = 1; i < points.length; i++) {
    if (t <= times[i]) {
      const u = (t - times[i - 1]) / Math.max(times[i] - times[i - 1], 1e-9);
      return [0, 1].map((k) => points[i - 1][k] + (points[i][k] - points[i - 1][k]) * u);
    }
  }
  return points.at(-1);
}

/** A moving threat or zone's offset at time `t`, in the mission's frame (metres, or degrees
 * in `wgs84`), or null when it does not exist then. */
function offsetAt(item, t, mission) {
  if ((item.active_from_s ?? -Infinity) > t || (item.active_until_s ?? Infinity) < t) return null;
  const [vx, vy] = item.velocity_mps || [0, 0];
  if (mission.frame !== "wgs84") return [vx * t, vy * t];
  const lat = ((item.center || ringOf(item.polygon)[0])[1] * Math.PI) / 180;
  return [(vx * t) / (111320 * Math.cos(lat)), (vy * t) / 110540];
}

/** The item as it is at the clock: moved, or null when it does not exist then. */
function asNow(item, mission) {
  const off = offsetAt(item, clock, mission);
  if (!off) return null;
  const move = (p) => [p[0] + off[0], p[1] + off[1]];
  if (item.center) return { ...item, center: move(item.center) };
  return { ...item, polygon: ringOf(item.polygon).map(move) };
}

/** The times a view spans: its routes' first and last. */
function span() {
  const times = [view && view.flownRoute, view && view.staticRoute].map((r) => r && r.times).find((t) => t && t.length > 1);
  return times ? [times[0], times.at(-1)] : [0, 0];
}

function setClock(t) {
  clock = t;
  const [from, until] = span();
  $("clock").value = until > from ? Math.round((1000 * (t - from)) / (until - from)) : 0;
  $("clock-label").textContent = `${t.toFixed(0)} s`;
  draw();
}

function play() {
  if (playing) {
    cancelAnimationFrame(playing);
    playing = null;
    return;
  }
  const [from, until] = span();
  const began = performance.now();
  // The whole mission in ten seconds.
  const frame = (now) => {
    const t = Math.min(from + ((until - from) * (now - began)) / 10000, until);
    setClock(t);
    playing = t < until ? requestAnimationFrame(frame) : null;
  };
  playing = requestAnimationFrame(frame);
}

function drawThreat(t, radar, known, parent) {
  const s = screen();
  const [cx, cy] = s.at(t.center);
  const dash = known ? {} : { "stroke-dasharray": "6 4" };
  const opacity = known ? 0.35 : 0.18;
  element("circle", { cx, cy, r: (radar + t.r_max_m) * s.scale, fill: "#ffb74d", "fill-opacity": opacity, stroke: "#ef6c00", "data-kind": "exposure", ...dash }, parent);
  element("circle", { cx, cy, r: (radar + t.r_min_m) * s.scale, fill: "#e53935", "fill-opacity": opacity, stroke: "#b71c1c", "data-kind": "lethal", "data-threat": t.id, ...dash }, parent);
  const label = element("text", { x: cx + 4, y: cy - 4, "font-size": 11, fill: "#4e342e" }, parent);
  label.textContent = t.id;
}

// A ring as a request gives it: positions, or a GeoJSON Polygon's one ring.
function ringOf(polygon) {
  return Array.isArray(polygon) ? polygon : polygon.coordinates[0];
}

function drawZone(zone, known, parent) {
  const s = screen();
  const points = ringOf(zone.polygon).map((p) => s.at(p).join(",")).join(" ");
  const dash = known ? {} : { "stroke-dasharray": "6 4" };
  element("polygon", { points, fill: "#b71c1c", "fill-opacity": known ? 0.35 : 0.18, stroke: "#b71c1c", "data-kind": "no-fly-zone", "data-zone": zone.id, ...dash }, parent);
  const [x, y] = s.at(ringOf(zone.polygon)[0]);
  const label = element("text", { x: x + 4, y: y - 4, "font-size": 11, fill: "#4e342e" }, parent);
  label.textContent = zone.id;
}

// Unknown or detected items are zones when they have a polygon, threats otherwise.
function drawDetection(d, radar, known, parent) {
  if (d.polygon) drawZone(d, known, parent);
  else drawThreat(d, radar, known, parent);
}

function draw() {
  const map = $("map");
  map.replaceChildren();
  if (!view) return;
  projection = makeProjection(view.mission);
  const s = screen();
  const b = projection.bounds;
  element("rect", { x: s.x(b.min), y: s.y(b.max), width: s.x(b.max) - s.x(b.min), height: s.y(b.min) - s.y(b.max), fill: "#fff", stroke: "#333", "data-kind": "bounds" }, map);
  if (view.mission.operating_area) {
    const points = ringOf(view.mission.operating_area).map((p) => s.at(p).join(",")).join(" ");
    element("polygon", { points, fill: "none", stroke: "#2e7d32", "stroke-width": 1.5, "stroke-dasharray": "10 4", "data-kind": "operating-area" }, map);
  }
  const mission = view.mission;
  const now = (items) => (items || []).map((item) => asNow(item, mission)).filter(Boolean);
  for (const z of now(mission.no_fly_zones)) drawZone(z, true, map);
  const radar = mission.vehicle.radar_range_m;
  for (const t of now(mission.threats)) drawThreat(t, radar, true, map);
  for (const d of now(view.unknown)) drawDetection(d, radar, false, map);
  if (view.staticRoute) polyline(view.staticRoute, { stroke: "#1565c0", "stroke-width": 2, "stroke-dasharray": "8 5", "data-kind": "static-route" }, map);
  if (view.flownRoute) polyline(view.flownRoute, { stroke: "#2e7d32", "stroke-width": 2.5, "data-kind": "flown-route" }, map);
  view.detours.forEach((d, i) => {
    polyline(d.waypoints, { stroke: "#f57c00", "stroke-width": 2, "data-kind": "detour" }, map);
    marker(d.entry, 4, { fill: "#2e7d32", "data-kind": "detour-entry" }, map, `A${i + 1}`);
    marker(d.exit, 4, { fill: "#fff", stroke: "#2e7d32", "stroke-width": 2, "data-kind": "detour-exit" }, map, `B${i + 1}`);
  });
  if (drawing && drawing.length) {
    polyline(drawing.concat([drawing[0]]), { stroke: "#b71c1c", "stroke-width": 1.5, "stroke-dasharray": "3 3", "data-kind": "drawn-zone" }, map);
    for (const p of drawing) marker(p, 3, { fill: "#b71c1c", "data-kind": "drawn-vertex" }, map);
  }
  drawFleet(map);
  for (const v of view.violations || []) {
    const label = `${v.item ?? ""} ${v.class} ${v.depth_m.toFixed(1)} m`;
    marker(v.position, 7, { fill: "none", stroke: "#d50000", "stroke-width": 2.5, "stroke-dasharray": "2 2", "data-kind": "violation", "data-class": v.class }, map, label.trim());
  }
  const aircraft = aircraftAt(view.flownRoute || view.staticRoute, clock);
  if (aircraft) marker(aircraft, 5, { fill: "#0d47a1", stroke: "#fff", "data-kind": "aircraft" }, map);
  marker(view.mission.start, 6, { fill: "#000", "data-kind": "start" }, map, "start");
  marker(view.mission.goal, 6, { fill: "#fdd835", stroke: "#000", "data-kind": "goal" }, map, "goal");
}

/** The other aircraft of the followed session's airspace: their routes, where they are at the
 * clock (on the followed aircraft's clock: shifted by their departure times), and where the
 * followed route conflicts with them. */
function drawFleet(map) {
  for (const other of (view && view.fleet) || []) {
    polyline(other.points, { stroke: "#6a1b9a", "stroke-width": 1.5, "stroke-opacity": 0.7, "data-kind": "fleet-route", "data-uav": other.uavId }, map);
    const at = aircraftAt(other.points, clock - other.shift);
    if (at) marker(at, 4, { fill: "#6a1b9a", stroke: "#fff", "data-kind": "fleet-aircraft", "data-uav": other.uavId }, map, other.uavId);
  }
  for (const c of (view && view.conflicts) || []) {
    marker(c.position, 7, { fill: "none", stroke: "#d50000", "stroke-width": 2.5, "data-kind": "conflict", "data-uav": c.uav_id }, map, `⚠ ${c.uav_id} ${c.time_s.toFixed(0)} s`);
  }
}

/** Seconds from `mine`'s departure to `theirs'` (0 unless both give one). */
function departureShift(mine, theirs) {
  if (!mine.departure_time || !theirs.departure_time) return 0;
  return (Date.parse(theirs.departure_time) - Date.parse(mine.departure_time)) / 1000;
}

/** The other aircraft of `session`'s airspace, read from the service. */
async function fleetOf(session) {
  const airspace = await call("GET", `/v1/airspaces/${encodeURIComponent(session.airspace)}`);
  const others = Object.keys(airspace.aircraft).filter((id) => id !== session.uav_id);
  const sessions = await Promise.all(others.map((id) => call("GET", `/v1/sessions/${encodeURIComponent(id)}`).catch(() => null)));
  return sessions.filter(Boolean).map((s) => ({ uavId: s.uav_id, points: flownPoints(s.route, s.request), shift: departureShift(session.request, s.request) }));
}

function showMetrics(rows) {
  const body = $("metrics").querySelector("tbody");
  body.replaceChildren();
  for (const [name, value] of Object.entries(rows)) {
    if (value === null || value === undefined) continue;
    const tr = document.createElement("tr");
    const shown = typeof value === "number" ? (Number.isInteger(value) ? value : value.toFixed(1)) : value;
    tr.innerHTML = `<td></td><td></td>`;
    tr.children[0].textContent = name;
    tr.children[1].textContent = shown;
    body.appendChild(tr);
  }
}

function detoursOf(events) {
  return events.filter((e) => e.kind === "detour").map((e) => e.detour);
}

async function loadSample(n) {
  const response = await fetch(`/viewer/samples/paper-${n}.json`);
  const mission = await response.json();
  $("mission").value = JSON.stringify(mission, null, 2);
  view = { mission, unknown: mission.unknown_threats || [], staticRoute: null, flownRoute: null, detours: [] };
  setClock(0);
  setStatus(`paper mission ${n} loaded`);
}

async function simulate() {
  const mission = readMission();
  setStatus("simulating…");
  const report = await call("POST", "/v1/simulate", mission);
  view = {
    mission,
    unknown: mission.unknown_threats || [],
    staticRoute: flownPoints(report.static_route, mission),
    flownRoute: flownPoints(report.flown_route, mission),
    detours: detoursOf(report.events),
  };
  setClock(span()[0]);
  showMetrics({ outcome: report.outcome, detours: report.detours, ...report.metrics });
  setStatus(`simulated: ${report.outcome}, ${report.detours} detour(s)`);
}

async function plan() {
  const mission = readMission();
  const uavId = $("uav-id").value.trim();
  const body = { ...mission };
  delete body.unknown_threats;
  if (uavId) body.uav_id = uavId;
  setStatus("planning…");
  const planned = await call("POST", "/v1/plan", body);
  view = { mission, unknown: mission.unknown_threats || [], staticRoute: flownPoints(planned.route, mission), flownRoute: null, detours: [] };
  setClock(span()[0]);
  showMetrics({ algorithm: planned.algorithm, route_version: planned.route_version, ...planned.metrics });
  setStatus(`planned${uavId ? ` for ${uavId}, version ${planned.route_version}` : ""}`);
  await listSessions();
  if (uavId) follow(uavId);
}

function sessionView(session) {
  const detours = session.history.filter((h) => h.kind === "detoured").map((h) => h.detour);
  return { mission: session.request, unknown: [], staticRoute: null, flownRoute: flownPoints(session.route, session.request), detours };
}

async function showSession(uavId) {
  const session = await call("GET", `/v1/sessions/${encodeURIComponent(uavId)}`);
  view = { ...sessionView(session), fleet: await fleetOf(session), conflicts: session.conflicts || [] };
  // The clock stays where it was, within the route now in force.
  const [from, until] = span();
  setClock(Math.min(Math.max(clock, from), until));
  const fleet = view.fleet.length ? `; airspace ${session.airspace}: ${view.fleet.length} other aircraft, ${view.conflicts.length} conflict(s)` : "";
  $("following").textContent = `following ${uavId}: route version ${session.route_version}, ${session.history.length} change(s)${fleet}`;
  return session;
}

function follow(uavId) {
  if (following) {
    clearInterval(following.timer);
    if (following.events) following.events.close();
  }
  const refresh = () => showSession(uavId).catch((e) => setStatus(e.message, true));
  following = { uavId };
  return showSession(uavId).then((session) => {
    if (!following || following.uavId !== uavId) return session;
    if ($("token").value || typeof EventSource === "undefined") {
      // EventSource cannot send a bearer token: look every second instead.
      following.timer = setInterval(refresh, 1000);
    } else {
      // The airspace's event stream says when any of its routes changed.
      following.events = new EventSource(`/v1/airspaces/${encodeURIComponent(session.airspace)}/events`);
      following.events.addEventListener("route", refresh);
      following.events.addEventListener("conflict", refresh);
      // Fallen too far behind for the events kept: read everything afresh.
      following.events.addEventListener("resync", refresh);
    }
    return session;
  });
}

async function listSessions() {
  const sessions = await call("GET", "/v1/sessions");
  const list = $("sessions");
  list.replaceChildren();
  for (const s of sessions) {
    const li = document.createElement("li");
    li.textContent = `${s.uav_id} (v${s.route_version})`;
    li.dataset.uavId = s.uav_id;
    li.addEventListener("click", () => follow(s.uav_id).catch((e) => setStatus(e.message, true)));
    list.appendChild(li);
  }
}

// The position in the mission's frame under a click on the map.
function clickedPosition(event) {
  const rect = $("map").getBoundingClientRect();
  const sx = ((event.clientX - rect.left) / rect.width) * SIZE;
  const sy = ((event.clientY - rect.top) / rect.height) * SIZE;
  const s = screen();
  const b = projection.bounds;
  return projection.toPosition([b.min[0] + (sx - MARGIN) / s.scale, b.max[1] - (sy - MARGIN) / s.scale]);
}

// Replans the followed aircraft from its current position with one new detection.
async function replanWith(detection) {
  const uavId = following ? following.uavId : $("uav-id").value.trim();
  const session = await call("GET", `/v1/sessions/${encodeURIComponent(uavId)}`);
  setStatus("replanning…");
  const replanned = await call("POST", "/v1/replan", {
    uav_id: uavId,
    route_version: session.route_version,
    // From where the route in force begins, at the time it begins.
    pose: { position: session.route.waypoints[0], time_s: (session.route.eta_s || [0])[0] },
    detected_threats: [detection],
  });
  showMetrics({ route_version: replanned.route_version, detour: replanned.detour ? replanned.detour.method : "none", ...replanned.metrics });
  await follow(uavId);
  setStatus(replanned.detour ? `detour by ${replanned.detour.method}, version ${replanned.route_version}` : `${detection.id} does not touch the route`);
}

// A click adds a threat there and replans; while a zone is drawn, it adds a vertex instead.
async function clickMap(event) {
  if (!view || !projection) return;
  const position = clickedPosition(event);
  if (drawing) {
    drawing.push(position);
    draw();
    setStatus(`zone: ${drawing.length} vertices (close it to replan)`);
    return;
  }
  clicks += 1;
  await replanWith({ id: `clicked-${clicks}`, center: position, r_min_m: Number($("r-min").value), r_max_m: Number($("r-max").value) });
}

// The zone button starts a zone, then closes it: the drawn polygon is sent as a detection.
async function toggleZone() {
  if (!drawing) {
    drawing = [];
    $("zone").textContent = "Close zone";
    setStatus("click the zone's vertices on the map");
    return;
  }
  const polygon = drawing;
  drawing = null;
  $("zone").textContent = "Draw zone";
  draw();
  if (polygon.length < 3) {
    setStatus("a zone needs three vertices", true);
    return;
  }
  clicks += 1;
  await replanWith({ id: `drawn-${clicks}`, polygon });
}

/** The world of `mission` as `POST /v1/validate` takes it (a plan request's world fields). */
function worldOf(mission) {
  const world = {};
  for (const k of ["frame", "origin", "bounds", "threats", "no_fly_zones", "operating_area", "geofence", "vehicle", "departure_time"]) {
    if (mission[k] !== undefined) world[k] = mission[k];
  }
  return world;
}

/** Validates a dropped or chosen file (a QGroundControl plan, or a GeoJSON line, feature or
 * collection holding one) in the world shown, and draws what the autopilot flies. */
async function validateFile(file) {
  let content;
  try {
    content = JSON.parse(await file.text());
  } catch (e) {
    throw new Error(`${file.name} is not JSON: ${e.message}`);
  }
  const mission = view ? view.mission : readMission();
  const body = worldOf(mission);
  if (content.fileType === "Plan") {
    body.qgc_plan = content;
  } else if (content.type === "FeatureCollection") {
    body.geojson = (content.features || []).find((f) => f.geometry && f.geometry.type === "LineString");
    if (!body.geojson) throw new Error(`${file.name} holds no LineString`);
  } else if (content.type === "LineString" || content.type === "Feature") {
    body.geojson = content;
  } else {
    throw new Error(`${file.name} is neither a QGroundControl plan nor a GeoJSON line`);
  }
  setStatus(`validating ${file.name}…`);
  const answer = await call("POST", "/v1/validate", body);
  view = { mission, unknown: [], staticRoute: null, flownRoute: flownPoints({ path: answer.path, waypoints: [] }, mission), detours: [], violations: answer.violations };
  setClock(span()[0]);
  const certificate = answer.certificate;
  const clearances = Object.fromEntries(certificate.clearances.map((c) => [`${c.class} clearance (m)`, c.min_clearance_m]));
  showMetrics({ safe: certificate.safe ? "yes" : "no", violations: answer.violations.length, ...clearances, "tightest turn (m)": certificate.min_turn_radius_m });
  const list = $("violations");
  list.replaceChildren();
  for (const v of answer.violations) {
    const li = document.createElement("li");
    li.textContent = `${v.item === undefined ? "" : `item ${v.item}: `}${v.class}${v.object_id ? ` ${v.object_id}` : ""}, ${v.depth_m.toFixed(1)} m deep at ${v.time_s.toFixed(0)} s`;
    li.dataset.class = v.class;
    list.appendChild(li);
  }
  setStatus(`${file.name}: ${certificate.safe ? "safe as flown" : `unsafe, ${answer.violations.length} violation(s)`}`);
}

function guarded(action) {
  return (...args) => action(...args).catch((e) => setStatus(e.message, true));
}

$("sample").addEventListener("change", guarded(async (e) => { if (e.target.value) await loadSample(e.target.value); }));
$("simulate").addEventListener("click", guarded(simulate));
$("play").addEventListener("click", play);
$("clock").addEventListener("input", (e) => {
  const [from, until] = span();
  setClock(from + ((until - from) * Number(e.target.value)) / 1000);
});
$("plan").addEventListener("click", guarded(plan));
$("refresh").addEventListener("click", guarded(listSessions));
$("map").addEventListener("click", guarded(clickMap));
$("zone").addEventListener("click", guarded(toggleZone));
$("validate-file").addEventListener("change", guarded(async (e) => { if (e.target.files[0]) await validateFile(e.target.files[0]); }));
$("map-panel").addEventListener("dragover", (e) => e.preventDefault());
$("map-panel").addEventListener("drop", (e) => {
  e.preventDefault();
  const file = e.dataTransfer && e.dataTransfer.files[0];
  if (file) guarded(validateFile)(file);
});
$("token").value = localStorage.getItem("uav-planner-token") || "";
$("token").addEventListener("change", () => localStorage.setItem("uav-planner-token", $("token").value));
guarded(listSessions)();
