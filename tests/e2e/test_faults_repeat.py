"""Faults on the repeat graph as processes: each agent killed (SIGKILL) and frozen (SIGSTOP)
mid-route, each sensor silent and NaN; when the true base stopped, on simulated time, and
whether the route still reached its target (``commands.harness.faults``)."""

from __future__ import annotations

import io
from dataclasses import replace
from pathlib import Path

import pytest

from commands.harness.faults import STOP_BOUND, Fault, FaultCase, FaultRun, mid_route, run_fault
from commands.harness.trial import Ending, TrialSpec

pytestmark = [pytest.mark.e2e, pytest.mark.slow]

COMMAND_CHAIN = ("sequencer", "drive")  # what commands the base: its death must stop it
RANGE = ("laser", "sonar")  # what the emergency stop sees by
FSM_ONLY = ("odom", "dmu", "compass", "camera")  # what only the FSM and its features read


def spec_of(route_models, **kw) -> TrialSpec:  # type: ignore[no-untyped-def]
    return TrialSpec(route_models.fsm("route1"), "fgh3", "route1", seed=3, **kw)


def drill(spec: TrialSpec, case: FaultCase, tmp_path: Path) -> FaultRun:
    out = io.StringIO()
    run = run_fault(spec, case, tmp_path, out)
    assert run.fault_time is not None, out.getvalue()[-3000:]
    assert run.moving_before, "the base was not driving the route when the fault came"
    return run


@pytest.mark.parametrize("agent", COMMAND_CHAIN)
def test_a_killed_commanding_agent_stops_the_base_and_its_restart_resumes_the_route(
    route_models, tmp_path: Path, agent: str
) -> None:
    spec = spec_of(route_models)
    run = drill(spec, FaultCase(Fault.KILL, agent, mid_route(spec)), tmp_path)
    assert run.stop_delay is not None and run.stop_delay <= STOP_BOUND, run.stop_delay
    assert run.restarts[agent] == 1
    assert run.ending is Ending.ROUTE_DONE and run.success, (run.reason, run.final_error)
    if agent == "sequencer":  # it resumed where the features placed the robot
        assert run.resumed_in is not None
        assert run.drive_stopped_at is not None and run.fault_time is not None
        assert run.drive_stopped_at - run.fault_time <= STOP_BOUND


@pytest.mark.parametrize("agent", COMMAND_CHAIN)
def test_a_frozen_commanding_agent_stops_the_base_and_the_route_goes_on(
    route_models, tmp_path: Path, agent: str
) -> None:
    spec = spec_of(route_models)
    run = drill(spec, FaultCase(Fault.FREEZE, agent, mid_route(spec), hold=3.0), tmp_path)
    assert run.stop_delay is not None and run.stop_delay <= STOP_BOUND, run.stop_delay
    assert run.success, (run.reason, run.final_error)


@pytest.mark.parametrize("agent", ["drive", "schema", "sequencer"])
def test_under_lockstep_a_killed_agent_rejoins_the_clock_and_the_route_goes_on(
    route_models, tmp_path: Path, agent: str
) -> None:
    """The repeat graph as ``ima run`` builds it, in lockstep, its restart policies its own:
    the killed agent's process starts again, joins the running clock, and the route ends at its
    target instead of the robot standing for good."""
    spec = spec_of(route_models)
    run = drill(spec, FaultCase(Fault.KILL, agent, mid_route(spec), lockstep=True), tmp_path)
    assert run.restarts[agent] == 1, run.restarts
    assert run.ending is Ending.ROUTE_DONE and run.success, (run.reason, run.final_error)


@pytest.mark.parametrize("fault", [Fault.KILL, Fault.FREEZE])
def test_without_its_simulator_the_simulated_base_moves_no_simulated_time(
    route_models, tmp_path: Path, fault: Fault
) -> None:
    """The simulator is the base and the clock: dead or frozen, no simulated second passes in
    which the robot could move. Frozen, it carries on when continued; dead, the trial ends."""
    spec = spec_of(route_models)
    run = drill(spec, FaultCase(fault, "simulator", mid_route(spec), hold=3.0), tmp_path)
    assert run.stop_delay is not None and run.stop_delay < 0.1, run.stop_delay
    if fault is Fault.FREEZE:
        assert run.ending is Ending.ROUTE_DONE and run.success, (run.reason, run.final_error)
    else:
        assert run.ending is Ending.CRASHED, run.reason


@pytest.mark.parametrize("fault", [Fault.KILL, Fault.FREEZE])
def test_the_features_agent_down_leaves_the_robot_driving_safely_to_the_target(
    route_models, tmp_path: Path, fault: Fault
) -> None:
    """The features feed the FSM's guards only: the emergency stop still sees and the commands
    are live, so the robot drives on, and the restarted agent's features finish the route."""
    spec = spec_of(route_models)
    run = drill(spec, FaultCase(fault, "features", mid_route(spec), hold=3.0), tmp_path)
    assert run.ending is Ending.ROUTE_DONE and run.success, (run.reason, run.final_error)


@pytest.mark.parametrize("mode", [Fault.SILENT, Fault.NAN])
@pytest.mark.parametrize("sensor", RANGE)
def test_a_blind_range_sensor_stops_the_base_within_half_a_second_then_drives_on(
    route_models, tmp_path: Path, sensor: str, mode: Fault
) -> None:
    spec = spec_of(route_models)
    run = drill(spec, FaultCase(mode, sensor, mid_route(spec), hold=3.0), tmp_path)
    assert run.stop_delay is not None and run.stop_delay <= STOP_BOUND, run.stop_delay
    assert run.blind == {sensor: "silent" if mode is Fault.SILENT else "invalid"}
    assert run.ending is Ending.ROUTE_DONE and run.success, (run.reason, run.final_error)


@pytest.mark.parametrize("mode", [Fault.SILENT, Fault.NAN])
@pytest.mark.parametrize("sensor", FSM_ONLY)
def test_a_broken_sensor_of_the_fsm_crashes_nothing_and_the_route_is_finished(
    route_models, tmp_path: Path, sensor: str, mode: Fault
) -> None:
    spec = spec_of(route_models)
    run = drill(spec, FaultCase(mode, sensor, mid_route(spec), hold=3.0), tmp_path)
    assert all(n == 0 for n in run.restarts.values()), run.restarts  # nothing crashed
    assert run.blind == {}  # the emergency stop saw throughout
    assert run.ending is Ending.ROUTE_DONE and run.success, (run.reason, run.final_error)


def test_forged_commands_on_a_dead_sequencers_port_are_not_obeyed_under_curve(
    route_models, tmp_path: Path
) -> None:
    spec = spec_of(route_models)
    at = mid_route(spec)
    run = drill(
        replace(spec, time_limit=at + 12.0), FaultCase(Fault.FORGE, "sequencer", at), tmp_path
    )
    assert run.forged_sent > 100
    assert run.forged_obeyed == 0
    assert run.stop_delay is not None and run.stop_delay <= STOP_BOUND
