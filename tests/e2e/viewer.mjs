// The viewer end to end in headless Chromium: loads the page from a running server, runs paper
// mission 1 and checks the drawn route and detour markers and the clock (the aircraft and a
// moving threat where they are at the time chosen), then plans it as an aircraft,
// clicks a threat onto the route and draws a zone across it, and checks the replanned detours;
// then another aircraft of the airspace is planned and must be drawn from the airspace's event
// stream. Nothing may come from another origin. Usage: node viewer.mjs BASE_URL [SCREENSHOT.png]
import assert from "node:assert/strict";
import { chromium } from "playwright-core";

const [base, screenshot] = process.argv.slice(2);
assert.ok(base, "usage: node viewer.mjs BASE_URL [SCREENSHOT.png]");

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
  args: [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
  ],
});

/** The `[x, y]` viewBox coordinates of a polyline's points. */
async function polylinePoints(page, selector) {
  const text = await page.getAttribute(selector, "points");
  return text.trim().split(" ").map((pair) => pair.split(",").map(Number));
}

async function centre(page, selector) {
  const circle = page.locator(selector).first();
  return [Number(await circle.getAttribute("cx")), Number(await circle.getAttribute("cy"))];
}

/** Distance from `p` to the nearest segment of a polyline. */
function distanceToPolyline(points, p) {
  let best = Infinity;
  for (let i = 1; i < points.length; i++) {
    const [a, b] = [points[i - 1], points[i]];
    const [dx, dy] = [b[0] - a[0], b[1] - a[1]];
    const u = Math.max(0, Math.min(1, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy || 1)));
    best = Math.min(best, Math.hypot(p[0] - a[0] - u * dx, p[1] - a[1] - u * dy));
  }
  return best;
}

function near(a, b, what) {
  assert.ok(Math.hypot(a[0] - b[0], a[1] - b[1]) < 1.5, `${what}: ${a} is not at ${b}`);
}

