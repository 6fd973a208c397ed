"""Evaluate a taught route the way the thesis did (Chapter VIII): N trials from perturbed starts.

Each trial puts the robot down at a seeded random point on the first episode's part of the mean
demonstrated path (between the route's start and ``max_fraction`` of that episode's length) with
a seeded heading error and runs it with :func:`~commands.harness.trial.run_trial` (inline,
lockstep: the same agent classes as on the robot, fast). Scored per trial: success (final
position within :data:`~commands.harness.trial.SUCCESS_RADIUS` of the route's target), final
error, the mean and spread of the distance from each executed point to the mean demonstrated
path, collisions, time, and how the run ended. The policy is the learned chain or a baseline;
all run under the same drive arbiter and reflexes, from the same starts, so their figures sit
side by side.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from commands.harness.trial import (
    SUCCESS_RADIUS,
    Ending,
    Policy,
    TrialRun,
    TrialSpec,
    run_trial,
)
from ima.errors import ImaError
from ima.geometry import arclength
from sequencer.fsm.events import StateChange
from sequencer.learn.demonstration import read_exemplar
from sims.world_file import load_world

Progress = Callable[[str], None]
POLICIES = tuple(p.value for p in Policy)


@dataclass(frozen=True)
class StartNoise:
    """Where evaluation trials start: uniformly along the first ``max_fraction`` of the first
    episode's path, ``lateral`` m (sd) across it, heading off by up to +/- ``heading_deg``."""

    max_fraction: float = 0.6
    heading_deg: float = 12.0
    lateral: float = 0.1

    def __post_init__(self) -> None:
        if not 0.0 <= self.max_fraction <= 1.0:
            raise ImaError(f"max_fraction {self.max_fraction} is outside [0, 1]", key="start")
        if self.heading_deg < 0 or self.lateral < 0:
            raise ImaError("heading_deg and lateral must be >= 0", key="start")


@dataclass
class TrialOutcome:
    """One evaluation trial, scored; ``trajectory`` is the ground truth (N, 3) at 10 Hz."""

    index: int
    seed: int
    start: tuple[float, float, float]
    success: bool
    final_error: float
    deviation_mean: float
    deviation_std: float
    collisions: int
    time: float
    ending: Ending
    end_state: str
    report: str
    wall_seconds: float = 0.0
    changes: list[StateChange] = field(default_factory=list)
    trajectory: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)), repr=False)

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d.pop("trajectory")
        d["ending"] = str(self.ending)
        d["changes"] = [str(c) for c in self.changes]
        d["start"] = [round(v, 4) for v in self.start]
        for k in ("final_error", "deviation_mean", "deviation_std", "time", "wall_seconds"):
            d[k] = round(float(d[k]), 4)
        return d


def score(index: int, run: TrialRun, path: np.ndarray) -> TrialOutcome:
    """A trial's figures against the mean demonstrated ``path`` (in the evaluation world)."""
    traj = run.trajectory
    start = run.spec.start or (math.nan, math.nan, math.nan)
    dev = distance_to_path(traj, path) if len(traj) else np.zeros(1)
    return TrialOutcome(
        index=index,
        seed=run.spec.seed,
        start=start,
        success=run.success,
        final_error=run.final_error,
        deviation_mean=float(dev.mean()),
        deviation_std=float(dev.std()),
        collisions=run.collisions,
        time=run.time,
        ending=run.ending,
        end_state=run.end_state,
        report=run.report,
        wall_seconds=run.wall_seconds,
        changes=list(run.changes),
        trajectory=traj,
    )


