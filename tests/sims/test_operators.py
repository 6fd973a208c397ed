"""Scripted key-press operators driving a kinematic unicycle along L-shaped routes (the
joystick operator has its own tests, in test_joystick_operator.py)."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ima.errors import ImaError
from sims.operator_styles import OPERATOR_STYLES, get_style
from sims.operators import KeyPress, ScriptedOperator
from sims.simulation import Simulation
from sims.world_file import load_world

DT = 0.1  # s, the control period
STYLES = sorted(n for n, s in OPERATOR_STYLES.items() if s.keyboard)
SEEDS = range(5)
TURN = 0.2  # rad/s: |omega| at or above this is turning, for the segmentation below
SUSTAINED = 1.5  # s: a turn shorter than this is not an episode of its own


def l_route(sign: int = 1) -> tuple[np.ndarray, tuple[float, float]]:
    """Straight 10 m, a 90 degree turn (left for +1, right for -1), straight 8 m."""
    return np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 8.0 * sign]]), (10.0, 8.0 * sign)


@dataclass
class Run:
    op: ScriptedOperator
    path: np.ndarray  # (T, 3) poses, including those after the stop while the base coasts
    cmd: np.ndarray  # (T, 3) t, v, omega as commanded


def drive(
    waypoints: np.ndarray,
    target: tuple[float, float],
    style: str,
    seed: int,
    *,
    lag: float = 0.0,
    slip: float = 0.0,
    t_max: float = 300.0,
) -> Run:
    """Close the loop with a unicycle: optional first-order lag on (v, omega) and wheel slip.

    Slip is a constant drift of the heading rate plus noise, from its own seeded generator, so
    that the operator has something to correct on the straights, as the real base gives them.
    """
    op = ScriptedOperator(waypoints, target, style, seed)
    rng = np.random.default_rng(1000 + seed)
    leg = waypoints[1] - waypoints[0]
    pose = np.array([*waypoints[0], math.atan2(leg[1], leg[0])])
    v_act = w_act = 0.0
    alpha = DT / (lag + DT)
    path, cmd = [pose.copy()], []
    t = 0.0
    for step in range(int(t_max / DT) + 30):
        v, w = op.command(t, pose)
        cmd.append((t, v, w))
        v_act += alpha * (v - v_act)
        w_act += alpha * (w - w_act)
        drift = slip * (1.0 + rng.normal()) if v_act > 0.01 else 0.0
        pose = pose + DT * np.array(
            [v_act * math.cos(pose[2]), v_act * math.sin(pose[2]), w_act + drift]
        )
        path.append(pose.copy())
        t = (step + 1) * DT
        if op.done and abs(v_act) < 1e-3:
            break
    return Run(op, np.array(path), np.array(cmd))


def distance_to_polyline(points: np.ndarray, waypoints: np.ndarray) -> np.ndarray:
    d = np.full(len(points), np.inf)
    for a, b in itertools.pairwise(waypoints):
        ab = b - a
        s = np.clip(((points - a) @ ab) / (ab @ ab), 0.0, 1.0)
        d = np.minimum(d, np.linalg.norm(points - (a + s[:, None] * ab), axis=1))
    return d


def omega_runs(cmd: np.ndarray) -> list[tuple[float, float, float]]:
    """(start, duration, peak signed omega) of every run of one sign of nonzero omega."""
    w = cmd[:, 2]
    runs, i = [], 0
    while i < len(w):
        if w[i] == 0:
            i += 1
            continue
        j = i
        while j < len(w) and w[j] != 0 and np.sign(w[j]) == np.sign(w[i]):
            j += 1
        peak = w[i:j][np.argmax(np.abs(w[i:j]))]
        runs.append((cmd[i, 0], (j - i) * DT, float(peak)))
        i = j
    return runs


def sustained_turns(cmd: np.ndarray) -> list[tuple[float, float, float]]:
    return [r for r in omega_runs(cmd) if abs(r[2]) >= TURN and r[1] >= SUSTAINED]


@pytest.fixture(scope="module")
def runs() -> dict[tuple[str, int, int], Run]:
    """Every style, both turn directions, five seeds, on the test's slipping unicycle."""
    out = {}
    for style in STYLES:
        for sign in (1, -1):
            wp, target = l_route(sign)
            for seed in SEEDS:
                out[style, sign, seed] = drive(wp, target, style, seed, slip=0.01)
    return out


