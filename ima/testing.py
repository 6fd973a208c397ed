"""An agent without a runner, for unit tests of agents.

An :class:`~ima.agent.Agent` talks to whatever runs it through a :class:`~ima.agent.Port`.
:class:`TestPort` is a port that feeds one agent and remembers: what the agent published, when it
asked the graph to stop, and a clock the test sets by hand. With it an agent's ``setup``, handlers
and ``tick`` can be driven from outside, with no sockets, processes or graph file::

    port = TestPort()
    agent = Drive("drive", Drive.Params(), port)
    agent.setup()
    port.deliver("laser", scan, t=0.1)
    agent.tick()
    assert port.on("cmd")[-1].v == 0.0
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ima.errors import ImaError
from ima.messages import Message

if TYPE_CHECKING:
    from ima.agent import Agent


class TestPort:
    """A :class:`~ima.agent.Port` that records instead of sending, and delivers what a test gives.

    Args:
        t: the graph clock at the start, in seconds.
    """

    __test__ = False  # not a pytest test class, despite the name

    def __init__(self, t: float = 0.0) -> None:
        self.t = t
        self.sent: list[tuple[str, Message]] = []
        self.stopped: list[str] = []
        self.stop_codes: list[str | None] = []
        self._agent: Agent | None = None

    def attach(self, agent: Agent) -> None:
        """Called by the agent's constructor: the agent this port feeds.

        Args:
            agent: the agent built with this port.

        Raises:
            ImaError: when a second agent is built on the same port.
        """
        if self._agent is not None and self._agent is not agent:
            raise ImaError(
                f"agent '{agent.name}' built on the test port of '{self._agent.name}'",
                hint="give every agent its own TestPort()",
            )
        self._agent = agent

    def deliver(self, input: str, msg: Message, *, t: float | None = None) -> None:
        """Hand ``msg`` to the agent's input ``input``, as a runner does when it arrives.

        The message arrives as given, header and all: a test that stamps its messages with
        growing sequence numbers sees the agent count the gaps between them.

        Args:
            input: the name of one of the agent's declared inputs.
            msg: a message of the input's declared type.
            t: when given, the port's clock is set to it first.

        Raises:
            ImaError: before any agent is built on this port, for an input the agent does not
                declare, or a message of another type than the input's.
        """
        agent = self._agent
        if agent is None:
            raise ImaError(
                f"deliver('{input}') on a test port with no agent",
                hint="build the agent with this port first: Agent(name, params, port)",
            )
        declared = type(agent).inputs.get(input)
        if declared is None:
            known = ", ".join(sorted(type(agent).inputs)) or "none"
            raise ImaError(
                f"agent '{agent.name}' has no input '{input}' (its inputs: {known})",
                hint=f"declare it in {type(agent).__name__}.inputs",
            )
        if declared.type is not Message and not isinstance(msg, declared.type):
            raise ImaError(
                f"input '{input}' of agent '{agent.name}' takes {declared.type.__name__}, "
                f"not {type(msg).__name__}"
            )
        if t is not None:
            self.t = t
        agent._deliver(input, msg)

    def send(self, output: str, msg: Message) -> None:
        """Remember a message as published.

        Args:
            output: the output it was published on.
            msg: the message, stamped by the agent.
        """
        self.sent.append((output, msg))

    def now(self) -> float:
        """The clock the test sets.

        Returns:
            ``port.t``, in seconds.
        """
        return self.t

    def request(self, address: str, msg: Message, timeout: float) -> Message:
        """Services need a runner: always raises.

        Args:
            address: the service asked, ``agent/service``.
            msg: the question.
            timeout: seconds a runner would wait.

        Returns:
            Never.

        Raises:
            ImaError: always, naming the address.
        """
        raise ImaError(
            f"request to '{address}' from a test port",
            hint="services need a runner: use ima.inline.InlineRunner to test them",
        )

    def stop_graph(self, reason: str, code: str | None = None) -> None:
        """Remember a stop request (in ``stopped`` and ``stop_codes``).

        Args:
            reason: what a person reads.
            code: what a program tests, or None.
        """
        self.stopped.append(reason)
        self.stop_codes.append(code)

    def advance(self, time: float) -> None:
        """Move the clock, as the clock owner's publish does.

        Args:
            time: the new time, in seconds.
        """
        self.t = time

    def on(self, output: str) -> list[Any]:
        """Everything published on ``output``, oldest first.

        Args:
            output: the name of one of the agent's outputs.

        Returns:
            The messages, oldest first (an empty list before the first).
        """
        return [m for o, m in self.sent if o == output]