@dataclass
class EvaluationResult:
    world: str
    route: str
    policy: str
    conditions: dict[str, Any]
    target: tuple[float, float]
    exemplar_path: np.ndarray  # in the evaluation world
    trials: list[TrialOutcome]

    @property
    def successes(self) -> int:
        return sum(t.success for t in self.trials)

    def summary(self) -> dict[str, Any]:
        n = len(self.trials)
        dev = np.array([t.deviation_mean for t in self.trials]) if n else np.zeros(0)
        err = np.array([t.final_error for t in self.trials]) if n else np.zeros(0)
        return {
            "world": self.world,
            "route": self.route,
            "policy": self.policy,
            "trials": n,
            "successes": self.successes,
            "success_rate": round(self.successes / n, 3) if n else 0.0,
            "collisions": sum(t.collisions for t in self.trials),
            "final_error_mean": round(float(err.mean()), 3) if n else None,
            "final_error_max": round(float(err.max()), 3) if n else None,
            "deviation_mean": round(float(dev.mean()), 3) if n else None,
            "time_mean": round(float(np.mean([t.time for t in self.trials])), 2) if n else None,
            "conditions": self.conditions,
        }

    def table(self) -> str:
        """The per-trial table and a totals line, as a terminal shows them."""
        head = (
            f"{'trial':>5} {'seed':>5} {'ok':>3} {'final m':>8} {'dev m':>6} {'sd m':>5} "
            f"{'hits':>4} {'time s':>7}  ended"
        )
        rows = [f"{self.policy} on {self.world}/{self.route}", head]
        for t in self.trials:
            rows.append(
                f"{t.index:>5} {t.seed:>5} {'yes' if t.success else 'no':>3} {t.final_error:8.2f}"
                f" {t.deviation_mean:6.2f} {t.deviation_std:5.2f} {t.collisions:>4}"
                f" {t.time:7.1f}  {f'{t.end_state}: ' if t.end_state else ''}{t.report}"
            )
        s = self.summary()
        rows.append(
            f"total: {s['successes']}/{s['trials']} within {SUCCESS_RADIUS} m, "
            f"{s['collisions']} collision(s), mean final error {s['final_error_mean']} m, "
            f"mean deviation {s['deviation_mean']} m"
        )
        return "\n".join(rows)


# --- starts and metrics ----------------------------------------------------------------------


def start_poses(
    path: np.ndarray, first_episode: slice, trials: int, seed: int, noise: StartNoise
) -> list[tuple[float, float, float]]:
    """Seeded starts on the first episode's part of ``path`` (N, 3), as the thesis put Scooter
    down: anywhere along the first leg up to ``max_fraction`` of it, heading off by a little."""
    leg = np.asarray(path, dtype=float)[first_episode]
    if len(leg) < 2:
        leg = np.asarray(path, dtype=float)[:2]
    s = arclength(leg)
    rng = np.random.default_rng([seed, 0xE7A1])
    out = []
    for _ in range(trials):
        along = rng.uniform(0.0, noise.max_fraction * s[-1])
        across = rng.normal(0.0, noise.lateral) if noise.lateral > 0 else 0.0
        dtheta = math.radians(rng.uniform(-noise.heading_deg, noise.heading_deg))
        j = int(np.clip(np.searchsorted(s, along, side="right") - 1, 0, len(leg) - 2))
        seg = leg[j + 1, :2] - leg[j, :2]
        length = float(np.hypot(*seg)) or 1.0
        frac = (along - s[j]) / length
        x, y = leg[j, :2] + frac * seg
        heading = math.atan2(seg[1], seg[0])
        x -= across * math.sin(heading)
        y += across * math.cos(heading)
        out.append((float(x), float(y), float(heading + dtheta)))
    return out


