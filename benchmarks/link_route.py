"""The learned route driven through the Zenoh link: N trials against the stand-in robot.

Each trial starts a stand-in robot (the simulator speaking ROS 2 over Zenoh, in real time, in
its own process) at the evaluation's i-th seeded start with seed ``seed + i``, and drives it with
``ima run --link zenoh``'s trial (the repeat graph as processes, the link in the simulator's
place, the ground truth read off the stand-in's ``/pose``). Real time: about 70 s a trial.

    python benchmarks/link_route.py --fsm models/route1/fsm.yaml --trials 10

The last line is JSON: ``successes``, ``trials``, per-trial final errors.
"""

from __future__ import annotations

import argparse
import io
import json
import socket
import sys
from pathlib import Path

from agents.resource.standin_robot import StandinProcess
from commands.harness.evaluation import StartNoise, start_poses
from commands.harness.trial import TrialSpec, run_trial
from sequencer.fsm.spec import read_fsm
from sequencer.learn.demonstration import read_exemplar
from sims.world_file import load_world


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--fsm", required=True)
    p.add_argument("--trials", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--robot", default="scooter")
    args = p.parse_args()
    fsm = Path(args.fsm)
    spec = read_fsm(fsm)
    world, route = spec.world, spec.route
    r = load_world(world).route(route)
    ex = read_exemplar(fsm.parent)
    starts = start_poses(ex.in_world(r.start), ex.episode(0), args.trials, args.seed, StartNoise())
    rows = []
    for i, start in enumerate(starts):
        endpoint = f"tcp/127.0.0.1:{free_port()}"
        seed = args.seed + i
        trial = TrialSpec(
            fsm=fsm, world=world, route=route, robot=args.robot, start=start, seed=seed,
            link="zenoh", connect=(endpoint,), truth=True,
        )  # fmt: skip
        log = io.StringIO()
        with StandinProcess(
            endpoint, world=world, route=route, robot=args.robot, seed=seed, start=start
        ) as robot:
            run = run_trial(trial, processes=True, output=log)
            said = robot.stop()
        row = {
            "trial": i,
            "seed": seed,
            "success": run.success,
            "final_error": round(run.final_error, 3),
            "ending": str(run.ending),
            "time": round(run.time, 1),
            "states": [c.state for c in run.changes],
        }
        rows.append(row)
        print(json.dumps(row), flush=True)
        if not run.success:
            print(log.getvalue()[-3000:], said[-2000:], file=sys.stderr)
    ok = sum(r["success"] for r in rows)
    print(f"{ok}/{len(rows)} trials within 1.5 m of the target through the Zenoh link")
    print(json.dumps({"successes": ok, "trials": len(rows), "robot": args.robot,
                      "final_errors": [r["final_error"] for r in rows]}))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
