"""Lockstep over processes: simulated time moves only when every agent has done its step.

The protocol reproduces the inline runner's step. Every agent ends its step k by sending a
marker on each of its outputs; since ZeroMQ keeps order on a connection, a consumer holding a
producer's marker k holds all of that producer's step-k messages. Agent X runs step k once it has
the clock owner's marker k (which carries the time), marker k from the producers before it in
the graph order and marker k-1 from those after it; it delivers the messages of those steps
sorted by (step, producer, publication order, input) -- the inline runner's first-in-first-out
order --
ticks if due, sends its markers and acknowledges k to the clock owner. The owner starts step k+1
when every agent has acknowledged k. An agent whose process died is waited for no longer as
soon as the launcher says so (``down`` on the control channel), and waited for again as soon as
it shows life (its acknowledgements or markers move on again: the restarted agent), so it
catches up and rejoins the clock. One whose process lives but is silent (frozen, hung) is
waited for: the clock holds, with a warning every ``lockstep_timeout``, so no agent ever runs
away with simulated time while another is stopped. A non-owner that lost clock markers while it
was stopped joins at the earliest one it still has. Each call of :meth:`Lockstep.advance` runs
at most one step, so the process reads its sockets (stop requests, acknowledgements, the
launcher's ``stop``) between any two.
"""

from __future__ import annotations

import logging
import time
from typing import Any, Protocol

import zmq

from ima.agent import Agent
from ima.clock import TickSchedule
from ima.graph import Graph
from ima.transport import (
    ACK,
    MARK,
    InputSocket,
    read,
    stop_frames,
    topic_prefix,
    unpack,
    wants_copy,
)

_EVENTS, _POLLIN = zmq.EVENTS, zmq.POLLIN
_CLOCK_OFFSET = len(topic_prefix("clock"))
_Pending = tuple[int, int, int, int, str, bool, Any, int]  # sort key, then what to deliver


class StepHost(Protocol):
    """What the lockstep protocol reads and moves in the process that runs one agent."""

    graph: Graph
    name: str
    agent: Agent
    index: int
    is_owner: bool
    restarted: bool
    inputs: list[InputSocket]
    clock_sub: zmq.Socket[bytes] | None
    control: zmq.Socket[bytes]
    schedule: TickSchedule | None
    log: logging.Logger
    stop_request: tuple[str, str | None] | None
    step: int
    time: float

    def send_markers(self, step: int) -> None: ...


