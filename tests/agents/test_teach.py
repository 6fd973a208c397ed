"""``ima teach``: five scripted trials of fgh3 route 1 reach the target and differ; bad input."""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

import numpy as np
import pytest

from commands.teach import TeachPlan, start_pose, teach, trial_graph
from ima.cli import main
from ima.errors import ImaError
from ima.recording import read_recording
from sequencer.learn.dataset import load_trials
from sims.world_file import load_world

pytestmark = pytest.mark.slow  # the module's fixture alone takes seconds


@pytest.fixture(scope="module")
def five(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list, str]:
    out = tmp_path_factory.mktemp("route1")
    stream = io.StringIO()
    results = teach(TeachPlan(trials=5, out=out, seed=10), stream)
    return out, results, stream.getvalue()


def test_five_scripted_trials_of_route1_reach_the_target(five) -> None:
    out, results, text = five
    target = np.array(load_world("fgh3").routes["route1"].target)
    assert [r.outcome for r in results] == ["reached"] * 5
    assert "5/5 trial(s) reached the target" in text
    for r in results:
        rec = read_recording(r.path)
        assert rec.complete and rec.gaps == []
        final = rec.messages["/pose"][-1]
        assert math.hypot(final.x - target[0], final.y - target[1]) < 0.5
        assert r.distance_to_target == pytest.approx(
            math.hypot(final.x - target[0], final.y - target[1]), abs=1e-9
        )
        assert 30.0 < r.duration < 150.0
        assert rec.metadata["seed"] == r.seed and rec.metadata["operator"] == "careful"
        assert rec.metadata["operator_habits"]["seed"] == r.seed
        last_cmd = rec.messages["/cmd"][-1]
        assert last_cmd.v == 0.0 and last_cmd.omega == 0.0  # the trial ends stopped
    summary = json.loads((out / "teach.json").read_text())
    assert [t["seed"] for t in summary["trials"]] == [10, 11, 12, 13, 14]


def test_the_trials_are_essentially_the_same_yet_not_identical(five) -> None:
    out, results, _ = five
    trials = load_trials(out, frames=False)
    assert len(trials) == 5
    paths = [t.signals["pose"][:, :2] for t in trials]
    starts = np.array([r.start for r in results])
    assert len({tuple(s) for s in starts.round(6)}) == 5  # five different start poses
    assert np.all(np.abs(starts[:, :2] - [8.0, 25.0]).max(axis=1) < 0.25)
    durations = [t.signals["pose"].shape[0] for t in trials]
    assert len(set(durations)) > 1
    for i in range(5):
        for j in range(i + 1, 5):
            a, b = paths[i], paths[j]
            d = np.sqrt(((a[:, None] - b[None]) ** 2).sum(-1))
            apart = d.min(axis=1).max()  # furthest point of one path from the other
            assert 0.03 < apart < 1.0, (i, j, apart)
    # every trial turns left at the corner: heading goes from about pi to about -pi/2
    for t in trials:
        theta = t.signals["pose"][:, 2]
        assert abs(math.remainder(theta[-1] - theta[0] - math.pi / 2, math.tau)) < 0.35


def test_the_reflexes_leave_a_clear_route_alone(five) -> None:
    _, results, _ = five
    rec = read_recording(results[0].path, topics=["/cmd", "/teleop"])
    teleop = {round(m.header.stamp, 6): (m.v, m.omega) for m in rec.messages["/teleop"]}
    drive = np.array([(m.v, m.omega) for m in rec.messages["/cmd"]])
    asked = np.array(list(teleop.values()))
    assert drive[:, 0].max() == pytest.approx(asked[:, 0].max())
    assert set(map(tuple, drive.round(9))) <= set(map(tuple, asked.round(9))) | {(0.0, 0.0)}


def test_a_seed_repeats_the_trial_to_the_bit(tmp_path: Path) -> None:
    a = teach(TeachPlan(trials=1, out=tmp_path / "a", seed=3, camera=False), io.StringIO())
    b = teach(TeachPlan(trials=1, out=tmp_path / "b", seed=3, camera=False), io.StringIO())
    ra, rb = read_recording(a[0].path), read_recording(b[0].path)
    for topic in ("/pose", "/laser", "/cmd", "/dmu"):
        ma, mb = ra.messages[topic], rb.messages[topic]
        assert len(ma) == len(mb) > 10
        for x, y in zip(ma, mb, strict=True):
            assert x.header.stamp == y.header.stamp
            if topic == "/laser":
                assert np.array_equal(x.ranges, y.ranges)
            elif topic == "/pose":
                assert (x.x, x.y, x.theta) == (y.x, y.y, y.theta)


def test_start_perturbation_is_small_seeded_and_differs_by_seed() -> None:
    route = load_world("fgh3").routes["route1"]
    poses = np.array([start_pose(route, s, (0.05, 0.035)) for s in range(200)])
    assert start_pose(route, 7, (0.05, 0.035)) == start_pose(route, 7, (0.05, 0.035))
    assert np.std(poses[:, 0]) == pytest.approx(0.05, rel=0.2)
    assert np.std(poses[:, 1]) == pytest.approx(0.05, rel=0.2)
    assert np.std(poses[:, 2]) == pytest.approx(0.035, rel=0.2)
    assert np.allclose(poses.mean(axis=0), route.start, atol=0.02)
    assert start_pose(route, 0, (0.0, 0.0)) == pytest.approx(route.start)


def test_the_trial_graph_carries_the_trial_into_every_agent(tmp_path: Path) -> None:
    world = load_world("fgh3")
    plan = TeachPlan(out=tmp_path, seed=5, lighting="evening")
    graph, meta = trial_graph(plan, world, world.routes["route1"], 2)
    sim, rec, op = (graph.agents[n].params for n in ("simulator", "recorder", "operator"))
    assert sim.seed == op.seed == rec.seed == 7
    assert sim.lighting == rec.lighting == "evening"
    assert list(sim.start) == meta["start"] and rec.trial == 2
    assert rec.path == str(tmp_path / "trial_002.mcap")
    assert sim.rates["laser"] == 3.0 and sim.rates["pose"] == 10.0
    assert op.time_limit == pytest.approx(meta["time_limit"]) and op.time_limit > 60


def test_a_trial_that_cannot_reach_the_target_is_reported_timed_out(tmp_path: Path) -> None:
    results = teach(TeachPlan(trials=1, out=tmp_path, time_limit=8.0, camera=False), io.StringIO())
    assert results[0].outcome == "timed out" and not results[0].reached
    assert results[0].duration < 15.0
    assert read_recording(results[0].path).complete


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--route", "route99"], "no route 'route99'"),
        (["--operator", "sleepy"], "unknown operator style 'sleepy'"),
        (["--world", "atlantis"], "no built-in world 'atlantis'"),
        (["--lighting", "disco"], "no lighting 'disco'"),
        (["--trials", "0"], "at least one trial"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    code = main(["teach", "--out", str(tmp_path / "x"), "--trials", "1", *args])
    err = capsys.readouterr().err
    assert code == 2 and message in err and "Traceback" not in err


def test_existing_recordings_are_not_overwritten_silently(tmp_path: Path) -> None:
    (tmp_path / "trial_000.mcap").write_bytes(b"keep me")
    with pytest.raises(ImaError, match="already in the folder"):
        teach(TeachPlan(trials=1, out=tmp_path), io.StringIO())
    assert (tmp_path / "trial_000.mcap").read_bytes() == b"keep me"
