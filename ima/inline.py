"""All agents of a graph in one process, deterministic: what tests and evaluation sweeps use.

Agents run in the graph's fixed order. With a wall clock, ticks are scheduled in real time and
every message is delivered, first in first out, before the next tick. With a simulated clock one
*step* is: the clock owner handles what reached it and ticks (moving time), then every other agent
in order handles what reached it and ticks if due. What an agent publishes reaches agents later in
the order within the step and earlier ones at the next step, which is exactly what the process
runner's lockstep reproduces, so both give the same messages.
"""

from __future__ import annotations

import heapq
import time
from collections import deque
from collections.abc import Callable
from typing import Any

from ima.agent import Agent
from ima.clock import TickSchedule
from ima.errors import ImaError
from ima.graph import Graph
from ima.messages import Message
from ima.stop import Stop, StopKind

Tap = Callable[[Message], None]
_Route = tuple[Agent, str, bool]  # consumer, its input, conflate (policy "latest")
_CONDITION = Stop(StopKind.CONDITION, None, "condition met")


class _InlinePort:
    __slots__ = ("_address", "_name", "_owner", "_runner")

    def __init__(self, runner: InlineRunner, name: str) -> None:
        self._runner = runner
        self._name = name
        self._owner = name == runner.graph.clock_owner
        self._address = f"{name}/"

    def send(self, output: str, msg: Message) -> None:
        self._runner._route(self._address + output, msg)

    def now(self) -> float:
        return self._runner._now()

    def monotonic(self) -> float:
        return self._runner.time if self._runner.sim else time.monotonic()

    def advance(self, t: float) -> None:
        if self._owner:
            self._runner.time = t

    def request(self, address: str, msg: Message, timeout: float) -> Message:
        return self._runner.request(address, msg)

    def stop_graph(self, reason: str, code: str | None = None) -> None:
        if self._runner.stop is None:
            self._runner.stop = Stop(StopKind.REQUESTED, self._name, reason, code)


class InlineRunner:
    """Build every agent of ``graph`` in this process and run them deterministically."""

    def __init__(self, graph: Graph) -> None:
        self.graph = graph
        self.sim = graph.clock == "sim"
        self.time = 0.0
        self.stop: Stop | None = None  # set by an agent's stop_graph
        self._start_wall = time.time()
        self._taps: dict[str, list[Tap]] = {}
        self._routes: dict[str, list[_Route]] = {}
        self._fifo: deque[tuple[Agent, str, Message]] = deque()
        self._inbox: dict[str, list[tuple[str, Message, bool]]] = {n: [] for n in graph.order}
        self.agents: dict[str, Agent] = {}
        for name in graph.order:
            spec = graph.agents[name]
            agent = spec.cls(name, spec.params, _InlinePort(self, name))
            agent.restarted = False  # inline, nothing is ever restarted
            self.agents[name] = agent
        for name in graph.order:
            for conn in graph.agents[name].inputs.values():
                route = (self.agents[name], conn.input, conn.policy == "latest")
                self._routes.setdefault(conn.address, []).append(route)
        self._schedules = {
            n: TickSchedule(graph.agents[n].rate)  # type: ignore[arg-type]
            for n in graph.order
            if graph.agents[n].rate is not None
        }
        self._closed = False
        for agent in self.agents.values():
            agent.setup()

    # --- taps and queries -------------------------------------------------------------------
    def subscribe(self, address: str, callback: Tap) -> None:
        """Call ``callback(msg)`` for every message published on ``agent/output``."""
        agent, _, output = address.partition("/")
        if agent not in self.agents or output not in self.agents[agent].outputs:
            raise ImaError(f"no output '{address}' in graph '{self.graph.name}'", key=address)
        self._taps.setdefault(address, []).append(callback)
        self._routes.setdefault(address, [])

    def request(self, address: str, msg: Message) -> Message:
        agent, _, service = address.partition("/")
        target = self.agents.get(agent)
        if target is None or service not in target.services:
            raise ImaError(f"no service '{address}' in graph '{self.graph.name}'", key=address)
        answer: Message = getattr(target, target.services[service])(msg)
        return answer

    # --- running ----------------------------------------------------------------------------
    def run(self, until: Callable[[], bool] | None = None, max_time: float | None = None) -> Stop:
        """Run until an agent stops the graph, ``until()`` holds or ``max_time`` (graph seconds
        since the start) has passed; returns how it ended."""
        if self._closed:
            raise ImaError("this inline runner was closed; build a new one")
        if self.sim:
            return self._run_sim(until, max_time)
        return self._run_wall(until, max_time)

    def close(self) -> None:
        """Tear every agent down (in graph order); safe to call twice."""
        if self._closed:
            return
        self._closed = True
        for agent in self.agents.values():
            agent.teardown()
            agent._report_gaps()

    def __enter__(self) -> InlineRunner:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _now(self) -> float:
        return self.time if self.sim else time.time()

    def _route(self, address: str, msg: Message) -> None:
        taps = self._taps.get(address)
        if taps:
            for tap in taps:
                tap(msg)
        routes = self._routes.get(address)
        if not routes:
            return
        if self.sim:
            inbox = self._inbox
            for agent, input_name, latest in routes:
                inbox[agent.name].append((input_name, msg, latest))
        else:
            for agent, input_name, _ in routes:
                self._fifo.append((agent, input_name, msg))

    def _run_sim(self, until: Callable[[], bool] | None, max_time: float | None) -> Stop:
        owner = self.graph.clock_owner
        order = [(n, self.agents[n], self._schedules.get(n)) for n in self.graph.order]
        while True:
            for name, agent, schedule in order:
                batch = self._inbox[name]
                if batch:
                    self._inbox[name] = []
                    _deliver_batch(agent, batch)
                if name == owner or (schedule is not None and schedule.due(self.time)):
                    agent.tick()
            if self.stop is not None:
                return self.stop
            if until is not None and until():
                return _CONDITION
            if max_time is not None and self.time >= max_time:
                return Stop(StopKind.TIMEOUT, None, f"reached {max_time:g} s of simulated time")

    def _run_wall(self, until: Callable[[], bool] | None, max_time: float | None) -> Stop:
        start = time.time()
        heap = [(start, i, n) for i, n in enumerate(self.graph.order) if n in self._schedules]
        heapq.heapify(heap)
        self._drain()
        while True:
            if self.stop is not None:
                return self.stop
            if until is not None and until():
                return _CONDITION
            if not heap:
                return Stop(StopKind.ALL_FINISHED, None, "nothing left to tick")
            due, i, name = heapq.heappop(heap)
            if max_time is not None and due - start > max_time:
                return Stop(StopKind.TIMEOUT, None, f"reached {max_time:g} s")
            delay = due - time.time()
            if delay > 0:
                time.sleep(delay)
            schedule = self._schedules[name]
            if schedule.due(max(time.time(), due)):
                self.agents[name].tick()
            self._drain()
            heapq.heappush(heap, (schedule.next or due, i, name))

    def _drain(self) -> None:
        fifo = self._fifo
        while fifo:
            agent, input_name, msg = fifo.popleft()
            agent._deliver(input_name, msg)


def _deliver_batch(agent: Agent, batch: list[tuple[str, Message, bool]]) -> None:
    """Deliver in arrival order; a ``latest`` input gets only its newest message of the batch."""
    newest: dict[str, int] = {}
    for i, (input_name, _, latest) in enumerate(batch):
        if latest:
            newest[input_name] = i
    for i, (input_name, msg, latest) in enumerate(batch):
        if not latest or newest[input_name] == i:
            agent._deliver(input_name, msg)
