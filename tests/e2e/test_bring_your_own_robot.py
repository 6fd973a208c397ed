"""Both robots' simulated teaching runs as rosbag2 (written by the rosbags writer), imported,
learned, and, for Scooter, the route repeated from the imported trials."""

from __future__ import annotations

import io
import warnings
from pathlib import Path

import pytest

from commands.harness.evaluation import evaluate
from commands.teach import TeachPlan, teach
from ima.recording.importer import import_recording
from ima.robot import load_robot
from sequencer.learn.dataset import load_trials
from sequencer.learn.model import write_model
from sequencer.learn.pipeline import learn


def _fsm(result):
    chain = result.chain
    return (
        [(n.label, n.behavior) for n in chain.nodes],
        [[(g.feature, g.form, g.direction, round(g.level, 6)) for g in k.guards]
         for k in chain.links],
    )  # fmt: skip


def _taught_and_imported(tmp_path: Path, robot: str, storage: str, trials: int = 3):
    native = tmp_path / "native"
    teach(TeachPlan(robot=robot, trials=trials, out=native, export="rosbag2",
                    export_storage=storage), stream=io.StringIO())  # fmt: skip
    bags = sorted((native / "rosbag2").iterdir())
    assert len(bags) == trials and all((b / "metadata.yaml").is_file() for b in bags)
    imported = tmp_path / "imported"
    for i, bag in enumerate(bags):
        r = import_recording(bag, load_robot(robot), imported / f"trial_{i:03d}.mcap")
        assert r.streams["cmd"].kept > 100 and r.streams["laser"].kept > 10
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return learn(load_trials(native)), learn(load_trials(imported)), imported


@pytest.mark.slow
def test_turtlebot3_bags_learn_the_fsm_of_its_native_recordings(tmp_path):
    native, imported, _ = _taught_and_imported(tmp_path, "turtlebot3", "sqlite3")
    assert _fsm(imported) == _fsm(native)
    assert imported.trials["trial_000"].metadata["sensor_layout"].sonar == 0
    assert "compass" not in imported.names and "laser.front" in imported.names


@pytest.mark.slow
def test_scooter_bags_learn_a_chain_that_repeats_the_route(tmp_path):
    _, imported, _ = _taught_and_imported(tmp_path, "scooter", "mcap")
    model = tmp_path / "model"
    write_model(imported, model, report=False)
    assert [n.label for n in imported.chain.nodes] == ["straight", "left", "straight"]
    result = evaluate("fgh3", "route1", model / "fsm.yaml", trials=3, robot="scooter")
    assert result.successes >= 2