def distance_to_path(points: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Distance from each point (N, 2+) to the polyline ``path`` (M, 2+)."""
    p = np.asarray(points, dtype=float)[:, None, :2]
    a = np.asarray(path, dtype=float)[:-1, :2][None]
    b = np.asarray(path, dtype=float)[1:, :2][None]
    if a.shape[1] == 0:
        return np.hypot(*(p[:, 0] - np.asarray(path, dtype=float)[0, :2]).T)
    ab = b - a
    denom = np.maximum((ab**2).sum(-1), 1e-12)
    t = np.clip(((p - a) * ab).sum(-1) / denom, 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.sqrt(((p - closest) ** 2).sum(-1)).min(axis=1)


# --- the whole evaluation --------------------------------------------------------------------


def evaluate(
    world: str,
    route: str,
    fsm_path: str | Path,
    trials: int = 10,
    seed: int = 0,
    policy: str = "learned",
    lighting: str | None = None,
    people: bool = True,
    slip: float = 0.0,
    start_noise: StartNoise | None = None,
    progress: Progress | None = None,
    robot: str = "scooter",
) -> EvaluationResult:
    """Run ``trials`` evaluation trials of ``policy`` on ``world``/``route``; see the module doc.

    ``world`` is a built-in world's name or a world file. ``fsm_path`` is the learned FSM file;
    the mean demonstration (``exemplar.npz``) is read from the same folder. Trial ``i`` uses
    simulator seed ``seed + i`` and the i-th seeded start, the same for every policy."""
    if policy not in POLICIES:
        raise ImaError(
            f"unknown policy '{policy}'", key="--policy", hint=f"use {', '.join(POLICIES)}"
        )
    if trials < 1:
        raise ImaError(f"--trials {trials}: run at least one trial", key="--trials")
    if not 0.0 <= slip < 0.5:
        raise ImaError(f"--slip {slip} is outside [0, 0.5)", key="--slip")
    noise = start_noise or StartNoise()
    fsm_path = Path(fsm_path)
    w = load_world(world)
    r = w.route(route, key="--route")
    if lighting is not None:
        w.lighting(lighting)  # an unknown lighting fails here, naming the known ones
    ex = read_exemplar(fsm_path.parent)
    path = ex.in_world(r.start)
    starts = start_poses(path, ex.episode(0), trials, seed, noise)
    outcomes = []
    for i, start in enumerate(starts):
        if progress is not None:
            progress(f"{policy} trial {i + 1}/{trials}")
        spec = TrialSpec(
            fsm=fsm_path,
            world=world,
            route=route,
            robot=robot,
            policy=Policy(policy),
            start=start,
            seed=seed + i,
            lighting=lighting,
            people=people,
            slip=slip,
        )
        outcomes.append(score(i, run_trial(spec), path))
    conditions = {
        "seed": seed,
        "robot": robot,
        "lighting": lighting or r.lighting,
        "people": people,
        "slip": slip,
        "start": asdict(noise),
        "model": str(fsm_path.parent),
        "taught_on": ex.world,
    }
    return EvaluationResult(w.name, route, policy, conditions, r.target, path, outcomes)


# --- the trajectory plot (thesis Fig. 59) ----------------------------------------------------


def plot_trajectories(results: list[EvaluationResult], path: str | Path) -> Path:
    """Walls, the mean demonstrated path, every trial's path and the target's 1.5 m circle; one
    panel per policy, side by side."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not results:
        raise ImaError("nothing to plot: no evaluation results")
    world = load_world(results[0].world)
    seg = world.segment_array()
    pts = np.vstack([r.exemplar_path[:, :2] for r in results])
    for r in results:
        for t in r.trials:
            if len(t.trajectory):
                pts = np.vstack([pts, t.trajectory[:, :2]])
    lo, hi = pts.min(axis=0) - 3.0, pts.max(axis=0) + 3.0
    fig, axes = plt.subplots(1, len(results), figsize=(5.0 * len(results), 5.0), squeeze=False)
    for ax, r in zip(axes[0], results, strict=True):
        for x0, y0, x1, y1 in seg:
            ax.plot([x0, x1], [y0, y1], color="0.25", lw=1.2)
        named: set[bool] = set()  # outcomes already in the legend: one entry each, not per trial
        for t in r.trials:
            if len(t.trajectory):
                colour, outcome = ("tab:blue", "success") if t.success else ("tab:red", "failure")
                label = None if t.success in named else f"trial path: {outcome}"
                named.add(t.success)
                ax.plot(*t.trajectory[:, :2].T, color=colour, lw=0.8, alpha=0.8, label=label)
                ax.plot(*t.start[:2], marker="o", ms=3, color=colour)
        if named:
            start = "start (colour: outcome)"
            ax.plot([], [], marker="o", ms=3, ls="none", color="0.4", label=start)
        ax.plot(*r.exemplar_path[:, :2].T, color="k", lw=2.0, ls="--", label="mean demonstration")
        ax.add_patch(plt.Circle(r.target, SUCCESS_RADIUS, fill=False, color="tab:green", lw=1.5))
        ax.plot(*r.target, marker="x", color="tab:green", ms=8, label="target")
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_title(f"{r.policy}: {r.successes}/{len(r.trials)} on {r.world}/{r.route}")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(loc="best", fontsize=7)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
