"""Authenticated, encrypted links: ZeroMQ CURVE with pyzmq's ZAP authenticator.

A graph's ``security:`` section names a key directory made by ``ima keys``: this host's key
pair (``<key>.key_secret``) and the public keys (``<name>.key``) of the other hosts. Every
socket that binds is a CURVE server with this host's secret key; every socket that connects
is a CURVE client that knows the public key of the host it connects to. A
:class:`zmq.auth.thread.ThreadAuthenticator` in each process lets in only the clients whose
public keys the graph allows, so a process without the keys neither hears nor injects.

A graph that links its agents over TCP without ``security:`` is refused, loopback included
(every user of the machine can reach a loopback port), unless it says ``insecure: true``,
which is warned about at every launch. ipc links need no keys: their sockets live in the
launcher's run folder, mode 0700 (:mod:`ima.run_folder`). A secret key is written 0600 from
its first byte, and one that other users can read is refused at launch.
"""

from __future__ import annotations

import contextlib
import os
import stat
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import zmq
import zmq.auth
from zmq.auth.thread import ThreadAuthenticator

from ima.errors import ImaError
from ima.graph import Graph

LOOPBACK = ("127.0.0.1", "localhost", "::1")
_FAILED = zmq.EVENT_HANDSHAKE_FAILED_PROTOCOL | zmq.EVENT_HANDSHAKE_FAILED_NO_DETAIL
DEFAULT_KEY = "ima"


def make_keys(folder: Path, name: str) -> tuple[Path, Path]:
    """A new key pair ``name`` in ``folder``: (public ``name.key``, secret ``name.key_secret``).

    Refuses to overwrite a key pair: a host's identity changes only on purpose."""
    if not name or "/" in name or name.startswith(".") or "\0" in name:
        raise ImaError(f"bad key name {name!r}", hint="a plain name such as 'robot'")
    if folder.exists() and not folder.is_dir():
        raise ImaError(
            f"{folder} is not a directory", hint="give a key directory (made if it is missing)"
        )
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ImaError(f"cannot make the key directory {folder}: {exc.strerror}") from None
    public, secret = folder / f"{name}.key", folder / f"{name}.key_secret"
    if public.exists() or secret.exists():
        raise ImaError(
            f"a key pair '{name}' already exists in {folder}",
            hint="remove it first to make a new identity, or choose another --name",
        )
    public_key, secret_key = zmq.curve_keypair()
    _write_key(secret, "Secret", public_key, secret_key, 0o600)
    _write_key(public, "Public", public_key, None, 0o644)
    return public, secret


def _write_key(path: Path, what: str, public: bytes, secret: bytes | None, mode: int) -> None:
    """A key file in ZeroMQ's certificate format, created with ``mode`` from its first byte
    (``os.open``; never wider than ``mode``, whatever the umask) and never over another file."""
    lines = [
        f"#   ****  Generated on {time.strftime('%Y-%m-%d %H:%M:%S')} by ima keys  ****",
        f"#   ZeroMQ CURVE **{what}** Certificate",
        "#   DO NOT PROVIDE THIS FILE TO OTHER USERS nor change its permissions."
        if secret is not None
        else "#   Give this file to the hosts that connect to this one.",
        "",
        "metadata",
        "curve",
        f'    public-key = "{public.decode()}"',
    ]
    if secret is not None:
        lines.append(f'    secret-key = "{secret.decode()}"')
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, mode)
    except OSError as exc:
        raise ImaError(f"cannot write the key {path}: {exc.strerror}") from None
    with os.fdopen(fd, "w", encoding="utf-8") as out:
        out.write("\n".join(lines) + "\n")


