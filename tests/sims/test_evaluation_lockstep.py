"""One evaluation trial inline and as processes (ima.launcher, lockstep): one trajectory."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from exemplar_fixture import START, route1_exemplar

from commands.harness.trial import Ending, Policy, TrialSpec, run_trial
from sequencer.learn.demonstration import write_exemplar


@pytest.mark.slow
@pytest.mark.e2e
@pytest.mark.parametrize("policy", [Policy.ODOMETRY])
def test_inline_and_process_runs_give_the_same_trajectory(tmp_path: Path, policy: Policy):
    write_exemplar(tmp_path, route1_exemplar())
    model = tmp_path / "fsm.yaml"  # a baseline reads only the mean demonstration beside it
    spec = TrialSpec(model, "fgh3", "route1", policy=policy, start=START, oracle=(0, 0.0, 0.0, 0.0))
    inline = run_trial(spec)
    assert inline.ending is Ending.POLICY_DONE
    processes = run_trial(spec, processes=True)
    assert processes.ending is Ending.POLICY_DONE
    a, b = inline.trajectory, processes.trajectory
    assert len(a) > 200 and abs(len(a) - len(b)) <= 1  # ~35 s at 10 Hz, ended at the same place
    n = min(len(a), len(b))
    assert np.array_equal(a[:n], b[:n])  # x, y, theta: bit for bit
