"""The event-behaviour chain e_k = [s_k0, m_k, s_k1] (eqs. 6.14-6.15, Fig. 40).

Nodes are behaviours, edges are SMC events. For episode k: ``precursors`` are the triggers of the
boundary into it (s_k0), ``responses`` the salient responses at that boundary (the sensory
consequences of starting m_k), ``ends_on`` the triggers of the boundary out of it (s_k1, which
are the precursors of e_(k+1)). The behaviour is the episode's canonical motor profile:
``straight`` -> ``move_forward {v}``, a turn -> ``turn {v, omega}``, ``stop`` -> ``stop``, with the
mean command of the exemplar over the episode.

Per episode, duration and distance travelled (mean, std, max over trials) bound the watchdog and
end the final episode; distance is the path length of ``odom`` [x, y] (``pose`` when there is no
odometry, the integral of |v| otherwise). The signature is the exemplar's mean of the salient
features over the episode; the profile samples the same features at :data:`PROFILE_POINTS`
places along it. Starting anywhere matches the live features to the profiles, which says both
the state and how far along it the robot stands: the end of a turn and the start of the straight
after it look alike, and only the profile tells them apart from the straight's later views.
Relative features (odometry, integrated DMU: zero wherever the robot was put down) are left out
of both, since their value says nothing about where on the route the robot is. A boundary's
guards vote with weights proportional to their detectors' consistency across trials (see
:mod:`sequencer.learn.select`), normalised to sum to one.

A straight episode also gets the compass heading the trials held over it, where the compass was
steady and the trials agree (:mod:`sequencer.features.heading`): without walls to centre on, that is
what keeps the robot on the path after a heading error at the start or a turn that ended short.

Each link also carries the distance travelled in the source state as a prior on where its
guards fire (odometry: a relative signal, "the change since the state was entered"): a window
from ``arm_distance``, the shortest demonstration less a margin, to ``max_distance``, the longest
plus a margin, in which the guards' vote decides as learned; outside it only strong evidence
fires the link (see :mod:`sequencer.fsm.runtime`), and at ``max_distance`` it fires on distance
alone if its guards have stayed silent. The margins widen with the distance's uncertainty:
``max(ARM_STD * std, fraction * mean, ARM_MIN)``, ``ARM_FRACTION`` of the mean below and
``MAX_FRACTION`` above. The demonstrations agree to a few tenths of a metre, but the odometry
that measures it live over-reads by a sixth on slipping wheels, and the corridor may be longer
or shorter than where it was taught. A guard whose learned level is met in a lighting it was not
taught in can then fire early only if it is met outright; one that never comes no longer stops
the route. A ``stop`` episode (the robot stands; no distance accrues) is left on its mean
duration instead (``max_duration``). A boundary that has no guards has nothing to wait for: it
fires at the mean distance (``arm_distance`` 0, ``max_distance`` the mean), as the end does
without guards and as the distance chain does at every boundary.

The route's end is learned like the boundaries: the precursors of the final stop
(:func:`~sequencer.learn.select.end_precursors`) are the end guards, voting by weight, with the
final episode's distance window around them and its mean distance as the fallback. What
announces the target comes before it (a wall closing in beside the robot a metre and a half
short of the lobby): ``end_lead`` is how far on the demonstrations went after the guards' vote
passed (their median over the trials, the guards run over each trial as they will live), and the
robot drives that much further before it stops.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from itertools import pairwise

import numpy as np

from behaviors.registry import Builtin
from ima.geometry import circular_mean, wrap
from sequencer.features.candidates import is_candidate, is_relative
from sequencer.features.detectors import Detector, DetectorSpec
from sequencer.features.heading import LearnedHeading, learned_heading
from sequencer.learn.exemplar import Exemplar
from sequencer.learn.normalise import Normalised
from sequencer.learn.segment import LEFT, RIGHT, STOP, STRAIGHT
from sequencer.learn.select import RESPONSE, Selection
from sequencer.learn.trial import Trial, odometer

BEHAVIOR_OF = {
    STRAIGHT: Builtin.MOVE_FORWARD,
    LEFT: Builtin.TURN,
    RIGHT: Builtin.TURN,
    STOP: Builtin.STOP,
}
ARM_STD = 3.0  # demonstrations' s.d. of the distance in the state
ARM_FRACTION = 0.3  # of the mean distance in the state, below the shortest demonstration
MAX_FRACTION = 0.4  # of the mean distance in the state, beyond the longest demonstration
END_FRACTION = 0.6  # the same for the end: where the final state began is a boundary's estimate
ARM_MIN = 0.5  # m
PROFILE_POINTS = 8  # places along an episode where its profile samples the exemplar
TURNED = 0.35  # rad: a turn that turns this much is placed along by its angle, not its distance


@dataclass(frozen=True)
class Stats:
    mean: float
    std: float
    max: float
    min: float = 0.0

    @classmethod
    def of(cls, values: Sequence[float]) -> Stats:
        a = np.asarray(values, dtype=float)
        return cls(float(a.mean()), float(a.std()), float(a.max()), float(a.min()))


@dataclass
class EpisodeNode:
    index: int
    name: str
    label: str
    behavior: str
    params: dict[str, float]
    duration: Stats
    distance: Stats
    signature: dict[str, float]
    precursors: list[str] = field(default_factory=list)
    responses: list[str] = field(default_factory=list)
    ends_on: list[str] = field(default_factory=list)
    heading: LearnedHeading | None = None
    profile: Profile | None = None
    rotation: Stats | None = None


@dataclass(frozen=True)
class Profile:
    """The exemplar's features at fractions ``at`` of an episode (bin means, circular where the
    feature is); ``spread``: how far the trials stray from them there (the filter sequencer's
    observation noise); ``heading``: the yaw the trials held there, in the route's frame."""

    at: tuple[float, ...]
    values: dict[str, tuple[float, ...]]
    spread: dict[str, tuple[float, ...]] = field(default_factory=dict)
    heading: tuple[float, ...] | None = None


