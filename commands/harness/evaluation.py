"""Evaluate a taught route the way the thesis did (Chapter VIII): N trials from perturbed starts.

Each trial puts the robot down at a seeded random point on the first episode's part of the mean
demonstrated path (between the route's start and ``max_fraction`` of that episode's length) with
a seeded heading error, or, starting anywhere, in any state, before or after its beginning and
off the centre line (:class:`StartNoise`), and runs it with
:func:`~commands.harness.trial.run_trial` (inline, lockstep: the same agent classes as on the
robot, fast). The world may be changed for the evaluation (``stretch``: corridors longer or
shorter than taught, :mod:`sims.stretch`). Scored per trial: success (final position within
:data:`~commands.harness.trial.SUCCESS_RADIUS` of the route's target), final error, the mean and
spread of the distance from each executed point to the mean demonstrated path, collisions,
time, and how the run ended.

The policies (:class:`~commands.harness.trial.Policy`) all run under the same drive arbiter,
motor schema and reflexes, from the same starts, so their figures sit side by side:

* ``learned``: the learned FSM;
* ``replay``: the mean demonstration's commands, open loop;
* ``odometry``: the mean path followed on odometry, laid down where the start-anywhere matching
  of the learned FSM finds the robot (``oracle_start``: at the true start, ``odometry-oracle``);
* ``distance-chain``: the learned FSM with every guard removed, each boundary at its mean
  demonstrated distance (what the features add to the same behaviours).

:func:`plan_evaluation` draws every trial up front as independent seeded specs;
:func:`evaluate` runs them one after the other.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from commands.harness.pool import TrialPool
from commands.harness.trial import (
    DEFAULT_SEQUENCER,
    SEQUENCERS,
    SUCCESS_RADIUS,
    Ending,
    Policy,
    TrialRun,
    TrialSpec,
)
from ima.errors import ImaError
from ima.geometry import arclength
from sequencer.fsm.events import StateChange
from sequencer.learn.demonstration import read_exemplar, relative
from sims.stretch import Stretch, map_points, stretched_world
from sims.world_file import load_world

Progress = Callable[[str], None]
POLICIES = tuple(p.value for p in Policy)


@dataclass(frozen=True)
class StartNoise:
    """Where evaluation trials start. The thesis's way, the default: uniformly along the first
    ``max_fraction`` of the first episode's path, ``lateral`` m (sd, clipped at
    ``lateral_max``) across it, heading off by up to +/- ``heading_deg``. Starting anywhere:
    ``states`` (0-based episodes, None for every one) picks the state a start is drawn in, and
    ``min_fraction`` < 0 lets a start lie behind the state's beginning (behind the route's
    start, on the line of its first leg, for the first state)."""

    max_fraction: float = 0.6
    heading_deg: float = 12.0
    lateral: float = 0.1
    min_fraction: float = 0.0
    states: tuple[int, ...] | None = (0,)
    lateral_max: float = 0.6

    def __post_init__(self) -> None:
        if not -1.0 <= self.min_fraction <= self.max_fraction <= 1.0:
            raise ImaError(
                f"start fractions [{self.min_fraction}, {self.max_fraction}] are not an "
                "interval within [-1, 1]",
                key="--start-fraction",
            )
        if self.heading_deg < 0 or self.lateral < 0 or self.lateral_max < 0:
            raise ImaError("heading_deg and lateral must be >= 0", key="start")
        if self.states is not None and (not self.states or min(self.states) < 0):
            raise ImaError(f"start states {self.states} must be episodes >= 0", key="--start-in")

    @property
    def first_only(self) -> bool:
        return self.states == (0,) and self.min_fraction >= 0.0


@dataclass(frozen=True)
class Start:
    """One drawn start: the pose, the episode and fraction it was drawn at, the nearest row of
    the mean path and the pose relative to the path's pose there (what an oracle knows)."""

    pose: tuple[float, float, float]
    episode: int
    fraction: float
    row: int
    offset: tuple[float, float, float]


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
    beliefs: list[tuple[float, dict[str, float]]] = field(default_factory=list, repr=False)

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d.pop("trajectory")
        d.pop("beliefs")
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
        beliefs=list(run.beliefs),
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
    world_file: str = ""  # what the trials loaded (a stretched world's file), for the plot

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
    offsets = (first_episode.start or 0, first_episode.stop or len(path))
    return [s.pose for s in draw_starts(path, offsets, trials, seed, noise)]


