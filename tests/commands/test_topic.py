"""``ima topic`` and ``ima graph show`` on a graph running as processes, found by its name."""

from __future__ import annotations

import io
import json
import os
import threading
import time

import pytest

from commands.topic import rate_of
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

    assert main(["topic", "hz", NAME, "talker/words", "--window", "1.5", "--json"]) == 0
    hz = json.loads(capsys.readouterr().out)
    assert hz["hz"] == pytest.approx(20.0, rel=0.05)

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


def test_a_rate_from_stamps() -> None:
    assert rate_of([0.0, 0.1, 0.2, 0.3]) == pytest.approx(10.0)
    assert rate_of([0.0, 0.5]) is None
