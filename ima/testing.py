"""An agent without a runner, for unit tests of agents.

An :class:`~ima.agent.Agent` talks to whatever runs it through a :class:`~ima.agent.Port`.
:class:`TestPort` is a port that only remembers: what the agent published, when it asked the
graph to stop, and a clock the test sets by hand. With it an agent's ``setup``, handlers and
``tick`` can be driven directly, with no sockets, processes or graph file::

    port = TestPort()
    agent = Drive("drive", Drive.Params(), port)
    agent.setup()
    port.t = 0.1
    agent.tick()
    assert port.on("cmd")[-1].v == 0.0
"""

from __future__ import annotations

from typing import Any

from ima.errors import ImaError
from ima.messages import Message


class TestPort:
    """A :class:`~ima.agent.Port` that records instead of sending."""

    __test__ = False  # not a pytest test class, despite the name

    def __init__(self, t: float = 0.0) -> None:
        self.t = t
        self.sent: list[tuple[str, Message]] = []
        self.stopped: list[str] = []
        self.stop_codes: list[str | None] = []

    def send(self, output: str, msg: Message) -> None:
        self.sent.append((output, msg))

    def now(self) -> float:
        return self.t

    def request(self, address: str, msg: Message, timeout: float) -> Message:
        raise ImaError(
            f"request to '{address}' from a test port",
            hint="services need a runner: use ima.inline.InlineRunner to test them",
        )

    def stop_graph(self, reason: str, code: str | None = None) -> None:
        self.stopped.append(reason)
        self.stop_codes.append(code)

    def advance(self, time: float) -> None:
        self.t = time

    def on(self, output: str) -> list[Any]:
        """Everything published on ``output``, oldest first."""
        return [m for o, m in self.sent if o == output]
