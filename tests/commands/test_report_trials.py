"""``ima evaluate`` puts its trials in the model's report.html: the map, each path, its state
changes where they happened."""

from __future__ import annotations

import json
import warnings

import pytest

from commands.harness.evaluation import evaluate
from commands.report_trials import write_trials
from sequencer.learn.dataset import load_trials
from sequencer.learn.model import write_model
from sequencer.learn.pipeline import learn
from sequencer.learn.report_html import EVALUATION_DATA

pytestmark = pytest.mark.slow


def test_evaluated_trials_are_drawn_on_the_map(route_models, tmp_path):
    route_models.fsm("route1")  # taught once per session
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = learn(load_trials(route_models.data("route1")))
    fsm = write_model(result, tmp_path / "model")  # with its report, report.html among it
    page = (tmp_path / "model" / "report.html").read_text()
    assert page.count('class="state') == len(result.chain.nodes) and "polyline" in page
    evaluation = evaluate("fgh3", "route1", fsm, trials=2, seed=0)
    out = write_trials(fsm.parent, [evaluation])
    assert out is not None
    data = json.loads((fsm.parent / EVALUATION_DATA).read_text())
    (policy,) = data["policies"]
    assert [t["success"] for t in policy["trials"]] == [t.success for t in evaluation.trials]
    for trial, outcome in zip(policy["trials"], evaluation.trials, strict=True):
        assert len(trial["trajectory"]) == len(outcome.trajectory)
        assert [c["state"] for c in trial["changes"]] == [c.state for c in outcome.changes]
        end = outcome.trajectory[-1]
        last = trial["changes"][-1]  # the route's end: where the robot stopped, near enough
        assert abs(last["x"] - end[0]) < 0.5 and abs(last["y"] - end[1]) < 0.5
    page = out.read_text()
    assert page.count('class="trial"') == 2 and page.count('class="change"') >= 6
