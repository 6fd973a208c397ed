"""How a graph run ended, as a value: what kind of end, who asked, in words and as a code.

Both runners return a :class:`Stop` (the launcher inside its ``LaunchResult``), so a caller
tests ``stop.kind is StopKind.REQUESTED and stop.code == "route_done"`` instead of matching
the text. ``str(stop)`` is the sentence the runners have always printed.
"""

from __future__ import annotations

import enum
import re
from dataclasses import dataclass

from ima.errors import ImaError

_CODE = re.compile(r"^[a-z][a-z0-9_.-]*$")


class StopKind(enum.Enum):
    """Why a run ended."""

    REQUESTED = "requested"  # an agent called stop_graph
    TIMEOUT = "timeout"  # the runner's time limit (wall seconds, or simulated seconds inline)
    SIGNAL = "signal"  # SIGINT or SIGTERM reached the launcher
    CONDITION = "condition"  # the inline runner's ``until`` condition held
    ALL_FINISHED = "all_finished"  # every agent ended by itself, or nothing is left to tick
    AGENT_FAILED = "agent_failed"  # an agent crashed past its restart policy
    NOT_READY = "not_ready"  # agents never became ready to start

    @property
    def clean(self) -> bool:
        """Whether this end is a success for the launcher's exit code."""
        return self not in (StopKind.AGENT_FAILED, StopKind.NOT_READY)


@dataclass(frozen=True, slots=True)
class Stop:
    """One run's end: its kind, the agent concerned (if any), the words and a machine code.

    ``detail`` is the human text: the agent's own reason for a request, the runner's sentence
    otherwise. ``code`` is what an agent passed as ``stop_graph(reason, code=...)``.
    """

    kind: StopKind
    agent: str | None = None
    detail: str = ""
    code: str | None = None

    def __str__(self) -> str:
        return self.detail

    @property
    def sentence(self) -> str:
        """The launcher's line: a request names the agent that made it."""
        if self.kind is StopKind.REQUESTED and self.agent is not None:
            return f"agent '{self.agent}' stopped the graph: {self.detail}"
        return self.detail


def check_code(code: str | None) -> str | None:
    """A stop code as given to ``stop_graph``: lower-case words such as ``route_done``."""
    if code is None or _CODE.match(code):
        return code
    raise ImaError(
        f"stop code {code!r} is not a machine-readable code",
        hint="use lower-case letters, digits, '_', '.' or '-', starting with a letter",
    )
