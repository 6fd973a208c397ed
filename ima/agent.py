"""The agent: IMA's unit of computation, with the same lifecycle under every runner.

An agent declares what it consumes (``inputs``), what it produces (``outputs``), the queries it
answers (``services``) and its typed ``Params``. A runner (one process per agent, or all of them
inline) builds it with a :class:`Port` that moves messages and tells the time; the agent never
sees a socket, so its logic can be tested with plain calls.
"""

from __future__ import annotations

import builtins
import copy
import dataclasses
import enum
import logging
import operator
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, Generic, Literal, Protocol

from ima.errors import ImaError
from ima.messages import Clock, Header, M, Message, shape_problem
from ima.stop import check_code

Policy = Literal["latest", "queue"]


class AgentKind(enum.Enum):
    """IMA's agent kinds: what an agent stands for in the robot's architecture."""

    RESOURCE = "resource"  # wraps a sensor or an actuator
    BEHAVIOR = "behavior"  # a reflex: sensing to acting, no memory of the route
    SKILL = "skill"  # a behaviour with a goal and a notion of done
    ENVIRONMENT = "environment"  # models of the world: features, landmarks, corridors
    SEQUENCE = "sequence"  # orders behaviours in time: the FSM, teleoperation, the recorder


@dataclass(frozen=True, slots=True)
class Input(Generic[M]):
    """A declared input: its message type and how a backlog is handled.

    ``latest`` keeps only the newest message (a camera frame, a scan for a reflex); ``queue`` is a
    bounded FIFO of ``depth`` messages for consumers that need every one (the recorder).
    ``Input(LaserScan)`` is an ``Input[LaserScan]`` to the type checker; ``Input(Message)``
    accepts any message type.

    Args:
        type: the message class this input takes.
        policy: ``"latest"`` or ``"queue"``.
        depth: how many messages a queue holds (0: 1 for latest, 1000 for a queue).
        required: the graph refuses to start when nothing is wired to it.

    Raises:
        ValueError: for a policy other than ``"latest"`` or ``"queue"``.
    """

    type: builtins.type[M] = Message  # type: ignore[assignment]
    policy: Policy = "latest"
    depth: int = 0
    required: bool = False

    def __post_init__(self) -> None:
        if self.policy not in ("latest", "queue"):
            raise ValueError(f"input policy must be 'latest' or 'queue', not {self.policy!r}")
        if self.depth <= 0:
            object.__setattr__(self, "depth", 1 if self.policy == "latest" else 1000)


class Port(Protocol):
    """What a runner gives an agent: sending, time, queries and the stop request.

    A port may also have ``attach(agent)``, called once from :class:`Agent`'s constructor, when
    it feeds the agent itself (:class:`ima.testing.TestPort` does); a runner's port need not.
    """

    def send(self, output: str, msg: Message) -> None:
        """Send a message the agent published.

        Args:
            output: the agent's declared output.
            msg: the message, already stamped.
        """

    def now(self) -> float:
        """The graph clock.

        Returns:
            Seconds: wall time, or the simulator's time.
        """

    def request(self, address: str, msg: Message, timeout: float) -> Message:
        """Ask a service and wait for its answer.

        Args:
            address: ``agent/service``.
            msg: the question.
            timeout: seconds to wait.

        Returns:
            The answer.
        """

    def stop_graph(self, reason: str, code: str | None = None) -> None:
        """Ask the runner to end the graph cleanly.

        Args:
            reason: what a person reads.
            code: what a program tests (checked by :func:`ima.stop.check_code`).
        """

    def advance(self, time: float) -> None:
        """Move the graph clock (the clock owner's publish of a Clock does).

        Args:
            time: the new graph time, in seconds.
        """


