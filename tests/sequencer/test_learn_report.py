"""The learning report: every candidate feature has a physical unit for its axis labels."""

from __future__ import annotations

from ima.messages import DMU_COMPONENTS
from sequencer.features.candidates import candidates
from sequencer.learn.units import UNKNOWN, feature_unit


def test_every_candidate_has_a_unit():
    units = {name: feature_unit(name) for name in candidates()}
    assert UNKNOWN not in units.values()
    assert {feature_unit(f"dmu.{c}") for c in DMU_COMPONENTS} == {
        "m", "m/s", "m/s²", "rad", "rad/s"
    }  # fmt: skip
    assert units["laser.front"] == units["sonar.3"] == units["odom.x"] == "m"
    assert units["compass"] == "deg" and units["odom.theta"] == units["dmu.yaw"] == "rad"
    assert units["hue.4"] == units["edges.vertical"] == "pixels"
    assert units["laser.longest_segment"] == "beams"
    assert feature_unit("extra.0") == UNKNOWN
