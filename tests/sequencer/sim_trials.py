"""Route trials driven by a scripted operator on the simulator, as ``Trial`` objects.

This is the teach path without the process graph (the lead's ``sim_learn.py``): the operator
commands at 10 Hz, the sensors sample at 3 Hz with the camera on, and every 3 Hz sample row
holds the command standing at that moment. ``pose`` (ground truth) is kept so that tests and
benchmarks can ask *where* a detector fired.

A held-out start is shifted along the first leg by ``shift`` (a fraction of the leg) and turned
by ``heading_error`` radians; the operator is given that point as its first waypoint, so it
drives the same route from there. Teleporting resets odometry and DMU, as on the robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sequencer.learn.trial import Trial
from sims.operators import ScriptedOperator
from sims.simulation import Simulation
from sims.world import World
from sims.world_file import load_world

SIGNALS = ("cmd", "laser", "sonar", "odom", "dmu", "compass", "pose")
MAX_TIME = 300.0


@dataclass(frozen=True)
class Drive:
    """One trial's recipe."""

    seed: int
    style: str = "careful"
    shift: float = 0.0
    heading_error: float = 0.0
    lighting: str | None = None
    people: bool = True


def drive(world: World, route_name: str, d: Drive, name: str | None = None) -> Trial:
    route = world.routes[route_name]
    rng = np.random.default_rng(d.seed)
    wp = np.asarray(route.waypoints, dtype=float).copy()
    x0, y0, th0 = route.start
    leg = wp[1] - wp[0]
    sx, sy = np.array([x0, y0]) + d.shift * leg
    wp[0] = (sx, sy)
    start = (
        sx + rng.normal(0, 0.1),
        sy + rng.normal(0, 0.1),
        th0 + rng.normal(0, 0.03) + d.heading_error,
    )
    thesis = dict.fromkeys(("laser", "sonar", "odom", "dmu", "compass", "camera", "pose"), 3.0)
    sim = Simulation(
        world, seed=d.seed, start=start, people=d.people, lighting=d.lighting, rates=thesis
    )
    op = ScriptedOperator(wp, route.target, d.style, seed=d.seed)
    rows: dict[str, list] = {k: [] for k in SIGNALS}
    frames = []
    cmd = (0.0, 0.0)
    step = 0
    while not op.done and sim.time < MAX_TIME:
        if step % 3 == 0:
            cmd = op.command(sim.time, sim.pose)
        r = sim.step(*cmd)
        step += 1
        if "laser" in r:
            rows["cmd"].append(cmd)
            rows["laser"].append(r["laser"])
            rows["sonar"].append(r["sonar"])
            rows["odom"].append(r["odom"][:3])
            rows["dmu"].append(r["dmu"])
            rows["compass"].append(r["compass"])
            rows["pose"].append(r["pose"])
            frames.append(r["camera"])
    sig = {k: np.asarray(v, dtype=float) for k, v in rows.items()}
    meta = {
        "route": route_name,
        "world": world.name,
        "seed": d.seed,
        "style": d.style,
        "lighting": d.lighting or route.lighting,
        "reached": bool(op.done),
    }
    return Trial(name or f"{route_name}_{d.seed}", 1 / 3, sig, np.asarray(frames), meta)


def teach_drives(n: int = 5, seed: int = 100, lightings: tuple[str | None, ...] = (None,)):
    """The teach set: ``n`` careful trials from the route's start (as the lead's script)."""
    return [Drive(seed + i, "careful", lighting=lightings[i % len(lightings)]) for i in range(n)]


def held_out_drives(
    n: int = 20, seed: int = 9000, lightings: tuple[str | None, ...] = (None,)
) -> list[Drive]:
    """Other seeds, every operator style, starts up to 60% along the first leg, ~10-15 degrees
    of heading error either way."""
    rng = np.random.default_rng(seed)
    styles = ("careful", "hasty", "jerky")
    out = []
    for i in range(n):
        err = math.radians(rng.uniform(10.0, 15.0)) * rng.choice((-1.0, 1.0))
        out.append(
            Drive(
                seed + i,
                styles[i % len(styles)],
                float(rng.uniform(0.0, 0.6)),
                float(err),
                lightings[i % len(lightings)],
            )
        )
    return out


def drive_all(world_name: str, route_name: str, drives: list[Drive]) -> list[Trial]:
    world = load_world(world_name)
    return [drive(world, route_name, d, f"trial_{i}") for i, d in enumerate(drives)]
