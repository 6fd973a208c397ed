"""Evaluation harness and baselines: starts, metrics, the mean path, and closed-loop runs."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from exemplar_fixture import START, route1_exemplar
from hypothesis import given
from hypothesis import strategies as st

from agents.sequence.odometry_repeat import laid_path
from behaviors.baselines import pure_pursuit, replay_command
from commands.harness.evaluation import (
    StartNoise,
    distance_to_path,
    draw_starts,
    evaluate,
    plan_evaluation,
    plot_trajectories,
    start_poses,
)
from ima.errors import ImaError
from sequencer.learn.demonstration import (
    compose,
    exemplar_path,
    read_exemplar,
    relative,
    write_exemplar,
)
from sequencer.learn.trial import Trial

finite = st.floats(-50, 50, allow_nan=False)


@given(finite, finite, st.floats(-4, 4), finite, finite, st.floats(-4, 4))
def test_relative_and_compose_are_inverse(x0, y0, t0, x, y, t):
    rel = relative((x0, y0, t0), np.array([[x, y, t]]))
    back = compose((x0, y0, t0), rel)
    assert np.allclose(back, [[x, y, t]], atol=1e-9)
    assert math.hypot(*rel[0, :2]) == pytest.approx(math.hypot(x - x0, y - y0), abs=1e-9)


def test_relative_known_answer():
    # facing +y from (1, 1): the point (1, 3) is 2 m straight ahead, (0, 1) 1 m to the right
    rel = relative((1.0, 1.0, math.pi / 2), np.array([[1.0, 3.0, 0.0], [0.0, 1.0, 0.0]]))
    assert np.allclose(rel[:, :2], [[2.0, 0.0], [0.0, 1.0]], atol=1e-12)


def test_distance_to_path_is_the_perpendicular_or_the_end():
    path = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 5.0]])
    pts = np.array([[5.0, 2.0], [12.0, 3.0], [-3.0, 4.0], [10.0, 5.0]])
    assert np.allclose(distance_to_path(pts, path), [2.0, 2.0, 5.0, 0.0])


def test_starts_lie_on_the_first_episode_within_the_fraction_and_heading_error():
    ex = route1_exemplar()
    noise = StartNoise(max_fraction=0.6, heading_deg=12.0, lateral=0.0)
    starts = start_poses(ex.path, ex.episode(0), 50, 3, noise)
    assert starts == start_poses(ex.path, ex.episode(0), 50, 3, noise)  # seeded
    assert starts != start_poses(ex.path, ex.episode(0), 50, 4, noise)
    xs = np.array([s[0] for s in starts])
    ys = np.array([s[1] for s in starts])
    headings = np.array([s[2] for s in starts])
    leg = float(np.hypot(*(ex.path[ex.episode(0)][-1, :2] - ex.path[0, :2])))
    assert np.allclose(ys, 25.0, atol=1e-6)  # the first leg runs along y = 25, west
    assert np.all(xs <= 8.0 + 1e-9) and np.all(xs >= 8.0 - 0.6 * leg - 1e-9)
    assert xs.max() - xs.min() > 0.4 * leg  # spread over the stretch, not bunched
    err = np.degrees(np.angle(np.exp(1j * (headings - math.pi))))
    assert np.all(np.abs(err) <= 12.0 + 1e-9) and np.abs(err).max() > 8.0


def test_replay_command_holds_each_row_for_one_period():
    motor = np.array([[0.1, 0.0], [0.2, 0.5], [0.3, -0.5]])
    assert replay_command(motor, 0.5, 0.0) == (0.1, 0.0)
    assert replay_command(motor, 0.5, 0.49) == (0.1, 0.0)
    assert replay_command(motor, 0.5, 0.5) == (0.2, 0.5)
    assert replay_command(motor, 0.5, 1.4) == (0.3, -0.5)
    assert replay_command(motor, 0.5, 1.5) is None


def test_pure_pursuit_steers_back_onto_a_straight_path_and_stops_at_its_end():
    path = np.column_stack([np.linspace(0, 10, 101), np.zeros(101), np.zeros(101)])
    speeds = np.full(101, 0.4)
    v, omega, k, done = pure_pursuit((2.0, 0.5, 0.0), path, speeds, 0)
    assert v == pytest.approx(0.4) and omega < 0 and not done  # left of the path: turn right
    assert k == 20
    v, omega, k, done = pure_pursuit((2.0, -0.5, 0.0), path, speeds, 0)
    assert omega > 0
    # curvature 2 y / L^2 with the look-ahead point 1 m along the path from the nearest point
    expected = 0.4 * 2 * 0.5 / (1.0**2 + 0.5**2)
    assert omega == pytest.approx(expected, rel=1e-6)
    assert pure_pursuit((9.9, 0.05, 0.0), path, speeds, 90)[3]


def _fake_result(offsets: list[float]) -> SimpleNamespace:
    """Two trials driving the same 2-episode L-shaped path, shifted sideways by ``offsets``."""
    trials, eps = {}, {}
    for i, dy in enumerate(offsets):
        n1, n2 = 10 + 2 * i, 6 + i  # different lengths: time normalisation must match them up
        leg1 = np.column_stack([np.linspace(0, 9, n1), np.full(n1, dy), np.zeros(n1)])
        leg2 = np.column_stack(
            [np.full(n2, 10.0), dy + np.linspace(0, 5, n2), np.full(n2, math.pi / 2)]
        )
        pose = np.vstack([leg1, leg2])
        odom = pose - pose[0] * [1, 1, 0]  # odometry put down at the start, aligned
        name = f"t{i}"
        trials[name] = Trial(
            name,
            1 / 3,
            {"cmd": np.zeros((len(pose), 2)), "pose": pose, "odom": odom},
            metadata={"world": "w", "route": "r", "route_start": [0.0, 0.0, 0.0]},
        )
        eps[name] = [(0, n1), (n1, n1 + n2)]
    lengths = (11, 7)
    return SimpleNamespace(
        trials=trials,
        alignment=SimpleNamespace(episodes=eps),
        normalised=SimpleNamespace(lengths=lengths, offsets=np.array([0, 11])),
        exemplar=SimpleNamespace(motor=np.full((18, 2), 0.3)),
    )


def test_exemplar_path_is_the_mean_of_the_time_normalised_poses(tmp_path):
    ex = exemplar_path(_fake_result([-0.2, 0.2]))  # type: ignore[arg-type]
    assert ex.path.shape == (18, 3) and ex.offsets == (0, 11)
    assert np.allclose(ex.path[:11, 1], 0.0)  # mean of -0.2 and +0.2
    assert np.allclose(ex.path[:11, 0], np.linspace(0, 9, 11))
    assert np.allclose(ex.path[11:, 0], 10.0) and np.allclose(ex.path[11:, 2], math.pi / 2)
    assert np.allclose(ex.path_odom[0], 0.0)
    assert np.allclose(ex.path_odom[-1, :2], [10.0, 5.0])
    back = read_exemplar(write_exemplar(tmp_path, ex))
    assert np.array_equal(back.path, ex.path) and back.offsets == ex.offsets
    assert back.route_start == (0.0, 0.0, 0.0)
    moved = ex.in_world((5.0, 5.0, math.pi / 2))  # the same route on another floor
    assert np.allclose(moved[-1, :2], [0.0, 15.0])


def test_missing_or_damaged_exemplar_names_the_file(tmp_path):
    with pytest.raises(ImaError, match=r"exemplar\.npz"):
        read_exemplar(tmp_path)
    (tmp_path / "exemplar.npz").write_bytes(b"not a zip")
    with pytest.raises(ImaError, match="damaged"):
        read_exemplar(tmp_path)


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    folder = tmp_path_factory.mktemp("model")
    write_exemplar(folder, route1_exemplar())
    return folder / "fsm.yaml"  # baselines need only the exemplar beside it


@pytest.mark.slow
def test_replay_from_the_taught_start_follows_the_path_and_fails_from_elsewhere(model):
    exact = StartNoise(0.0, 0.0, 0.0)
    r = evaluate("fgh3", "route1", model, trials=2, policy="replay", start_noise=exact)
    assert [t.start for t in r.trials] == [START, START]
    assert r.successes == 2 and r.summary()["collisions"] == 0
    # the motor schema beneath bends the path a little where the turn passes near a wall
    assert max(t.deviation_mean for t in r.trials) < 0.25
    assert all(t.report == "replay finished" for t in r.trials)
    moved = evaluate("fgh3", "route1", model, trials=4, policy="replay", seed=5)
    far = [t for t in moved.trials if 8.0 - t.start[0] > 2.0]
    assert far  # open loop: a start 2 m or more along the leg overshoots the turn
    assert all(not t.success and t.final_error > 1.5 for t in far)  # the field keeps it off
    assert max(t.final_error for t in far) > 5.0  # the walls, not on the route


@pytest.mark.slow
def test_odometry_repeat_reaches_the_target_from_the_taught_start(model, tmp_path):
    exact = StartNoise(0.0, 0.0, 0.0)
    r = evaluate(
        "fgh3", "route1", model, trials=1, policy="odometry", start_noise=exact, oracle_start=True
    )
    assert r.policy == "odometry-oracle"
    t = r.trials[0]
    assert t.success and t.report == "path followed" and t.final_error < 1.0
    assert t.deviation_mean < 0.3
    png = plot_trajectories([r], tmp_path / "fig.png")
    assert png.stat().st_size > 10_000


def test_bad_arguments_are_user_errors(model):
    with pytest.raises(ImaError, match="policy"):
        evaluate("fgh3", "route1", model, policy="teleport")
    with pytest.raises(ImaError, match="route"):
        evaluate("fgh3", "route9", model, policy="replay")
    with pytest.raises(ImaError, match="slip"):
        evaluate("fgh3", "route1", model, policy="replay", slip=0.7)
    with pytest.raises(ImaError, match="lighting"):
        evaluate("fgh3", "route1", model, policy="replay", lighting="disco")
    with pytest.raises(ImaError, match="oracle"):
        evaluate("fgh3", "route1", model, policy="replay", oracle_start=True)


def test_the_thesis_starts_are_drawn_as_before_and_anywhere_starts_cover_every_state():
    ex = route1_exemplar()
    noise = StartNoise()
    old = start_poses(ex.path, ex.episode(0), 20, 7, noise)
    drawn = draw_starts(ex.path, ex.offsets, 20, 7, noise)
    assert [s.pose for s in drawn] == old
    assert {s.episode for s in drawn} == {0}
    anywhere = StartNoise(0.9, 12.0, 0.2, min_fraction=-0.3, states=None)
    starts = draw_starts(ex.path, ex.offsets, 60, 7, anywhere)
    assert {s.episode for s in starts} == {0, 1, 2}
    behind = [s for s in starts if s.episode == 0 and s.fraction < 0]
    assert behind and all(s.pose[0] > START[0] for s in behind)  # east of the taught start
    assert all(abs(s.pose[1] - 25.0) < 0.7 for s in behind)  # on the line of the first leg
    for s in starts:
        # what the oracle is told puts it exactly where the start is
        back = compose(ex.path[s.row], np.asarray([s.offset]))[0]
        assert np.allclose(back[:2], s.pose[:2], atol=1e-9)
        assert math.remainder(back[2] - s.pose[2], 2 * math.pi) == pytest.approx(0, abs=1e-9)
        assert abs(s.offset[0]) < 0.5 or s.fraction < 0  # the nearest row, unless behind it


def test_the_path_is_laid_where_the_robot_is_found():
    ex = route1_exemplar()
    row = ex.row(0, 0.5)
    assert row == ex.offsets[0] + round(0.5 * (ex.offsets[1] - ex.offsets[0]))
    odom = (3.0, -1.0, 0.4)
    laid = laid_path(ex.path_odom, row, (0.0, 0.2, 0.1), odom)
    # the robot stands 0.2 m left of the laid path's first pose, turned 0.1 rad from it
    rel = relative(laid[0], np.asarray([odom]))[0]
    assert np.allclose(rel, [0.0, 0.2, 0.1], atol=1e-9)
    assert len(laid) == len(ex.path_odom) - row
    seg = np.linalg.norm(np.diff(laid[:, :2], axis=0), axis=1)
    seg0 = np.linalg.norm(np.diff(ex.path_odom[row:, :2], axis=0), axis=1)
    assert np.allclose(seg, seg0)  # the same path, moved


def test_the_plan_draws_every_trial_up_front_and_the_stretch_moves_path_and_starts(model):
    from sims.stretch import route_stretches

    plain = plan_evaluation("fgh3", "route1", model, trials=3, policy="replay")
    longer = plan_evaluation(
        "fgh3", "route1", model, trials=3, policy="replay",
        stretch=route_stretches("fgh3", "route1", 1.3),
    )  # fmt: skip
    assert [s.seed for s in plain.specs] == [0, 1, 2]
    assert plain.specs[0].world == "fgh3" and longer.specs[0].world.endswith(".yaml")
    assert longer.conditions["stretch"] == ["x:1.5:8:1.3", "y:18:23.5:1.3"]
    legs = np.diff(plain.path[[0, ex_corner(plain.path), -1], :2], axis=0)
    legs_long = np.diff(longer.path[[0, ex_corner(longer.path), -1], :2], axis=0)
    assert np.abs(legs_long).sum() > 1.2 * np.abs(legs).sum()
    assert all(b.pose[0] > a.pose[0] for a, b in zip(plain.starts, longer.starts, strict=True))


def ex_corner(path: np.ndarray) -> int:
    return int(np.argmin(np.hypot(path[:, 0] - 0.0, path[:, 1] - path[0, 1])))


@pytest.mark.slow
def test_a_box_put_on_route1_after_teaching_is_passed_and_the_route_completed(route_models):
    fsm = route_models.fsm("route1")
    box = [5.0, 25.3, 0.5, 0.5]  # on the first leg, across the robot's right half
    exact = StartNoise(0.0, 0.0, 0.0)
    r = evaluate(
        "fgh3", "route1", fsm, trials=1, start_noise=exact, sim={"boxes": [box]}, people=False
    )
    t = r.trials[0]
    assert t.success, t.report
    assert t.ending.value == "finished"
    near = np.hypot(t.trajectory[:, 0] - box[0], t.trajectory[:, 1] - box[1]).min()
    assert near > 0.5  # went round it: the body's half width and more from its centre
    passed = t.trajectory[t.trajectory[:, 0] < box[0] - 1.0]
    assert len(passed) and passed[:, 1].max() > 24.0  # and on along the corridor beyond it


@pytest.mark.slow
def test_every_policy_from_the_same_starts_and_distance_alone_fails_a_longer_floor(route_models):
    from sims.stretch import route_stretches

    fsm = route_models.fsm("route1")
    longer = route_stretches("fgh3", "route1", 1.3)
    runs = {
        p: evaluate("fgh3", "route1", fsm, trials=2, policy=p, stretch=longer, people=False)
        for p in ("learned", "distance-chain", "odometry")
    }
    starts = {p: [t.start for t in r.trials] for p, r in runs.items()}
    assert starts["learned"] == starts["distance-chain"] == starts["odometry"]
    assert runs["learned"].successes == 2
    # every leg 30 % longer: the distance chain turns and stops where the taught floor did
    assert runs["distance-chain"].successes == 0
    assert all(t.final_error > 1.5 for t in runs["distance-chain"].trials)
