"""Freshness judged by receipt: a message is as old as the receiver's own monotonic clock says.

A deadman that trusts the sender's stamp alone can be fooled: a NaN stamp makes ``now - stamp >
timeout`` never true, a stamp in the future keeps a dead source fresh, and a wall clock stepped
back stretches every timeout by the step. So every freshness check counts from the instant the
message was *received*, on a clock that never goes back (``time.monotonic`` on a robot; the
simulated clock, which only moves forward and is the same in every run, in simulation), less how
old the message already was when it came in. A stamp that is not a finite number, that lies in
the future or in the past by more than ``tolerance`` at receipt, or that goes back behind the
previous one, is stale: the message counts as not heard.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


def counts_from(stamp: object, now: float, received: float, tolerance: float) -> float | None:
    """The instant on the receiver's monotonic clock a message's age counts from.

    Args:
        stamp: the sender's stamp (graph clock).
        now: the receiver's graph clock at receipt.
        received: the receiver's monotonic clock at receipt.
        tolerance: how far the stamp may lie from ``now`` either way (s).

    Returns:
        ``received`` less the message's age at receipt, or ``None`` when the stamp is stale
        (not a finite number, or further than ``tolerance`` from ``now``).
    """
    if isinstance(stamp, bool) or not isinstance(stamp, int | float):
        return None
    age = now - float(stamp)
    if not math.isfinite(age) or not math.isfinite(received) or abs(age) > tolerance:
        return None
    return received - max(age, 0.0)


@dataclass
class Freshness:
    """One input's freshness: when its newest good message counts from, on the monotonic clock."""

    timeout: float
    since: float | None = None  # monotonic instant the newest good message counts from
    stamp: float = -math.inf  # its sender's stamp
    stale: int = 0  # messages refused as stale so far

    def heard(self, stamp: object, now: float, received: float) -> bool:
        """Take a message in; ``False`` (and nothing changes) when its stamp is stale or goes
        back behind the previous good one."""
        at = counts_from(stamp, now, received, self.timeout)
        if at is None or float(stamp) < self.stamp:  # type: ignore[arg-type]
            self.stale += 1
            return False
        self.since, self.stamp = at, float(stamp)  # type: ignore[arg-type]
        return True

    def age(self, clock: float) -> float:
        """Seconds since the newest good message at monotonic ``clock`` (inf: never heard)."""
        if self.since is None or not math.isfinite(clock):
            return math.inf
        return clock - self.since

    def fresh(self, clock: float) -> bool:
        """Whether the newest good message is at most ``timeout`` old at ``clock``."""
        return self.age(clock) <= self.timeout

    def forget(self) -> None:
        """Count as never heard (the stamp order starts again too)."""
        self.since, self.stamp = None, -math.inf
