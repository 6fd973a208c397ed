"""Reflexes benchmark (issue 4): avoidance + emergency stop in fgh3, and the emergency stop alone.

Every trial runs the real agents inline (simulator, cruise as the commanding layer, motor
schema, drive with arbiter, deadman and emergency stop) on the simulated clock.

* **Goal trials**: from (3, 0) in fgh3's south corridor (2.4 m wide) toward a goal 15 m east,
  commanded at full speed, among three random boxes (0.3-0.6 m) and a person walking the same
  way at 0.25-0.4 m/s. Each box sits wholly in one half of the corridor, so a gap of at least
  1.2 m always remains beside it (the potential field cannot pass a box dead in the middle of
  a 2.4 m corridor), and boxes are at least 2.5 m apart along it. The person never walks
  toward the robot, but it does not yield either, and can catch up with a robot that has
  slowed for a box: a person walking into a robot that stands still or moves away is
  counted apart (``walked_into``), a contact the robot's body moved into is a collision.
* **Wall trials**: full speed (0.5 m/s) straight at an end wall of the corridor from 4-7 m,
  offset up to 0.5 m sideways and up to 0.15 rad off square, with only the emergency stop
  between the command and the base. The closest approach is the true gap between the body's
  outline and the nearest wall.

The last line printed is one JSON object with the figures.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from typing import Any

import numpy as np

from ima.graph import Graph
from ima.inline import InlineRunner
from ima.robot import load_robot

CRUISE = "agents.behavior.cruise:CruiseAgent"
START = (3.0, 0.0, 0.0)
GOAL = (18.0, 0.0)
GOAL_RADIUS = 0.35
GOAL_TIMEOUT = 120.0
WALL_TIMEOUT = 25.0
HALF = 1.2  # half the corridor's width
RATES = {"laser": 10, "sonar": 10, "odom": 10, "pose": 10, "dmu": 0, "compass": 0}
BODY = load_robot("scooter").base.footprint


def graph(
    seed: int,
    start: tuple[float, float, float],
    boxes: list[list[float]],
    walkers: list[dict[str, Any]],
    goal: tuple[float, float] | None,
) -> Graph:
    sim = {
        "kind": "simulator",
        "rate": 30,
        "params": {
            "world": "fgh3",
            "start": list(start),
            "seed": seed,
            "people": False,
            "camera": False,
            "boxes": boxes,
            "walkers": walkers,
            "rates": RATES,
        },
        "inputs": {"cmd": "drive/cmd"},
    }
    cruise = {"kind": CRUISE, "params": {"v": 0.5, "rate": 10}}
    drive = {
        "kind": "drive",
        "rate": 20,
        "params": {"layers": ["auto"], "stop_distance": 0.5},
        "inputs": {"laser": "sim/laser", "sonar": "sim/sonar", "odom": "sim/odom"},
    }
    agents: dict[str, Any] = {"sim": sim, "cruise": cruise, "drive": drive}
    if goal is None:  # the emergency stop alone under the command
        drive["inputs"]["auto"] = "cruise/cmd"
    else:
        cruise["params"]["goal"] = list(goal)
        agents["avoid"] = {
            "kind": "motor-schema",
            "params": {"rate": 10},
            "inputs": {"desired": "cruise/cmd", "goal": "cruise/goal", "pose": "sim/pose",
                       "laser": "sim/laser", "sonar": "sim/sonar"},
        }  # fmt: skip
        drive["inputs"]["auto"] = "avoid/cmd"
    return Graph.from_dict({"clock": "sim", "clock_owner": "sim", "agents": agents})


def body_clearance(pose: np.ndarray, seg: np.ndarray, circles: np.ndarray) -> float:
    """True gap between the robot's outline and the nearest segment or circle (0 if touching)."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    local = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]]) * [BODY.half_length, BODY.half_width]
    corners = local @ np.array([[c, s], [-s, c]]) + [x, y]
    edges = np.concatenate([corners, np.roll(corners, -1, axis=0)], axis=1)
    best = min(_point_segment(corners, seg).min(), _point_segment(seg[:, :2], edges).min())
    best = min(best, _point_segment(seg[:, 2:], edges).min())
    if len(circles):
        d = _point_segment(circles[:, :2], edges).min(axis=1) - circles[:, 2]
        best = min(best, float(d.min()))
    return max(0.0, float(best))


