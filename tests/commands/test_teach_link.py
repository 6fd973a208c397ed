"""The teach graph over a link, for each place the operator's twist can come from."""

from __future__ import annotations

from pathlib import Path

import pytest

from commands.teach import TeachPlan
from commands.teach_link import link_trial_graph
from sims.world_file import load_world


def graph(**options):
    plan = TeachPlan(out=Path("/tmp/nowhere"), link="zenoh", connect=("tcp/127.0.0.1:7500",),
                     **options)  # fmt: skip
    world = load_world("fgh3")
    return link_trial_graph(plan, world, world.route("route1"), 2)


def test_the_robots_teleop_topic_drives_by_default():
    g, meta = graph()
    assert g.clock == "wall" and not g.lockstep
    link = g.agents["link"].params
    assert link.teleop and link.connect == ["tcp/127.0.0.1:7500"]
    assert g.agents["drive"].inputs["teleop"].address == "link/teleop"
    assert g.agents["recorder"].inputs["teleop"].address == "link/teleop"
    assert g.agents["recorder"].params.path.endswith("trial_002.mcap")
    assert "teleop from robot" in meta["mode"]


@pytest.mark.parametrize(
    "options, source",
    [({"keyboard": True}, "keyboard/cmd"), ({"foxglove": 0}, "foxglove/teleop")],
)
def test_the_keyboard_or_the_foxglove_panel_can_drive_instead(options, source):
    g, _ = graph(**options)
    assert not g.agents["link"].params.teleop  # the robot's own teleop topic is not read
    assert g.agents["drive"].inputs["teleop"].address == source
    assert g.agents["recorder"].inputs["teleop"].address == source
