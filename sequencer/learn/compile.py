"""The chain compiled into its FSM: states, transitions with their guards, the end.

The file's schema is :mod:`sequencer.fsm.spec`'s; this module builds the machine a learned
:class:`~sequencer.learn.chain.Chain` stands for, as the reader's own
:class:`~sequencer.fsm.spec.FsmSpec`, and :func:`sequencer.fsm.writer.write_fsm_spec` writes it.
Figures are rounded to six places here, once, so that the machine written is the machine read.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from sequencer.features.candidates import period_of
from sequencer.features.detectors import DetectorSpec
from sequencer.fsm.spec import (
    BehaviorRef,
    EndSpec,
    FsmSpec,
    ProfileSpec,
    StateSpec,
    TransitionSpec,
)
from sequencer.fsm.writer import write_fsm_spec
from sequencer.learn.chain import (
    END_FRACTION,
    Chain,
    EpisodeNode,
    Profile,
    Stats,
    distance_bounds,
)

COMMENT = "learned by `ima learn`; data only, read with sequencer.fsm.spec.read_fsm"


def _r(x: float) -> float:
    return float(round(float(x), 6))


def _rs(values: tuple[float, ...]) -> tuple[float, ...]:
    return tuple(_r(v) for v in values)


def _guard(g: DetectorSpec) -> DetectorSpec:
    return replace(
        g,
        level=_r(g.level),
        before=_r(g.before),
        after=_r(g.after),
        tolerance=_r(g.tolerance),
        smoothing=int(g.smoothing),
        confirm=int(g.confirm),
        weight=_r(g.weight),
        period=period_of(g.feature),
    )


def _profile(p: Profile) -> ProfileSpec:
    return ProfileSpec(
        at=_rs(p.at),
        features={f: _rs(vs) for f, vs in p.values.items()},
        spread={f: _rs(vs) for f, vs in p.spread.items()},
        heading=None if p.heading is None else _rs(p.heading),
    )


def _stats(s: Stats) -> dict[str, float]:
    return {"mean": _r(s.mean), "max": _r(s.max), "std": _r(s.std)}


def _state(n: EpisodeNode) -> StateSpec:
    return StateSpec(
        name=n.name,
        behavior=BehaviorRef(str(n.behavior), {k: _r(v) for k, v in n.params.items()}),
        duration=_stats(n.duration),
        distance=_stats(n.distance),
        signature={k: _r(v) for k, v in n.signature.items()},
        heading=None
        if n.heading is None
        else {"compass": _r(n.heading.compass), "spread": _r(n.heading.spread)},
        profile=None if n.profile is None else _profile(n.profile),
        rotation=None
        if n.rotation is None
        else {"mean": _r(n.rotation.mean), "std": _r(n.rotation.std)},
    )


def _end(chain: Chain) -> EndSpec:
    d = chain.end_distance
    guarded = bool(chain.end_guards)
    arm, most = distance_bounds(d, END_FRACTION) if guarded else (None, None)
    return EndSpec(
        state=chain.nodes[-1].name,
        guards=tuple(_guard(g) for g in chain.end_guards),
        distance_mean=_r(d.mean),
        distance_tolerance=_r(max(2 * d.std, 0.05 * d.mean, 0.1)),
        vote=_r(chain.end_vote),
        arm_distance=None if arm is None else _r(arm),
        max_distance=None if most is None else _r(most),
        lead=_r(chain.end_lead) if guarded else 0.0,
        agree=chain.end_agree,
    )


def compile_chain(chain: Chain) -> FsmSpec:
    """The FSM a learned chain stands for.

    Args:
        chain: the chain :func:`~sequencer.learn.chain.build_chain` learned.

    Returns:
        The machine, every figure rounded to six places: what the reader gives back from the
        file :func:`write_fsm` writes.
    """
    return FsmSpec(
        world=chain.world,
        route=chain.route,
        tau=_r(chain.tau),
        initial=chain.nodes[0].name,
        accepting=(chain.nodes[-1].name,),
        states=tuple(_state(n) for n in chain.nodes),
        transitions=tuple(
            TransitionSpec(
                source=ln.source,
                dest=ln.dest,
                boundary=ln.boundary,
                vote=_r(ln.vote),
                guards=tuple(_guard(g) for g in ln.guards),
                arm_distance=_r(ln.arm_distance),
                max_distance=None if ln.max_distance is None else _r(ln.max_distance),
                max_duration=None if ln.max_duration is None else _r(ln.max_duration),
                agree=ln.agree,
            )
            for ln in chain.links
        ),
        end=_end(chain),
    )


def write_fsm(path: str | Path, chain: Chain) -> Path:
    """Write the chain's FSM file (creating its folder).

    Args:
        path: the file to write.
        chain: the learned chain.

    Returns:
        The path written.

    Raises:
        ImaError: if the chain makes a machine the reader refuses (nothing is written then).
    """
    return write_fsm_spec(path, compile_chain(chain), COMMENT)
