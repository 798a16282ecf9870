-- wrk script: a mixed ground-station workload over 100 aircraft uav-0..uav-99 (plan them
-- first): plan with a session, replan with a detected threat, read a session, list sessions.
--   wrk -t1 -c128 -d60s -s scripts/mixed.lua http://127.0.0.1:8080 -- examples/scenarios/paper-1.json
local plan_body
local counter = 0
function init(args)
  local f = assert(io.open(args[1] or "examples/scenarios/paper-1.json", "r"))
  plan_body = f:read("*a"):gsub("^%s*{", '{"uav_id": "UAV", ', 1)
  f:close()
end
function request()
  counter = counter + 1
  local uav = "uav-" .. (counter % 100)
  local kind = counter % 4
  local json = { ["Content-Type"] = "application/json" }
  if kind == 0 then
    return wrk.format("POST", "/v1/plan", json, (plan_body:gsub("UAV", uav, 1)))
  elseif kind == 1 then
    local body = '{"uav_id": "' .. uav .. '", "pose": {"position": [24000, 28000], "heading_deg": 40},'
      .. ' "detected_threats": [{"id": "unknown-1", "center": [30000, 35000], "r_min_m": 4000, "r_max_m": 7000}]}'
    return wrk.format("POST", "/v1/replan", json, body)
  elseif kind == 2 then
    return wrk.format("GET", "/v1/sessions/" .. uav)
  else
    return wrk.format("GET", "/v1/sessions")
  end
end
function done(summary, latency, requests)
  io.write(string.format("requests: %d, non-2xx or errors: %d\n", summary.requests,
    summary.errors.status + summary.errors.connect + summary.errors.read + summary.errors.write + summary.errors.timeout))
  for _, p in pairs({ 50, 99 }) do
    io.write(string.format("p%d: %.2f ms\n", p, latency:percentile(p) / 1000))
  end
end
