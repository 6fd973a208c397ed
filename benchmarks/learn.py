"""Time the learning pipeline: 5, 20, 100 synthetic trials of ~150 samples, 300 candidates.

Prints one line per size and, last, JSON with the times and the fitted exponent of time against
trials x samples (1.0 is linear). ``--data DIR`` adds the recorded trials in DIR (loaded with
``sequencer.learn.dataset.load_trials``, camera features included); without it that case is skipped
with a note.

    python benchmarks/learn.py [--data data/route1] [--repeat 3]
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

from synthetic import make_trials

from sequencer.features.candidates import Sources, candidate, candidates
from sequencer.learn.pipeline import LearnConfig, learn

LENGTHS = ((58, 62), (24, 28), (50, 54))  # + 12 standing samples: ~150 per trial


def _register_extra(n: int) -> None:
    """Top the built-in candidates up to n with components of a synthetic 'extra' signal."""
    for i in range(n):
        name = f"extra.{i}"
        if name not in candidates():
            candidate(name, needs=("extra",))(lambda src, i=i: Sources.signal(src, "extra")[:, i])


def synthetic_case(n_trials: int, n_candidates: int = 300, repeat: int = 3) -> dict:
    builtin = len([c for c in candidates().values() if "extra" not in c.needs])
    extra = max(0, n_candidates - builtin)
    _register_extra(extra)
    trials = make_trials(
        n_trials, seed=n_trials, spurious=None, frames=True, lengths=LENGTHS, extra=extra
    )
    best = np.inf
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _ in range(repeat):
            t = time.perf_counter()
            res = learn(trials, LearnConfig())
            best = min(best, time.perf_counter() - t)
    samples = int(np.mean([len(t) for t in trials]))
    return {
        "trials": n_trials,
        "samples": samples,
        "candidates": len(res.names),
        "seconds": best,
        "salient": sum(len(v) for v in res.selection.salient.values()),
    }


def recorded_case(folder: str | None) -> dict | None:
    """The recorded route: load, then learn including the camera features."""
    if folder is None:
        print("recorded: skipped (no --data folder given)")
        return None
    from sequencer.learn.dataset import load_trials

    trials = load_trials(folder)
    t = time.perf_counter()
    res = learn(trials, LearnConfig())
    dt = time.perf_counter() - t
    print(f"recorded: {len(trials)} trials from {folder}, {len(res.names)} candidates, {dt:.3f} s")
    return {"trials": len(trials), "candidates": len(res.names), "seconds": dt}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=None, help="folder of recorded trials of one route")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    rows = []
    for n in (5, 20, 100):
        r = synthetic_case(n, repeat=args.repeat)
        rows.append(r)
        print(
            f"synthetic: {r['trials']:3d} trials x {r['samples']} samples x "
            f"{r['candidates']} candidates: {r['seconds']:.3f} s ({r['salient']} salient)"
        )
    work = np.array([r["trials"] * r["samples"] for r in rows], dtype=float)
    secs = np.array([r["seconds"] for r in rows])
    exponent = float(np.polyfit(np.log(work), np.log(secs), 1)[0])
    recorded = recorded_case(args.data)
    print(
        json.dumps(
            {"synthetic": rows, "scaling_exponent": round(exponent, 3), "recorded": recorded}
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
