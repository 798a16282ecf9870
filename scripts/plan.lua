-- wrk script: POST a scenario file to /v1/plan. Usage:
--   wrk -t2 -c64 -d20s -s scripts/plan.lua http://127.0.0.1:8080/v1/plan -- examples/scenarios/paper-3.json
local body
function init(args)
  local f = assert(io.open(args[1] or "examples/scenarios/paper-3.json", "r"))
  body = f:read("*a")
  f:close()
end
function request()
  return wrk.format("POST", nil, { ["Content-Type"] = "application/json" }, body)
end
function done(summary, latency, requests)
  io.write(string.format("non-2xx or errors: %d\n",
    summary.errors.status + summary.errors.connect + summary.errors.read + summary.errors.write + summary.errors.timeout))
  for _, p in pairs({ 50, 90, 99 }) do
    io.write(string.format("p%d: %.2f ms\n", p, latency:percentile(p) / 1000))
  end
end