def episode_profile(
    mean: np.ndarray,
    periods: np.ndarray,
    columns: Mapping[str, int],
    points: int = PROFILE_POINTS,
    trials: np.ndarray | None = None,
    heading: np.ndarray | None = None,
    place: np.ndarray | None = None,
) -> Profile:
    """The profile of one episode's exemplar ``mean`` (n, F): ``points`` equal bins (fewer when
    the episode is shorter), each feature's mean over each bin.

    Args:
        mean: the exemplar over the episode, (n, F).
        periods: each column's circular period (NaN for a linear one).
        columns: the profiled features and their columns.
        points: how many bins at most.
        trials: the normalised trials over the episode, (M, n, F): gives each bin's spread, the
            RMS over trials and samples of their (wrapped) difference from the bin's mean.
        heading: each trial's yaw over the episode in the route's frame, (M, n): its bin means.
        place: how far along the episode each sample is, as a fraction of its progress (of the
            distance driven, the angle turned): each bin's ``at`` is its mean, so that a live
            place read off odometry finds the bin it is in however the speed varied. Without
            it, the fraction of the samples.

    Returns:
        The profile, with ``spread`` and ``heading`` where their inputs were given.
    """
    n = len(mean)
    k = max(1, min(points, n))
    edges = np.linspace(0, n, k + 1).round().astype(int)
    spans = list(pairwise(edges))
    if place is None:
        at = [float((a + b) / 2 / n) for a, b in spans]
    else:
        at = [float(place[a:b].mean()) for a, b in spans]
    if n >= 3:  # the episode's two ends too: what the robot sees as it crosses a boundary
        spans = [(0, 1), *spans, (n - 1, n)]
        at = [0.0, *(float(np.clip(a, 1e-3, 1 - 1e-3)) for a in at), 1.0]
    for i in range(1, len(at)):  # strictly ascending, as the file requires
        at[i] = max(at[i], at[i - 1] + 1e-4)
    at = [min(a, 1.0 - 1e-4 * (len(at) - 1 - i)) for i, a in enumerate(at)]
    values: dict[str, tuple[float, ...]] = {}
    spread: dict[str, tuple[float, ...]] = {}
    for f, j in columns.items():
        p = float(periods[j])
        bins = [mean[a:b, j] for a, b in spans]
        centre = [float(circular_mean(x, p) if np.isfinite(p) else x.mean()) for x in bins]
        values[f] = tuple(centre)
        if trials is not None:
            sd = []
            for (a, b), c in zip(spans, centre, strict=True):
                d = trials[:, a:b, j] - c
                if np.isfinite(p):
                    d = wrap(d, p)
                sd.append(float(np.sqrt(np.nanmean(d**2))) if np.isfinite(d).any() else 0.0)
            if n >= 3 and len(sd) >= 3:  # an end is one sample: it strays as its bin does
                sd[0], sd[-1] = max(sd[0], sd[1]), max(sd[-1], sd[-2])
            spread[f] = tuple(sd)
    track = None
    if heading is not None:
        track = tuple(
            float(wrap(circular_mean(heading[:, a:b].ravel(), 2 * np.pi))) for a, b in spans
        )
    return Profile(tuple(at), values, spread, track)


