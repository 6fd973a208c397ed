"""Reading results the thesis's way: salient features by sensor, and why a trial failed.

The thesis lists a boundary's salient features by sensor ("boundary 1: laser, DMU, hue 1"),
with hue bands numbered 1..10 from 0-0.1 to 0.9-1.0; :func:`by_sensor` does the same with our
candidate names. :func:`diagnose` says for a failed evaluation trial in which episode it
failed and why, from the sequencer's transitions: a boundary's guard fired early (more than
``TOLERANCE`` m of path before the place where the demonstrations turned), late, or never.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from commands.harness.evaluation import EvaluationResult, TrialOutcome, distance_to_path
from commands.harness.trial import POSE_RATE, Ending
from ima.geometry import arclength
from sequencer.fsm.events import StateChange, Trigger

TOLERANCE = 1.5  # m along the mean path within which a guard fired on time

_SENSOR_ORDER = (
    "laser",
    "sonar",
    "compass",
    "DMU",
    "odometry",
    "saturation",
    "brightness",
    "edges",
)


def sensor_of(feature: str) -> str:
    """The thesis's name for a feature's source: 'laser', 'DMU', 'hue 1', ..."""
    head, _, tail = feature.partition(".")
    if head == "hue" and tail.isdigit():
        return f"hue {int(tail) + 1}"
    return {"dmu": "DMU", "odom": "odometry"}.get(head, head)


def by_sensor(features: Iterable[str]) -> str:
    """Features grouped by sensor, non-visual first: "laser, compass, DMU, hue 1, hue 10"."""
    names = {sensor_of(f) for f in features}

    def order(s: str) -> tuple[int, int]:
        if s.startswith("hue "):
            return (len(_SENSOR_ORDER), int(s.split()[1]))
        return (_SENSOR_ORDER.index(s) if s in _SENSOR_ORDER else len(_SENSOR_ORDER) + 1, 0)

    return ", ".join(sorted(names, key=order)) or "none"


def salient_lines(result: object) -> list[str]:
    """ "boundary k: sensors (triggers: ...)" per boundary of a learned model."""
    sel = result.selection  # type: ignore[attr-defined]
    chain = result.chain  # type: ignore[attr-defined]
    lines = []
    for link in chain.links:
        salient = sel.salient.get(link.boundary, [])
        guards = [g.feature for g in link.guards]
        top = ", ".join(guards[:4]) + (f" +{len(guards) - 4}" if len(guards) > 4 else "")
        lines.append(
            f"boundary {link.boundary}: {by_sensor(salient)} "
            f"({len(salient)} salient; guards: {top or 'none'})"
        )
    return lines


def transitions(outcome: TrialOutcome) -> list[StateChange]:
    """The boundary crossings the sequencer reported, in time order."""
    return [c for c in outcome.changes if c.trigger in (Trigger.GUARDS, Trigger.DISTANCE)]


def _along(path: np.ndarray, point: np.ndarray) -> float:
    """Arc length of the point of ``path`` nearest ``point``."""
    d = np.hypot(*(path[:, :2] - point[:2]).T)
    return float(arclength(path)[int(np.argmin(d))])


def diagnose(result: EvaluationResult, outcome: TrialOutcome, offsets: tuple[int, ...]) -> str:
    """In which episode a trial failed and why; ``offsets`` the mean path's episode rows."""
    if outcome.success:
        return "reached"
    path = result.exemplar_path
    s = arclength(path)
    traj = outcome.trajectory
    steps = transitions(outcome)
    why = []
    for step in steps:
        k = step.boundary  # boundary k: e_k -> e_k+1
        if k is None or k >= len(offsets) or len(traj) == 0:
            continue
        i = int(np.clip(round(step.time * POSE_RATE) - 1, 0, len(traj) - 1))
        off_path = float(distance_to_path(traj[i : i + 1], path)[0])
        gap = _along(path, traj[i]) - float(s[offsets[k]])
        if gap < -TOLERANCE:
            why.append(f"boundary {k}'s guard fired {-gap:.1f} m early")
        elif gap > TOLERANCE:
            why.append(f"boundary {k}'s guard fired {gap:.1f} m late")
        elif off_path > TOLERANCE:
            why.append(f"boundary {k} fired {off_path:.1f} m off the path")
    episode = outcome.end_state
    index = len(steps) + 1  # episodes are numbered from 1; each crossing starts the next
    if outcome.ending is Ending.WATCHDOG:
        why.append(f"no guard fired out of {episode}: {outcome.report}")
    elif index < len(offsets) and not why:
        why.append(f"boundary {index}'s guard never fired; {outcome.report}")
    elif not why:
        why.append(
            f"ended in {episode}, {outcome.final_error:.1f} m from the target: {outcome.report}"
        )
    return f"episode {index}: {'; '.join(why)}"


def failures(result: EvaluationResult, offsets: tuple[int, ...]) -> list[dict[str, Any]]:
    """One row per failed trial: index, seed, the episode it failed in and why."""
    rows = []
    for t in result.trials:
        if not t.success:
            text = diagnose(result, t, offsets)
            episode = text.split(":")[0].removeprefix("episode ")
            rows.append({"trial": t.index, "seed": t.seed, "episode": episode, "why": text})
    return rows
