"""One evaluation trial inline and as processes (ima.launcher, lockstep): one trajectory."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from exemplar_fixture import START, route1_exemplar

from commands.harness.evaluation import run_processes
from commands.harness.graphs import policy_graph
from ima.inline import InlineRunner
from sequencer.learn.demonstration import write_exemplar


def _graph(model: Path, policy: str):
    return policy_graph(policy, "fgh3", "route1", model / "fsm.yaml", START, 0, None, True, 0.0)[0]


@pytest.mark.e2e
@pytest.mark.parametrize("policy", ["odometry"])
def test_inline_and_process_runs_give_the_same_trajectory(tmp_path, policy):
    write_exemplar(tmp_path, route1_exemplar())
    inline = _graph(tmp_path, policy)
    trace = tmp_path / "inline.csv"
    inline.agents["simulator"].params.trace = str(trace)
    with InlineRunner(inline) as runner:
        reason = runner.run(max_time=80.0)
    assert reason == "path followed"
    a = np.loadtxt(trace, delimiter=",", ndmin=2)[:, 1:5]
    b, why = run_processes(_graph(tmp_path, policy), wall_timeout=120.0)
    assert "path followed" in why
    n = min(len(a), len(b))
    assert n > 600 and abs(len(a) - len(b)) <= 2  # ~35 s at 30 steps/s, ended at the same place
    assert np.array_equal(a[:n], b[:n])  # t, x, y, theta: bit for bit
