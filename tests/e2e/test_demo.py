"""``ima demo`` end to end (teach, learn, evaluate), and the learned chain inline vs processes."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

from commands.demo import run_demo
from commands.harness.evaluation import StartNoise, run_processes, start_poses
from commands.harness.graphs import policy_graph
from ima.inline import InlineRunner
from sequencer.learn.demonstration import read_exemplar


@pytest.mark.slow
@pytest.mark.e2e
def test_demo_teaches_learns_and_the_learned_chain_beats_the_replay(tmp_path):
    out = io.StringIO()
    doc = run_demo(tmp_path, trials=3, seed=0, stream=out)
    text = out.getvalue()
    assert "episodes: straight -> left -> straight" in text and "boundary 1" in text
    for f in ("model/fsm.yaml", "model/exemplar.npz", "model/scores.csv", "report.md"):
        assert (tmp_path / f).exists(), f
    assert len(list((tmp_path / "recordings").glob("trial_*.mcap"))) == 5
    assert json.loads((tmp_path / "results.json").read_text()) == doc
    assert doc["learned"]["successes"] == 3 and doc["learned"]["collisions"] == 0
    assert doc["learned"]["successes"] > doc["replay"]["successes"]

    # the learned chain's graph, inline and as processes, from one perturbed start
    model = tmp_path / "model"
    ex = read_exemplar(model)
    start = start_poses(ex.path, ex.episode(0), 1, 11, StartNoise())[0]

    def graph():
        return policy_graph(
            "learned",
            "fgh3",
            "route1",
            model / "fsm.yaml",
            start,
            3,
            None,
            True,
            0.0,
        )[0]

    g = graph()
    trace = tmp_path / "inline.csv"
    g.agents["simulator"].params.trace = str(trace)
    with InlineRunner(g) as runner:
        reason = runner.run(max_time=150.0)
    assert reason.startswith("route done")
    a = np.loadtxt(trace, delimiter=",", ndmin=2)[:, 1:5]
    b, why = run_processes(graph(), wall_timeout=240.0)
    assert "route done" in why
    n = min(len(a), len(b))
    assert abs(len(a) - len(b)) <= 2 and np.array_equal(a[:n], b[:n])