@pytest.mark.parametrize("style", STYLES)
@pytest.mark.parametrize("sign", [1, -1])
def test_every_style_reaches_the_target_and_stops(runs, style, sign):
    _, target = l_route(sign)
    for seed in SEEDS:
        run = runs[style, sign, seed]
        assert run.op.done
        assert run.op.events[-1].key == "stop"
        assert (run.op.events[-1].v, run.op.events[-1].omega) == (0.0, 0.0)
        stopped_at = run.op.events[-1].t
        after = run.cmd[run.cmd[:, 0] >= stopped_at]
        assert np.all(after[:, 1:] == 0.0)
        assert np.hypot(*(run.path[-1, :2] - target)) < 0.5


@pytest.mark.parametrize("style", STYLES)
@pytest.mark.parametrize("sign", [1, -1])
def test_one_sustained_turn_of_the_right_sign_and_small_short_corrections(runs, style, sign):
    for seed in SEEDS:
        run = runs[style, sign, seed]
        turns = sustained_turns(run.cmd)
        assert len(turns) == 1, turns
        start, _, peak = turns[0]
        assert np.sign(peak) == sign
        # The turn is where the corner is: it begins within a couple of metres before it.
        x_at_start = run.path[round(start / DT), 0]
        assert 7.5 < x_at_start < 10.0
        others = [r for r in omega_runs(run.cmd) if r[0] != start]
        assert others, "a person's drive has corrections"
        assert all(abs(r[2]) < TURN and r[1] < SUSTAINED for r in others), others
        # omega is ~0 on the straights: small beside the turn, and zero most of the time
        before = run.cmd[run.cmd[:, 0] < start - 2.0]
        assert np.mean(np.abs(before[:, 2])) < 0.1 * abs(peak)
        assert np.mean(before[:, 2] == 0.0) > 0.5


@pytest.mark.parametrize("style", STYLES)
def test_five_seeds_differ_yet_stay_on_the_route(runs, style):
    wp, _ = l_route(1)
    paths = [runs[style, 1, seed].path[:, :2] for seed in SEEDS]
    for path in paths:
        assert distance_to_polyline(path, wp).max() < 0.5
    # Deviation between trials: each path against the others, point to nearest point.
    spread = [
        np.sqrt(((a[:, None, :] - b[None, ::5, :]) ** 2).sum(-1)).min(axis=1).max()
        for i, a in enumerate(paths)
        for b in paths[i + 1 :]
    ]
    assert min(spread) > 0.03
    durations = [runs[style, 1, seed].op.events[-1].t for seed in SEEDS]
    assert np.ptp(durations) > 1.0  # speed varies from trial to trial


def test_same_seed_repeats_to_the_bit():
    wp, target = l_route(1)
    for style in STYLES:
        a = drive(wp, target, style, 7, lag=0.2, slip=0.01)
        b = drive(wp, target, style, 7, lag=0.2, slip=0.01)
        assert np.array_equal(a.cmd, b.cmd)
        assert a.op.events == b.op.events
        c = drive(wp, target, style, 8, lag=0.2, slip=0.01)
        assert not (len(c.cmd) == len(a.cmd) and np.array_equal(c.cmd, a.cmd))


def test_styles_differ_measurably(runs):
    def trials(style: str) -> list[Run]:
        return [runs[style, sign, seed] for sign in (1, -1) for seed in SEEDS]

    def mean_speed(style: str) -> float:
        return float(np.mean([run.cmd[:, 1].mean() for run in trials(style)]))

    def presses(style: str) -> float:
        return float(np.mean([len(run.op.events) for run in trials(style)]))

    assert mean_speed("hasty") > 1.3 * mean_speed("careful")
    assert presses("jerky") > 1.5 * max(presses("careful"), presses("hasty"))

    # hasty turns late and over-steers: its turn starts nearer the corner than careful's
    def turn_start_x(style: str) -> float:
        xs = []
        for seed in SEEDS:
            run = runs[style, 1, seed]
            start = sustained_turns(run.cmd)[0][0]
            xs.append(run.path[round(start / DT), 0])
        return float(np.mean(xs))

    assert turn_start_x("hasty") > turn_start_x("careful")


