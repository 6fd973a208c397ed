"""One agent in its own OS process: ``python -m ima.worker SPEC.json AGENT``.

The worker binds its outputs, connects its inputs, waits until every subscriber the graph
promises has subscribed (so nobody misses the first messages), tells the launcher it is ready and
starts when told. It then serves its inputs, its services, its ticks and, under a lockstep
simulated clock, the step protocol of :mod:`ima.lockstep`. It dies with its launcher.
"""

from __future__ import annotations

import contextlib
import ctypes
import gc
import json
import logging
import math
import os
import signal
import sys
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import zmq

from ima.agent import Agent
from ima.clock import TickSchedule
from ima.errors import ImaError
from ima.graph import Graph
from ima.lockstep import Lockstep
from ima.messages import Buffer, Message, decode, encode, pack
from ima.security import Curve, load_curve, server_of
from ima.stand_in import standing_in
from ima.transport import (
    ACKS,
    CONTROL,
    HEAD,
    HWM,
    INLINE,
    MARK,
    ZERO_COPY,
    InputSocket,
    bind,
    connect_options,
    marker,
    read,
    service_key,
    stop_frames,
    topic_prefix,
    unpack,
    wants_copy,
)

_PR_SET_PDEATHSIG = 1
_MORE = zmq.SNDMORE
_POLLIN = zmq.POLLIN
_EVENTS = zmq.EVENTS
_CLOCK_OFFSET = len(topic_prefix("clock"))
_RCVTIMEO = zmq.RCVTIMEO
_CONTROL_CHECK = 0.1  # s: how often a worker blocked on its one input looks at its control socket
_pack_head = HEAD.pack
# the socket's own send, without pyzmq's Python wrapper (routing ids and groups, unused here)
_send = zmq.backend.Socket.send


class _ProcessPort:
    __slots__ = ("_rt", "monotonic", "now", "send")

    def __init__(self, runtime: AgentProcess) -> None:
        self._rt = runtime
        self.send = runtime.send  # bound straight through: one call less per message
        self.now = time.time if not runtime.sim else runtime.now
        self.monotonic = time.monotonic if not runtime.sim else runtime.now

    def advance(self, t: float) -> None:
        if self._rt.is_owner:
            self._rt.time = t

    def request(self, address: str, msg: Message, timeout: float) -> Message:
        return self._rt.request(address, msg, timeout)

    def stop_graph(self, reason: str, code: str | None = None) -> None:
        self._rt.request_stop(reason, code)


