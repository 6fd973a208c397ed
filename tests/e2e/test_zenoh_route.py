"""The learned route driven, and a route taught, through the Zenoh link on loopback: a stand-in
robot process runs the simulator and speaks ROS 2 as zenoh-bridge-ros2dds does; the graph runs as
on a real robot (wall clock, one process per agent for the run)."""

from __future__ import annotations

import io

import pytest
from zenoh_endpoints import free_endpoint

from agents.resource.standin_robot import StandinProcess
from commands.harness.trial import Ending, TrialSpec, run_trial
from commands.teach import TeachPlan, teach
from sequencer.learn.dataset import load_trials

pytestmark = [pytest.mark.slow, pytest.mark.e2e]


def test_the_learned_route_is_completed_through_the_link(route_models):
    fsm = route_models.fsm("route1")
    endpoint = free_endpoint()
    spec = TrialSpec(fsm=fsm, world="fgh3", route="route1", seed=3, link="zenoh",
                     connect=(endpoint,), truth=True)  # fmt: skip
    log = io.StringIO()
    with StandinProcess(endpoint, world="fgh3", route="route1", seed=3) as robot:
        run = run_trial(spec, processes=True, output=log)
        said = robot.stop()
    assert run.ending is Ending.ROUTE_DONE, (run.stop, log.getvalue()[-2000:])
    assert run.success, (run.final_error, said)
    assert [c.state for c in run.changes][:3] == ["e1", "e2", "e3"]
    assert 20.0 < run.time < 200.0  # the robot's own seconds, not a simulated fast-forward


def test_teach_records_the_operators_trial_through_the_link(tmp_path):
    endpoint = free_endpoint()
    plan = TeachPlan(world="fgh3", route="route1", trials=1, out=tmp_path / "data",
                     link="zenoh", connect=(endpoint,), truth=True, time_limit=240.0)  # fmt: skip
    with StandinProcess(endpoint, world="fgh3", route="route1", seed=0, operator="careful"):
        (result,) = teach(plan, stream=io.StringIO())
    assert result.reached, result.line()
    (trial,) = load_trials(tmp_path / "data")  # what `ima learn` reads
    for stream in ("laser", "sonar", "odom", "dmu", "compass", "cmd", "pose"):
        assert len(trial.signals[stream]) > 30, stream
    assert trial.frames is not None and len(trial.frames) > 30
