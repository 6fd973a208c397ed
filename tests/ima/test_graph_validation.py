"""Every way a graph file can be wrong gives one error naming the file, the line and the key."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from ima.cli import main
from ima.errors import ImaError
from ima.graph import Graph, load_graph

GOOD = """\
graph: demo
clock: sim
clock_owner: walker
lockstep: true
agents:
  walker:
    kind: agents.examples:Walker
    rate: 20
    params: {seed: 3}
    inputs: {cmd: follower/cmd}
  follower:
    kind: agents.examples:Follower
    params:
      target: 2.0
    inputs:
      pose: {from: walker/pose, policy: queue, depth: 5}
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "graph.yaml"
    path.write_text(textwrap.dedent(text))
    return path


def error_of(tmp_path: Path, text: str) -> ImaError:
    path = write(tmp_path, text)
    with pytest.raises(ImaError) as info:
        load_graph(path)
    return info.value


def test_a_good_graph_loads_with_its_order_rates_and_connections(tmp_path: Path) -> None:
    g = load_graph(write(tmp_path, GOOD))
    assert g.order == ["walker", "follower"]
    assert g.agents["walker"].rate == 20.0
    assert g.agents["walker"].params.seed == 3
    assert g.agents["follower"].rate == 10.0  # the Params default
    conn = g.agents["follower"].inputs["pose"]
    assert (conn.address, conn.policy, conn.depth) == ("walker/pose", "queue", 5)
    assert g.agents["walker"].inputs["cmd"].policy == "latest"


def test_overrides_set_params_and_rate(tmp_path: Path) -> None:
    g = load_graph(write(tmp_path, GOOD), overrides={"follower": {"target": 5, "rate": 4}})
    assert g.agents["follower"].params.target == 5.0
    assert g.agents["follower"].rate == 4.0
    with pytest.raises(ImaError, match="unknown agent 'nobody'"):
        load_graph(write(tmp_path, GOOD), overrides={"nobody": {"x": 1}})


def test_a_dict_gives_the_same_graph_and_the_same_checks(tmp_path: Path) -> None:
    g = load_graph(write(tmp_path, GOOD))
    again = Graph.from_dict(g.to_dict())
    assert again.to_dict() == g.to_dict()
    data = g.to_dict()
    data["agents"]["follower"]["params"]["gain"] = "fast"
    with pytest.raises(ImaError) as info:
        Graph.from_dict(data)
    assert info.value.key == "agents.follower.params.gain"
    assert info.value.line is None


@pytest.mark.parametrize(
    ("text", "line", "key", "words"),
    [
        (GOOD.replace("agents.examples:Follower", "no_such_kind"), 12, "agents.follower.kind",
         "unknown agent kind 'no_such_kind'"),
        (GOOD.replace("agents.examples:Follower", "agents.examples:Nothing"), 12,
         "agents.follower.kind", "has no 'Nothing'"),
        (GOOD.replace("from: walker/pose", "from: ghost/pose"), 16, "agents.follower.inputs.pose",
         "unknown agent 'ghost'"),
        (GOOD.replace("from: walker/pose", "from: walker/speed"), 16,
         "agents.follower.inputs.pose", "no output 'speed'"),
        (GOOD.replace("cmd: follower/cmd", "steer: follower/cmd"), 10,
         "agents.walker.inputs.steer", "no input 'steer'"),
        (GOOD.replace("from: walker/pose", "from: walker/clock"), 16,
         "agents.follower.inputs.pose", "type mismatch"),
        (GOOD + "  walker:\n    kind: agents.examples:Walker\n", 17, "agents.walker",
         "duplicate key"),
        (GOOD.replace("target: 2.0", "target: far"), 14, "agents.follower.params.target",
         "must be a valid number, got 'far'"),
        (GOOD.replace("target: 2.0", "targte: 2.0"), 14, "agents.follower.params.targte",
         "unknown key 'targte' (known here: gain, rate, target)"),
        (GOOD.replace("{seed: 3}", "{seed: 3.5}"), 9, "agents.walker.params.seed",
         "must be a valid integer, got 3.5"),
        (GOOD.replace("rate: 20", "rate: -1"), 8, "agents.walker.rate", "must be greater than 0"),
        (GOOD.replace("{seed: 3}", "{seed: 3, rate: 5}"), 8, "agents.walker.rate", "disagree"),
        (GOOD.replace("policy: queue", "policy: newest"), 16,
         "agents.follower.inputs.pose.policy", "'latest' or 'queue'"),
        (GOOD.replace("clock_owner: walker", "clock_owner: follower"), 3, "clock_owner",
         "output 'clock'"),
        (GOOD.replace("lockstep: true", "lockstep: true\ncolour: red"), 5, "colour",
         "unknown key"),
        (GOOD.replace("    params: {seed: 3}\n", "    params: {seed: 3}\n    restart: sometimes\n"),
         10, "agents.walker.restart", "'never', 'on-failure' or 'always'"),
    ],
)  # fmt: skip
def test_each_mistake_names_file_line_and_key(
    tmp_path: Path, text: str, line: int, key: str, words: str
) -> None:
    err = error_of(tmp_path, text)
    assert words in err.what
    assert err.file == str(tmp_path / "graph.yaml")
    assert err.line == line
    assert err.key == key
    assert f"graph.yaml:{line}" in str(err)


