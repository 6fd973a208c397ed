"""The chain compiled into its FSM file: states, transitions with their guards, the end.

The file's schema is :mod:`sequencer.fsm.spec`'s; this module writes it from a learned
:class:`~sequencer.learn.chain.Chain`, and :func:`sequencer.fsm.spec.read_fsm` reads it back.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from sequencer.features.detectors import DetectorSpec
from sequencer.fsm.spec import VERSION
from sequencer.learn.chain import END_FRACTION, Chain, Profile, distance_bounds


def _r(x: float) -> float:
    return float(round(float(x), 6))


def _guard(g: DetectorSpec) -> dict[str, Any]:
    return {
        "feature": g.feature,
        "form": g.form,
        "level": _r(g.level),
        "direction": g.direction,
        "before": _r(g.before),
        "after": _r(g.after),
        "tolerance": _r(g.tolerance),
        "smoothing": int(g.smoothing),
        "confirm": int(g.confirm),
        "weight": _r(g.weight),
    }


def _profile(p: Profile) -> dict[str, Any]:
    out: dict[str, Any] = {
        "at": [_r(a) for a in p.at],
        "features": {f: [_r(v) for v in vs] for f, vs in p.values.items()},
    }
    if p.spread:
        out["spread"] = {f: [_r(v) for v in vs] for f, vs in p.spread.items()}
    if p.heading is not None:
        out["heading"] = [_r(h) for h in p.heading]
    return out


def _window(chain: Chain) -> dict[str, float]:
    arm, most = distance_bounds(chain.end_distance, END_FRACTION)
    return {"arm": _r(arm), "max": _r(most)}


def compile_chain(chain: Chain) -> dict[str, Any]:
    """The FSM file's content for a chain, as plain data."""
    last = chain.nodes[-1]
    return {
        "ima_fsm": VERSION,
        "world": chain.world,
        "route": chain.route,
        "tau": _r(chain.tau),
        "initial": chain.nodes[0].name,
        "accepting": [last.name],
        "states": [
            {
                "name": n.name,
                "behavior": {"name": n.behavior, "params": {k: _r(v) for k, v in n.params.items()}},
                "duration": {
                    "mean": _r(n.duration.mean),
                    "max": _r(n.duration.max),
                    "std": _r(n.duration.std),
                },
                "distance": {
                    "mean": _r(n.distance.mean),
                    "max": _r(n.distance.max),
                    "std": _r(n.distance.std),
                },
                "signature": {k: _r(v) for k, v in n.signature.items()},
                **(
                    {"heading": {"compass": _r(n.heading.compass), "spread": _r(n.heading.spread)}}
                    if n.heading is not None
                    else {}
                ),
                **(
                    {"rotation": {"mean": _r(n.rotation.mean), "std": _r(n.rotation.std)}}
                    if n.rotation is not None
                    else {}
                ),
                **({"profile": _profile(n.profile)} if n.profile is not None else {}),
            }
            for n in chain.nodes
        ],
        "transitions": [
            {
                "source": ln.source,
                "dest": ln.dest,
                "boundary": ln.boundary,
                "vote": _r(ln.vote),
                **({"agree": ln.agree} if ln.agree > 1 else {}),
                "guards": [_guard(g) for g in ln.guards],
                "arm_distance": _r(ln.arm_distance),
                **({"max_distance": _r(ln.max_distance)} if ln.max_distance is not None else {}),
                **({"max_duration": _r(ln.max_duration)} if ln.max_duration is not None else {}),
            }
            for ln in chain.links
        ],
        "end": {
            "state": last.name,
            "guards": [_guard(g) for g in chain.end_guards],
            "vote": _r(chain.end_vote),
            **({"agree": chain.end_agree} if chain.end_agree > 1 else {}),
            **({"lead": _r(chain.end_lead)} if chain.end_guards else {}),
            "distance": {
                "mean": _r(chain.end_distance.mean),
                "tolerance": _r(
                    max(2 * chain.end_distance.std, 0.05 * chain.end_distance.mean, 0.1)
                ),
                **(_window(chain) if chain.end_guards else {}),
            },
        },
    }


def write_fsm(path: str | Path, chain: Chain) -> Path:
    """Write the chain's FSM file (creating its folder); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = yaml.safe_dump(compile_chain(chain), sort_keys=False, default_flow_style=None, width=100)
    path.write_text(
        "# learned by `ima learn`; data only, read with sequencer.fsm.spec.read_fsm\n" + text
    )
    return path
