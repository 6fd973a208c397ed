"""The base resource agent's contract: the base stops within the robot's ``cmd_timeout`` of the
last command, whoever died (docs/safety.md)."""

from __future__ import annotations

import pytest

from agents.resource.simulator import SimulatorAgent
from ima.config import validate
from ima.messages import Header, Twist
from ima.robot import load_robot
from ima.testing import TestPort

TIMEOUT = load_robot("scooter").base.cmd_timeout


@pytest.mark.parametrize("sent", [0.0, -0.2])  # just now, or a command 0.2 s in flight
def test_the_simulated_base_drives_no_step_past_cmd_timeout_of_the_last_command(
    sent: float,
) -> None:
    port = TestPort()
    params = validate(SimulatorAgent.Params, {"start": [3.0, 0.0, 0.0], "people": False,
                                               "camera": False})  # fmt: skip
    sim = SimulatorAgent("sim", params, port)
    sim.setup()
    port.deliver("cmd", Twist(Header(sent, 0, "drive"), 0.4, 0.0))
    moving: list[float] = []
    for _ in range(40):
        x0 = sim.sim.pose[0]
        start = sim.sim.time
        sim.tick()
        port.t = sim.sim.time
        if sim.sim.pose[0] - x0 > 1e-6:
            moving.append(start + sim.sim.dt)  # the end of a step driven with the command
    assert moving, "the base never drove"
    assert max(moving) <= sent + TIMEOUT + 1e-9
    assert max(moving) > sent + TIMEOUT - 2 * sim.sim.dt  # and not much sooner
