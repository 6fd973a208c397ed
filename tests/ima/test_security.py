"""Keys, the refusal of unauthenticated graphs beyond loopback, and the private run folder."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest
import zmq
from hypothesis import given
from hypothesis import strategies as st

from ima import run_folder
from ima.cli import main
from ima.errors import ImaError
from ima.graph import Graph
from ima.launcher import Launcher
from ima.security import binds_beyond_loopback, check_exposure, load_curve, make_keys


def graph(**top: object) -> Graph:
    agents = {"talker": {"kind": "agents.examples:Talker", "rate": 20}}
    return Graph.from_dict({"graph": "g", "agents": agents, **top})


def test_ima_keys_makes_a_pair_and_never_overwrites_one(tmp_path: Path, capsys) -> None:
    assert main(["keys", str(tmp_path / "k"), "--name", "robot"]) == 0
    public, secret = tmp_path / "k" / "robot.key", tmp_path / "k" / "robot.key_secret"
    assert public.exists() and secret.exists()
    assert stat.S_IMODE(secret.stat().st_mode) == 0o600
    pub, sec = zmq.auth.load_certificate(str(secret))
    assert len(pub) == 40 and sec is not None and len(sec) == 40  # Z85 of 32 bytes
    assert "secret key" in capsys.readouterr().out
    assert main(["keys", str(tmp_path / "k"), "--name", "robot"]) == 2
    assert "already exists" in capsys.readouterr().err
    assert zmq.auth.load_certificate(str(secret)) == (pub, sec)


@pytest.mark.parametrize("host", ["192.168.1.20", "0.0.0.0", "10.0.0.7"])
def test_a_graph_beyond_loopback_without_curve_is_refused_naming_the_key(host: str) -> None:
    g = graph(transport="tcp", host=host)
    assert binds_beyond_loopback(g) == [host]
    with pytest.raises(ImaError, match="without authentication") as err:
        Launcher(g)
    assert err.value.key == "security" and "ima keys" in str(err.value)


def test_insecure_is_accepted_and_warned_on_stderr_every_time(capsys) -> None:
    g = graph(transport="tcp", host="0.0.0.0", insecure=True)
    for _ in range(2):
        check_exposure(g)
    err = capsys.readouterr().err
    assert err.count("WARNING") == 2 and "insecure: true" in err and "0.0.0.0" in err


@pytest.mark.parametrize("host", ["127.0.0.1", "localhost", "::1"])
def test_loopback_tcp_needs_keys_or_insecure_every_user_of_the_machine_reaches_it(
    host: str,
) -> None:
    g = graph(transport="tcp", host=host)
    assert binds_beyond_loopback(g) == []
    with pytest.raises(ImaError, match="without authentication"):
        check_exposure(g)
    check_exposure(graph(transport="tcp", host=host, insecure=True), warn=False)


def test_a_missing_secret_key_names_the_file_and_the_command(tmp_path: Path) -> None:
    g = graph(security={"keys": str(tmp_path), "key": "robot"})
    with pytest.raises(ImaError, match="no secret key 'robot'") as err:
        load_curve(g, None)
    assert f"ima keys {tmp_path} --name robot" in str(err.value)


def test_allowed_clients_are_the_named_public_keys(tmp_path: Path) -> None:
    make_keys(tmp_path, "robot")
    make_keys(tmp_path, "laptop")
    make_keys(tmp_path, "stranger")
    g = graph(security={"keys": str(tmp_path), "key": "robot", "clients": ["laptop"]})
    curve = load_curve(g, None)
    assert curve is not None
    keys = {n: zmq.auth.load_certificate(str(tmp_path / f"{n}.key"))[0] for n in
            ("robot", "laptop", "stranger")}  # fmt: skip
    assert curve.allowed == {keys["robot"], keys["laptop"]}
    with pytest.raises(ImaError, match="no public key 'ghost'"):
        load_curve(graph(security={"keys": str(tmp_path), "key": "robot", "clients": ["ghost"]}),
                   None)  # fmt: skip


@given(st.tuples(st.text(max_size=6), st.sampled_from(["/", "."]), st.text(max_size=6)))
def test_a_key_name_that_is_a_path_is_refused(parts: tuple[str, str, str]) -> None:
    head, mark, tail = parts
    name = mark + tail if mark == "." else head + mark + tail
    with pytest.raises(ImaError, match="bad key name"):
        make_keys(Path("/nonexistent"), name)


def test_the_run_folder_is_private_and_holds_the_ipc_endpoints() -> None:
    launcher = Launcher(graph())
    try:
        assert stat.S_IMODE(launcher.run_dir.stat().st_mode) == 0o700
        assert all(e.startswith(f"ipc://{launcher.run_dir}/") for e in launcher.ends.values()), (
            launcher.ends
        )
        owner = (launcher.run_dir / "owner").read_text().split()
        assert int(owner[0]) == os.getpid()
    finally:
        launcher.ctx.destroy(linger=0)
        import shutil

        shutil.rmtree(launcher.run_dir)


def test_only_the_folders_of_dead_launchers_are_removed(tmp_path: Path) -> None:
    mine = run_folder.make(tmp_path)
    dead = run_folder.make(tmp_path)
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    (dead / "owner").write_text(f"{gone.pid} 1\n")
    reused = run_folder.make(tmp_path)  # a live PID with another start time: PID reused
    (reused / "owner").write_text(f"{os.getpid()} 1\n")
    foreign = tmp_path / "ima-run-foreign"
    foreign.mkdir()  # no owner file: not a launcher's, left alone
    removed = run_folder.remove_stale(tmp_path)
    assert sorted(removed) == sorted([dead, reused])
    assert mine.exists() and foreign.exists() and not dead.exists() and not reused.exists()


def test_a_graph_on_hosts_names_each_agents_host_and_refuses_lockstep() -> None:
    hosts = {"robot": {"address": "127.0.0.1", "port": 7600}}
    with pytest.raises(ImaError, match="runs on no known host"):
        graph(hosts=hosts)
    with pytest.raises(ImaError, match="lockstep across hosts"):
        Graph.from_dict({
            "clock": "sim", "clock_owner": "walker", "lockstep": True, "hosts": hosts,
            "agents": {"walker": {"kind": "agents.examples:Walker", "rate": 20, "host": "robot"}},
        })  # fmt: skip
    g = Graph.from_dict({"hosts": hosts, "agents": {"talker": {
        "kind": "agents.examples:Talker", "host": "robot", "rate": 5}}})  # fmt: skip
    with pytest.raises(ImaError, match="--as HOST"):
        Launcher(g)
    with pytest.raises(ImaError, match="no such host"):
        Launcher(g, as_host="laptop")
    assert Graph.from_dict(g.to_dict()).hosts == g.hosts
