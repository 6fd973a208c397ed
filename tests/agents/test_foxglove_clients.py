"""Who may connect to the Foxglove server, and how: clients the project did not write.

A plain ``websockets`` client that offers only the protocol's older name
(``foxglove.websocket.v1``, as Lichtblick and older Foxglove apps do) or only the new one; a
browser's Origin header from a foreign site, a page of this machine, a listed site; headless
Chromium running a page served on 127.0.0.1 that connects as the apps do, and the same page
under a foreign host name (mapped to 127.0.0.1 inside the browser), which is refused. Teleop is
off unless asked for: with it off a client's publishing is refused and nothing reaches the
drive."""

from __future__ import annotations

import asyncio
import http.server
import json
import socket
import struct
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import websockets
from chromium import Browser, needs_chromium
from hypothesis import given
from hypothesis import strategies as st

from agents.environment.foxglove_door import OLD_PROTOCOL, SDK_PROTOCOL, origin_allowed
from ima.errors import ImaError
from ima.graph import Graph
from ima.inline import InlineRunner
from ima.messages import Message, Twist


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def server_graph(port: int, **params: Any) -> Graph:
    """The server alone on the wall clock, with a listener of its teleop output."""
    return Graph.from_dict(
        {
            "graph": "foxglove-clients",
            "agents": {
                "foxglove": {
                    "kind": "foxglove",
                    "rate": 20,
                    "params": {"port": port, **params},
                },
            },
        }
    )


class Served:
    """The server running inline in a thread; ``teleop`` collects what it publishes."""

    def __init__(self, **params: Any) -> None:
        self.port = free_port()
        self.runner = InlineRunner(server_graph(self.port, **params))
        self.teleop: list[Twist] = []
        self.done = threading.Event()

        def note(msg: Message) -> None:
            assert isinstance(msg, Twist)
            self.teleop.append(msg)

        self.runner.subscribe("foxglove/teleop", note)
        self.ready = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        def until() -> bool:
            self.ready.set()
            return self.done.is_set()

        self.runner.run(until=until, max_time=120.0)

    def __enter__(self) -> Served:
        self.thread.start()
        assert self.ready.wait(30)
        return self

    def __exit__(self, *exc: object) -> None:
        self.done.set()
        self.thread.join(10)
        self.runner.close()

    @property
    def agent(self) -> Any:
        return self.runner.agents["foxglove"]


async def _hello(
    port: int, protocols: list[str], origin: str | None = None
) -> tuple[str | None, dict[str, Any], list[str]]:
    """Connect, and return the chosen subprotocol, the serverInfo and the advertised topics."""
    kwargs: dict[str, Any] = {"subprotocols": protocols}
    if origin is not None:
        kwargs["origin"] = origin
    async with websockets.connect(f"ws://127.0.0.1:{port}", **kwargs) as ws:
        info: dict[str, Any] = {}
        topics: list[str] = []
        while not (info and topics):
            msg = json.loads(await asyncio.wait_for(ws.recv(), 10))
            if msg["op"] == "serverInfo":
                info = msg
            elif msg["op"] == "advertise":
                topics += [c["topic"] for c in msg["channels"]]
        return ws.subprotocol, info, sorted(topics)


def hello(port: int, protocols: list[str], origin: str | None = None) -> Any:
    return asyncio.run(_hello(port, protocols, origin))


def refused_status(port: int, protocols: list[str], origin: str | None = None) -> int:
    with pytest.raises(websockets.InvalidStatus) as err:
        hello(port, protocols, origin)
    return int(err.value.response.status_code)


def test_either_name_of_the_protocol_connects_and_is_answered_in_it():
    with Served() as served:
        for offered in ([OLD_PROTOCOL], [SDK_PROTOCOL], [OLD_PROTOCOL, SDK_PROTOCOL]):
            chosen, info, topics = hello(served.port, offered)
            assert chosen == offered[-1] if len(offered) == 1 else chosen == SDK_PROTOCOL
            assert info["name"] == "ima"
            assert {"/laser", "/tf", "/ima/state", "/cmd"} <= set(topics)
        assert refused_status(served.port, ["ros.bridge.v2"]) == 400
        assert served.agent.door.connected == {SDK_PROTOCOL: 2, OLD_PROTOCOL: 1}


def test_browser_origins_the_app_this_machine_and_listed_ones_only():
    with Served(origins=["https://viz.example.org"]) as served:
        for origin in (
            "https://app.foxglove.dev",
            "http://localhost:8080",
            "http://127.0.0.1:3000",
            "https://viz.example.org",
        ):
            assert hello(served.port, [OLD_PROTOCOL], origin)[0] == OLD_PROTOCOL
        for origin in ("http://evil.example", "null", "https://app.foxglove.dev.evil.example"):
            assert refused_status(served.port, [SDK_PROTOCOL], origin) == 403
        assert served.agent.counts.refused["origin"] == 3