def test_commands_move_in_key_steps():
    wp, target = l_route(1)
    for style in STYLES:
        run = drive(wp, target, style, 3, slip=0.01)
        s = get_style(style)
        v_step, w_step = s.v_step * 0.5, s.omega_step * 1.0
        previous = KeyPress(0.0, "release", 0.0, 0.0)
        for e in run.op.events:
            assert math.isclose(e.v / v_step, round(e.v / v_step), abs_tol=1e-9)
            assert math.isclose(e.omega / w_step, round(e.omega / w_step), abs_tol=1e-9)
            if e.key in ("up", "down"):
                assert math.isclose(abs(e.v - previous.v), v_step) and e.omega == previous.omega
            elif e.key in ("left", "right"):
                assert math.isclose(
                    e.omega - previous.omega, w_step * (1 if e.key == "left" else -1)
                )
            elif e.key == "release":
                assert e.omega == 0.0 and e.v == previous.v
            assert e.v <= 0.5 + 1e-9 and abs(e.omega) <= 1.0 + 1e-9
            previous = e
        # the command changes only at a key press
        changes = np.flatnonzero(np.any(np.diff(run.cmd[:, 1:], axis=0) != 0, axis=1)) + 1
        pressed = {round(e.t / DT) for e in run.op.events}
        assert {int(i) for i in changes} <= pressed


def test_the_operator_reacts_after_their_delay():
    """The robot jumps to the target at t = 5 s; the stop comes one reaction delay later."""
    wp, target = l_route(1)
    op = ScriptedOperator(wp, target, "careful", seed=4)
    t = 0.0
    while t < 5.0 - 1e-9:
        op.command(t, np.array([1.0, 0.0, 0.0]))
        t += 0.01
    while not op.done:
        op.command(t, np.array([10.0, 8.0, math.pi / 2]))
        t += 0.01
    assert op.events[-1].key == "stop"
    assert op.events[-1].t == pytest.approx(5.0 + op.delay, abs=0.011)


def test_robust_to_a_lagging_base():
    wp, target = l_route(-1)
    for style in STYLES:
        for seed in (0, 1):
            run = drive(wp, target, style, seed, lag=0.2, slip=0.01)
            assert run.op.done
            assert np.hypot(*(run.path[-1, :2] - target)) < 0.5
            assert distance_to_polyline(run.path[:, :2], wp).max() < 0.6
            assert len(sustained_turns(run.cmd)) == 1


def test_an_s_route_gives_a_left_then_a_right_turn_and_a_gentle_bend_none():
    s_route = np.array([[0.0, 0.0], [8.0, 0.0], [8.0, 6.0], [14.0, 6.0]])
    for style in STYLES:
        run = drive(s_route, (14.0, 6.0), style, 2, slip=0.01)
        assert [np.sign(p) for _, _, p in sustained_turns(run.cmd)] == [1, -1]
        assert np.hypot(*(run.path[-1, :2] - (14.0, 6.0))) < 0.5
    bend = np.array([[0.0, 0.0], [6.0, 0.0], [6.0 + 6 * math.cos(0.17), 6 * math.sin(0.17)]])
    run = drive(bend, tuple(bend[-1]), "careful", 2)
    assert sustained_turns(run.cmd) == []
    assert distance_to_polyline(run.path[:, :2], bend).max() < 0.5


