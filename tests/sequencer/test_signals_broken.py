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


def test_a_scan_of_nan_gives_unknown_laser_features_not_a_wall_or_an_opening() -> None:
    import numpy as np

    from sequencer.features.candidates import compute_features

    ranges = np.full((4, 181), 2.0)
    ranges[:, 60:120] = 6.0  # an opening straight ahead, 60 beams wide
    ranges[1] = np.nan  # a broken scan
    ranges[2, 85:95] = np.nan  # ten beams unknown ahead: the rest still says 6 m
    names = ["laser.longest_segment", "laser.front", "laser.left", "laser.right"]
    tab = compute_features({"laser": ranges}, names=names)
    for n in names:
        assert math.isnan(tab[n][1]), n
        assert tab[n][0] == tab[n][3], n
    assert tab["laser.front"][2] == 6.0 and tab["laser.left"][2] == 2.0
    assert tab["laser.longest_segment"][0] == 60.0
