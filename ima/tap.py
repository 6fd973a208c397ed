"""Listening to a graph that runs as processes, from outside it: its outputs, as messages.

A :class:`Tap` holds one ZeroMQ SUB socket per output it is asked for, connected to the
output's endpoint, and a thread that decodes what arrives and hands each message to the
callbacks, in arrival order per output. It is what a harness uses to watch a run (the true pose,
the sequencer's state changes) and what a person uses to look at a running robot; it takes
nothing away from the graph's own subscribers. Step markers of a lockstep run are skipped.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping

import zmq

from ima.errors import ImaError
from ima.graph import Graph
from ima.messages import Message
from ima.security import Curve, server_of
from ima.transport import MARK, connect_options, read, topic_prefix, unpack

Callback = Callable[[Message], None]
Configure = Callable[[zmq.Socket[bytes]], None]


class Tap:
    """Subscribe to outputs by address (``agent/output``) of a graph's endpoint table."""

    def __init__(
        self,
        endpoints: Mapping[str, str],
        configure: Configure | None = None,
        curve: Curve | None = None,
        graph: Graph | None = None,
    ) -> None:
        """``curve`` (with the ``graph``, to know whose key each output is served with) makes
        every subscription a CURVE client, for a graph with ``security:``."""
        if curve is not None and graph is None:
            raise ImaError("a CURVE tap needs the graph, to know whose key serves each output")
        self.endpoints = dict(endpoints)
        self._configure = configure
        self._curve = curve
        self._graph = graph
        self._ctx = zmq.Context()
        self._socks: dict[zmq.Socket[bytes], tuple[int, list[Callback]]] = {}
        self._by_address: dict[str, zmq.Socket[bytes]] = {}
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self.received = 0
        self.errors: list[str] = []

    def subscribe(self, address: str, callback: Callback) -> None:
        """Call ``callback(msg)`` for every message published on ``address`` from now on."""
        if self._thread is not None:
            raise ImaError("subscribe before the tap starts", key=address)
        sock = self._by_address.get(address)
        if sock is None:
            end = self.endpoints.get(address)
            if end is None:
                known = ", ".join(sorted(a for a in self.endpoints if "/" in a)) or "none"
                raise ImaError(f"no output '{address}' in the graph", hint=f"outputs: {known}")
            _, _, output = address.partition("/")
            sock = self._ctx.socket(zmq.SUB)
            connect_options(sock)
            if self._configure is not None:
                self._configure(sock)
            sock.setsockopt(zmq.SUBSCRIBE, topic_prefix(output))
            if self._curve is not None and self._graph is not None:
                agent = address.partition("/")[0]
                self._curve.connect(sock, server_of(self._graph, agent), end)
            else:
                sock.connect(end)
            self._by_address[address] = sock
            self._socks[sock] = (len(topic_prefix(output)), [])
        self._socks[sock][1].append(callback)

    def start(self) -> Tap:
        """Begin delivering, in a background thread."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._loop, name="ima-tap", daemon=True)
            self._thread.start()
        return self

    def close(self) -> None:
        """Stop delivering and close the sockets; what was being delivered is finished."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
        if self._curve is not None:
            self._curve.stop()
        self._ctx.destroy(linger=0)

    def __enter__(self) -> Tap:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _loop(self) -> None:
        poller = zmq.Poller()
        for sock in self._socks:
            poller.register(sock, zmq.POLLIN)
        while not self._stop.is_set():
            try:
                ready = dict(poller.poll(50))
            except zmq.ZMQError:
                return
            for sock in ready:
                offset, callbacks = self._socks[sock]
                while True:
                    try:
                        _, ordinal, payload = read(sock, offset, True)
                    except zmq.Again:
                        break
                    except zmq.ZMQError:
                        return
                    if ordinal == MARK:
                        continue
                    try:
                        msg = unpack(payload, offset)
                    except ImaError as exc:
                        self.errors.append(str(exc))
                        continue
                    self.received += 1
                    for cb in callbacks:
                        cb(msg)
