"""The fault agent: a stream passed on, then silent or NaN for its window of graph time."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.resource.fault import FaultAgent, LaserScanFault, insert_fault, spoiled
from ima.config import ParamError, validate
from ima.graph import Graph
from ima.messages import Compass, Header, Image, LaserScan
from ima.testing import TestPort


def run(mode: str) -> list[LaserScan]:
    port = TestPort()
    agent = LaserScanFault("f", validate(FaultAgent.Params, {"mode": mode, "start": 1.0,
                                                             "stop": 2.0}), port)  # fmt: skip
    agent.setup()
    for t in (0.5, 1.0, 1.5, 2.0, 2.5):
        port.t = t
        port.deliver("in", LaserScan(Header(t, int(t * 10), "sim"), ranges=np.ones(3)))
    return port.on("out")


def test_silent_drops_the_window_and_nan_spoils_it() -> None:
    assert [m.header.stamp for m in run("silent")] == [0.5, 2.0, 2.5]
    nan = run("nan")
    assert [m.header.stamp for m in nan] == [0.5, 1.0, 1.5, 2.0, 2.5]
    assert [bool(np.isnan(m.ranges).all()) for m in nan] == [False, True, True, False, False]


def test_spoiled_messages_keep_their_shape() -> None:
    assert math.isnan(spoiled(Compass(heading_deg=3.0)).heading_deg)  # type: ignore[attr-defined]
    frame = spoiled(Image(data=np.zeros((4, 4, 3), np.uint8)))
    assert frame.data.size == 0  # type: ignore[attr-defined]


def test_insert_fault_rewires_every_consumer_and_types_check() -> None:
    agents = {
        "sim": {"kind": "simulator", "params": {"camera": False}, "inputs": {"cmd": "drive/cmd"}},
        "drive": {"kind": "drive", "inputs": {"laser": "sim/laser", "sonar": "sim/sonar"}},
    }
    name = insert_fault(agents, "sim/laser", "nan", 1.0)
    assert agents["drive"]["inputs"]["laser"] == f"{name}/out"
    g = Graph.from_dict({"clock": "sim", "clock_owner": "sim", "agents": agents})
    assert g.order.index(name) < g.order.index("drive")
    with pytest.raises(ParamError):
        insert_fault(agents, "sim/pose", "nan", 1.0)  # nobody listens to it