@given(
    host=st.from_regex(r"[a-z][a-z0-9-]{0,20}(\.[a-z]{2,6}){1,2}", fullmatch=True),
    scheme=st.sampled_from(["http", "https", "ws", "chrome-extension"]),
    port=st.one_of(st.none(), st.integers(1, 65535)),
)
def test_no_foreign_site_is_allowed(host: str, scheme: str, port: int | None):
    origin = f"{scheme}://{host}" + (f":{port}" if port else "")
    expected = origin.lower() in {"https://app.foxglove.dev", "https://studio.foxglove.dev"} or (
        scheme in ("http", "https") and host.endswith(".localhost")
    )
    assert origin_allowed(origin) is expected
    assert origin_allowed(origin, [origin]) is True


def test_with_teleop_off_a_client_cannot_publish():
    with Served() as served:

        async def publish() -> list[str]:
            async with websockets.connect(
                f"ws://127.0.0.1:{served.port}", subprotocols=[OLD_PROTOCOL]
            ) as ws:
                info = json.loads(await ws.recv())
                await ws.send(json.dumps({"op": "advertise", "channels": [
                    {"id": 7, "topic": "/teleop", "encoding": "json",
                     "schemaName": "geometry_msgs/msg/Twist"}]}))  # fmt: skip
                twist = json.dumps({"linear": {"x": 0.5}, "angular": {"z": 0.2}}).encode()
                for _ in range(10):
                    await ws.send(b"\x01" + struct.pack("<I", 7) + twist)
                    await asyncio.sleep(0.05)
                return list(info["capabilities"])

        capabilities = asyncio.run(publish())
    assert "clientPublish" not in capabilities
    assert served.teleop == []


def test_with_teleop_on_the_teleop_topic_comes_out():
    with Served(teleop=True) as served:

        async def publish() -> list[str]:
            async with websockets.connect(
                f"ws://127.0.0.1:{served.port}", subprotocols=[OLD_PROTOCOL]
            ) as ws:
                info = json.loads(await ws.recv())
                await ws.send(json.dumps({"op": "advertise", "channels": [
                    {"id": 7, "topic": "/teleop", "encoding": "json",
                     "schemaName": "geometry_msgs/msg/Twist"}]}))  # fmt: skip
                twist = json.dumps({"linear": {"x": 0.5}, "angular": {"z": 0.2}}).encode()
                for _ in range(10):
                    await ws.send(b"\x01" + struct.pack("<I", 7) + twist)
                    await asyncio.sleep(0.05)
                await asyncio.sleep(0.3)
                return list(info["capabilities"])

        capabilities = asyncio.run(publish())
    assert "clientPublish" in capabilities
    assert len(served.teleop) == 10
    assert served.teleop[0].v == 0.5 and served.teleop[0].omega == 0.2


def test_a_host_beyond_loopback_is_refused_unless_the_graph_says_remote():
    graph = server_graph(free_port(), host="0.0.0.0")
    with pytest.raises(ImaError, match=r"beyond this machine"), InlineRunner(graph):
        pass


# --- a real browser ------------------------------------------------------------------------------

PAGE = """<!DOCTYPE html><html><body><pre id="out">waiting</pre><script>
const out = document.getElementById("out");
const ws = new WebSocket("ws://127.0.0.1:%(port)d", %(protocols)s);
window.result = new Promise((resolve) => {
  ws.onmessage = (e) => {
    if (typeof e.data !== "string") return;
    const m = JSON.parse(e.data);
    if (m.op === "advertise") {
      const topics = m.channels.map((c) => c.topic).sort();
      out.textContent = "protocol " + ws.protocol + " topics " + topics.join(",");
      resolve({protocol: ws.protocol, topics: topics});
    }
  };
  ws.onclose = (e) => { out.textContent = "closed " + e.code; resolve({closed: e.code}); };
});
</script></body></html>"""


@pytest.fixture()
def page_server(tmp_path: Path) -> Iterator[tuple[int, Path]]:
    handler = lambda *a: http.server.SimpleHTTPRequestHandler(  # noqa: E731
        *a, directory=str(tmp_path)
    )
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield int(httpd.server_address[1]), tmp_path
    httpd.shutdown()


@needs_chromium()
@pytest.mark.slow
def test_headless_chromium_connects_as_the_apps_do_and_a_foreign_page_is_refused(page_server):
    http_port, root = page_server
    with Served() as served:
        for name, protocols in (("old", [OLD_PROTOCOL]), ("new", [SDK_PROTOCOL])):
            text = PAGE % {"port": served.port, "protocols": json.dumps(protocols)}
            (root / f"{name}.html").write_text(text)
        with Browser("--host-resolver-rules=MAP evil.example 127.0.0.1") as browser:
            seen = {}
            for name in ("old", "new"):
                browser.open(f"http://127.0.0.1:{http_port}/{name}.html")
                seen[name] = browser.evaluate("window.result")
            browser.open(f"http://evil.example:{http_port}/old.html")
            foreign = browser.evaluate("window.result")
            dom = browser.evaluate("document.getElementById('out').textContent")
    assert seen["old"]["protocol"] == OLD_PROTOCOL
    assert seen["new"]["protocol"] == SDK_PROTOCOL
    assert "/laser" in seen["old"]["topics"] and "/tf" in seen["new"]["topics"]
    assert "closed" in foreign and dom.startswith("closed")
    assert served.agent.counts.refused["origin"] == 1
