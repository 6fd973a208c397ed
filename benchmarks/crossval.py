"""How well the offline check predicts closed-loop success, on the built-in routes.

Per case (world, route, operator): ``ima teach`` five trials, ``ima learn --cross-validate``
(leave one out: learn on four, replay the fifth open loop with ``ima check``'s code), then
``ima evaluate --policy learned`` on the model learned from all five. Prints one line per case,
and as its last line a JSON object: ``cases`` (each with its figures and success), the pooled
``median_abs_error_m`` / ``max_abs_error_m`` over every boundary of every case, ``missed``,
``early`` and ``rank_correlation_with_success``: Spearman's rho between a case's median
|boundary error| and its success rate (negative: larger offline error, less success; None with
fewer than three cases or no spread).

Run: ``python benchmarks/crossval.py [--cases fgh3/route1/joystick,...] [--work DIR]``; the
default is every case (fgh3 routes 1-4, fgh2 route 1, the campus sidewalk; careful, hasty,
jerky and joystick), hours of CPU. A case may name a robot: ``fgh3/route1/joystick/turtlebot3``.
A case whose folders exist under ``--work`` is reused.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
from pathlib import Path

import numpy as np

ROUTES = (
    ("fgh3", "route1"),
    ("fgh3", "route2"),
    ("fgh3", "route3"),
    ("fgh3", "route4"),
    ("fgh2", "route1"),
    ("campus", "sidewalk"),
)
OPERATORS = ("careful", "hasty", "jerky", "joystick")
SUCCESS = re.compile(r"^learned\s+(\d+)/(\d+)", re.MULTILINE)


def ima(*args: str, ok: tuple[int, ...] = (0,)) -> str:
    """Run an ima command; its output (``ok``: the exit codes that are not a failure)."""
    out = subprocess.run(["ima", *args], capture_output=True, text=True, check=False)
    if out.returncode not in ok:
        raise SystemExit(f"ima {' '.join(args)} failed:\n{(out.stdout + out.stderr)[-2000:]}")
    return out.stdout


def run_case(
    world: str, route: str, operator: str, robot: str, work: Path, trials: int, evals: int
) -> dict:
    case = (
        work / f"{world}_{route}_{operator}"
        if robot == "scooter"
        else work / (f"{world}_{route}_{operator}_{robot}")
    )
    data, model = case / "data", case / "model"
    if not any(data.glob("trial_*.mcap")):
        ima("teach", "--world", world, "--route", route, "--operator", operator, "--robot", robot,
            "--trials", str(trials), "--out", str(data), "--overwrite")  # fmt: skip
    if not (model / "cross_validation.json").exists():
        ima("learn", str(data), "--out", str(model), "--cross-validate", "--no-report")
    cv = json.loads((model / "cross_validation.json").read_text())
    success_file = case / "success.json"
    if success_file.exists():
        success = json.loads(success_file.read_text())
    else:
        fsm = str(model / "fsm.yaml")
        text = ima("evaluate", "--world", world, "--route", route, "--fsm", fsm,
                   "--trials", str(evals), "--policy", "learned", "--robot", robot,
                   ok=(0, 1))  # fmt: skip
        m = SUCCESS.search(text)
        if m is None:
            raise SystemExit(f"no success line in the evaluation of {case.name}:\n{text[-2000:]}")
        success = {"reached": int(m.group(1)), "trials": int(m.group(2))}
        success_file.write_text(json.dumps(success))
    errors = [abs(e) for b in cv["boundaries"] for e in b["errors_m"]]
    return {
        "case": f"{world}/{route}/{operator}" + ("" if robot == "scooter" else f"/{robot}"),
        "median_abs_error_m": cv["median_abs_error_m"],
        "max_abs_error_m": cv["max_abs_error_m"],
        "missed": cv["missed"],
        "early": cv["early"],
        "end_error_m": cv["end_error_m"],
        "errors_m": errors,
        "success": success["reached"] / success["trials"],
        "reached": f"{success['reached']}/{success['trials']}",
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", default=None, help="world/route/operator,... (default: all)")
    p.add_argument("--work", default="results/crossval", help="folder for data and models")
    p.add_argument("--trials", type=int, default=5, help="teaching trials per case")
    p.add_argument("--eval-trials", type=int, default=10, help="evaluation trials per case")
    a = p.parse_args()
    if a.cases:
        parts = [c.split("/") for c in a.cases.split(",")]
        cases = [(*c[:3], c[3] if len(c) > 3 else "scooter") for c in parts]
    else:
        cases = [(w, r, o, "scooter") for w, r in ROUTES for o in OPERATORS]
    work = Path(a.work)
    results = []
    for world, route, operator, robot in cases:
        r = run_case(world, route, operator, robot, work, a.trials, a.eval_trials)
        results.append(r)
        print(
            f"{r['case']:28s} median |err| {r['median_abs_error_m']} m  max "
            f"{r['max_abs_error_m']} m  missed {r['missed']}  early {r['early']}  "
            f"success {r['reached']}",
            flush=True,
        )
    pooled = [e for r in results for e in r.pop("errors_m")]
    rho = None
    med = [r["median_abs_error_m"] for r in results]
    succ = [r["success"] for r in results]
    if len(results) >= 3 and np.ptp(med) > 0 and np.ptp(succ) > 0:
        from scipy.stats import spearmanr

        rho = round(float(spearmanr(med, succ).statistic), 4)
    print(
        json.dumps(
            {
                "cases": results,
                "median_abs_error_m": round(float(np.median(pooled)), 4) if pooled else None,
                "max_abs_error_m": round(float(max(pooled)), 4) if pooled else None,
                "missed": sum(r["missed"] for r in results),
                "early": sum(r["early"] for r in results),
                "rank_correlation_with_success": rho,
            }
        )
    )


if __name__ == "__main__":
    main()
