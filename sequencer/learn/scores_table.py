"""Every score of every feature at every boundary, as one CSV table (one row per pair)."""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any

import numpy as np

from sequencer.learn.select import SelectionConfig, role, salient_mask

COLUMNS = (
    "boundary",
    "feature",
    "scored",
    "reason",
    "motor",
    "ci",
    "ci_per_width",
    "vi",
    "vi_per_width",
    "rho",
    "lag",
    "role",
    "rho_trials_median",
    "lag_trials_median",
    "separation",
    "salient",
    "unique",
    "trigger",
    "false_fires",
    "hit_rate",
    "form",
    "level",
    "direction",
)


def _f(x: float) -> str:
    return "" if x is None or not np.isfinite(x) else f"{float(x):.6g}"


def rows(result: Any, cfg: SelectionConfig | None = None) -> list[dict[str, str]]:
    """Rows of the table for a :class:`~sequencer.learn.pipeline.LearnResult`."""
    cfg = cfg or getattr(getattr(result, "config", None), "selection", None) or SelectionConfig()
    sc, sel = result.scores, result.selection
    out = []
    for bs in sc.boundaries:
        mask = salient_mask(bs, cfg)
        for j, n in enumerate(sc.names):
            u = sel.uniqueness.get((bs.k, n))
            out.append(
                {
                    "boundary": str(bs.k),
                    "feature": n,
                    "scored": str(bool(sc.scored[j])),
                    "reason": sc.reasons.get(n, ""),
                    "motor": bs.motor,
                    "ci": _f(bs.ci[j]),
                    "ci_per_width": _f(bs.ci_per_width[j]),
                    "vi": _f(bs.vi[j]),
                    "vi_per_width": _f(bs.vi_per_width[j]),
                    "rho": _f(bs.rho[j]),
                    "lag": str(int(bs.lag[j])),
                    "role": role(int(bs.lag[j]), cfg),
                    "rho_trials_median": _f(float(np.median(np.abs(bs.rho_trials[:, j])))),
                    "lag_trials_median": _f(float(np.median(bs.lag_trials[:, j]))),
                    "separation": _f(bs.separation[j]),
                    "salient": str(bool(mask[j])),
                    "unique": "" if u is None else str(u.unique),
                    "trigger": str(u is not None and u.unique),
                    "false_fires": "" if u is None else " ".join(u.false_fires),
                    "hit_rate": "" if u is None else _f(u.hit_rate),
                    "form": "" if u is None else u.spec.form,
                    "level": "" if u is None else _f(u.spec.level),
                    "direction": "" if u is None else u.spec.direction,
                }
            )
    return out


def to_csv(result: Any, path: str | Path | None = None, cfg: SelectionConfig | None = None) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    w.writerows(rows(result, cfg))
    text = buf.getvalue()
    if path is not None:
        Path(path).write_text(text)
    return text
