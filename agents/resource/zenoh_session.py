"""Opening a Zenoh session the way the link and the stand-in robot do: loopback unless told.

A session is a peer that connects to the endpoints it is given (the robot's bridge, by default
``tcp/127.0.0.1:7447``) and listens on those it is told to; multicast scouting is off unless asked
for, so nothing on the network is probed or answered by default.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

from ima.errors import ImaError

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"


def session_config(
    connect: Sequence[str] = (),
    listen: Sequence[str] = (),
    scouting: bool = False,
    mode: str = "peer",
) -> Any:
    """A ``zenoh.Config`` for a peer that connects to ``connect`` and listens on ``listen``."""
    zenoh = _zenoh()

    for end in [*connect, *listen]:
        if "/" not in end:
            raise ImaError(
                f"'{end}' is not a Zenoh endpoint", key="--connect", hint="e.g. tcp/192.0.2.7:7447"
            )
    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps(mode))
    conf.insert_json5("connect/endpoints", json.dumps(list(connect)))
    conf.insert_json5("listen/endpoints", json.dumps(list(listen)))
    conf.insert_json5("scouting/multicast/enabled", json.dumps(bool(scouting)))
    conf.insert_json5("scouting/gossip/enabled", json.dumps(bool(scouting)))
    return conf


def open_session(
    connect: Sequence[str] = (),
    listen: Sequence[str] = (),
    scouting: bool = False,
    mode: str = "peer",
) -> Any:
    """An open Zenoh session (close it with ``.close()``)."""
    zenoh = _zenoh()

    try:
        return zenoh.open(session_config(connect, listen, scouting, mode))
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
