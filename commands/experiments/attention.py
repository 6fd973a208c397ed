"""The attention operator (thesis Appendix A, Fig. 101): are Itti-Koch foci consistent?

The thesis looked for attention foci that recur at the same place in all five teach trials, found
none, and abandoned the approach. Here the places are the same normalised times of the aligned
episodes of five careful fgh3 route-1 trials (the middle of each episode and the sample just before
each boundary, so every trial's frame is taken where the others' are); at each place the first
``FOCI`` foci of every trial's camera frame, and their consistency
(:func:`~sequencer.features.attention.foci_consistency`: the fraction of trial 1's foci that recur
within ``RADIUS`` of the frame width in all the others). The figure is Fig. 101's: the frames of one
place side by side, foci circled and numbered, one row per place.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from commands.experiments.workspace import Workspace
from sequencer.features.attention import attend, draw_foci, foci_consistency

WORLD, ROUTE = "fgh3", "route1"
FOCI = 5
RADIUS = 0.08  # of the frame width: 13 px of a 160 px frame


def places(episodes: dict[str, list[tuple[int, int]]]) -> list[tuple[str, dict[str, int]]]:
    """(label, trial -> sample index) for each episode's middle and just before each boundary."""
    labels = len(next(iter(episodes.values())))
    out = []
    for k in range(labels):
        mid = {t: (eps[k][0] + eps[k][1]) // 2 for t, eps in episodes.items()}
        out.append((f"middle of episode {k + 1}", mid))
        if k + 1 < labels:
            before = {t: max(eps[k][0], eps[k + 1][0] - 2) for t, eps in episodes.items()}
            out.append((f"just before boundary {k + 1}", before))
    return out


def plot(rows: list[tuple[str, list[np.ndarray]]], path: Any) -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = max(len(frames) for _, frames in rows)
    fig, axes = plt.subplots(len(rows), cols, figsize=(2.2 * cols, 1.9 * len(rows)), squeeze=False)
    for ax_row, (label, frames) in zip(axes, rows, strict=True):
        for i, ax in enumerate(ax_row):
            ax.axis("off")
            if i < len(frames):
                ax.imshow(frames[i])
                ax.set_title(f"trial {i + 1}" if i else f"{label}\ntrial 1", fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def run(ws: Workspace) -> dict[str, Any]:
    from commands.experiments.routes import route_model

    model = route_model(ws, WORLD, ROUTE)
    result = model.result
    names = list(result.alignment.episodes)
    trials = {t: result.trials[t] for t in names if result.trials[t].frames is not None}
    if len(trials) < 2:
        return {
            "title": "Attention operator",
            "rows": [["frames", "5 trials", "none recorded"]],
            "figures": [],
            "notes": [],
            "summary": {},
        }
    eps = {t: result.alignment.episodes[t] for t in trials}
    table, rows, figure_rows = {}, [], []
    for label, where in places(eps):
        frames = [trials[t].frames[where[t]] for t in trials]  # type: ignore[index]
        foci = [attend(f, FOCI) for f in frames]
        width = frames[0].shape[1]
        c = foci_consistency(foci, RADIUS * width)
        table[label] = round(c, 3)
        rows.append(
            [label, "no focus in all five", f"{c:.2f} of trial 1's foci in all {len(frames)}"]
        )
        figure_rows.append((label, [draw_foci(f, fo) for f, fo in zip(frames, foci, strict=True)]))
    fig = plot(figure_rows, ws.out / "figures" / "attention_foci.png")
    mean = float(np.mean(list(table.values())))
    none = sum(v == 0.0 for v in table.values())
    rows.insert(
        0,
        [
            "places with no consistent focus",
            "all (Fig. 101)",
            f"{none}/{len(table)}; mean consistency {mean:.2f}",
        ],
    )
    return {
        "title": "Attention operator: Itti-Koch foci across teach trials (Fig. 101)",
        "rows": rows,
        "figures": [ws.relative(fig)],
        "notes": [f"{FOCI} foci per frame, a focus recurs within {RADIUS:.0%} of the frame width"],
        "summary": {"consistency": table, "mean": round(mean, 4), "places_none": none},
    }
