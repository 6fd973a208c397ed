"""Subsumption at the drive: priority order, the deadman, refused commands, limits."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from world2d import RANGES, SCOOTER

from behaviors.arbiter import Arbiter
from behaviors.command import STOP, Command
from behaviors.emergency_stop import emergency_stop
from behaviors.perception import Perception
from ima.errors import ImaError

LAYERS = ["reflex", "teleop", "sequencer", "wander"]


def test_highest_fresh_layer_suppresses_the_ones_below() -> None:
    arb = Arbiter(LAYERS)
    arb.offer("wander", 0.1, 0.0, stamp=0.0)
    assert arb.output(0.1) == (Command(0.1, 0.0), "wander")
    arb.offer("sequencer", 0.3, 0.2, stamp=0.1)
    assert arb.output(0.2) == (Command(0.3, 0.2), "sequencer")
    arb.offer("teleop", 0.0, -0.5, stamp=0.2)
    assert arb.output(0.3) == (Command(0.0, -0.5), "teleop")
    # a lower layer speaking again changes nothing while the higher one is fresh
    arb.offer("wander", 0.4, 0.0, stamp=0.3)
    assert arb.output(0.4) == (Command(0.0, -0.5), "teleop")
    # the teleoperator lets go: after its timeout the sequencer's fresher command shows again
    arb.offer("sequencer", 0.25, 0.0, stamp=0.6)
    assert arb.output(0.75) == (Command(0.25, 0.0), "sequencer")


def test_deadman_stops_the_base_when_every_source_goes_quiet() -> None:
    arb = Arbiter(LAYERS, timeout=0.5)
    assert arb.output(0.0) == (STOP, None)
    arb.offer("sequencer", 0.4, 0.1, stamp=10.0)
    assert arb.output(10.5) == (Command(0.4, 0.1), "sequencer")  # exactly the timeout: fresh
    assert arb.output(10.5001) == (STOP, None)
    assert arb.output(100.0) == (STOP, None)


def test_limits_are_enforced_on_the_winner() -> None:
    arb = Arbiter(LAYERS)
    arb.offer("teleop", 2.0, 0.0, stamp=0.0)
    assert arb.output(0.0)[0] == Command(0.5, 0.0)
    arb.offer("teleop", -2.0, 4.0, stamp=0.1)
    cmd, _ = arb.output(0.1)
    assert abs(cmd.omega) <= 1.0 and cmd.v >= -0.3


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "fast", None, [0.1], True])
def test_a_malformed_command_is_refused_and_the_base_stops_until_a_valid_one(bad) -> None:
    arb = Arbiter(LAYERS)
    arb.offer("wander", 0.2, 0.0, stamp=0.0)
    arb.offer("sequencer", 0.4, 0.0, stamp=0.0)
    rejection = arb.offer("sequencer", bad, 0.0, stamp=0.1)
    assert rejection is not None and rejection.layer == "sequencer" and rejection.poisoned
    assert "v" in rejection.reason
    # stopped, not fallen through to the wander layer's older intent
    assert arb.output(0.2) == (STOP, "sequencer")
    assert arb.poisoned(0.2) == ["sequencer"]
    assert arb.offer("sequencer", 0.3, 0.0, stamp=0.3) is None
    assert arb.output(0.35) == (Command(0.3, 0.0), "sequencer")
    assert arb.poisoned(0.35) == []


def test_a_higher_layer_still_rules_over_a_poisoned_lower_one() -> None:
    arb = Arbiter(LAYERS)
    arb.offer("teleop", 0.1, 0.2, stamp=0.0)
    arb.offer("wander", math.nan, 0.0, stamp=0.0)
    assert arb.output(0.1) == (Command(0.1, 0.2), "teleop")


garbage = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, None, "0.1", b"\x00", (), {}, 1j]),
    st.text(max_size=3),
)
fine = st.floats(-1.0, 1.0, allow_nan=False)


@given(v=st.one_of(garbage, fine), omega=st.one_of(garbage, fine), stamp=st.one_of(garbage, fine))
def test_garbage_never_reaches_the_motors(v, omega, stamp) -> None:
    arb = Arbiter(LAYERS)
    arb.offer("teleop", 0.3, 0.1, stamp=-10.0)  # an old, stale command
    rejection = arb.offer("teleop", v, omega, stamp)
    cmd, layer = arb.output(0.0)
    assert math.isfinite(cmd.v) and math.isfinite(cmd.omega)
    if rejection is not None:
        assert cmd == STOP
    else:
        fresh = abs(float(stamp)) <= arb.timeout
        want = arb.limits.clamp(Command(float(v), float(omega))) if fresh else STOP
        assert (cmd, layer) == (want, "teleop" if fresh else None)


def test_out_of_order_and_far_future_stamps() -> None:
    arb = Arbiter(LAYERS)
    arb.offer("teleop", 0.2, 0.0, stamp=5.0)
    late = arb.offer("teleop", 0.4, 0.0, stamp=4.9)
    assert late is not None and not late.poisoned
    assert arb.output(5.0) == (Command(0.2, 0.0), "teleop")
    arb.offer("sequencer", 0.3, 0.0, stamp=1e9)  # a clock bug, not a command for later
    assert arb.output(6.0) == (STOP, None)
    assert arb.output(1e9) == (STOP, None)


def test_configuration_errors() -> None:
    with pytest.raises(ImaError):
        Arbiter([])
    with pytest.raises(ImaError):
        Arbiter(["a", "a"])
    with pytest.raises(ImaError):
        Arbiter(["a"], timeout=0.0)
    with pytest.raises(ImaError) as err:
        Arbiter(LAYERS).offer("joystick", 0.1, 0.0, 0.0)
    assert "teleop" in err.value.render()


def test_emergency_stop_constrains_whatever_wins() -> None:
    wall = np.full(181, 8.0)
    wall[80:101] = 0.39 + 0.3  # a wall 0.3 m in front of the bumper
    seen = Perception(**RANGES, laser_ranges=wall)
    arb = Arbiter(LAYERS)
    arb.offer("teleop", 0.5, 0.0, stamp=0.0)
    cmd, layer = arb.output(0.0)
    assert layer == "teleop" and emergency_stop(cmd, seen, SCOOTER) == STOP
    arb.offer("teleop", 0.5, 0.8, stamp=0.1)
    assert emergency_stop(arb.output(0.1)[0], seen, SCOOTER) == Command(0.0, 0.8)
