"""Safety settings have physical bounds, the wiring is checked, and nobody else drives: each
refusal names the file, the line and the key."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from ima.errors import ImaError
from ima.graph import Graph, load_graph
from ima.robot import load_robot
from ima.security import check_exposure, load_curve, make_keys
from ima.wiring import Node, bypasses

SCOOTER = Path(load_robot("scooter").file)


@pytest.mark.parametrize(
    ("params", "key"),
    [
        ("timeout: 1000000", "agents.drive.params.timeout"),
        ("sensor_timeout: 1000000", "agents.drive.params.sensor_timeout"),
        ("stop_distance: 0", "agents.drive.params.stop_distance"),
        ("stop_distance: 50", "agents.drive.params.stop_distance"),
        ("timeout: 0.02", "agents.drive.params.timeout"),  # not longer than one tick
    ],
)
def test_a_drive_setting_out_of_its_bounds_is_refused_where_it_was_written(
    params: str, key: str
) -> None:
    with pytest.raises(ImaError) as err:
        load_graph(f"agents:\n  drive:\n    kind: drive\n    params:\n      {params}\n")
    assert err.value.key == key and err.value.line in (4, 5)


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("cmd_timeout: 0.5 ", "cmd_timeout: 1000000 ", "base.cmd_timeout"),
        ("max_v: 0.5 ", "max_v: 100 ", "base.max_v"),
        ("range_min: 0.5\n", "range_min: 10.0\n", "sensors.sonar.range_max"),
        ("mount: {x: 0.30, z: 0.45}", "mount: {x: 100000, z: 0.45}", "sensors.laser.mount.x"),
        ("range_max: 8.0\n", "range_max: 1e30\n", "sensors.laser.range_max"),
    ],
    ids=["cmd-timeout", "max-v", "sonar-range-min-equals-max", "laser-100-km-away", "range"],
)
def test_a_robot_description_out_of_physical_bounds_is_refused_with_line_and_key(
    tmp_path: Path, old: str, new: str, key: str
) -> None:
    text = SCOOTER.read_text()
    assert old in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace(old, new, 1))
    with pytest.raises(ImaError) as err:
        load_robot(bad)
    assert err.value.file == str(bad) and err.value.key == key
    line = next(i for i, s in enumerate(bad.read_text().splitlines(), 1) if new.strip() in s)
    assert err.value.line is not None and abs(err.value.line - line) <= 1


def _graph(cmd_from: str, extra: dict[str, object] | None = None) -> dict[str, object]:
    agents: dict[str, object] = {
        "sim": {"kind": "simulator", "rate": 30, "params": {"world": "fgh3", "camera": False},
                "inputs": {"cmd": cmd_from}},
        "drive": {"kind": "drive", "rate": 20, "params": {"layers": ["auto"]},
                  "inputs": {"laser": "sim/laser", "sonar": "sim/sonar", "auto": "cruise/cmd"}},
        "cruise": {"kind": "agents.behavior.cruise:CruiseAgent", "params": {"v": 0.3}},
    }  # fmt: skip
    return {"clock": "sim", "clock_owner": "sim", "agents": agents, **(extra or {})}


def test_a_base_fed_by_the_drive_is_accepted() -> None:
    Graph.from_dict(_graph("drive/cmd"))


def test_a_base_fed_past_the_drive_is_refused_unless_the_graph_says_unsafe_wiring() -> None:
    with pytest.raises(ImaError, match=r"unsafe wiring.*'cruise' reaches the command input"):
        Graph.from_dict(_graph("cruise/cmd"))
    g = Graph.from_dict(_graph("cruise/cmd", {"unsafe_wiring": True}))
    assert g.unsafe_wiring and Graph.from_dict(g.to_dict()).unsafe_wiring


def test_a_drive_fed_its_own_output_is_refused() -> None:
    d = _graph("drive/cmd")
    d["agents"]["drive"]["inputs"]["auto"] = "drive/cmd"  # type: ignore[index]
    with pytest.raises(ImaError, match="fed its own output"):
        Graph.from_dict(d)


def test_a_relay_between_the_drive_and_the_base_is_safe_but_a_mux_with_a_joystick_is_not() -> None:
    def nodes(relay: dict[str, str]) -> dict[str, Node]:
        return {
            "sim": Node({"cmd": "relay"}, base_input="cmd"),
            "relay": Node(relay),
            "drive": Node({"laser": "sim", "auto": "seq"}, gate=True, gate_output="cmd",
                          feeds={"laser": "laser", "auto": "cmd"}),
            "seq": Node({"features": "sim"}),
            "joystick": Node({}),
        }  # fmt: skip

    assert bypasses(nodes({"in": "drive"})) == []
    found = bypasses(nodes({"a": "drive", "b": "joystick"}))
    assert len(found) == 1 and "'joystick' reaches" in found[0]
    loop = nodes({"in": "drive"})
    loop["drive"] = Node({"auto": "relay"}, gate=True, gate_output="cmd", feeds={"auto": "out"})
    loop["relay"] = Node({"in": "drive"}, feeds={"in": "cmd"})
    assert any("fed its own output" in f for f in bypasses(loop))


def test_loopback_tcp_without_curve_is_refused_unless_insecure() -> None:
    g = Graph.from_dict({"transport": "tcp", "agents": {"a": {"kind": "talker"}}})
    with pytest.raises(ImaError, match=r"over TCP on 127\.0\.0\.1 without authentication"):
        check_exposure(g)
    ok = Graph.from_dict(
        {"transport": "tcp", "insecure": True, "agents": {"a": {"kind": "talker"}}}
    )
    check_exposure(ok, warn=False)


def test_ima_keys_writes_the_secret_0600_from_its_first_byte_whatever_the_umask(
    tmp_path: Path,
) -> None:
    old = os.umask(0)
    try:
        public, secret = make_keys(tmp_path / "keys", "robot")
    finally:
        os.umask(old)
    assert stat.S_IMODE(secret.stat().st_mode) == 0o600
    assert stat.S_IMODE(public.stat().st_mode) == 0o644
    import zmq.auth

    pub, sec = zmq.auth.load_certificate(str(secret))
    assert sec is not None and zmq.auth.load_certificate(str(public))[0] == pub


def test_ima_keys_on_a_device_file_is_a_clear_error() -> None:
    with pytest.raises(ImaError, match="is not a directory"):
        make_keys(Path("/dev/null"), "robot")


def test_a_world_readable_secret_key_is_refused_at_launch(tmp_path: Path) -> None:
    _, secret = make_keys(tmp_path, "ima")
    secret.chmod(0o644)
    g = Graph.from_dict(
        {"transport": "tcp", "security": {"keys": str(tmp_path)},
         "agents": {"a": {"kind": "talker"}}}
    )  # fmt: skip
    with pytest.raises(ImaError, match="readable by other users"):
        load_curve(g, None)
    secret.chmod(0o600)
    assert load_curve(g, None) is not None


def test_a_graph_sets_its_start_timeout_and_keeps_it_through_its_plain_form() -> None:
    g = Graph.from_dict({"start_timeout": 240, "agents": {"a": {"kind": "talker"}}})
    assert g.start_timeout == 240.0 and Graph.from_dict(g.to_dict()).start_timeout == 240.0
    with pytest.raises(ImaError) as err:
        load_graph("start_timeout: -1\nagents:\n  a:\n    kind: talker\n")
    assert err.value.key == "start_timeout" and err.value.line == 1


def test_the_repeat_graphs_ima_run_builds_on_restart_every_agent_but_the_simulator() -> None:
    from ima.graph import builtin_graphs

    for name in ("sim-repeat", "zenoh-repeat"):
        g = load_graph(builtin_graphs()[name])
        policies = {n: s.restart.policy for n, s in g.agents.items()}
        assert {n for n, p in policies.items() if p != "on-failure"} <= {"simulator"}, policies
        assert "drive" in policies and policies["drive"] == "on-failure"
