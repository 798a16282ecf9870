#!/usr/bin/env python3
"""Asked against answered: each kind of heavy work posted with a deadline, timed as a client sees it.

Usage: scripts/deadlines.py BASE_URL [REPEATS]

For each kind of work (the largest admitted polygons, a comb zone whose teeth a search must go
round, the most moving threats, a mission among moving zones, a deconflicted plan among 300
aircraft) and each `timeout_ms` of 100 and 1000, posts the request REPEATS times (default 5)
to the service at BASE_URL and prints a Markdown table row: the kind, the deadline asked, the
answered wall-clock p50 and max, and the outcomes. Standard library only; no randomness.
"""

import json
import math
import sys
import time
import urllib.error
import urllib.request

VEHICLE = {"speed_mps": 50.0, "min_turn_radius_m": 2000.0, "max_turn_angle_deg": 30.0,
           "step_m": 1000.0, "radar_range_m": 0.0}
WORLD = {"bounds": {"min": [0, 0], "max": [100_000, 100_000]}, "vehicle": VEHICLE, "threats": []}


def post(base, path, body):
    request = urllib.request.Request(f"{base}{path}", data=json.dumps(body).encode(),
                                     headers={"content-type": "application/json"})
    began = time.perf_counter()
    try:
        with urllib.request.urlopen(request, timeout=600) as response:
            status, answer = response.status, json.load(response)
    except urllib.error.HTTPError as e:
        status, answer = e.code, json.load(e)
    return status, answer, (time.perf_counter() - began) * 1000.0


def ring(cx, cy, radius, count, wobble=0.0):
    return [[cx + (radius + wobble * math.sin(17 * a)) * math.cos(a),
             cy + (radius + wobble * math.sin(17 * a)) * math.sin(a)]
            for a in (2 * math.pi * k / count for k in range(count))]


def zones(timeout):
    """20 zones of 1000 vertices (the most a request holds) across the way."""
    polygons = [{"id": f"z{i}", "polygon": ring(15_000 + (i % 5) * 18_000, 15_000 + (i // 5) * 25_000,
                                                5_000 + 300 * (i % 3), 1000, 100.0)}
                for i in range(20)]
    return dict(WORLD, start=[1_000, 1_000], goal=[99_000, 99_000], no_fly_zones=polygons,
                limits={"timeout_ms": timeout})


def comb(timeout):
    """One 753-vertex comb whose 188 teeth hang across the way: searched, never flown through."""
    points, x0, width = [], 30_000.0, 40_000.0 / 188
    for k in range(188):
        a = x0 + k * width
        points += [[a, 30_000], [a + width / 2, 30_000], [a + width / 2, 62_000]]
        if k < 187:
            points.append([a + width, 62_000])
    points += [[x0 + 40_000, 63_000], [x0, 63_000]]
    return dict(WORLD, start=[5_000, 50_000], goal=[95_000, 56_000],
                no_fly_zones=[{"id": "comb", "polygon": points}], limits={"timeout_ms": timeout})


def moving_threats(timeout):
    """2000 threats (the most a request holds), each moving, in a 100 km square."""
    threats = [{"id": f"t{i}", "center": [5_000 + (i % 45) * 2_100, 5_000 + (i // 45) * 2_100],
                "r_min_m": 300.0, "r_max_m": 400.0,
                "velocity_mps": [10.0 * math.cos(i), 10.0 * math.sin(i)]}
               for i in range(2000)]
    return dict(WORLD, start=[1_000, 1_000], goal=[99_000, 99_000], threats=threats,
                limits={"timeout_ms": timeout})


def mission(timeout):
    """A mission among ten moving, windowed zones of 1000 vertices, two unknown until sensed."""
    def zone(i):
        return {"id": f"m{i}", "polygon": ring(15_000 + 8_000 * i, 30_000 + 5_000 * (i % 4), 2_500, 1000, 80.0),
                "velocity_mps": [0.0, 5.0 * (-1) ** i], "active_from_s": 60.0 * i,
                "active_until_s": 4_000.0}
    return dict(WORLD, start=[1_000, 40_000], goal=[99_000, 45_000],
                vehicle=dict(VEHICLE, radar_range_m=3_000.0),
                no_fly_zones=[zone(i) for i in range(8)],
                unknown_threats=[zone(8), zone(9)], limits={"timeout_ms": timeout})


def seed_airspace(base, count):
    """`count` aircraft crossing a 100 km square north-south, departing over an hour."""
    for i in range(count):
        x = 4_000.0 + (i * 92_000.0 / count)
        body = dict(WORLD, uav_id=f"deadline-s{i}", airspace="deadlines", start=[x, 1_000],
                    goal=[x, 99_000], start_heading_deg=0.0,
                    departure_time=f"2026-12-24T10:{i % 60:02d}:00Z")
        status, answer, _ = post(base, "/v1/plan", body)
        if status != 200:
            sys.exit(f"seeding {i}: {status} {answer}")


def among_aircraft(timeout):
    """A deconflicted, stored plan west to east across the 300 seeded aircraft."""
    return dict(WORLD, uav_id="deadline-probe", airspace="deadlines", deconflict=True,
                start=[500, 50_000], goal=[99_500, 50_000], start_heading_deg=90.0,
                departure_time="2026-12-24T10:20:00Z", limits={"timeout_ms": timeout})


KINDS = [
    ("20 zones x 1000 vertices", "/v1/plan", zones),
    ("753-vertex comb", "/v1/plan", comb),
    ("2000 moving threats", "/v1/plan", moving_threats),
    ("mission, 10 moving 1000-vertex zones", "/v1/simulate", mission),
    ("deconflicted among 300 aircraft", "/v1/plan", among_aircraft),
]


def main():
    base = sys.argv[1]
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    seed_airspace(base, 300)
    print("| work | asked | answered p50 | answered max | outcomes |")
    print("|---|---|---|---|---|")
    for name, path, build in KINDS:
        for timeout in (100, 1000):
            times, outcomes = [], {}
            for _ in range(repeats):
                status, answer, spent = post(base, path, build(timeout))
                times.append(spent)
                key = str(status) if status == 200 else f"{status} {answer.get('code')}"
                outcomes[key] = outcomes.get(key, 0) + 1
            times.sort()
            print(f"| {name} | {timeout} ms | {times[len(times) // 2]:.0f} ms | {times[-1]:.0f} ms | "
                  + ", ".join(f"{k}: {v}" for k, v in sorted(outcomes.items())) + " |")


if __name__ == "__main__":
    main()
