"""The graph builder: graphs assembled by name and type, validated as files are."""

from __future__ import annotations

from pathlib import Path

import pytest

from ima.builder import GraphBuilder
from ima.errors import ImaError
from ima.graph import load_graph


def test_a_loaded_graph_builds_back_the_same():
    graph = load_graph("sim-repeat")
    again = GraphBuilder.from_graph(graph).build()
    assert again.to_dict() == graph.to_dict()
    assert again.order == graph.order


def test_the_robot_is_set_once_for_every_agent_that_takes_one():
    graph = GraphBuilder.load("sim-repeat").set_robot("turtlebot3")
    graph.add("watch", "foxglove", rate=5.0, inputs={"pose": "simulator/pose"})
    built = graph.build()
    assert built.robot == "turtlebot3"
    takes = {n for n, a in built.agents.items() if hasattr(a.params, "robot")}
    assert {"simulator", "watch"} <= takes
    assert {built.agents[n].params.robot for n in takes} == {"turtlebot3"}
    # an agent added after the robot was set, with no robot of its own, gets the graph's
    assert built.agents["watch"].params.robot == "turtlebot3"


def test_a_graph_file_gives_its_robot_at_graph_level(tmp_path: Path):
    text = (
        "robot: turtlebot3\nagents:\n  drive: {kind: drive, rate: 20, params: {layers: [teleop]}}\n"
    )
    assert load_graph(text).agents["drive"].params.robot == "turtlebot3"
    path = tmp_path / "g.yaml"
    path.write_text(text + "  other: {kind: drive, rate: 20, params: {robot: scooter}}\n")
    with pytest.raises(ImaError, match="says robot 'scooter', the graph robot 'turtlebot3'") as e:
        load_graph(path)
    assert e.value.line == 4 and e.value.key == "agents.other.params.robot"


def test_agents_are_added_wired_and_removed_by_name():
    graph = GraphBuilder.load("sim-repeat")
    with pytest.raises(ImaError, match="already has an agent 'drive'"):
        graph.add("drive", "drive")
    with pytest.raises(ImaError, match="no agent 'nobody'") as e:
        graph.set_params("nobody", x=1)
    assert "simulator" in (e.value.hint or "")
    fed = {
        n: i for n in graph.agents for i, s in graph.inputs_of(n).items() if s == "sequencer/cmd"
    }
    assert fed  # the motor schema's desired twist
    before = {n: [i for i, s in graph.inputs_of(n).items() if s != "sequencer/state"] for n in fed}
    graph.rewire("sequencer/cmd", "policy/cmd").remove("sequencer")
    assert "sequencer" not in graph.agents
    assert not any(
        s.startswith("sequencer/") for n in graph.agents for s in graph.inputs_of(n).values()
    )
    assert {
        n: list(graph.inputs_of(n)) for n in fed
    } == before  # in place, in order; its state gone
    with pytest.raises(ImaError, match="unknown agent 'policy'"):
        graph.build()
    graph.add("policy", "replay-baseline", rate=10, params={"exemplar": "x"})
    built = graph.build()
    assert {built.agents[n].inputs[i].address for n, i in fed.items()} == {"policy/cmd"}


def test_what_a_file_refuses_the_builder_refuses():
    graph = GraphBuilder.load("sim-drive").connect("drive", "nothing", "sim/laser")
    with pytest.raises(ImaError, match="has no input 'nothing'") as e:
        graph.build()
    assert e.value.key == "agents.drive.inputs.nothing"
    graph = GraphBuilder.load("sim-drive").set_params("sim", slip=-3.0)
    with pytest.raises(ImaError, match="slip"):
        graph.build()


def test_rates_and_pacing():
    graph = GraphBuilder.load("sim-repeat").set_rate("features", 3.0)
    assert "rate" not in graph.params_of("features") or graph.params_of("features")["rate"] == 3.0
    assert graph.build().agents["features"].rate == 3.0
    assert graph.pace() and graph.build().agents["simulator"].params.realtime is True
    wall = GraphBuilder.load("talker_listener")
    assert wall.pace() is False


def test_a_kind_attaches_itself_or_says_it_cannot():
    graph = GraphBuilder.load("sim-repeat").attach("foxglove", port=0, teleop=True).build()
    assert graph.agents["foxglove"].inputs["state"].address == "sequencer/state"
    assert graph.agents["drive"].inputs["teleop"].address == "foxglove/teleop"
    with pytest.raises(ImaError, match="kind 'drive' cannot attach"):
        GraphBuilder.load("sim-drive").attach("drive")


def test_a_graph_built_from_nothing():
    graph = (
        GraphBuilder("two", robot="turtlebot3")
        .add("talker", "talker", rate=20.0, params={"count": 3})
        .add("listener", "listener", inputs={"words": "talker/words"})
        .build()
    )
    assert graph.name == "two" and graph.order == ["talker", "listener"]
    assert graph.agents["listener"].inputs["words"].address == "talker/words"
    assert graph.robot == "turtlebot3"  # no agent of these takes one
