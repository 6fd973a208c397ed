"""Synthetic teach trials with a known answer: forward, turn left (90 degrees), forward.

Per trial the episode lengths, the operator's turn rate and the noise differ. What is in them:

* ``laser.longest_segment``: 20 beams, 60 from ~3 samples before B1 (a side corridor opens), back
  to 20 ~3 samples before B2: a unique precursor at both boundaries;
* ``hue.0`` (a red wall, with frames): appears ~3 samples before B1, gone 3 after B2;
* ``brightness`` (a lamp, with frames): on from 2 samples before B1, but flickering earlier in
  episode 1: consistent and correlated at B1 yet not unique;
* ``hue.3`` (a green patch) and ``sonar.1..16``: a different level in every trial (random);
* ``sonar.0``, ``dmu.az``: steady and consistent but changing nowhere;
* ``dmu.yaw``, ``odom.theta`` (radians) and ``compass`` (degrees, 40 -> 310, through 0/360):
  the heading, a response of the turn;
* one trial (``spurious``) holds an extra 4-sample left wiggle in episode 3, to be merged.
"""

from __future__ import annotations

import math

import numpy as np

from sequencer.learn.trial import Trial

TAU = 1 / 3
LENGTHS = ((40, 55), (18, 26), (40, 55))


def make_trial(
    rng: np.random.Generator,
    name: str,
    lengths: tuple[tuple[int, int], ...] = LENGTHS,
    frames: bool = True,
    spurious: bool = False,
    route: str = "route1",
    extra: int = 0,
) -> Trial:
    n1, n2, n3 = (int(rng.integers(lo, hi + 1)) for lo, hi in lengths)
    lead = tail = 6
    t_len = lead + n1 + n2 + n3 + tail
    b1, b2 = lead + n1, lead + n1 + n2
    end = b2 + n3
    v = np.zeros(t_len)
    w = np.zeros(t_len)
    v[lead:end] = 0.4
    v[b1:b2] = 0.15
    w[b1:b2] = (math.pi / 2) / (n2 * TAU)
    if spurious:
        s = b2 + n3 // 2
        w[s : s + 4] = 0.2
    cmd = np.stack([v + rng.normal(0, 0.01, t_len) * (v > 0), w + rng.normal(0, 0.01, t_len)], 1)
    theta = rng.normal(0, 0.02) + np.concatenate([[0.0], np.cumsum(w[:-1])]) * TAU
    x = np.concatenate([[0.0], np.cumsum(v[:-1] * np.cos(theta[:-1]))]) * TAU
    y = np.concatenate([[0.0], np.cumsum(v[:-1] * np.sin(theta[:-1]))]) * TAU
    lag1 = lambda a: np.concatenate([[a[0]], a[:-1]])  # noqa: E731  (the robot's dynamics)

    segment = np.full(t_len, 20)
    up, down = b1 - int(rng.integers(2, 5)), b2 - int(rng.integers(2, 5))
    segment[up:down] = 60
    segment = segment + rng.integers(-2, 3, t_len)
    laser = 1.5 + rng.normal(0, 0.05, (t_len, 181))
    for i, n in enumerate(segment):
        laser[i, 90 - n // 2 : 90 - n // 2 + n] = 8.0

    sonar = np.empty((t_len, 17))
    sonar[:, 0] = 2.0 + rng.normal(0, 0.02, t_len)
    sonar[:, 1:] = rng.uniform(0.5, 3.0, 16) + rng.normal(0, 0.05, (t_len, 16))

    dmu = rng.normal(0, 0.002, (t_len, 15))
    dmu[:, 0], dmu[:, 1] = x, y
    dmu[:, 3] = lag1(v) + rng.normal(0, 0.01, t_len)
    dmu[:, 6] = np.gradient(lag1(v), TAU) + rng.normal(0, 0.05, t_len)
    dmu[:, 7] = lag1(v * w) + rng.normal(0, 0.005, t_len)
    dmu[:, 8] = 9.81 + rng.normal(0, 0.02, t_len)
    dmu[:, 11] = np.mod(theta + rng.normal(0, 0.01, t_len) + math.pi, 2 * math.pi) - math.pi
    dmu[:, 14] = lag1(w) + rng.normal(0, 0.01, t_len)
    compass = np.mod(40.0 - np.degrees(theta) + rng.normal(0, 1.0, t_len), 360.0)
    odom = np.stack([x, y, theta], 1) + rng.normal(0, 0.005, (t_len, 3))
    signals = {
        "cmd": cmd,
        "laser": laser,
        "sonar": sonar,
        "odom": odom,
        "dmu": dmu,
        "compass": compass,
        "pose": np.stack([x, y, theta], 1),
    }
    if extra:
        signals["extra"] = rng.normal(0, 1, (t_len, extra)) + rng.uniform(1, 5, extra)

    images = None
    if frames:
        images = np.full((t_len, 12, 16, 3), 90, np.uint8)
        images[up : b2 + 3, :, 0:6] = (150, 20, 20)
        green = int(rng.integers(0, 10))
        images[:, 0:green, 7:10] = (30, 150, 30)
        lamp = np.zeros(t_len, bool)
        lamp[b1 - 2 :] = True
        flicker = np.arange(lead + 5, b1 - 14)
        lamp[flicker[(flicker - flicker[0]) % 8 < 4]] = True
        images[lamp, 0:4, 11:15] = 255
    truth = {"boundaries": [b1, b2], "span": [lead, end]}
    meta = {"world": "synthetic", "route": route, "truth": truth}
    return Trial(name, TAU, signals, images, meta)


def make_trials(
    n: int = 5,
    seed: int = 0,
    spurious: int | None = 1,
    frames: bool = True,
    lengths: tuple[tuple[int, int], ...] = LENGTHS,
    extra: int = 0,
) -> list[Trial]:
    rng = np.random.default_rng(seed)
    return [
        make_trial(rng, f"trial{i + 1}", lengths, frames, i == spurious, extra=extra)
        for i in range(n)
    ]
