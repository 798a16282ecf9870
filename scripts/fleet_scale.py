#!/usr/bin/env python3
"""Times a stored, deconflicted plan across an airspace holding N aircraft, as a client sees it.

Usage: scripts/fleet_scale.py BASE_URL N [PLANS] [HOURS]

Seeds N aircraft into the airspace `scale-N-HOURS` of the service at BASE_URL (each a straight
line across a 300 km square, east-west or north-south, at 40-80 m/s, departing over HOURS
hours (default 1), with bounds of its own 10 km around its line, planned without
deconfliction), then plans PLANS (default 20) aircraft diagonally across the whole square,
on parallel lines 2.1 km apart (240-420 km long), departing within the first hour, with deconfliction, stored, and prints the
seeding time and the plans' p50/p95/max wall-clock time and outcomes. Standard library only;
the same seed every run.
"""

import datetime
import json
import random
import sys
import time
import urllib.error
import urllib.request

SIDE = 300_000.0


def post(base, body):
    request = urllib.request.Request(
        f"{base}/v1/plan",
        data=json.dumps(body).encode(),
        headers={"content-type": "application/json"},
    )
    began = time.perf_counter()
    try:
        with urllib.request.urlopen(request) as response:
            status, answer = response.status, json.load(response)
    except urllib.error.HTTPError as e:
        status, answer = e.code, json.load(e)
    return status, answer, time.perf_counter() - began


def vehicle(speed):
    return {"speed_mps": speed, "min_turn_radius_m": 1000.0, "max_turn_angle_deg": 30.0,
            "step_m": 1000.0, "radar_range_m": 0.0}


def departure(offset):
    at = datetime.datetime(2026, 12, 23, 10, tzinfo=datetime.timezone.utc)
    return (at + datetime.timedelta(seconds=offset)).strftime("%Y-%m-%dT%H:%M:%SZ")


def main():
    base, count = sys.argv[1], int(sys.argv[2])
    plans = int(sys.argv[3]) if len(sys.argv) > 3 else 20
    hours = int(sys.argv[4]) if len(sys.argv) > 4 else 1
    airspace = f"scale-{count}-{hours}"
    rng = random.Random(7)
    began = time.perf_counter()
    for i in range(count):
        across = rng.uniform(5_000.0, SIDE - 5_000.0)
        if rng.random() < 0.5:
            start, goal = [1_000.0, across], [SIDE - 1_000.0, across]
        else:
            start, goal = [across, 1_000.0], [across, SIDE - 1_000.0]
        if rng.random() < 0.5:
            start, goal = goal, start
        low = [min(start[0], goal[0]) - 5_000.0, min(start[1], goal[1]) - 5_000.0]
        high = [max(start[0], goal[0]) + 5_000.0, max(start[1], goal[1]) + 5_000.0]
        heading = (90.0 if goal[0] > start[0] else 270.0) if start[1] == goal[1] else (
            0.0 if goal[1] > start[1] else 180.0)
        body = {"uav_id": f"{airspace}-s{i}", "airspace": airspace, "bounds": {"min": low, "max": high},
                "start": start, "goal": goal, "start_heading_deg": heading,
                "vehicle": vehicle(rng.uniform(40.0, 80.0)), "threats": [],
                "departure_time": departure(rng.randrange(3600 * hours))}
        status, answer, _ = post(base, body)
        if status != 200:
            sys.exit(f"seeding s{i}: {status} {answer}")
    seeded = time.perf_counter() - began
    times, outcomes = [], {}
    for k in range(plans):
        body = {"uav_id": f"{airspace}-probe-{k}", "airspace": airspace, "deconflict": True,
                "bounds": {"min": [0.0, 0.0], "max": [SIDE, SIDE]},
                "start": [2_000.0, 2_000.0 + 3_000.0 * k],
                "goal": [SIDE - 2_000.0 - 3_000.0 * k, SIDE - 2_000.0],
                "vehicle": vehicle(60.0), "threats": [],
                "departure_time": departure(rng.randrange(3600))}
        status, answer, spent = post(base, body)
        times.append(spent)
        key = str(status) if status == 200 else f"{status} {answer.get('code')}"
        outcomes[key] = outcomes.get(key, 0) + 1
    times.sort()
    pick = lambda q: times[min(len(times) - 1, int(q * len(times)))] * 1000.0
    print(f"aircraft {count} over {hours} h: seeded in {seeded:.1f} s; {plans} deconflicted stored plans: "
          f"p50 {pick(0.5):.1f} ms, p95 {pick(0.95):.1f} ms, max {times[-1] * 1000.0:.1f} ms; "
          f"outcomes {outcomes}")


if __name__ == "__main__":
    main()
