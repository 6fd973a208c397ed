"""Learn every taught route of the simulator and replay its guards on held-out trials.

Per route: five careful scripted teach trials (route 3 under day / sunny / evening lighting, as
the thesis's windows at 341), ``learn``, then for every boundary the salient features, their
roles and the triggers. Each boundary's guards are then replayed, fused by their weighted vote
exactly as the FSM will run them, on held-out trials: other seeds, every operator style, starts
up to 60% along the first leg, 10-15 degrees of heading error. A boundary's detectors are reset
where its state is entered (the trial's start for boundary 1, the held-out trial's own previous
boundary after that) and fed the candidate features sample by sample. A replay is a hit when the
vote fires within ``TOLERANCE`` metres (ground truth) of the mean place where the
demonstrations' motor change happened.

Prints one block per route, and as its last line a JSON object ``{route: {boundary: accuracy}}``.
Run: ``python benchmarks/learn_routes.py [--held-out N] [route ...]``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "sequencer"))

from sim_trials import drive_all, held_out_drives, teach_drives

from sequencer.features.candidates import compute_features
from sequencer.features.detectors import Detector
from sequencer.learn.align import align
from sequencer.learn.chain import Link
from sequencer.learn.pipeline import LearnResult, learn
from sequencer.learn.segment import segment
from sequencer.learn.trial import Trial

TOLERANCE = 1.0  # m
ROUTES = {
    "fgh3/route1": ("fgh3", "route1", (None,)),
    "fgh3/route2": ("fgh3", "route2", (None,)),
    "fgh3/route3": ("fgh3", "route3", ("day", "sunny", "evening")),
    "fgh3/route4": ("fgh3", "route4", (None,)),
    "fgh2/route1": ("fgh2", "route1", (None,)),
    "campus/sidewalk": ("campus", "sidewalk", (None,)),
}


def replay_link(link: Link, values: dict[str, np.ndarray], start: int) -> int | None:
    """Sample index at which the link's weighted vote first reaches ``link.vote``, its detectors
    reset at ``start`` (the state's entry) and fed one sample at a time."""
    if not link.guards:
        return None
    dets = [Detector(g) for g in link.guards]
    for d, g in zip(dets, link.guards, strict=True):
        d.reset(float(values[g.feature][start]))
    n = len(next(iter(values.values())))
    for i in range(start, n):
        total = 0.0
        for d, g in zip(dets, link.guards, strict=True):
            if d.update(float(values[g.feature][i])):
                total += g.weight
        if total >= link.vote - 1e-9:
            return i
    return None


def demo_places(res: LearnResult) -> dict[int, np.ndarray]:
    """Mean ground-truth (x, y) of each boundary's motor change over the teach trials."""
    out = {}
    eps = res.alignment.episodes
    for k in range(1, len(res.alignment.labels)):
        out[k] = np.mean([res.trials[t].signals["pose"][e[k][0], :2] for t, e in eps.items()], 0)
    return out


def evaluate(res: LearnResult, held: list[Trial]) -> dict[int, dict]:
    """Per boundary: hits, fires, replays, and the distances of the firing places."""
    places = demo_places(res)
    names = sorted({g.feature for link in res.chain.links for g in link.guards})
    segs = {t.name: segment(t) for t in held}
    al = align(segs)
    out = {k: {"hits": 0, "replays": 0, "missed": 0, "errors_m": []} for k in places}
    for t in held:
        if t.name not in al.episodes or al.labels != res.alignment.labels:
            continue
        eps = al.episodes[t.name]
        values = compute_features(t.signals, t.frames, names, res.config.feature_params).values
        for link in res.chain.links:
            k = link.boundary
            o = out[k]
            o["replays"] += 1
            i = replay_link(link, values, 0 if k == 1 else eps[k - 1][0])
            if i is None:
                o["missed"] += 1
                continue
            err = float(np.hypot(*(t.signals["pose"][i, :2] - places[k])))
            o["errors_m"].append(round(err, 2))
            o["hits"] += err <= TOLERANCE
    return out


def run_route(key: str, n_held: int) -> dict:
    world, route, lights = ROUTES[key]
    t0 = time.time()
    teach = drive_all(world, route, teach_drives(5, lightings=lights))
    held = drive_all(world, route, held_out_drives(n_held, lightings=lights))
    t_sim = time.time() - t0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = learn(teach)
    ev = evaluate(res, held)
    print(f"== {key}: episodes {res.alignment.labels}, sim {t_sim:.1f} s")
    sel = res.selection
    summary = {}
    for link in res.chain.links:
        k = link.boundary
        sal = sel.salient.get(k, [])
        pre = [n for n in sal if sel.roles[(k, n)] == "precursor"]
        print(f"  boundary {k}: salient {len(sal)}; precursors {pre}")
        print(f"    responses {[n for n in sal if n not in pre]}")
        for g in link.guards:
            print(
                f"    guard {g.feature} {g.form} {g.direction} level {g.level:.3g}"
                f" (before {g.before:.3g}, after {g.after:.3g}) weight {g.weight:.2f}"
            )
        e = ev[k]
        acc = e["hits"] / max(1, e["replays"])
        print(
            f"    held-out: {e['hits']}/{e['replays']} within {TOLERANCE} m, "
            f"{e['missed']} never fired; errors {e['errors_m']}"
        )
        summary[str(k)] = round(acc, 3)
    hue = sorted({n for names in sel.salient.values() for n in names if n.startswith("hue.")})
    print(f"  hue bands salient anywhere: {hue}")
    return summary


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("routes", nargs="*", default=list(ROUTES))
    ap.add_argument("--held-out", type=int, default=20)
    a = ap.parse_args()
    out = {key: run_route(key, a.held_out) for key in a.routes}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
