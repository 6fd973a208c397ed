"""How fast the simulated Scooter runs: 60 simulated seconds along fgh3 route 1.

Every sensor at 3 Hz, physics at 30 Hz, camera on, in one process. Prints the real-time factor
(simulated seconds per wall second), the median time of one laser scan, sonar sweep and camera
frame, and of the same laser scan cast with pymunk's segment queries, with the ratio. The last
line is one JSON object. The drive is repeated and the best run gives the real-time factor (the
median is printed too), since other work on a shared machine only ever slows a run down.
"""

from __future__ import annotations

import json
import math
import statistics
import time

import numpy as np

from sims.simulation import SensorRates, Simulation, wrap
from sims.world_file import load_world

SIM_SECONDS = 60.0
REPEATS = 5  # the machine is shared: the best run is the one least disturbed


def drive(sim: Simulation, pts: list[tuple[float, float]], leg: int) -> tuple[float, float, int]:
    """One command of a turn-then-straight driver along the polyline; returns (v, omega, leg)."""
    while leg < len(pts) - 1:
        (ax, ay), (bx, by) = pts[leg], pts[leg + 1]
        length = math.hypot(bx - ax, by - ay)
        ux, uy = (bx - ax) / length, (by - ay) / length
        x, y, th = sim.base.pose
        rx, ry = x - ax, y - ay
        if rx * ux + ry * uy < length:
            err = wrap(math.atan2(uy, ux) - th)
            if abs(err) > 0.3:
                return 0.0, max(-0.8, min(0.8, 2.0 * err)), leg
            cross = ux * ry - uy * rx
            return 0.5, max(-0.6, min(0.6, 1.5 * (err - 0.8 * cross))), leg
        leg += 1
    return 0.0, 0.0, leg


def median_ms(fn, repeats: int = 200) -> float:
    fn()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


def drive_once(world, route) -> tuple[float, Simulation, int]:
    """Wall seconds for one 60-second drive along the route, the simulation, readings seen."""
    sim = Simulation(
        world, seed=1, start=route.start, physics_hz=30.0, rates=SensorRates(), camera=True
    )
    pts = [(float(x), float(y)) for x, y in route.waypoints]
    leg, counts = 0, 0
    t0 = time.perf_counter()
    for _ in range(round(SIM_SECONDS * sim.physics_hz)):
        v, omega, leg = drive(sim, pts, leg)
        counts += len(sim.step(v, omega))
    return time.perf_counter() - t0, sim, counts


def main() -> None:
    world = load_world("fgh3")
    route = world.routes["route1"]
    runs = [drive_once(world, route) for _ in range(REPEATS)]
    walls = [w for w, _, _ in runs]
    wall, sim, counts = min(runs, key=lambda r: r[0])
    rtf = SIM_SECONDS / wall
    rtf_median = SIM_SECONDS / statistics.median(walls)
    end_error = float(np.hypot(*(sim.pose[:2] - route.waypoints[-1])))

    probe = Simulation(world, seed=2, start=route.start)
    laser = median_ms(probe.laser_scan)
    sonar = median_ms(probe.sonar_sweep)
    camera = median_ms(probe.camera_frame)
    reference = median_ms(probe.reference_laser_scan, 50)
    result = {
        "world": "fgh3",
        "route": "route1",
        "sim_seconds": SIM_SECONDS,
        "physics_hz": sim.physics_hz,
        "sensor_hz": 3.0,
        "readings": counts,
        "repeats": REPEATS,
        "wall_seconds": round(wall, 4),
        "real_time_factor": round(rtf, 1),
        "real_time_factor_median": round(rtf_median, 1),
        "laser_ms": round(laser, 4),
        "sonar_ms": round(sonar, 4),
        "camera_ms": round(camera, 4),
        "pymunk_laser_ms": round(reference, 4),
        "laser_speedup_vs_pymunk": round(reference / laser, 1),
        "final_error_m": round(end_error, 3),
        "collisions": len(sim.collisions),
    }
    print(
        f"real-time factor {rtf:.0f}x best of {REPEATS} ({SIM_SECONDS:.0f} s simulated in "
        f"{wall:.3f} s), median {rtf_median:.0f}x"
    )
    print(f"laser {laser:.3f} ms, sonar {sonar:.3f} ms, camera {camera:.3f} ms per sample")
    print(f"pymunk segment-query laser {reference:.3f} ms: {reference / laser:.1f}x slower")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
