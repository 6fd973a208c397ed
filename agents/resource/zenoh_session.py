"""Opening a Zenoh session the way the link and the stand-in robot do: loopback unless told.

A session is a peer that connects to the endpoints it is given (the robot's bridge, by default
``tcp/127.0.0.1:7447``) and listens on those it is told to; multicast scouting is off unless asked
for, so nothing on the network is probed or answered by default.

A session that listens where another machine can reach it (any host but loopback) must
authenticate who connects: Zenoh's user/password (``usrpwd``) or TLS (a ``tls/`` endpoint with
certificates). Without either it is refused, as a ZeroMQ graph beyond loopback without CURVE
is: otherwise any peer on the network could publish the robot fake all-clear scans.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from ima.errors import ImaError

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1", "[::1]")


@dataclass(frozen=True)
class Auth:
    """How a listening session authenticates its peers: ``user`` and ``password`` (Zenoh's
    ``usrpwd``; ``dictionary_file`` the users it accepts), and/or TLS (``tls/`` endpoints) with
    this host's ``certificate`` and ``private_key`` and the ``root_ca_certificate`` peers'
    certificates are checked against."""

    user: str | None = None
    password: str | None = None
    dictionary_file: str | None = None
    root_ca_certificate: str | None = None
    certificate: str | None = None
    private_key: str | None = None

    @property
    def usrpwd(self) -> bool:
        return bool(self.user and self.password) or bool(self.dictionary_file)

    @property
    def tls(self) -> bool:
        return bool(self.root_ca_certificate and self.certificate and self.private_key)


def endpoint_host(end: str) -> str:
    """The host of a Zenoh endpoint (``tcp/192.0.2.7:7447`` -> ``192.0.2.7``)."""
    address = end.split("/", 1)[1].split("#", 1)[0]
    if address.startswith("["):
        return address[: address.index("]") + 1] if "]" in address else address
    return address.rsplit(":", 1)[0]


def unauthenticated(listen: Sequence[str], auth: Auth | None) -> list[str]:
    """The ``listen`` endpoints other machines could reach without authenticating."""
    out = []
    for end in listen:
        if "/" not in end or endpoint_host(end) in LOOPBACK_HOSTS:
            continue
        tls = end.startswith("tls/") and auth is not None and auth.tls
        if not tls and not (auth is not None and auth.usrpwd):
            out.append(end)
    return out


def session_config(
    connect: Sequence[str] = (),
    listen: Sequence[str] = (),
    scouting: bool = False,
    mode: str = "peer",
    auth: Auth | None = None,
) -> Any:
    """A ``zenoh.Config`` for a peer that connects to ``connect`` and listens on ``listen``;
    a listen beyond loopback without ``auth`` is refused."""
    zenoh = _zenoh()

    for end in [*connect, *listen]:
        if "/" not in end:
            raise ImaError(
                f"'{end}' is not a Zenoh endpoint", key="--connect", hint="e.g. tcp/192.0.2.7:7447"
            )
    open_ends = unauthenticated(listen, auth)
    if open_ends:
        raise ImaError(
            f"a Zenoh session would listen on {', '.join(open_ends)} without authentication",
            key="listen",
            hint="listen on 127.0.0.1, or give auth: user and password (or a tls/ endpoint "
            "with certificates)",
        )
    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps(mode))
    conf.insert_json5("connect/endpoints", json.dumps(list(connect)))
    conf.insert_json5("listen/endpoints", json.dumps(list(listen)))
    conf.insert_json5("scouting/multicast/enabled", json.dumps(bool(scouting)))
    conf.insert_json5("scouting/gossip/enabled", json.dumps(bool(scouting)))
    if auth is not None:
        pairs = {
            "transport/auth/usrpwd/user": auth.user,
            "transport/auth/usrpwd/password": auth.password,
            "transport/auth/usrpwd/dictionary_file": auth.dictionary_file,
            "transport/link/tls/root_ca_certificate": auth.root_ca_certificate,
            "transport/link/tls/listen_certificate": auth.certificate,
            "transport/link/tls/listen_private_key": auth.private_key,
            "transport/link/tls/connect_certificate": auth.certificate,
            "transport/link/tls/connect_private_key": auth.private_key,
        }
        for key, value in pairs.items():
            if value is not None:
                conf.insert_json5(key, json.dumps(value))
    return conf


def open_session(
    connect: Sequence[str] = (),
    listen: Sequence[str] = (),
    scouting: bool = False,
    mode: str = "peer",
    auth: Auth | None = None,
) -> Any:
    """An open Zenoh session (close it with ``.close()``)."""
    zenoh = _zenoh()
    conf = session_config(connect, listen, scouting, mode, auth)
    try:
        return zenoh.open(conf)
    except zenoh.ZError as exc:
        raise ImaError(
            f"cannot open a Zenoh session (connect {list(connect)}, listen {list(listen)}): {exc}",
            hint="is the endpoint free, or the robot's bridge up?",
        ) from None


def _zenoh() -> Any:
    try:
        import zenoh
    except ImportError:
        raise ImaError(
            "the Zenoh link needs the eclipse-zenoh package", hint='pip install "ima-scooter[live]"'
        ) from None
    return zenoh