class Agent:
    """Base class of every agent; subclasses override the lifecycle hooks they need.

    A subclass declares ``inputs``, ``outputs``, ``services`` and a ``Params`` dataclass, and
    handles input ``x`` in ``on_x(msg)`` (or every input in ``on_input(name, msg)``).

    Args:
        name: the agent's name in its graph (the source of what it publishes).
        params: an instance of its ``Params``, validated by the graph loader.
        port: what moves its messages and tells the time: a runner's, or a
            :class:`ima.testing.TestPort` in a unit test.
    """

    kind: ClassVar[AgentKind] = AgentKind.BEHAVIOR
    inputs: ClassVar[dict[str, Input[Any]]] = {}
    outputs: ClassVar[dict[str, type[Message]]] = {}
    services: ClassVar[dict[str, str]] = {}
    # the input that moves the wheels (a base's ``cmd``): every path to it must pass a gate
    base_input: ClassVar[str | None] = None
    # the output a gate offers the base (the drive's ``cmd``); None: this is no safety gate
    safety_output: ClassVar[str | None] = None

    @dataclass
    class Params:
        pass

    GAP_LOG_INTERVAL: ClassVar[float] = 5.0

    def __init__(self, name: str, params: Any, port: Port) -> None:
        self.name = name
        self.params = params
        # True when the runner started this agent again after its process died (set before
        # ``setup``): an agent that keeps no state on disk can pick up where the world is
        self.restarted = False
        self.log = logging.getLogger(name)
        self.gaps: dict[str, int] = {n: 0 for n in self.inputs}
        # input -> how often its producer was seen to start again (its numbering went back):
        # an agent that judges by what an input told it over time must wait for fresh evidence
        self.producer_restarts: dict[str, int] = {n: 0 for n in self.inputs}
        # input -> messages dropped as malformed (each input's first one is logged)
        self.bad_messages: dict[str, int] = {n: 0 for n in self.inputs}
        self.latest: dict[str, Message] = {}
        # input -> the receiver's monotonic clock when its newest message came (see ima.freshness)
        self.heard_at: dict[str, float] = {}
        self._port = port
        # a port may keep a clock that never goes back (a process's time.monotonic); one
        # without (a simulated clock, a test's) is monotonic itself
        self._monotonic: Callable[[], float] = getattr(port, "monotonic", port.now)
        self._seq: dict[str, int] = {n: 0 for n in self.outputs}
        self._last_seq: dict[str, int] = {}
        self._gap_logged = 0.0
        self._handlers: dict[str, Callable[[Message], None]] = {}
        generic = getattr(self, "on_input", None)
        for n in self.inputs:
            method = getattr(self, f"on_{n}", None)
            if method is None and generic is not None:
                method = _bind_generic(generic, n)
            self._handlers[n] = method if method is not None else _ignore
        attach = getattr(port, "attach", None)
        if attach is not None:  # a port that feeds its agent (a test's) learns whom
            attach(self)

    # --- lifecycle hooks --------------------------------------------------------------------
    def setup(self) -> None:
        """Called once before the first message or tick (``self.restarted`` already set)."""

    def tick(self) -> None:
        """Called at the agent's rate on the graph clock."""

    def teardown(self) -> None:
        """Called once when the graph stops (also after a clean stop request)."""

    # --- what an agent may call -------------------------------------------------------------
    def publish(self, output: str, msg: Message) -> None:
        """Send ``msg`` on ``output``, stamped by the graph clock with the next sequence number.

        A message published once already is copied before it is stamped, so one kept by a
        receiver never changes under it.

        Args:
            output: one of the agent's declared ``outputs``.
            msg: a message of the output's declared type.

        Raises:
            ImaError: for an undeclared output, or a message of another type than declared.
        """
        try:
            seq = self._seq[output]
        except KeyError:
            raise ImaError(
                f"agent '{self.name}' publishes on undeclared output '{output}'",
                hint=f"declare it in {type(self).__name__}.outputs",
            ) from None
        expected = self.outputs[output]
        if type(msg) is not expected and expected is not Message:
            raise ImaError(
                f"agent '{self.name}' publishes {type(msg).__name__} on '{output}', "
                f"declared {expected.__name__}"
            )
        self._seq[output] = seq + 1
        if expected is Clock:  # the clock owner's clock moves before the stamp is taken
            self._port.advance(msg.time)  # type: ignore[attr-defined]
        if msg.header.source:  # already published once: don't rewrite a shared message
            msg = _clone(msg)
        msg.header = Header(self._port.now(), seq, self.name, msg.header.frame_id)
        self._port.send(output, msg)

    def last(self, name: str, cls: type[M]) -> M | None:
        """The newest message on an input, typed for the checker.

        Args:
            name: one of the agent's declared ``inputs``.
            cls: the type expected: ``self.last("laser", LaserScan)`` is a ``LaserScan | None``.

        Returns:
            The newest message, or None before the first or when it is of another type.
        """
        msg = self.latest.get(name)
        return msg if isinstance(msg, cls) else None

    def now(self) -> float:
        """The graph clock.

        Returns:
            Seconds: wall time, or the simulator's time.
        """
        return self._port.now()

    def monotonic(self) -> float:
        """A clock that never goes back, for freshness by receipt: ``time.monotonic`` under a
        wall clock, the graph clock itself in simulation (where it is deterministic).

        Returns:
            Seconds on that clock.
        """
        return self._monotonic()

    def request(self, address: str, msg: Message, timeout: float = 1.0) -> Message:
        """Ask another agent's service and wait for its answer.

        Args:
            address: ``agent/service``.
            msg: the question.
            timeout: seconds to wait.

        Returns:
            The answer.

        Raises:
            ImaError: on a timeout or an unknown service (raised by the runner's port).
        """
        return self._port.request(address, msg, timeout)

    def stop_graph(self, reason: str, code: str | None = None) -> None:
        """Ask the runner to end the whole graph cleanly (exit code 0).

        Args:
            reason: what a person reads (``str(stop)``).
            code: what a program tests (``stop.code``), such as ``"route_done"``.
        """
        if code is None:  # a port written before codes (a test's own) still works
            self._port.stop_graph(reason)
        else:
            self._port.stop_graph(reason, check_code(code))

    def check(self, name: str, msg: Message) -> str | None:
        """Why a message on an input is malformed and must be dropped.

        The default checks the arrays' shapes (:func:`ima.messages.shape_problem`); an agent
        that knows more (the robot's beam count) extends it.

        Args:
            name: the input it arrived on.
            msg: the message.

        Returns:
            What is wrong with it, or ``None`` when nothing is.
        """
        return shape_problem(msg)

    # --- called by runners ------------------------------------------------------------------
    def _drop(self, name: str, msg: Message, why: str) -> None:
        count = self.bad_messages.get(name, 0)
        self.bad_messages[name] = count + 1
        if count == 0:
            self.log.warning(
                "dropped a malformed message on '%s' from '%s' (further ones counted, not "
                "logged): %s", name, msg.header.source, why,
            )  # fmt: skip

    def _deliver(self, name: str, msg: Message) -> None:
        why = self.check(name, msg)
        if why is not None:
            self._drop(name, msg, why)
            return
        seq = msg.header.seq
        last = self._last_seq.get(name)
        if last is not None and seq <= last:
            self.producer_restarts[name] = self.producer_restarts.get(name, 0) + 1
        if last is not None and seq > last + 1:
            self.gaps[name] += seq - last - 1
            now = time.monotonic()
            if now - self._gap_logged > self.GAP_LOG_INTERVAL:
                self._gap_logged = now
                self.log.warning("missed messages so far: %s", self._gap_text())
        self._last_seq[name] = seq
        self.heard_at[name] = self._monotonic()
        before = self.latest.get(name)
        self.latest[name] = msg
        try:
            self._handlers[name](msg)
        except (ValueError, IndexError, TypeError, ArithmeticError) as exc:
            # a message whose shape slipped past ``check`` does not end the agent either
            if before is None:
                self.latest.pop(name, None)
            else:
                self.latest[name] = before
            self._drop(name, msg, f"{type(exc).__name__}: {exc}")

    def _gap_text(self) -> str:
        return ", ".join(f"{n}={g}" for n, g in self.gaps.items() if g) or "none"

    def _report_gaps(self) -> None:
        if any(self.gaps.values()):
            self.log.info("missed messages in total: %s", self._gap_text())
        if any(self.bad_messages.values()):
            text = ", ".join(f"{n}={c}" for n, c in self.bad_messages.items() if c)
            self.log.info("malformed messages dropped in total: %s", text)


def _clone(msg: Message) -> Message:
    """A shallow copy: every field read by one C getter and handed to the dataclass's own
    ``__init__``, quicker than ``copy.copy`` or a loop over the slots."""
    cls = type(msg)
    fields = _FIELDS.get(cls)
    if fields is None:
        if not dataclasses.is_dataclass(cls) or not all(f.init for f in dataclasses.fields(cls)):
            return copy.copy(msg)
        names = [f.name for f in dataclasses.fields(cls)]
        fields = _FIELDS[cls] = operator.attrgetter(*names) if len(names) > 1 else _one(names[0])
    return cls(*fields(msg))


_FIELDS: dict[type, Callable[[Any], tuple[Any, ...]]] = {}


def _one(name: str) -> Callable[[Any], tuple[Any, ...]]:
    get = operator.attrgetter(name)
    return lambda obj: (get(obj),)


def _ignore(msg: Message) -> None:
    return None


def _bind_generic(generic: Callable[[str, Message], None], name: str) -> Callable[[Message], None]:
    def handler(msg: Message) -> None:
        generic(name, msg)

    return handler