class AgentProcess:
    """The sockets and the loop around one agent in its own process."""

    def __init__(
        self,
        graph: Graph,
        name: str,
        ends: dict[str, str],
        restarted: bool,
        curve: Curve | None = None,
        watched: Sequence[str] = (),
    ) -> None:
        self.graph = graph
        self.name = name
        self.spec = graph.agents[name]
        self.ends = ends
        self.restarted = restarted
        self.sim = graph.clock == "sim"
        self.is_owner = name == graph.clock_owner
        self.time = 0.0
        self.step = 0
        self.ordinal = 0
        self.stopping = False
        self.stop_request: tuple[str, str | None] | None = None  # this agent's stop_graph
        self.log = logging.getLogger(f"ima.worker.{name}")
        index = {n: i for i, n in enumerate(graph.order)}
        self.index = index[name]
        ctx = self.ctx = zmq.Context()
        ctx.setsockopt(zmq.LINGER, 0)
        self.curve = curve
        if curve is not None:
            curve.start(ctx)  # before the first bind: the ZAP handler must be there
        here = self.spec.host

        self.pubs: dict[str, tuple[zmq.Socket[bytes], bytes]] = {}
        self.expected: dict[str, int] = {}
        for output in self.spec.cls.outputs:
            sock = ctx.socket(zmq.XPUB)
            sock.setsockopt(zmq.XPUB_VERBOSE, 1)
            if curve is not None:
                curve.serve(sock)
            fed = graph.subscribers(f"{name}/{output}")
            # A queue input is promised every message up to its depth: the publisher's pipe
            # must hold as many, or PUB drops them at its high-water mark before they leave.
            depth = max([c.depth for _, c in fed if c.policy == "queue"], default=0)
            sock.setsockopt(zmq.SNDHWM, max(HWM, depth))
            bind(sock, ends[f"{name}/{output}"])
            self.pubs[output] = (sock, topic_prefix(output))
            # the start waits for this host's subscribers; another host's join when they come
            subs = len([a for a, _ in fed if graph.agents[a].host == here])
            if self.sim and self.is_owner and output == "clock":
                subs += sum(1 for a in graph.order if a != name and graph.agents[a].host == here)
            if f"{name}/{output}" in watched:
                subs += 1  # a tap of the launcher's that must not miss the first messages
            self.expected[output] = subs

        self.inputs: list[InputSocket] = []
        for slot, conn in enumerate(self.spec.inputs.values()):
            sock = ctx.socket(zmq.SUB)
            connect_options(sock)
            sock.setsockopt(zmq.RCVHWM, HWM if conn.policy == "latest" else max(conn.depth, 1))
            sock.setsockopt(zmq.SUBSCRIBE, b"")
            if curve is not None:
                curve.connect(sock, server_of(graph, conn.agent), ends[conn.address])
            else:
                sock.connect(ends[conn.address])
            inp = InputSocket(conn, sock, index[conn.agent], True, slot)
            self.inputs.append(inp)

        self.clock_sub: zmq.Socket[bytes] | None = None
        if self.sim and not self.is_owner:
            self.clock_sub = ctx.socket(zmq.SUB)
            connect_options(self.clock_sub)
            self.clock_sub.setsockopt(zmq.SUBSCRIBE, b"")
            clock_end = ends[f"{graph.clock_owner}/clock"]
            if curve is not None:
                curve.connect(self.clock_sub, server_of(graph, graph.clock_owner or ""), clock_end)
            else:
                self.clock_sub.connect(clock_end)

        self.service_sock: zmq.Socket[bytes] | None = None
        if self.spec.cls.services:
            self.service_sock = ctx.socket(zmq.ROUTER)
            if curve is not None:
                curve.serve(self.service_sock)
            bind(self.service_sock, ends[service_key(name)])
        self._requesters: dict[str, zmq.Socket[bytes]] = {}

        self.control = ctx.socket(zmq.DEALER)
        self.control.setsockopt(zmq.IDENTITY, name.encode())
        connect_options(self.control)
        self.control.connect(ends[CONTROL])

        self.lockstep: Lockstep | None = None
        if graph.lockstep:
            if self.is_owner:
                acks = ctx.socket(zmq.PULL)
                bind(acks, ends[ACKS])
            else:
                acks = ctx.socket(zmq.PUSH)
                connect_options(acks)
                acks.connect(ends[ACKS])
            self.lockstep = Lockstep(self, acks)

        self.schedule = TickSchedule(self.spec.rate) if self.spec.rate else None
        self.agent: Agent = self.spec.cls(name, self.spec.params, _ProcessPort(self))
        self.agent.restarted = restarted  # before setup: a restarted agent may resume
        self._gaps_told: dict[str, int] = {}

    # --- what the agent's port calls --------------------------------------------------------
    def now(self) -> float:
        return self.time if self.sim else time.time()

    def send(self, output: str, msg: Message) -> None:
        sock, prefix = self.pubs[output]
        self.ordinal += 1
        parts: list[Buffer] = [prefix]
        arrays = pack(msg, parts, INLINE)
        parts.append(_pack_head(self.step, self.ordinal, len(arrays)))
        if not arrays:
            _send(sock, b"".join(parts))
            return
        _send(sock, b"".join(parts), _MORE)
        last = len(arrays) - 1
        for i, frame in enumerate(arrays):
            _send(sock, frame, _MORE if i < last else 0, copy=len(frame) < ZERO_COPY)  # type: ignore[call-overload]

    def send_markers(self, step: int) -> None:
        for sock, prefix in self.pubs.values():
            sock.send(marker(prefix, step, self.time))

    def request_stop(self, reason: str, code: str | None = None) -> None:
        if self.stop_request is None:
            self.stop_request = (reason, code)
            if self.lockstep is None:  # under lockstep the clock owner stops at a step's end
                self.control.send_multipart(stop_frames(self.name, reason, code))

    def request(self, address: str, msg: Message, timeout: float) -> Message:
        agent, _, service = address.partition("/")
        end = self.ends.get(service_key(agent))
        if end is None:
            raise ImaError(f"agent '{agent}' offers no services", key=address)
        sock = self._requesters.get(agent)
        if sock is None:
            sock = self.ctx.socket(zmq.REQ)
            sock.setsockopt(zmq.REQ_RELAXED, 1)
            sock.setsockopt(zmq.REQ_CORRELATE, 1)
            connect_options(sock)
            if self.curve is not None:
                self.curve.connect(sock, server_of(self.graph, agent), end)
            else:
                sock.connect(end)
            self._requesters[agent] = sock
        sock.send_multipart([service.encode(), *encode(msg)])
        if not sock.poll(int(timeout * 1000)):
            raise ImaError(f"no answer from '{address}' within {timeout} s")
        status, *frames = sock.recv_multipart()
        if status != b"ok":
            raise ImaError(f"service '{address}' failed: {frames[0].decode()}")
        return decode(frames)

    # --- start-up ---------------------------------------------------------------------------
    def wait_subscribers(self, timeout: float) -> None:
        """Until every output has as many subscribers as the graph connects to it."""
        counts = dict.fromkeys(self.pubs, 0)
        deadline = time.monotonic() + timeout
        poller = zmq.Poller()
        for sock, _ in self.pubs.values():
            poller.register(sock, zmq.POLLIN)
        lookup = {sock: out for out, (sock, _) in self.pubs.items()}
        while any(counts[o] < self.expected[o] for o in counts):
            self.receive_control()  # a stop while the graph is still starting
            if self.stopping:
                return
            left = deadline - time.monotonic()
            if left <= 0:
                missing = [o for o in counts if counts[o] < self.expected[o]]
                if self.restarted:
                    return
                raise ImaError(f"agent '{self.name}': no subscribers on {missing} in {timeout} s")
            for sock, _ in poller.poll(int(min(left, 0.1) * 1000)):
                while True:
                    try:
                        frame = sock.recv(zmq.NOBLOCK)
                    except zmq.Again:
                        break
                    if frame[:1] == b"\x01":
                        counts[lookup[sock]] += 1

    def wait_start(self) -> bool:
        self.control.send(b"ready")
        while not self.stopping:
            if self.control.poll(100):
                return self.control.recv() == b"start"
            self.check_parent()
        return False

    def check_parent(self) -> None:
        """Stop when the launcher is gone; reconnect inputs whose CURVE handshake failed; tell
        the launcher the inputs' missed messages when they have grown."""
        if os.getppid() != PARENT:
            self.stopping = True
        self.tell_gaps()
        if self.curve is not None:
            self.curve.heal()

    def tell_gaps(self) -> None:
        """Send the launcher the inputs' missed messages if they grew since it was last told."""
        gaps = self.agent.gaps
        if gaps != self._gaps_told and any(gaps.values()):
            self._gaps_told = dict(gaps)
            with contextlib.suppress(zmq.ZMQError):
                self.control.send_multipart([b"gaps", json.dumps(gaps).encode()], zmq.NOBLOCK)

    # --- the loop ---------------------------------------------------------------------------
    def run(self) -> None:
        alone = self.lockstep is None and self.clock_sub is None and self.service_sock is None
        if alone and len(self.inputs) == 1:
            return self._run_one(self.inputs[0])
        handlers: dict[Any, Any] = {}
        lock = self.lockstep
        for inp in self.inputs:
            if lock is not None:
                handlers[inp.sock] = _bind(lock.receive, inp)
            elif inp.conn.policy == "latest":
                handlers[inp.sock] = _bind(self.receive_latest, inp)
            else:
                handlers[inp.sock] = _bind(self.receive_queue, inp)
        if self.clock_sub is not None:
            handlers[self.clock_sub] = (
                lock.receive_clock if lock is not None else self.receive_clock
            )
        if self.service_sock is not None:
            handlers[self.service_sock] = self.serve
        handlers[self.control] = self.receive_control
        if lock is not None and self.is_owner:
            handlers[lock.acks] = lock.receive_acks
        items = [(sock, zmq.POLLIN) for sock in handlers]

        next_check = time.monotonic() + _CONTROL_CHECK
        poll = zmq.zmq_poll
        while not self.stopping:
            timeout = lock.advance() if lock is not None else self._tick(0.5)
            for sock, _ in poll(items, math.ceil(timeout * 1000)):
                handlers[sock]()
            if time.monotonic() > next_check:
                next_check = time.monotonic() + _CONTROL_CHECK
                self.check_parent()

    def _tick(self, longest: float) -> float:
        """Tick if due (wall clock, or the clock owner pacing a simulated run); the seconds until
        the next tick, at most ``longest``."""
        schedule = self.schedule
        if schedule is None or (self.sim and not self.is_owner):
            return longest
        if schedule.due(time.time()):
            self.agent.tick()
            if self.sim:  # the owner of an unlocked simulated clock marks its steps
                self.step += 1
                self.send_markers(self.step)
        return max(0.0, min(schedule.next - time.time(), longest))  # type: ignore[operator]

    def _run_one(self, inp: InputSocket) -> None:
        """The loop of an agent with a single input and nothing else to serve: block in the
        input's own receive (no poll of several sockets per message), looking at the control
        socket every :data:`_CONTROL_CHECK` seconds."""
        sock, offset, name = inp.sock, inp.offset, inp.conn.input
        latest = inp.conn.policy == "latest"
        deliver = self.agent._deliver
        monotonic = time.monotonic
        ticking = self.schedule is not None and (not self.sim or self.is_owner)
        waiting = waiting_max = math.ceil(_CONTROL_CHECK * 1000)
        sock.setsockopt(_RCVTIMEO, waiting)
        next_check = monotonic() + _CONTROL_CHECK
        wall = time.time
        schedule = self.schedule
        due = -math.inf  # the next tick, in the clock _tick reads
        while not self.stopping:
            if ticking:
                left = due - wall()
                if left <= 0.0:
                    left = self._tick(_CONTROL_CHECK)
                    due = schedule.next if schedule is not None and schedule.next else due
                ms = waiting_max if left >= _CONTROL_CHECK else math.ceil(max(left, 0.0) * 1000)
                if ms != waiting:
                    sock.setsockopt(_RCVTIMEO, ms)
                    waiting = ms
            try:
                _, ordinal, payload = read(sock, offset, inp.copy, 0)
            except zmq.Again:
                ordinal = None
            if latest and ordinal is not None:
                newer = self._drain(inp)
                if newer is not None:
                    payload, ordinal = newer, 0
            if ordinal is not None and ordinal != MARK:
                inp.copy = wants_copy(payload)
                deliver(name, unpack(payload, offset))
            if monotonic() > next_check:
                next_check = monotonic() + _CONTROL_CHECK
                self.receive_control()
                self.check_parent()

    def _drain(self, inp: InputSocket) -> Any:
        """Read what is waiting on a ``latest`` input; the newest message's payload, if any."""
        sock, last = inp.sock, None
        while int(sock.get(_EVENTS)) & _POLLIN:
            _, ordinal, payload = read(sock, inp.offset, inp.copy)
            if ordinal != MARK:
                last = payload
        return last

    def receive_latest(self, inp: InputSocket) -> None:
        """Drain the socket and decode only the newest message: what a reflex wants."""
        last = self._drain(inp)
        if last is not None:
            inp.copy = wants_copy(last)
            self.agent._deliver(inp.conn.input, unpack(last, inp.offset))

    def receive_queue(self, inp: InputSocket) -> None:
        """One message per wake-up, so that every ready socket gets its turn."""
        try:
            _, ordinal, payload = read(inp.sock, inp.offset, inp.copy)
        except zmq.Again:
            return
        if ordinal != MARK:
            inp.copy = wants_copy(payload)
            self.agent._deliver(inp.conn.input, unpack(payload, inp.offset))

    def receive_clock(self) -> None:
        assert self.clock_sub is not None
        while int(self.clock_sub.get(_EVENTS)) & _POLLIN:
            step, ordinal, value = read(self.clock_sub, _CLOCK_OFFSET, True)
            if ordinal == MARK:
                self.step, self.time = step, value
        if self.schedule is not None and self.schedule.due(self.time):
            self.agent.tick()

    def serve(self) -> None:
        assert self.service_sock is not None
        parts = self.service_sock.recv_multipart()
        cut = parts.index(b"") + 1  # routing envelope (with REQ_CORRELATE's request id), then body
        envelope, (service, *frames) = parts[:cut], parts[cut:]
        method_name = self.agent.services.get(service.decode())
        if method_name is None:
            reply: list[Buffer] = [b"err", f"no service '{service.decode()}'".encode()]
        else:
            answer = getattr(self.agent, method_name)(decode(frames))
            answer.header.stamp = self.now()
            answer.header.source = self.name
            reply = [b"ok", *encode(answer)]
        self.service_sock.send_multipart([*envelope, *reply])

    def receive_control(self) -> None:
        while True:
            try:
                frames = self.control.recv_multipart(zmq.NOBLOCK)
            except zmq.Again:
                return
            if frames[0] == b"stop":
                self.stopping = True
            elif frames[0] == b"down" and self.lockstep is not None:
                self.lockstep.agent_down(frames[1].decode())

    def close(self) -> None:
        if self.curve is not None:
            self.curve.stop()
        self.ctx.destroy(linger=0)


