#!/usr/bin/env python3
"""Times a stored plan as sessions accumulate, as a client sees it.

Usage: scripts/sessions_scale.py BASE_URL 10,100,1000,10000

For each count, stores paper mission 1 (examples/scenarios/paper-1.json, its world only) for
new aircraft `seed-*` from 8 threads until that many sessions are stored, then plans it 60
times for 10 aircraft `probe-0..9` one at a time and prints the p50/p95 wall-clock time. The
plans name no airspace: each flies alone. Standard library only.
"""

import concurrent.futures
import json
import pathlib
import sys
import time
import urllib.error
import urllib.request

WORLD = ("bounds", "start", "goal", "vehicle", "threats")


def main():
    base, counts = sys.argv[1], [int(c) for c in sys.argv[2].split(",")]
    scenario = pathlib.Path(__file__).parent.parent / "examples/scenarios/paper-1.json"
    world = {k: v for k, v in json.loads(scenario.read_text()).items() if k in WORLD}

    def post(uav):
        body = json.dumps(dict(world, uav_id=uav)).encode()
        request = urllib.request.Request(
            f"{base}/v1/plan", data=body, headers={"content-type": "application/json"})
        began = time.perf_counter()
        try:
            with urllib.request.urlopen(request) as response:
                status = response.status
                response.read()
        except urllib.error.HTTPError as e:
            status = e.code
        return status, (time.perf_counter() - began) * 1000.0

    stored = 0
    for count in counts:
        with concurrent.futures.ThreadPoolExecutor(8) as pool:
            seeded = list(pool.map(post, [f"seed-{i}" for i in range(stored, count)]))
        failed = sum(1 for status, _ in seeded if status != 200)
        stored = count
        times = []
        for k in range(60):
            status, spent = post(f"probe-{k % 10}")
            if status != 200:
                sys.exit(f"probe-{k % 10}: {status}")
            times.append(spent)
        times.sort()
        print(f"sessions {count}: stored-plan p50 {times[30]:.2f} ms, p95 {times[57]:.2f} ms"
              f" ({failed} seeding writes refused)")


if __name__ == "__main__":
    main()