def progress_track(
    trials: Mapping[str, Trial],
    spans: Mapping[str, tuple[int, int]],
    n: int,
    turned: np.ndarray | None = None,
) -> np.ndarray:
    """How far along an episode each of its ``n`` normalised samples is, as a fraction: of the
    distance driven (each trial's odometer over its span, resampled as the features are, then
    averaged), or of the angle turned when ``turned`` (the trials' yaw tracks, (M, n)) is
    given."""
    fractions = []
    if turned is not None:
        for h in turned:
            u = np.unwrap(h) - np.unwrap(h)[0]
            total = u[-1]
            fractions.append(u / total if abs(total) > 1e-6 else np.linspace(0.0, 1.0, n))
    else:
        for t, (a, b) in spans.items():
            odo = odometer(trials[t])[a:b]
            odo = odo - odo[0] if len(odo) else odo
            if len(odo) < 2 or odo[-1] <= 1e-6:
                fractions.append(np.linspace(0.0, 1.0, n))
                continue
            x = np.linspace(0.0, len(odo) - 1, n)
            fractions.append(np.interp(x, np.arange(len(odo)), odo / odo[-1]))
    return np.clip(np.mean(fractions, axis=0), 0.0, 1.0)


HEADING_SIGNALS = ("odom.theta", "dmu.yaw")  # the yaw the heading track is read from


def route_headings(nz: Normalised) -> np.ndarray | None:
    """Each trial's yaw along the normalised route, (M, L), in the route's frame: 0 is the way
    its first leg ran (the trial's circular mean yaw over the first episode), so that the
    trials' own start headings cancel. None without odometry or DMU yaw."""
    name = next((n for n in HEADING_SIGNALS if n in nz.names), None)
    if name is None:
        return None
    yaw = nz.data[:, :, nz.column(name)]
    if not np.isfinite(yaw).all():
        return None
    first = nz.lengths[0]
    ref = circular_mean(yaw[:, :first], 2 * np.pi, axis=1)
    return np.asarray(wrap(yaw - ref[:, None]), dtype=float)


def rotation_of(headings: np.ndarray) -> Stats:
    """How far the trials turned over an episode (rad, left positive): (M, n) yaw tracks."""
    turned = [float(np.unwrap(h)[-1] - np.unwrap(h)[0]) if len(h) else 0.0 for h in headings]
    return Stats.of(turned)


@dataclass
class Link:
    boundary: int
    source: str
    dest: str
    guards: list[DetectorSpec]
    vote: float = 0.5
    arm_distance: float = 0.0
    max_distance: float | None = None
    max_duration: float | None = None
    agree: int = 1  # guards that must have fired for the vote to count


AGREE = 2  # a learned vote needs two of its guards (where it has two): see FsmRuntime


def distance_bounds(d: Stats, beyond: float = MAX_FRACTION) -> tuple[float, float]:
    """(arm_distance, max_distance) of a link leaving a state with distance stats ``d``;
    ``beyond``: the fraction of the mean the window reaches past the longest demonstration."""
    low = max(ARM_STD * d.std, ARM_FRACTION * d.mean, ARM_MIN)
    high = max(ARM_STD * d.std, beyond * d.mean, ARM_MIN)
    return max(0.0, d.min - low), d.max + high


@dataclass
class Chain:
    world: str
    route: str
    tau: float
    nodes: list[EpisodeNode]
    links: list[Link]
    end_distance: Stats
    end_guards: list[DetectorSpec] = field(default_factory=list)
    end_vote: float = 0.5
    end_lead: float = 0.0
    end_agree: int = 1


def _relative(name: str) -> bool:
    return is_candidate(name) and is_relative(name)


def travelled(trial: Trial, start: int, stop: int) -> float:
    """The distance from sample ``start`` to sample ``stop - 1``, on the trial's odometer."""
    if stop - 1 <= start:
        return 0.0
    d = odometer(trial)
    return float(d[stop - 1] - d[start])


def behavior_of(label: str, v: float, omega: float) -> tuple[str, dict[str, float]]:
    name = BEHAVIOR_OF[label]
    if name == Builtin.MOVE_FORWARD:
        return name, {"v": round(v, 4)}
    if name == Builtin.TURN:
        return name, {"v": round(v, 4), "omega": round(omega, 4)}
    return name, {}


def end_lead(
    trials: Mapping[str, Trial],
    episodes: Mapping[str, Sequence[tuple[int, int]]],
    features: Mapping[str, np.ndarray],
    names: Sequence[str],
    guards: Sequence[DetectorSpec],
    vote: float,
    agree: int = 1,
) -> float:
    """Median over the trials of the distance from where the end guards' vote passes (with
    ``agree`` of them fired) in the final episode to the stop (0 when it passes in none)."""
    if not guards:
        return 0.0
    total = sum(g.weight for g in guards) or 1.0
    leads = []
    for t, eps in episodes.items():
        a, b = eps[-1]
        x = features[t]
        cols = [list(names).index(g.feature) for g in guards]
        dets = [Detector(g) for g in guards]
        for det, j in zip(dets, cols, strict=True):
            det.reset(float(x[a, j]) if det.spec.form == "change" else None)
        for i in range(a, b):
            for det, j in zip(dets, cols, strict=True):
                det.update(float(x[i, j]))
            fired = [d for d in dets if d.fired]
            if len(fired) < min(agree, len(dets)):
                continue
            if sum(d.spec.weight for d in fired) / total >= vote - 1e-9:
                leads.append(travelled(trials[t], i, b))
                break
    return float(np.median(leads)) if leads else 0.0


