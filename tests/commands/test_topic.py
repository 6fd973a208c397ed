"""``ima topic`` and ``ima graph show`` on a graph running as processes, found by its name."""

from __future__ import annotations

import io
import json
import os
import threading
import time

import pytest

from commands.topic import Rate, twist_of
from ima.cli import main
from ima.graph import Graph, load_graph
from ima.launcher import Launcher, LaunchResult
from ima.runs import find

pytestmark = [pytest.mark.e2e, pytest.mark.slow]


NAME = f"topic-test-{os.getpid()}"  # other runs of the suite may run talker_listener too


@pytest.fixture
def talking():
    data = load_graph("talker_listener", overrides={"talker": {"count": 0, "rate": 20}}).to_dict()
    graph = Graph.from_dict({**data, "graph": NAME})
    launcher = Launcher(graph, io.StringIO())
    result: list[LaunchResult] = []
    thread = threading.Thread(target=lambda: result.append(launcher.run(timeout=20.0)))
    thread.start()
    deadline = time.monotonic() + 20.0
    while not launcher.started and time.monotonic() < deadline:
        time.sleep(0.05)
    yield launcher
    launcher.signalled = "the test"
    thread.join(10.0)


def test_the_tools_see_the_running_graph(talking, capsys) -> None:
    run = find(NAME)
    assert run.folder == talking.run_dir
    assert main(["topic", "list", NAME]) == 0
    assert "talker/words" in capsys.readouterr().out

    assert main(["topic", "echo", NAME, "talker/words", "--count", "3", "--json"]) == 0
    docs = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert len(docs) == 3 and all(d["type"] == "ima/Status" for d in docs)
    assert [d["seq"] for d in docs] == list(range(docs[0]["seq"], docs[0]["seq"] + 3))

    assert main(["topic", "echo", "--run", NAME, "talker/words", "--once", "--json"]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 1

    assert main(["topic", "hz", NAME, "talker/words", "--duration", "1.5", "--json"]) == 0
    hz = json.loads(capsys.readouterr().out)
    assert hz["hz"] == pytest.approx(20.0, rel=0.05) and hz["messages"] >= 10

    assert main(["topic", "hz", "talker/words", "--run", NAME, "--duration", "2.2"]) == 0
    lines = capsys.readouterr().out.splitlines()  # one a second as it goes, then the summary
    assert len(lines) == 3 and "window" in lines[1] and "messages in" in lines[2]

    time.sleep(1.2)  # the launcher's status is a second old at most
    assert main(["graph", "show", NAME, "--json"]) == 0
    show = json.loads(capsys.readouterr().out)
    agents = {a["agent"]: a for a in show["agents"]}
    assert agents["listener"]["inputs"] == {"words": "talker/words"}
    assert agents["talker"]["running"] and agents["talker"]["restarts"] == 0


def test_an_unknown_graph_or_topic_is_a_clear_error(talking, capsys) -> None:
    assert main(["topic", "list", "no_such_graph"]) == 2
    err = capsys.readouterr().err
    assert "no running graph called 'no_such_graph'" in err and NAME in err
    assert main(["topic", "echo", NAME, "talker/nothing", "--count", "1"]) == 2
    assert "outputs: talker/words" in capsys.readouterr().err


def test_a_rolling_rate_and_its_summary() -> None:
    rate = Rate(window=3)
    for i in range(10):
        rate.note(0.1 * i if i < 7 else 0.6 + 0.2 * (i - 6), 100.0 + 0.1 * i)
    w = rate.window()
    assert w is not None and w["window"] == 3  # the last 3 intervals only: 0.2 s apart
    assert w["hz"] == pytest.approx(5.0) and w["wall_hz"] == pytest.approx(10.0)
    assert w["min_s"] == pytest.approx(0.2) and w["std_s"] == pytest.approx(0.0, abs=1e-9)
    total = rate.summary()
    assert total["messages"] == 10 and total["hz"] == pytest.approx(9 / 1.2)
    assert Rate(5).window() is None


def test_pub_reads_a_twist_as_ros2_topic_pub_does() -> None:
    from ima.errors import ImaError

    assert twist_of("geometry_msgs/msg/Twist", "{linear: {x: 0.2}, angular: {z: -0.1}}") == (
        0.2,
        -0.1,
    )
    assert twist_of("geometry_msgs/TwistStamped", "{twist: {linear: {x: 0.3}}}") == (0.3, 0.0)
    assert twist_of("Twist", "") == (0.0, 0.0)
    for kind, text in (
        ("sensor_msgs/msg/LaserScan", "{}"),
        ("geometry_msgs/msg/Twist", "{linear: {x: .nan}}"),
        ("geometry_msgs/msg/Twist", "{linear: {x: fast}}"),
        ("geometry_msgs/msg/Twist", "[1, 2"),
    ):
        with pytest.raises(ImaError):
            twist_of(kind, text)
