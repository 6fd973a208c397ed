"""``ima go`` and ``ima patrol`` on the built-in office network, as a user runs them: the robot
is located, the legs are handed over without a stop, the place is reached; over the Zenoh link
too; and a place no taught way reaches is refused before anything starts."""

from __future__ import annotations

import io
import re
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest
from zenoh_endpoints import free_endpoint

from agents.resource.standin_robot import StandinProcess
from commands.go import resolve_network
from commands.harness.trial import Ending, TrialSpec, run_trial
from ima.cli import main


def _ima(*argv: str) -> tuple[int, str]:
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(list(argv))
    return code, out.getvalue() + err.getvalue()


def _final_error(text: str) -> float:
    found = re.search(r"final error ([0-9.]+) m", text)
    assert found, text[-2000:]
    return float(found.group(1))


@pytest.mark.slow
def test_go_hands_over_at_the_junction_and_reaches_the_place():
    code, text = _ima(
        "go", "kitchen", "--network", "office", "--at", "lab_to_library:0.5", "--inline"
    )
    assert code == 0, text[-3000:]
    assert "handover lab_to_library -> library_to_kitchen" in text
    assert "stopped at the handover" not in text
    assert _final_error(text) < 1.5


@pytest.mark.slow
def test_a_patrol_goes_round_its_places():
    code, text = _ima(
        "patrol", "kitchen", "printer", "library", "--network", "office",
        "--at", "library_to_kitchen:0", "--loops", "1", "--inline",
    )  # fmt: skip
    assert code == 0, text[-3000:]
    arrived = re.findall(r"arrived at (\w+)", text)
    assert arrived == ["kitchen", "printer", "library"], text[-3000:]
    assert _final_error(text) < 1.5


@pytest.mark.slow
@pytest.mark.e2e
def test_go_over_the_zenoh_link():
    endpoint = free_endpoint()
    network = resolve_network("office")
    spec = TrialSpec(
        fsm=network, world="office", route="lab_to_library", seed=2, link="zenoh",
        connect=(endpoint,), truth=True, network=network, goals=("kitchen",),
    )  # fmt: skip
    log = io.StringIO()
    with StandinProcess(endpoint, world="office", route="lab_to_library", seed=2) as robot:
        run = run_trial(spec, processes=True, output=log)
        said = robot.stop()
    assert run.ending is Ending.ROUTE_DONE, (run.stop, log.getvalue()[-2000:])
    routes = [c.state.split("__")[0] for c in run.changes]
    assert "lab_to_library" in routes and routes[-1] == "library_to_kitchen", routes
    final = run.final
    assert final is not None
    x, y, _ = final
    assert abs(x - 20.0) < 1.5 and abs(y - 3.5) < 1.5, (final, said)  # the kitchen


def test_no_taught_way_is_said_before_anything_starts(tmp_path: Path):
    models = resolve_network("office").parent / "office" / "careful"
    net = tmp_path / "net.yaml"
    net.write_text(
        "ima_network: 1\nname: part\nplaces: {lab: '', library: '', kitchen: ''}\nroutes:\n"
        f"  - {{from: lab, to: library, model: {models / 'lab_to_library'}}}\n"
        f"  - {{from: library, to: kitchen, model: {models / 'library_to_kitchen'}}}\n"
    )
    code, text = _ima(
        "go", "lab", "--network", str(net), "--at", "library_to_kitchen:3", "--inline"
    )
    assert code == 2
    assert "no taught route reaches 'lab'" in text
    assert "ima teach --from PLACE --to lab" in text
    code, text = _ima("go", "library", "--network", str(net), "--at", "library_to_kitchen:3")
    assert code == 2
    assert "no taught way from 'kitchen' to 'library'" in text
    assert "ima teach --from kitchen --to library" in text
    assert "start in" not in text  # nothing ran