try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 1000 } });
  const problems = [];
  page.on("pageerror", (e) => problems.push(`page error: ${e.message}`));
  page.on("console", (m) => m.type() === "error" && problems.push(`console: ${m.text()}`));
  page.on("request", (r) => !r.url().startsWith(base) && problems.push(`foreign request: ${r.url()}`));

  await page.goto(`${base}/`);
  await page.selectOption("#sample", "1");
  await page.waitForSelector('[data-kind="start"]');
  assert.equal(await page.locator('[data-kind="lethal"]').count(), 4, "two known, two unknown threats");

  await page.click("#simulate");
  await page.waitForSelector('[data-kind="flown-route"]');
  await page.waitForFunction(() => document.getElementById("status").textContent.startsWith("simulated"));
  assert.match(await page.textContent("#status"), /reaches_goal, 2 detour/);
  assert.equal(await page.locator('[data-kind="detour-entry"]').count(), 2, "A1 and A2 drawn");
  assert.equal(await page.locator('[data-kind="detour-exit"]').count(), 2, "B1 and B2 drawn");
  assert.equal(await page.locator('[data-kind="detour"]').count(), 2);
  const flown = await polylinePoints(page, '[data-kind="flown-route"]');
  assert.ok(flown.length > 20, `${flown.length} points`);
  for (const [x, y] of flown) assert.ok(x >= 0 && x <= 800 && y >= 0 && y <= 800, "inside the map");
  near(flown[0], await centre(page, '[data-kind="start"]'), "the flown route starts at the start");
  near(flown.at(-1), await centre(page, '[data-kind="goal"]'), "the flown route ends at the goal");
  assert.ok(await page.locator('[data-kind="static-route"]').count() === 1);
  assert.match(await page.textContent("#metrics"), /length_m/);
  // The clock: at the start the aircraft is on the start; half way through the mission it
  // is on the flown route, away from the start.
  near(await centre(page, '[data-kind="aircraft"]'), await centre(page, '[data-kind="start"]'), "the aircraft at t = 0");
  await page.locator("#clock").fill("500");
  const halfway = await centre(page, '[data-kind="aircraft"]');
  assert.match(await page.textContent("#clock-label"), /^\d+ s$/);
  assert.ok(distanceToPolyline(flown, halfway) < 1, `the aircraft ${halfway} is on the flown route`);
  assert.ok(Math.hypot(halfway[0] - flown[0][0], halfway[1] - flown[0][1]) > 50, "and has moved");
  // A threat that moves is drawn where it is at the clock.
  const moving = JSON.parse(await page.inputValue("#mission"));
  moving.threats[0].velocity_mps = [0, 20];
  await page.fill("#mission", JSON.stringify(moving));
  await page.click("#simulate");
  await page.waitForFunction(() => document.getElementById("status").textContent.startsWith("simulated"));
  const at = (id) => centre(page, `[data-kind="lethal"][data-threat="${id}"]`);
  const before = await at(moving.threats[0].id);
  await page.locator("#clock").fill("1000");
  const after = await at(moving.threats[0].id);
  assert.ok(after[1] < before[1] - 10, `the threat moved north on the map: ${before} -> ${after}`);
  await page.locator("#clock").fill("0");
  if (screenshot) await page.screenshot({ path: screenshot, fullPage: true });

  // As an aircraft of an airspace (one that names none flies alone): plan, then click a
  // threat onto the route 40% along it.
  const flying = JSON.parse(await page.inputValue("#mission"));
  flying.airspace = "e2e";
  await page.fill("#mission", JSON.stringify(flying));
  await page.fill("#uav-id", "e2e-viewer");
  await page.click("#plan");
  await page.waitForFunction(() => document.getElementById("following").textContent.includes("e2e-viewer"));
  assert.ok(await page.locator('#sessions li[data-uav-id="e2e-viewer"]').count() === 1, "listed");
  const route = await polylinePoints(page, '[data-kind="flown-route"]');
  const [x, y] = route[Math.floor(route.length * 0.4)];
  const box = await page.locator("#map").boundingBox();
  await page.mouse.click(box.x + (x / 800) * box.width, box.y + (y / 800) * box.height);
  await page.waitForSelector('[data-kind="detour-entry"]');
  // The airspace's event stream may redraw the session before the replan's answer is in.
  await page.waitForFunction(() => /detour by/.test(document.getElementById("status").textContent));
  assert.match(await page.textContent("#following"), /route version 2/);
  assert.ok(await page.locator('[data-threat="clicked-1"]').count() === 1, "the clicked threat is drawn");

  // A zone drawn round a point 75% along the new route: four clicks, then close it.
  const now = await polylinePoints(page, '[data-kind="flown-route"]');
  const [zx, zy] = now[Math.floor(now.length * 0.75)];
  await page.click("#zone");
  for (const [dx, dy] of [[-20, -20], [20, -20], [20, 20], [-20, 20]]) {
    await page.mouse.click(box.x + ((zx + dx) / 800) * box.width, box.y + ((zy + dy) / 800) * box.height);
  }
  assert.equal(await page.locator('[data-kind="drawn-vertex"]').count(), 4, "the vertices are drawn");
  await page.click("#zone");
  await page.waitForFunction(() => document.getElementById("following").textContent.includes("route version 3"));
  // The airspace's event stream may redraw the session before the replan's answer is in.
  await page.waitForFunction(() => /detour by/.test(document.getElementById("status").textContent));
  assert.equal(await page.locator('[data-kind="no-fly-zone"][data-zone="drawn-2"]').count(), 1, "the zone is drawn");

  // Another aircraft of the airspace, planned by another station: the airspace's event
  // stream makes the viewer draw it (no polling without a token), where it is at the clock.
  const other = JSON.parse(await page.inputValue("#mission"));
  delete other.unknown_threats;
  [other.start, other.goal] = [other.goal, other.start];
  delete other.start_heading_deg;
  other.uav_id = "e2e-other";
  const planned = await page.evaluate(async (body) => {
    const response = await fetch("/v1/plan", { method: "POST", headers: { "content-type": "application/json" }, body: JSON.stringify(body) });
    return response.status;
  }, other);
  assert.equal(planned, 200);
  await page.waitForSelector('[data-kind="fleet-route"][data-uav="e2e-other"]', { timeout: 10000 });
  assert.match(await page.textContent("#following"), /other aircraft/);
  await page.locator("#clock").fill("300");
  assert.equal(await page.locator('[data-kind="fleet-aircraft"][data-uav="e2e-other"]').count(), 1, "the other aircraft is drawn at the clock");

  // A GeoJSON line straight through the mission's first threat, chosen as a file: validated
  // in the world shown, its violation drawn and listed at the leg that enters it.
  const world = JSON.parse(await page.inputValue("#mission"));
  const line = { type: "LineString", coordinates: [world.start, world.threats[0].center, world.goal] };
  await page.setInputFiles("#validate-file", { name: "through.geojson", mimeType: "application/geo+json", buffer: Buffer.from(JSON.stringify(line)) });
  await page.waitForSelector('[data-kind="violation"][data-class="lethal"]');
  assert.match(await page.textContent("#violations"), /item \d+: lethal/);
  assert.match(await page.textContent("#status"), /unsafe/);

  assert.deepEqual(problems, []);
  console.log("viewer e2e: paper mission 1 drawn with 2 detours; a clicked threat and a drawn zone replanned; another aircraft of the airspace drawn from its event stream; a GeoJSON line validated with its violation drawn");
} finally {
  await browser.close();
}