@settings(max_examples=25, deadline=None)
@given(
    first=st.floats(3.0, 12.0),
    second=st.floats(3.0, 12.0),
    angle=st.floats(math.radians(40), math.radians(140)),
    sign=st.sampled_from([1, -1]),
    style=st.sampled_from(STYLES),
    seed=st.integers(0, 2**31),
)
def test_any_single_corner_route_gives_one_turn_and_a_stop_at_the_target(
    first, second, angle, sign, style, seed
):
    heading = sign * angle
    corner = np.array([first, 0.0])
    end = corner + second * np.array([math.cos(heading), math.sin(heading)])
    wp = np.array([[0.0, 0.0], corner, end])
    run = drive(wp, tuple(end), style, seed)
    assert run.op.done
    assert np.hypot(*(run.path[-1, :2] - end)) < 0.5
    assert distance_to_polyline(run.path[:, :2], wp).max() < 0.6
    turns = [r for r in omega_runs(run.cmd) if abs(r[2]) >= TURN and r[1] >= 0.5]
    assert len(turns) == 1 and np.sign(turns[0][2]) == sign


def test_unknown_style_names_the_known_ones():
    wp, target = l_route(1)
    with pytest.raises(ImaError) as err:
        ScriptedOperator(wp, target, "sleepy", seed=0)
    for name in STYLES:
        assert name in str(err.value)
    assert get_style(OPERATOR_STYLES["hasty"]) is OPERATOR_STYLES["hasty"]


def test_a_custom_style_is_checked():
    with pytest.raises(ImaError, match="tap_min"):
        replace(OPERATOR_STYLES["careful"], tap_min=0.0)
    with pytest.raises(ImaError, match="cruise_speed"):
        replace(OPERATOR_STYLES["careful"], cruise_speed=1.5)
    with pytest.raises(ImaError, match="max_omega"):
        replace(OPERATOR_STYLES["careful"], turn_presses=20)


@pytest.mark.parametrize(
    "waypoints",
    [
        np.array([[0.0, 0.0]]),
        np.zeros((0, 2)),
        np.array([0.0, 1.0, 2.0]),
        np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]),
        np.array([[0.0, 0.0], [np.nan, 1.0]]),
        np.array([[0.0, 0.0], [np.inf, 1.0]]),
        np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]]),
    ],
)
def test_bad_waypoints_are_refused(waypoints):
    with pytest.raises(ImaError, match="waypoints"):
        ScriptedOperator(waypoints, (1.0, 0.0), "careful", seed=0)


@given(
    pts=st.lists(st.tuples(st.floats(-50, 50), st.floats(-50, 50)), min_size=2, max_size=6),
    where=st.integers(0, 11),
)
def test_any_waypoints_with_a_nan_are_refused(pts, where):
    arr = np.array(pts, dtype=float)
    arr.flat[where % arr.size] = np.nan
    with pytest.raises(ImaError, match="waypoints"):
        ScriptedOperator(arr, (0.0, 0.0), "jerky", seed=1)


def test_bad_target_limits_pose_and_time_are_refused():
    wp, target = l_route(1)
    with pytest.raises(ImaError, match="target"):
        ScriptedOperator(wp, (np.nan, 0.0), "careful", seed=0)
    with pytest.raises(ImaError, match="max_v"):
        ScriptedOperator(wp, target, "careful", seed=0, max_v=0.0)
    op = ScriptedOperator(wp, target, "careful", seed=0)
    with pytest.raises(ImaError, match="pose"):
        op.command(0.0, np.array([0.0, np.nan, 0.0]))
    with pytest.raises(ImaError, match="pose"):
        op.command(0.0, np.array([0.0, 0.0]))
    op.command(1.0, np.zeros(3))
    with pytest.raises(ImaError, match="time"):
        op.command(0.5, np.zeros(3))


def test_drives_the_pymunk_base_along_the_route():
    """The operator closes the loop on Scooter's pymunk body, as the simulator will run it."""
    import pymunk

    from ima.robot import load_robot
    from sims.body import Base, clamp

    spec = load_robot("scooter").base

    wp, target = l_route(1)
    for style in STYLES:
        space = pymunk.Space()
        base = Base(space, spec, 0.0, 0.0, 0.0)
        op = ScriptedOperator(wp, target, style, seed=11)
        path, t = [], 0.0
        for step in range(3000):
            t = step * 0.05
            base.drive(*clamp(spec, *op.command(t, np.array(base.pose))))
            space.step(0.05)
            path.append(base.pose)
            if op.done:
                break
        path_xy = np.array(path)[:, :2]
        assert op.done
        assert np.hypot(*(path_xy[-1] - target)) < 0.5
        assert distance_to_polyline(path_xy, wp).max() < 0.5


