"""Check a learned model on recordings: where its FSM would fire against where the operator turned.

A user with a real robot's recordings has no simulator to judge a model in. This replays each
recorded trial open loop along its recorded motion: the live feature code
(:func:`sequencer.features.candidates.compute_features`, which the environment agent runs on one
sample at a time; candidates hold no state, so the whole trial at once gives the same numbers)
feeds the FSM runtime sample by sample from where the operator set off (the start of the first
episode), with the odometry's path length as the distance and the trial's clock as the time, as
the sequencer agent feeds it. The runtime's public API only:
``start``, ``locate``, ``update``, ``done``, ``failure``; the filter runtime
(``sequencer.fsm.filter.FilterRuntime``) is fed the odometry's yaw as well.

Each boundary is replayed on its own, as ``benchmarks/learn_routes.py`` replays guards: its
source state started where the operator's episode began (boundary 1: the route from where the
operator set off, located in the initial state), fed until the boundary fires, so that a
boundary fired early open loop (the recorded robot goes on straight) does not make the next one
look late. The whole route is also replayed chained, for where it would have ended.

Each boundary ``k`` of the model is compared with boundary ``k`` of the operator's own motion:
the recording cut into episodes (:func:`sequencer.learn.segment.segment`, on the operator's
``teleop`` command where recorded) and brought to the model's episodes by the learner's split
and merge. For each: the error in metres along the odometry path and in seconds (positive: the
FSM fired after the operator changed motion), ``missed`` when the guards never fired it (the
link fired on distance or time alone, or not at all before the recording ended), ``early``
when it fired more than ``tolerance`` metres before the operator's change. The end likewise:
where the route would have ended against where the operator stopped.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from behaviors.registry import Builtin
from ima.errors import ImaError
from sequencer.features.candidates import FeatureParams, available, compute_features
from sequencer.fsm.events import Trigger
from sequencer.fsm.runtime import FsmRuntime, Transition
from sequencer.fsm.spec import FsmSpec
from sequencer.learn.align import _repair
from sequencer.learn.pipeline import trial_layout
from sequencer.learn.segment import LEFT, RIGHT, STOP, STRAIGHT, segment
from sequencer.learn.trial import Trial

SEQUENCERS = ("fsm", "filter")
EARLY_TOLERANCE = 0.5  # m before the operator's change beyond which a firing is early


class Runtime(Protocol):
    """What the check needs of a sequencer runtime (FsmRuntime and the filter runtime)."""

    @property
    def state(self) -> str: ...

    def start(self, state: str | None = None, progress: float = 0.0) -> None: ...

    def locate(self, features: Any, among: Any = None) -> tuple[str, float]: ...

    def update(self, features: Any, distance: float, time: float) -> Transition | None: ...


@dataclass(frozen=True)
class BoundaryCheck:
    """One boundary of one trial: where the operator changed motion and where the FSM fired."""

    boundary: int
    operator_m: float
    operator_s: float
    fired_m: float | None
    fired_s: float | None
    kind: str | None  # guards / distance / time, None: never fired
    guarded: bool  # the model has guards for this boundary
    missed: bool
    early: bool

    @property
    def error_m(self) -> float | None:
        return None if self.fired_m is None else self.fired_m - self.operator_m

    @property
    def error_s(self) -> float | None:
        return None if self.fired_s is None else self.fired_s - self.operator_s


@dataclass(frozen=True)
class TrialCheck:
    """A whole trial replayed: every boundary, the end, and what the runtime said."""

    trial: str
    boundaries: tuple[BoundaryCheck, ...]
    end_operator_m: float
    end_m: float | None  # where the route would have ended (None: not within the recording)
    length_m: float
    failure: str | None
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def end_error_m(self) -> float | None:
        return None if self.end_m is None else self.end_m - self.end_operator_m

    def to_dict(self) -> dict[str, Any]:
        return {
            "trial": self.trial,
            "boundaries": [
                {
                    "boundary": b.boundary,
                    "operator_m": _r(b.operator_m),
                    "operator_s": _r(b.operator_s),
                    "fired_m": _r(b.fired_m),
                    "fired_s": _r(b.fired_s),
                    "error_m": _r(b.error_m),
                    "error_s": _r(b.error_s),
                    "kind": b.kind,
                    "missed": b.missed,
                    "early": b.early,
                }
                for b in self.boundaries
            ],
            "end_operator_m": _r(self.end_operator_m),
            "end_m": _r(self.end_m),
            "end_error_m": _r(self.end_error_m),
            "length_m": _r(self.length_m),
            "failure": self.failure,
            "notes": list(self.notes),
        }


def _r(x: float | None) -> float | None:
    return None if x is None else round(float(x), 4)


def path_length(trial: Trial) -> np.ndarray:
    """Cumulative odometry path length (m) at each sample, as the sequencer agent sums it."""
    odom = trial.signals.get("odom")
    if odom is None:
        raise ImaError(
            f"trial '{trial.name}' has no odometry ('odom') to measure distance along",
            key="odom",
            hint="a check replays the recorded motion along its odometry: record /odom",
        )
    xy = np.asarray(odom, dtype=float)[:, :2]
    step = np.hypot(*np.diff(xy, axis=0).T)
    step = np.where(np.isfinite(step), step, 0.0)  # a broken reading: go on from the last one
    return np.concatenate([[0.0], np.cumsum(step)])


def _episode_label(behavior: str, params: dict[str, Any]) -> str:
    """The motor state a learned behaviour repeats (the inverse of the chain's BEHAVIOR_OF)."""
    if behavior == Builtin.TURN:
        return LEFT if float(params.get("omega", 0.0)) > 0 else RIGHT
    if behavior == Builtin.STOP:
        return STOP
    return STRAIGHT


def _guard_features(spec: FsmSpec) -> set[str]:
    names = {g.feature for t in spec.transitions for g in t.guards}
    names |= {g.feature for g in spec.end.guards}
    return names


def make_runtime(spec: FsmSpec, sequencer: str = "fsm") -> Runtime:
    """The runtime to replay with: the FSM's, or the filter sequencer's when it is installed."""
    if sequencer == "fsm":
        return FsmRuntime(spec)
    if sequencer == "filter":
        try:
            from sequencer.fsm.filter import FilterRuntime
        except ModuleNotFoundError:
            raise ImaError(
                "the filter sequencer (sequencer.fsm.filter) is not in this installation",
                key="--sequencer",
                hint="check with --sequencer fsm",
            ) from None
        return FilterRuntime(spec)
    raise ImaError(
        f"unknown sequencer '{sequencer}'", key="--sequencer", hint=f"use {' or '.join(SEQUENCERS)}"
    )


def check_trial(
    spec: FsmSpec,
    trial: Trial,
    sequencer: str = "fsm",
    motor: str = "teleop",
    tolerance: float = EARLY_TOLERANCE,
    segment_method: str = "threshold",
) -> TrialCheck:
    """Replay ``trial`` open loop through the model ``spec``; see the module docstring.

    Args:
        spec: the model's FSM.
        trial: one recorded trial (odometry and the drive command at least).
        sequencer: ``fsm`` or ``filter``.
        motor: the motor signal the operator's episodes are cut at (``cmd`` if it is missing).
        tolerance: metres before the operator's change beyond which a firing counts as early.
        segment_method: how the operator's episodes are cut.

    Returns:
        Every boundary's comparison and the end's.
    """
    if abs(trial.tau - spec.tau) > 1e-6:
        raise ImaError(
            f"trial '{trial.name}' is sampled every {trial.tau:.4g} s, the model every "
            f"{spec.tau:.4g} s",
            key="tau",
            hint="load the recording at the model's sample period",
        )
    distance = path_length(trial)
    layout = trial_layout(trial)
    have = set(available(trial.signals, trial.frames is not None, layout))
    lacking = sorted(_guard_features(spec) - have)
    if lacking:
        robot = trial.metadata.get("robot", "unknown")
        raise ImaError(
            f"recording '{trial.name}' (robot {robot}) cannot give the feature(s) "
            f"{', '.join(lacking)} that the model's guards read",
            key="features",
            hint="check a model with recordings of the robot and sensors it was learned on",
        )
    names = sorted(have)
    table = compute_features(trial.signals, trial.frames, names, FeatureParams(), layout)
    values = {n: np.asarray(table[n], dtype=float) for n in names}
    signal = motor if motor in trial.signals else "cmd"
    seg = segment(trial, segment_method, signal)
    target = tuple(_episode_label(s.behavior.name, dict(s.behavior.params)) for s in spec.states)
    eps = [(a, b, lab) for (a, b), lab in zip(seg.episodes, seg.episode_labels, strict=True)]
    notes: list[str] = []
    if tuple(e[2] for e in eps) != target:
        max_len = 0.34 * float(np.median([b - a for a, b, _ in eps]))
        eps, merged, reason = _repair(eps, target, max_len)
        if reason is not None:
            raise ImaError(
                f"recording '{trial.name}': {reason}",
                key="episodes",
                hint="the operator did not drive the model's route here, or the model's episodes "
                "differ; check the recording with `ima inspect`",
            )
        notes.extend(merged)
    yaw = trial.signals["odom"][:, 2] if sequencer == "filter" else None

    def replay(begin: int, state: str | None, boundary: int | None) -> tuple[Runtime, dict]:
        """Feed the runtime from sample ``begin``, started in ``state`` (located in the initial
        state when None); stop at the end, a failure, or when ``boundary`` has fired."""
        rt = make_runtime(spec, sequencer)
        fired: dict[int | str, tuple[float, float, Trigger]] = {}
        for i in range(begin, len(distance)):
            sample = {k: float(v[i]) for k, v in values.items() if math.isfinite(v[i])}
            t = i * trial.tau
            if i == begin:
                if state is None:
                    rt.start(*rt.locate(sample, among=(spec.initial,)))
                else:
                    rt.start(state, 0.0)
            if yaw is not None:
                event = rt.update(sample, float(distance[i]), t, yaw=float(yaw[i]))  # type: ignore[call-arg]
            else:
                event = rt.update(sample, float(distance[i]), t)
            if event is not None:
                key: int | str = "end" if event.kind.ends else event.boundary
                fired.setdefault(key, (float(distance[i]), t, event.kind))
                if event.kind.ends or (boundary is not None and event.boundary == boundary):
                    break
                if boundary is not None:
                    break  # another boundary fired first: this one did not
            if getattr(rt, "failure", None) is not None:
                break
        return rt, fired

    # the whole route, chained: where it would have ended
    rt, chained = replay(eps[0][0], None, None)
    end_m = chained["end"][0] if "end" in chained else None
    failure = getattr(rt, "failure", None)
    checks = []
    for link in spec.transitions:
        b = link.boundary
        start = eps[b][0] if b < len(eps) else eps[-1][1] - 1
        op_m, op_s = float(distance[start]), start * trial.tau
        # each boundary on its own: its source state entered where the operator entered it
        _, alone = replay(eps[b - 1][0], link.source, b) if b > 1 else (None, chained)
        got = alone.get(b)
        guarded = bool(link.guards)
        if got is None:
            checks.append(BoundaryCheck(b, op_m, op_s, None, None, None, guarded, True, False))
            continue
        fm, fs, kind = got
        missed = guarded and kind is not Trigger.GUARDS
        early = fm < op_m - tolerance
        checks.append(BoundaryCheck(b, op_m, op_s, fm, fs, kind.value, guarded, missed, early))
    end_operator = float(distance[eps[-1][1] - 1])
    return TrialCheck(
        trial.name,
        tuple(checks),
        end_operator,
        end_m,
        float(distance[-1]),
        None if failure is None else failure.text(),
        tuple(notes),
    )


@dataclass(frozen=True)
class CheckSummary:
    """Many trials' checks in the figures ``cross_validation.json`` holds."""

    trials: tuple[TrialCheck, ...]

    def errors(self) -> dict[int, list[float]]:
        out: dict[int, list[float]] = {}
        for tc in self.trials:
            for b in tc.boundaries:
                out.setdefault(b.boundary, [])
                if b.error_m is not None:
                    out[b.boundary].append(b.error_m)
        return out

    def to_dict(self) -> dict[str, Any]:
        errs = self.errors()
        flat = [abs(e) for es in errs.values() for e in es]
        ends = [tc.end_error_m for tc in self.trials if tc.end_error_m is not None]
        return {
            "trials": [tc.to_dict() for tc in self.trials],
            "boundaries": [
                {"boundary": b, "errors_m": [round(e, 4) for e in es]}
                for b, es in sorted(errs.items())
            ],
            "median_abs_error_m": _r(float(np.median(flat))) if flat else None,
            "max_abs_error_m": _r(max(flat)) if flat else None,
            "missed": sum(b.missed for tc in self.trials for b in tc.boundaries),
            "early": sum(b.early for tc in self.trials for b in tc.boundaries),
            "end_error_m": [_r(e) for e in ends],
            "not_ended": sum(tc.end_m is None for tc in self.trials),
        }


def check_trials(
    spec: FsmSpec, trials: Sequence[Trial], sequencer: str = "fsm", motor: str = "teleop"
) -> CheckSummary:
    """:func:`check_trial` over every trial."""
    return CheckSummary(tuple(check_trial(spec, t, sequencer, motor) for t in trials))


CROSS_VALIDATION_FILE = "cross_validation.json"


def cross_validate(
    trials: Sequence[Trial], config: Any = None, sequencer: str = "fsm"
) -> dict[str, Any]:
    """Leave one out: learn on every trial but one, check on the one left out, every way round.

    Args:
        trials: the teaching trials (at least three: two to learn from, one to check).
        config: the :class:`~sequencer.learn.pipeline.LearnConfig` to learn with.
        sequencer: the runtime to replay with.

    Returns:
        The figures of ``cross_validation.json``: per trial its check, per boundary the
        errors (m), the median and largest absolute error, misses, early firings, end errors.
    """
    from sequencer.fsm.spec import parse_fsm
    from sequencer.fsm.writer import fsm_text
    from sequencer.learn.compile import compile_chain
    from sequencer.learn.pipeline import learn

    if len(trials) < 3:
        raise ImaError(
            f"{len(trials)} trial(s): cross-validation learns on all but one, so it needs three",
            key="--cross-validate",
            hint="record more trials, or learn without --cross-validate",
        )
    import warnings

    checks = []
    for held in trials:
        rest = [t for t in trials if t is not held]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = learn(rest, config)
        spec = parse_fsm(fsm_text(compile_chain(result.chain)))  # the file's checks, as written
        checks.append(check_trial(spec, held, sequencer, getattr(config, "motor", "teleop")))
    return CheckSummary(tuple(checks)).to_dict()
