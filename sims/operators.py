"""Scripted operators: a model of a person teleoperating Scooter along a route.

The method needs trials that are "essentially the same, yet non-identical" (thesis Fig. 49): the
same sequence of motor states (straight, a clear sustained turn at each corner, straight, stop)
with a person's variation on top. The model is a person watching the robot and pressing keys:

- **Perception** lags: the operator sees the pose of ``reaction_delay`` seconds ago (a buffer of
  past observations), and judges offset and heading with a small error.
- **Commands** are key presses, as with teleop_twist_keyboard: up/down step v by ``v_step``,
  left/right step omega by ``omega_step``, both held until changed; ``release`` lets go of the
  turn keys (omega = 0) and ``stop`` (the space bar) zeroes both. One press per
  ``press_interval``, so v and omega change in steps and ramps.
- **Straights**: the operator keeps to the corridor's centre line with short, small correction
  taps (one or two omega steps, at most ``tap_max`` seconds) when the heading or the offset
  grows past what they let pass. These become the spurious short episodes that the learning
  pipeline's split-and-merge must absorb.
- **Corners**: slow down, begin the turn near the geometric tangent point with a trial's own
  onset error, hold a sustained turn rate, and release it when the heading looks right, early
  (under-steer) or late (over-steer) by a trial's own error; corrections follow.
- **The end**: slow down and press stop near the target; the stop is the last event.
- **A robot that stopped**: when the reflexes hold the robot still just short of a corner (a
  wall ahead in a narrow corridor) while the operator still drives forward, the operator
  begins the turn there rather than wait for the robot to reach a point it cannot.

With a ``joystick`` style the same person decides the same things, but the keys become the
hand's steps of intent: a turn is let go of level by level, as it was taken up, and the command
is what an analog stick (:class:`sims.stick.Stick`) makes of that intent, eased over a second or
two, never quite centred, its speed drifting. The operator allows for the stick's ease in
where they begin and end a turn, as a practised driver does.

Corners sharper than :data:`MIN_TURN_ANGLE` are turned; gentler bends are followed by corrections
alone, as a person would. All randomness is drawn from ``np.random.default_rng(seed)``, so a seed
and a sequence of calls give the same commands to the bit.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ima.errors import ImaError
from ima.geometry import wrap
from sims.operator_styles import OperatorStyle, get_style
from sims.stick import Stick

Key = Literal["up", "down", "left", "right", "release", "stop"]

MIN_TURN_ANGLE = math.radians(25.0)
MAX_TURN_ANGLE = math.radians(150.0)  # sharper corners are planned as this one (tan blows up)
LOOK_PERIOD = 0.2  # s between two glances, each with its own perception error
MOTION_WINDOW = 0.5  # s over which the operator judges speed and turn rate
STALL_TIME = 1.5  # s of a robot standing still though driven forward before the operator acts
STALL_REACH = 0.75  # m: a robot stopped this far short of its turn's onset is turned there


@dataclass(frozen=True, slots=True)
class KeyPress:
    """One key the operator pressed, and the command it left standing."""

    t: float
    key: Key
    v: float
    omega: float


class RoutePolyline:
    """The route as the operator understands it: straight legs joined at corners."""

    def __init__(self, waypoints: np.ndarray, target: tuple[float, float]) -> None:
        pts = np.asarray(waypoints, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2:
            raise ImaError(
                f"route waypoints have shape {pts.shape}",
                key="waypoints",
                hint="give at least two (x, y) points as an (N, 2) array",
            )
        if not np.all(np.isfinite(pts)):
            raise ImaError("route waypoints contain NaN or infinity", key="waypoints")
        tgt = np.asarray(target, dtype=float)
        if tgt.shape != (2,) or not np.all(np.isfinite(tgt)):
            raise ImaError(f"route target {target!r} is not a finite (x, y)", key="target")
        legs = np.diff(pts, axis=0)
        lengths = np.hypot(legs[:, 0], legs[:, 1])
        if np.any(lengths < 1e-6):
            i = int(np.argmin(lengths))
            raise ImaError(
                f"route waypoints {i} and {i + 1} coincide",
                key="waypoints",
                hint="remove repeated points",
            )
        self.points = pts
        self.target = tgt
        self.dirs = legs / lengths[:, None]
        self.lengths = lengths
        self.headings = np.arctan2(self.dirs[:, 1], self.dirs[:, 0])
        self.corner_angles = np.array(
            [wrap(self.headings[k + 1] - self.headings[k]) for k in range(len(legs) - 1)]
        )

    @property
    def n_legs(self) -> int:
        return len(self.lengths)

    def to_go(self, k: int, xy: np.ndarray) -> float:
        """Distance along leg k from xy to the leg's end (the target on the last leg)."""
        end = self.target if k == self.n_legs - 1 else self.points[k + 1]
        return float((end - xy) @ self.dirs[k])

    def offset(self, k: int, xy: np.ndarray) -> float:
        """Signed offset of xy from leg k's line, positive to the left."""
        d = xy - self.points[k]
        return float(self.dirs[k, 0] * d[1] - self.dirs[k, 1] * d[0])


