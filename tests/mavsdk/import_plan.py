"""Imports the service's QGroundControl export with MAVSDK, as a station built on it would.

Usage: import_plan.py BASE_URL MISSION_JSON (a wgs84 mission). Plans the mission as a
session, fetches its `.plan` with a takeoff and a landing, and has MAVSDK's
`import_qgroundcontrol_mission_from_string` read it. MAVSDK's mission plugins need a
system, so a second MAVSDK instance plays the autopilot on a loopback UDP port. Fails
(non-zero exit) unless every item, position and altitude and every geofence comes through.
"""

import json
import math
import sys
import urllib.request

from mavsdk.component_type import ComponentType
from mavsdk.mavsdk import Configuration, Mavsdk
from mavsdk.plugins.mission_raw.mission_raw import MissionRaw

MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001
MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION = 5004
PORT = 14591


def call(base, path, body=None):
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(
        base + path, data=data, headers={"content-type": "application/json"}
    )
    with urllib.request.urlopen(request, timeout=30) as answer:
        return answer.read().decode()


def main(base, mission_path):
    with open(mission_path) as f:
        mission = json.load(f)
    mission["uav_id"] = "mavsdk-import"
    call(base, "/v1/plan", mission)
    text = call(
        base,
        "/v1/sessions/mavsdk-import/mission.plan"
        "?altitude_m=150&takeoff=true&finish=land&home_altitude_amsl_m=410",
    )
    plan = json.loads(text)

    autopilot = Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT))
    autopilot.add_any_connection(f"udpout://127.0.0.1:{PORT}")
    station = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    station.add_any_connection(f"udpin://127.0.0.1:{PORT}")
    system = station.first_autopilot(20.0)
    assert system is not None, "the loopback autopilot was not discovered"
    imported = MissionRaw(system).import_qgroundcontrol_mission_from_string(text)

    items = plan["mission"]["items"]
    got = imported.mission_items
    assert len(got) == len(items), f"{len(got)} of {len(items)} items imported"
    for k, (item, raw) in enumerate(zip(items, got)):
        assert raw.seq == k and raw.command == item["command"], (k, vars(raw))
        assert raw.frame == item["frame"], (k, vars(raw))
        lat, lon, alt = item["params"][4:7]
        assert raw.x == round(lat * 1e7) and raw.y == round(lon * 1e7), (k, vars(raw))
        assert math.isclose(raw.z, alt, abs_tol=1e-3), (k, vars(raw))
    assert got[0].command == 22 and got[-1].command == 21, "takeoff first, landing last"

    circles = [i for i in imported.geofence_items if i.command == MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION]
    vertices = [
        i for i in imported.geofence_items if i.command == MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
    ]
    fences = plan["geoFence"]
    assert len(circles) == len(fences["circles"]), imported.geofence_items
    for raw, fence in zip(circles, fences["circles"]):
        assert math.isclose(raw.param1, fence["circle"]["radius"], rel_tol=1e-6)
    assert len(vertices) == sum(len(p["polygon"]) for p in fences["polygons"])
    print(
        f"MAVSDK imported {len(got)} mission items (takeoff, {len(got) - 2} waypoints, land), "
        f"{len(circles)} exclusion circles and a {len(vertices)}-vertex inclusion polygon"
    )


if __name__ == "__main__":
    main(sys.argv[1].rstrip("/"), sys.argv[2])
