"""Operator styles: how one kind of person drives Scooter, with the keyboard or a joystick.

The thesis leaves open whether the learned features depend on the operator (its limitation 2).
A style is the set of habits a scripted operator draws its trials from, so that question can be
asked with a seed: speeds are fractions of the operator's ``max_v`` / ``max_omega`` (the
teleop_twist_keyboard speed scale), distances in metres, times in seconds, angles in radians.
Each ``*_sd`` is a trial-to-trial (or press-to-press) spread around the mean beside it.

A ``joystick`` style drives with an analog stick instead of keys (``device``): the same person
decides the same things, but the hand moves the stick smoothly, sampled at ``stick_rate``, so
each change of the command is eased in and out over ``stick_ease`` seconds on top of the hand's
own ramp (``press_interval`` per level), the stick is never quite centred (an offset of its own
per trial) and the speed drifts (:class:`sims.stick.Stick`). Its "presses" are the hand's
steps of intent; no step reaches the command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ima.errors import ImaError

DEVICES = ("keyboard", "joystick")


@dataclass(frozen=True, slots=True)
class OperatorStyle:
    """The habits of one kind of operator; a trial draws its own values around these."""

    name: str
    # speeds, as fractions of max_v
    cruise_speed: float  # on the straights, mean over trials
    cruise_speed_sd: float  # trial-to-trial spread of the straight speed
    turn_speed: float  # while turning at a corner
    approach_speed: float  # over the last metres to the target
    v_step: float  # one up/down press
    # turning, as fractions of max_omega and press counts
    omega_step: float  # one left/right press
    turn_presses: int  # presses that make the turn rate at a corner
    correction_presses: int  # most presses in one correction tap
    # the person's timing
    reaction_delay: float  # s between what the robot does and what the operator sees
    reaction_delay_sd: float
    press_interval: float  # s between two key presses
    # corners: where the turn begins and ends
    turn_onset_bias: float  # m added to the geometric onset distance (negative: turns late)
    turn_onset_sd: float
    release_bias: float  # rad of heading still to go when releasing, beyond the delay's share
    release_sd: float  # (negative bias: over-steer; positive: under-steer)
    turn_tolerance: float  # m of foreseen offset at the turn's end let pass before re-steering
    slow_down_distance: float  # m before the turn onset where the operator starts slowing
    approach_distance: float  # m before the target where the operator slows to approach speed
    stop_distance: float  # m before the target where the operator presses stop
    stop_distance_sd: float
    # corrections on the straights
    heading_tolerance: float  # rad of heading error let pass without a correction
    lateral_tolerance: float  # m of offset from the corridor centre let pass
    aim_distance: float  # m ahead on the centre line the operator steers back towards
    correction_gain_sd: float  # log-normal spread of a tap's length: under/over-correction
    tap_min: float  # s, shortest correction tap
    tap_max: float  # s, longest correction tap (keeps corrections short episodes)
    settle_time: float  # s the operator watches after a tap or turn before correcting again
    fidget_rate: float  # spontaneous small taps per second on the straights
    # perception
    perception_lateral_sd: float  # m, error in judging the offset from the centre line
    perception_heading_sd: float  # rad, error in judging the heading
    # the device: "keyboard" (commands in key steps) or "joystick" (an analog stick)
    device: str = "keyboard"
    stick_rate: float = 15.0  # Hz, how often the stick is read
    stick_ease: float = 1.0  # s, the stick's smoothing of every change (trapezoid kernel)
    stick_offset_sd: float = 0.0  # of max_omega: the trial's uncentred stick, while driving
    stick_drift_sd: float = 0.0  # of the speed: slow wandering of the stick's push
    stick_drift_time: float = 4.0  # s, correlation time of that wandering

    def __post_init__(self) -> None:
        if self.device not in DEVICES:
            raise ImaError(
                f"operator style '{self.name}': unknown device '{self.device}'",
                key="device",
                hint=f"devices: {', '.join(DEVICES)}",
            )
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ("name", "device"):
                continue
            if not math.isfinite(value):
                raise ImaError(f"operator style '{self.name}': {f.name} is {value}", key=f.name)
            signed = f.name in ("turn_onset_bias", "release_bias")
            if not signed and value < 0:
                raise ImaError(
                    f"operator style '{self.name}': {f.name} = {value} is negative",
                    key=f.name,
                    hint="only turn_onset_bias and release_bias may be negative",
                )
        positive = ("cruise_speed", "turn_speed", "approach_speed", "v_step", "omega_step")
        for key in (*positive, "press_interval", "aim_distance", "tap_min"):
            if getattr(self, key) <= 0:
                raise ImaError(f"operator style '{self.name}': {key} must be > 0", key=key)
        for key in ("cruise_speed", "turn_speed", "approach_speed"):
            if getattr(self, key) > 1:
                raise ImaError(
                    f"operator style '{self.name}': {key} = {getattr(self, key)} exceeds 1",
                    key=key,
                    hint="speeds are fractions of the operator's max_v",
                )
        if self.turn_presses < 1 or self.correction_presses < 1:
            raise ImaError(f"operator style '{self.name}': press counts must be >= 1")
        if self.turn_presses * self.omega_step > 1:
            raise ImaError(
                f"operator style '{self.name}': the turn rate exceeds max_omega",
                key="turn_presses",
            )
        if self.tap_max < self.tap_min:
            raise ImaError(f"operator style '{self.name}': tap_max < tap_min", key="tap_max")
        if self.device == "joystick":
            for key in ("stick_rate", "stick_ease", "stick_drift_time"):
                if getattr(self, key) <= 0:
                    raise ImaError(f"operator style '{self.name}': {key} must be > 0", key=key)

    @property
    def keyboard(self) -> bool:
        """Commands move in key steps (not eased by a stick)."""
        return self.device == "keyboard"


CAREFUL = OperatorStyle(
    name="careful",
    cruise_speed=0.6,
    cruise_speed_sd=0.03,
    turn_speed=0.3,
    approach_speed=0.25,
    v_step=0.04,
    omega_step=0.1,
    turn_presses=3,
    correction_presses=1,
    reaction_delay=0.35,
    reaction_delay_sd=0.04,
    press_interval=0.25,
    turn_onset_bias=0.05,
    turn_onset_sd=0.08,
    release_bias=0.02,
    release_sd=0.03,
    turn_tolerance=0.12,
    slow_down_distance=1.5,
    approach_distance=1.5,
    stop_distance=0.12,
    stop_distance_sd=0.04,
    heading_tolerance=math.radians(5.0),
    lateral_tolerance=0.12,
    aim_distance=2.5,
    correction_gain_sd=0.15,
    tap_min=0.4,
    tap_max=1.2,
    settle_time=2.0,
    fidget_rate=0.0,
    perception_lateral_sd=0.02,
    perception_heading_sd=math.radians(1.0),
)

HASTY = OperatorStyle(
    name="hasty",
    cruise_speed=0.92,
    cruise_speed_sd=0.05,
    turn_speed=0.55,
    approach_speed=0.4,
    v_step=0.1,
    omega_step=0.15,
    turn_presses=4,
    correction_presses=1,
    reaction_delay=0.25,
    reaction_delay_sd=0.05,
    press_interval=0.12,
    turn_onset_bias=-0.1,
    turn_onset_sd=0.12,
    release_bias=-0.05,
    release_sd=0.05,
    turn_tolerance=0.2,
    slow_down_distance=0.6,
    approach_distance=0.8,
    stop_distance=0.15,
    stop_distance_sd=0.06,
    heading_tolerance=math.radians(6.0),
    lateral_tolerance=0.18,
    aim_distance=2.0,
    correction_gain_sd=0.35,
    tap_min=0.3,
    tap_max=1.4,
    settle_time=1.2,
    fidget_rate=0.0,
    perception_lateral_sd=0.04,
    perception_heading_sd=math.radians(2.0),
)

JERKY = OperatorStyle(
    name="jerky",
    cruise_speed=0.75,
    cruise_speed_sd=0.06,
    turn_speed=0.4,
    approach_speed=0.3,
    v_step=0.05,
    omega_step=0.05,
    turn_presses=7,
    correction_presses=2,
    reaction_delay=0.3,
    reaction_delay_sd=0.06,
    press_interval=0.1,
    turn_onset_bias=0.0,
    turn_onset_sd=0.12,
    release_bias=0.0,
    release_sd=0.06,
    turn_tolerance=0.08,
    slow_down_distance=1.0,
    approach_distance=1.0,
    stop_distance=0.12,
    stop_distance_sd=0.05,
    heading_tolerance=math.radians(2.0),
    lateral_tolerance=0.05,
    aim_distance=1.5,
    correction_gain_sd=0.4,
    tap_min=0.15,
    tap_max=0.6,
    settle_time=0.5,
    fidget_rate=0.25,
    perception_lateral_sd=0.03,
    perception_heading_sd=math.radians(1.5),
)

JOYSTICK = OperatorStyle(
    name="joystick",
    cruise_speed=0.65,
    cruise_speed_sd=0.04,
    turn_speed=0.35,
    approach_speed=0.25,
    v_step=0.02,
    omega_step=0.05,
    turn_presses=7,
    correction_presses=3,
    reaction_delay=0.3,
    reaction_delay_sd=0.05,
    press_interval=0.14,
    turn_onset_bias=0.0,
    turn_onset_sd=0.1,
    release_bias=0.0,
    release_sd=0.04,
    turn_tolerance=0.12,
    slow_down_distance=1.2,
    approach_distance=1.5,
    stop_distance=0.12,
    stop_distance_sd=0.04,
    heading_tolerance=math.radians(3.0),
    lateral_tolerance=0.12,
    aim_distance=2.5,
    correction_gain_sd=0.25,
    tap_min=0.5,
    tap_max=1.5,
    settle_time=1.5,
    fidget_rate=0.0,
    perception_lateral_sd=0.03,
    perception_heading_sd=math.radians(1.5),
    device="joystick",
    stick_rate=15.0,
    stick_ease=1.0,
    stick_offset_sd=0.02,
    stick_drift_sd=0.05,
    stick_drift_time=4.0,
)

OPERATOR_STYLES: dict[str, OperatorStyle] = {s.name: s for s in (CAREFUL, HASTY, JERKY, JOYSTICK)}


def get_style(name: str | OperatorStyle) -> OperatorStyle:
    """The style of that name (a style passes through); an unknown name lists the known ones."""
    if isinstance(name, OperatorStyle):
        return name
    try:
        return OPERATOR_STYLES[name]
    except (KeyError, TypeError):
        known = ", ".join(sorted(OPERATOR_STYLES))
        raise ImaError(
            f"unknown operator style {name!r}",
            key="operator",
            hint=f"known styles: {known}",
        ) from None
