"""A network run in Foxglove: the sequencer's view of the network (goal, legs and their
outcomes, where the robot is believed to be) on ``/ima/network``, read by a plain WebSocket
client, sent when it changes and not on every heartbeat."""

from __future__ import annotations

import asyncio
import json
import struct
import threading
import time
from typing import Any

import websockets

from ima.messages import StateEvent
from tests.agents.test_foxglove_clients import Served

SUBPROTOCOLS = ["foxglove.websocket.v1", "foxglove.sdk.v1"]


def _heartbeat(leg: str, outcome: str) -> StateEvent:
    view = {
        "goal": "kitchen",
        "leg": leg,
        "legs": [
            {"route": "lab_to_library", "from": "lab", "to": "library", "outcome": outcome},
            {"route": "library_to_kitchen", "from": "library", "to": "kitchen",
             "outcome": "driving" if outcome == "done" else "planned"},
        ],
        "located": {"route": leg, "state": "e1", "fraction": 0.1, "p": {leg: 0.9}},
        "replans": 0,
        "handovers": 0 if outcome != "done" else 1,
        "laps": 0,
    }  # fmt: skip
    return StateEvent(state=f"{leg}__e1", evidence={"belief": {"p": {}, "network": view}})


async def _watch(port: int, got: list[dict[str, Any]], ready: threading.Event) -> None:
    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=SUBPROTOCOLS) as ws:
        channels: dict[str, Any] = {}
        while "/ima/network" not in channels:
            msg = json.loads(await asyncio.wait_for(ws.recv(), 10))
            if msg["op"] == "advertise":
                channels.update({c["topic"]: c for c in msg["channels"]})
        assert channels["/ima/network"]["schemaName"] == "ima.NetworkView"
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": 7, "channelId": channels["/ima/network"]["id"]}]}))  # fmt: skip
        ready.set()
        t_end = time.monotonic() + 8.0
        while time.monotonic() < t_end and len(got) < 2:
            try:
                msg = await asyncio.wait_for(ws.recv(), 1.0)
            except TimeoutError:
                continue
            if isinstance(msg, bytes) and msg[0] == 0x01:
                sub, _ = struct.unpack_from("<IQ", msg, 1)
                assert sub == 7
                got.append(json.loads(msg[13:]))


def test_the_network_view_reaches_a_client_when_it_changes():
    got: list[dict[str, Any]] = []
    ready = threading.Event()
    with Served() as served:
        client = threading.Thread(target=lambda: asyncio.run(_watch(served.port, got, ready)))
        client.start()
        assert ready.wait(15)
        time.sleep(0.3)  # the subscription reaches the server
        agent = served.agent
        for _ in range(5):  # the same view on five heartbeats: sent once
            agent.on_state(_heartbeat("lab_to_library", "driving"))
        agent.on_state(_heartbeat("library_to_kitchen", "done"))  # the handover: sent
        client.join(10)
    assert [m["leg"] for m in got] == ["lab_to_library", "library_to_kitchen"]
    assert got[1]["legs"][0]["outcome"] == "done" and got[1]["handovers"] == 1
    assert got[0]["located"]["p"] == {"lab_to_library": 0.9}
