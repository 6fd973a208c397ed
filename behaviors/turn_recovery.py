"""A turn the drive refuses is not crept along: the robot backs off, then turns again.

The drive's turn guard (:mod:`behaviors.turn_guard`) refuses a rotation that would swing the
body's corners onto an echo, and says so in its status (``turn_blocked``). A learned turn begun
too close to a wall would then never be turned: the robot would creep along the wall in its
place. :class:`TurnRecovery` watches that flag while a turn is commanded: once the turn has been
refused for ``patience`` seconds it backs straight off for ``backoff`` seconds (the emergency
stop still watches behind), then hands the turn back. Each recovery is counted, so a run can
say how often its turns were vetoed.
"""

from __future__ import annotations

from dataclasses import dataclass

from behaviors.command import Command


@dataclass(frozen=True)
class RecoveryParams:
    """How long a refusal is borne (s), how long and how fast the robot backs off."""

    patience: float = 1.0
    backoff: float = 1.2
    speed: float = 0.15


@dataclass
class TurnRecovery:
    """The back-off state of one running turn; :meth:`step` once per tick."""

    params: RecoveryParams
    refused_since: float | None = None
    backing_until: float | None = None
    vetoes: int = 0

    def step(self, now: float, blocked: bool) -> Command | None:
        """The command that overrides the turn now (backing off), or None to turn as asked.

        Args:
            now: the graph clock, s.
            blocked: whether the drive refused the turn's rotation on its last tick.

        Returns:
            A straight reverse while backing off; None otherwise.
        """
        p = self.params
        if self.backing_until is not None:
            if now < self.backing_until:
                return Command(-p.speed, 0.0)
            self.backing_until = None
            self.refused_since = None
        if not blocked:
            self.refused_since = None
            return None
        if self.refused_since is None:
            self.refused_since = now
        if now - self.refused_since >= p.patience:
            self.vetoes += 1
            self.backing_until = now + p.backoff
            return Command(-p.speed, 0.0)
        return None

    def reset(self) -> None:
        """A new state: nothing refused yet (the count stays)."""
        self.refused_since = None
        self.backing_until = None
