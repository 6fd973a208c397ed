"""Follow a walker ahead instead of squeezing past it: tracking and the speed cap."""

from __future__ import annotations

import math

import numpy as np
import pytest
from world2d import RANGES

from behaviors.keep_distance import (
    COAST_STEPS,
    TRACK_STEPS,
    Track,
    follow_cap,
    objects,
    update_tracks,
)
from behaviors.perception import Perception
from behaviors.potential_field import FieldParams, potential_field

PERIOD = 0.1
BODY = {"half_length": 0.5, "half_width": 0.35, "clearance": 0.3, "follow_gap": 0.8, "gain": 0.5}


def person(x: float, y: float, r: float = 0.25) -> np.ndarray:
    """The near half of a circle as a laser at the origin sees it, one echo a degree."""
    bearing = math.atan2(y, x)
    a = bearing + np.radians(np.arange(-60, 61, 6)) + math.pi
    return np.column_stack([x + r * np.cos(a), y + r * np.sin(a)])


def tracked(path: list[tuple[float, float]]) -> tuple[Track, ...]:
    tracks: tuple[Track, ...] = ()
    for x, y in path:
        tracks = update_tracks(tracks, objects(person(x, y)), PERIOD)
    return tracks


def test_objects_keep_a_person_and_drop_a_wall() -> None:
    wall = np.column_stack([np.linspace(0.5, 3.0, 60), np.full(60, 1.2)])
    found = objects(np.concatenate([wall, person(2.0, -0.5)]))
    assert len(found) == 1
    assert found[0].mean(axis=0) == pytest.approx([1.85, -0.45], abs=0.1)


def test_a_walker_ahead_is_followed_at_its_speed_plus_the_gap_error() -> None:
    walk = [(2.0 + 0.03 * k, 0.0) for k in range(TRACK_STEPS + 1)]  # 0.3 m/s away
    tracks = tracked(walk)
    v = tracks[0].velocity(PERIOD)
    assert v == pytest.approx([0.3, 0.0], abs=1e-6)
    gap = (walk[-1][0] - 0.25) - 0.5  # bumper to the near side of the person
    cap = follow_cap(tracks, (0.0, 0.0, 0.0), PERIOD, **BODY)
    assert cap == pytest.approx(0.3 + 0.5 * (gap - 0.8), abs=0.02)


def test_a_standing_box_and_a_walker_well_to_the_side_set_no_cap() -> None:
    assert follow_cap(tracked([(2.0, 0.0)] * 8), (0.0, 0.0, 0.0), PERIOD, **BODY) is None
    side = [(2.0 + 0.03 * k, 1.0) for k in range(8)]  # near side at 0.75 m: 0.4 m clear
    assert follow_cap(tracked(side), (0.0, 0.0, 0.0), PERIOD, **BODY) is None
    close = [(2.0 + 0.03 * k, 0.85) for k in range(8)]  # near side at 0.6 m: 0.25 m clear
    assert follow_cap(tracked(close), (0.0, 0.0, 0.0), PERIOD, **BODY) is not None


def test_the_lane_is_measured_across_the_walk_so_a_swerve_does_not_drop_the_lead() -> None:
    walk = [(2.0 + 0.03 * k, 0.6) for k in range(8)]  # near side 0.35 m across its walk
    tracks = tracked(walk)
    straight = follow_cap(tracks, (0.0, 0.0, 0.0), PERIOD, **BODY)
    swerved = follow_cap(tracks, (0.0, 0.0, -0.3), PERIOD, **BODY)
    assert straight is not None and swerved is not None


def test_a_standing_box_whose_visible_face_grows_is_not_a_lead() -> None:
    # driving past a box, its side face comes into view: the centroid slides along at
    # 0.15 m/s, but every echo stays on the face where an echo was before
    tracks: tuple[Track, ...] = ()
    for k in range(8):
        face = np.arange(1.8, 2.1 + 0.03 * k, 0.02)
        tracks = update_tracks(tracks, [np.column_stack([face, np.full(len(face), 0.3)])], PERIOD)
    v = tracks[0].velocity(PERIOD)
    assert v is not None and v[0] == pytest.approx(0.15, abs=0.02)
    assert tracks[0].moving(PERIOD) is None
    assert follow_cap(tracks, (0.0, 0.0, 0.0), PERIOD, **BODY) is None
    # a back turned to the robot, walking away at that speed, is a lead
    walk: tuple[Track, ...] = ()
    back = np.arange(0.1, 0.4, 0.02)
    for k in range(8):
        seen = np.column_stack([np.full(len(back), 2.0 + 0.015 * k), back])
        walk = update_tracks(walk, [seen], PERIOD)
    assert follow_cap(walk, (0.0, 0.0, 0.0), PERIOD, **BODY) is not None


def test_a_walker_going_the_other_way_is_left_to_the_avoid_schema() -> None:
    towards = [(3.0 - 0.03 * k, 0.0) for k in range(8)]
    assert follow_cap(tracked(towards), (0.0, 0.0, 0.0), PERIOD, **BODY) is None


def test_a_walker_lost_from_view_coasts_a_while_then_is_dropped() -> None:
    tracks = tracked([(2.0 + 0.03 * k, 0.0) for k in range(8)])
    last = tracks[0].centroids[-1][0]
    for k in range(COAST_STEPS):
        tracks = update_tracks(tracks, [], PERIOD)
        assert len(tracks) == 1
        assert tracks[0].centroids[-1][0] == pytest.approx(last + 0.03 * (k + 1), abs=1e-6)
    assert update_tracks(tracks, [], PERIOD) == ()


def test_the_schema_behind_a_slow_walker_matches_its_speed_and_keeps_the_gap() -> None:
    """Closed loop: goal 20 m ahead, a walker at 0.3 m/s starting 2.5 m ahead in the lane."""
    params = FieldParams(goal_x=20.0, goal_y=0.0)
    x, state, speeds, gaps = 0.0, None, [], []
    walker = 2.5
    for _ in range(150):
        walker += 0.3 * PERIOD
        pts = person(walker - x, 0.0)
        ranges = np.full(181, 8.0)
        beams = np.round(np.degrees(np.arctan2(pts[:, 1], pts[:, 0]))).astype(int) + 90
        np.minimum.at(ranges, beams, np.hypot(pts[:, 0], pts[:, 1]))
        seen = Perception(**RANGES, laser_ranges=ranges, odom=(x, 0.0, 0.0))
        cmd, state = potential_field(seen, params, state)
        x += cmd.v * PERIOD
        speeds.append(cmd.v)
        gaps.append(walker - 0.25 - x - 0.5)
    assert min(gaps) > 0.55  # never within the emergency stop's reach
    assert np.mean(speeds[-30:]) == pytest.approx(0.3, abs=0.05)
    assert np.mean(gaps[-30:]) == pytest.approx(0.8, abs=0.25)
