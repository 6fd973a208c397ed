"""ZeroMQ wiring shared by the launcher and the workers: endpoints, frames, socket options.

One PUB (an XPUB, so a publisher can count its subscribers before the graph starts) per output.
A message crosses as ``[topic + meta + head, *arrays]``: the first frame starts with the output
name and a NUL (so ZeroMQ prefix subscriptions work), then the message's meta frame from
:func:`ima.messages.pack` with every array under :data:`INLINE` bytes folded in, and ends with the
publisher's step, a per-agent publication ordinal (what the lockstep runtime sorts on) and how
many array frames follow. On this machine each extra frame costs more than copying a few tens of
kilobytes, so a laser scan or a small camera frame travels as a single frame. A step marker
("everything I publish for step k has been sent") is a single frame of topic, time and a head
whose ordinal is :data:`MARK`.
"""

from __future__ import annotations

import socket
import struct
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import zmq

from ima.errors import ImaError
from ima.graph import Connection, Graph
from ima.messages import Message, decode_at

HEAD = struct.Struct("<qQB")  # step, publication ordinal, array frames that follow
MARK = 2**64 - 1  # the ordinal of a step marker
TIME = struct.Struct("<d")  # graph time at the end of the marked step
ACK = struct.Struct("<q")  # step acknowledged to the clock owner
ZERO_COPY = 65536  # frames at least this big cross without a copy, both ways (pyzmq's threshold)
INLINE = 65536  # arrays smaller than this travel inside the first frame
# frames at least this big are received without a copy; measured here, a 57.6 KB camera frame
# folded into the first frame goes faster copied (libzmq reuses its receive buffer) than kept
RECEIVE_IN_PLACE = ZERO_COPY
HWM = 1000  # deep enough that draining returns the newest message, not the oldest survivors
CONTROL = "_control"
ACKS = "_acks"
_NOBLOCK = zmq.NOBLOCK
_HEAD_SIZE = HEAD.size
_unpack_head = HEAD.unpack_from

Payload = tuple[bytes, Sequence[Any]]  # the first frame and the array frames after it
_NO_FRAMES: tuple[Any, ...] = ()


def marker(prefix: bytes, step: int, time: float) -> bytes:
    return prefix + TIME.pack(time) + HEAD.pack(step, MARK, 0)


def read(
    sock: zmq.Socket[bytes], offset: int, copy: bool, flags: int = _NOBLOCK
) -> tuple[int, int, Any]:
    """One message from a socket: (step, ordinal, payload to :func:`unpack`) or, for a step
    marker, (step, MARK, time). ``flags=0`` blocks (up to the socket's receive timeout).
    Without ``copy`` every frame is read in place: the message's arrays are views on the
    ZeroMQ frames (which they keep alive)."""
    head = sock.recv(flags) if copy else sock.recv(flags, copy=False).buffer
    step, ordinal, n = _unpack_head(head, len(head) - _HEAD_SIZE)
    if ordinal == MARK:
        return step, ordinal, TIME.unpack_from(head, offset)[0]
    if not n:
        return step, ordinal, (head, _NO_FRAMES)
    return step, ordinal, (head, [sock.recv(_NOBLOCK, copy=copy) for _ in range(n)])


def unpack(payload: Payload, offset: int) -> Message:
    """The message in a payload from :func:`read` (``offset``: the topic prefix's length)."""
    head, frames = payload
    return decode_at(head, offset, len(head) - _HEAD_SIZE, frames)


def wants_copy(payload: Payload) -> bool:
    """Whether to copy frames on receipt: while they are small (a copy is cheaper than a
    zmq.Frame), not once big (a camera frame folded into the first frame, or an array frame of
    its own); judged from the last message, as a stream's sizes rarely change."""
    head, frames = payload
    return len(frames[-1] if frames else head) < RECEIVE_IN_PLACE


def stop_frames(agent: str, reason: str, code: str | None) -> list[bytes]:
    """The control message asking the launcher to stop the graph on ``agent``'s behalf."""
    return [b"stop_graph", reason.encode(), (code or "").encode(), agent.encode()]