class ScriptedOperator:
    """A person driving the route with the keyboard; call :meth:`command` at the control rate."""

    def __init__(
        self,
        waypoints: np.ndarray,
        target: tuple[float, float],
        style: str | OperatorStyle,
        seed: int,
        max_v: float = 0.5,
        max_omega: float = 1.0,
    ) -> None:
        for key, value in (("max_v", max_v), ("max_omega", max_omega)):
            if not (math.isfinite(value) and value > 0):
                raise ImaError(f"{key} = {value} must be a positive number", key=key)
        self.route = RoutePolyline(waypoints, target)
        self.style = s = get_style(style)
        self.seed = seed
        self._rng = np.random.default_rng(seed)
        rng = self._rng
        self._v_step = s.v_step * max_v
        self._w_step = s.omega_step * max_omega

        self.delay = max(0.05, s.reaction_delay + s.reaction_delay_sd * rng.normal())
        self._draw_speeds(max_v, max_omega)
        self._draw_corners()
        self._stop_distance = max(0.02, s.stop_distance + s.stop_distance_sd * rng.normal())
        if not s.keyboard:  # the stick eases the stop: let go as far before as it rolls on
            self._stop_distance += self._approach_kv * self._v_step * s.stick_ease / 2

        self._obs: deque[tuple[float, np.ndarray]] = deque()
        self._seen: deque[tuple[float, np.ndarray]] = deque()
        self._noise = (0.0, 0.0)
        self._next_look = -math.inf
        self._leg = 0
        self._phase: Literal["cruise", "turn", "stopped"] = "cruise"
        self._kv = self._kw = 0
        self._want_kv = self._cruise_kv
        self._want_kw = 0
        self._next_press = -math.inf
        self._tap_end: float | None = None
        self._next_correction = -math.inf
        self._next_fidget = math.inf
        self._t_last = -math.inf
        self._still_since: float | None = None
        self._events: list[KeyPress] = []
        self._stick = (
            None
            if s.keyboard
            else Stick(
                np.random.default_rng([seed, 1]),
                s.stick_rate,
                s.stick_ease,
                s.stick_offset_sd,
                s.stick_drift_sd,
                s.stick_drift_time,
                max_v,
                max_omega,
            )
        )
        self._out = (0.0, 0.0)

    def _draw_speeds(self, max_v: float, max_omega: float) -> None:
        """This trial's key levels: a straight speed of its own, turn and approach speeds."""
        s = self.style

        def levels(fraction: float) -> int:
            return max(1, round(fraction * max_v / self._v_step))

        cruise = float(np.clip(s.cruise_speed + s.cruise_speed_sd * self._rng.normal(), 0.1, 1))
        self._cruise_kv = levels(cruise)
        self._turn_kv = min(levels(s.turn_speed), self._cruise_kv)
        self._approach_kv = min(levels(s.approach_speed), self._cruise_kv)
        self._turn_kw = s.turn_presses
        self._turn_kw_max = min(s.turn_presses + 1, int(max_omega / self._w_step + 1e-9))

    def _draw_corners(self) -> None:
        """Where this trial begins each turn and how far from square it lets go of it.

        The onset is the tangent distance of the planned arc, plus what a practised operator
        allows for their own delay and the key ramp, plus the style's bias and this trial's
        error; the release error is the heading still to go (negative: over-steer).
        """
        s, angles = self.style, self.route.corner_angles
        radius = self._turn_kv * self._v_step / (self._turn_kw * self._w_step)
        lead = self._turn_kv * self._v_step * (self.delay + self._ease(s.turn_presses))
        tangent = radius * np.tan(np.minimum(np.abs(angles), MAX_TURN_ANGLE) / 2)
        onset = (
            tangent
            + lead
            + s.turn_onset_bias
            + s.turn_onset_sd * self._rng.normal(size=len(angles))
        )
        self._turns = [bool(abs(a) >= MIN_TURN_ANGLE) for a in angles]
        self._onset = [max(0.05, float(x)) for x in onset]
        release = s.release_bias + s.release_sd * self._rng.normal(size=len(angles))
        self._release = [float(x) for x in release]

    def _ease(self, levels: int) -> float:
        """The command's lag (s) behind a change of ``levels`` key levels: half its ramp."""
        s = self.style
        ramp = levels * s.press_interval
        return (ramp if s.keyboard else ramp + s.stick_ease) / 2

    def _release_lag(self) -> float:
        """How long the turn goes on, in effect, after the operator decides to let go."""
        s = self.style
        if s.keyboard:
            return s.press_interval / 2  # one release key within the next press interval
        return self._ease(abs(self._kw)) + s.press_interval / 2

    # -- what others read ---------------------------------------------------------------------

    @property
    def done(self) -> bool:
        """The operator has stopped at the target (a stick let go and centred): the trial is
        over."""
        return self._phase == "stopped" and (self._stick is None or self._stick.at_rest)

    @property
    def device(self) -> str:
        return self.style.device

    @property
    def stick_offset(self) -> float:
        """The uncentred stick's turn rate (rad/s) at full push; 0 for the keyboard."""
        return 0.0 if self._stick is None else self._stick.offset

    @property
    def events(self) -> tuple[KeyPress, ...]:
        return tuple(self._events)

    @property
    def phase(self) -> str:
        return self._phase

    @property
    def habits(self) -> dict[str, object]:
        """What this trial drew from its style, for the trial's metadata and for plots."""
        return {
            "style": self.style.name,
            "seed": self.seed,
            "reaction_delay": self.delay,
            "cruise_speed": self._cruise_kv * self._v_step,
            "turn_speed": self._turn_kv * self._v_step,
            "turn_rate": self._turn_kw * self._w_step,
            "turn_onsets": list(self._onset),
            "release_errors": list(self._release),
            "stop_distance": self._stop_distance,
            "device": self.style.device,
            "stick_offset": self.stick_offset,
        }

    @property
    def current(self) -> tuple[float, float]:
        """The command standing: the keys', or what the stick makes of the intent."""
        return self._intent if self._stick is None else self._out

    @property
    def _intent(self) -> tuple[float, float]:
        return self._kv * self._v_step, self._kw * self._w_step

    # -- the loop -----------------------------------------------------------------------------

    def command(self, t: float, pose: np.ndarray) -> tuple[float, float]:
        """The (v, omega) standing after the operator has seen ``pose`` at time ``t``."""
        p = np.asarray(pose, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ImaError(f"operator got pose {pose!r}", key="pose", hint="give a finite (3,)")
        if not math.isfinite(t) or t < self._t_last:
            raise ImaError(f"operator time went from {self._t_last} to {t}", key="t")
        self._t_last = t
        if self._phase == "stopped":
            if self._stick is not None:
                self._out = self._stick.read(t, (0.0, 0.0))  # the hand lets the stick go
                return self._out
            return 0.0, 0.0
        if self._next_fidget == math.inf and self.style.fidget_rate > 0:
            self._next_fidget = t + self._rng.exponential(1.0 / self.style.fidget_rate)
        self._obs.append((t, p.copy()))
        seen = self._perceive(t)
        self._decide(t, seen)
        self._press(t)
        if self._stick is not None:
            self._out = self._stick.read(t, self._intent)
        return self.current

    def _perceive(self, t: float) -> np.ndarray:
        """The pose of ``delay`` seconds ago, as judged at the last glance."""
        while len(self._obs) > 1 and self._obs[1][0] <= t - self.delay:
            self._obs.popleft()
        self._seen.append(self._obs[0])
        while self._seen[-1][0] - self._seen[0][0] > MOTION_WINDOW:
            self._seen.popleft()
        if t >= self._next_look:
            s = self.style
            self._noise = (
                s.perception_lateral_sd * self._rng.normal(),
                s.perception_heading_sd * self._rng.normal(),
            )
            self._next_look = t + LOOK_PERIOD
        x, y, theta = self._obs[0][1]
        k = self._leg
        nx, ny = -self.route.dirs[k, 1], self.route.dirs[k, 0]
        return np.array([x + self._noise[0] * nx, y + self._noise[0] * ny, theta + self._noise[1]])

    def _seen_motion(self) -> tuple[float, float]:
        """The speed and turn rate the operator sees, over the last ``MOTION_WINDOW``."""
        (t0, p0), (t1, p1) = self._seen[0], self._seen[-1]
        if t1 - t0 < MOTION_WINDOW / 2:
            return 0.0, 0.0
        dt = t1 - t0
        return float(np.hypot(*(p1[:2] - p0[:2]))) / dt, wrap(p1[2] - p0[2]) / dt

    def _held_still(self, t: float) -> bool:
        """Whether the robot has stood still for :data:`STALL_TIME` though driven forward."""
        v, _ = self._seen_motion()
        moving = v >= 0.2 * self._v_step or self._kv <= 0 or self._kw != 0
        if moving or len(self._seen) < 2:
            self._still_since = None
            return False
        if self._still_since is None:
            self._still_since = t
        return t - self._still_since >= STALL_TIME

    def _decide(self, t: float, seen: np.ndarray) -> None:
        route, k, xy = self.route, self._leg, seen[:2]
        if self._phase == "turn":
            sign = math.copysign(1.0, route.corner_angles[k])
            remaining = sign * wrap(route.headings[k + 1] - seen[2])
            rate = abs(self._seen_motion()[1])
            lead = rate * (self.delay + self._release_lag()) + self._release[k]
            if remaining > lead:
                self._track_turn(t, seen, sign)
                return
            self._want_kw = 0
            self._phase = "cruise"
            self._leg = k = k + 1
            self._tap_end = None
            self._next_correction = t + self.style.settle_time
        last = k == route.n_legs - 1
        to_go = route.to_go(k, xy)
        if last:
            near = float(np.hypot(*(route.target - xy)))
            if to_go <= self._stop_distance or near <= self._stop_distance:
                self._stop(t)
                return
            near_end = to_go <= self.style.approach_distance
            self._want_kv = self._approach_kv if near_end else self._cruise_kv
        elif self._turns[k]:
            held = self._held_still(t) and to_go <= self._onset[k] + STALL_REACH
            if to_go <= self._onset[k] or held:
                self._phase = "turn"
                self._still_since = None
                self._tap_end = None
                self._want_kv = self._turn_kv
                self._want_kw = int(math.copysign(self._turn_kw, route.corner_angles[k]))
                self._next_correction = t + self.style.settle_time / 2
                self._decide(t, seen)  # a robot already square to the next leg ends it at once
                return
            slow = to_go <= self._onset[k] + self.style.slow_down_distance
            self._want_kv = self._turn_kv if slow else self._cruise_kv
        else:
            self._want_kv = self._cruise_kv
            if to_go <= 0:
                self._leg += 1
                self._decide(t, seen)
                return
        self._correct(t, seen)

    def _track_turn(self, t: float, seen: np.ndarray, sign: float) -> None:
        """Tighten or open the held turn by one press when it would end off the next leg.

        Holding the current (v, omega) from the seen pose, the robot would come out of the turn
        on the circle's far side: its offset from the next leg is the centre's offset minus the
        radius. A person sees the robot swinging wide or cutting in and adds or lets go of one
        key, within one press of the planned rate, so the turn stays one sustained turn.
        """
        if self._kw != self._want_kw or t < self._next_correction:
            return
        v, omega = self._seen_motion()
        if v <= 0 or sign * omega < 0.7 * abs(self._intent[1]):
            return  # the robot has not taken up the turn yet: nothing to judge
        radius = v / abs(omega)
        theta = seen[2]
        centre = seen[:2] + sign * radius * np.array([-math.sin(theta), math.cos(theta)])
        outside = -sign * (self.route.offset(self._leg + 1, centre) - sign * radius)
        level = abs(self._kw)
        if outside > self.style.turn_tolerance and level < self._turn_kw_max:
            level += 1
        elif outside < -self.style.turn_tolerance and level > self._turn_kw - 1:
            level -= 1
        else:
            return
        self._want_kw = int(sign * level)
        self._next_correction = t + self.style.settle_time / 2

    def _correct(self, t: float, seen: np.ndarray) -> None:
        """Short small taps that bring the robot back towards the corridor's centre line."""
        s, k = self.style, self._leg
        if self._tap_end is not None:
            if t >= self._tap_end:
                self._want_kw = 0
                self._tap_end = None
                self._next_correction = t + s.settle_time
            return
        if t < self._next_correction:
            return
        offset = self.route.offset(k, seen[:2])
        excess = math.copysign(max(abs(offset) - s.lateral_tolerance, 0.0), offset)
        aim = -math.atan2(excess, s.aim_distance)
        error = wrap(aim - (seen[2] - self.route.headings[k]))
        if abs(error) > s.heading_tolerance:
            presses = 1 + min(s.correction_presses - 1, int(abs(error) / (4 * self._w_step)))
            rate = presses * self._w_step
            gain = math.exp(s.correction_gain_sd * self._rng.normal())
            self._tap(t, math.copysign(presses, error), abs(error) / rate * gain)
        elif t >= self._next_fidget:
            self._tap(t, 1 if self._rng.random() < 0.5 else -1, s.tap_min)
            self._next_fidget = t + self._rng.exponential(1.0 / s.fidget_rate)

    def _tap(self, t: float, presses: float, duration: float) -> None:
        s = self.style
        held = float(np.clip(duration, s.tap_min, s.tap_max))
        self._want_kw = int(presses)
        self._tap_end = t + (abs(presses) - 1) * s.press_interval + held

    def _stop(self, t: float) -> None:
        self._kv = self._kw = 0
        self._want_kv = self._want_kw = 0
        self._phase = "stopped"
        self._events.append(KeyPress(t, "stop", 0.0, 0.0))

    def _press(self, t: float) -> None:
        """At most one key per press interval, steering first."""
        if self._phase == "stopped" or t < self._next_press:
            return
        key: Key
        if self._want_kw != self._kw:
            letting_go = self._want_kw == 0 or self._want_kw * self._kw < 0
            if letting_go and self.style.keyboard:
                key, self._kw = "release", 0
            elif letting_go:  # a hand on a stick lets go of a turn level by level
                key, self._kw = ("right", self._kw - 1) if self._kw > 0 else ("left", self._kw + 1)
            elif self._want_kw > self._kw:
                key, self._kw = "left", self._kw + 1
            else:
                key, self._kw = "right", self._kw - 1
        elif self._want_kv != self._kv:
            up = self._want_kv > self._kv
            key, self._kv = ("up", self._kv + 1) if up else ("down", self._kv - 1)
        else:
            return
        v, omega = self._intent
        self._events.append(KeyPress(t, key, v, omega))
        jitter = self._rng.uniform(0.75, 1.25)
        self._next_press = t + self.style.press_interval * jitter