def _bind(fn: Any, arg: Any) -> Any:
    def call() -> None:
        fn(arg)

    return call


PARENT = os.getppid()


def _die_with_parent() -> None:
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        pass  # not Linux: the loop's parent check still ends the worker
    if os.getppid() != PARENT:
        os._exit(1)


def _graph_of(spec: dict[str, Any], name: str) -> Graph:
    """The launcher's graph, with only ``name``'s kind imported (:mod:`ima.stand_in`)."""
    data = spec["graph"]
    kinds = spec.get("kinds")
    if not kinds:
        return Graph.from_dict(data)
    with standing_in(data, kinds, data["agents"][name]["kind"]):
        return Graph.from_dict(data)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    spec_path, name = argv[0], argv[1]
    restarted = len(argv) > 2 and argv[2] == "--restarted"
    _die_with_parent()
    stop = {"flag": False}
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the launcher decides when to stop
    logging.basicConfig(
        level=os.environ.get("IMA_LOG_LEVEL", "INFO"),
        stream=sys.stderr,
        format="%(levelname)s %(name)s: %(message)s",
    )
    spec = json.loads(Path(spec_path).read_text())
    runtime: AgentProcess | None = None
    try:
        graph = _graph_of(spec, name)
        curve = load_curve(graph, spec.get("as_host"), spec.get("keys"))
        watched = spec.get("watched", [])
        runtime = AgentProcess(graph, name, spec["endpoints"], restarted, curve, watched)

        def on_term(signum: int, frame: Any) -> None:
            stop["flag"] = True
            if runtime is not None:
                runtime.stopping = True

        signal.signal(signal.SIGTERM, on_term)
        runtime.agent.setup()
        gc.freeze()  # what the imports and setup made lives on: spare it every full collection
        # the graph's start timeout (the launcher's, for the graph's size), less for a restart
        start = float(spec.get("start_timeout") or 20.0 + 0.5 * len(graph.order))
        runtime.wait_subscribers(3.0 if restarted else start)
        if runtime.wait_start():
            profile_dir = os.environ.get("IMA_PROFILE")
            if profile_dir:  # a cProfile of the loop per agent, for finding where time goes
                import cProfile

                cProfile.runctx("runtime.run()", globals(), {"runtime": runtime},
                                str(Path(profile_dir) / f"{name}.prof"))  # fmt: skip
            else:
                runtime.run()
        runtime.agent.teardown()
        runtime.agent._report_gaps()
        runtime.tell_gaps()  # the final count, before "done"
        with contextlib.suppress(zmq.ZMQError):  # the launcher need not wait for the exit
            runtime.control.send(b"done", zmq.NOBLOCK)
            runtime.control.close(linger=500)
        return 0
    except BaseException as exc:  # report every failure to the launcher, then die non-zero
        text = traceback.format_exc()
        sys.stderr.write(text)
        sys.stderr.flush()
        if runtime is not None:
            try:
                runtime.control.send_multipart([b"crash", text.encode()], zmq.NOBLOCK)
                runtime.control.close(linger=1000)
            except zmq.ZMQError:
                pass
        return 130 if isinstance(exc, KeyboardInterrupt) else 1
    finally:
        if runtime is not None:
            runtime.close()


if __name__ == "__main__":
    sys.exit(main())
