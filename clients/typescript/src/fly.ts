// Paper mission 1 flown through the generated TypeScript client (openapi-typescript types,
// openapi-fetch calls): plan with a `uav_id`, fly the route step by step, report each unknown
// threat that comes within sensing range through /v1/replan, then read the session back.
// Usage: node dist/src/fly.js BASE_URL SCENARIO.json
import { readFileSync } from "node:fs";
import createClient from "openapi-fetch";
import type { components, paths } from "../generated/schema.js";

type Threat = components["schemas"]["Threat"];
type Point = number[];

const [baseUrl, scenarioPath] = process.argv.slice(2);
if (!baseUrl || !scenarioPath) throw new Error("usage: fly.js BASE_URL SCENARIO.json");
const client = createClient<paths>({ baseUrl });
const mission = JSON.parse(readFileSync(scenarioPath, "utf8"));
const uavId = "typescript-client";

function fail(message: string): never {
  throw new Error(message);
}

const distance = (a: Point, b: Point) => Math.hypot(a[0] - b[0], a[1] - b[1]);

const planned = await client.POST("/v1/plan", { body: { ...mission, uav_id: uavId } });
if (!planned.data) fail(`plan: ${JSON.stringify(planned.error)}`);
let version = planned.data.route_version ?? fail("the plan was not stored");
let ahead: Point[] = planned.data.route.waypoints;
let unknown: Threat[] = mission.unknown_threats;
const sensing = mission.vehicle.radar_range_m;
const step: number = mission.vehicle.step_m;
let detours = 0;
for (let moves = 0; ahead.length >= 2; moves++) {
  if (moves > 10_000) fail("the flight did not end");
  const here = ahead[0];
  const sensed = unknown.filter((t) => distance(here, t.center) <= sensing + t.r_max_m);
  unknown = unknown.filter((t) => !sensed.includes(t));
  if (sensed.length > 0) {
    const replanned = await client.POST("/v1/replan", {
      body: { uav_id: uavId, route_version: version, pose: { position: here }, detected_threats: sensed },
    });
    if (!replanned.data) fail(`replan: ${JSON.stringify(replanned.error)}`);
    if (replanned.data.detour) detours += 1;
    version = replanned.data.route_version;
    ahead = replanned.data.route.waypoints;
  }
  let left = step;
  while (ahead.length >= 2) {
    const leg = distance(ahead[0], ahead[1]);
    if (leg > left) {
      const t = left / leg;
      ahead[0] = [ahead[0][0] + (ahead[1][0] - ahead[0][0]) * t, ahead[0][1] + (ahead[1][1] - ahead[0][1]) * t];
      break;
    }
    left -= leg;
    ahead.shift();
  }
}
if (distance(ahead[0], mission.goal) > 1e-6) fail(`ended at ${ahead[0]}, not the goal`);
if (detours < 1) fail("mission 1 needs a detour");
const session = await client.GET("/v1/sessions/{uav_id}", { params: { path: { uav_id: uavId } } });
if (!session.data) fail(`session: ${JSON.stringify(session.error)}`);
if (session.data.route_version !== version) fail(`session at version ${session.data.route_version}, flown ${version}`);
const detoured = session.data.history.filter((h) => h.kind === "detoured").length;
if (detoured !== detours) fail(`session history has ${detoured} detours, flown ${detours}`);
console.log(`typescript client: mission 1 reached the goal with ${detours} detours, route version ${version}`);