def check_private(path: Path) -> None:
    """Refuse a secret key that another user may read or write (or that is not a file)."""
    try:
        st = path.stat()
    except OSError as exc:
        raise ImaError(f"cannot read the secret key {path}: {exc.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        raise ImaError(f"the secret key {path} is not a regular file", key="security.keys")
    if st.st_mode & 0o077:
        raise ImaError(
            f"the secret key {path} is readable by other users (mode {st.st_mode & 0o777:o})",
            key="security.keys",
            hint=f"chmod 600 {path}, and make new keys if others may have read it",
        )


def binds_beyond_loopback(graph: Graph) -> list[str]:
    """The addresses the graph binds that other machines can reach."""
    if graph.hosts:
        return sorted({h.address for h in graph.hosts.values() if h.address not in LOOPBACK})
    if graph.transport == "tcp" and graph.host not in LOOPBACK:
        return [graph.host]
    return []


def open_ports(graph: Graph) -> list[str]:
    """The addresses where the graph's TCP links listen: other users (loopback) or other
    machines can reach them."""
    if graph.hosts:
        return sorted({h.address for h in graph.hosts.values()})
    return [graph.host] if graph.transport == "tcp" else []


def check_exposure(graph: Graph, warn: bool = True) -> None:
    """Refuse a graph whose TCP links are open without CURVE (loopback too: every user of the
    machine reaches it); warn if it says ``insecure: true``."""
    exposed = open_ports(graph)
    if not exposed or graph.security is not None:
        return
    where = f"graph '{graph.name}'" + (f" ({graph.file})" if graph.file else "")
    if not graph.insecure:
        raise ImaError(
            f"{where} links its agents over TCP on {', '.join(exposed)} without "
            "authentication (on loopback too, any user of this machine could command the robot)",
            file=graph.file,
            key="security",
            hint="add security: {keys: DIR} with keys made by 'ima keys DIR --name NAME', "
            "or set insecure: true to accept unauthenticated links",
        )
    if warn:
        sys.stderr.write(
            f"WARNING: {where} binds on {', '.join(exposed)} with insecure: true: anyone on "
            "the network can read every message and command this robot\n"
        )
        sys.stderr.flush()


def _read_public(folder: Path, name: str, what: str) -> bytes:
    path = folder / f"{name}.key"
    if not path.exists():
        secret = folder / f"{name}.key_secret"
        if secret.exists():
            path = secret
        else:
            raise ImaError(
                f"no public key '{name}' for {what} in {folder}",
                key="security.keys",
                hint=f"copy {name}.key from that host, or make it: ima keys {folder} --name {name}",
            )
    public, _ = zmq.auth.load_certificate(str(path))
    return public


@dataclass(frozen=True)
class Curve:
    """One process's CURVE identity: its key pair, the hosts' public keys, the allowed clients."""

    public: bytes
    secret: bytes
    servers: dict[str, bytes]  # host (or key) name -> its public key
    allowed: frozenset[bytes]
    authenticators: list[ThreadAuthenticator] = field(default_factory=list, compare=False)
    watched: list[tuple[zmq.Socket[bytes], zmq.Socket[bytes], str]] = field(
        default_factory=list, compare=False
    )

    def serve(self, sock: zmq.Socket[bytes]) -> None:
        """Make a binding socket a CURVE server with this host's key."""
        sock.curve_secretkey = self.secret
        sock.curve_publickey = self.public
        sock.curve_server = True

    def connect(self, sock: zmq.Socket[bytes], server: str, endpoint: str) -> None:
        """Connect ``sock`` to ``endpoint`` as a CURVE client of the host called ``server``,
        watching its handshakes (see :meth:`heal`)."""
        sock.curve_secretkey = self.secret
        sock.curve_publickey = self.public
        sock.curve_serverkey = self.servers[server]
        monitor = sock.get_monitor_socket(_FAILED)
        self.watched.append((sock, monitor, endpoint))
        sock.connect(endpoint)

    def heal(self) -> int:
        """Connect afresh every socket whose handshake failed for a protocol error.

        After meeting a server without CURVE on its port (another process took it while the
        agent was down), libzmq stops reconnecting; a fresh connect lets the client find the
        real server when it is back. Returns how many sockets were connected afresh."""
        healed = 0
        for sock, monitor, endpoint in self.watched:
            failed = False
            while True:
                try:
                    monitor.recv_multipart(zmq.NOBLOCK)
                except zmq.Again:
                    break
                failed = True
            if failed:
                sock.disconnect(endpoint)
                sock.connect(endpoint)
                healed += 1
        return healed

    def start(self, ctx: zmq.Context[zmq.Socket[bytes]]) -> ThreadAuthenticator:
        """The ZAP handler of ``ctx``: only the allowed client keys get in."""
        auth = ThreadAuthenticator(ctx)
        auth.start()
        auth.configure_curve_callback(domain="*", credentials_provider=_Allowed(self.allowed))
        self.authenticators.append(auth)
        return auth

    def stop(self) -> None:
        for sock, monitor, _ in self.watched:
            with contextlib.suppress(zmq.ZMQError):
                sock.disable_monitor()
            monitor.close(linger=0)
        self.watched.clear()
        for auth in self.authenticators:
            auth.stop()
        self.authenticators.clear()


class _Allowed:
    def __init__(self, keys: frozenset[bytes]) -> None:
        self.keys = keys

    def callback(self, domain: str, key: bytes) -> bool:
        return key in self.keys


def this_key(graph: Graph, as_host: str | None) -> str:
    """The name of this host's key pair."""
    if as_host is not None and as_host in graph.hosts:
        return graph.hosts[as_host].key
    if graph.security is not None and graph.security.key:
        return graph.security.key
    return DEFAULT_KEY


def load_curve(graph: Graph, as_host: str | None, keys: str | None = None) -> Curve | None:
    """This process's CURVE identity for ``graph`` (None without ``security:``); ``keys``
    overrides the section's key directory (``ima launch --keys``)."""
    if graph.security is None:
        return None
    folder = Path(keys if keys is not None else graph.security.keys).expanduser()
    name = this_key(graph, as_host)
    secret_file = folder / f"{name}.key_secret"
    if not secret_file.exists():
        raise ImaError(
            f"no secret key '{name}' in {folder}",
            key="security.key",
            hint=f"make one with: ima keys {folder} --name {name}",
        )
    check_private(secret_file)
    try:
        public, secret = zmq.auth.load_certificate(str(secret_file))
    except (OSError, ValueError) as exc:
        raise ImaError(f"{secret_file} is not a key file: {exc}", key="security.keys") from None
    if secret is None:
        raise ImaError(f"{secret_file} holds no secret key", key="security.keys")
    servers = {name: public}
    for host in graph.hosts.values():
        if host.key != name:
            servers[host.name] = _read_public(folder, host.key, f"host '{host.name}'")
        else:
            servers[host.name] = public
    clients = graph.security.clients
    if clients is None:
        allowed = {public, *servers.values()}
    else:
        allowed = {_read_public(folder, c, "an allowed client") for c in clients}
        allowed.add(public)  # this host's own agents always talk to each other
    return Curve(public, secret, servers, frozenset(allowed))


def server_of(graph: Graph, agent: str) -> str:
    """Whose public key a connection to ``agent``'s endpoints expects: its host's, in a graph
    of several hosts, else this graph's own key."""
    if graph.hosts:
        return graph.agents[agent].host or ""
    return this_key(graph, None)
