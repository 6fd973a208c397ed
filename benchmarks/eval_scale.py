"""Evaluation trials serially and on a local Dask cluster: trials per second, speed-up, identity.

Teaches fgh3 route 1 (five scripted trials) and learns it once (``--model DIR`` reuses a model
folder), then runs the same ``--trials`` evaluation trials (the learned chain from the seeded
perturbed starts of ``ima evaluate``) one after the other and on a local Dask cluster of
``--workers`` processes, and compares the two results trial by trial (final pose, trajectory,
state changes, ending). The cluster is started and its workers have imported the project before
the clock starts; its start-up is printed separately. Last line: one JSON object with
``serial_trials_per_s``, ``dask_trials_per_s``, ``speedup``, ``identical``.

    python benchmarks/eval_scale.py [--trials 40] [--workers 2]
"""

from __future__ import annotations

import argparse
import io
import json
import pickle
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from commands.demo import learn_model
from commands.harness.evaluation import StartNoise, start_poses
from commands.harness.pool import TrialPool
from commands.harness.trial import TrialRun, TrialSpec
from commands.teach import TeachPlan, teach
from sequencer.learn.demonstration import read_exemplar
from sims.world_file import load_world


def model_folder(given: str | None) -> Path:
    if given is not None:
        return Path(given)
    root = Path(tempfile.mkdtemp(prefix="ima-eval-scale-"))
    teach(TeachPlan("fgh3", "route1", 5, out=root / "data", overwrite=True), io.StringIO())
    learn_model(root / "data", root / "model", io.StringIO())
    return root / "model"


def specs(model: Path, n: int) -> list[TrialSpec]:
    ex = read_exemplar(model)
    route = load_world("fgh3").route("route1")
    path = ex.in_world(route.start)
    starts = start_poses(path, ex.episode(0), n, 0, StartNoise())
    return [
        TrialSpec(model / "fsm.yaml", "fgh3", "route1", start=s, seed=i)
        for i, s in enumerate(starts)
    ]


def same(a: list[TrialRun], b: list[TrialRun]) -> bool:
    return all(
        x.spec == y.spec
        and x.ending == y.ending
        and x.collisions == y.collisions
        and np.array_equal(x.trajectory, y.trajectory)
        and [str(c) for c in x.changes] == [str(c) for c in y.changes]
        for x, y in zip(a, b, strict=True)
    )


def _warm() -> str:
    import commands.harness.trial  # noqa: F401  (the worker pays for the imports here)

    return "ok"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=40)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--model", default=None, help="a model folder (fsm.yaml, exemplar.npz)")
    a = ap.parse_args()
    model = model_folder(a.model)
    todo = specs(model, a.trials)

    t0 = time.perf_counter()
    serial = TrialPool(1).map(todo)
    serial_s = time.perf_counter() - t0
    print(f"serial: {a.trials} trials in {serial_s:.1f} s", flush=True)

    t0 = time.perf_counter()
    with TrialPool(a.workers) as pool:
        pool._client.run(_warm)  # every worker imports the project before the clock starts
        startup = time.perf_counter() - t0
        t1 = time.perf_counter()
        parallel = pool.map(todo)
        dask_s = time.perf_counter() - t1
    print(f"dask, {a.workers} workers: {a.trials} trials in {dask_s:.1f} s "
          f"(cluster start-up {startup:.1f} s before that)")  # fmt: skip
    identical = same(serial, parallel)
    successes = sum(r.success for r in serial)
    sent = statistics.median(len(pickle.dumps(spec)) for spec in todo)
    back = statistics.median(len(pickle.dumps(run)) for run in serial)
    result = {
        "trials": a.trials,
        "workers": a.workers,
        "successes": successes,
        "serial_s": round(serial_s, 2),
        "dask_s": round(dask_s, 2),
        "dask_startup_s": round(startup, 2),
        "serial_trials_per_s": round(a.trials / serial_s, 3),
        "dask_trials_per_s": round(a.trials / dask_s, 3),
        "speedup": round(serial_s / dask_s, 2),
        "identical": identical,
        "task_bytes": int(sent),  # what the scheduler ships per trial (the model is a path)
        "result_bytes": int(back),  # what comes back: the trajectory, the state changes
    }
    print(f"speed-up {serial_s / dask_s:.2f}x; identical results: {identical}; "
          f"{successes}/{a.trials} reached; a task {sent:.0f} B out, {back / 1e3:.0f} kB back "
          "(medians)")  # fmt: skip
    print(json.dumps(result))


if __name__ == "__main__":
    main()
