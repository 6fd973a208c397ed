"""A NaN odometry reading does not poison the distance the sequencer has driven."""

from __future__ import annotations

import math
from pathlib import Path

from test_sequencer import _fsm, _sequencer

from ima.messages import Header, Odometry


def test_the_distance_skips_a_nan_odometry_and_goes_on(tmp_path: Path) -> None:
    agent, port = _sequencer(_fsm(tmp_path))
    for k, x in enumerate([0.0, 1.0, math.nan, 2.0, 3.5]):
        port.deliver("odom", Odometry(Header(k * 0.1, k, "sim"), x=x, y=0.0))
    assert agent._distance == 3.5