def test_malformed_yaml_names_the_line(tmp_path: Path) -> None:
    err = error_of(tmp_path, "agents:\n  a: {kind: x\n  b: [\n")
    assert "malformed YAML" in err.what
    assert err.line is not None and err.line >= 2


def test_a_required_input_must_be_connected(tmp_path: Path) -> None:
    unconnected = GOOD.replace("      pose: {from: walker/pose, policy: queue, depth: 5}\n", "")
    err = error_of(tmp_path, unconnected)
    assert "required input 'pose'" in err.what
    assert err.key == "agents.follower"


def test_nothing_in_the_file_is_executed(tmp_path: Path) -> None:
    err = error_of(tmp_path, "agents: !!python/object/apply:os.system ['true']\n")
    assert "tag 'tag:yaml.org,2002:python/object/apply:os.system' is not allowed" in err.what
    assert err.line == 1
    err = error_of(tmp_path, "agents:\n  a: {kind: !!python/name:os.system x}\n")
    assert "python/name:os.system' is not allowed" in err.what and err.line == 2


def test_ima_prints_the_error_without_traceback_and_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write(tmp_path, GOOD.replace("agents.examples:Follower", "no_such_kind"))
    assert main(["launch", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}:12, key 'agents.follower.kind': unknown agent kind")
    assert "Traceback" not in err


def test_the_console_script_exits_2(tmp_path: Path) -> None:
    path = write(tmp_path, GOOD.replace("target: 2.0", "target: far"))
    ima = Path(sys.executable).with_name("ima")
    done = subprocess.run([str(ima), "launch", str(path)], capture_output=True, text=True)
    assert done.returncode == 2
    assert "graph.yaml:14" in done.stderr and "Traceback" not in done.stderr


def test_bad_set_option_is_a_user_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, GOOD)
    assert main(["launch", str(path), "--set", "follower=3"]) == 2
    assert "agent.param=value" in capsys.readouterr().err


@pytest.mark.parametrize("grace", ["0", "-1", "soon"])
def test_a_bad_grace_names_its_key(tmp_path: Path, grace: str) -> None:
    text = f"agents:\n  t:\n    kind: agents.examples:Talker\n    grace: {grace}\n"
    err = error_of(tmp_path, text)
    assert err.key == "agents.t.grace" and err.line == 4


def test_grace_and_hosts_survive_the_round_trip_to_the_workers(tmp_path: Path) -> None:
    g = Graph.from_dict({
        "hosts": {"robot": {"address": "127.0.0.1", "port": 7600}},
        "security": {"keys": str(tmp_path), "clients": ["robot"]},
        "agents": {
            "t": {"kind": "agents.examples:Talker", "host": "robot", "grace": 7.5},
            "u": {"kind": "agents.examples:Talker", "host": "robot"},
        },
    })  # fmt: skip
    assert (g.agents["t"].grace, g.agents["u"].grace) == (7.5, 3.0)
    again = Graph.from_dict(g.to_dict())
    assert again.agents["t"].grace == 7.5 and again.agents["t"].host == "robot"
    assert again.security == g.security and again.hosts == g.hosts


def test_an_unknown_robot_in_an_agents_params_names_the_graph_file_and_line(
    tmp_path: Path,
) -> None:
    text = """\
        graph: g
        agents:
          drive:
            kind: drive
            params:
              robot: ${HOME}
              layers: [auto]
        """
    err = error_of(tmp_path, text)
    assert "no built-in robot '${HOME}'" in err.what and err.hint and "turtlebot3" in err.hint
    assert err.file == str(tmp_path / "graph.yaml")
    assert err.key == "agents.drive.params" and err.line == 5
