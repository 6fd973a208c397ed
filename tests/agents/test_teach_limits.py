"""A scripted trial's speeds and time limit come from the robot it drives, not from Scooter."""

from __future__ import annotations

import io
import math
from pathlib import Path

import pytest

from agents.sequence.operator import (
    ScriptedOperatorAgent,
    robot_operator,
    route_time_limit,
    teach_time_limit,
)
from commands.teach import TeachPlan, teach, trial_graph
from ima.robot import load_robot
from ima.testing import TestPort
from sims.world_file import load_world

MAZE = load_world("maze").routes["left_right"]


@pytest.mark.parametrize("robot", ["scooter", "turtlebot3"])
def test_the_operator_drives_at_a_fraction_of_the_robots_own_top_speed(robot: str) -> None:
    base = load_robot(robot).base
    for seed in range(20):
        habits = robot_operator(MAZE, "careful", seed, robot).habits
        cruise, turn_rate = float(habits["cruise_speed"]), float(habits["turn_rate"])  # type: ignore[arg-type]
        # the careful style cruises at 0.6 +- 0.03 of max_v, in key steps of 0.04 max_v
        assert 0.5 * base.max_v <= cruise <= 0.7 * base.max_v
        assert turn_rate == pytest.approx(0.3 * base.max_omega)  # three presses of 0.1


def test_the_limit_is_three_route_lengths_at_the_trials_own_cruise_speed() -> None:
    for robot, seed in (("scooter", 0), ("turtlebot3", 0), ("turtlebot3", 3)):
        op = robot_operator(MAZE, "careful", seed, robot)
        cruise = float(op.habits["cruise_speed"])  # type: ignore[arg-type]
        assert teach_time_limit(MAZE, op) == pytest.approx(3 * 7.5 / cruise + 10.0)
    turtle = teach_time_limit(MAZE, robot_operator(MAZE, "careful", 0, "turtlebot3"))
    scooter = teach_time_limit(MAZE, robot_operator(MAZE, "careful", 0, "scooter"))
    # 0.22 against 0.5 m/s: the TurtleBot gets about 2.3x Scooter's driving time
    assert (turtle - 10.0) / (scooter - 10.0) == pytest.approx(0.5 / 0.22, rel=0.1)
    assert turtle > 150.0 and scooter == pytest.approx(85.0)  # 85 s: what the TurtleBot had
    assert route_time_limit(7.5, 0.0) > 1e4  # a zero speed does not divide by zero


def test_the_trial_graph_and_the_operator_agent_agree_on_the_robots_limit(tmp_path: Path) -> None:
    world = load_world("maze")
    plan = TeachPlan(world="maze", route="left_right", robot="turtlebot3", out=tmp_path)
    graph, meta = trial_graph(plan, world, MAZE, 1)
    params = graph.agents["operator"].params
    assert params.robot == "turtlebot3"
    assert math.isclose(params.time_limit, meta["time_limit"])
    habits = meta["operator_habits"]
    assert habits["cruise_speed"] <= 0.7 * 0.22
    # the agent, left to work out its own limit from the same trial, finds the same one
    agent = ScriptedOperatorAgent(
        "operator",
        ScriptedOperatorAgent.Params(
            world="maze", route="left_right", robot="turtlebot3", seed=plan.seed + 1
        ),
        TestPort(),
    )
    agent.setup()
    assert agent.time_limit == pytest.approx(meta["time_limit"])
    explicit = trial_graph(TeachPlan(robot="turtlebot3", time_limit=42.0, out=tmp_path), world,
                           MAZE, 0)[1]  # fmt: skip
    assert explicit["time_limit"] == 42.0  # --time-limit still wins


@pytest.mark.slow
def test_the_turtlebot_teaches_the_maze_without_a_time_limit(tmp_path: Path) -> None:
    plan = TeachPlan(
        world="maze",
        route="left_right",
        robot="turtlebot3",
        trials=2,
        out=tmp_path,
        camera=False,
    )
    results = teach(plan, io.StringIO())
    assert [r.outcome for r in results] == ["reached", "reached"]
    for r in results:
        assert r.distance_to_target < 0.5
        assert 7.0 < r.path_length < 8.5
        # slower than Scooter's old limit for this route would have allowed
        assert r.duration > 3 * 7.5 / 0.3 + 10.0
