"""How fast the simulated Scooter runs: 60 simulated seconds along fgh3 route 1.

Every sensor at 3 Hz, physics at 30 Hz, camera on, in one process. Prints the real-time factor
(simulated seconds per wall second), the median time of one laser scan, sonar sweep and camera
frame, and of the same laser scan cast with pymunk's segment queries, with the ratio. The last
line is one JSON object. The drive is repeated and the best run gives the real-time factor (the
median is printed too), since other work on a shared machine only ever slows a run down.

``--peers`` also drives ir-sim 2.x (the ``bench`` extra: ``pip install -e '.[bench]'``) in the
same run on the same walls (fgh3's, as line obstacles), with the same 181-beam, 8 m laser sensed
every physics step and the same driver, beside this simulator with its laser at the physics rate
and nothing else on, and reports both per-step costs and their ratio (``peer_*`` keys).

    python benchmarks/sim_speed.py [--peers]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from ima.geometry import wrap
from sims.simulation import Simulation
from sims.world_file import load_world

SIM_SECONDS = 60.0
REPEATS = 5  # the machine is shared: the best run is the one least disturbed


THESIS_RATES = dict.fromkeys(("laser", "sonar", "odom", "dmu", "compass", "camera", "pose"), 3.0)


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
        world, seed=1, start=route.start, physics_hz=30.0, rates=THESIS_RATES, camera=True
    )
    pts = [(float(x), float(y)) for x, y in route.waypoints]
    leg, counts = 0, 0
    t0 = time.perf_counter()
    for _ in range(round(SIM_SECONDS * sim.physics_hz)):
        v, omega, leg = drive(sim, pts, leg)
        counts += len(sim.step(v, omega))
    return time.perf_counter() - t0, sim, counts


PEER_SECONDS = 20.0  # of driving along route 1, a laser scan every physics step


def ours_per_step(world: Any, route: Any) -> float:
    """ms per physics step of this simulator with only the laser on, at the physics rate."""
    rates = dict.fromkeys(("sonar", "odom", "dmu", "compass", "camera", "pose", "contact"), 0.0)
    sim = Simulation(world, seed=1, start=route.start, people=False, camera=False,
                     rates={**rates, "laser": 30.0})  # fmt: skip
    pts = [(float(x), float(y)) for x, y in route.waypoints]
    steps, leg = round(PEER_SECONDS * sim.physics_hz), 0
    t0 = time.perf_counter()
    for _ in range(steps):
        v, omega, leg = drive(sim, pts, leg)
        assert "laser" in sim.step(v, omega)
    return 1e3 * (time.perf_counter() - t0) / steps


class _IrSimBody:
    """What :func:`drive` reads of a simulation (``sim.base.pose``), for ir-sim's robot."""

    def __init__(self, env: Any) -> None:
        self.env = env
        self.base = self

    @property
    def pose(self) -> tuple[float, float, float]:
        x, y, th = (float(v) for v in self.env.robot.state.ravel()[:3])
        return x, y, th


def irsim_per_step(world: Any, route: Any) -> float | str:
    """ms per step of ir-sim on the same walls and laser; the reason when it cannot run."""
    try:
        import irsim
        import yaml
    except ImportError as exc:
        return f"ir-sim is not installed ({exc.name}): pip install -e '.[bench]'"
    x, y, th = (float(v) for v in route.start)
    config = {
        "world": {"height": 40, "width": 60, "offset": [-10, -10], "step_time": 1 / 30,
                  "sample_time": 1 / 30, "collision_mode": "stop", "control_mode": "auto"},
        "robot": [{
            "kinematics": {"name": "diff"},
            "shape": {"name": "rectangle", "length": 1.0, "width": 0.7},
            "state": [x, y, th], "goal": [x, y, th],
            "vel_max": [0.5, 1.0], "vel_min": [-0.3, -1.0],
            "sensors": [{"type": "lidar2d", "range_min": 0.0, "range_max": 8.0,
                         "angle_range": math.pi, "number": 181, "noise": True, "std": 0.005,
                         "offset": [0.3, 0.0, 0.0]}],
        }],
        "obstacle": [
            {"shape": {"name": "linestring",
                       "vertices": [[float(w.x0), float(w.y0)], [float(w.x1), float(w.y1)]]},
             "kinematics": None, "state": [0, 0, 0]}
            for w in world.walls
        ],
    }  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fgh3.yaml"
        path.write_text(yaml.safe_dump(config))
        try:
            env = irsim.make(str(path), display=False)
        except Exception as exc:  # a peer's own failure: report it, do not fake a figure
            return f"ir-sim failed to build the world: {exc}"
        pose = _IrSimBody(env)
        pts = [(float(px), float(py)) for px, py in route.waypoints]
        steps, leg = round(PEER_SECONDS * 30), 0
        t0 = time.perf_counter()
        for _ in range(steps):
            v, omega, leg = drive(pose, pts, leg)  # type: ignore[arg-type]
            env.step(np.array([[v], [omega]]))
            env.get_lidar_scan()
        per_step = 1e3 * (time.perf_counter() - t0) / steps
        env.end(0) if hasattr(env, "end") else None
    return per_step


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--peers", action="store_true", help="also run ir-sim on the same walls")
    args = ap.parse_args()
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
    if args.peers:
        ours = statistics.median(ours_per_step(world, route) for _ in range(3))
        peer = irsim_per_step(world, route)
        result["peer_ours_ms_per_step"] = round(ours, 4)
        if isinstance(peer, str):
            print(f"peer skipped: {peer}")
            result["peer_irsim_ms_per_step"] = None
            result["peer_skipped"] = peer
        else:
            result["peer_irsim_ms_per_step"] = round(peer, 4)
            result["peer_irsim_vs_ours"] = round(peer / ours, 2)
            print(
                f"a 181-beam laser every step, physics at 30 Hz: this simulator {ours:.3f} ms per "
                f"step, ir-sim {peer:.3f} ms per step ({peer / ours:.1f}x)"
            )
    print(json.dumps(result))


if __name__ == "__main__":
    main()
