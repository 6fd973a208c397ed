"""A broken reading (NaN yaw) in a live stream neither crashes it nor loses the turns."""

from __future__ import annotations

import math

from ima.messages import Odometry
from sequencer.features.signals import SignalStream

YAW = 2  # x, y, theta of the odometry row


def test_a_nan_yaw_passes_as_nan_and_the_unwrapping_goes_on_from_the_last_good_one() -> None:
    stream = SignalStream("odom")
    assert stream.row(Odometry(theta=3.0))[YAW] == 3.0
    assert math.isnan(stream.row(Odometry(theta=math.nan))[YAW])
    after = stream.row(Odometry(theta=-3.0))[YAW]  # past +pi: continuous with 3.0
    assert math.isclose(after, 2 * math.pi - 3.0)