class Lockstep:
    """The step protocol of one agent's process (see the module doc)."""

    def __init__(self, runtime: StepHost, acks: zmq.Socket[bytes]) -> None:
        self.rt = runtime
        self.acks = acks
        self.owner = runtime.is_owner
        self.pending: list[_Pending] = []
        self.markers: dict[str, int] = {inp.conn.input: -1 for inp in runtime.inputs}
        self.clock_times: dict[int, float] = {}
        self.acked: dict[str, int] = {n: -1 for n in runtime.graph.order if n != runtime.name}
        self.requests: dict[str, tuple[str, str | None]] = {}  # stop_graph calls, by agent
        self.lagging: set[str] = set()
        self._lag_seen: dict[str, int] = {}  # lagging name -> its step when it was left behind
        self.next = 0
        self.first = True
        self.since = time.monotonic()
        self.done = False
        self.timeout = runtime.graph.lockstep_timeout  # s between warnings while the clock holds
        self._warnings = 0  # given since the last step

    # --- receiving --------------------------------------------------------------------------
    def receive(self, inp: InputSocket) -> None:
        sock, offset, copy = inp.sock, inp.offset, inp.copy
        name, latest, producer = inp.conn.input, inp.conn.policy == "latest", inp.producer_index
        slot = inp.slot
        while int(sock.get(_EVENTS)) & _POLLIN:
            step, ordinal, frames = read(sock, offset, copy)
            if ordinal == MARK:
                self.markers[name] = step
            else:
                self.pending.append((step, producer, ordinal, slot, name, latest, frames, offset))
                inp.copy = copy = wants_copy(frames)

    def receive_clock(self) -> None:
        sock = self.rt.clock_sub
        assert sock is not None
        while int(sock.get(_EVENTS)) & _POLLIN:
            step, ordinal, value = read(sock, _CLOCK_OFFSET, True)
            if ordinal == MARK:
                self.clock_times[step] = value

    def receive_acks(self) -> None:
        while True:
            try:
                name, step, *stop = self.acks.recv_multipart(zmq.NOBLOCK)
            except zmq.Again:
                return
            agent = name.decode()
            self.acked[agent] = ACK.unpack(step)[0]
            if stop:
                reason, code = stop
                self.requests.setdefault(agent, (reason.decode(), code.decode() or None))

    def agent_down(self, agent: str) -> None:
        """The launcher saw ``agent``'s process end: step on without it at once (its inputs
        fall silent) instead of waiting ``lockstep_timeout``; it rejoins when it is back."""
        gone = [f"agent {agent}"] if self.owner and agent in self.acked else []
        gone += [f"input {i.conn.input}" for i in self.rt.inputs if i.conn.agent == agent]
        if gone:
            self.rt.log.warning(
                "step %d: agent '%s' is down; stepping on without it (the run is no longer "
                "reproducible)", self.next, agent,
            )  # fmt: skip
            for name in gone:
                self._leave_behind(name, self._seen(name))

    def _seen(self, name: str) -> int:
        what, _, who = name.partition(" ")
        return self.acked.get(who, -1) if what == "agent" else self.markers.get(who, -1)

    def _leave_behind(self, name: str, seen: int) -> None:
        self.lagging.add(name)
        self._lag_seen[name] = seen

    # --- stepping ---------------------------------------------------------------------------
    def advance(self) -> float:
        """Run every step that is ready; the poll timeout (seconds) until the next check."""
        if not self.done and self._ready():
            if self.owner and self.next > 0 and self._stop_requested():
                return 0.5
            self._step(self.next)
            return 0.0  # what came in meanwhile is read before the next step
        return 0.5

    def _stop_requested(self) -> bool:
        """The first stop request in graph order (the owner's own first), sent on the
        requester's behalf once every agent has finished the step it was made in."""
        if self.rt.stop_request is not None:
            self.requests[self.rt.name] = self.rt.stop_request
        for name in self.rt.graph.order:
            if name in self.requests:
                reason, code = self.requests[name]
                self.done = True
                self.rt.control.send_multipart(stop_frames(name, reason, code))
                return True
        return False

    def _ready(self) -> bool:
        k = self.next
        waits: list[tuple[str, int, int]] = []  # what, seen, needed
        if self.owner:
            if k == 0:
                return True
            waits += [(f"agent {n}", s, k - 1) for n, s in self.acked.items()]
            waits += [(f"input {i}", m, k - 1) for i, m in self.markers.items()]
        else:
            if k not in self.clock_times:
                if self.first and self.rt.restarted and self.clock_times:
                    self.next = min(self.clock_times)  # joining a running graph
                    return True
                if self.clock_times and min(self.clock_times) > k:
                    # markers lost while this process was stopped: join at the earliest kept
                    self.rt.log.warning(
                        "step %d: clock markers up to %d lost; joining at step %d (the run is "
                        "no longer reproducible)", k, min(self.clock_times) - 1,
                        min(self.clock_times),
                    )  # fmt: skip
                    self.next = min(self.clock_times)
                    return self._ready()
                return False
            if self.first and self.rt.restarted:
                return True
            for inp in self.rt.inputs:
                need = k if inp.producer_index < self.rt.index else k - 1
                waits.append((f"input {inp.conn.input}", self.markers[inp.conn.input], need))
        missing = []
        for name, seen, need in waits:
            if seen >= need:
                self.lagging.discard(name)
            elif name not in self.lagging:
                missing.append(name)
            elif seen > self._lag_seen.get(name, seen):
                # alive again and catching up: wait for it rather than run away from it
                self.lagging.discard(name)
                self.since = time.monotonic()
                self._warnings = 0
                missing.append(name)
        if not missing:
            return True
        waited = time.monotonic() - self.since
        if waited > self.timeout * (self._warnings + 1):
            self._warnings += 1
            self.rt.log.warning(
                "step %d: no word from %s in %.1f s; the clock holds until they answer or "
                "their process ends", k, ", ".join(missing), waited,
            )  # fmt: skip
        return False

    def _step(self, k: int) -> None:
        rt, agent = self.rt, self.rt.agent
        self.first = False
        rt.step = k
        if not self.owner:
            rt.time = self.clock_times.pop(k)
            for old in [s for s in self.clock_times if s < k]:
                del self.clock_times[old]
        index = rt.index
        batch: list[_Pending] = []
        rest: list[_Pending] = []
        for p in self.pending:
            (batch if p[0] <= (k if p[1] < index else k - 1) else rest).append(p)
        self.pending = rest
        if batch:
            batch.sort(key=lambda p: p[:4])
            newest = {p[4]: i for i, p in enumerate(batch) if p[5]}
            for i, (_, _, _, _, name, latest, payload, offset) in enumerate(batch):
                if not latest or newest[name] == i:
                    agent._deliver(name, unpack(payload, offset))
        if self.owner or (rt.schedule is not None and rt.schedule.due(rt.time)):
            agent.tick()
        rt.send_markers(k)
        if not self.owner:
            ack = [rt.name.encode(), ACK.pack(k)]
            if rt.stop_request is not None:
                reason, code = rt.stop_request
                ack += [reason.encode(), (code or "").encode()]
            self.acks.send_multipart(ack)
        self.next = k + 1
        self.since = time.monotonic()
        self._warnings = 0
