"""Endpoints: fixed per host in a multi-host graph, acks and control never off the machine,
and a port held by someone else is waited for, then reported, never a crash loop."""

from __future__ import annotations

import socket
import threading
import time
from pathlib import Path

import pytest
import zmq

from ima.errors import ImaError
from ima.graph import Graph
from ima.transport import ACKS, CONTROL, bind, endpoints, free_ports


def test_a_held_port_is_waited_for_then_bound() -> None:
    (port,) = free_ports("127.0.0.1", 1)
    holder = socket.socket()
    holder.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    holder.bind(("127.0.0.1", port))
    holder.listen()
    threading.Timer(0.3, holder.close).start()
    ctx = zmq.Context()
    sock = ctx.socket(zmq.PUB)
    t0 = time.monotonic()
    bind(sock, f"tcp://127.0.0.1:{port}", patience=3.0)
    assert time.monotonic() - t0 > 0.25  # it waited for the port, and bound before its patience
    ctx.destroy(linger=0)


def test_a_port_held_past_the_patience_is_a_clear_error() -> None:
    (port,) = free_ports("127.0.0.1", 1)
    holder = socket.socket()
    holder.bind(("127.0.0.1", port))
    holder.listen()
    ctx = zmq.Context()
    try:
        with pytest.raises(ImaError, match=f"tcp://127.0.0.1:{port} is held by another process"):
            bind(ctx.socket(zmq.PUB), f"tcp://127.0.0.1:{port}", patience=0.2)
    finally:
        holder.close()
        ctx.destroy(linger=0)


def test_hosts_get_fixed_ports_in_graph_order_and_acks_stay_local(tmp_path: Path) -> None:
    g = Graph.from_dict(
        {
            "hosts": {
                "robot": {"address": "127.0.0.1", "port": 7600},
                "desk": {"address": "::1", "port": 7700},
            },
            "agents": {
                "walker": {"kind": "agents.examples:Walker", "host": "robot", "rate": 20},
                "talker": {"kind": "agents.examples:Talker", "host": "desk", "rate": 2},
                "follower": {
                    "kind": "agents.examples:Follower",
                    "host": "desk",
                    "inputs": {"pose": "walker/pose"},
                },
            },
        }
    )
    ends = endpoints(g, tmp_path)
    assert ends["walker/clock"] == "tcp://127.0.0.1:7600"
    assert ends["walker/pose"] == "tcp://127.0.0.1:7601"
    assert ends["talker/words"] == "tcp://[::1]:7700"
    assert ends["follower/cmd"] == "tcp://[::1]:7701"
    assert ends["walker#services"] == "tcp://127.0.0.1:7602"
    assert ends[ACKS] == f"ipc://{tmp_path}/acks" and ends[CONTROL] == f"ipc://{tmp_path}/control"
    assert endpoints(g, tmp_path) == ends  # every host derives the same addresses
