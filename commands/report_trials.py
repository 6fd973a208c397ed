"""An evaluation's trials in the model's ``report.html``: the map, each path, its state changes.

:func:`write_trials` turns evaluation results into the plain ``evaluation.json`` the page reads
(the world's walls, the mean demonstration, each trial's path and where along it the FSM changed
state) and redraws ``report.html`` from the model folder's ``report.json``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from commands.harness.evaluation import EvaluationResult
from commands.harness.trial import POSE_RATE, SUCCESS_RADIUS
from sequencer.learn.report_html import EVALUATION_DATA, REPORT_DATA, write_report_html
from sims.world_file import load_world


def _round(rows: Any, digits: int = 3) -> list[list[float]]:
    return [[round(float(v), digits) for v in row[:2]] for row in rows]


def _scores(t: Any) -> dict[str, Any]:
    """What the trials table shows of a trial besides its ending: where it started, how far it
    strayed from the mean demonstration, what it hit, how long it took."""
    return {
        "start": [round(float(v), 3) for v in t.start],
        "deviation_mean": round(float(t.deviation_mean), 3),
        "deviation_std": round(float(t.deviation_std), 3),
        "collisions": int(t.collisions),
        "time": round(float(t.time), 1),
        "belief": [
            [round(float(stamp), 2), {k: round(float(v), 3) for k, v in p.items()}]
            for stamp, p in getattr(t, "beliefs", [])
        ],
    }


def evaluation_data(results: Sequence[EvaluationResult]) -> dict[str, Any]:
    """The trials of ``results`` (one per policy, one world and route) as plain data."""
    first = results[0]
    world = load_world(first.world_file or first.world)  # a world file's name is no built-in
    policies = []
    for r in results:
        trials = []
        for t in r.trials:
            traj = t.trajectory
            changes = []
            for c in t.changes:
                # the ground-truth pose is sampled at POSE_RATE from the trial's start
                i = min(max(round(c.time * POSE_RATE) - 1, 0), len(traj) - 1) if len(traj) else -1
                x, y = (float(traj[i][0]), float(traj[i][1])) if i >= 0 else (None, None)
                changes.append({"time": round(c.time, 2), "state": c.state,
                                "previous": c.previous, "trigger": str(c.trigger),
                                "boundary": c.boundary, "fired": list(c.fired),
                                "x": x, "y": y})  # fmt: skip
            trials.append(
                {
                    "index": t.index,
                    "success": bool(t.success),
                    "final_error": round(float(t.final_error), 3),
                    "ending": str(t.ending),
                    "trajectory": _round(traj),
                    "changes": changes,
                    **_scores(t),
                }
            )
        policies.append({"policy": r.policy, "trials": trials})
    return {
        "world": first.world,
        "route": first.route,
        "target": [float(v) for v in first.target],
        "radius": SUCCESS_RADIUS,
        "walls": [[round(float(v), 3) for v in s] for s in world.segment_array()],
        "posts": [[round(p.x, 3), round(p.y, 3), round(p.radius, 3)] for p in world.posts],
        "exemplar_path": _round(first.exemplar_path),
        "policies": policies,
    }


def write_trials(model: str | Path, results: Sequence[EvaluationResult]) -> Path | None:
    """Write ``evaluation.json`` and redraw ``report.html`` in the model folder (when the model
    was learned with its report); the page's path, or None."""
    model = Path(model)
    if not results or not (model / REPORT_DATA).exists():
        return None
    data = evaluation_data(results)
    (model / EVALUATION_DATA).write_text(json.dumps(data, separators=(",", ":")))
    return write_report_html(model)