def draw_starts(
    path: np.ndarray, offsets: tuple[int, ...], trials: int, seed: int, noise: StartNoise
) -> list[Start]:
    """Seeded starts on ``path`` (N, 3), the mean path in the evaluation world, whose episodes
    begin at the rows ``offsets``: per trial a state of ``noise.states``, a place along it,
    an offset across it and a heading error (see :class:`StartNoise`). With the default noise
    the starts are the thesis's, draw for draw."""
    path = np.asarray(path, dtype=float)
    bounds = [*offsets, len(path)]
    states = list(range(len(offsets))) if noise.states is None else list(noise.states)
    if max(states) >= len(offsets):
        raise ImaError(
            f"start state {max(states)} is not an episode of the route (0..{len(offsets) - 1})",
            key="--start-in",
        )
    total = arclength(path)
    rng = np.random.default_rng([seed, 0xE7A1])
    out = []
    for _ in range(trials):
        k = states[0] if len(states) == 1 else int(rng.choice(states))
        a, b = bounds[k], max(bounds[k] + 2, bounds[k + 1])
        leg = path[a:b] if b - a >= 2 else path[:2]
        length = float(arclength(leg)[-1])
        lo, hi = noise.min_fraction * length, noise.max_fraction * length
        along = rng.uniform(lo, hi)
        across = rng.normal(0.0, noise.lateral) if noise.lateral > 0 else 0.0
        across = float(np.clip(across, -noise.lateral_max, noise.lateral_max))
        dtheta = math.radians(rng.uniform(-noise.heading_deg, noise.heading_deg))
        x, y, heading, row = _along(path, total, float(total[a] + along))
        x -= across * math.sin(heading)
        y += across * math.cos(heading)
        pose = (float(x), float(y), float(heading + dtheta))
        rel = relative(path[row], np.asarray([pose]))[0]
        frac = along / length if length > 0 else 0.0
        offset = (float(rel[0]), float(rel[1]), float(math.remainder(rel[2], 2 * math.pi)))
        out.append(Start(pose, k, float(frac), row, offset))
    return out


def _along(path: np.ndarray, s: np.ndarray, at: float) -> tuple[float, float, float, int]:
    """The point ``at`` metres along ``path`` (before its start: on the line of its first
    segment), the heading of the segment there and the nearest row."""
    j = int(np.clip(np.searchsorted(s, at, side="right") - 1, 0, len(path) - 2))
    while j + 1 < len(path) - 1 and s[j + 1] - s[j] < 1e-9:
        j += 1
    seg = path[j + 1, :2] - path[j, :2]
    length = float(np.hypot(*seg)) or 1.0
    frac = (at - s[j]) / length
    x, y = path[j, :2] + frac * seg
    row = int(np.argmin(np.abs(s - np.clip(at, s[0], s[-1]))))
    return float(x), float(y), math.atan2(seg[1], seg[0]), row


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


@dataclass(frozen=True)
class EvaluationPlan:
    """Everything an evaluation runs, decided before the first trial: one seeded, independent
    :class:`~commands.harness.trial.TrialSpec` per trial (map :func:`run_trial` over them in
    any order, on any worker) and what scores them."""

    world: str  # the world's name (its file's, when stretched)
    route: str
    policy: str  # as reported: the policy, ``odometry-oracle`` for the oracle start
    conditions: dict[str, Any]
    target: tuple[float, float]
    path: np.ndarray  # the mean demonstrated path in the evaluation world
    starts: tuple[Start, ...]
    specs: tuple[TrialSpec, ...]


