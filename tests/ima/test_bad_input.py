"""No traceback and no hang for any file or argument: devices and pipes refused by type,
corrupted metadata a clear error, bad CLI values refused by argparse; and a malformed message
is dropped, counted and logged once per input while its agent lives on."""

from __future__ import annotations

import logging
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from agents.environment.features import FeaturesAgent
from ima.config import validate as build_params
from ima.config.yaml import read_text
from ima.errors import ImaError
from ima.messages import Dmu, Header, Image, LaserScan, RangeArray
from ima.recording.schemas import decode_metadata, encode_metadata
from ima.testing import TestPort


@pytest.mark.parametrize("path", ["/dev/zero", "/dev/null", "/tmp"])
def test_a_device_or_a_directory_is_refused_by_type_before_any_read(path: str) -> None:
    with pytest.raises(ImaError, match=r"not a regular file|is a directory"):
        read_text(path, "FSM file")


def test_a_named_pipe_is_refused_without_blocking(tmp_path: Path) -> None:
    fifo = tmp_path / "graph.yaml"
    os.mkfifo(fifo)
    with pytest.raises(ImaError, match="not a regular file"):
        read_text(fifo, "graph file")


def test_one_corrupted_byte_in_a_trials_metadata_is_a_clear_error_naming_the_key() -> None:
    values = encode_metadata({"route": "route1", "conditions": {"people": True, "slip": 0.1}})
    key = next(k for k, v in values.items() if v.startswith("{"))
    values[key] = values[key].replace(":", ";", 1)
    with pytest.raises(ImaError) as err:
        decode_metadata(values, "trial_000.mcap")
    assert err.value.key == key and err.value.file == "trial_000.mcap"
    assert "corrupted" in err.value.what


@pytest.mark.parametrize(
    "argv",
    [["teach", "--seed", "-5"], ["run", "--seed", "x"], ["keys", "/dev/null"]],
    ids=["teach-negative-seed", "run-seed-not-a-number", "keys-on-a-device"],
)
def test_a_bad_argument_is_an_error_message_with_no_traceback(argv: list[str]) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "ima.cli", *argv], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 2
    assert "Traceback" not in done.stderr and "error" in done.stderr


def features() -> tuple[FeaturesAgent, TestPort]:
    port = TestPort()
    agent = FeaturesAgent("features", build_params(FeaturesAgent.Params, {}), port)
    agent.setup()
    return agent, port


@pytest.mark.parametrize(
    ("name", "msg"),
    [
        ("laser", LaserScan(Header(0.1, 0, "sim"), ranges=np.full(90, 3.0))),
        ("laser", LaserScan(Header(0.1, 0, "sim"), ranges=np.full((181, 2), 3.0))),
        ("dmu", Dmu(Header(0.1, 0, "sim"), np.zeros(7))),
        ("camera", Image(Header(0.1, 0, "sim"), "rgb8", np.zeros((120, 160, 4), np.uint8))),
        ("sonar", RangeArray(Header(0.1, 0, "sim"), ranges=np.ones(17), angles=np.ones(3))),
    ],
    ids=["short-laser", "laser-2d", "short-imu", "4-channel-frame", "sonar-lengths"],
)
def test_the_features_agent_drops_a_malformed_message_counts_it_logs_once_and_lives_on(
    name: str, msg: object
) -> None:
    agent, port = features()
    records: list[logging.LogRecord] = []
    handler = logging.Handler()
    handler.emit = records.append  # type: ignore[method-assign]
    agent.log = logging.getLogger(f"features-under-test-{name}")  # whatever logging says
    agent.log.disabled, agent.log.propagate = False, False
    agent.log.setLevel(logging.WARNING)
    agent.log.addHandler(handler)
    for _ in range(3):
        port.deliver(name, msg)  # type: ignore[arg-type]
    assert agent.bad_messages[name] == 3 and name not in agent.latest
    assert sum("malformed" in r.getMessage() for r in records) == 1
    agent.tick()  # nothing good heard: nothing published, and no crash
    assert port.on("features") == []


def test_an_agent_counts_its_producer_starting_again() -> None:
    agent, port = features()
    for seq in (0, 1, 2, 0, 1):  # the producer restarted after seq 2
        port.deliver("dmu", Dmu(Header(0.1 * seq, seq, "sim"), np.zeros(15)))
    assert agent.producer_restarts["dmu"] == 1 and agent.producer_restarts["laser"] == 0
