"""Can the robot tell which stretch of the office it is on from its sensors alone?

    python benchmarks/office_stretches.py [--data DIR] [--operator careful] [--k 5]

The office floor (``sims/worlds/office.yaml``) has seven stretches of corridor, and each was given
its own landmarks so that a robot put down anywhere can tell where it is. This measures it: every
teach trial of the eight routes (``DIR/<route>/trial_*.mcap``, taught here with five trials
each when missing) gives its 3 Hz samples of the candidate features, each sample labelled by
the stretch its true pose is on (samples within 1.8 m of a corner or junction, where two
stretches meet, are left out). Trials 0-2 of every route are the reference, trials 3-4 are
classified by their ``k`` nearest reference samples (features standardised on the reference).

Three feature sets, in the same run: every candidate; every candidate but heading and odometry
(compass, ``dmu.*``, ``odom.*``: what the landmarks alone say); and the baseline, heading and
odometry alone, which can only tell the four directions apart. The last line is one JSON object:
each set's share of samples on the right stretch and, per stretch, its share and the stretch it
was most often taken for.
"""

from __future__ import annotations

import argparse
import io
import json
import sys
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from commands.teach import TeachPlan, teach
from sequencer.features.candidates import FeatureParams, compute_features
from sequencer.learn.dataset import load_trials
from sims.world_file import load_world

STRETCHES = {  # each stretch by the places at its two ends
    "south-west (lab)": ("corner_sw", "junction_south"),
    "south-east (library)": ("junction_south", "corner_se"),
    "east (kitchen)": ("corner_se", "corner_ne"),
    "north-east (printer)": ("corner_ne", "junction_north"),
    "north-west (elevator)": ("junction_north", "corner_nw"),
    "west (mailroom)": ("corner_nw", "corner_sw"),
    "middle": ("junction_south", "junction_north"),
}
NEAR_NODE = 1.8  # m: a sample this close to a corner or junction belongs to no one stretch
OFF_LINE = 1.0  # m from a centre line at most
HEADING = ("compass", "dmu", "odom")


def stretch_of(xy: np.ndarray, ends: dict[str, tuple[np.ndarray, np.ndarray]]) -> str | None:
    nodes = np.array([p for pair in ends.values() for p in pair])
    if np.hypot(*(nodes - xy).T).min() < NEAR_NODE:
        return None
    best, gap = None, OFF_LINE
    for name, (p, q) in ends.items():
        t = float(np.clip(np.dot(xy - p, q - p) / np.dot(q - p, q - p), 0.0, 1.0))
        d = float(np.hypot(*(p + t * (q - p) - xy)))
        if d < gap:
            best, gap = name, d
    return best


def samples(data: Path, operator: str) -> tuple[list[str], list[tuple[int, str, np.ndarray]]]:
    world = load_world("office")
    ends = {
        n: (np.array(world.places[a], float), np.array(world.places[b], float))
        for n, (a, b) in STRETCHES.items()
    }
    names: list[str] | None = None
    rows: list[tuple[int, str, np.ndarray]] = []
    for route in sorted(world.routes):
        folder = data / route
        if not sorted(folder.glob("trial_*.mcap")):
            print(f"teaching {route} into {folder}", file=sys.stderr, flush=True)
            teach(
                TeachPlan(world="office", route=route, operator=operator, out=folder),
                io.StringIO(),
            )
        for i, trial in enumerate(load_trials(folder, frames=True)):
            table = compute_features(trial.signals, trial.frames, None, FeatureParams())
            names = names or table.names
            x = np.nan_to_num(table.matrix(names))
            pose = trial.signals["pose"]
            for k in range(len(x)):
                label = stretch_of(pose[k, :2], ends)
                if label is not None:
                    rows.append((i, label, x[k]))
    assert names is not None
    return names, rows


def classify(rows: list[tuple[int, str, np.ndarray]], columns: list[int], k: int) -> dict:
    x = np.array([r[2][columns] for r in rows])
    y = np.array([r[1] for r in rows])
    ref = np.array([r[0] < 3 for r in rows])
    mu, sd = x[ref].mean(axis=0), x[ref].std(axis=0) + 1e-9
    z = (x - mu) / sd
    _, nearest = cKDTree(z[ref]).query(z[~ref], k=k)
    votes = y[ref][nearest.reshape(len(z[~ref]), -1)]
    guess = np.array([max(set(v), key=list(v).count) for v in votes])
    truth = y[~ref]
    per: dict[str, dict] = {}
    for s in STRETCHES:
        mine = truth == s
        wrong = [g for g in guess[mine] if g != s]
        per[s] = {
            "samples": int(mine.sum()),
            "right": round(float((guess[mine] == s).mean()), 3),
            "taken_for": max(set(wrong), key=wrong.count) if wrong else None,
        }
    return {"right": round(float((guess == truth).mean()), 3), "samples": len(truth), "per": per}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", default="data/office", help="folder of <route>/trial_*.mcap")
    ap.add_argument("--operator", default="careful")
    ap.add_argument("--k", type=int, default=5, help="nearest reference samples that vote")
    args = ap.parse_args()
    names, rows = samples(Path(args.data), args.operator)
    heading = [i for i, n in enumerate(names) if n.split(".")[0] in HEADING]
    sets = {
        "all": list(range(len(names))),
        "landmarks": [i for i in range(len(names)) if i not in heading],
        "heading_odometry": heading,
    }
    out = {"operator": args.operator, "k": args.k, "features": len(names)}
    for label, columns in sets.items():
        out[label] = classify(rows, columns, args.k)
        print(f"{label:13s} {out[label]['right']:.3f} of {out[label]['samples']} samples")
        for s, r in out[label]["per"].items():
            print(f"  {s:22s} {r['right']:.2f}  most often taken for {r['taken_for']}")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