def build_chain(
    trials: Mapping[str, Trial],
    episodes: Mapping[str, Sequence[tuple[int, int]]],
    ex: Exemplar,
    selection: Selection,
    vote: float = 0.5,
    features: Mapping[str, np.ndarray] | None = None,
) -> Chain:
    nz = ex.normalised
    first = next(iter(trials.values()))
    salient = sorted({n for names in selection.salient.values() for n in names})
    watched = [n for n in (salient or nz.names) if not _relative(n)]
    headings = route_headings(nz)
    nodes: list[EpisodeNode] = []
    for k, (label, off, n) in enumerate(zip(nz.labels, nz.offsets, nz.lengths, strict=True)):
        motor = ex.motor[off : off + n]
        behavior, params = behavior_of(label, float(motor[:, 0].mean()), float(motor[:, 1].mean()))
        sig = {}
        for f in watched:
            j = nz.column(f)
            x = ex.mean[off : off + n, j]
            p = nz.periods[j]
            sig[f] = float(circular_mean(x, float(p)) if np.isfinite(p) else x.mean())
        durations = [(eps[k][1] - eps[k][0]) * trials[t].tau for t, eps in episodes.items()]
        distances = [travelled(trials[t], *eps[k]) for t, eps in episodes.items()]
        heading = None
        if label == STRAIGHT and all("compass" in trials[t].signals for t in episodes):
            heading = learned_heading(
                [trials[t].signals["compass"][slice(*eps[k])] for t, eps in episodes.items()]
            )
        columns = {f: nz.column(f) for f in watched}
        track = None if headings is None else headings[:, off : off + n]
        rotation = None if track is None else rotation_of(track)
        spans = {t: eps[k] for t, eps in episodes.items()}
        if behavior == Builtin.STOP:
            place = None  # standing: the fraction of the time
        elif behavior == Builtin.TURN and rotation is not None and abs(rotation.mean) >= TURNED:
            place = progress_track(trials, spans, n, turned=track)
        else:
            place = progress_track(trials, spans, n)
        nodes.append(
            EpisodeNode(
                k + 1,
                f"e{k + 1}",
                label,
                behavior,
                params,
                Stats.of(durations),
                Stats.of(distances),
                sig,
                heading=heading,
                profile=episode_profile(
                    ex.mean[off : off + n],
                    nz.periods,
                    columns,
                    trials=nz.data[:, off : off + n],
                    heading=track,
                    place=place,
                ),
                rotation=rotation,
            )
        )
    links = []
    for k in range(1, len(nodes)):
        trig = selection.triggers(k)
        total = sum(u.spec.weight for u in trig) or 1.0
        guards = [replace(u.spec, weight=round(u.spec.weight / total, 4)) for u in trig]
        source = nodes[k - 1]
        agree = min(AGREE, len(guards)) or 1
        if source.behavior == Builtin.STOP:  # standing: no distance accrues, the pause is timed
            link = Link(k, source.name, nodes[k].name, guards, vote, 0.0, None, agree=agree)
            link.max_duration = max(source.duration.mean, 1e-3)
        elif not guards:  # nothing to wait for: the demonstrations' mean
            most = max(source.distance.mean, 1e-3)
            link = Link(k, source.name, nodes[k].name, guards, vote, 0.0, most)
        else:
            arm, most = distance_bounds(source.distance)
            link = Link(k, source.name, nodes[k].name, guards, vote, arm, most, agree=agree)
        links.append(link)
        nodes[k].precursors = [g.feature for g in guards]
        nodes[k - 1].ends_on = [g.feature for g in guards]
        nodes[k].responses = [
            f for f in selection.salient.get(k, []) if selection.roles.get((k, f)) == RESPONSE
        ]
    last = nodes[-1]
    total = sum(u.spec.weight for u in selection.end) or 1.0
    end = [replace(u.spec, weight=round(u.spec.weight / total, 4)) for u in selection.end]
    last.ends_on = [g.feature for g in end]
    lead = 0.0
    end_agree = min(AGREE, len(end)) or 1
    if features is not None:
        lead = end_lead(trials, episodes, features, nz.names, end, vote, end_agree)
    return Chain(
        world=str(first.metadata.get("world", "")),
        route=str(first.metadata.get("route", "")),
        tau=float(first.tau),
        nodes=nodes,
        links=links,
        end_distance=last.distance,
        end_guards=end,
        end_vote=vote,
        end_lead=round(lead, 4),
        end_agree=end_agree,
    )
