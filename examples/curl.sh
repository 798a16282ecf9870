#!/usr/bin/env bash
# A walk through the API with curl: plan a route for an aircraft, report a threat its radar
# found, read the session. Start the service first: `cargo run --release -- serve`.
set -euo pipefail
base="${UAV_PLANNER_URL:-http://127.0.0.1:8080}"
here="$(dirname "$0")"

echo "== plan paper mission 1 as aircraft uav-1"
python3 - "$here/scenarios/paper-1.json" > /tmp/uav-1-plan.json <<'PY'
import json, sys
mission = json.load(open(sys.argv[1]))
mission["uav_id"] = "uav-1"
print(json.dumps(mission))
PY
curl -sS -X POST "$base/v1/plan" -H 'content-type: application/json' \
  --data @/tmp/uav-1-plan.json | python3 -c 'import json,sys; d=json.load(sys.stdin); print("version", d["route_version"], "length", round(d["metrics"]["length_m"]), "m")'

echo "== the radar finds unknown-1 ahead; replan from the current pose"
curl -sS -X POST "$base/v1/replan" -H 'content-type: application/json' -d '{
  "uav_id": "uav-1", "route_version": 1,
  "pose": {"position": [24000, 28000], "heading_deg": 40},
  "detected_threats": [{"id": "unknown-1", "center": [30000, 35000], "r_min_m": 4000, "r_max_m": 7000}]
}' | python3 -c 'import json,sys; d=json.load(sys.stdin); print("version", d["route_version"], "detour by", d["detour"]["method"], "rejoining at", d["detour"]["exit"])'

echo "== the session"
curl -sS "$base/v1/sessions/uav-1" | python3 -c 'import json,sys; d=json.load(sys.stdin); print("version", d["route_version"], "history", [h["kind"] for h in d["history"]])'

echo "== an error is a problem document"
curl -sS -X POST "$base/v1/replan" -H 'content-type: application/json' -d '{
  "uav_id": "uav-1", "route_version": 1, "pose": {"position": [24000, 28000]}}'
echo
