"""The thesis's evaluation figures on the simulator: routes 1-4 of fgh3, route 1 on fgh2, slip.

Per route of fgh3: five scripted teach trials, ``learn`` (plus the mean demonstration), then ten
evaluation trials from perturbed starts for the learned chain and both baselines on the same
starts. Route 1's model is also evaluated on the second floor (fgh2) and, as the harder
condition, with 10% wheel slip. Prints each table and, as its last line, one JSON object
``{case: {policy: {successes, trials, collisions, final_error_mean, deviation_mean}}}``.
Run: ``python benchmarks/routes.py [--out DIR] [--trials N] [route ...]``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

from commands.demo import learn_model, learned_text
from commands.harness.evaluation import POLICIES, evaluate
from commands.teach import TeachPlan, teach

KEYS = ("successes", "trials", "collisions", "final_error_mean", "deviation_mean")


def run_case(fsm: Path, world: str, route: str, trials: int, slip: float = 0.0) -> dict:
    out = {}
    for policy in POLICIES:
        r = evaluate(world, route, fsm, trials, seed=0, policy=policy, slip=slip)
        print(r.table(), flush=True)
        for t in r.trials:
            if not t.success and t.changes:
                print(f"    trial {t.index} changes: {'; '.join(str(c) for c in t.changes)}")
        out[policy] = {k: r.summary()[k] for k in KEYS}
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("routes", nargs="*", default=["route1", "route2", "route3", "route4"])
    ap.add_argument("--out", default=None, help="keep recordings and models here")
    ap.add_argument("--trials", type=int, default=10)
    a = ap.parse_args()
    root = Path(a.out) if a.out else Path(tempfile.mkdtemp(prefix="ima-routes-"))
    results: dict[str, dict] = {}
    t0 = time.monotonic()
    for route in a.routes:
        data, model = root / route / "recordings", root / route / "model"
        teach(TeachPlan("fgh3", route, 5, out=data, overwrite=True), sys.stderr)
        res = learn_model(data, model, sys.stderr)
        print(f"== fgh3/{route}\n{learned_text(res)}", flush=True)
        results[f"fgh3/{route}"] = run_case(model / "fsm.yaml", "fgh3", route, a.trials)
        if route == "route1":
            fsm = model / "fsm.yaml"
            print("== route 1 learned on fgh3, evaluated on fgh2", flush=True)
            results["fgh2/route1 (taught on fgh3)"] = run_case(fsm, "fgh2", "route1", a.trials)
            print("== fgh3/route1 with 10% wheel slip", flush=True)
            results["fgh3/route1 slip 0.1"] = run_case(fsm, "fgh3", "route1", a.trials, 0.1)
    print(f"# {time.monotonic() - t0:.0f} s, models in {root}", flush=True)
    print(json.dumps(results, sort_keys=True))


if __name__ == "__main__":
    main()
