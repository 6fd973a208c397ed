"""The Foxglove server's front door: who may connect, and in which of the protocol's two names.

The Foxglove SDK's server speaks the Foxglove WebSocket protocol under the subprotocol name
``foxglove.sdk.v1`` only; Lichtblick, older Foxglove apps and roslibjs-era tools offer
``foxglove.websocket.v1``. The two names are the same protocol (Foxglove says so; Lichtblick
added the new name "alongside the older one"), so the door accepts either: a client that offers
the new name reaches the SDK unchanged; one that offers only the old name has its handshake
renamed on the way in and the answer renamed back, and then speaks to the same server.

The door is also where a browser's ``Origin`` is checked, since the SDK checks none: a web page
on any site could otherwise open ``ws://127.0.0.1:8765`` and drive the robot. Allowed are the
Foxglove app's own site, pages served from this machine (``localhost``, ``127.0.0.1``, ``::1``,
``file://`` as the desktop apps' pages are) and the origins a graph lists; a client that sends no
``Origin`` is not a browser page and is let in (it could reach the graph's sockets anyway).
Everything else gets HTTP 403 and is counted.

The SDK itself listens on a random loopback address of ``127.0.0.0/8`` and a random port, so a
page cannot find it by scanning ``127.0.0.1`` to go round the door.
"""

from __future__ import annotations

import asyncio
import contextlib
import ipaddress
import random
import threading
from collections.abc import Callable, Iterable
from urllib.parse import urlsplit

from ima.errors import ImaError

DEFAULT_PORT = 8765
SDK_PROTOCOL = "foxglove.sdk.v1"
OLD_PROTOCOL = "foxglove.websocket.v1"
PROTOCOLS = (SDK_PROTOCOL, OLD_PROTOCOL)
APP_ORIGINS = frozenset({"https://app.foxglove.dev", "https://studio.foxglove.dev"})
LOCAL_HOSTS = frozenset({"localhost", "127.0.0.1", "::1", "[::1]"})
MAX_HEAD = 16_384  # bytes of an HTTP upgrade request or answer
HANDSHAKE_TIMEOUT = 5.0
CHUNK = 65_536


def normal_origin(origin: str) -> str:
    """An origin as compared: lower case, no trailing slash."""
    return origin.strip().rstrip("/").lower()


def origin_allowed(origin: str | None, extra: Iterable[str] = ()) -> bool:
    """Whether a client with this ``Origin`` header may connect (None: no header, not a page).

    Args:
        origin: the header's value, or None when the client sent none.
        extra: further origins the graph allows, such as ``https://lichtblick.example.org``.

    Returns:
        True for no header, the Foxglove app, a page of this machine or a listed origin.
    """
    if origin is None:
        return True
    o = normal_origin(origin)
    if o in APP_ORIGINS or o in {normal_origin(e) for e in extra}:
        return True
    if o == "file://":
        return True
    try:
        parts = urlsplit(o)
        host = parts.hostname or ""
        parts.port  # noqa: B018  (raises on a port that is not a number)
    except ValueError:
        return False
    if parts.scheme not in ("http", "https") or parts.path or parts.query:
        return False
    return host in LOCAL_HOSTS or host.endswith(".localhost")


