"""Trials on a local Dask cluster: the same results as one after the other, none lost when a
worker dies."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from exemplar_fixture import route1_exemplar

from commands.harness.pool import TrialPool
from commands.harness.trial import Policy, TrialSpec, run_trial
from ima.errors import ImaError

pytestmark = pytest.mark.slow  # a cluster takes seconds to start


def _specs(model: Path, n: int) -> list[TrialSpec]:
    start = (3.0, 25.0, 3.1416)
    return [
        TrialSpec(model / "fsm.yaml", "fgh3", "route1", policy=Policy.REPLAY, start=start,
                  seed=s, people=False, time_limit=12.0)
        for s in range(n)
    ]  # fmt: skip


@pytest.fixture
def model(tmp_path: Path) -> Path:
    from sequencer.learn.demonstration import write_exemplar

    write_exemplar(tmp_path, route1_exemplar())
    return tmp_path


def test_two_workers_give_the_results_of_one_to_the_bit(model: Path) -> None:
    specs = _specs(model, 4)
    serial = TrialPool(1).map(specs)
    with TrialPool(2) as pool:
        seen: list[tuple[int, int]] = []
        parallel = pool.map(specs, progress=lambda done, total: seen.append((done, total)))
        # no worker sampled its stack while the trials ran (Dask's profiler is off)
        samples = pool._client.run(lambda dask_worker: dask_worker.profile_recent["count"])
    assert seen[-1] == (4, 4) and len(seen) == 4
    assert len(samples) == 2 and set(samples.values()) == {0}, samples
    for a, b in zip(serial, parallel, strict=True):
        assert a.spec == b.spec and a.ending == b.ending and a.collisions == b.collisions
        assert np.array_equal(a.trajectory, b.trajectory)
        assert [str(c) for c in a.changes] == [str(c) for c in b.changes]


def _model_folder(spec: TrialSpec) -> str:
    return str(spec.model)


def _dies_once(spec: TrialSpec) -> object:
    """A trial whose first attempt kills the worker process running it."""
    marker = Path(spec.fsm).parent / f"died-{spec.seed}"
    if spec.seed == 1 and not marker.exists():
        marker.write_text("x")
        os._exit(1)
    return run_trial(spec)


def test_a_worker_that_dies_mid_trial_has_its_trial_run_again_elsewhere(model: Path) -> None:
    specs = _specs(model, 3)
    with TrialPool(2) as pool:
        runs = pool.map(specs, task=_dies_once)
    assert (model / "died-1").exists()  # the first attempt did die
    assert [r.spec.seed for r in runs] == [0, 1, 2]  # every trial once, in order


def test_a_scheduler_that_is_not_there_is_a_clear_error() -> None:
    with (
        pytest.raises(ImaError, match="cannot reach the Dask scheduler"),
        TrialPool(scheduler="tcp://127.0.0.1:9"),
    ):
        pass


def test_an_evaluation_on_two_workers_scores_as_one_run_serially(model: Path) -> None:
    from commands.harness.evaluation import evaluate

    fsm = model / "fsm.yaml"
    serial = evaluate("fgh3", "route1", fsm, trials=3, policy="replay", people=False)
    lines: list[str] = []
    with TrialPool(2) as pool:
        parallel = evaluate(
            "fgh3", "route1", fsm, trials=3, policy="replay", people=False,
            progress=lines.append, pool=pool,
        )  # fmt: skip
    assert [t.final_error for t in parallel.trials] == [t.final_error for t in serial.trials]
    assert [t.success for t in parallel.trials] == [t.success for t in serial.trials]
    for a, b in zip(serial.trials, parallel.trials, strict=True):
        assert np.array_equal(a.trajectory, b.trajectory)
    assert lines[-1] == "replay trial 3/3 done" and len(lines) == 3


def test_on_a_scheduler_the_files_travel_with_the_trials_and_the_results_are_the_same(
    model: Path,
) -> None:
    from dask.distributed import LocalCluster

    (model / "fsm.yaml").write_text("ima_fsm: 1\n")  # the replay reads only the exemplar
    specs = _specs(model, 2)
    serial = TrialPool(1).map(specs)
    with (
        LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None,
                     host="127.0.0.1") as cluster,
        TrialPool(scheduler=cluster.scheduler_address) as pool,
    ):  # fmt: skip
        remote = pool.map(specs)
        read_from = pool.map(specs, task=_model_folder)
    assert all("ima-trials" in f and f != str(model) for f in read_from), read_from
    assert [r.spec for r in remote] == specs  # reported as planned, though run from copies
    for a, b in zip(serial, remote, strict=True):
        assert a.ending == b.ending and np.array_equal(a.trajectory, b.trajectory)