def plan_evaluation(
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
    robot: str = "scooter",
    stretch: Sequence[Stretch] = (),
    oracle_start: bool = False,
    start_state: str | None = None,
    sim: dict[str, Any] | None = None,
    sequencer: str = DEFAULT_SEQUENCER,
) -> EvaluationPlan:
    """The trials of one evaluation (see :func:`evaluate` for the arguments)."""
    if sequencer not in SEQUENCERS:
        raise ImaError(
            f"unknown sequencer '{sequencer}'",
            key="--sequencer",
            hint=f"use {', '.join(SEQUENCERS)}",
        )
    if policy not in POLICIES:
        raise ImaError(
            f"unknown policy '{policy}'", key="--policy", hint=f"use {', '.join(POLICIES)}"
        )
    if trials < 1:
        raise ImaError(f"--trials {trials}: run at least one trial", key="--trials")
    if not 0.0 <= slip < 0.5:
        raise ImaError(f"--slip {slip} is outside [0, 0.5)", key="--slip")
    if oracle_start and policy != Policy.ODOMETRY:
        raise ImaError(
            "--oracle-start lays the odometry baseline's path at the true start",
            key="--oracle-start",
            hint="use it with --policy odometry",
        )
    noise = start_noise or StartNoise()
    fsm_path = Path(fsm_path)
    taught = load_world(world).route(route, key="--route")
    where = str(stretched_world(world, stretch)) if stretch else world
    w = load_world(where)
    r = w.route(route, key="--route")
    if lighting is not None:
        w.lighting(lighting)  # an unknown lighting fails here, naming the known ones
    ex = read_exemplar(fsm_path.parent)
    path = map_points(ex.in_world(taught.start), stretch)
    starts = draw_starts(path, ex.offsets, trials, seed, noise)
    first = start_state or ("initial" if noise.first_only else "auto")
    specs = tuple(
        TrialSpec(
            fsm=fsm_path,
            world=where,
            route=route,
            robot=robot,
            policy=Policy(policy),
            start=start.pose,
            start_state=first,
            seed=seed + i,
            lighting=lighting,
            people=people,
            slip=slip,
            sim=dict(sim or {}),
            oracle=(start.row, *start.offset) if oracle_start else None,
            sequencer=sequencer,
        )
        for i, start in enumerate(starts)
    )
    conditions = {
        "seed": seed,
        "robot": robot,
        "lighting": lighting or r.lighting,
        "people": people,
        "slip": slip,
        "start": asdict(noise),
        "start_state": first,
        "stretch": [s.text() for s in stretch],
        "oracle_start": oracle_start,
        "model": str(fsm_path.parent),
        "taught_on": ex.world,
        "sequencer": sequencer,
        **({"sim": dict(sim)} if sim else {}),
    }
    label = "odometry-oracle" if oracle_start else policy
    if policy == Policy.LEARNED and sequencer != DEFAULT_SEQUENCER:
        label = f"{policy}-{sequencer}"
    return EvaluationPlan(w.name, route, label, conditions, r.target, path, tuple(starts), specs)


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
    stretch: Sequence[Stretch] = (),
    oracle_start: bool = False,
    start_state: str | None = None,
    sim: dict[str, Any] | None = None,
    pool: TrialPool | None = None,
    sequencer: str = DEFAULT_SEQUENCER,
) -> EvaluationResult:
    """Run ``trials`` evaluation trials of ``policy`` on ``world``/``route``; see the module doc.

    ``world`` is a built-in world's name or a world file; ``stretch`` changes its geometry for
    this evaluation (:mod:`sims.stretch`: the mean path and the starts move with it, the model
    does not). ``fsm_path`` is the learned FSM file; the mean demonstration (``exemplar.npz``)
    is read from the same folder. Trial ``i`` uses simulator seed ``seed + i`` and the i-th
    seeded start, the same for every policy. ``start_state`` is where the learned FSM begins
    (``initial`` when every start is on the first state, ``auto`` otherwise); the odometry
    baseline localises itself the same way, or with ``oracle_start`` is told the true start.
    ``sim`` adds simulator parameters (``boxes``, ``walkers``). ``sequencer`` runs the learned
    FSM by its guards (``fsm``) or by the belief over its chain (``filter``; the result's
    policy then reads ``learned-filter`` where that is not the default). The trials run on ``pool``
    (serially when it is None); ``progress(text)`` is called as each one finishes."""
    plan = plan_evaluation(
        world, route, fsm_path, trials, seed, policy, lighting, people, slip, start_noise,
        robot, stretch, oracle_start, start_state, sim, sequencer,
    )  # fmt: skip

    def finished(done: int, total: int) -> None:
        if progress is not None:
            progress(f"{plan.policy} trial {done}/{total} done")

    runs: list[TrialRun] = (pool or TrialPool()).map(plan.specs, finished)
    outcomes = [score(i, run, plan.path) for i, run in enumerate(runs)]
    where = plan.specs[0].world
    return EvaluationResult(
        plan.world, route, plan.policy, plan.conditions, plan.target, plan.path, outcomes, where
    )


# --- the trajectory plot (thesis Fig. 59) ----------------------------------------------------


def plot_trajectories(results: list[EvaluationResult], path: str | Path) -> Path:
    """Walls, the mean demonstrated path, every trial's path and the target's 1.5 m circle; one
    panel per policy, side by side."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not results:
        raise ImaError("nothing to plot: no evaluation results")
    world = load_world(results[0].world_file or results[0].world)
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