def drive_simulation(
    world, route_name: str, style: str, seed: int
) -> tuple[ScriptedOperator, np.ndarray]:
    """Run the operator at 10 Hz against the simulator's 30 Hz physics, no camera, no people."""
    route = world.routes[route_name]
    sim = Simulation(world, seed=seed, start=route.start, camera=False, people=False)
    base = sim.robot.base
    op = ScriptedOperator(
        route.waypoints, route.target, style, seed, max_v=base.max_v, max_omega=base.max_omega
    )
    v = omega = 0.0
    path = []
    for k in range(int(300 * sim.physics_hz)):
        if k % 3 == 0:
            v, omega = op.command(sim.time, sim.pose)
        if op.done:
            break
        sim.step(v, omega)
        path.append(sim.pose[:2])
    assert not sim.collisions, sim.collisions
    return op, np.array(path)


@pytest.mark.slow
@pytest.mark.parametrize("style", STYLES)
def test_five_trials_of_fgh3_route1_reach_the_target_and_differ(style):
    world = load_world("fgh3")
    route = world.routes["route1"]
    paths = []
    for seed in SEEDS:
        op, path = drive_simulation(world, "route1", style, seed)
        assert op.done
        assert np.hypot(*(path[-1] - route.target)) < 0.5
        assert distance_to_polyline(path, route.waypoints).max() < 0.5
        paths.append(path)
    spread = [
        np.sqrt(((a[:, None, :] - b[None, ::10, :]) ** 2).sum(-1)).min(axis=1).max()
        for i, a in enumerate(paths)
        for b in paths[i + 1 :]
    ]
    assert min(spread) > 0.03


def test_fgh3_route3_turns_right_in_the_simulator():
    world = load_world("fgh3")
    route = world.routes["route3"]
    op, path = drive_simulation(world, "route3", "hasty", 3)
    assert op.done and np.hypot(*(path[-1] - route.target)) < 0.5
    turns = [e for e in op.events if e.key == "right" and e.omega <= -TURN]
    assert turns and not [e for e in op.events if e.key == "left" and e.omega >= TURN]


def _held(style, wall: float, t_max: float = 200.0) -> tuple[ScriptedOperator, np.ndarray]:
    """Drive l_route(1) on a unicycle whose reflexes stop it going forward past x = wall while
    it faces the corner's wall (turning on the spot stays allowed), as a 1 m maze does."""
    wp, target = l_route(1)
    op = ScriptedOperator(wp, target, style, seed=0)
    pose, t, path = np.array([0.0, 0.0, 0.0]), 0.0, []
    while t < t_max and not op.done:
        v, w = op.command(t, pose)
        if pose[0] >= wall and math.cos(pose[2]) > 0.5:
            v = 0.0
        pose = pose + DT * np.array([v * math.cos(pose[2]), v * math.sin(pose[2]), w])
        path.append(pose.copy())
        t += DT
    return op, np.array(path)


def test_a_robot_held_short_of_its_corner_is_turned_there():
    late = replace(get_style("careful"), name="late", turn_onset_bias=-1.0)  # onset at 0.05 m
    op, path = _held(late, wall=9.6)
    assert op.done and np.hypot(*(path[-1, :2] - (10.0, 8.0))) < 0.5
    turned = path[np.argmax(path[:, 2] > 0.3)]
    assert 9.5 <= turned[0] <= 9.62  # the turn began where the robot was held
    # held farther back than the operator's reach, they do not turn into the wall early
    op, path = _held(late, wall=8.5, t_max=60.0)
    assert not op.done and path[:, 2].max() < 0.05
