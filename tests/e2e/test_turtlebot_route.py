"""The second built-in robot repeats fgh3 route 1 with its learned chain: a TurtleBot 3 (a
3.5 m lidar, a camera, no sonar or compass) driven at half Scooter's speed, whose corner is
announced by what its camera sees of the wall ahead over the last half metre."""

from __future__ import annotations

import io
import warnings

import pytest

from commands.harness.evaluation import evaluate
from commands.harness.trial import Ending
from commands.teach import TeachPlan, teach
from sequencer.fsm.events import Trigger
from sequencer.learn.dataset import load_trials
from sequencer.learn.model import write_model
from sequencer.learn.pipeline import learn


@pytest.mark.slow
@pytest.mark.e2e
def test_the_turtlebot_teaches_learns_and_repeats_route_1(tmp_path):
    data, model = tmp_path / "recordings", tmp_path / "model"
    teach(TeachPlan(robot="turtlebot3", trials=5, out=data), stream=io.StringIO())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = learn(load_trials(data))
    write_model(result, model, report=False)
    chain = result.chain
    assert [n.label for n in chain.nodes] == ["straight", "left", "straight"]
    assert all(link.guards for link in chain.links)  # the corner has a guard, not distance alone
    # the guards' own runtime: what is asserted is that the corner is fired by a guard
    fsm = model / "fsm.yaml"
    ev = evaluate("fgh3", "route1", fsm, trials=4, robot="turtlebot3", sequencer="fsm")
    assert ev.successes == 4 and sum(t.collisions for t in ev.trials) == 0
    for t in ev.trials:
        assert t.ending is Ending.ROUTE_DONE
        turns = [c for c in t.changes if c.previous == "e1" and c.state == "e2"]
        assert [c.trigger for c in turns] == [Trigger.GUARDS]
