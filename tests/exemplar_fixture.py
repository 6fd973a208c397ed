"""A mean demonstration of fgh3's route 1 built from its motor profile: known-answer data.

Straight west from outside room 302, a quarter turn left at the corner, straight south to the
elevator area; the path is the unicycle integral of the profile, so a perfect open-loop replay
from the route's start drives exactly along it.
"""

from __future__ import annotations

import math

import numpy as np

from sequencer.learn.demonstration import ExemplarPath, relative

TAU = 1.0 / 3.0
START = (8.0, 25.0, math.pi)


def profile() -> tuple[np.ndarray, tuple[int, ...]]:
    v = 0.4
    straight1 = round(7.7 / (v * TAU))
    turn = 6  # 2 s at omega = (pi/2) / 2 s
    straight2 = round(6.7 / (v * TAU))
    motor = np.array(
        [[v, 0.0]] * straight1
        + [[0.15, (math.pi / 2) / (turn * TAU)]] * turn
        + [[v, 0.0]] * straight2
    )
    return motor, (0, straight1, straight1 + turn)


def integrate(start: tuple[float, float, float], motor: np.ndarray, tau: float) -> np.ndarray:
    x, y, th = start
    out = []
    for v, w in motor:
        out.append((x, y, th))
        n = 20
        for _ in range(n):
            th_mid = th + 0.5 * w * tau / n
            x += v * tau / n * math.cos(th_mid)
            y += v * tau / n * math.sin(th_mid)
            th += w * tau / n
    out.append((x, y, th))
    return np.array(out[1:])


def route1_exemplar() -> ExemplarPath:
    motor, offsets = profile()
    path = integrate(START, motor, TAU)
    path = np.vstack([START, path[:-1]])
    return ExemplarPath(
        world="fgh3",
        route="route1",
        tau=TAU,
        route_start=START,
        path=path,
        path_odom=relative(START, path),
        motor=motor,
        offsets=offsets,
    )