def topic_prefix(output: str) -> bytes:
    return output.encode() + b"\x00"


def service_key(agent: str) -> str:
    return f"{agent}#services"


def endpoints(graph: Graph, run_dir: Path) -> dict[str, str]:
    """Every bind address of the graph: outputs, services, the ack channel, the control channel.

    A graph on several hosts binds each host's outputs and services on its address, on ports
    counted up from its ``port`` in graph order, so every host derives the same addresses from
    the same file. The ack and control channels never leave the machine: ipc in ``run_dir``."""
    owners = [(a, f"{a}/{o}") for a in graph.order for o in graph.agents[a].cls.outputs]
    owners += [(a, service_key(a)) for a in graph.order if graph.agents[a].cls.services]
    out: dict[str, str] = {}
    if graph.hosts:
        taken = dict.fromkeys(graph.hosts, 0)
        for agent, name in owners:
            host = graph.hosts[graph.agents[agent].host or ""]
            out[name] = f"tcp://{_address(host.address)}:{host.port + taken[host.name]}"
            taken[host.name] += 1
    elif graph.transport == "tcp":
        ports = free_ports(graph.host, len(owners))
        for (_, name), port in zip(owners, ports, strict=True):
            out[name] = f"tcp://{_address(graph.host)}:{port}"
    else:
        for i, (_, name) in enumerate(owners):
            out[name] = f"ipc://{run_dir}/{i}"
    out[ACKS] = f"ipc://{run_dir}/acks"
    out[CONTROL] = f"ipc://{run_dir}/control"
    return out


def _address(host: str) -> str:
    return f"[{host}]" if ":" in host else host


BIND_PATIENCE = 5.0  # s a restarted agent waits for its address to come free


def bind(sock: zmq.Socket[bytes], endpoint: str, patience: float = BIND_PATIENCE) -> None:
    """Bind ``endpoint``, waiting up to ``patience`` seconds while it is still in use (the
    agent's previous process dying, or another process holding the port), then a clear error
    instead of a crash loop."""
    deadline = time.monotonic() + patience
    while True:
        try:
            sock.bind(endpoint)
            return
        except zmq.ZMQError as exc:
            if exc.errno != zmq.EADDRINUSE:
                raise
            if time.monotonic() >= deadline:
                raise ImaError(
                    f"endpoint {endpoint} is held by another process",
                    hint="something else took this agent's port while it was down; stop it "
                    "(see 'ss -ltnp') or give the graph other ports",
                ) from None
            time.sleep(0.05)


def free_ports(host: str, n: int) -> list[int]:
    """``n`` distinct ports the OS considers free now (held open together, then released)."""
    held = []
    try:
        for _ in range(n):
            s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            s.bind((host, 0))
            held.append(s)
        return [s.getsockname()[1] for s in held]
    finally:
        for s in held:
            s.close()


def connect_options(sock: zmq.Socket[bytes]) -> None:
    """Quick reconnects, so a restarted publisher is found again within tens of milliseconds."""
    sock.setsockopt(zmq.RECONNECT_IVL, 20)
    sock.setsockopt(zmq.RECONNECT_IVL_MAX, 200)
    sock.setsockopt(zmq.LINGER, 0)


class InputSocket:
    """One connected input of a worker: its socket, its producer's place in the graph order and
    whether array frames are copied on receipt."""

    __slots__ = ("conn", "copy", "offset", "producer_index", "slot", "sock")

    def __init__(
        self, conn: Connection, sock: zmq.Socket[bytes], producer_index: int, copy: bool, slot: int
    ) -> None:
        self.conn = conn
        self.slot = slot  # the input's place in the agent's declaration, a lockstep tie-break
        # copy array frames on receipt while they are small (see transport.wants_copy)
        self.sock = sock
        self.producer_index = producer_index
        self.offset = len(conn.output) + 1
        self.copy = copy