def loopback_only(host: str) -> bool:
    """Whether ``host`` is a loopback address or ``localhost``."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def hidden_loopback() -> str:
    """A random address of 127.0.0.0/8 (not 127.0.0.1) for the server behind the door."""
    rng = random.SystemRandom()
    return f"127.{rng.randrange(1, 255)}.{rng.randrange(0, 256)}.{rng.randrange(1, 255)}"


def _headers(head: bytes) -> tuple[list[str], dict[str, str]]:
    lines = head.decode("latin-1").split("\r\n")
    fields: dict[str, str] = {}
    for line in lines[1:]:
        name, colon, value = line.partition(":")
        if colon:
            key = name.strip().lower()
            fields[key] = f"{fields[key]}, {value.strip()}" if key in fields else value.strip()
    return lines, fields


def _rename(lines: list[str], old: str, new: str) -> bytes:
    """The head with its Sec-WebSocket-Protocol header saying ``new`` where it said ``old``."""
    out = []
    for line in lines:
        name, colon, value = line.partition(":")
        if colon and name.strip().lower() == "sec-websocket-protocol":
            offered = [p.strip() for p in value.split(",") if p.strip()]
            line = f"{name}: {', '.join(new if p == old else p for p in offered)}"
        out.append(line)
    return "\r\n".join(out).encode("latin-1")


def _answer(status: str, text: str) -> bytes:
    body = text.encode()
    return (
        f"HTTP/1.1 {status}\r\nContent-Type: text/plain; charset=utf-8\r\n"
        f"Content-Length: {len(body)}\r\nConnection: close\r\n\r\n"
    ).encode() + body


class FrontDoor:
    """A TCP listener in front of the SDK's server: Origin checked, either protocol name.

    Args:
        host: where people connect (loopback unless the graph says otherwise).
        port: the port (0: a free one).
        backend: (address, port) of the SDK's server.
        origins: origins allowed besides the app's and this machine's pages.
        on_refuse: told ``(why, text)`` of each refused client ("origin", "protocol", "request").
    """

    def __init__(
        self,
        host: str,
        port: int,
        backend: tuple[str, int],
        origins: Iterable[str] = (),
        on_refuse: Callable[[str, str], None] | None = None,
    ) -> None:
        self.host, self.backend = host, backend
        self.origins = tuple(origins)
        self.on_refuse = on_refuse or (lambda why, text: None)
        self.port = port
        self.connected: dict[str, int] = {SDK_PROTOCOL: 0, OLD_PROTOCOL: 0}
        self._loop = asyncio.new_event_loop()
        self._server: asyncio.Server | None = None
        self._thread = threading.Thread(target=self._loop.run_forever, daemon=True, name="door")
        self._tasks: set[asyncio.Task[None]] = set()

    def start(self) -> int:
        """Listen; returns the port."""
        self._thread.start()
        future = asyncio.run_coroutine_threadsafe(
            asyncio.start_server(self._serve, self.host, self.port, limit=MAX_HEAD), self._loop
        )
        try:
            self._server = future.result(10.0)
        except OSError as exc:
            self._loop.call_soon_threadsafe(self._loop.stop)
            raise ImaError(
                f"cannot serve Foxglove on {self.host}:{self.port}: {exc.strerror or exc}",
                key="--foxglove",
                hint="choose another port",
            ) from None
        self.port = int(self._server.sockets[0].getsockname()[1])
        return self.port

    def stop(self) -> None:
        """Close the listener and every connection through it."""
        if not self._thread.is_alive():
            return

        async def close() -> None:
            if self._server is not None:
                self._server.close()
            for task in list(self._tasks):
                task.cancel()
            await asyncio.sleep(0)

        with contextlib.suppress(Exception):
            asyncio.run_coroutine_threadsafe(close(), self._loop).result(5.0)
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(5.0)

    async def _serve(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        task = asyncio.current_task()
        if task is not None:
            self._tasks.add(task)
        try:
            await self._connection(reader, writer)
        except (asyncio.CancelledError, ConnectionError, asyncio.IncompleteReadError):
            pass
        finally:
            if task is not None:
                self._tasks.discard(task)
            writer.close()

    async def _connection(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        peer = writer.get_extra_info("peername")
        try:
            head = await asyncio.wait_for(reader.readuntil(b"\r\n\r\n"), HANDSHAKE_TIMEOUT)
        except (asyncio.LimitOverrunError, TimeoutError, ValueError):
            self.on_refuse("request", f"client {peer}: no WebSocket handshake")
            writer.write(_answer("400 Bad Request", "a WebSocket handshake was expected\n"))
            return
        lines, fields = _headers(head[:-4])
        origin = fields.get("origin")
        if not origin_allowed(origin, self.origins):
            self.on_refuse("origin", f"client {peer} from Origin {origin!r}: refused")
            writer.write(
                _answer(
                    "403 Forbidden",
                    f"Origin {origin} may not connect: the Foxglove app, pages of this machine "
                    "and the origins the graph lists (foxglove params: origins) may\n",
                )
            )
            return
        offered = [p.strip() for p in fields.get("sec-websocket-protocol", "").split(",")]
        if SDK_PROTOCOL in offered:
            chosen, request = SDK_PROTOCOL, head[:-4]
        elif OLD_PROTOCOL in offered:
            chosen, request = OLD_PROTOCOL, _rename(lines, OLD_PROTOCOL, SDK_PROTOCOL)
        else:
            self.on_refuse("protocol", f"client {peer} offered {offered}: refused")
            writer.write(
                _answer(
                    "400 Bad Request", f"offer one of the subprotocols {', '.join(PROTOCOLS)}\n"
                )
            )
            return
        back_reader, back_writer = await asyncio.open_connection(*self.backend, limit=MAX_HEAD)
        try:
            back_writer.write(request + b"\r\n\r\n")
            answer = await asyncio.wait_for(back_reader.readuntil(b"\r\n\r\n"), HANDSHAKE_TIMEOUT)
            if chosen == OLD_PROTOCOL:
                answer = _rename(_headers(answer[:-4])[0], SDK_PROTOCOL, OLD_PROTOCOL) + (
                    b"\r\n\r\n"
                )
            writer.write(answer)
            if answer.startswith(b"HTTP/1.1 101"):
                self.connected[chosen] += 1
            await asyncio.gather(_pipe(reader, back_writer), _pipe(back_reader, writer))
        finally:
            back_writer.close()


async def _pipe(src: asyncio.StreamReader, dst: asyncio.StreamWriter) -> None:
    try:
        while data := await src.read(CHUNK):
            dst.write(data)
            await dst.drain()
    finally:
        with contextlib.suppress(Exception):
            dst.close()
