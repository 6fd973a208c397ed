"""An agent is tested from outside: :class:`ima.testing.TestPort` feeds its inputs.

The port delivers to the agent built on it, refuses an input the agent does not declare or a
message of the wrong type with an ImaError, and no test reaches into the runner's private
``_deliver``.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from agents.examples import Follower, Listener
from ima.errors import ImaError
from ima.messages import Header, Pose2D, Status, Twist
from ima.testing import TestPort

TESTS = Path(__file__).resolve().parents[1]


def test_deliver_reaches_the_handler_and_the_latest_message() -> None:
    port = TestPort()
    agent = Listener("listener", Listener.Params(quiet=True), port)
    agent.setup()
    for k, text in enumerate(["one", "two", "three"]):
        port.deliver("words", Status(Header(0.1 * k, k, "talker"), text=text), t=0.1 * k)
    assert agent.heard == ["one", "two", "three"]
    assert agent.last("words", Status) is not None
    assert agent.last("words", Status).text == "three"  # type: ignore[union-attr]
    assert port.t == pytest.approx(0.2) and agent.gaps["words"] == 0


def test_a_gap_in_the_sequence_numbers_is_counted() -> None:
    port = TestPort()
    agent = Listener("listener", Listener.Params(quiet=True), port)
    agent.setup()
    port.deliver("words", Status(Header(0.0, 3, "talker"), text="a"))
    port.deliver("words", Status(Header(0.1, 7, "talker"), text="b"))
    assert agent.gaps["words"] == 3


def test_the_agent_answers_on_its_outputs_after_a_delivery() -> None:
    port = TestPort()
    agent = Follower("follower", Follower.Params(), port)
    agent.setup()
    agent.tick()
    assert port.on("cmd") == []  # nothing heard yet, nothing said
    port.deliver("pose", Pose2D(Header(0.0, 0, "walker"), x=0.25), t=0.1)
    agent.tick()
    (cmd,) = port.on("cmd")
    assert isinstance(cmd, Twist) and cmd.v == pytest.approx(2.0 * (1.0 - 0.25))
    assert cmd.header.stamp == pytest.approx(0.1) and cmd.header.source == "follower"


def test_an_undeclared_input_is_an_error_naming_the_inputs() -> None:
    port = TestPort()
    Listener("listener", Listener.Params(quiet=True), port)
    with pytest.raises(ImaError, match=r"no input 'word' \(its inputs: words\)"):
        port.deliver("word", Status(text="x"))


def test_a_message_of_another_type_is_an_error() -> None:
    port = TestPort()
    Listener("listener", Listener.Params(quiet=True), port)
    with pytest.raises(ImaError, match="takes Status, not Twist"):
        port.deliver("words", Twist())


def test_a_port_feeds_one_agent() -> None:
    port = TestPort()
    with pytest.raises(ImaError, match="with no agent"):
        port.deliver("words", Status(text="x"))
    Listener("a", Listener.Params(quiet=True), port)
    with pytest.raises(ImaError, match="its own TestPort"):
        Listener("b", Listener.Params(quiet=True), port)


def test_no_test_reaches_into_the_runner_side_of_an_agent() -> None:
    """The agent's private deliver is the runners'; tests feed it through ``TestPort.deliver``."""
    private = re.compile(r"[.]" + r"_deliver\b")  # split, so this line is not a hit
    found = [
        f"{path.relative_to(TESTS)}:{n}"
        for path in sorted(TESTS.rglob("*.py"))
        for n, line in enumerate(path.read_text().splitlines(), 1)
        if private.search(line)
    ]
    assert found == []
    assert private.search("agent." + "_deliver('laser', scan)")  # the check can fail
