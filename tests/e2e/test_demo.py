"""``ima demo`` end to end (teach, learn, evaluate), and the learned chain inline vs processes."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

from commands.demo import run_demo
from commands.harness.evaluation import StartNoise, start_poses
from commands.harness.trial import Ending, TrialSpec, run_trial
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

    # the learned chain's trial, inline and as processes, from one perturbed start
    model = tmp_path / "model"
    ex = read_exemplar(model)
    start = start_poses(ex.path, ex.episode(0), 1, 11, StartNoise())[0]
    spec = TrialSpec(model / "fsm.yaml", "fgh3", "route1", start=start, seed=3)
    inline = run_trial(spec)
    assert inline.ending is Ending.ROUTE_DONE
    processes = run_trial(spec, processes=True)
    assert processes.ending is Ending.ROUTE_DONE
    a, b = inline.trajectory, processes.trajectory
    n = min(len(a), len(b))
    assert abs(len(a) - len(b)) <= 1 and np.array_equal(a[:n], b[:n])  # the same path, to the bit
    assert [c.state for c in inline.changes] == [c.state for c in processes.changes]
