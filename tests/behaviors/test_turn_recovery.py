"""The back-off when the drive refuses a turn: on time, straight back, then the turn again."""

from __future__ import annotations

from behaviors.command import Command
from behaviors.turn_recovery import RecoveryParams, TurnRecovery


def test_a_refused_turn_backs_off_after_its_patience_then_turns_again():
    r = TurnRecovery(RecoveryParams(patience=1.0, backoff=1.2, speed=0.15))
    tick = 0.1
    out = [r.step(i * tick, blocked=True) for i in range(10)]  # 0.0 .. 0.9 s refused
    assert out == [None] * 10
    assert r.step(1.0, blocked=True) == Command(-0.15, 0.0)  # borne for 1 s: back off
    assert r.vetoes == 1
    backing = [r.step(1.0 + i * tick, blocked=False) for i in range(1, 12)]
    assert all(c == Command(-0.15, 0.0) for c in backing)  # for the whole back-off
    assert r.step(2.3, blocked=False) is None  # then the turn is handed back
    assert r.vetoes == 1


def test_a_turn_that_is_let_through_is_never_overridden():
    r = TurnRecovery(RecoveryParams())
    blocked = [True, False] * 20  # refused now and then, never for a whole second
    assert all(r.step(i * 0.1, b) is None for i, b in enumerate(blocked))
    assert r.vetoes == 0