def _point_segment(p: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Distances (P, S) from points to segments."""
    a, b = seg[None, :, :2], seg[None, :, 2:]
    ab = b - a
    ap = p[:, None, :] - a
    t = np.clip(np.sum(ap * ab, axis=2) / np.maximum(np.sum(ab * ab, axis=2), 1e-12), 0, 1)
    return np.linalg.norm(ap - t[..., None] * ab, axis=2)


def random_layout(rng: np.random.Generator) -> tuple[list[list[float]], list[dict[str, Any]]]:
    boxes: list[list[float]] = []
    xs: list[float] = []
    while len(boxes) < 3:
        bx = float(rng.uniform(6.0, 16.0))
        if any(abs(bx - x) < 2.5 for x in xs):
            continue
        w, h = (float(v) for v in rng.uniform(0.3, 0.6, 2))
        side = 1.0 if rng.random() < 0.5 else -1.0
        # wholly in one half: the far half (>= 1.2 m) stays free
        y = side * float(rng.uniform(h / 2, HALF - h / 2))
        boxes.append([bx, y, w, h])
        xs.append(bx)
    lane = float(rng.choice([-0.8, 0.8]))
    walker = {
        "path": [[float(rng.uniform(5.0, 9.0)), lane], [30.0, lane]],
        "speed": float(rng.uniform(0.25, 0.4)),
        "loop": False,
    }
    return boxes, [walker]


def run_trial(g: Graph, done: Any, seconds: float) -> dict[str, Any]:
    with InlineRunner(g) as runner:
        agent = runner.agents["sim"]
        sim = agent.sim  # type: ignore[attr-defined]
        seg = np.array([[w.x0, w.y0, w.x1, w.y1] for w in sim._walls])
        near = seg[np.minimum(np.abs(seg[:, 1]), np.abs(seg[:, 3])) < 6.0]  # the south corridor
        closest = [math.inf]
        faults: list[str] = []
        pushed: list[str] = []

        def check() -> bool:
            circles = np.array([w.circle for w in sim.walkers]).reshape(-1, 3)
            closest[0] = min(closest[0], body_clearance(sim.pose, near, circles))
            sent = runner.agents["drive"].state.command  # type: ignore[attr-defined]
            for c in sim.collisions[len(faults) + len(pushed) :]:
                moving = (sim.twist, (sent.v, sent.omega))
                (faults if robot_at_fault(sim, c, moving) else pushed).append(c.other)
            return bool(done(sim))

        runner.run(until=check, max_time=seconds)
        return {
            "collided": bool(faults),
            "what": faults,
            "walked_into": pushed,
            "reached": bool(done(sim)),
            "time": sim.time,
            "closest": closest[0],
        }


def robot_at_fault(sim: Any, c: Any, twists: tuple[tuple[float, float], ...]) -> bool:
    """A contact the robot made: anything static, or a person the robot's body was moving into.

    People are kinematic and never yield, so one walking into a robot that stands still (or
    moves away) is counted apart, as ``walked_into``. The robot is judged on both the twist it
    measured (which a push can make look like retreat) and the one its drive was sending: if
    either carries the touching point of the body toward the person, the contact is its own.
    """
    if not c.other.startswith("person:"):
        return True
    walker = sim.walkers[int(c.other.split(":")[1])]
    x, y, th = sim.pose
    rx, ry = c.x - x, c.y - y
    nx, ny = walker.x - c.x, walker.y - c.y
    for v, omega in twists:
        vx, vy = v * math.cos(th) - omega * ry, v * math.sin(th) + omega * rx  # contact point
        if vx * nx + vy * ny > 1e-3 * 0.25:  # toward the person at over ~1 mm/s
            return True
    return False


def at_goal(sim: Any) -> bool:
    return math.hypot(sim.pose[0] - GOAL[0], sim.pose[1] - GOAL[1]) < GOAL_RADIUS


def goal_trials(n: int, seed: int, only: list[int] | None = None) -> list[dict[str, Any]]:
    out = []
    for i in only if only is not None else range(n):
        rng = np.random.default_rng([seed, i])
        boxes, walkers = random_layout(rng)
        g = graph(seed + i, START, boxes, walkers, GOAL)
        out.append({"trial": i, **run_trial(g, at_goal, GOAL_TIMEOUT)})
    return out


def wall_trials(n: int, seed: int, only: list[int] | None = None) -> list[dict[str, Any]]:
    out = []
    for i in only if only is not None else range(n):
        rng = np.random.default_rng([seed, 10_000 + i])
        distance = float(rng.uniform(4.0, 7.0))
        dy = float(rng.uniform(-0.5, 0.5))
        dth = float(rng.uniform(-0.15, 0.15))
        if i % 2 == 0:  # the east end at x = 41.2, facing east
            start = (41.2 - 0.5 - distance, dy, dth)
        else:  # the west end at x = -1.2, facing west
            start = (-1.2 + 0.5 + distance, dy, math.pi + dth)
        g = graph(seed + i, start, [], [], None)
        out.append({"trial": i, **run_trial(g, lambda sim: False, WALL_TIMEOUT)})
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--only", type=int, nargs="*", help="just these trial numbers")
    parser.add_argument("--no-wall", action="store_true", help="skip the wall trials")
    args = parser.parse_args()
    t0 = time.perf_counter()
    goals = goal_trials(args.runs, args.seed, args.only)
    t1 = time.perf_counter()
    walls = [] if args.no_wall else wall_trials(args.runs, args.seed, args.only)
    t2 = time.perf_counter()
    for r in goals:
        if r["collided"] or not r["reached"]:
            what = f"collisions={r['what']} walked into by {r['walked_into']}"
            print(f"goal trial {r['trial']}: reached={r['reached']} {what} t={r['time']:.1f}")
    for r in walls:
        if r["collided"]:
            print(f"wall trial {r['trial']}: collisions={r['what']}")
    times = [r["time"] for r in goals if r["reached"]]
    approach = [r["closest"] for r in walls]
    print(
        f"goal trials {t1 - t0:.1f} s wall time, wall trials {t2 - t1:.1f} s; "
        f"closest approach in goal trials {min(r['closest'] for r in goals):.3f} m"
    )
    print(
        json.dumps(
            {
                "runs": len(goals),
                "collisions": sum(r["collided"] for r in goals),
                "goals": sum(r["reached"] for r in goals),
                "median_time_to_goal": round(statistics.median(times), 2) if times else None,
                "walked_into": sum(bool(r["walked_into"]) for r in goals),
                "wall": {
                    "runs": len(walls),
                    "collisions": sum(r["collided"] for r in walls),
                    "closest_approach_min": round(min(approach), 3) if approach else None,
                    "closest_approach_median": (
                        round(statistics.median(approach), 3) if approach else None
                    ),
                },
            }
        )
    )


if __name__ == "__main__":
    main()
